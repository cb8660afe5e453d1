#include "aquaev/representation/bayes_opt.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include <Eigen/Cholesky>

#include "aquaev/core/error.hpp"

namespace aquaev::representation {

GaussianProcess1D::GaussianProcess1D(double length_scale, double signal_variance,
                                     double noise_sigma)
    : length_scale_(length_scale),
      signal_variance_(signal_variance),
      noise_variance_(noise_sigma * noise_sigma) {
  if (!(length_scale > 0) || !(signal_variance > 0) || !(noise_sigma > 0))
    throw InputError("gaussian process: hyperparameters must be positive");
}

double GaussianProcess1D::kernel(double a, double b) const {
  const double d = (a - b) / length_scale_;
  return signal_variance_ * std::exp(-0.5 * d * d);
}

void GaussianProcess1D::fit(const std::vector<double>& x, const std::vector<double>& y) {
  if (x.empty() || x.size() != y.size())
    throw InputError("gaussian process: need matching, non-empty x and y");
  const auto n = static_cast<Eigen::Index>(x.size());
  Eigen::MatrixXd K(n, n);
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index j = 0; j < n; ++j)
      K(i, j) = kernel(x[static_cast<std::size_t>(i)], x[static_cast<std::size_t>(j)]);
  K.diagonal().array() += noise_variance_;  // K + sigma_eps^2 I (Eqs. 11-12)
  Eigen::LLT<Eigen::MatrixXd> llt(K);
  L_ = llt.matrixL();
  y_ = Eigen::Map<const Eigen::VectorXd>(y.data(), n);
  alpha_ = llt.solve(y_);
  x_ = x;
}

GaussianProcess1D::Prediction GaussianProcess1D::predict(double x) const {
  const auto n = static_cast<Eigen::Index>(x_.size());
  Eigen::VectorXd k(n);
  for (Eigen::Index i = 0; i < n; ++i) k(i) = kernel(x, x_[static_cast<std::size_t>(i)]);
  Prediction p;
  p.mean = k.dot(alpha_);  // Eq. 11
  const Eigen::VectorXd v = L_.triangularView<Eigen::Lower>().solve(k);
  p.variance = std::max(0.0, kernel(x, x) - v.squaredNorm());  // Eq. 12
  return p;
}

double GaussianProcess1D::log_marginal_likelihood() const {
  const double n = static_cast<double>(x_.size());
  return -0.5 * y_.dot(alpha_) - L_.diagonal().array().log().sum() -
         0.5 * n * std::log(2.0 * std::numbers::pi);
}

double expected_improvement(double mu, double sigma, double f_best) {
  const double imp = mu - f_best;
  if (!(sigma > 1e-12)) return std::max(0.0, imp);
  const double z = imp / sigma;  // Eq. 14
  const double cdf = 0.5 * std::erfc(-z / std::numbers::sqrt2);
  const double pdf = std::exp(-0.5 * z * z) / std::sqrt(2.0 * std::numbers::pi);
  return imp * cdf + sigma * pdf;  // Eq. 13
}

BayesOpt1D::BayesOpt1D(BayesOptOptions options, double tau_min_ms, double tau_max_ms)
    : options_(std::move(options)) {
  if (!(tau_min_ms > 0) || !(tau_max_ms > tau_min_ms))
    throw ConfigError("tau: need 0 < tau_min_ms < tau_max_ms");
  if (options_.initial_points < 1 || options_.max_evaluations < options_.initial_points ||
      options_.grid_size < 2)
    throw ConfigError("tau.bayes_opt: inconsistent initial_points / max_evaluations / grid_size");
  lo_ = std::log(tau_min_ms);
  hi_ = std::log(tau_max_ms);
}

