#include <cmath>
#include <functional>
#include <numbers>

#include <gtest/gtest.h>

#include "aquaev/representation/bayes_opt.hpp"

namespace aquaev::representation {
namespace {

TEST(GaussianProcess, TwoPointPosteriorMatchesHandComputation) {
  const double l = 1.0, s2 = 1.0, sn = 0.1;
  GaussianProcess1D gp(l, s2, sn);
  gp.fit({0.0, 1.0}, {1.0, 2.0});
  // By hand: K + sn^2 I = [[a, b], [b, a]], a = 1.01, b = exp(-0.5).
  const double a = 1.0 + sn * sn, b = std::exp(-0.5);
  const double det = a * a - b * b;
  auto inv = [&](double k1, double k2, double y1, double y2) {  // k^T (K + sn^2 I)^-1 y
    return (k1 * (a * y1 - b * y2) + k2 * (-b * y1 + a * y2)) / det;
  };
  for (double x : {-0.7, 0.0, 0.5, 1.3, 3.0}) {
    const double k1 = std::exp(-0.5 * x * x), k2 = std::exp(-0.5 * (x - 1) * (x - 1));
    const auto p = gp.predict(x);
    EXPECT_NEAR(p.mean, inv(k1, k2, 1.0, 2.0), 1e-12) << x;         // Eq. 11
    EXPECT_NEAR(p.variance, s2 - inv(k1, k2, k1, k2), 1e-12) << x;  // Eq. 12
  }
  // Far away the posterior returns to the prior (zero mean, signal variance).
  EXPECT_NEAR(gp.predict(50.0).mean, 0.0, 1e-12);
  EXPECT_NEAR(gp.predict(50.0).variance, s2, 1e-12);
}

TEST(ExpectedImprovement, KnownValues) {
  // z = 0: EI = sigma phi(0).
  EXPECT_NEAR(expected_improvement(1.0, 2.0, 1.0), 2.0 / std::sqrt(2 * std::numbers::pi), 1e-12);
  // Certain improvement, no spread: mu - f+.
  EXPECT_NEAR(expected_improvement(3.0, 0.0, 1.0), 2.0, 1e-12);
  EXPECT_EQ(expected_improvement(0.0, 0.0, 1.0), 0.0);
  // z = 1: (mu - f) Phi(1) + sigma phi(1).
  const double want = 1.0 * 0.8413447460685429 + 1.0 * 0.24197072451914337;
  EXPECT_NEAR(expected_improvement(2.0, 1.0, 1.0), want, 1e-12);
  EXPECT_GT(expected_improvement(0.0, 1.0, 1.0), expected_improvement(0.0, 0.5, 1.0));
}

struct TestFunction {
  const char* name;
  double argmax_ms;
  std::function<double(double)> f;
};

TEST(BayesOpt, FindsTheMaximiserOfKnownFunctionsWithin2Percent) {
  const std::vector<TestFunction> cases = {
      {"log-gaussian bump", 17.0,
       [](double t) {
         const double d = std::log(t / 17.0);
         return std::exp(-d * d / 0.5);
       }},
      {"gamma-like t exp(-t/23)", 23.0, [](double t) { return t * std::exp(-t / 23.0); }},
      {"bimodal, global at 40", 40.0,
       [](double t) {
         const double a = std::log(t / 40.0), b = std::log(t / 3.0);
         return std::exp(-a * a / 0.3) + 0.6 * std::exp(-b * b / 0.2);
       }},
      {"M-like ratio, peak at 4.5", 4.5,
       [](double t) {
         const double u = t / 4.5;
         return u / (1.0 + u * u);
       }},
      {"near the lower bound", 1.6,
       [](double t) {
         const double d = std::log(t / 1.6);
         return 1.0 - d * d;
       }},
  };
  BayesOptOptions o;
  o.max_evaluations = 15;
  const BayesOpt1D bo(o, 1.0, 100.0);
  for (const auto& c : cases) {
    const auto r = bo.maximise(c.f);
    EXPECT_LE(r.evaluations, 15) << c.name;
    EXPECT_NEAR(r.tau_ms, c.argmax_ms, 0.02 * c.argmax_ms) << c.name;
    EXPECT_EQ(r.taus_ms.size(), static_cast<std::size_t>(r.evaluations));
    EXPECT_DOUBLE_EQ(r.m, c.f(r.tau_ms));
  }
}

TEST(BayesOpt, IsDeterministicAndStopsOnTheEiThreshold) {
  BayesOptOptions o;
  o.max_evaluations = 30;
  o.ei_threshold = 1e-3;
  const BayesOpt1D bo(o, 1.0, 100.0);
  auto f = [](double t) {
    const double d = std::log(t / 9.0);
    return std::exp(-d * d);
  };
  const auto a = bo.maximise(f), b = bo.maximise(f);
  EXPECT_EQ(a.taus_ms, b.taus_ms);
  EXPECT_EQ(a.tau_ms, b.tau_ms);
  EXPECT_TRUE(a.stopped_by_ei);
  EXPECT_LT(a.evaluations, 30);
  EXPECT_EQ(a.grid_taus_ms.size(), static_cast<std::size_t>(o.grid_size));
}

TEST(BayesOpt, RejectsBadBounds) {
  EXPECT_THROW(BayesOpt1D(BayesOptOptions{}, 10.0, 5.0), ConfigError);
  EXPECT_THROW(GaussianProcess1D(0.0, 1.0, 0.1), InputError);
}

}  // namespace
}  // namespace aquaev::representation
