#include <cmath>
#include <memory>
#include <random>

#include <gtest/gtest.h>

#include "aquaev/core/time.hpp"
#include "aquaev/representation/synthetic_events.hpp"
#include "aquaev/representation/tau_curve.hpp"
#include "aquaev/representation/ts_metric.hpp"

namespace aquaev::representation {
namespace {

/// A time surface of the moving-texture stream at speed v [px/ms], built once per speed.
struct Scene {
  std::unique_ptr<TimeSurface> ts;
  TimeNs t_ref = 0;
};

Scene make_scene(double v, std::uint64_t seed = 3) {
  MovingTextureOptions o;
  o.vx_px_per_ms = v;
  o.vy_px_per_ms = v / 3.0;
  o.duration_ms = std::min(100.0, 30.0 / v);  // ~30 px of motion
  o.seed = seed;
  Scene s;
  s.ts = std::make_unique<TimeSurface>(o.width, o.height);
  s.ts->update(generate_moving_texture(o));
  s.t_ref = from_ms(o.duration_ms);
  return s;
}

class MetricOnScenes : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    slow_ = new Scene(make_scene(0.15));
    fast_ = new Scene(make_scene(0.6));
  }
  static void TearDownTestSuite() {
    delete slow_;
    delete fast_;
  }
  static Scene* slow_;
  static Scene* fast_;
};
Scene* MetricOnScenes::slow_ = nullptr;
Scene* MetricOnScenes::fast_ = nullptr;

TEST(Coherence, ClosedFormEqualsEigenvalueForm) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-5.0, 5.0);
  for (int i = 0; i < 1000; ++i) {
    const double gx = u(rng), gy = u(rng), hx = u(rng), hy = u(rng);
    // A PSD tensor: sum of two gradient outer products.
    const double juu = gx * gx + hx * hx, juv = gx * gy + hx * hy, jvv = gy * gy + hy * hy;
    EXPECT_NEAR(coherence_closed_form(juu, juv, jvv), coherence_from_eigenvalues(juu, juv, jvv),
                1e-9);
  }
  EXPECT_DOUBLE_EQ(coherence_closed_form(4.0, 0.0, 0.0), 1.0);  // one direction
  EXPECT_DOUBLE_EQ(coherence_closed_form(2.0, 0.0, 2.0), 0.0);  // isotropic
  EXPECT_DOUBLE_EQ(coherence_closed_form(0.0, 0.0, 0.0), 0.0);  // zero guard
}

TEST(Metric, HandCasesAndGuards) {
  TsMetric metric;
  const cv::Mat zero(40, 50, CV_8UC1, cv::Scalar(0));
  const auto r0 = metric.evaluate(zero, true);
  EXPECT_EQ(r0.valid_pixels, 0u);
  EXPECT_EQ(r0.m, 0.0);
  EXPECT_EQ(r0.entropy_bits, 0.0);
  // A flat bright image: everything valid, no gradient -> M = 0.
  const cv::Mat flat(40, 50, CV_8UC1, cv::Scalar(200));
  const auto r1 = metric.evaluate(flat);
  EXPECT_GT(r1.valid_pixels, 0u);
  EXPECT_NEAR(r1.m, 0.0, 1e-9);
  // A vertical step edge: coherence ~1 at the edge, M > 0.
  cv::Mat step(40, 50, CV_8UC1, cv::Scalar(30));
  step.colRange(25, 50).setTo(220);
  const auto r2 = metric.evaluate(step);
  EXPECT_GT(r2.m, 0.0);
  EXPECT_THROW(metric.evaluate(cv::Mat(10, 10, CV_32FC1)), InputError);
  // Two-level histogram of equal halves: 1 bit.
  EXPECT_NEAR(histogram_entropy(step), 1.0, 1e-12);
}

