#pragma once
/// \file Camera models (pinhole + radial-tangential, equidistant/Kannala-Brandt), the stereo rig
/// and per-pixel undistortion tables. See docs/conventions.md and docs/calibration.md.
///
/// Pixel convention: (u, v) with (0, 0) at the centre of the top-left pixel. A model maps a point
/// p_c in its camera frame (z forward, x right, y down) to a pixel; "normalized" coordinates are
/// (x/z, y/z) before distortion.
///
/// Validity: a distortion polynomial is only invertible up to the radius where it stops growing
/// (strong barrel radtan distortion folds back beyond it, so far off-axis points would land back
/// inside the image). Each model computes that radius at construction; project() rejects points
/// beyond it and unproject() rejects solutions beyond it. Invalid parameters throw InputError.

#include <cstddef>
#include <limits>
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
  /// Kalibr's distortion_model value: "radtan" or "equidistant".
  [[nodiscard]] virtual std::string distortion_model() const = 0;
  [[nodiscard]] virtual std::unique_ptr<CameraModel> clone() const = 0;

  /// Projects p_c to a pixel. Returns false when the point is not in front of the camera (z <= a
  /// small epsilon). When J is given it receives d(uv)/d(p_c).
  virtual bool project(const Eigen::Vector3d& p_c, Eigen::Vector2d& uv,
                       Eigen::Matrix<double, 2, 3>* J = nullptr) const = 0;

  /// Unit bearing of a pixel (iterative inverse of the distortion). Returns false when the
  /// inversion does not converge.
  virtual bool unproject(const Eigen::Vector2d& uv, Eigen::Vector3d& bearing) const = 0;

  /// Distorts normalized coordinates into distorted normalized coordinates; J: d(out)/d(in).
  virtual Eigen::Vector2d distort(const Eigen::Vector2d& xn,
                                  Eigen::Matrix2d* J = nullptr) const = 0;

  /// Largest normalized radius |x/z, y/z| (undistorted) the model accepts (may be +inf).
  [[nodiscard]] double max_normalized_radius() const { return max_radius_; }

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
  /// Throws InputError unless size and focal lengths are positive and everything is finite.
  void validate(const char* model, const std::vector<double>& coeffs) const;
  int width_, height_;
  double fx_, fy_, cx_, cy_;
  double max_radius_ = 0.0;
};

/// Pinhole with radial-tangential distortion (Kalibr "radtan", OpenCV k1 k2 p1 p2 [k3]).
class PinholeRadtan final : public CameraModel {
 public:
  /// coeffs = {k1, k2, p1, p2} or {k1, k2, p1, p2, k3}; empty means no distortion.
  PinholeRadtan(int width, int height, double fx, double fy, double cx, double cy,
                std::vector<double> coeffs = {});
  [[nodiscard]] std::string name() const override { return "pinhole-radtan"; }
  [[nodiscard]] std::string distortion_model() const override { return "radtan"; }
  [[nodiscard]] std::unique_ptr<CameraModel> clone() const override;
  bool project(const Eigen::Vector3d& p_c, Eigen::Vector2d& uv,
               Eigen::Matrix<double, 2, 3>* J = nullptr) const override;
  bool unproject(const Eigen::Vector2d& uv, Eigen::Vector3d& bearing) const override;
  Eigen::Vector2d distort(const Eigen::Vector2d& xn, Eigen::Matrix2d* J = nullptr) const override;
  [[nodiscard]] std::vector<double> distortion() const override;

 private:
  double k1_ = 0, k2_ = 0, p1_ = 0, p2_ = 0, k3_ = 0;
  bool has_k3_ = false;
  /// Distorted radius reached at max_radius_ (+inf when the polynomial never folds).
  double max_distorted_radius_ = std::numeric_limits<double>::infinity();
};

/// Equidistant fisheye (Kannala-Brandt; Kalibr "equidistant", OpenCV fisheye k1..k4).
class PinholeEquidistant final : public CameraModel {
 public:
  /// coeffs = {k1, k2, k3, k4}: theta_d = theta (1 + k1 theta^2 + k2 theta^4 + k3 theta^6 + k4
  /// theta^8).
  PinholeEquidistant(int width, int height, double fx, double fy, double cx, double cy,
                     std::vector<double> coeffs);
  [[nodiscard]] std::string name() const override { return "pinhole-equi"; }
  [[nodiscard]] std::string distortion_model() const override { return "equidistant"; }
  [[nodiscard]] std::unique_ptr<CameraModel> clone() const override;
  bool project(const Eigen::Vector3d& p_c, Eigen::Vector2d& uv,
               Eigen::Matrix<double, 2, 3>* J = nullptr) const override;
  bool unproject(const Eigen::Vector2d& uv, Eigen::Vector3d& bearing) const override;
  Eigen::Vector2d distort(const Eigen::Vector2d& xn, Eigen::Matrix2d* J = nullptr) const override;
  [[nodiscard]] std::vector<double> distortion() const override;

