#include "aquaev/sim/trajectory.hpp"

#include <cmath>
#include <numbers>

#include "aquaev/core/error.hpp"
#include "aquaev/sim/random.hpp"

namespace aquaev::sim {

namespace {
constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kTwoPi = 2.0 * std::numbers::pi;
/// Moving time kept between two stops, before the first and after the last [s].
constexpr double kMinMovingS = 1.0;

/// Smootherstep S(x) = 6x^5 - 15x^4 + 10x^3 on [0, 1], its derivative and its integral from 0.
double smoother(double x) { return x * x * x * (10.0 + x * (-15.0 + 6.0 * x)); }
double smoother_d(double x) { return 30.0 * x * x * (1.0 - x) * (1.0 - x); }
double smoother_int(double x) { return x * x * x * x * (2.5 + x * (-3.0 + x)); }
}  // namespace

std::array<double, 3> SineSum::eval(double x) const {
  std::array<double, 3> r{offset, 0.0, 0.0};
  for (const auto& t : terms) {
    const double s = std::sin(t.w * x + t.phi);
    const double c = std::cos(t.w * x + t.phi);
    r[0] += t.a * s;
    r[1] += t.a * t.w * c;
    r[2] -= t.a * t.w * t.w * s;
  }
  return r;
}

Trajectory::Trajectory(const MotionOptions& options, std::uint64_t seed, double duration_s)
    : options_(options) {
  Rng rng(derive_seed(seed, 0x7261));
  const double ax = options.extent_m.size() > 0 ? options.extent_m[0] : 1.0;
  const double ay = options.extent_m.size() > 1 ? options.extent_m[1] : ax;
  const double cx = options.center_m.size() > 0 ? options.center_m[0] : 0.0;
  const double cy = options.center_m.size() > 1 ? options.center_m[1] : 0.0;
  auto& X = path_[0];
  auto& Y = path_[1];
  auto& Z = path_[2];
  X.offset = cx;
  Y.offset = cy;
  const double phase = rng.uniform(0.0, kTwoPi);
  switch (options.shape) {
    case Shape::kLine:  // back and forth along x; the speed drops to zero at both ends
      X.terms = {{ax, 1.0, phase}};
      Y.terms = {{0.1 * ay, 0.5, rng.uniform(0.0, kTwoPi)}};
      break;
    case Shape::kLoop:  // an ellipse
      X.terms = {{ax, 1.0, phase + 0.5 * std::numbers::pi}};
      Y.terms = {{ay, 1.0, phase}};
      break;
    case Shape::kCross:  // a figure eight: the path crosses itself
      X.terms = {{ax, 1.0, phase}};
      Y.terms = {{ay, 2.0, 2.0 * phase}};
      break;
    case Shape::kFree: {  // three incommensurate frequencies per axis
      const double wx[3] = {1.0, rng.uniform(1.6, 2.4), rng.uniform(0.35, 0.6)};
      const double wy[3] = {rng.uniform(0.8, 1.25), rng.uniform(1.8, 2.9), rng.uniform(0.4, 0.7)};
      const double share[3] = {0.55, 0.2, 0.25};
      for (int k = 0; k < 3; ++k) {
        X.terms.push_back({ax * share[k], wx[k], rng.uniform(0.0, kTwoPi)});
        Y.terms.push_back({ay * share[k], wy[k], rng.uniform(0.0, kTwoPi)});
      }
      break;
    }
  }
  Z.offset = options.altitude_m;
  Z.terms = {{options.altitude_amplitude_m, 0.63, rng.uniform(0.0, kTwoPi)}};

  // Attitude: yaw from two sinusoids, roll and pitch small oscillations (angles of t).
  const double wyaw = kTwoPi / options.yaw_period_s;
  const double ayaw = options.yaw_amplitude_deg * kDeg;
  yaw_.offset = rng.uniform(-0.3, 0.3);
  yaw_.terms = {{0.8 * ayaw, wyaw, rng.uniform(0.0, kTwoPi)},
                {0.2 * ayaw, 2.7 * wyaw, rng.uniform(0.0, kTwoPi)}};
  const double wt = kTwoPi / options.tilt_period_s;
  const double at = options.tilt_amplitude_deg * kDeg;
  roll_.terms = {{at, wt, rng.uniform(0.0, kTwoPi)},
                 {0.3 * at, 2.3 * wt, rng.uniform(0.0, kTwoPi)}};
  pitch_.terms = {{at, 1.17 * wt, rng.uniform(0.0, kTwoPi)},
                  {0.3 * at, 2.9 * wt, rng.uniform(0.0, kTwoPi)}};

  beta_ = options.speed_variation;
  nu_ = kTwoPi / options.speed_period_s;
  warp_phi_ = rng.uniform(0.0, kTwoPi);

  // kappa: mean |P'(u)| over a long stretch of u, so that kappa * mean|P'| = speed.
  double sum = 0;
  const int n = 20000;
  const double u_max = 200.0;
  for (int i = 0; i < n; ++i) {
    const double u = u_max * (i + 0.5) / n;
    const Eigen::Vector2d d(path_[0].eval(u)[1], path_[1].eval(u)[1]);
    sum += d.norm();
  }
  const double mean_dp = sum / n;
  kappa_ = mean_dp > 1e-12 ? options.speed_mps / mean_dp : 0.0;
  if (options.still) kappa_ = 0.0;

  // Hovers and stops (their own random stream, so the draws above do not change).
  hover_ = options.start_hover_s;
  ramp_ = options.stop_ramp_s;
  if (options.stops > 0) {
    const auto& sd = options.stop_duration_s;
    if (sd.empty() || sd.size() > 2 || sd.front() > sd.back())
      throw ConfigError("motion.stop_duration_s: expected [min, max] with min <= max");
    if (duration_s <= 0.0)
      throw ConfigError("motion.stops: the sequence duration is needed to place the stops");
    Rng srng(derive_seed(seed, 0x5709));
    std::vector<double> standing(static_cast<std::size_t>(options.stops));
    for (auto& d : standing) d = srng.uniform(sd.front(), sd.back());
    std::vector<double> weights(standing.size() + 1);
    for (auto& w : weights) w = srng.uniform(0.05, 1.0);
    const double begin = hover_ > 0.0 ? hover_ + ramp_ : 0.0;
    std::size_t placed = standing.size();
    auto free_time = [&](std::size_t m) {
      double t = duration_s - begin - kMinMovingS * static_cast<double>(m + 1);
      for (std::size_t k = 0; k < m; ++k) t -= standing[k] + 2.0 * ramp_;
      return t;
    };
    while (placed > 0 && free_time(placed) < 0.0) --placed;
    double wsum = 0.0;
    for (std::size_t k = 0; k <= placed; ++k) wsum += weights[k];
    const double spare = placed > 0 ? free_time(placed) : 0.0;
    double t = begin;
    for (std::size_t k = 0; k < placed; ++k) {
      t += kMinMovingS + spare * weights[k] / wsum;
      Stop stop;
      stop.t_stop = t + ramp_;
      stop.t_go = stop.t_stop + standing[k];
      stops_.push_back(stop);
      t = stop.t_go + ramp_;
    }
  }
  has_clock_ = hover_ > 0.0 || !stops_.empty();
}

std::array<double, 3> Trajectory::clock(double t) const {
  if (!has_clock_) return {t, 1.0, 0.0};
  // m(t) = t - lost(t); g = lost' is the fraction of the motion held back (1 = standing still).
  const double r = ramp_;
  double lost = 0.0, g = 0.0, dg = 0.0;
  if (hover_ > 0.0) {
    if (t < hover_) {
      lost += t;
      g += 1.0;
    } else if (t < hover_ + r) {
      const double x = (t - hover_) / r;
      lost += hover_ + r * (x - smoother_int(x));
      g += 1.0 - smoother(x);
      dg -= smoother_d(x) / r;
    } else {
      lost += hover_ + 0.5 * r;
    }
  }
  for (const Stop& s : stops_) {
    const double a = s.t_stop, b = s.t_go;
    if (t < a - r) break;  // stops are in time order
    if (t < a) {
      const double x = (t - (a - r)) / r;
      lost += r * smoother_int(x);
      g += smoother(x);
      dg += smoother_d(x) / r;
    } else if (t < b) {
      lost += 0.5 * r + (t - a);
      g += 1.0;
    } else if (t < b + r) {
      const double x = (t - b) / r;
      lost += 0.5 * r + (b - a) + r * (x - smoother_int(x));
      g += 1.0 - smoother(x);
      dg -= smoother_d(x) / r;
    } else {
      lost += (b - a) + r;
    }
  }
  return {t - lost, 1.0 - g, -dg};
}

BodyState Trajectory::at(double t) const {
  // Motion clock m(t) (= t without hovers and stops), time warp w(m) and their derivatives;
  // u = kappa * w.
  const auto [m, dm, ddm] = clock(t);
  double w = m, dw = 1.0, ddw = 0.0;
  if (beta_ > 0) {
    w = m + beta_ / nu_ * std::sin(nu_ * m + warp_phi_);
    dw = 1.0 + beta_ * std::cos(nu_ * m + warp_phi_);
    ddw = -beta_ * nu_ * std::sin(nu_ * m + warp_phi_);
  }
  if (has_clock_) {  // chain rule to derivatives in t (skipped otherwise: bit-identical old path)
    ddw = ddw * dm * dm + dw * ddm;
    dw *= dm;
  }
  const double u = kappa_ * w, du = kappa_ * dw, ddu = kappa_ * ddw;
  BodyState s;
  for (int k = 0; k < 3; ++k) {
    const auto P = path_[k].eval(u);
    s.p_w[k] = P[0];
    s.v_w[k] = P[1] * du;
    s.a_w[k] = P[2] * du * du + P[1] * ddu;
  }
  if (options_.still) {
    s.v_w.setZero();
    s.a_w.setZero();
  }
  const double ts = options_.still ? 0.0 : m;
  const auto psi = yaw_.eval(ts), th = pitch_.eval(ts), ph = roll_.eval(ts);
  const double dpsi = options_.still ? 0.0 : psi[1] * dm;
  const double dth = options_.still ? 0.0 : th[1] * dm;
  const double dph = options_.still ? 0.0 : ph[1] * dm;
  s.R_w_b = (Eigen::AngleAxisd(psi[0], Eigen::Vector3d::UnitZ()) *
             Eigen::AngleAxisd(th[0], Eigen::Vector3d::UnitY()) *
             Eigen::AngleAxisd(ph[0], Eigen::Vector3d::UnitX()))
                .toRotationMatrix();
  // ZYX Euler rates to the body angular rate.
  const double sph = std::sin(ph[0]), cph = std::cos(ph[0]);
  const double sth = std::sin(th[0]), cth = std::cos(th[0]);
  s.omega_b = Eigen::Vector3d(dph - dpsi * sth, dth * cph + dpsi * cth * sph,
                              -dth * sph + dpsi * cth * cph);
  return s;
}

}  // namespace aquaev::sim
