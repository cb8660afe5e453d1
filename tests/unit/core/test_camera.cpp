#include <cmath>
#include <memory>
#include <random>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "aquaev/core/camera.hpp"
#include "aquaev/core/error.hpp"

namespace aquaev {
namespace {

// Realistic DAVIS346 calibrations (346 x 260 px, f ~ 250 px): a strongly barrel-distorted radtan
// lens, the same with an OpenCV k3 term, and a fisheye (equidistant) lens.
PinholeRadtan davis_radtan() {
  return {346, 260, 252.3, 251.8, 170.1, 128.6, {-0.352, 0.128, 4.1e-4, -2.7e-4}};
}
PinholeRadtan davis_radtan_k3() {
  return {346, 260, 249.7, 250.2, 174.4, 131.9, {-0.338, 0.112, -3.2e-4, 5.5e-4, 0.018}};
}
PinholeEquidistant davis_fisheye() {
  return {346, 260, 201.6, 201.1, 172.8, 129.3, {-0.0213, 0.0046, -0.0031, 0.00072}};
}

std::vector<std::shared_ptr<CameraModel>> all_cameras() {
  return {std::make_shared<PinholeRadtan>(davis_radtan()),
          std::make_shared<PinholeRadtan>(davis_radtan_k3()),
          std::make_shared<PinholeEquidistant>(davis_fisheye())};
}

/// Random points in front of the camera whose projection lies inside the image (plus margin).
std::vector<Eigen::Vector3d> points_in_view(const CameraModel& cam, int n, unsigned seed,
                                            double margin = 0.0) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-margin, cam.width() - 1 + margin);
  std::uniform_real_distribution<double> v(-margin, cam.height() - 1 + margin);
  std::uniform_real_distribution<double> depth(0.3, 8.0);
  std::vector<Eigen::Vector3d> pts;
  while (static_cast<int>(pts.size()) < n) {
    Eigen::Vector3d b;
    if (!cam.unproject({u(rng), v(rng)}, b)) continue;
    pts.push_back(b / b.z() * depth(rng));
  }
  return pts;
}

TEST(Camera, UnprojectProjectRoundTripOverWholeImage) {
  for (const auto& cam : all_cameras()) {
    double worst = 0.0;
    int failures = 0;
    for (int y = 0; y < cam->height(); ++y) {
      for (int x = 0; x < cam->width(); ++x) {
        const Eigen::Vector2d uv(x, y);
        Eigen::Vector3d b;
        if (!cam->unproject(uv, b)) {
          ++failures;
          continue;
        }
        EXPECT_NEAR(b.norm(), 1.0, 1e-12);
        Eigen::Vector2d back;
        ASSERT_TRUE(cam->project(b * 3.0, back)) << cam->name() << " at " << x << "," << y;
        worst = std::max(worst, (back - uv).norm());
      }
    }
    EXPECT_EQ(failures, 0) << cam->name();
    EXPECT_LT(worst, 1e-6) << cam->name();
  }
}

TEST(Camera, ProjectUnprojectRoundTripOnRandomPoints) {
  for (const auto& cam : all_cameras()) {
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> xy(-1.0, 1.0), z(0.5, 10.0);
    int projected = 0;
    for (int i = 0; i < 2000; ++i) {
      const Eigen::Vector3d p(xy(rng) * 4, xy(rng) * 3, z(rng));
      Eigen::Vector2d uv;
      if (!cam->project(p, uv) || !cam->in_image(uv, -20.0)) continue;
      ++projected;
      Eigen::Vector3d b;
      ASSERT_TRUE(cam->unproject(uv, b));
      EXPECT_LT((b - p.normalized()).norm(), 1e-9) << cam->name();
    }
    EXPECT_GT(projected, 200) << cam->name();
  }
}

TEST(Camera, ProjectionJacobianMatchesCentralDifferences) {
  const double h = 1e-6;
  for (const auto& cam : all_cameras()) {
    for (const auto& p : points_in_view(*cam, 200, 3, 10.0)) {
      Eigen::Vector2d uv;
      Eigen::Matrix<double, 2, 3> J;
      ASSERT_TRUE(cam->project(p, uv, &J));
      for (int k = 0; k < 3; ++k) {
        Eigen::Vector3d dp = Eigen::Vector3d::Zero();
        dp[k] = h;
        Eigen::Vector2d a, b;
        ASSERT_TRUE(cam->project(p + dp, a));
        ASSERT_TRUE(cam->project(p - dp, b));
        const Eigen::Vector2d num = (a - b) / (2 * h);
        // J entries are up to ~1e3 px/m; central differences are good to ~1e-6 relative.
        EXPECT_NEAR(J(0, k), num.x(), 1e-5 * (1.0 + std::abs(num.x()))) << cam->name();
        EXPECT_NEAR(J(1, k), num.y(), 1e-5 * (1.0 + std::abs(num.y()))) << cam->name();
      }
    }
  }
}

