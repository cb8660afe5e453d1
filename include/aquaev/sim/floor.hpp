#pragma once
/// \file The pool floor: a procedurally generated albedo texture (sand, cobbles, corals, boards, a
/// white cloth, pool tiles), a gentle relief and moving caustics. World frame: z up, floor near z =
/// 0.

#include <cstdint>
#include <vector>

#include "aquaev/sim/scenario.hpp"

namespace aquaev::sim {

/// Materials of the floor regions (stored per texel in material_map()).
enum class Material : std::uint8_t { kSand, kCobble, kCoral, kCloth, kBoard, kTiles };

/// Precomputed floor textures, sampled bilinearly.
class FloorScene {
 public:
  FloorScene(const SceneOptions& scene, const WaterOptions& water, std::uint64_t seed);

  /// Linear albedo in [0, 1] at world (x, y); bilinear; clamps outside the texture.
  [[nodiscard]] float albedo(double x, double y) const {
    return bilinear(albedo_, size_, (x - origin_) * inv_texel_, (y - origin_) * inv_texel_);
  }
  /// Floor height [m] at world (x, y) (0 when relief is off).
  [[nodiscard]] float height(double x, double y) const {
    if (!has_relief_) return 0.0f;
    return bilinear(height_, hsize_, (x - origin_) * inv_hcell_, (y - origin_) * inv_hcell_);
  }
  /// Caustic irradiance factor (mean about 1) at world (x, y) and time t [s].
  [[nodiscard]] float caustic(double x, double y, double t) const;

  [[nodiscard]] bool has_relief() const { return has_relief_; }
  [[nodiscard]] bool has_caustics() const { return caustic_amplitude_ > 0.0f; }
  [[nodiscard]] double relief_amplitude() const { return relief_amplitude_; }
  [[nodiscard]] int texture_size() const { return size_; }
  [[nodiscard]] double texel_m() const { return texel_; }
  [[nodiscard]] double origin_m() const { return origin_; }  ///< world x = y of texel (0, 0)
  [[nodiscard]] const std::vector<float>& albedo_texture() const { return albedo_; }
  [[nodiscard]] const std::vector<Material>& material_map() const { return material_; }
  /// Material at world (x, y).
  [[nodiscard]] Material material(double x, double y) const;

 private:
  static float bilinear(const std::vector<float>& img, int n, double fx, double fy) {
    if (fx < 0) fx = 0;
    if (fy < 0) fy = 0;
    if (fx > n - 1.001) fx = n - 1.001;
    if (fy > n - 1.001) fy = n - 1.001;
    const int ix = static_cast<int>(fx), iy = static_cast<int>(fy);
    const float ax = static_cast<float>(fx - ix), ay = static_cast<float>(fy - iy);
    const float* p = img.data() + static_cast<std::size_t>(iy) * n + ix;
    const float top = p[0] + ax * (p[1] - p[0]);
    const float bot = p[n] + ax * (p[n + 1] - p[n]);
    return top + ay * (bot - top);
  }
  void generate_albedo(const SceneOptions& o, std::uint64_t seed);
  void generate_relief(const SceneOptions& o, std::uint64_t seed);
  void generate_caustics(std::uint64_t seed);

  int size_ = 0;
  double texel_ = 0, inv_texel_ = 0, origin_ = 0;
  std::vector<float> albedo_;
  std::vector<Material> material_;
  bool has_relief_ = false;
  double relief_amplitude_ = 0;
  int hsize_ = 0;
  double inv_hcell_ = 0;
  std::vector<float> height_;
  // Caustics: one tileable pattern (kCausticN^2), two layers drifting in different directions.
  static constexpr int kCausticN = 256;
  std::vector<float> caustic_;
  float caustic_amplitude_ = 0, caustic_mean_ = 0, caustic_gain_ = 0;
  double caustic_scale_ = 1, caustic_speed_ = 0;
  double cdir1_[2] = {1, 0}, cdir2_[2] = {0, 1};

  friend class CameraRenderer;
};

}  // namespace aquaev::sim
