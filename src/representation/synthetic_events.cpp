#include "aquaev/representation/synthetic_events.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "aquaev/core/error.hpp"

namespace aquaev::representation {

namespace {

/// Log-intensity texture: random stones on a mid-grey background.
cv::Mat make_texture(int w, int h, double stone, std::mt19937_64& rng) {
  cv::Mat tex(h, w, CV_32FC1, cv::Scalar(0.45f));
  std::uniform_real_distribution<double> ux(0.0, w), uy(0.0, h), grey(0.25, 1.0),
      size(0.4 * stone, 1.2 * stone), angle(0.0, 180.0), kind(0.0, 1.0);
  const int n = static_cast<int>(0.8 * w * h / (stone * stone));
  for (int i = 0; i < n; ++i) {
    const cv::Point2d c(ux(rng), uy(rng));
    const double a = size(rng), b = size(rng), g = grey(rng), ang = angle(rng);
    if (kind(rng) < 0.65) {
      cv::ellipse(tex, cv::Point(static_cast<int>(c.x), static_cast<int>(c.y)),
                  cv::Size(static_cast<int>(a / 2), static_cast<int>(b / 2)), ang, 0, 360,
                  cv::Scalar(g), cv::FILLED, cv::LINE_AA);
    } else {
      const cv::RotatedRect r(cv::Point2f(static_cast<float>(c.x), static_cast<float>(c.y)),
                              cv::Size2f(static_cast<float>(a), static_cast<float>(b)),
                              static_cast<float>(ang));
      cv::Point2f p[4];
      r.points(p);
      std::vector<cv::Point> poly;
      for (auto& q : p) poly.emplace_back(static_cast<int>(q.x), static_cast<int>(q.y));
      cv::fillConvexPoly(tex, poly, cv::Scalar(g), cv::LINE_AA);
    }
  }
  cv::GaussianBlur(tex, tex, cv::Size(0, 0), 0.8);
  cv::Mat logt;
  cv::log(tex + 0.02f, logt);
  return logt;
}

inline float bilinear(const cv::Mat& m, double x, double y) {
  const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
  const auto fx = static_cast<float>(x - x0), fy = static_cast<float>(y - y0);
  const float* r0 = m.ptr<float>(y0);
  const float* r1 = m.ptr<float>(y0 + 1);
  return (1 - fy) * ((1 - fx) * r0[x0] + fx * r0[x0 + 1]) +
         fy * ((1 - fx) * r1[x0] + fx * r1[x0 + 1]);
}

}  // namespace

EventArray generate_moving_texture(const MovingTextureOptions& o) {
  if (o.width <= 0 || o.height <= 0 || !(o.duration_ms > 0) || !(o.contrast > 0) ||
      !(o.max_step_px > 0) || !(o.stone_size_px > 1))
    throw InputError("moving texture: invalid options");
  std::mt19937_64 rng(o.seed);
  const double ex = std::abs(o.vx_px_per_ms) * o.duration_ms,
               ey = std::abs(o.vy_px_per_ms) * o.duration_ms;
  const int margin = 4;
  const int tw = o.width + static_cast<int>(std::ceil(ex)) + 2 * margin;
  const int th = o.height + static_cast<int>(std::ceil(ey)) + 2 * margin;
  const cv::Mat tex = make_texture(tw, th, o.stone_size_px, rng);
  // Texture offset at time t: the texture moves by +v, so the sensor samples at x - v t.
  const double ox0 = margin + (o.vx_px_per_ms > 0 ? ex : 0.0);
  const double oy0 = margin + (o.vy_px_per_ms > 0 ? ey : 0.0);
  const double speed = std::hypot(o.vx_px_per_ms, o.vy_px_per_ms);
  const double dt_ms = speed > 0 ? std::min(o.max_step_px / speed, 1.0) : 1.0;
  const int steps = static_cast<int>(std::ceil(o.duration_ms / dt_ms));

  const std::size_t n = static_cast<std::size_t>(o.width) * static_cast<std::size_t>(o.height);
  std::vector<float> ref(n), prev(n), thr(n);
  std::vector<TimeNs> last(n, o.t0_ns - 1'000'000'000);
  std::normal_distribution<double> cnoise(o.contrast, o.contrast_sigma);
  for (auto& c : thr) c = static_cast<float>(std::max(0.3 * o.contrast, cnoise(rng)));
  for (int y = 0; y < o.height; ++y)
    for (int x = 0; x < o.width; ++x) {
      const float l = bilinear(tex, ox0 + x, oy0 + y);
      ref[static_cast<std::size_t>(y) * o.width + x] = l;
      prev[static_cast<std::size_t>(y) * o.width + x] = l;
    }
  const auto refractory = static_cast<TimeNs>(o.refractory_us * 1000.0);
  const double noise_per_step = o.noise_rate_hz * static_cast<double>(n) * dt_ms * 1e-3;
  std::poisson_distribution<int> pnoise(noise_per_step);
  std::uniform_int_distribution<int> px(0, o.width - 1), py(0, o.height - 1);
  std::uniform_real_distribution<double> u01(0.0, 1.0);

  EventArray out;
  EventArray step_events;
  for (int s = 1; s <= steps; ++s) {
    const double t_ms = std::min(s * dt_ms, o.duration_ms);
    const double t_prev_ms = (s - 1) * dt_ms;
    const TimeNs ta = o.t0_ns + static_cast<TimeNs>(std::llround(t_prev_ms * 1e6));
    const TimeNs tb = o.t0_ns + static_cast<TimeNs>(std::llround(t_ms * 1e6));
    const double ox = ox0 - o.vx_px_per_ms * t_ms, oy = oy0 - o.vy_px_per_ms * t_ms;
    step_events.clear();
    for (int y = 0; y < o.height; ++y) {
      for (int x = 0; x < o.width; ++x) {
        const std::size_t i = static_cast<std::size_t>(y) * o.width + x;
        const float l = bilinear(tex, ox + x, oy + y);
        const float l0 = prev[i];
        prev[i] = l;
        const float c = thr[i];
        while (std::abs(l - ref[i]) >= c) {
          const bool on = l > ref[i];
          const float target = ref[i] + (on ? c : -c);
          ref[i] = target;
          const double frac = std::clamp((target - l0) / (l - l0 + 1e-12f), 0.0f, 1.0f);
          const TimeNs te = ta + static_cast<TimeNs>(frac * static_cast<double>(tb - ta));
          if (te - last[i] < refractory) continue;  // crossing swallowed by the refractory time
          last[i] = te;
          step_events.push_back(
              {te, static_cast<std::uint16_t>(x), static_cast<std::uint16_t>(y), on});
        }
      }
    }
    const int noise = noise_per_step > 0 ? pnoise(rng) : 0;
    for (int k = 0; k < noise; ++k) {
      const TimeNs te = ta + static_cast<TimeNs>(u01(rng) * static_cast<double>(tb - ta));
      step_events.push_back({te, static_cast<std::uint16_t>(px(rng)),
                             static_cast<std::uint16_t>(py(rng)), u01(rng) < 0.5});
    }
    std::stable_sort(step_events.begin(), step_events.end(),
                     [](const Event& a, const Event& b) { return a.t_ns < b.t_ns; });
    out.insert(out.end(), step_events.begin(), step_events.end());
  }
  return out;
}

}  // namespace aquaev::representation