TEST(Camera, DistortionJacobianMatchesCentralDifferences) {
  const double h = 1e-7;
  std::vector<Eigen::Vector2d> pts{{0.0, 0.0}, {1e-12, -2e-12}, {1e-6, 3e-7}, {0.01, -0.02}};
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-0.9, 0.9);
  for (int i = 0; i < 300; ++i) pts.emplace_back(u(rng), u(rng) * 0.75);
  for (const auto& cam : all_cameras()) {
    for (const auto& xn : pts) {
      Eigen::Matrix2d J;
      cam->distort(xn, &J);
      for (int k = 0; k < 2; ++k) {
        Eigen::Vector2d d = Eigen::Vector2d::Zero();
        d[k] = h;
        const Eigen::Vector2d num = (cam->distort(xn + d) - cam->distort(xn - d)) / (2 * h);
        EXPECT_NEAR(J(0, k), num.x(), 1e-6) << cam->name() << " at " << xn.transpose();
        EXPECT_NEAR(J(1, k), num.y(), 1e-6) << cam->name() << " at " << xn.transpose();
      }
    }
  }
}

TEST(Camera, RadtanAgreesWithOpenCvProjectPoints) {
  for (const auto& cam : {davis_radtan(), davis_radtan_k3()}) {
    const auto pts = points_in_view(cam, 500, 5, 5.0);
    std::vector<cv::Point3d> obj;
    for (const auto& p : pts) obj.emplace_back(p.x(), p.y(), p.z());
    cv::Mat K = (cv::Mat_<double>(3, 3) << cam.fx(), 0, cam.cx(), 0, cam.fy(), cam.cy(), 0, 0, 1);
    const auto d = cam.distortion();
    cv::Mat D(1, static_cast<int>(d.size()), CV_64F);
    for (std::size_t i = 0; i < d.size(); ++i) D.at<double>(0, static_cast<int>(i)) = d[i];
    std::vector<cv::Point2d> img;
    cv::projectPoints(obj, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, D, img);
    for (std::size_t i = 0; i < pts.size(); ++i) {
      Eigen::Vector2d uv;
      ASSERT_TRUE(cam.project(pts[i], uv));
      EXPECT_NEAR(uv.x(), img[i].x, 1e-8);
      EXPECT_NEAR(uv.y(), img[i].y, 1e-8);
    }
  }
}

TEST(Camera, EquidistantAgreesWithOpenCvFisheyeProjectPoints) {
  const auto cam = davis_fisheye();
  const auto pts = points_in_view(cam, 500, 9, 5.0);
  std::vector<cv::Point3d> obj;
  for (const auto& p : pts) obj.emplace_back(p.x(), p.y(), p.z());
  cv::Matx33d K(cam.fx(), 0, cam.cx(), 0, cam.fy(), cam.cy(), 0, 0, 1);
  const auto d = cam.distortion();
  cv::Vec4d D(d[0], d[1], d[2], d[3]);
  std::vector<cv::Point2d> img;
  cv::fisheye::projectPoints(obj, img, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, D);
  for (std::size_t i = 0; i < pts.size(); ++i) {
    Eigen::Vector2d uv;
    ASSERT_TRUE(cam.project(pts[i], uv));
    EXPECT_NEAR(uv.x(), img[i].x, 1e-8);
    EXPECT_NEAR(uv.y(), img[i].y, 1e-8);
  }
}

TEST(Camera, UndistortAgreesWithOpenCvUndistortPoints) {
  const auto cam = davis_radtan();
  cv::Mat K = (cv::Mat_<double>(3, 3) << cam.fx(), 0, cam.cx(), 0, cam.fy(), cam.cy(), 0, 0, 1);
  const auto d = cam.distortion();
  cv::Mat D = (cv::Mat_<double>(1, 4) << d[0], d[1], d[2], d[3]);
  std::vector<cv::Point2d> in, out;
  for (int y = 0; y < cam.height(); y += 13) {
    for (int x = 0; x < cam.width(); x += 17) in.emplace_back(x, y);
  }
  // Enough iterations for OpenCV's fixed-point scheme to converge on this strong distortion.
  cv::undistortPoints(
      in, out, K, D, cv::noArray(), cv::noArray(),
      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 200, 1e-14));
  for (std::size_t i = 0; i < in.size(); ++i) {
    Eigen::Vector2d xn;
    ASSERT_TRUE(cam.undistort({in[i].x, in[i].y}, xn));
    EXPECT_NEAR(xn.x(), out[i].x, 1e-6) << in[i];
    EXPECT_NEAR(xn.y(), out[i].y, 1e-6) << in[i];
  }
}

