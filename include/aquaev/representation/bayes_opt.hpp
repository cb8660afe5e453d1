#pragma once
/// \file Stage 1 of the tau controller: a 1-D Gaussian process (Eqs. 8-12) and Bayesian
/// optimisation with Expected Improvement (Eqs. 13-14) over ln(tau) in [tau_min, tau_max] (Eq. 7).

#include <functional>
#include <vector>

#include <Eigen/Core>

#include "aquaev/representation/options.hpp"

namespace aquaev::representation {

/// Zero-mean GP regression in one dimension with the RBF kernel
/// k(a, b) = s^2 exp(-(a - b)^2 / (2 l^2)) and Gaussian observation noise sigma_eps (Eq. 10).
class GaussianProcess1D {
 public:
  GaussianProcess1D(double length_scale, double signal_variance, double noise_sigma);

  /// Conditions on observations D_n = {(x_i, y_i)} (Eq. 9). Throws InputError on empty input or
  /// mismatched sizes.
  void fit(const std::vector<double>& x, const std::vector<double>& y);

  /// Posterior mean (Eq. 11) and variance (Eq. 12) at x.
  struct Prediction {
    double mean = 0.0;
    double variance = 0.0;
  };
  [[nodiscard]] Prediction predict(double x) const;
  /// ln p(y | X) of the fitted data (for choosing the length scale).
  [[nodiscard]] double log_marginal_likelihood() const;
  [[nodiscard]] double kernel(double a, double b) const;
  [[nodiscard]] double length_scale() const { return length_scale_; }

 private:
  double length_scale_, signal_variance_, noise_variance_;
  std::vector<double> x_;
  Eigen::MatrixXd L_;      // Cholesky factor of K + sigma_eps^2 I
  Eigen::VectorXd alpha_;  // (K + sigma_eps^2 I)^-1 y
  Eigen::VectorXd y_;
};

/// Expected Improvement of a maximisation (Eqs. 13-14); 0 when sigma <= 0 and mu <= f_best.
double expected_improvement(double mu, double sigma, double f_best);

/// Outcome of stage 1.
struct BayesOptResult {
  double tau_ms = 0.0;         ///< best evaluated tau (the tau prior)
  double m = 0.0;              ///< M(tau_ms)
  int evaluations = 0;         ///< metric evaluations used
  bool stopped_by_ei = false;  ///< true when max EI fell below the threshold before the budget
  double length_scale = 0.0;   ///< RBF length scale of the final surrogate [ln tau]
  std::vector<double> taus_ms, values;  ///< evaluation order
  /// The final surrogate on the search grid (de-normalised to M units), for plots.
  std::vector<double> grid_taus_ms, posterior_mean, posterior_sigma;
};

/// Deterministic BO of f(tau) over [tau_min_ms, tau_max_ms] in ln(tau).
///
/// y is standardised (zero mean, unit variance of the observations so far) before the zero-mean
/// GP sees it; EI, its threshold and sigma_eps are in those units. Design: initial_points at the
/// quantiles (i + 0.5) / n of the ln-tau range, snapped to the grid. Then EI is maximised on the
/// grid until max EI < ei_threshold or max_evaluations is used; finally the posterior-mean
/// maximiser is evaluated (if budget remains) and the best evaluated point is returned.
class BayesOpt1D {
 public:
  BayesOpt1D(BayesOptOptions options, double tau_min_ms, double tau_max_ms);
  [[nodiscard]] BayesOptResult maximise(const std::function<double(double)>& f) const;

 private:
  BayesOptOptions options_;
  double lo_, hi_;  // ln(tau_ms) bounds
};

}  // namespace aquaev::representation
