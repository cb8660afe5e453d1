#pragma once
/// \file Options of the representation module: time surface (Eq. 1), structure-aware metric
/// (Eqs. 2-6), stage-1 Bayesian optimisation (Eqs. 7-14) and stage-2 online search (Eqs. 15-16).
/// Header-only so that pipeline::Config can hold them. Defaults are documented in
/// docs/time-surface.md.

#include <string>
#include <vector>

#include "aquaev/core/params.hpp"

namespace aquaev::representation {

/// Which events a time surface keeps and how it renders them.
enum class PolarityMode {
  kMerged,  ///< one last-timestamp map for both polarities (the paper's TS)
  kOn,      ///< only ON events
  kOff,     ///< only OFF events
  kSigned,  ///< separate ON/OFF maps; renders 128 + 127 (e_on - e_off), never fired = 128
};

/// Time-surface options (Eq. 1).
struct TimeSurfaceOptions {
  PolarityMode polarity = PolarityMode::kMerged;
  bool undistort = false;  ///< remap the rendered TS to an ideal pinhole (Undistorter)

  template <class V>
  void visit(V& v) {
    params::choice(v, "polarity", polarity,
                   {{"merged", PolarityMode::kMerged},
                    {"on", PolarityMode::kOn},
                    {"off", PolarityMode::kOff},
                    {"signed", PolarityMode::kSigned}});
    v("undistort", undistort);
  }
  friend bool operator==(const TimeSurfaceOptions&, const TimeSurfaceOptions&) = default;
};

/// Background-activity filter (representation/event_filter.hpp, docs/denoising.md).
struct BackgroundFilterOptions {
  bool enabled = true;
  /// Support window T [ms]: an event is kept when one of its neighbours fired at most this long
  /// before it. With `adaptive` this is the upper bound of T.
  double window_ms = 50.0;
  int radius = 1;  ///< neighbourhood: the (2 radius + 1)^2 - 1 pixels around the event
  /// Adapt T to the estimated noise rate r: the longest T <= window_ms with
  /// 1 - exp(-n r' T) <= max_noise_pass (n neighbours; r' = r / 2 with same_polarity), never
  /// below min_window_ms.
  bool adaptive = true;
  double max_noise_pass = 0.05;  ///< fraction of noise events allowed to find support
  double min_window_ms = 2.0;
  /// Support must come from an event of the same polarity: an edge fires one polarity along its
  /// length, noise both, so half the noise can support an event and T may be twice as long.
  bool same_polarity = true;
  /// With a known image speed v (the pipeline's median feature flow), T is also at most the time
  /// the image needs to move this far, motion_px / v [px]: a fast scene sweeps its edges over
  /// more pixels per window, which would let the noise there through. 0 = off.
  double motion_px = 2.0;

  template <class V>
  void visit(V& v) {
    v("enabled", enabled);
    v("window_ms", window_ms, params::positive());
    v("radius", radius, params::in(1, 3));
    v("adaptive", adaptive);
    v("max_noise_pass", max_noise_pass, params::open(0.0, 1.0));
    v("min_window_ms", min_window_ms, params::positive());
    v("same_polarity", same_polarity);
    v("motion_px", motion_px, params::non_negative());
  }
  friend bool operator==(const BackgroundFilterOptions&, const BackgroundFilterOptions&) = default;
};

/// Online hot-pixel detection and masking (docs/denoising.md).
struct HotPixelOptions {
  bool enabled = true;
  double min_rate_hz = 20.0;  ///< a pixel below this rate is never hot [events/s]
  /// Hot: count > ratio * (count of the third-busiest of the 8 neighbours + 1).
  double ratio = 8.0;

  template <class V>
  void visit(V& v) {
    v("enabled", enabled);
    v("min_rate_hz", min_rate_hz, params::positive());
    v("ratio", ratio, params::greater_than(1.0));
  }
  friend bool operator==(const HotPixelOptions&, const HotPixelOptions&) = default;
};

/// Event denoising before the time surface (`representation.denoise`).
struct DenoiseOptions {
  bool enabled = true;  ///< false: every event reaches the time surface (the paper's pipeline)
  /// Per-pixel counts are evaluated this often [s]: the hot-pixel mask is renewed and the noise
  /// rate estimated (from pixels that fired alone).
  double period_s = 0.5;
  /// Time constant of the noise-rate estimate (exponential moving average of the periods) [s].
  double noise_time_constant_s = 1.0;
  BackgroundFilterOptions background;
  HotPixelOptions hot_pixels;

