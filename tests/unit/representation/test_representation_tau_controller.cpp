#include <atomic>
#include <cmath>
#include <condition_variable>
#include <mutex>

#include <gtest/gtest.h>

#include "aquaev/core/time.hpp"
#include "aquaev/representation/synthetic_events.hpp"
#include "aquaev/representation/tau_controller.hpp"

namespace aquaev::representation {
namespace {

TEST(LowPass, FollowsEqs15And16OnHandValues) {
  OnlineSearchOptions o;
  o.alpha = 0.4;
  o.gamma = 0.5;
  o.delta = 0.01;
  // Improvement: alpha_eff = alpha -> 0.6 * 10 + 0.4 * 20 = 14.
  EXPECT_DOUBLE_EQ(low_pass_update(10.0, 20.0, 0.50, 0.60, o), 14.0);
  // Within delta (stable): still alpha.
  EXPECT_DOUBLE_EQ(low_pass_update(10.0, 20.0, 0.50, 0.495, o), 14.0);
  // Worse by more than delta: gamma alpha = 0.2 -> 0.8 * 10 + 0.2 * 20 = 12.
  EXPECT_DOUBLE_EQ(low_pass_update(10.0, 20.0, 0.50, 0.48, o), 12.0);
}

TEST(LocalSearch, SymmetricCandidatesClampedToTheBounds) {
  OnlineSearchOptions o;
  o.ratio = 2.0;
  o.num_candidates = 4;
  const auto c = local_candidates(8.0, o, 1.0, 100.0);
  ASSERT_EQ(c.size(), 4u);
  EXPECT_DOUBLE_EQ(c[0], 2.0);
  EXPECT_DOUBLE_EQ(c[1], 4.0);
  EXPECT_DOUBLE_EQ(c[2], 16.0);
  EXPECT_DOUBLE_EQ(c[3], 32.0);
  const auto d = local_candidates(80.0, o, 1.0, 100.0);
  EXPECT_DOUBLE_EQ(d[3], 100.0);
}

TEST(LocalSearch, RoundMovesTowardsTheBetterNeighbour) {
  OnlineSearchOptions o;  // alpha 0.3
  auto score = [](double t) {
    const double d = std::log(t / 30.0);
    return -d * d;
  };
  const auto r = run_search_round(score, 10.0, o, 1.0, 100.0);
  EXPECT_DOUBLE_EQ(r.tau_hat_ms, 10.0 * o.ratio * o.ratio);
  EXPECT_DOUBLE_EQ(r.alpha_eff, o.alpha);
  EXPECT_DOUBLE_EQ(r.tau_after_ms, 0.7 * 10.0 + 0.3 * r.tau_hat_ms);
  // At the optimum every neighbour is worse by more than delta: the step is suppressed.
  const auto s = run_search_round(score, 30.0, o, 1.0, 100.0);
  EXPECT_DOUBLE_EQ(s.alpha_eff, o.gamma * o.alpha);
}

TimeSurface textured_surface(double v, TimeNs* t_ref) {
  MovingTextureOptions o;
  o.vx_px_per_ms = v;
  o.duration_ms = 40.0;
  TimeSurface ts(o.width, o.height);
  ts.update(generate_moving_texture(o));
  *t_ref = from_ms(o.duration_ms);
  return ts;
}

TEST(TauController, BayesOptWaitsForHistory) {
  TimeNs t_ref = 0;
  const TimeSurface ts = textured_surface(0.4, &t_ref);
  TauOptions o;
  o.rule = TauRule::kPaper;
  o.online.threaded = false;
  o.bayes_opt.min_history_ms = 200.0;
  TauController c(o);
  // The first packet starts the clock; BO waits until 200 ms of data have passed.
  EXPECT_EQ(c.on_packet(ts, t_ref), PacketOutcome::kWaiting);
  EXPECT_EQ(c.on_packet(ts, t_ref + from_ms(199.0)), PacketOutcome::kWaiting);
  EXPECT_FALSE(c.bayes_opt_result().has_value());
  EXPECT_EQ(c.on_packet(ts, t_ref + from_ms(200.0)), PacketOutcome::kBayesOptDone);
  EXPECT_TRUE(c.bayes_opt_result().has_value());
}

TEST(TauController, StagesAndSerialModeAreDeterministic) {
  TimeNs t_ref = 0;
  const TimeSurface ts = textured_surface(0.4, &t_ref);
  TauOptions o;
  o.rule = TauRule::kPaper;
  o.online.threaded = false;
  o.online.every_k_packets = 2;
  o.bayes_opt.min_history_ms = 0.0;  // the history gate has its own test
  std::vector<double> runs[2];
  for (auto& taus : runs) {
    TauController c(o);
    EXPECT_EQ(c.stage(), TauStage::kBayesOpt);
    const TimeSurface empty(ts.width(), ts.height());
    EXPECT_EQ(c.on_packet(empty, t_ref), PacketOutcome::kWaiting);
    EXPECT_EQ(c.on_packet(ts, t_ref), PacketOutcome::kBayesOptDone);
    EXPECT_EQ(c.stage(), TauStage::kFrozen);
    const double prior = c.tau_ms();
    EXPECT_GE(prior, o.tau_min_ms);
    EXPECT_LE(prior, o.tau_max_ms);
    ASSERT_TRUE(c.bayes_opt_result().has_value());
    EXPECT_LE(c.bayes_opt_result()->evaluations, o.bayes_opt.max_evaluations);
    // Frozen: tau does not move, whatever arrives.
    for (int i = 0; i < 5; ++i) EXPECT_EQ(c.on_packet(ts, t_ref), PacketOutcome::kNone);
    EXPECT_EQ(c.tau_ms(), prior);
    c.start_online();
    for (int i = 0; i < 10; ++i) {
      const auto out = c.on_packet(ts, t_ref + i);
      EXPECT_EQ(out, i % 2 == 1 ? PacketOutcome::kApplied : PacketOutcome::kNone);
      taus.push_back(c.tau_ms());
    }
    EXPECT_EQ(c.rounds_applied(), 5u);
    c.reset();
    EXPECT_EQ(c.stage(), TauStage::kBayesOpt);
  }
  EXPECT_EQ(runs[0], runs[1]);
}

TEST(TauBounds, NoiseAndMotionBoundTheRange) {
  TauOptions o;
  TauContext c;
  c.eta = 10.0;
  const double life = std::log(255.0 / 10.0);
  // No information: the whole range, and a hover (nothing measurable moves).
  TauBounds b = tau_bounds(o, c);
  EXPECT_EQ(b.lo_ms, o.tau_min_ms);
  EXPECT_EQ(b.hi_ms, o.tau_max_ms);
  EXPECT_TRUE(b.hover);
  // Residual noise: r tau ln(255 / eta) <= max_noise_fraction.
  c.residual_noise_hz = 0.2;
  b = tau_bounds(o, c);
  EXPECT_NEAR(b.hi_ms, o.bounds.max_noise_fraction / (0.2 * life) * 1e3, 1e-9);
  // Moving edges: the trail v tau ln(255 / eta) between min_trail_px and max_trail_px.
  c.residual_noise_hz = 0.0;
  c.image_speed_px_s = 100.0;
  b = tau_bounds(o, c);
  EXPECT_FALSE(b.hover);
  EXPECT_NEAR(b.hi_ms, o.bounds.max_trail_px / (100.0 * life) * 1e3, 1e-9);
  EXPECT_NEAR(b.lo_ms, o.bounds.min_trail_px / (100.0 * life) * 1e3, 1e-9);
  // Faster: shorter; the range never inverts and stays inside [tau_min, tau_max].
  c.image_speed_px_s = 1e6;
  b = tau_bounds(o, c);
  EXPECT_EQ(b.hi_ms, o.tau_min_ms);
  EXPECT_EQ(b.lo_ms, o.tau_min_ms);
  c.image_speed_px_s = o.bounds.hover_speed_px_s * 0.5;
  EXPECT_TRUE(tau_bounds(o, c).hover);
}

TEST(TauController, BoundedRuleNeverHoldsTrackingBackAndHoldsTauInAHover) {
  TimeNs t_ref = 0;
  const TimeSurface ts = textured_surface(0.4, &t_ref);
  TauOptions o;
  o.rule = TauRule::kBounded;
  o.online.threaded = false;
  o.online.every_k_packets = 1;
  o.bayes_opt.min_history_ms = 200.0;
  TauController c(o);
  TauContext ctx;
  ctx.image_speed_px_s = 400.0;  // the texture moves at 0.4 px/ms
  c.set_context(ctx);
  // Before min_history_ms tracking goes on at tau_init (clamped to the bounds): no waiting.
  EXPECT_EQ(c.on_packet(ts, t_ref), PacketOutcome::kNone);
  EXPECT_LE(c.tau_ms(), c.bounds().hi_ms);
  EXPECT_EQ(c.on_packet(ts, t_ref + from_ms(200.0)), PacketOutcome::kBayesOptDone);
  EXPECT_EQ(c.stage(), TauStage::kOnline);  // never frozen
  EXPECT_GE(c.tau_ms(), c.bounds().lo_ms);
  EXPECT_LE(c.tau_ms(), c.bounds().hi_ms);
  EXPECT_EQ(c.on_packet(ts, t_ref + from_ms(201.0)), PacketOutcome::kApplied);
  // A hover: no round, tau keeps its value whatever M(tau) says.
  ctx.image_speed_px_s = -1.0;
  c.set_context(ctx);
  const double held = c.tau_ms();
  const auto rounds = c.rounds_applied();
  for (int i = 0; i < 5; ++i)
    EXPECT_EQ(c.on_packet(ts, t_ref + from_ms(202.0 + i)), PacketOutcome::kNone);
  EXPECT_EQ(c.tau_ms(), held);
  EXPECT_EQ(c.rounds_applied(), rounds);
  // Motion again, ten times faster: tau is pulled into the new bounds at once.
  ctx.image_speed_px_s = 4000.0;
  c.set_context(ctx);
  EXPECT_LE(c.tau_ms(), c.bounds().hi_ms + 1e-12);
  EXPECT_LT(c.tau_ms(), held);
}

/// A scorer the test can hold: while closed, every call waits.
struct Gate {
  std::mutex m;
  std::condition_variable cv;
  bool open = false;
  std::atomic<int> calls{0};
  void wait() {
    ++calls;
    std::unique_lock l(m);
    cv.wait(l, [&] { return open; });
  }
  void release() {
    {
      std::lock_guard l(m);
      open = true;
    }
    cv.notify_all();
  }
};

TEST(TauController, ThreadedModeNeverBlocksTheCaller) {
  Gate gate;
  TauOptions o;
  o.online.threaded = true;
  o.online.every_k_packets = 1;
  auto score = [&gate](const TimeSurface&, TimeNs, double tau) {
    gate.wait();
    const double d = std::log(tau / 50.0);
    return -d * d;
  };
  TauController c(o, MetricOptions{}, score);
  c.freeze();
  c.start_online();
  TimeSurface ts(16, 8);
  EXPECT_EQ(c.on_packet(ts, 1), PacketOutcome::kSubmitted);
  // The worker is stuck inside the scorer; the caller keeps going and is told it is busy.
  for (int i = 0; i < 50; ++i) EXPECT_EQ(c.on_packet(ts, 2 + i), PacketOutcome::kBusy);
  EXPECT_EQ(c.tau_ms(), o.tau_init_ms);  // nothing applied yet
  EXPECT_EQ(c.rounds_skipped_busy(), 50u);
  gate.release();
  c.wait_idle();
  EXPECT_EQ(c.on_packet(ts, 100), PacketOutcome::kApplied);  // picked up (and a new round sent)
  EXPECT_GT(c.tau_ms(), o.tau_init_ms);                      // moved towards 50 ms
  ASSERT_TRUE(c.last_round().has_value());
  EXPECT_EQ(c.last_round()->t_ref_ns, 1);  // the snapshot's time
  c.wait_idle();
}

TEST(TauController, ResetDiscardsARoundInFlight) {
  Gate gate;
  TauOptions o;
  o.online.every_k_packets = 1;
  TauController c(o, MetricOptions{}, [&gate](const TimeSurface&, TimeNs, double t) {
    gate.wait();
    return t;
  });
  c.freeze();
  c.start_online();
  TimeSurface ts(8, 8);
  EXPECT_EQ(c.on_packet(ts, 1), PacketOutcome::kSubmitted);
  c.reset();
  gate.release();
  c.wait_idle();
  c.freeze();
  c.start_online();
  EXPECT_EQ(c.on_packet(ts, 2), PacketOutcome::kSubmitted);  // old result dropped, not applied
  EXPECT_EQ(c.tau_ms(), o.tau_init_ms);
  c.wait_idle();
}

}  // namespace
}  // namespace aquaev::representation
