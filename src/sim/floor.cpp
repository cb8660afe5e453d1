#include "aquaev/sim/floor.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <thread>

#include "aquaev/sim/random.hpp"

namespace aquaev::sim {

namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;

/// Hash of a lattice point to [0, 1).
double lattice(std::int64_t ix, std::int64_t iy, std::uint64_t seed) {
  const std::uint64_t h =
      splitmix64(seed ^ splitmix64(static_cast<std::uint64_t>(ix) * 0x9E3779B1ULL +
                                   static_cast<std::uint64_t>(iy)));
  return static_cast<double>(h >> 11) * 0x1.0p-53;
}

/// Smooth value noise in [-1, 1] with lattice spacing 1.
double value_noise(double x, double y, std::uint64_t seed) {
  const double fx = std::floor(x), fy = std::floor(y);
  const auto ix = static_cast<std::int64_t>(fx), iy = static_cast<std::int64_t>(fy);
  double tx = x - fx, ty = y - fy;
  tx = tx * tx * (3 - 2 * tx);
  ty = ty * ty * (3 - 2 * ty);
  const double a = lattice(ix, iy, seed), b = lattice(ix + 1, iy, seed);
  const double c = lattice(ix, iy + 1, seed), d = lattice(ix + 1, iy + 1, seed);
  const double top = a + tx * (b - a), bot = c + tx * (d - c);
  return 2.0 * (top + ty * (bot - top)) - 1.0;
}

/// Nearest and second-nearest feature distance of a jittered-grid Voronoi diagram (cell size 1).
struct Voronoi {
  double f1 = 1e9, f2 = 1e9;
  std::int64_t cx = 0, cy = 0;  ///< cell of the nearest feature point
};
Voronoi voronoi(double x, double y, std::uint64_t seed) {
  Voronoi v;
  const auto ix = static_cast<std::int64_t>(std::floor(x));
  const auto iy = static_cast<std::int64_t>(std::floor(y));
  for (std::int64_t j = iy - 1; j <= iy + 1; ++j) {
    for (std::int64_t i = ix - 1; i <= ix + 1; ++i) {
      const double px = static_cast<double>(i) + 0.1 + 0.8 * lattice(i, j, seed);
      const double py = static_cast<double>(j) + 0.1 + 0.8 * lattice(i, j, seed ^ 0x55AA);
      const double d = (px - x) * (px - x) + (py - y) * (py - y);  // squared until the end
      if (d < v.f1) {
        v.f2 = v.f1;
        v.f1 = d;
        v.cx = i;
        v.cy = j;
      } else if (d < v.f2) {
        v.f2 = d;
      }
    }
  }
  v.f1 = std::sqrt(v.f1);
  v.f2 = std::sqrt(v.f2);
  return v;
}

double smoothstep(double e0, double e1, double x) {
  const double t = std::clamp((x - e0) / (e1 - e0), 0.0, 1.0);
  return t * t * (3 - 2 * t);
}

/// A board lying on the floor: a rotated rectangle with a checker or tag pattern.
struct Board {
  double x0, y0, angle;  ///< centre and orientation
  double half_w, half_h;
  bool checker;
  std::uint64_t bits_seed;
};

/// Albedo of a board at local coordinates (u, v) from its centre; <0 when outside.
double board_albedo(const Board& b, double u, double v) {
  if (std::abs(u) > b.half_w || std::abs(v) > b.half_h) return -1.0;
  constexpr double kBlack = 0.06, kWhite = 0.85, kMargin = 0.03;
  const double lu = u + b.half_w - kMargin, lv = v + b.half_h - kMargin;
  if (lu < 0 || lv < 0 || lu > 2 * (b.half_w - kMargin) || lv > 2 * (b.half_h - kMargin)) {
    return kWhite;
  }
  if (b.checker) {
    constexpr double kSquare = 0.06;
    const auto i = static_cast<std::int64_t>(lu / kSquare),
               j = static_cast<std::int64_t>(lv / kSquare);
    return ((i + j) % 2 == 0) ? kBlack : kWhite;
  }
  // Tags: 0.1 m tags (8 x 8 cells: black border, 6 x 6 random bits) with 0.025 m white gaps.
  constexpr double kTag = 0.1, kGap = 0.025;
  const double pu = std::fmod(lu, kTag + kGap), pv = std::fmod(lv, kTag + kGap);
  if (pu > kTag || pv > kTag) return kWhite;
  const auto tu = static_cast<std::int64_t>(lu / (kTag + kGap));
  const auto tv = static_cast<std::int64_t>(lv / (kTag + kGap));
  const int cu = std::min(7, static_cast<int>(pu / (kTag / 8))),
            cv = std::min(7, static_cast<int>(pv / (kTag / 8)));
  if (cu == 0 || cv == 0 || cu == 7 || cv == 7) return kBlack;
  const double bit = lattice(tu * 64 + cu, tv * 64 + cv, b.bits_seed);
  return bit < 0.5 ? kBlack : kWhite;
}

}  // namespace