TEST(Camera, UndistortPixelIsIdealPinholeProjection) {
  for (const auto& cam : all_cameras()) {
    for (const auto& p : points_in_view(*cam, 50, 21)) {
      Eigen::Vector2d uv, uvu;
      ASSERT_TRUE(cam->project(p, uv));
      ASSERT_TRUE(cam->undistort_pixel(uv, uvu));
      const Eigen::Vector3d ideal = cam->K() * (p / p.z());
      EXPECT_NEAR(uvu.x(), ideal.x(), 1e-7);
      EXPECT_NEAR(uvu.y(), ideal.y(), 1e-7);
    }
  }
}

TEST(Camera, RejectsPointsBehindOrBeyondTheValidRadius) {
  for (const auto& cam : all_cameras()) {
    Eigen::Vector2d uv;
    EXPECT_FALSE(cam->project({0.1, 0.1, -1.0}, uv));
    EXPECT_FALSE(cam->project({0.1, 0.1, 0.0}, uv));
    EXPECT_FALSE(cam->project({NAN, 0.1, 1.0}, uv));
    Eigen::Vector3d b;
    EXPECT_FALSE(cam->unproject({NAN, 3.0}, b));
  }
  // Barrel radtan without k2 folds back at r = 1/sqrt(3 * 0.35) ~ 0.976: a point far off-axis would
  // otherwise land inside the image.
  const PinholeRadtan folded(346, 260, 250, 250, 173, 130, {-0.35, 0.0, 0.0, 0.0});
  EXPECT_NEAR(folded.max_normalized_radius(), 1.0 / std::sqrt(3 * 0.35), 1e-9);
  Eigen::Vector2d uv;
  EXPECT_TRUE(folded.project({0.9, 0.0, 1.0}, uv));
  EXPECT_FALSE(folded.project({1.5, 0.0, 1.0}, uv));
  // The realistic calibrations are monotonic over the whole image.
  EXPECT_TRUE(std::isinf(davis_radtan().max_normalized_radius()));
  EXPECT_TRUE(std::isinf(davis_fisheye().max_normalized_radius()));
}

TEST(Camera, InvalidConstructionsThrow) {
  EXPECT_THROW(PinholeRadtan(346, 260, 0.0, 250, 173, 130), InputError);
  EXPECT_THROW(PinholeRadtan(346, 260, 250, -1.0, 173, 130), InputError);
  EXPECT_THROW(PinholeRadtan(0, 260, 250, 250, 173, 130), InputError);
  EXPECT_THROW(PinholeRadtan(346, -5, 250, 250, 173, 130), InputError);
  EXPECT_THROW(PinholeRadtan(346, 260, 250, 250, NAN, 130), InputError);
  EXPECT_THROW(PinholeRadtan(346, 260, 250, 250, 173, 130, {0.1, 0.2, 0.3}), InputError);
  EXPECT_THROW(PinholeRadtan(346, 260, 250, 250, 173, 130, {0.1, 0.2, 0.3, 0.1, 0.1, 0.1}),
               InputError);
  EXPECT_THROW(PinholeRadtan(346, 260, 250, 250, 173, 130, {0.1, INFINITY, 0, 0}), InputError);
  EXPECT_THROW(PinholeEquidistant(346, 260, 250, 250, 173, 130, {0.1, 0.2}), InputError);
  EXPECT_THROW(PinholeEquidistant(346, 260, 250, 250, 173, 130, {}), InputError);
  EXPECT_THROW(PinholeEquidistant(346, 260, NAN, 250, 173, 130, {0, 0, 0, 0}), InputError);
  EXPECT_THROW(make_camera("fov", 346, 260, {250, 250, 173, 130}, {0.9}), InputError);
  EXPECT_THROW(make_camera("radtan", 346, 260, {250, 250, 173}, {}), InputError);
  EXPECT_THROW(make_camera("none", 346, 260, {250, 250, 173, 130}, {0.1}), InputError);
}

TEST(Camera, FactoryAndAccessorsMatchKalibrNames) {
  const auto r = make_camera("radtan", 346, 260, {250, 251, 173, 130}, {-0.3, 0.1, 0, 0});
  EXPECT_EQ(r->name(), "pinhole-radtan");
  EXPECT_EQ(r->distortion_model(), "radtan");
  EXPECT_EQ(r->intrinsics(), (std::vector<double>{250, 251, 173, 130}));
  EXPECT_EQ(r->distortion(), (std::vector<double>{-0.3, 0.1, 0, 0}));
  const auto e = make_camera("equidistant", 346, 260, {250, 251, 173, 130}, {0.1, 0, 0, 0});
  EXPECT_EQ(e->name(), "pinhole-equi");
  EXPECT_EQ(e->distortion_model(), "equidistant");
  const auto n = make_camera("none", 346, 260, {250, 251, 173, 130}, {});
  Eigen::Vector2d uv;
  ASSERT_TRUE(n->project({0.2, -0.1, 2.0}, uv));
  EXPECT_NEAR(uv.x(), 250 * 0.1 + 173, 1e-12);
  EXPECT_NEAR(uv.y(), 251 * -0.05 + 130, 1e-12);
  const auto c = e->clone();
  EXPECT_EQ(c->distortion(), e->distortion());
  EXPECT_EQ(c->width(), 346);
}