  template <class V>
  void visit(V& v) {
    v("enabled", enabled);
    v("period_s", period_s, params::positive());
    v("noise_time_constant_s", noise_time_constant_s, params::positive());
    v.section("background", background);
    v.section("hot_pixels", hot_pixels);
  }
  friend bool operator==(const DenoiseOptions&, const DenoiseOptions&) = default;
};

/// How the structure tensor is integrated (Eq. 2).
enum class Integration {
  kBox,       ///< box filter with the variance of G_rho (fast; default)
  kGaussian,  ///< sampled Gaussian G_rho (radius ceil(2.5 rho))
};

/// Structure-aware metric options (Eqs. 2-6).
struct MetricOptions {
  // Defaults: the fast configuration (half resolution). On the moving-texture test data its
  // argmax of M(tau) equals, within one 1.15x grid step, that of the exact full-resolution metric
  // with sigma_g = 1, rho = 2 (tests/unit/representation; docs/time-surface.md).
  double sigma_g = 0.5;  ///< gradient scale: Gaussian pre-smoothing before central differences [px]
  double rho = 1.0;      ///< structure-tensor integration scale, > sigma_g [px]
  double eta = 10.0;     ///< valid set R = {I > eta} (8-bit TS units, Eq. 6)
  int downscale = 2;     ///< 1 = full resolution; 2 = 2x2 mean first (sigma_g, rho halved)
  Integration integration = Integration::kGaussian;
  double trace_epsilon = 1e-3;  ///< coherence is 0 where Juu + Jvv < this (zero guard)

  template <class V>
  void visit(V& v) {
    v("sigma_g", sigma_g, params::in(0.3, 5.0));
    v("rho", rho, params::in(0.5, 10.0));
    v("eta", eta, params::in(0.0, 254.0));
    v("downscale", downscale, params::in(1, 2));
    params::choice(v, "integration", integration,
                   {{"box", Integration::kBox}, {"gaussian", Integration::kGaussian}});
    v("trace_epsilon", trace_epsilon, params::positive());
  }
  friend bool operator==(const MetricOptions&, const MetricOptions&) = default;
};

/// Stage 1: Bayesian optimisation of M(tau) over [tau_min, tau_max] (Eqs. 7-14).
struct BayesOptOptions {
  int initial_points = 3;        ///< evenly spaced in log tau (quantiles (i+0.5)/n)
  int max_evaluations = 12;      ///< budget of metric evaluations (incl. the initial design)
  double ei_threshold = 1e-3;    ///< stop when max EI (normalised y units) falls below this
  int grid_size = 400;           ///< dense log-tau grid on which EI and the posterior are maximised
  double length_scale = 0.5;     ///< RBF length scale in ln(tau) when not fitted
  bool fit_length_scale = true;  ///< pick the length scale by marginal likelihood from the grid
  std::vector<double> length_scale_grid = {0.2, 0.3, 0.45, 0.7, 1.0, 1.5};
  double signal_variance = 1.0;      ///< RBF amplitude (y is standardised, so 1)
  double noise_sigma = 0.05;         ///< observation noise sigma_eps (standardised y units, Eq. 9)
  double min_fired_fraction = 0.02;  ///< BO waits until this fraction of pixels has fired
  /// ... and until the surface holds this much history [ms] (time since the first packet). With
  /// less, every tau longer than the history renders the same events and M(tau) favours
  /// tau_max: on uwe-sim, BO run after 17-33 ms of data picked 99-100 ms every time.
  double min_history_ms = 200.0;

  template <class V>
  void visit(V& v) {
    v("initial_points", initial_points, params::in(2, 20));
    v("max_evaluations", max_evaluations, params::in(2, 100));
    v("ei_threshold", ei_threshold, params::non_negative());
    v("grid_size", grid_size, params::in(16, 10000));
    v("length_scale", length_scale, params::positive());
    v("fit_length_scale", fit_length_scale);
    v("length_scale_grid", length_scale_grid, params::positive());
    v("signal_variance", signal_variance, params::positive());
    v("noise_sigma", noise_sigma, params::positive());
    v("min_fired_fraction", min_fired_fraction, params::in(0.0, 1.0));
    v("min_history_ms", min_history_ms, params::non_negative());
  }
  friend bool operator==(const BayesOptOptions&, const BayesOptOptions&) = default;
};

/// Stage 2: periodic local search around the active tau and the low-pass update (Eqs. 15-16).
struct OnlineSearchOptions {
  int every_k_packets = 10;  ///< a search round every K packets
  double ratio = 1.25;       ///< r: neighbours tau r^{+-j}, j = 1..N/2
  int num_candidates = 4;    ///< N (even): neighbours of the active tau (the centre is scored too)
  double alpha = 0.3;        ///< base smoothing coefficient of Eq. 15, in (0, 1)
  double gamma = 0.3;        ///< suppression of Eq. 16, in (0, 1)
  double delta = 0.0;        ///< significance threshold of Eq. 16 (M units)
  bool threaded = true;      ///< false = serial mode (search inline, reproducible)