FloorScene::FloorScene(const SceneOptions& scene, const WaterOptions& water, std::uint64_t seed) {
  size_ = scene.texture_px;
  texel_ = scene.texel_m;
  inv_texel_ = 1.0 / texel_;
  origin_ = -0.5 * size_ * texel_;
  generate_albedo(scene, derive_seed(seed, 0xA1));
  generate_relief(scene, derive_seed(seed, 0xA2));
  caustic_amplitude_ = static_cast<float>(water.caustic_amplitude);
  caustic_scale_ = water.caustic_scale_m;
  caustic_speed_ = water.caustic_speed_mps;
  generate_caustics(derive_seed(seed, 0xA3));
}

Material FloorScene::material(double x, double y) const {
  const auto i =
      std::clamp(static_cast<int>(std::lround((x - origin_) * inv_texel_)), 0, size_ - 1);
  const auto j =
      std::clamp(static_cast<int>(std::lround((y - origin_) * inv_texel_)), 0, size_ - 1);
  return material_[static_cast<std::size_t>(j) * size_ + i];
}

void FloorScene::generate_albedo(const SceneOptions& o, std::uint64_t seed) {
  Rng rng(seed);
  // Boards at random places inside the pool.
  std::vector<Board> boards;
  const double place = std::max(0.0, o.pool_half_m - 0.5);
  for (int k = 0; k < o.checkerboards + o.tag_boards; ++k) {
    Board b{};
    b.checker = k < o.checkerboards;
    b.x0 = rng.uniform(-place, place);
    b.y0 = rng.uniform(-place, place);
    b.angle = rng.uniform(0.0, std::numbers::pi);
    b.half_w = b.checker ? 0.5 * (9 * 0.06) + 0.03 : 0.5 * (4 * 0.125 - 0.025) + 0.03;
    b.half_h = b.checker ? 0.5 * (7 * 0.06) + 0.03 : 0.5 * (3 * 0.125 - 0.025) + 0.03;
    b.bits_seed = rng.next();
    boards.push_back(b);
  }
  const double psum = std::max(1e-12, o.p_sand + o.p_cobble + o.p_coral + o.p_cloth);
  const double c1 = o.p_sand / psum, c2 = c1 + o.p_cobble / psum, c3 = c2 + o.p_coral / psum;
  const std::uint64_t s_region = rng.next(), s_sand = rng.next(), s_cob = rng.next(),
                      s_cor = rng.next(), s_cloth = rng.next(), s_tile = rng.next();
  const double ripple_angle = rng.uniform(0.0, std::numbers::pi);
  const double rc = std::cos(ripple_angle), rs = std::sin(ripple_angle);

  auto texel = [&](double x, double y, Material& mat) -> double {
    for (const auto& b : boards) {
      const double dx = x - b.x0, dy = y - b.y0;
      const double ca = std::cos(b.angle), sa = std::sin(b.angle);
      const double a = board_albedo(b, ca * dx + sa * dy, -sa * dx + ca * dy);
      if (a >= 0) {
        mat = Material::kBoard;
        return a;
      }
    }
    if (std::abs(x) > o.pool_half_m || std::abs(y) > o.pool_half_m) {
      mat = Material::kTiles;
      constexpr double kTile = 0.12, kGrout = 0.006;
      const double tx = std::fmod(std::abs(x), kTile), ty = std::fmod(std::abs(y), kTile);
      const bool grout = tx < kGrout || ty < kGrout;
      return (grout ? 0.35 : 0.62) + 0.02 * value_noise(x / 0.01, y / 0.01, s_tile);
    }
    const Voronoi region = voronoi(x / o.region_m, y / o.region_m, s_region);
    const double pick = lattice(region.cx, region.cy, s_region ^ 0xC0FFEE);
    if (pick < c1) {
      mat = Material::kSand;
      const double ripple = std::sin(kTwoPi * (rc * x + rs * y) / 0.07 +
                                     1.5 * value_noise(x / 0.3, y / 0.3, s_sand ^ 7));
      return 0.55 + 0.08 * value_noise(x / 0.2, y / 0.2, s_sand) +
             0.06 * value_noise(x / 0.05, y / 0.05, s_sand ^ 1) +
             0.08 * value_noise(x / 0.015, y / 0.015, s_sand ^ 2) +
             0.05 * value_noise(x / 0.006, y / 0.006, s_sand ^ 3) + 0.04 * ripple;
    }
    if (pick < c2) {
      mat = Material::kCobble;
      const Voronoi v = voronoi(x / o.cobble_size_m, y / o.cobble_size_m, s_cob);
      const double base = 0.2 + 0.55 * lattice(v.cx, v.cy, s_cob ^ 3);
      const double edge = smoothstep(0.0, 0.15, v.f2 - v.f1);
      const double dome = 1.0 - 0.35 * v.f1 * v.f1;
      return 0.12 + (base * dome - 0.12) * edge +
             0.05 * value_noise(x / 0.006, y / 0.006, s_cob ^ 5);
    }
    if (pick < c3) {
      mat = Material::kCoral;
      const double P = o.coral_period_m;
      const double lx = std::fmod(x, P), ly = std::fmod(y, P);
      const double qx = (lx < 0 ? lx + P : lx) - 0.5 * P, qy = (ly < 0 ? ly + P : ly) - 0.5 * P;
      const double r = std::hypot(qx, qy) / P;
      const double blob = std::exp(-(r / 0.28) * (r / 0.28));
      const double ring = std::cos(kTwoPi * r / 0.35) * std::exp(-(r / 0.5) * (r / 0.5));
      return 0.25 + 0.45 * blob + 0.12 * ring + 0.08 * value_noise(x / 0.4, y / 0.4, s_cor) +
             0.03 * value_noise(x / 0.006, y / 0.006, s_cor ^ 9);
    }
    mat = Material::kCloth;
    return 0.92 + 0.012 * value_noise(x / 0.15, y / 0.15, s_cloth);
  };

  const std::size_t n = static_cast<std::size_t>(size_) * size_;
  std::vector<float> raw(n);
  material_.assign(n, Material::kSand);
  auto rows = [&](int j0, int j1) {
    for (int j = j0; j < j1; ++j) {
      const double y = origin_ + j * texel_;
      for (int i = 0; i < size_; ++i) {
        const double x = origin_ + i * texel_;
        Material m = Material::kSand;
        const double a = texel(x, y, m);
        const std::size_t k = static_cast<std::size_t>(j) * size_ + i;
        raw[k] = static_cast<float>(std::clamp(a, 0.02, 1.0));
        material_[k] = m;
      }
    }
  };
  // Two workers over disjoint rows: the result does not depend on the split.
  std::thread worker(rows, 0, size_ / 2);
  rows(size_ / 2, size_);
  worker.join();

  // Band-limit with a 3x3 binomial filter (less aliasing when a pixel covers ~2 texels).
  albedo_.assign(n, 0.0f);
  for (int j = 0; j < size_; ++j) {
    for (int i = 0; i < size_; ++i) {
      float acc = 0, wsum = 0;
      for (int dj = -1; dj <= 1; ++dj) {
        for (int di = -1; di <= 1; ++di) {
          const int jj = j + dj, ii = i + di;
          if (jj < 0 || ii < 0 || jj >= size_ || ii >= size_) continue;
          const float w = static_cast<float>((2 - std::abs(di)) * (2 - std::abs(dj)));
          acc += w * raw[static_cast<std::size_t>(jj) * size_ + ii];
          wsum += w;
        }
      }
      albedo_[static_cast<std::size_t>(j) * size_ + i] = acc / wsum;
    }
  }
}

