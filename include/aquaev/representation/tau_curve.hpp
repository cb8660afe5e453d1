#pragma once
/// \file M(tau) and the Fig. 2 statistics over a range of tau on one surface (`aquaev tau-curve`).

#include <vector>

#include "aquaev/representation/time_surface.hpp"
#include "aquaev/representation/ts_metric.hpp"

namespace aquaev::representation {

/// n values log-spaced over [lo, hi] (n >= 2; n == 1 gives {lo}).
std::vector<double> log_spaced(double lo, double hi, int n);

/// One sample of the curve.
struct TauCurvePoint {
  double tau_ms = 0.0;
  MetricResult metric;  ///< with entropy
};

/// Renders ts at t_ref for every tau and evaluates the metric (with entropy).
std::vector<TauCurvePoint> sweep_tau(const TimeSurface& ts, TimeNs t_ref_ns,
                                     const std::vector<double>& taus_ms,
                                     const MetricOptions& options);

/// Index of the largest M in a curve (first on ties; 0 for an empty curve).
std::size_t argmax_m(const std::vector<TauCurvePoint>& curve);

}  // namespace aquaev::representation
