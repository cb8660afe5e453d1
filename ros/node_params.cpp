#include "node_params.hpp"

#include <algorithm>
#include <functional>
#include <map>
#include <vector>

#include <fmt/format.h>
#include <ros/this_node.h>

#include "aquaev/core/error.hpp"

namespace aquaev::ros1 {

namespace {

/// One ~parameter: how to read it into NodeParams.
using Reader = std::function<void(const ros::NodeHandle&, const std::string&, NodeParams&)>;

template <class T>
Reader read_into(std::function<T&(NodeParams&)> target, const char* type_name) {
  return [target, type_name](const ros::NodeHandle& nh, const std::string& name, NodeParams& p) {
    T value{};
    if (!nh.getParam(name, value))
      throw InputError(fmt::format("parameter ~{}: expected {}", name, type_name));
    target(p) = value;
  };
}

/// A field of NodeParams.
template <class T>
Reader field(T NodeParams::*member, const char* type_name) {
  return read_into<T>([member](NodeParams& p) -> T& { return p.*member; }, type_name);
}

/// A field of the live run's settings.
template <class T>
Reader live(T pipeline::LiveSettings::*member, const char* type_name) {
  return read_into<T>([member](NodeParams& p) -> T& { return p.live.*member; }, type_name);
}

/// A double also accepts an integer value (`_image_rate_hz:=5`).
Reader number(double NodeParams::*member) {
  return [member](const ros::NodeHandle& nh, const std::string& name, NodeParams& p) {
    double d = 0.0;
    int i = 0;
    if (nh.getParam(name, d)) {
      p.*member = d;
    } else if (nh.getParam(name, i)) {
      p.*member = i;
    } else {
      throw InputError(fmt::format("parameter ~{}: expected a number", name));
    }
    if (!(p.*member >= 0.0))
      throw InputError(fmt::format("parameter ~{}: expected a non-negative number", name));
  };
}

const std::map<std::string, Reader>& readers() {
  static const std::map<std::string, Reader> r{
      {"config", live(&pipeline::LiveSettings::config, "a string (YAML file)")},
      {"calib", live(&pipeline::LiveSettings::calib, "a string (Kalibr folder or file)")},
      {"out", live(&pipeline::LiveSettings::out, "a string (folder)")},
      {"gt", live(&pipeline::LiveSettings::gt, "a string (TUM or EuRoC file)")},
      {"left_topic", live(&pipeline::LiveSettings::left_topic, "a string (topic)")},
      {"right_topic", live(&pipeline::LiveSettings::right_topic, "a string (topic)")},
      {"imu_topic", live(&pipeline::LiveSettings::imu_topic, "a string (topic)")},
      {"no_imu", live(&pipeline::LiveSettings::no_imu, "true or false")},
      {"serial", live(&pipeline::LiveSettings::serial, "true or false")},
      {"world_frame", field(&NodeParams::world_frame, "a string (frame id)")},
      {"body_frame", field(&NodeParams::body_frame, "a string (frame id)")},
      {"cam0_frame", field(&NodeParams::cam0_frame, "a string (frame id)")},
      {"cam1_frame", field(&NodeParams::cam1_frame, "a string (frame id)")},
      {"queue_size", field(&NodeParams::queue_size, "an integer")},
      {"imu_queue_size", field(&NodeParams::imu_queue_size, "an integer")},
      {"image_rate_hz", number(&NodeParams::image_rate_hz)},
      {"map_rate_hz", number(&NodeParams::map_rate_hz)},
      {"path_rate_hz", number(&NodeParams::path_rate_hz)},
      {"diagnostics_rate_hz", number(&NodeParams::diagnostics_rate_hz)},
      {"path_max_poses", field(&NodeParams::path_max_poses, "an integer")},
  };
  return r;
}

}  // namespace

NodeParams read_node_params(const ros::NodeHandle& private_nh) {
  const std::string prefix = private_nh.getNamespace() + "/";
  std::vector<std::string> names;
  if (!private_nh.getParamNames(names))
    throw InputError("cannot list the parameters (is the ROS master running?)");
  std::string known;
  for (const auto& [name, reader] : readers()) known += (known.empty() ? "" : ", ") + name;
  NodeParams p;
  for (const auto& full : names) {
    if (full.rfind(prefix, 0) != 0) continue;
    const std::string name = full.substr(prefix.size());
    const auto it = readers().find(name);
    if (it == readers().end())
      throw InputError(fmt::format("unknown parameter ~{} (known: {})", name, known));
    it->second(private_nh, name, p);
  }
  if (p.live.calib.empty())
    throw InputError("parameter ~calib is required (a Kalibr folder or camchain file)");
  if (p.queue_size < 1) throw InputError("parameter ~queue_size: expected a positive integer");
  if (p.imu_queue_size < 1)
    throw InputError("parameter ~imu_queue_size: expected a positive integer");
  if (p.path_max_poses < 2) throw InputError("parameter ~path_max_poses: expected an integer >= 2");
  return p;
}

}  // namespace aquaev::ros1
