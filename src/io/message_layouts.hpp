#pragma once
/// \file Internal: the field order of the message types that ROS1 and CDR serialise alike (they
/// differ in how a field is stored: alignment, the header's seq, string terminators; not in which
/// fields come in which order). `R` is a bounds-checked cursor with header(), str(), vec3(),
/// quat() and skip_f64(n) (ros_messages.cpp's Reader, cdr.cpp's Cursor); `W` a writer with
/// f64(double) (their Writers); headers are written by the caller (ROS1's has a seq).

#include "aquaev/core/types.hpp"

namespace aquaev::io::detail {

/// sensor_msgs/Imu: header, orientation + covariance, angular_velocity + covariance,
/// linear_acceleration + covariance.
template <class R>
ImuSample read_imu(R& r) {
  ImuSample s;
  s.t_ns = r.header().stamp_ns;
  r.skip_f64(4 + 9);  // orientation + covariance
  s.gyro = r.vec3();
  r.skip_f64(9);
  s.acc = r.vec3();
  r.skip_f64(9);
  return s;
}

/// geometry_msgs/PoseStamped: header, position, orientation.
template <class R>
PoseStamped read_pose_stamped(R& r) {
  PoseStamped p;
  p.t_ns = r.header().stamp_ns;
  p.p_w_b = r.vec3();
  p.q_w_b = r.quat();
  return p;
}

/// geometry_msgs/TransformStamped: header, child_frame_id, translation, rotation.
template <class R>
PoseStamped read_transform_stamped(R& r) {
  PoseStamped p;
  p.t_ns = r.header().stamp_ns;
  (void)r.str();  // child_frame_id
  p.p_w_b = r.vec3();
  p.q_w_b = r.quat();
  return p;
}

/// nav_msgs/Odometry: header, child_frame_id, pose (+ covariance), twist (+ covariance).
template <class R>
PoseStamped read_odometry(R& r) {
  PoseStamped p;
  p.t_ns = r.header().stamp_ns;
  (void)r.str();  // child_frame_id
  p.p_w_b = r.vec3();
  p.q_w_b = r.quat();
  r.skip_f64(36 + 6 + 36);  // pose covariance, twist, twist covariance
  return p;
}

template <class W>
void write_vec3(W& w, const Eigen::Vector3d& v) {
  w.f64(v.x());
  w.f64(v.y());
  w.f64(v.z());
}

template <class W>
void write_quat(W& w, const Eigen::Quaterniond& q) {
  w.f64(q.x());
  w.f64(q.y());
  w.f64(q.z());
  w.f64(q.w());
}

/// sensor_msgs/Imu after the header; orientation unknown (covariance[0] = -1, REP 145).
template <class W>
void write_imu_body(W& w, const ImuSample& s) {
  write_quat(w, Eigen::Quaterniond::Identity());
  w.f64(-1.0);
  for (int i = 1; i < 9; ++i) w.f64(0.0);
  write_vec3(w, s.gyro);
  for (int i = 0; i < 9; ++i) w.f64(0.0);
  write_vec3(w, s.acc);
  for (int i = 0; i < 9; ++i) w.f64(0.0);
}

/// geometry_msgs/PoseStamped after the header.
template <class W>
void write_pose_body(W& w, const PoseStamped& p) {
  write_vec3(w, p.p_w_b);
  write_quat(w, p.q_w_b);
}

}  // namespace aquaev::io::detail
