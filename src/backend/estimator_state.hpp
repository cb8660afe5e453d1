#pragma once
/// \file The estimator's private state types (window frames, landmarks, visual factors), shared
/// by the files that implement Estimator: estimator.cpp (the per-frame flow), estimator_solve.cpp
/// (factors, the window solve, outliers), estimator_window.cpp (depths, marginalisation, frame
/// removal) and estimator_recovery.cpp (IMU alignment, failure detection, coasting, reset).

#include <cstdint>
#include <map>
#include <memory>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "aquaev/backend/estimator.hpp"
#include "aquaev/backend/so3.hpp"

namespace aquaev::backend {

struct Estimator::Frame {
  std::uint64_t id = 0;
  TimeNs t_ns = 0;
  double pose[kPoseSize] = {0, 0, 0, 0, 0, 0, 1};
  double sb[kSpeedBiasSize] = {0, 0, 0, 0, 0, 0, 0, 0, 0};
  std::unique_ptr<Preintegration> pre;  ///< from the previous window frame to this one
  bool keyframe = false;
  bool stationary = false;  ///< a held frame judged a stop: zero-velocity prior (ZuptOptions)
  std::map<std::uint64_t, FeatureObservation> obs;

  [[nodiscard]] Eigen::Isometry3d T_w_b() const {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() =
        Eigen::Quaterniond(pose[6], pose[3], pose[4], pose[5]).normalized().toRotationMatrix();
    T.translation() = Eigen::Vector3d(pose[0], pose[1], pose[2]);
    return T;
  }
  void set_T_w_b(const Eigen::Isometry3d& T) {
    const Eigen::Quaterniond q(T.linear());
    pose[0] = T.translation().x();
    pose[1] = T.translation().y();
    pose[2] = T.translation().z();
    pose[3] = q.x();
    pose[4] = q.y();
    pose[5] = q.z();
    pose[6] = q.w();
  }
  Eigen::Map<Eigen::Vector3d> v() { return Eigen::Map<Eigen::Vector3d>(sb); }
  Eigen::Map<Eigen::Vector3d> ba() { return Eigen::Map<Eigen::Vector3d>(sb + 3); }
  Eigen::Map<Eigen::Vector3d> bg() { return Eigen::Map<Eigen::Vector3d>(sb + 6); }
  [[nodiscard]] Eigen::Vector3d v() const { return Eigen::Vector3d(sb[0], sb[1], sb[2]); }
  [[nodiscard]] Eigen::Vector3d ba() const { return Eigen::Vector3d(sb[3], sb[4], sb[5]); }
  [[nodiscard]] Eigen::Vector3d bg() const { return Eigen::Vector3d(sb[6], sb[7], sb[8]); }
};

struct Estimator::Landmark {
  std::uint64_t id = 0;
  bool has_depth = false;
  std::uint64_t anchor = 0;  ///< frame id
  Eigen::Vector2d bearing = Eigen::Vector2d::Zero();
  double rho = 1.0;          ///< inverse depth in the anchor's left camera
  bool first_tried = false;  ///< first-only mode: the first observation was tried
  int total_obs = 0;
};

struct Estimator::VisualFactor {
  std::unique_ptr<ceres::CostFunction> cost;
  std::vector<double*> blocks;
  std::uint64_t landmark = 0;
  std::uint64_t frame = 0;  ///< id of the frame whose observation this is
};

/// The last solve's problem with what it refers to, kept for the covariance of the newest state
/// (it points into window frames and landmarks: freed before either changes).
struct Estimator::SolveProblem {
  PoseManifold manifold;
  /// Holds the entry of the right-camera correction that is not estimated (StereoCalibOptions).
  std::unique_ptr<ceres::Manifold> correction_manifold;
  std::unique_ptr<ceres::LossFunction> loss;
  std::vector<std::unique_ptr<ceres::CostFunction>> owned;
  std::vector<VisualFactor> vis;
  std::unique_ptr<ceres::Problem> problem;  ///< declared last: destroyed first
  bool motion_only = false;
};

/// Rotation from a to b as a rotation vector [rad].
inline Eigen::Vector3d rotation_error(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return so3::log(Eigen::Matrix3d(a.linear().transpose() * b.linear()));
}

}  // namespace aquaev::backend
