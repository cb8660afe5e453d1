#include "aquaev/sim/renderer.hpp"

#include <algorithm>
#include <cmath>

namespace aquaev::sim {

double intersect_floor(const FloorScene& scene, const Eigen::Vector3d& o, const Eigen::Vector3d& r,
                       int iterations) {
  if (r.z() >= -1e-9) return -1.0;
  double lambda = -o.z() / r.z();
  if (scene.has_relief()) {
    for (int k = 0; k < iterations; ++k) {
      const double h = scene.height(o.x() + lambda * r.x(), o.y() + lambda * r.y());
      lambda = (h - o.z()) / r.z();
    }
  }
  return lambda;
}

CameraRenderer::CameraRenderer(const CameraModel& camera)
    : width_(camera.width()), height_(camera.height()), focal_(std::max(camera.fx(), camera.fy())) {
  auto ray_of = [&](double u, double v) {
    Eigen::Vector2d xn;
    if (!camera.undistort(Eigen::Vector2d(u, v), xn)) {
      xn = Eigen::Vector2d((u - camera.cx()) / camera.fx(), (v - camera.cy()) / camera.fy());
    }
    return xn;
  };
  rays_.resize(static_cast<std::size_t>(width_) * height_);
  ray_norm_.resize(rays_.size());
  for (int v = 0; v < height_; ++v) {
    for (int u = 0; u < width_; ++u) {
      const Eigen::Vector2d xn = ray_of(u, v);
      const std::size_t i = static_cast<std::size_t>(v) * width_ + u;
      rays_[i] = xn.cast<float>();
      ray_norm_[i] = static_cast<float>(std::sqrt(1.0 + xn.squaredNorm()));
      max_r2_ = std::max(max_r2_, xn.squaredNorm());
    }
  }
  // Coarse node grid: node (i, j) at pixel (min(i S, W-1), min(j S, H-1)).
  gw_ = (width_ - 1 + kStride - 1) / kStride + 1;
  gh_ = (height_ - 1 + kStride - 1) / kStride + 1;
  auto node_px = [](int i, int n) { return std::min(i * kStride, n - 1); };
  for (int j = 0; j < gh_; ++j) {
    for (int i = 0; i < gw_; ++i) {
      const Eigen::Vector2d xn = ray_of(node_px(i, width_), node_px(j, height_));
      node_rays_.push_back(xn);
      node_norm_.push_back(static_cast<float>(std::sqrt(1.0 + xn.squaredNorm())));
    }
  }
  auto weights = [&](int n, int g, std::vector<int>& cell, std::vector<float>& w) {
    cell.resize(static_cast<std::size_t>(n));
    w.resize(static_cast<std::size_t>(n));
    for (int p = 0; p < n; ++p) {
      const int c = std::min(p / kStride, g - 2);
      const int a = node_px(c, n), b = node_px(c + 1, n);
      cell[static_cast<std::size_t>(p)] = c;
      w[static_cast<std::size_t>(p)] = static_cast<float>(p - a) / static_cast<float>(b - a);
    }
  };
  weights(width_, gw_, col_cell_, col_w_);
  weights(height_, gh_, row_cell_, row_w_);
}

void CameraRenderer::render(const FloorScene& scene, const WaterOptions& water,
                            const Eigen::Isometry3d& T_w_c, double t_s, std::vector<float>& log_out,
                            std::vector<float>* depth_out) const {
  const std::size_t n = rays_.size();
  log_out.resize(n);
  if (depth_out) depth_out->resize(n);
  const Eigen::Matrix3d R = T_w_c.linear();
  const Eigen::Vector3d o = T_w_c.translation();
  const float light = static_cast<float>(water.light_level);
  const float veil = static_cast<float>(water.light_level * water.backscatter);
  const float dark = static_cast<float>(water.dark_level);
  const float log_veil = std::log(veil + dark);

  // Exact depth (ray/floor intersection, relief included) and attenuation at the nodes.
  std::vector<float> node_lambda(node_rays_.size()), node_att(node_rays_.size());
  for (std::size_t k = 0; k < node_rays_.size(); ++k) {
    const Eigen::Vector3d r = R * Eigen::Vector3d(node_rays_[k].x(), node_rays_[k].y(), 1.0);
    const double lambda = intersect_floor(scene, o, r);
    node_lambda[k] = static_cast<float>(lambda);
    node_att[k] =
        lambda > 0 ? static_cast<float>(std::exp(-water.attenuation_per_m * lambda * node_norm_[k]))
                   : 0.0f;
  }

  const float R00 = static_cast<float>(R(0, 0)), R01 = static_cast<float>(R(0, 1)),
              R02 = static_cast<float>(R(0, 2));
  const float R10 = static_cast<float>(R(1, 0)), R11 = static_cast<float>(R(1, 1)),
              R12 = static_cast<float>(R(1, 2));
  // Texture coordinates of the floor point: tx = (o.x + lambda r.x - origin) / texel.
  const float inv_texel = static_cast<float>(scene.inv_texel_);
  const float tox = static_cast<float>((o.x() - scene.origin_) * scene.inv_texel_);
  const float toy = static_cast<float>((o.y() - scene.origin_) * scene.inv_texel_);
  const float* alb = scene.albedo_.data();
  const int tn = scene.size_;
  const float max_t = static_cast<float>(tn) - 1.001f;

  // Caustic layers in caustic-texel units: c = (X + drift) * N / scale, drift reduced modulo a
  // tile.
  const bool caustics = scene.has_caustics();
  constexpr int N = FloorScene::kCausticN;
  constexpr float kShift = 8192.0f;  // keeps coordinates positive (|X| N / scale << kShift)
  const double d = scene.caustic_speed_ * t_s;
  const double s1 = 1.0 / scene.caustic_scale_, s2 = 1.0 / (0.77 * scene.caustic_scale_);
  auto wrap = [](double v) { return v - std::floor(v); };
  const float c1x = static_cast<float>(wrap(scene.cdir1_[0] * d * s1) * N) + kShift;
  const float c1y = static_cast<float>(wrap(scene.cdir1_[1] * d * s1) * N) + kShift;
  const float c2x = static_cast<float>(wrap(scene.cdir2_[0] * d * s2) * N) + kShift;
  const float c2y = static_cast<float>(wrap(scene.cdir2_[1] * d * s2) * N) + kShift;
  const float k1 = static_cast<float>(s1 * N), k2 = static_cast<float>(s2 * N);
  const float* ct = scene.caustic_.data();
  const float camp = scene.caustic_amplitude_, cgain = 0.5f * scene.caustic_gain_;
  auto tile = [ct](float u, float v) {
    const int iu = static_cast<int>(u), iv = static_cast<int>(v);  // u, v > 0: truncation = floor
    const float au = u - static_cast<float>(iu), av = v - static_cast<float>(iv);
    const int x0 = iu & (N - 1), x1 = (iu + 1) & (N - 1);
    const int y0 = (iv & (N - 1)) * N, y1 = ((iv + 1) & (N - 1)) * N;
    const float top = ct[y0 + x0] + au * (ct[y0 + x1] - ct[y0 + x0]);
    const float bot = ct[y1 + x0] + au * (ct[y1 + x1] - ct[y1 + x0]);
    return top + av * (bot - top);
  };

  std::vector<std::uint8_t> done(static_cast<std::size_t>(width_));  // pixel already in log
  for (int v = 0; v < height_; ++v) {
    const int cj = row_cell_[static_cast<std::size_t>(v)];
    const float wv = row_w_[static_cast<std::size_t>(v)];
    const float* l0 = node_lambda.data() + static_cast<std::size_t>(cj) * gw_;
    const float* l1 = l0 + gw_;
    const float* a0 = node_att.data() + static_cast<std::size_t>(cj) * gw_;
    const float* a1 = a0 + gw_;
    for (int u = 0; u < width_; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * width_ + u;
      done[static_cast<std::size_t>(u)] = 0;
      const int ci = col_cell_[static_cast<std::size_t>(u)];
      const float wu = col_w_[static_cast<std::size_t>(u)];
      const float q00 = l0[ci], q01 = l0[ci + 1], q10 = l1[ci], q11 = l1[ci + 1];
      if (q00 <= 0 || q01 <= 0 || q10 <= 0 || q11 <= 0) {  // near the horizon: no floor or exact
        const Eigen::Vector3d r = R * Eigen::Vector3d(rays_[i].x(), rays_[i].y(), 1.0);
        const double lam = intersect_floor(scene, o, r);
        done[static_cast<std::size_t>(u)] = 1;
        if (lam <= 0) {
          log_out[i] = log_veil;
          if (depth_out) (*depth_out)[i] = -1.0f;
          continue;
        }
        const float att =
            static_cast<float>(std::exp(-water.attenuation_per_m * lam * ray_norm_[i]));
        const float a = scene.albedo(o.x() + lam * r.x(), o.y() + lam * r.y()) *
                        scene.caustic(o.x() + lam * r.x(), o.y() + lam * r.y(), t_s);
        log_out[i] = std::log(light * a * att + veil * (1.0f - att) + dark);
        if (depth_out) (*depth_out)[i] = static_cast<float>(lam);
        continue;
      }
      const float lt = q00 + wu * (q01 - q00), lb = q10 + wu * (q11 - q10);
      const float lambda = lt + wv * (lb - lt);
      const float at = a0[ci] + wu * (a0[ci + 1] - a0[ci]),
                  ab = a1[ci] + wu * (a1[ci + 1] - a1[ci]);
      const float att = at + wv * (ab - at);
      const float xn = rays_[i].x(), yn = rays_[i].y();
      const float rx = R00 * xn + R01 * yn + R02;
      const float ry = R10 * xn + R11 * yn + R12;
      float fx = tox + lambda * rx * inv_texel;
      float fy = toy + lambda * ry * inv_texel;
      fx = std::clamp(fx, 0.0f, max_t);
      fy = std::clamp(fy, 0.0f, max_t);
      const int ix = static_cast<int>(fx), iy = static_cast<int>(fy);
      const float ax = fx - static_cast<float>(ix), ay = fy - static_cast<float>(iy);
      const float* p = alb + static_cast<std::size_t>(iy) * tn + ix;
      const float top = p[0] + ax * (p[1] - p[0]);
      const float bot = p[tn] + ax * (p[tn + 1] - p[tn]);
      float a = top + ay * (bot - top);
      if (caustics) {
        const float X = static_cast<float>(o.x()) + lambda * rx;
        const float Y = static_cast<float>(o.y()) + lambda * ry;
        const float t1 = tile(X * k1 + c1x, Y * k1 + c1y);
        // Layer 2 is rotated by 37 degrees so the two nets never align.
        const float xr = 0.7986f * X - 0.6018f * Y, yr = 0.6018f * X + 0.7986f * Y;
        const float t2 = tile(xr * k2 + c2x, yr * k2 + c2y);
        a *= 1.0f + camp * ((t1 + t2) * cgain - 1.0f);
      }
      log_out[i] = light * a * att + veil * (1.0f - att) + dark;  // radiance; log below
      if (depth_out) (*depth_out)[i] = lambda;
    }
    // The log in a separate pass over the row so that the compiler can vectorise it.
    float* row = log_out.data() + static_cast<std::size_t>(v) * width_;
    for (int u = 0; u < width_; ++u) {
      if (!done[static_cast<std::size_t>(u)]) row[u] = fast_log(row[u]);
    }
  }
}

}  // namespace aquaev::sim
