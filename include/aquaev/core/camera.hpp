#pragma once
/// \file Camera models (pinhole + radial-tangential, equidistant/Kannala-Brandt) and the stereo rig.
///
/// Pixel convention: (u, v) with (0, 0) at the centre of the top-left pixel. A model maps a point
/// p_c in its camera frame (z forward, x right, y down) to a pixel; "normalized" coordinates are
/// (x/z, y/z) before distortion.

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "aquaev/core/types.hpp"

namespace aquaev {

/// A calibrated camera: intrinsics, distortion and image size.
class CameraModel {
 public:
  virtual ~CameraModel() = default;

  /// Model name as Kalibr spells it: "pinhole-radtan" or "pinhole-equi".
  [[nodiscard]] virtual std::string name() const = 0;
  [[nodiscard]] virtual std::unique_ptr<CameraModel> clone() const = 0;

  /// Projects p_c to a pixel. Returns false when the point is not in front of the camera (z <= a
  /// small epsilon). When J is given it receives d(uv)/d(p_c).
  virtual bool project(const Eigen::Vector3d& p_c, Eigen::Vector2d& uv,
                       Eigen::Matrix<double, 2, 3>* J = nullptr) const = 0;

  /// Unit bearing of a pixel (iterative inverse of the distortion). Returns false when the
  /// inversion does not converge.
  virtual bool unproject(const Eigen::Vector2d& uv, Eigen::Vector3d& bearing) const = 0;

  /// Distorts normalized coordinates into distorted normalized coordinates; J: d(out)/d(in).
  virtual Eigen::Vector2d distort(const Eigen::Vector2d& xn, Eigen::Matrix2d* J = nullptr) const = 0;

  /// Undistorted normalized coordinates (x/z, y/z) of a pixel; false when inversion fails.
  bool undistort(const Eigen::Vector2d& uv, Eigen::Vector2d& xn) const;

  /// Undistorted pixel: the pixel an ideal pinhole camera with the same K would see.
  bool undistort_pixel(const Eigen::Vector2d& uv, Eigen::Vector2d& uv_undistorted) const;

  [[nodiscard]] bool in_image(const Eigen::Vector2d& uv, double border = 0.0) const {
    return uv.x() >= border && uv.y() >= border && uv.x() <= width_ - 1 - border &&
           uv.y() <= height_ - 1 - border;
  }

  [[nodiscard]] int width() const { return width_; }
  [[nodiscard]] int height() const { return height_; }
  [[nodiscard]] double fx() const { return fx_; }
  [[nodiscard]] double fy() const { return fy_; }
  [[nodiscard]] double cx() const { return cx_; }
  [[nodiscard]] double cy() const { return cy_; }
  /// Intrinsics as Kalibr lists them: [fu, fv, pu, pv].
  [[nodiscard]] std::vector<double> intrinsics() const { return {fx_, fy_, cx_, cy_}; }
  /// Distortion coefficients as Kalibr lists them.
  [[nodiscard]] virtual std::vector<double> distortion() const = 0;
  /// The pinhole matrix K.
  [[nodiscard]] Eigen::Matrix3d K() const;

 protected:
  CameraModel(int width, int height, double fx, double fy, double cx, double cy)
      : width_(width), height_(height), fx_(fx), fy_(fy), cx_(cx), cy_(cy) {}
  int width_, height_;
  double fx_, fy_, cx_, cy_;
};

/// Pinhole with radial-tangential distortion (Kalibr "radtan", OpenCV k1 k2 p1 p2 [k3]).
class PinholeRadtan final : public CameraModel {
 public:
  /// coeffs = {k1, k2, p1, p2} or {k1, k2, p1, p2, k3}; empty means no distortion.
  PinholeRadtan(int width, int height, double fx, double fy, double cx, double cy,
                std::vector<double> coeffs = {});
  [[nodiscard]] std::string name() const override { return "pinhole-radtan"; }
  [[nodiscard]] std::unique_ptr<CameraModel> clone() const override;
  bool project(const Eigen::Vector3d& p_c, Eigen::Vector2d& uv,
               Eigen::Matrix<double, 2, 3>* J = nullptr) const override;
  bool unproject(const Eigen::Vector2d& uv, Eigen::Vector3d& bearing) const override;
  Eigen::Vector2d distort(const Eigen::Vector2d& xn, Eigen::Matrix2d* J = nullptr) const override;
  [[nodiscard]] std::vector<double> distortion() const override;

 private:
  double k1_ = 0, k2_ = 0, p1_ = 0, p2_ = 0, k3_ = 0;
  bool has_k3_ = false;
};

/// Equidistant fisheye (Kannala-Brandt; Kalibr "equidistant", OpenCV fisheye k1..k4).
class PinholeEquidistant final : public CameraModel {
 public:
  PinholeEquidistant(int width, int height, double fx, double fy, double cx, double cy,
                     std::vector<double> coeffs);
  [[nodiscard]] std::string name() const override { return "pinhole-equi"; }
  [[nodiscard]] std::unique_ptr<CameraModel> clone() const override;
  bool project(const Eigen::Vector3d& p_c, Eigen::Vector2d& uv,
               Eigen::Matrix<double, 2, 3>* J = nullptr) const override;
  bool unproject(const Eigen::Vector2d& uv, Eigen::Vector3d& bearing) const override;
  Eigen::Vector2d distort(const Eigen::Vector2d& xn, Eigen::Matrix2d* J = nullptr) const override;
  [[nodiscard]] std::vector<double> distortion() const override;

 private:
  double k1_ = 0, k2_ = 0, k3_ = 0, k4_ = 0;
};

/// Noise model of an IMU as in Kalibr's imu.yaml (continuous-time densities).
struct ImuNoise {
  double acc_noise_density = 2.0e-3;   ///< [m/s^2/sqrt(Hz)]
  double acc_random_walk = 3.0e-3;     ///< [m/s^3/sqrt(Hz)]
  double gyro_noise_density = 1.7e-4;  ///< [rad/s/sqrt(Hz)]
  double gyro_random_walk = 2.0e-5;    ///< [rad/s^2/sqrt(Hz)]
  double update_rate_hz = 1000.0;
  friend bool operator==(const ImuNoise&, const ImuNoise&) = default;
};

/// Two cameras and an IMU. T_cr_cl maps left-camera points into the right camera; T_b_cl maps
/// left-camera points into the body (IMU) frame.
struct StereoRig {
  std::shared_ptr<const CameraModel> left;
  std::shared_ptr<const CameraModel> right;
  Eigen::Isometry3d T_cr_cl = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_b_cl = Eigen::Isometry3d::Identity();
  /// t_imu = t_cam + time_offset_ns (Kalibr's timeshift_cam_imu of cam0).
  TimeNs time_offset_ns = 0;
  ImuNoise imu;
  bool has_imu_noise = false;  ///< imu came from a file (else defaults)
  std::string left_topic, right_topic, imu_topic;

  /// Baseline length [m].
  [[nodiscard]] double baseline() const { return T_cr_cl.translation().norm(); }
  [[nodiscard]] Eigen::Isometry3d T_b_cr() const { return T_b_cl * T_cr_cl.inverse(); }
};

}  // namespace aquaev
