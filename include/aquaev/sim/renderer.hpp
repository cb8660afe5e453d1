#pragma once
/// \file Renders what one camera sees of the floor: per pixel a ray/floor intersection, the floor
/// albedo and caustics, and the underwater image formation (attenuation and backscatter), in log
/// intensity. See docs/simulator.md, "Image formation".

#include <cmath>
#include <cstdint>
#include <cstring>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "aquaev/core/camera.hpp"
#include "aquaev/sim/floor.hpp"
#include "aquaev/sim/scenario.hpp"

namespace aquaev::sim {

/// Where a ray o + lambda * r (world frame) meets the floor z = height(x, y); nullopt-like: returns
/// a negative lambda when the ray does not go down. r is scaled so that lambda is the camera depth.
double intersect_floor(const FloorScene& scene, const Eigen::Vector3d& o, const Eigen::Vector3d& r,
                       int iterations = 3);

/// Natural logarithm with |error| < 4e-6 (bit manipulation + degree-6 polynomial of log2 on the
/// mantissa); x must be a positive normal float.
inline float fast_log(float x) {
  std::uint32_t bits;
  std::memcpy(&bits, &x, sizeof bits);
  const int e = static_cast<int>((bits >> 23) & 0xFFu) - 127;
  bits = (bits & 0x7FFFFFu) | 0x3F800000u;
  float m;
  std::memcpy(&m, &bits, sizeof m);
  const float t = m - 1.0f;
  const float p =
      5.06032795e-06f +
      t * (1.44239559f + t * (-0.716987568f +
                              t * (0.453858205f +
                                   t * (-0.272355827f + t * (0.117906861f + t * -0.0248259844f)))));
  return (static_cast<float>(e) + p) * 0.693147181f;
}

/// Radiance reaching the camera from a floor point of albedo a at range d [m] under irradiance
/// factor c (caustics): L = light * (a c exp(-k d) + B (1 - exp(-k d))) + dark.
inline double underwater_radiance(const WaterOptions& w, double albedo, double caustic, double d) {
  const double att = std::exp(-w.attenuation_per_m * d);
  return w.light_level * (albedo * caustic * att + w.backscatter * (1.0 - att)) + w.dark_level;
}

/// One camera's renderer (rays precomputed from the camera model, distortion included).
class CameraRenderer {
 public:
  explicit CameraRenderer(const CameraModel& camera);

  /// Log radiance per pixel (row-major) at camera pose T_w_c and time t_s (caustics);
  /// depth_out (optional) receives the camera-frame depth z of each pixel's floor point.
  void render(const FloorScene& scene, const WaterOptions& water, const Eigen::Isometry3d& T_w_c,
              double t_s, std::vector<float>& log_out,
              std::vector<float>* depth_out = nullptr) const;

  [[nodiscard]] int width() const { return width_; }
  [[nodiscard]] int height() const { return height_; }
  /// Undistorted normalised coordinates (x/z, y/z) of each pixel.
  [[nodiscard]] const std::vector<Eigen::Vector2f>& rays() const { return rays_; }
  /// Largest x^2 + y^2 of the pixel rays (for the render-rate bound).
  [[nodiscard]] double max_radius_sq() const { return max_r2_; }
  /// Largest focal length [px].
  [[nodiscard]] double focal() const { return focal_; }

 private:
  int width_ = 0, height_ = 0;
  std::vector<Eigen::Vector2f> rays_;
  std::vector<float> ray_norm_;
  double max_r2_ = 0, focal_ = 0;
  // Depth and attenuation are smooth over the image: they are computed exactly on a coarse grid of
  // nodes (every kStride pixels) and interpolated bilinearly (error < 1e-4 px; docs/simulator.md).
  static constexpr int kStride = 8;
  int gw_ = 0, gh_ = 0;
  std::vector<Eigen::Vector2d> node_rays_;
  std::vector<float> node_norm_;
  std::vector<int> col_cell_, row_cell_;
  std::vector<float> col_w_, row_w_;
};

}  // namespace aquaev::sim
