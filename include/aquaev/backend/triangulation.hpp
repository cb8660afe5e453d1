#pragma once
/// \file Linear (SVD/DLT) stereo triangulation, its acceptance gates, and the
/// latest-observation-first choice of the observation that seeds a track's depth (paper Sec.
/// III-D.2, Eq. 20).

#include <cstddef>
#include <optional>
#include <span>

#include <Eigen/Core>

#include "aquaev/backend/options.hpp"
#include "aquaev/core/camera.hpp"
#include "aquaev/core/frame_tracks.hpp"

namespace aquaev::backend {

/// Two-view DLT: P1, P2 map reference-frame points to cameras 1 and 2 (3x4 [R|t]); x1, x2 are
/// undistorted normalized coordinates. Returns the point in the reference frame, or nothing when
/// the solution is at infinity / not finite.
std::optional<Eigen::Vector3d> triangulate_dlt(const Eigen::Matrix<double, 3, 4>& P1,
                                               const Eigen::Matrix<double, 3, 4>& P2,
                                               const Eigen::Vector2d& x1,
                                               const Eigen::Vector2d& x2);

/// A triangulated stereo observation with the figures its gates were tested on.
struct StereoPoint {
  Eigen::Vector3d p_cl = Eigen::Vector3d::Zero();  ///< point in the left camera [m]
  double reproj_px = 0.0;                          ///< max of the left/right reprojection errors
};

/// Triangulates one stereo observation (Eq. 20 with P_l = [I|0], P_r = T_cr_cl) and applies the
/// depth gate [z_min, z_max] (left and right camera z) and the reprojection gate (pixels, through
/// the camera models). Nothing when the observation has no right match or a gate fails.
/// `right_correction` (b, s): the back end's estimate of the right camera's correction
/// (StereoCalibOptions); the right observation is taken as (xn_right - (b, 0)) / (1 + s).
std::optional<StereoPoint> triangulate_stereo(
    const StereoRig& rig, const FeatureObservation& obs, const TriangulationOptions& options,
    const Eigen::Vector2d& right_correction = Eigen::Vector2d::Zero());

/// The observation that seeds a track's depth.
struct DepthSeed {
  std::size_t index = 0;  ///< into the history passed in (oldest first)
  StereoPoint point;
};

/// Chooses the observation that gives a track its depth. `history` holds the track's
/// observations in the window, oldest first. kLatestFirst walks newest -> oldest and returns the
/// first that triangulates inside the gates; kFirstOnly (ESIO) only tries the track's very first
/// observation (history[0] with age 0).
std::optional<DepthSeed> seed_depth(
    const StereoRig& rig, std::span<const FeatureObservation* const> history,
    const TriangulationOptions& options,
    const Eigen::Vector2d& right_correction = Eigen::Vector2d::Zero());

}  // namespace aquaev::backend