void FloorScene::generate_relief(const SceneOptions& o, std::uint64_t seed) {
  has_relief_ = o.relief_m > 0;
  relief_amplitude_ = o.relief_m;
  if (!has_relief_) return;
  Rng rng(seed);
  hsize_ = 256;
  const double extent = size_ * texel_;
  inv_hcell_ = (hsize_ - 1) / extent;
  struct Wave {
    double kx, ky, phi, a;
  };
  std::vector<Wave> waves;
  const double scales[3] = {1.0, 1.37, 0.71};
  for (double s : scales) {
    const double ang = rng.uniform(0.0, kTwoPi);
    const double k = kTwoPi / (o.relief_wavelength_m * s);
    waves.push_back(
        {k * std::cos(ang), k * std::sin(ang), rng.uniform(0.0, kTwoPi), o.relief_m / 3});
  }
  height_.resize(static_cast<std::size_t>(hsize_) * hsize_);
  for (int j = 0; j < hsize_; ++j) {
    for (int i = 0; i < hsize_; ++i) {
      const double x = origin_ + i / inv_hcell_, y = origin_ + j / inv_hcell_;
      double h = 0;
      for (const auto& w : waves) h += w.a * std::sin(w.kx * x + w.ky * y + w.phi);
      height_[static_cast<std::size_t>(j) * hsize_ + i] = static_cast<float>(h);
    }
  }
}

