/// `aquaev_ros_listener`: subscribes to every output of aquaev_node and, on SIGINT / SIGTERM,
/// writes what it received as JSON (the ROS integration tests read it): each odometry pose, the
/// counts and sizes of the other outputs, and the diagnostics' key/values (last and the maximum of
/// the numeric ones).
///   aquaev_ros_listener --out FILE.json [--ns /aquaev]

#include <cstdio>
#include <fstream>
#include <map>
#include <mutex>
#include <string>

#include <diagnostic_msgs/DiagnosticArray.h>
#include <nav_msgs/Odometry.h>
#include <nav_msgs/Path.h>
#include <nlohmann/json.hpp>
#include <ros/ros.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/PointCloud2.h>
#include <tf2_msgs/TFMessage.h>

#include "signals.hpp"

namespace {

struct Received {
  std::mutex mutex;
  nlohmann::json poses = nlohmann::json::array();
  nlohmann::json covariances = nlohmann::json::array();  // per pose: {pose: [36], twist: [36]}
  std::map<std::string, int> counts;
  nlohmann::json last;  // per topic: a few facts of the last message
  std::map<std::string, std::string> diag_last;
  std::map<std::string, double> diag_max;
  std::map<std::string, int> tf_frames;  // "parent->child": messages
};

}  // namespace

int main(int argc, char** argv) {
  const sigset_t stop = aquaev::ros1::block_stop_signals();  // before ROS creates its threads
  ros::init(argc, argv, "aquaev_listener", ros::init_options::NoSigintHandler);
  std::string out, ns = "/aquaev";
  for (int i = 1; i + 1 < argc; ++i) {
    if (std::string(argv[i]) == "--out") out = argv[i + 1];
    if (std::string(argv[i]) == "--ns") ns = argv[i + 1];
  }
  if (out.empty()) {
    std::fprintf(stderr, "usage: aquaev_ros_listener --out FILE.json [--ns /aquaev]\n");
    return 2;
  }
  ros::NodeHandle nh;
  Received r;
  auto count = [&r](const std::string& topic) { ++r.counts[topic]; };
  std::vector<ros::Subscriber> subs;
  const auto hints = ros::TransportHints().tcpNoDelay();
  subs.push_back(nh.subscribe<nav_msgs::Odometry>(
      ns + "/odometry", 1000,
      [&](const nav_msgs::Odometry::ConstPtr& m) {
        std::lock_guard lock(r.mutex);
        count("odometry");
        const auto& p = m->pose.pose;
        r.poses.push_back({m->header.stamp.toNSec(), p.position.x, p.position.y, p.position.z,
                           p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w});
        r.covariances.push_back({{"pose", m->pose.covariance}, {"twist", m->twist.covariance}});
        r.last["odometry"] = {
            {"frame_id", m->header.frame_id},
            {"child_frame_id", m->child_frame_id},
            {"twist_linear",
             {m->twist.twist.linear.x, m->twist.twist.linear.y, m->twist.twist.linear.z}}};
      },
      ros::VoidConstPtr(), hints));
  subs.push_back(
      nh.subscribe<nav_msgs::Path>(ns + "/path", 10, [&](const nav_msgs::Path::ConstPtr& m) {
        std::lock_guard lock(r.mutex);
        count("path");
        r.last["path"] = {{"poses", m->poses.size()}, {"frame_id", m->header.frame_id}};
      }));
  subs.push_back(nh.subscribe<sensor_msgs::PointCloud2>(
      ns + "/map", 10, [&](const sensor_msgs::PointCloud2::ConstPtr& m) {
        std::lock_guard lock(r.mutex);
        count("map");
        r.last["map"] = {{"points", static_cast<std::uint64_t>(m->width) * m->height},
                         {"fields", m->fields.size()},
                         {"frame_id", m->header.frame_id}};
      }));
  for (const std::string name : {"time_surface/left", "time_surface/right", "tracks"}) {
    subs.push_back(nh.subscribe<sensor_msgs::Image>(
        ns + "/" + name, 10, [&r, &count, name](const sensor_msgs::Image::ConstPtr& m) {
          std::lock_guard lock(r.mutex);
          count(name);
          r.last[name] = {{"width", m->width},
                          {"height", m->height},
                          {"encoding", m->encoding},
                          {"frame_id", m->header.frame_id}};
        }));
  }
  subs.push_back(nh.subscribe<diagnostic_msgs::DiagnosticArray>(
      "/diagnostics", 100, [&](const diagnostic_msgs::DiagnosticArray::ConstPtr& m) {
        std::lock_guard lock(r.mutex);
        count("diagnostics");
        for (const auto& s : m->status) {
          for (const auto& kv : s.values) {
            r.diag_last[kv.key] = kv.value;
            char* end = nullptr;
            const double v = std::strtod(kv.value.c_str(), &end);
            if (end != kv.value.c_str() && *end == '\0') {
              auto it = r.diag_max.find(kv.key);
              if (it == r.diag_max.end() || v > it->second) r.diag_max[kv.key] = v;
            }
          }
        }
      }));
  for (const std::string topic : {"/tf", "/tf_static"}) {
    subs.push_back(nh.subscribe<tf2_msgs::TFMessage>(
        topic, 1000, [&r, topic](const tf2_msgs::TFMessage::ConstPtr& m) {
          std::lock_guard lock(r.mutex);
          for (const auto& t : m->transforms)
            ++r.tf_frames[topic + ":" + t.header.frame_id + "->" + t.child_frame_id];
        }));
  }
  ros::AsyncSpinner spinner(1);
  spinner.start();
  while (ros::ok() && !aquaev::ros1::stop_requested(stop)) {
  }
  spinner.stop();
  std::lock_guard lock(r.mutex);
  nlohmann::json j{
      {"poses", r.poses}, {"covariances", r.covariances},    {"counts", r.counts},
      {"last", r.last},   {"diagnostics_last", r.diag_last}, {"diagnostics_max", r.diag_max},
      {"tf", r.tf_frames}};
  std::ofstream f(out);
  f << j.dump(1) << '\n';
  ros::shutdown();
  return f ? 0 : 1;
}