  template <class V>
  void visit(V& v) {
    v("every_k_packets", every_k_packets, params::at_least(1));
    v("ratio", ratio, params::greater_than(1.0));
    v("num_candidates", num_candidates, params::in(2, 20));
    v("alpha", alpha, params::open(0.0, 1.0));
    v("gamma", gamma, params::open(0.0, 1.0));
    v("delta", delta, params::non_negative());
    v("threaded", threaded);
  }
  friend bool operator==(const OnlineSearchOptions&, const OnlineSearchOptions&) = default;
};

/// How the dual-stage controller is run (docs/time-surface.md, section 5).
enum class TauRule {
  /// The paper's: tracking waits for stage 1; tau is frozen until (re-)initialisation succeeds;
  /// stage 2 runs on M(tau) alone.
  kPaper,
  /// Ours: the same two stages on the same M(tau), but tracking never waits (it starts at
  /// tau_init_ms and stage 1 replaces it once min_history_ms of data exists), tau is never frozen,
  /// and tau is held inside bounds from the residual noise and the image speed (TauBoundsOptions);
  /// no search round runs while the image stands still (a hover), so tau keeps its value.
  kBounded,
};

/// Bounds of the kBounded rule. Trail: an edge moving at v px/s stays above eta for
/// tau ln(255 / eta) seconds, i.e. leaves a trail of v tau ln(255 / eta) pixels.
struct TauBoundsOptions {
  /// Upper bound from the residual noise r (after denoising) [events/s/px]: the expected fraction
  /// of pixels showing a noise dot, r tau ln(255 / eta), stays below this.
  double max_noise_fraction = 0.01;
  double max_trail_px = 4.0;  ///< upper bound from the image speed: trail at most this long [px]
  double min_trail_px = 1.5;  ///< lower bound: trail at least this long (if below the upper)
  /// Below this image speed the scene stands still (hover): search rounds are skipped [px/s].
  double hover_speed_px_s = 4.0;

  template <class V>
  void visit(V& v) {
    v("max_noise_fraction", max_noise_fraction, params::open_closed(0.0, 1.0));
    v("max_trail_px", max_trail_px, params::positive());
    v("min_trail_px", min_trail_px, params::non_negative());
    v("hover_speed_px_s", hover_speed_px_s, params::non_negative());
  }
  friend bool operator==(const TauBoundsOptions&, const TauBoundsOptions&) = default;
};

/// The dual-stage tau controller (Sec. III-C).
struct TauOptions {
  double tau_min_ms = 1.0;    ///< lower bound of Eq. 7
  double tau_max_ms = 100.0;  ///< upper bound of Eq. 7
  double tau_init_ms = 20.0;  ///< tau used before stage 1 finishes (and if it is skipped)
  TauRule rule = TauRule::kBounded;
  BayesOptOptions bayes_opt;
  OnlineSearchOptions online;
  TauBoundsOptions bounds;  ///< used by rule kBounded

  template <class V>
  void visit(V& v) {
    v("tau_min_ms", tau_min_ms, params::positive());
    v("tau_max_ms", tau_max_ms, params::positive());
    v("tau_init_ms", tau_init_ms, params::positive());
    params::choice(v, "rule", rule, {{"paper", TauRule::kPaper}, {"bounded", TauRule::kBounded}});
    v.section("bayes_opt", bayes_opt);
    v.section("online", online);
    v.section("bounds", bounds);
  }
  friend bool operator==(const TauOptions&, const TauOptions&) = default;
};

/// The representation section of pipeline::Config.
struct RepresentationOptions {
  DenoiseOptions denoise;
  TimeSurfaceOptions time_surface;
  MetricOptions metric;
  TauOptions tau;

  template <class V>
  void visit(V& v) {
    v.section("denoise", denoise);
    v.section("time_surface", time_surface);
    v.section("metric", metric);
    v.section("tau", tau);
  }
  friend bool operator==(const RepresentationOptions&, const RepresentationOptions&) = default;
};

/// Throws ConfigError when options that are valid one by one contradict each other.
inline void validate(const RepresentationOptions& o) {
  if (o.metric.rho <= o.metric.sigma_g)
    throw ConfigError("representation.metric.rho: must be greater than sigma_g (Eq. 2)");
  if (o.tau.tau_min_ms >= o.tau.tau_max_ms)
    throw ConfigError("representation.tau.tau_min_ms: must be less than tau_max_ms");
  if (o.tau.online.num_candidates % 2 != 0)
    throw ConfigError("representation.tau.online.num_candidates: must be even (symmetric set)");
  if (o.denoise.background.min_window_ms > o.denoise.background.window_ms)
    throw ConfigError("representation.denoise.background.min_window_ms: must not exceed window_ms");
  if (o.tau.bayes_opt.initial_points > o.tau.bayes_opt.max_evaluations)
    throw ConfigError(
        "representation.tau.bayes_opt.initial_points: must not exceed max_evaluations");
}

}  // namespace aquaev::representation
