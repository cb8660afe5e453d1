#include "aquaev/representation/tau_curve.hpp"

#include <cmath>

#include "aquaev/core/error.hpp"

namespace aquaev::representation {

std::vector<double> log_spaced(double lo, double hi, int n) {
  if (!(lo > 0) || !(hi >= lo) || n < 1) throw InputError("log_spaced: need 0 < lo <= hi, n >= 1");
  std::vector<double> v(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i)
    v[static_cast<std::size_t>(i)] =
        n == 1 ? lo : std::exp(std::log(lo) + (std::log(hi) - std::log(lo)) * i / (n - 1));
  return v;
}

std::vector<TauCurvePoint> sweep_tau(const TimeSurface& ts, TimeNs t_ref_ns,
                                     const std::vector<double>& taus_ms,
                                     const MetricOptions& options) {
  TsMetric metric(options);
  cv::Mat image;
  std::vector<TauCurvePoint> out;
  out.reserve(taus_ms.size());
  for (double tau : taus_ms) {
    ts.render(t_ref_ns, tau, image);
    out.push_back({tau, metric.evaluate(image, true)});
  }
  return out;
}

std::size_t argmax_m(const std::vector<TauCurvePoint>& curve) {
  std::size_t best = 0;
  for (std::size_t i = 1; i < curve.size(); ++i)
    if (curve[i].metric.m > curve[best].metric.m) best = i;
  return best;
}

}  // namespace aquaev::representation