TEST(Camera, UndistortMapAgreesWithOpenCv) {
  const auto cam = davis_radtan();
  const Eigen::Matrix3d K_new = cam.K();
  const PixelMap map = make_undistort_map(cam, K_new, cam.width(), cam.height());
  cv::Mat K = (cv::Mat_<double>(3, 3) << cam.fx(), 0, cam.cx(), 0, cam.fy(), cam.cy(), 0, 0, 1);
  const auto d = cam.distortion();
  cv::Mat D = (cv::Mat_<double>(1, 4) << d[0], d[1], d[2], d[3]);
  cv::Mat mx, my;
  cv::initUndistortRectifyMap(K, D, cv::Mat(), K, cv::Size(cam.width(), cam.height()), CV_32FC1, mx,
                              my);
  ASSERT_EQ(map.xy.size(), 2u * cam.width() * cam.height());
  for (int y = 0; y < cam.height(); ++y) {
    for (int x = 0; x < cam.width(); ++x) {
      ASSERT_TRUE(map.valid(x, y));
      EXPECT_NEAR(map.at(x, y).x(), mx.at<float>(y, x), 2e-3);
      EXPECT_NEAR(map.at(x, y).y(), my.at<float>(y, x), 2e-3);
    }
  }
  // The CV_32FC2 layout wraps directly for cv::remap.
  cv::Mat wrapped(cam.height(), cam.width(), CV_32FC2, const_cast<float*>(map.xy.data()));
  EXPECT_FLOAT_EQ(wrapped.at<cv::Vec2f>(17, 33)[0], map.at(33, 17).x());
  EXPECT_FLOAT_EQ(wrapped.at<cv::Vec2f>(17, 33)[1], map.at(33, 17).y());
}

TEST(Camera, UndistortMapWithRotationSamplesRotatedRays) {
  const auto cam = davis_fisheye();
  const Eigen::Matrix3d R =
      Eigen::AngleAxisd(0.05, Eigen::Vector3d(0.3, 1, 0.1).normalized()).toRotationMatrix();
  Eigen::Matrix3d K_new = Eigen::Matrix3d::Identity();
  K_new << 180, 0, 160, 0, 180, 120, 0, 0, 1;
  const PixelMap map = make_undistort_map(cam, K_new, 320, 240, R);
  for (int y = 0; y < 240; y += 7) {
    for (int x = 0; x < 320; x += 11) {
      Eigen::Vector2d uv;
      ASSERT_TRUE(cam.project(R * K_new.inverse() * Eigen::Vector3d(x, y, 1), uv));
      EXPECT_NEAR(map.at(x, y).x(), uv.x(), 1e-4);
      EXPECT_NEAR(map.at(x, y).y(), uv.y(), 1e-4);
    }
  }
}

TEST(Camera, UnprojectTableMatchesUndistort) {
  for (const auto& cam : all_cameras()) {
    const PixelMap t = make_unproject_table(*cam);
    ASSERT_EQ(t.width, cam->width());
    ASSERT_EQ(t.height, cam->height());
    for (int y = 0; y < cam->height(); y += 3) {
      for (int x = 0; x < cam->width(); x += 3) {
        Eigen::Vector2d xn;
        ASSERT_TRUE(cam->undistort({x, y}, xn));
        ASSERT_TRUE(t.valid(x, y));
        EXPECT_NEAR(t.at(x, y).x(), xn.x(), 1e-6);
        EXPECT_NEAR(t.at(x, y).y(), xn.y(), 1e-6);
      }
    }
  }
}

TEST(StereoRig, RightToBodyComposesExtrinsics) {
  StereoRig rig;
  rig.T_b_cl =
      Eigen::Translation3d(0.01, -0.002, 0.03) * Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitY());
  rig.T_cr_cl = Eigen::Translation3d(-0.06, 0.0004, 0.0002) *
                Eigen::AngleAxisd(0.004, Eigen::Vector3d::UnitZ());
  EXPECT_NEAR(rig.baseline(), std::sqrt(0.06 * 0.06 + 0.0004 * 0.0004 + 0.0002 * 0.0002), 1e-15);
  const Eigen::Vector3d p_cl(0.3, -0.2, 2.0);
  const Eigen::Vector3d p_cr = rig.T_cr_cl * p_cl;
  EXPECT_LT((rig.T_b_cr() * p_cr - rig.T_b_cl * p_cl).norm(), 1e-14);
}

}  // namespace
}  // namespace aquaev
