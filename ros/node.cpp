#include "node.hpp"

#include <chrono>

#include <fmt/format.h>
#include <ros/console.h>
#include <ros/serialization.h>

#include "aquaev/core/error.hpp"

#include "convert.hpp"

namespace aquaev::ros1 {

namespace {

std::int64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

/// True when a rate-limited output is due (rate 0 = off), advancing its last time.
bool due(double rate_hz, std::int64_t now, std::int64_t& last) {
  if (rate_hz <= 0.0) return false;
  if (last != 0 && static_cast<double>(now - last) < 1e9 / rate_hz) return false;
  last = now;
  return true;
}

const char* role_name(pipeline::LiveRole r) {
  switch (r) {
    case pipeline::LiveRole::kLeft:
      return "left events";
    case pipeline::LiveRole::kRight:
      return "right events";
    case pipeline::LiveRole::kImu:
      return "IMU";
  }
  return "?";
}

}  // namespace

Node::Node(const ros::NodeHandle& nh, const ros::NodeHandle& private_nh)
    : nh_(nh), pnh_(private_nh), params_(read_node_params(pnh_)), session_(params_.live) {
  const pipeline::LiveSetup& u = session_.setup();
  odom_pub_ = pnh_.advertise<nav_msgs::Odometry>("odometry", 100);
  path_pub_ = pnh_.advertise<nav_msgs::Path>("path", 1, /*latch=*/true);
  map_pub_ = pnh_.advertise<sensor_msgs::PointCloud2>("map", 1, /*latch=*/true);
  ts_left_pub_ = pnh_.advertise<sensor_msgs::Image>("time_surface/left", 2);
  ts_right_pub_ = pnh_.advertise<sensor_msgs::Image>("time_surface/right", 2);
  tracks_pub_ = pnh_.advertise<sensor_msgs::Image>("tracks", 2);
  diag_pub_ = nh_.advertise<diagnostic_msgs::DiagnosticArray>("/diagnostics", 10);
  path_.header.frame_id = params_.world_frame;

  std::vector<geometry_msgs::TransformStamped> cams{
      to_transform(u.T_b_cl, 0, params_.body_frame, params_.cam0_frame)};
  if (u.has_right)
    cams.push_back(to_transform(u.T_b_cr, 0, params_.body_frame, params_.cam1_frame));
  static_tf_.sendTransform(cams);

  auto subscribe = [this](const std::string& topic, pipeline::LiveRole role) {
    const boost::function<void(const topic_tools::ShapeShifter::ConstPtr&)> cb =
        [this, role](const topic_tools::ShapeShifter::ConstPtr& m) { on_message(role, m); };
    const int queue =
        role == pipeline::LiveRole::kImu ? params_.imu_queue_size : params_.queue_size;
    subs_.push_back(nh_.subscribe<topic_tools::ShapeShifter>(
        topic, static_cast<std::uint32_t>(queue), cb, ros::VoidConstPtr(),
        ros::TransportHints().tcpNoDelay()));
    ROS_INFO("aquaev: %s from %s", role_name(role), subs_.back().getTopic().c_str());
  };
  subscribe(u.left_topic, pipeline::LiveRole::kLeft);
  if (u.has_right) subscribe(u.right_topic, pipeline::LiveRole::kRight);
  if (u.has_imu) subscribe(u.imu_topic, pipeline::LiveRole::kImu);
  const std::string files =
      params_.live.out.empty() ? "" : "; files in " + params_.live.out + " on shutdown";
  ROS_INFO(
      "aquaev: %s %s; publishing %s/{odometry,path,map,time_surface/left,"
      "time_surface/right,tracks}, /diagnostics and TF%s",
      u.has_right ? "stereo" : "monocular", u.has_imu ? "with IMU" : "without IMU",
      pnh_.getNamespace().c_str(), files.c_str());
}

Node::~Node() {
  if (!shut_down_) {
    stop_.store(true);
    if (worker_.joinable()) worker_.join();
  }
}

void Node::start() {
  worker_ = std::thread([this] { process_loop(); });
}

std::string Node::error() const {
  std::lock_guard<std::mutex> lock(error_mutex_);
  return error_;
}

void Node::fail(const std::string& what) {
  {
    std::lock_guard<std::mutex> lock(error_mutex_);
    if (error_.empty()) error_ = what;
  }
  failed_.store(true);
}

void Node::on_message(pipeline::LiveRole role, const topic_tools::ShapeShifter::ConstPtr& msg) {
  if (failed_.load()) return;
  const std::int64_t arrival = now_ns();
  try {
    buffer_.resize(msg->size());
    ros::serialization::OStream stream(buffer_.data(), static_cast<std::uint32_t>(buffer_.size()));
    msg->write(stream);
    session_.on_message(role, msg->getDataType(), msg->getMD5Sum(), buffer_.data(), buffer_.size(),
                        arrival);
  } catch (const std::exception& e) {
    fail(fmt::format("{} ({}): {}", role_name(role), msg->getDataType(), e.what()));
  }
}

void Node::process_loop() {
  try {
    pipeline::LiveFrame f;
    while (!stop_.load()) {
      if (!session_.next(100, f)) {
        if (session_.done()) break;
        continue;
      }
      std::int64_t published = 0;
      if (f.has_pose) {
        publish_pose(f);
        published = now_ns();
      }
      session_.frame_done(published);
      publish_extras(f);
    }
  } catch (const std::exception& e) {
    fail(fmt::format("processing: {}", e.what()));
  }
}

void Node::publish_pose(const pipeline::LiveFrame& f) {
  const nav_msgs::Odometry odom = to_odometry(f, params_.world_frame, params_.body_frame);
  odom_pub_.publish(odom);
  tf_.sendTransform(to_transform(f.T_w_b, f.t_ns, params_.world_frame, params_.body_frame));
  geometry_msgs::PoseStamped ps;
  ps.header = odom.header;
  ps.pose = odom.pose.pose;
  path_.poses.push_back(ps);
  if (path_.poses.size() > static_cast<std::size_t>(params_.path_max_poses)) {
    // Thin the displayed path (trajectory.tum keeps every pose): every second pose, newest kept.
    std::vector<geometry_msgs::PoseStamped> kept;
    kept.reserve(path_.poses.size() / 2 + 1);
    for (std::size_t i = path_.poses.size() % 2 == 0 ? 1 : 0; i < path_.poses.size(); i += 2)
      kept.push_back(path_.poses[i]);
    path_.poses.swap(kept);
  }
  path_.header.stamp = odom.header.stamp;
}

void Node::publish_extras(const pipeline::LiveFrame& f) {
  // Rate-limited on the wall clock, and only built when someone listens.
  const std::int64_t now = now_ns();
  if (path_pub_.getNumSubscribers() > 0 && !path_.poses.empty() &&
      due(params_.path_rate_hz, now, last_path_ns_)) {
    path_pub_.publish(path_);
  }
  if (f.tracked && due(params_.image_rate_hz, now, last_image_ns_)) {
    if (ts_left_pub_.getNumSubscribers() > 0)
      ts_left_pub_.publish(to_image(session_.time_surface_left(), f.t_ns, params_.cam0_frame));
    if (ts_right_pub_.getNumSubscribers() > 0 && session_.setup().has_right)
      ts_right_pub_.publish(to_image(session_.time_surface_right(), f.t_ns, params_.cam1_frame));
    if (tracks_pub_.getNumSubscribers() > 0)
      tracks_pub_.publish(to_image(session_.track_image(f), f.t_ns, params_.cam0_frame));
  }
  if (map_pub_.getNumSubscribers() > 0 && due(params_.map_rate_hz, now, last_map_ns_))
    map_pub_.publish(to_point_cloud(session_.map_points(), f.t_ns, params_.world_frame));
  if (due(params_.diagnostics_rate_hz, now, last_diag_ns_)) {
    const std::string warning = session_.input_warning();
    if (!warning.empty()) ROS_WARN_THROTTLE(10.0, "aquaev: %s", warning.c_str());
    diag_pub_.publish(
        to_diagnostics("aquaev: odometry", f.state, f.merged > 1, f.t_ns, session_.diagnostics(f)));
  }
}

void Node::shutdown() {
  if (shut_down_) return;
  shut_down_ = true;
  for (auto& s : subs_) s.shutdown();
  session_.finish_input(now_ns());         // cuts what the packetizer holds and closes the queue
  if (worker_.joinable()) worker_.join();  // it processes everything queued, then returns
  const std::string live = session_.finish();
  ROS_INFO("aquaev: %s", live.c_str());
  if (!params_.live.out.empty()) {
    ROS_INFO("aquaev: wrote %s/{trajectory.tum,diagnostics.csv,map.ply,summary.json}",
             params_.live.out.c_str());
  }
}

}  // namespace aquaev::ros1