BayesOptResult BayesOpt1D::maximise(const std::function<double(double)>& f) const {
  const int G = options_.grid_size;
  std::vector<double> grid(static_cast<std::size_t>(G));
  for (int j = 0; j < G; ++j) grid[static_cast<std::size_t>(j)] = lo_ + (hi_ - lo_) * j / (G - 1);
  std::vector<char> used(grid.size(), 0);
  std::vector<double> xs, ys;
  BayesOptResult r;
  auto evaluate = [&](int j) {
    used[static_cast<std::size_t>(j)] = 1;
    const double x = grid[static_cast<std::size_t>(j)];
    const double y = f(std::exp(x));
    xs.push_back(x);
    ys.push_back(y);
    r.taus_ms.push_back(std::exp(x));
    r.values.push_back(y);
  };
  for (int i = 0; i < options_.initial_points; ++i) {
    const double q = (i + 0.5) / options_.initial_points;
    const int j = static_cast<int>(std::lround(q * (G - 1)));
    if (!used[static_cast<std::size_t>(j)]) evaluate(j);
  }

  // Standardisation of y and the surrogate fitted to it.
  double mean = 0.0, scale = 1.0;
  auto fit_surrogate = [&]() {
    const double n = static_cast<double>(ys.size());
    mean = 0.0;
    for (double y : ys) mean += y;
    mean /= n;
    double var = 0.0;
    for (double y : ys) var += (y - mean) * (y - mean);
    const double sd = std::sqrt(var / n);
    scale = sd > 1e-12 * std::max(1.0, std::abs(mean)) ? sd : 1.0;
    std::vector<double> z(ys.size());
    for (std::size_t i = 0; i < ys.size(); ++i) z[i] = (ys[i] - mean) / scale;
    std::vector<double> scales = {options_.length_scale};
    if (options_.fit_length_scale && !options_.length_scale_grid.empty())
      scales = options_.length_scale_grid;
    GaussianProcess1D best(scales.front(), options_.signal_variance, options_.noise_sigma);
    double best_lml = -std::numeric_limits<double>::infinity();
    for (double l : scales) {
      GaussianProcess1D gp(l, options_.signal_variance, options_.noise_sigma);
      gp.fit(xs, z);
      const double lml = gp.log_marginal_likelihood();
      if (lml > best_lml) {
        best_lml = lml;
        best = gp;
      }
    }
    return std::make_pair(best, *std::max_element(z.begin(), z.end()));
  };

  while (static_cast<int>(ys.size()) < options_.max_evaluations) {
    const auto [gp, f_best] = fit_surrogate();
    int arg = -1;
    double best_ei = -1.0;
    for (int j = 0; j < G; ++j) {
      if (used[static_cast<std::size_t>(j)]) continue;
      const auto p = gp.predict(grid[static_cast<std::size_t>(j)]);
      const double ei = expected_improvement(p.mean, std::sqrt(p.variance), f_best);
      if (ei > best_ei) {
        best_ei = ei;
        arg = j;
      }
    }
    if (arg < 0 || best_ei < options_.ei_threshold) {
      r.stopped_by_ei = arg >= 0;
      break;
    }
    evaluate(arg);
  }

  // Posterior-mean maximiser, evaluated when budget remains; then the best evaluated point.
  auto [gp, f_best] = fit_surrogate();
  (void)f_best;
  int arg_mean = 0;
  double best_mean = -std::numeric_limits<double>::infinity();
  r.grid_taus_ms.resize(grid.size());
  r.posterior_mean.resize(grid.size());
  r.posterior_sigma.resize(grid.size());
  for (int j = 0; j < G; ++j) {
    const auto p = gp.predict(grid[static_cast<std::size_t>(j)]);
    r.grid_taus_ms[static_cast<std::size_t>(j)] = std::exp(grid[static_cast<std::size_t>(j)]);
    r.posterior_mean[static_cast<std::size_t>(j)] = mean + scale * p.mean;
    r.posterior_sigma[static_cast<std::size_t>(j)] = scale * std::sqrt(p.variance);
    if (p.mean > best_mean) {
      best_mean = p.mean;
      arg_mean = j;
    }
  }
  if (!used[static_cast<std::size_t>(arg_mean)] &&
      static_cast<int>(ys.size()) < options_.max_evaluations)
    evaluate(arg_mean);
  const auto best =
      static_cast<std::size_t>(std::distance(ys.begin(), std::max_element(ys.begin(), ys.end())));
  r.tau_ms = std::exp(xs[best]);
  r.m = ys[best];
  r.evaluations = static_cast<int>(ys.size());
  r.length_scale = gp.length_scale();
  return r;
}

}  // namespace aquaev::representation
