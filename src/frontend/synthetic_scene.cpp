#include "aquaev/frontend/synthetic_scene.hpp"

#include <algorithm>
#include <cmath>
#include <random>

#include <opencv2/imgproc.hpp>

#include "aquaev/core/time.hpp"

namespace aquaev::frontend::synthetic {
namespace {

constexpr double kTextureWidthM = 3.6;  // plane patch covered by the texture
constexpr double kTextureHeightM = 3.0;
constexpr double kRowHeightM = 0.1;  // periodic texture: each row band has its own tile
constexpr double kBlobFill = 0.25;   // fraction of the area covered by blobs

/// Draws random blobs (discs and rotated rectangles) into an 8-bit canvas; with `wrap_x` each blob
/// is also drawn one canvas width left and right so that the canvas tiles seamlessly along x.
void draw_blobs(cv::Mat& canvas, double mean_radius_px, bool wrap_x, std::mt19937& rng) {
  std::uniform_real_distribution<double> ux(0.0, canvas.cols), uy(0.0, canvas.rows);
  std::uniform_real_distribution<double> ur(0.5 * mean_radius_px, 1.5 * mean_radius_px);
  std::uniform_int_distribution<int> ui(10, 245), shape(0, 1);
  std::uniform_real_distribution<double> ua(0.0, 180.0);
  const double area = static_cast<double>(canvas.cols) * canvas.rows;
  const int n =
      std::max(1, static_cast<int>(kBlobFill * area / (M_PI * mean_radius_px * mean_radius_px)));
  for (int i = 0; i < n; ++i) {
    const double x = ux(rng), y = uy(rng), r = ur(rng), a = ua(rng);
    const cv::Scalar value(ui(rng));
    const bool disc = shape(rng) == 0;
    for (int k = wrap_x ? -1 : 0; k <= (wrap_x ? 1 : 0); ++k) {
      const cv::Point2f c(static_cast<float>(x + k * canvas.cols), static_cast<float>(y));
      if (disc) {
        cv::circle(canvas, c, static_cast<int>(std::lround(r)), value, cv::FILLED, cv::LINE_AA);
      } else {
        const cv::RotatedRect rect(c, cv::Size2f(static_cast<float>(2 * r), static_cast<float>(r)),
                                   static_cast<float>(a));
        cv::Point2f v[4];
        rect.points(v);
        std::vector<cv::Point> poly(4);
        for (int j = 0; j < 4; ++j) poly[j] = cv::Point(cvRound(v[j].x), cvRound(v[j].y));
        cv::fillConvexPoly(canvas, poly, value, cv::LINE_AA);
      }
    }
  }
}

}  // namespace

Scene::Scene(const SceneOptions& options) : opt_(options) {
  const double cx = 0.5 * (opt_.width - 1), cy = 0.5 * (opt_.height - 1);
  rig_.left = std::make_shared<PinholeRadtan>(opt_.width, opt_.height, opt_.focal_px, opt_.focal_px,
                                              cx, cy, opt_.distortion);
  rig_.right = std::make_shared<PinholeRadtan>(opt_.width, opt_.height, opt_.focal_px,
                                               opt_.focal_px, cx, cy, opt_.distortion);
  rig_.T_cr_cl = Eigen::Isometry3d::Identity();
  rig_.T_cr_cl.translation() = Eigen::Vector3d(-opt_.baseline_m, 0.0, 0.0);

  const Eigen::AngleAxisd tilt(opt_.tilt_rad, Eigen::Vector3d::UnitX());
  n_w_ = tilt * Eigen::Vector3d::UnitZ();
  o_w_ = Eigen::Vector3d(0.0, 0.0, opt_.depth_m);
  e1_w_ = Eigen::Vector3d::UnitX();
  e2_w_ = tilt * Eigen::Vector3d::UnitY();

  for (int c = 0; c < 2; ++c) {
    const CameraModel& cam = c == 0 ? *rig_.left : *rig_.right;
    rays_[c].create(opt_.height, opt_.width, CV_32FC2);
    for (int v = 0; v < opt_.height; ++v) {
      for (int u = 0; u < opt_.width; ++u) {
        Eigen::Vector2d xn;
        if (!cam.undistort(Eigen::Vector2d(u, v), xn)) xn.setConstant(1e6);
        rays_[c].at<cv::Vec2f>(v, u) =
            cv::Vec2f(static_cast<float>(xn.x()), static_cast<float>(xn.y()));
      }
    }
  }
  build_texture();
}

void Scene::build_texture() {
  std::mt19937 rng(opt_.seed);
  const int w = static_cast<int>(std::lround(kTextureWidthM / opt_.texel_m));
  const int h = static_cast<int>(std::lround(kTextureHeightM / opt_.texel_m));
  const double r_px = opt_.blob_radius_m / opt_.texel_m;
  cv::Mat canvas(h, w, CV_8UC1, cv::Scalar(128));
  if (opt_.texture == Texture::kRandom) {
    draw_blobs(canvas, r_px, false, rng);
  } else {
    const int period = std::max(4, static_cast<int>(std::lround(opt_.period_m / opt_.texel_m)));
    const int row_h = std::max(4, static_cast<int>(std::lround(kRowHeightM / opt_.texel_m)));
    for (int y0 = 0; y0 < h; y0 += row_h) {
      cv::Mat tile(row_h, period, CV_8UC1, cv::Scalar(128));
      draw_blobs(tile, r_px, true, rng);
      for (int x0 = 0; x0 < w; x0 += period) {
        const cv::Rect dst(x0, y0, std::min(period, w - x0), std::min(row_h, h - y0));
        tile(cv::Rect(0, 0, dst.width, dst.height)).copyTo(canvas(dst));
      }
    }
  }
  canvas.convertTo(texture_, CV_32F, 1.0 / 255.0);
  cv::GaussianBlur(texture_, texture_, cv::Size(0, 0), 1.0);
}

Eigen::Isometry3d Scene::T_w_cl(double t) const {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  const double w = opt_.omega_rps.norm();
  if (w > 0.0) T.linear() = Eigen::AngleAxisd(w * t, opt_.omega_rps / w).toRotationMatrix();
  T.translation() = opt_.velocity_mps * t;
  return T;
}

Eigen::Isometry3d Scene::T_w_c(bool right, double t) const {
  return right ? T_w_cl(t) * rig_.T_cr_cl.inverse() : T_w_cl(t);
}

double Scene::image_speed_px() const {
  const double z_min = opt_.depth_m * 0.7;
  return opt_.focal_px * (opt_.velocity_mps.norm() / z_min + opt_.omega_rps.norm());
}

cv::Mat Scene::render_intensity(bool right, double t) const {
  const Eigen::Isometry3d T = T_w_c(right, t);
  const Eigen::Matrix3f R = T.linear().cast<float>();
  const Eigen::Vector3f c = T.translation().cast<float>();
  const Eigen::Vector3f n = n_w_.cast<float>(), o = o_w_.cast<float>();
  const Eigen::Vector3f e1 = e1_w_.cast<float>(), e2 = e2_w_.cast<float>();
  const float n_oc = n.dot(o - c);
  const float inv_texel = static_cast<float>(1.0 / opt_.texel_m);
  const float half_w = 0.5F * static_cast<float>(texture_.cols);
  const float half_h = 0.5F * static_cast<float>(texture_.rows);
  cv::Mat map(opt_.height, opt_.width, CV_32FC2);
  const cv::Mat& rays = rays_[right ? 1 : 0];
  for (int v = 0; v < opt_.height; ++v) {
    const auto* ray = rays.ptr<cv::Vec2f>(v);
    auto* m = map.ptr<cv::Vec2f>(v);
    for (int u = 0; u < opt_.width; ++u) {
      const Eigen::Vector3f r_w = R * Eigen::Vector3f(ray[u][0], ray[u][1], 1.0F);
      const float denom = n.dot(r_w);
      const float lambda = denom > 1e-6F ? n_oc / denom : -1.0F;
      if (lambda <= 0.0F) {
        m[u] = cv::Vec2f(-1e6F, -1e6F);
        continue;
      }
      const Eigen::Vector3f d = c + lambda * r_w - o;
      m[u] = cv::Vec2f(d.dot(e1) * inv_texel + half_w, d.dot(e2) * inv_texel + half_h);
    }
  }
  cv::Mat out;
  cv::remap(texture_, out, map, cv::noArray(), cv::INTER_LINEAR, cv::BORDER_CONSTANT,
            cv::Scalar(0.5));
  return out;
}

cv::Mat Scene::render_ts(bool right, double t) const {
  // Events fire where the intensity changes between consecutive sub-poses; the time surface keeps
  // exp(-(t - t_k) / tau) of the newest change at each pixel (max over k).
  const double window = opt_.window_tau * opt_.tau_s;
  const double speed = image_speed_px();
  const int steps =
      std::clamp(static_cast<int>(std::ceil(window * speed / opt_.max_step_px)), 2, 60);
  const double dt = window / steps;
  const double step_px = std::max(1e-3, speed * dt);
  cv::Mat ts(opt_.height, opt_.width, CV_32F, cv::Scalar(0));
  cv::Mat newer = render_intensity(right, t), older, diff;
  for (int k = 0; k < steps; ++k) {
    older = render_intensity(right, t - (k + 1) * dt);
    cv::absdiff(newer, older, diff);
    const double gain = std::exp(-(k + 0.5) * dt / opt_.tau_s) / (opt_.edge_saturation * step_px);
    diff.convertTo(diff, CV_32F, gain);
    cv::min(diff, std::exp(-(k + 0.5) * dt / opt_.tau_s), diff);
    cv::max(ts, diff, ts);
    std::swap(newer, older);
  }
  cv::Mat out;
  ts.convertTo(out, CV_8U, 255.0);
  return out;
}

std::optional<Eigen::Vector3d> Scene::point_at(bool right, double t,
                                               const Eigen::Vector2d& uv) const {
  const CameraModel& cam = right ? *rig_.right : *rig_.left;
  Eigen::Vector2d xn;
  if (!cam.undistort(uv, xn)) return std::nullopt;
  const Eigen::Isometry3d T = T_w_c(right, t);
  const Eigen::Vector3d r_w = T.linear() * xn.homogeneous();
  const double denom = n_w_.dot(r_w);
  if (denom <= 1e-9) return std::nullopt;
  const double lambda = n_w_.dot(o_w_ - T.translation()) / denom;
  if (lambda <= 0.0) return std::nullopt;
  return Eigen::Vector3d(T.translation() + lambda * r_w);
}

std::optional<Eigen::Vector2d> Scene::project(bool right, double t,
                                              const Eigen::Vector3d& p_w) const {
  const CameraModel& cam = right ? *rig_.right : *rig_.left;
  Eigen::Vector2d uv;
  if (!cam.project(T_w_c(right, t).inverse() * p_w, uv) || !cam.in_image(uv)) return std::nullopt;
  return uv;
}

std::optional<Eigen::Vector2d> Scene::right_of(double t, const Eigen::Vector2d& uv_l) const {
  const auto p = point_at(false, t, uv_l);
  if (!p) return std::nullopt;
  return project(true, t, *p);
}

std::optional<Eigen::Vector2d> Scene::flow_left(double t_a, const Eigen::Vector2d& uv_a,
                                                double t_b) const {
  const auto p = point_at(false, t_a, uv_a);
  if (!p) return std::nullopt;
  return project(false, t_b, *p);
}

Sequence render_sequence(const Scene& scene, double rate_hz, int frames, double t0) {
  Sequence seq;
  for (int k = 0; k < frames; ++k) {
    const double t = t0 + k / rate_hz;
    seq.t.push_back(t);
    seq.left.push_back(scene.render_ts(false, t));
    seq.right.push_back(scene.render_ts(true, t));
  }
  return seq;
}

StereoScore score_stereo(const Scene& scene, double t, const FrameTracks& tracks, double tol_px) {
  StereoScore s;
  s.features = static_cast<int>(tracks.features.size());
  for (const auto& f : tracks.features) {
    if (!f.uv_right) continue;
    ++s.matched;
    const auto gt = scene.right_of(t, f.uv_left);
    if (gt && (*gt - *f.uv_right).norm() <= tol_px) ++s.correct;
  }
  return s;
}

SequenceRun run_sequence(const Scene& scene, const Sequence& seq, const FrontendOptions& options) {
  SequenceRun run;
  Frontend fe(options, scene.rig());
  for (std::size_t k = 0; k < seq.t.size(); ++k) {
    run.tracks.push_back(fe.process(from_seconds(seq.t[k]), seq.left[k], seq.right[k]));
    run.stats.push_back(fe.stats());
  }
  if (!run.tracks.empty()) {
    run.last_tracks = run.tracks.back();
    run.last = score_stereo(scene, seq.t.back(), run.last_tracks);
  }
  return run;
}

std::vector<Scenario> builtin_scenarios() {
  std::vector<Scenario> s(3);
  s[0].name = "periodic_b0.20_z1.0";
  s[0].initial_depth_m = 1.1;

  s[1].name = "periodic_fine_b0.30_z1.2_fast";
  s[1].scene.baseline_m = 0.3;
  s[1].scene.depth_m = 1.2;
  s[1].scene.tilt_rad = 0.1;
  s[1].scene.period_m = 0.065;
  s[1].scene.velocity_mps = Eigen::Vector3d(0.6, -0.25, 0.05);
  s[1].scene.omega_rps = Eigen::Vector3d(0.05, -0.05, 0.1);
  s[1].scene.seed = 11;
  s[1].initial_depth_m = 1.25;

  s[2].name = "random_b0.10_z2.0";
  s[2].scene.texture = Texture::kRandom;
  s[2].scene.baseline_m = 0.1;
  s[2].scene.depth_m = 2.0;
  s[2].scene.blob_radius_m = 0.02;
  s[2].scene.velocity_mps = Eigen::Vector3d(0.4, 0.2, 0.0);
  s[2].scene.seed = 23;
  s[2].initial_depth_m = 2.5;
  return s;
}

}  // namespace aquaev::frontend::synthetic