void FloorScene::generate_caustics(std::uint64_t seed) {
  Rng rng(seed);
  // Tileable sum of plane waves with integer wave numbers; a ridge (1-|n|)^4 gives the bright net.
  struct Wave {
    int m, n;
    double phi;
  };
  std::vector<Wave> waves;
  const int wn[6][2] = {{2, 1}, {-1, 3}, {3, -2}, {1, 2}, {-3, -1}, {2, -3}};
  for (const auto& w : wn) waves.push_back({w[0], w[1], rng.uniform(0.0, kTwoPi)});
  caustic_.resize(static_cast<std::size_t>(kCausticN) * kCausticN);
  double sum = 0;
  for (int j = 0; j < kCausticN; ++j) {
    for (int i = 0; i < kCausticN; ++i) {
      const double x = static_cast<double>(i) / kCausticN, y = static_cast<double>(j) / kCausticN;
      double s = 0;
      for (const auto& w : waves) s += std::cos(kTwoPi * (w.m * x + w.n * y) + w.phi);
      s /= static_cast<double>(waves.size()) * 0.5;
      const double ridge = std::pow(std::max(0.0, 1.0 - std::abs(s)), 4.0);
      caustic_[static_cast<std::size_t>(j) * kCausticN + i] = static_cast<float>(ridge);
      sum += ridge;
    }
  }
  caustic_mean_ = static_cast<float>(sum / caustic_.size());
  caustic_gain_ = caustic_mean_ > 0 ? 1.0f / caustic_mean_ : 0.0f;
  const double a1 = rng.uniform(0.0, kTwoPi), a2 = a1 + 2.2;
  cdir1_[0] = std::cos(a1);
  cdir1_[1] = std::sin(a1);
  cdir2_[0] = std::cos(a2);
  cdir2_[1] = std::sin(a2);
}

float FloorScene::caustic(double x, double y, double t) const {
  if (caustic_amplitude_ <= 0) return 1.0f;
  auto tile = [&](double u, double v) {
    u -= std::floor(u);
    v -= std::floor(v);
    const double fx = u * kCausticN, fy = v * kCausticN;
    const int ix = static_cast<int>(fx) & (kCausticN - 1),
              iy = static_cast<int>(fy) & (kCausticN - 1);
    const int ix1 = (ix + 1) & (kCausticN - 1), iy1 = (iy + 1) & (kCausticN - 1);
    const float ax = static_cast<float>(fx - std::floor(fx)),
                ay = static_cast<float>(fy - std::floor(fy));
    const float* c = caustic_.data();
    const float top =
        c[iy * kCausticN + ix] + ax * (c[iy * kCausticN + ix1] - c[iy * kCausticN + ix]);
    const float bot =
        c[iy1 * kCausticN + ix] + ax * (c[iy1 * kCausticN + ix1] - c[iy1 * kCausticN + ix]);
    return top + ay * (bot - top);
  };
  const double d = caustic_speed_ * t;
  const double s1 = 1.0 / caustic_scale_, s2 = 1.0 / (0.77 * caustic_scale_);
  // Layer 2 is rotated by 37 degrees so the two nets never align.
  const double xr = 0.7986 * x - 0.6018 * y, yr = 0.6018 * x + 0.7986 * y;
  const float t1 = tile((x + cdir1_[0] * d) * s1, (y + cdir1_[1] * d) * s1);
  const float t2 = tile((xr + cdir2_[0] * d) * s2, (yr + cdir2_[1] * d) * s2);
  return 1.0f + caustic_amplitude_ * (0.5f * (t1 + t2) * caustic_gain_ - 1.0f);
}

}  // namespace aquaev::sim
