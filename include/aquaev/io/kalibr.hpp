#pragma once
/// \file Reads and writes Kalibr calibration files: camchain-imucam.yaml (two pinhole cameras with
/// radtan or equidistant distortion, camera-IMU extrinsics, stereo extrinsics, time shift) and
/// imu.yaml (continuous-time IMU noise densities). See docs/calibration.md.
///
/// Directions (Kalibr's own): cam<i>.T_cam_imu maps IMU-frame points into camera i, so
/// StereoRig::T_b_cl = inverse(cam0.T_cam_imu); cam1.T_cn_cnm1 maps cam0 points into cam1, so
/// StereoRig::T_cr_cl = cam1.T_cn_cnm1. timeshift_cam_imu: t_imu = t_cam + timeshift.

#include <string>

#include "aquaev/core/camera.hpp"
#include "aquaev/core/params.hpp"

namespace aquaev::io {

/// Tolerances used when a calibration is checked on loading.
struct KalibrTolerances {
  /// max |R^T R - I| entry of every rotation block (Kalibr prints 8 significant digits).
  double orthonormality = 1e-5;
  /// T_cn_cnm1 vs T_cam1_imu * inverse(T_cam0_imu): largest allowed rotation difference [rad].
  double stereo_rotation_rad = 1e-3;
  /// ... and translation difference [m].
  double stereo_translation_m = 1e-3;

  template <class V>
  void visit(V& v) {
    v("orthonormality", orthonormality, params::positive());
    v("stereo_rotation_rad", stereo_rotation_rad, params::positive());
    v("stereo_translation_m", stereo_translation_m, params::positive());
  }
  friend bool operator==(const KalibrTolerances&, const KalibrTolerances&) = default;
};

/// Loads a stereo rig from a Kalibr camchain(-imucam) YAML file and, when imu_yaml is not empty,
/// the IMU noise from a Kalibr imu.yaml. When `camchain_or_dir` is a directory this behaves as
/// load_kalibr_dir (and `imu_yaml` overrides the IMU file found there). Every problem (missing
/// file or key, unsupported model, wrong list size, non-orthonormal rotation, inconsistent stereo
/// extrinsics) is an InputError naming the file and key.
StereoRig load_kalibr(const std::string& camchain_or_dir, const std::string& imu_yaml = "",
                      const KalibrTolerances& tol = {});

/// Finds the calibration in a folder: camchain-imucam.yaml, else a single *camchain-imucam*.yaml,
/// else a single *camchain*.yaml; and imu.yaml, else a single *imu*.yaml that is not a camchain
/// (optional: without one the rig keeps the default ImuNoise and has_imu_noise = false).
StereoRig load_kalibr_dir(const std::string& directory, const KalibrTolerances& tol = {});

/// Reads only a Kalibr imu.yaml (flat keys, or nested under imu0 as in Kalibr's result files).
/// `rostopic` receives the topic when given.
ImuNoise load_kalibr_imu(const std::string& imu_yaml, std::string* rostopic = nullptr);

/// Writes the rig as a Kalibr camchain-imucam.yaml (cam0 = left, cam1 = right), with full double
/// precision so that load_kalibr reads back the same rig.
void write_kalibr_camchain(const std::string& path, const StereoRig& rig);

/// Writes a Kalibr imu.yaml (the flat form kalibr_calibrate_imu_camera takes as input).
void write_kalibr_imu(const std::string& path, const ImuNoise& imu, const std::string& rostopic);

}  // namespace aquaev::io