TEST(Metric, FullResolutionFastPathMatchesReference) {
  const Scene s = make_scene(0.3, 5);
  MetricOptions exact;
  exact.sigma_g = 1.0;
  exact.rho = 2.0;
  exact.downscale = 1;
  exact.integration = Integration::kGaussian;
  TsMetric fast(exact);
  for (double tau : {2.0, 6.0, 20.0}) {
    const cv::Mat img = s.ts->render(s.t_ref, tau);
    const auto a = fast.evaluate(img), b = evaluate_metric_reference(img, exact);
    EXPECT_EQ(a.valid_pixels, b.valid_pixels);
    EXPECT_NEAR(a.m, b.m, 0.02 * b.m) << tau;  // kernel truncation 2.5 sigma vs 4 sigma
    EXPECT_NEAR(a.mean_gradient, b.mean_gradient, 0.02 * b.mean_gradient);
  }
}

/// The approximations (half resolution, box integration) keep the argmax of M(tau) of the exact
/// full-resolution metric (sigma_g = 1, rho = 2) within one grid step.
TEST_F(MetricOnScenes, ApproximationsKeepTheArgmax) {
  MetricOptions exact;
  exact.sigma_g = 1.0;
  exact.rho = 2.0;
  exact.downscale = 1;
  exact.integration = Integration::kGaussian;
  MetricOptions box_full = exact;
  box_full.integration = Integration::kBox;
  const MetricOptions fast_default;  // downscale 2, sigma_g 0.5, rho 1
  const auto taus = log_spaced(0.5, 100.0, 40);
  for (Scene* s : {slow_, fast_}) {
    std::vector<TauCurvePoint> ref;
    for (double tau : taus)
      ref.push_back({tau, evaluate_metric_reference(s->ts->render(s->t_ref, tau), exact)});
    const auto i_ref = static_cast<long>(argmax_m(ref));
    const auto i_def = static_cast<long>(argmax_m(sweep_tau(*s->ts, s->t_ref, taus, fast_default)));
    const auto i_box = static_cast<long>(argmax_m(sweep_tau(*s->ts, s->t_ref, taus, box_full)));
    EXPECT_LE(std::abs(i_def - i_ref), 1) << taus[i_def] << " vs " << taus[i_ref];
    EXPECT_LE(std::abs(i_box - i_ref), 1) << taus[i_box] << " vs " << taus[i_ref];
  }
}

/// Fig. 2: M(tau) has an interior maximum while the entropy keeps rising through it.
TEST_F(MetricOnScenes, MetricHasInteriorMaximumWhileEntropyRises) {
  const auto taus = log_spaced(0.5, 100.0, 30);
  for (Scene* s : {slow_, fast_}) {
    const auto curve = sweep_tau(*s->ts, s->t_ref, taus, MetricOptions{});
    const std::size_t best = argmax_m(curve);
    ASSERT_GT(best, 2u);
    ASSERT_LT(best, curve.size() - 3);
    EXPECT_GT(curve[best].metric.m, 1.2 * curve.front().metric.m);
    EXPECT_GT(curve[best].metric.m, 1.2 * curve.back().metric.m);
    // Entropy rises monotonically from tau_min to well past the optimum (twice the best tau).
    for (std::size_t i = 1; i < curve.size() && curve[i].tau_ms <= 2.0 * curve[best].tau_ms; ++i)
      EXPECT_GT(curve[i].metric.entropy_bits, curve[i - 1].metric.entropy_bits) << i;
  }
}

TEST_F(MetricOnScenes, FasterMotionPrefersSmallerTau) {
  const auto taus = log_spaced(0.5, 100.0, 30);
  const auto slow = sweep_tau(*slow_->ts, slow_->t_ref, taus, MetricOptions{});
  const auto fast = sweep_tau(*fast_->ts, fast_->t_ref, taus, MetricOptions{});
  const double tau_slow = slow[argmax_m(slow)].tau_ms, tau_fast = fast[argmax_m(fast)].tau_ms;
  EXPECT_LT(tau_fast, 0.5 * tau_slow);  // 4x the speed: well below half the tau
}

}  // namespace
}  // namespace aquaev::representation