 private:
  [[nodiscard]] double dthd_dth(double th) const;
  double k1_ = 0, k2_ = 0, k3_ = 0, k4_ = 0;
  double max_theta_ = 0;  ///< polar angle where theta_d stops growing (<= pi/2)
};

/// Noise model of an IMU as in Kalibr's imu.yaml (continuous-time densities).
struct ImuNoise {
  double acc_noise_density = 2.0e-3;   ///< [m/s^2/sqrt(Hz)]
  double acc_random_walk = 3.0e-3;     ///< [m/s^3/sqrt(Hz)]
  double gyro_noise_density = 1.7e-4;  ///< [rad/s/sqrt(Hz)]
  double gyro_random_walk = 2.0e-5;    ///< [rad/s^2/sqrt(Hz)]
  double update_rate_hz = 1000.0;
  /// The same IMU with every density and random walk multiplied by factor (the back end's
  /// backend.imu.noise_scale).
  [[nodiscard]] ImuNoise scaled(double factor) const {
    ImuNoise n = *this;
    n.acc_noise_density *= factor;
    n.gyro_noise_density *= factor;
    n.acc_random_walk *= factor;
    n.gyro_random_walk *= factor;
    return n;
  }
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
  bool has_imu_noise = false;       ///< imu came from a file (else defaults)
  bool has_imu_extrinsics = false;  ///< T_b_cl came from a calibration (else identity)
  std::string left_topic, right_topic, imu_topic;

  /// Baseline length [m].
  [[nodiscard]] double baseline() const { return T_cr_cl.translation().norm(); }
  [[nodiscard]] Eigen::Isometry3d T_b_cr() const { return T_b_cl * T_cr_cl.inverse(); }
};

/// Builds a camera from Kalibr-style parameters: distortion_model "radtan", "equidistant" or
/// "none"; intrinsics {fu, fv, pu, pv}. Throws InputError for an unknown model or bad values.
std::unique_ptr<CameraModel> make_camera(const std::string& distortion_model, int width, int height,
                                         const std::vector<double>& intrinsics,
                                         const std::vector<double>& coeffs);

/// A per-pixel table of 2-D points, row-major, interleaved (x, y) floats: entry (col, row) is at
/// xy[2 * (row * width + col)]. NaN marks pixels without a valid value. The layout is that of a
/// CV_32FC2 matrix, so cv::Mat(height, width, CV_32FC2, xy.data()) wraps it for cv::remap.
struct PixelMap {
  int width = 0;
  int height = 0;
  std::vector<float> xy;

  [[nodiscard]] Eigen::Vector2f at(int col, int row) const {
    const auto i = 2 * (static_cast<std::size_t>(row) * static_cast<std::size_t>(width) +
                        static_cast<std::size_t>(col));
    return {xy[i], xy[i + 1]};
  }
  [[nodiscard]] bool valid(int col, int row) const { return at(col, row).allFinite(); }
};

/// Undistortion (and optionally rectification) map: for each pixel of an ideal pinhole image with
/// intrinsics K_new and size width x height, the pixel of `cam` that it samples. R_cam_new rotates
/// the new image's rays into `cam` (identity to undistort only, R_cam_rect to rectify). Entries
/// whose ray does not project into `cam` are NaN. Use it as cv::remap's map (INTER_LINEAR).
PixelMap make_undistort_map(const CameraModel& cam, const Eigen::Matrix3d& K_new, int width,
                            int height,
                            const Eigen::Matrix3d& R_cam_new = Eigen::Matrix3d::Identity());

/// Unprojection table: for each sensor pixel (col, row) of `cam`, its undistorted normalized
/// coordinates (x/z, y/z); NaN where the inversion fails. Undistorting an event is one lookup.
PixelMap make_unproject_table(const CameraModel& cam);

}  // namespace aquaev
