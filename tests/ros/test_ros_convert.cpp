/// The node's messages built from AquaEV values (no master needed): pose and transform direction
/// and quaternion order, the body-frame twist, the point cloud layout, images, diagnostics levels.

#include <cstring>

#include <gtest/gtest.h>

#include "aquaev/core/error.hpp"

#include "convert.hpp"

namespace aquaev::ros1 {
namespace {

Eigen::Isometry3d some_pose() {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() =
      Eigen::AngleAxisd(0.7, Eigen::Vector3d(0.2, -0.5, 1.0).normalized()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(1.5, -2.0, 0.25);
  return T;
}

TEST(RosConvert, TimeKeepsEveryNanosecond) {
  const std::int64_t t = 1'700'000'000'123'456'789;
  const ros::Time r = to_ros_time(t);
  EXPECT_EQ(r.sec, 1'700'000'000u);
  EXPECT_EQ(r.nsec, 123'456'789u);
  EXPECT_EQ(static_cast<std::int64_t>(r.toNSec()), t);
  EXPECT_THROW(to_ros_time(-1), InputError);
}

TEST(RosConvert, TransformCarriesTParentChild) {
  const Eigen::Isometry3d T_b_c = some_pose();
  const auto m = to_transform(T_b_c, 5, "body", "cam0");
  EXPECT_EQ(m.header.frame_id, "body");
  EXPECT_EQ(m.child_frame_id, "cam0");
  const Eigen::Quaterniond q(m.transform.rotation.w, m.transform.rotation.x, m.transform.rotation.y,
                             m.transform.rotation.z);
  const Eigen::Vector3d t(m.transform.translation.x, m.transform.translation.y,
                          m.transform.translation.z);
  // A point of the child frame maps into the parent frame as T_b_c does.
  const Eigen::Vector3d p_c(0.3, -0.1, 2.0);
  EXPECT_LT((q * p_c + t - T_b_c * p_c).norm(), 1e-12);
}

TEST(RosConvert, OdometryPoseAndBodyFrameTwist) {
  pipeline::LiveFrame f;
  f.t_ns = 42'000'000'000;
  f.has_pose = true;
  f.T_w_b = some_pose();
  f.has_velocity = true;
  f.v_b = Eigen::Vector3d(0.1, 0.2, -0.3);
  f.has_rate = true;
  f.omega_b = Eigen::Vector3d(0.49, 0.1, 0.22);
  const auto m = to_odometry(f, "world", "body");
  EXPECT_EQ(m.header.frame_id, "world");
  EXPECT_EQ(m.child_frame_id, "body");
  EXPECT_EQ(m.header.stamp.toNSec(), 42'000'000'000u);
  const auto& o = m.pose.pose.orientation;
  const Eigen::Quaterniond q(o.w, o.x, o.y, o.z);
  EXPECT_LT((q.toRotationMatrix() - f.T_w_b.linear()).norm(), 1e-12);
  EXPECT_DOUBLE_EQ(m.pose.pose.position.x, 1.5);
  EXPECT_DOUBLE_EQ(m.pose.pose.position.y, -2.0);
  EXPECT_DOUBLE_EQ(m.pose.pose.position.z, 0.25);
  EXPECT_DOUBLE_EQ(m.twist.twist.linear.y, 0.2);
  EXPECT_DOUBLE_EQ(m.twist.twist.angular.x, 0.49);
  EXPECT_DOUBLE_EQ(m.twist.twist.angular.z, 0.22);
  // No covariance: -1 in element 0, the rest 0 (docs/ros.md).
  for (const auto* cov : {&m.pose.covariance, &m.twist.covariance}) {
    EXPECT_EQ((*cov)[0], -1.0);
    for (std::size_t i = 1; i < cov->size(); ++i) EXPECT_EQ((*cov)[i], 0.0);
  }
  // With covariances: row-major, element (i, j) at 6 i + j.
  f.has_pose_covariance = f.has_twist_covariance = true;
  for (int i = 0; i < 6; ++i) {
    for (int j = 0; j < 6; ++j) {
      f.pose_covariance(i, j) = 10.0 * i + j;
      f.twist_covariance(i, j) = 100.0 + 10.0 * i + j;
    }
  }
  const auto c = to_odometry(f, "world", "body");
  EXPECT_EQ(c.pose.covariance[0], 0.0);
  EXPECT_EQ(c.pose.covariance[1], 1.0);     // (0, 1): x-y
  EXPECT_EQ(c.pose.covariance[6], 10.0);    // (1, 0)
  EXPECT_EQ(c.pose.covariance[35], 55.0);   // (5, 5): rotation about z
  EXPECT_EQ(c.twist.covariance[9], 113.0);  // (1, 3)
  f.has_pose_covariance = f.has_twist_covariance = false;
  // Without a velocity or rate estimate the twist stays 0.
  f.has_velocity = f.has_rate = false;
  const auto n = to_odometry(f, "world", "body");
  EXPECT_EQ(n.twist.twist.linear.y, 0.0);
  EXPECT_EQ(n.twist.twist.angular.x, 0.0);
}

TEST(RosConvert, PointCloudHoldsEveryLandmark) {
  std::vector<pipeline::LiveMapPoint> pts(3);
  for (int i = 0; i < 3; ++i) {
    pts[i].x = static_cast<float>(i);
    pts[i].y = static_cast<float>(-i);
    pts[i].z = 0.5f * static_cast<float>(i);
    pts[i].observations = static_cast<std::uint32_t>(10 + i);
  }
  const auto m = to_point_cloud(pts, 7, "world");
  EXPECT_EQ(m.header.frame_id, "world");
  EXPECT_EQ(m.width * m.height, 3u);
  ASSERT_EQ(m.fields.size(), 4u);
  EXPECT_EQ(m.fields[3].name, "observations");
  EXPECT_EQ(m.point_step, 16u);
  EXPECT_EQ(m.data.size(), 3u * m.point_step);
  for (int i = 0; i < 3; ++i) {
    float xyz[3];
    std::uint32_t obs = 0;
    std::memcpy(xyz, &m.data[static_cast<std::size_t>(i) * m.point_step], sizeof(xyz));
    std::memcpy(&obs, &m.data[static_cast<std::size_t>(i) * m.point_step + 12], sizeof(obs));
    EXPECT_FLOAT_EQ(xyz[0], static_cast<float>(i));
    EXPECT_FLOAT_EQ(xyz[1], static_cast<float>(-i));
    EXPECT_FLOAT_EQ(xyz[2], 0.5f * static_cast<float>(i));
    EXPECT_EQ(obs, static_cast<std::uint32_t>(10 + i));
  }
}

TEST(RosConvert, ImagesAreMono8OrBgr8RowByRow) {
  cv::Mat g(3, 5, CV_8UC1);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 5; ++c) g.at<std::uint8_t>(r, c) = static_cast<std::uint8_t>(10 * r + c);
  const cv::Mat roi = cv::Mat(cv::Size(9, 4), CV_8UC1, cv::Scalar(0))(cv::Rect(1, 1, 5, 3));
  g.copyTo(roi);  // a non-contiguous view
  const auto m = to_image(roi, 1, "cam0");
  EXPECT_EQ(m.encoding, "mono8");
  EXPECT_EQ(m.width, 5u);
  EXPECT_EQ(m.height, 3u);
  EXPECT_EQ(m.step, 5u);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 5; ++c) EXPECT_EQ(m.data[r * 5 + c], 10 * r + c);
  const auto b = to_image(cv::Mat(2, 2, CV_8UC3, cv::Scalar(1, 2, 3)), 1, "cam0");
  EXPECT_EQ(b.encoding, "bgr8");
  EXPECT_EQ(b.step, 6u);
  EXPECT_EQ(b.data[2], 3);
  EXPECT_THROW(to_image(cv::Mat(2, 2, CV_32FC1), 1, "cam0"), InputError);
}

TEST(RosConvert, DiagnosticLevelsFollowTheState) {
  const KeyValues kv{{"lag_ms", "1.5"}};
  const auto ok = to_diagnostics("a", pipeline::LiveState::kTracking, false, 1, kv);
  ASSERT_EQ(ok.status.size(), 1u);
  EXPECT_EQ(ok.status[0].level, diagnostic_msgs::DiagnosticStatus::OK);
  ASSERT_EQ(ok.status[0].values.size(), 1u);
  EXPECT_EQ(ok.status[0].values[0].key, "lag_ms");
  EXPECT_EQ(to_diagnostics("a", pipeline::LiveState::kTracking, true, 1, kv).status[0].level,
            diagnostic_msgs::DiagnosticStatus::WARN);
  EXPECT_EQ(to_diagnostics("a", pipeline::LiveState::kLost, false, 1, kv).status[0].level,
            diagnostic_msgs::DiagnosticStatus::ERROR);
}

}  // namespace
}  // namespace aquaev::ros1
