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

/// The dual-stage tau controller (Sec. III-C).
struct TauOptions {
  double tau_min_ms = 1.0;    ///< lower bound of Eq. 7
  double tau_max_ms = 100.0;  ///< upper bound of Eq. 7
  double tau_init_ms = 20.0;  ///< tau used before stage 1 finishes (and if it is skipped)
  BayesOptOptions bayes_opt;
  OnlineSearchOptions online;

  template <class V>
  void visit(V& v) {
    v("tau_min_ms", tau_min_ms, params::positive());
    v("tau_max_ms", tau_max_ms, params::positive());
    v("tau_init_ms", tau_init_ms, params::positive());
    v.section("bayes_opt", bayes_opt);
    v.section("online", online);
  }
  friend bool operator==(const TauOptions&, const TauOptions&) = default;
};

/// The representation section of pipeline::Config.
struct RepresentationOptions {
  TimeSurfaceOptions time_surface;
  MetricOptions metric;
  TauOptions tau;

  template <class V>
  void visit(V& v) {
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
  if (o.tau.bayes_opt.initial_points > o.tau.bayes_opt.max_evaluations)
    throw ConfigError(
        "representation.tau.bayes_opt.initial_points: must not exceed max_evaluations");
}

}  // namespace aquaev::representation
