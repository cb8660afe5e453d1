#include "aquaev/representation/tau_controller.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "aquaev/core/error.hpp"
#include "aquaev/core/time.hpp"

namespace aquaev::representation {

double low_pass_update(double tau_k, double tau_hat, double m_tau_k, double m_tau_hat,
                       const OnlineSearchOptions& o) {
  const double alpha_eff = m_tau_hat >= m_tau_k - o.delta ? o.alpha : o.gamma * o.alpha;  // Eq. 16
  return (1.0 - alpha_eff) * tau_k + alpha_eff * tau_hat;                                 // Eq. 15
}

std::vector<double> local_candidates(double tau_ms, const OnlineSearchOptions& o, double tau_min_ms,
                                     double tau_max_ms) {
  std::vector<double> c;
  const int half = std::max(1, o.num_candidates / 2);
  for (int j = half; j >= 1; --j) c.push_back(tau_ms / std::pow(o.ratio, j));
  for (int j = 1; j <= half; ++j) c.push_back(tau_ms * std::pow(o.ratio, j));
  for (auto& t : c) t = std::clamp(t, tau_min_ms, tau_max_ms);
  return c;
}

SearchRound run_search_round(const std::function<double(double)>& score, double tau_ms,
                             const OnlineSearchOptions& o, double tau_min_ms, double tau_max_ms) {
  SearchRound r;
  r.tau_before_ms = tau_ms;
  r.m_before = score(tau_ms);
  r.candidates_ms = local_candidates(tau_ms, o, tau_min_ms, tau_max_ms);
  r.m_hat = -std::numeric_limits<double>::infinity();
  for (double t : r.candidates_ms) {
    const double m = score(t);
    r.candidate_m.push_back(m);
    if (m > r.m_hat) {
      r.m_hat = m;
      r.tau_hat_ms = t;
    }
  }
  r.alpha_eff = r.m_hat >= r.m_before - o.delta ? o.alpha : o.gamma * o.alpha;
  r.tau_after_ms = std::clamp(low_pass_update(tau_ms, r.tau_hat_ms, r.m_before, r.m_hat, o),
                              tau_min_ms, tau_max_ms);
  return r;
}

TauBounds tau_bounds(const TauOptions& o, const TauContext& c) {
  TauBounds b{o.tau_min_ms, o.tau_max_ms, false};
  const auto& k = o.bounds;
  const double life = std::log(255.0 / std::max(c.eta, 1e-3));  // s of trail per s of tau
  if (c.residual_noise_hz > 0.0) {
    b.hi_ms = std::min(b.hi_ms, k.max_noise_fraction / (c.residual_noise_hz * life) * 1e3);
  }
  // Unknown speed (nothing measurable moves, see TimeSurface::normal_speed) is a hover too.
  b.hover = c.image_speed_px_s < k.hover_speed_px_s;
  if (!b.hover) {
    b.hi_ms = std::min(b.hi_ms, k.max_trail_px / (c.image_speed_px_s * life) * 1e3);
    b.lo_ms = std::max(b.lo_ms, k.min_trail_px / (c.image_speed_px_s * life) * 1e3);
  }
  b.hi_ms = std::clamp(b.hi_ms, o.tau_min_ms, o.tau_max_ms);
  b.lo_ms = std::clamp(b.lo_ms, o.tau_min_ms, b.hi_ms);
  return b;
}

TauController::TauController(TauOptions options, MetricOptions metric, Scorer scorer)
    : options_(std::move(options)),
      scorer_(std::move(scorer)),
      main_eval_(metric),
      worker_eval_(metric),
      tau_ms_(options_.tau_init_ms) {
  if (!(options_.tau_min_ms > 0) || !(options_.tau_max_ms > options_.tau_min_ms))
    throw ConfigError("tau: need 0 < tau_min_ms < tau_max_ms");
  if (options_.online.num_candidates < 2 || options_.online.num_candidates % 2 != 0)
    throw ConfigError("tau.online.num_candidates: must be even and >= 2");
  tau_ms_ = std::clamp(tau_ms_, options_.tau_min_ms, options_.tau_max_ms);
  bounds_ = {options_.tau_min_ms, options_.tau_max_ms, false};
  if (options_.online.threaded) worker_ = std::thread([this] { worker_loop(); });
}

TauController::~TauController() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  cv_.notify_all();
  if (worker_.joinable()) worker_.join();
}

double TauController::score_main(const TimeSurface& ts, TimeNs t, double tau) {
  return scorer_ ? scorer_(ts, t, tau) : main_eval_(ts, t, tau);
}

void TauController::set_context(const TauContext& context) {
  if (!bounded()) return;
  bounds_ = tau_bounds(options_, context);
  if (stage_ != TauStage::kFrozen) tau_ms_ = std::clamp(tau_ms_, bounds_.lo_ms, bounds_.hi_ms);
}

BayesOptResult TauController::run_bayes_opt(const TimeSurface& ts, TimeNs t_ref_ns) {
  // kBounded searches inside the bounds (they are the full range until a context is set).
  const double lo = bounded() ? bounds_.lo_ms : options_.tau_min_ms;
  double hi = bounded() ? bounds_.hi_ms : options_.tau_max_ms;
  if (hi <= lo) hi = lo * 1.01;
  const BayesOpt1D bo(options_.bayes_opt, lo, hi);
  BayesOptResult r = bo.maximise([&](double tau) { return score_main(ts, t_ref_ns, tau); });
  tau_ms_ = r.tau_ms;
  bo_ = r;
  // The paper freezes tau until initialisation succeeds; kBounded goes straight to stage 2.
  stage_ = bounded() ? TauStage::kOnline : TauStage::kFrozen;
  packets_online_ = 0;
  return r;
}

void TauController::freeze() { stage_ = TauStage::kFrozen; }

void TauController::start_online() {
  stage_ = TauStage::kOnline;
  packets_online_ = 0;
}

void TauController::reset() {
  std::lock_guard lock(mutex_);
  ++generation_;  // a round in flight is discarded when it finishes
  result_.reset();
  stage_ = TauStage::kBayesOpt;
  packets_online_ = 0;
}

void TauController::apply(const SearchRound& round) {
  // A threaded round was scored on older bounds: hold the result inside the current ones.
  tau_ms_ =
      bounded() ? std::clamp(round.tau_after_ms, bounds_.lo_ms, bounds_.hi_ms) : round.tau_after_ms;
  last_round_ = round;
  ++rounds_applied_;
}

PacketOutcome TauController::on_packet(const TimeSurface& ts, TimeNs t_ref_ns) {
  switch (stage_) {
    case TauStage::kBayesOpt: {
      // Both rules wait for min_fired_fraction (there is nothing to track before it). The paper's
      // also holds tracking back until min_history_ms of data; kBounded tracks at the current
      // tau meanwhile.
      if (first_packet_ns_ < 0) first_packet_ns_ = t_ref_ns;
      const double fired = static_cast<double>(ts.fired_pixels()) /
                           (static_cast<double>(ts.width()) * static_cast<double>(ts.height()));
      if (fired < options_.bayes_opt.min_fired_fraction) return PacketOutcome::kWaiting;
      if (to_seconds(t_ref_ns - first_packet_ns_) * 1e3 < options_.bayes_opt.min_history_ms)
        return bounded() ? PacketOutcome::kNone : PacketOutcome::kWaiting;
      run_bayes_opt(ts, t_ref_ns);
      return PacketOutcome::kBayesOptDone;
    }
    case TauStage::kFrozen:
      return PacketOutcome::kNone;
    case TauStage::kOnline:
      break;
  }
  PacketOutcome outcome = PacketOutcome::kNone;
  if (options_.online.threaded) {  // pick up a finished round without waiting
    std::optional<SearchRound> done;
    {
      std::lock_guard lock(mutex_);
      if (result_ && result_generation_ == generation_) done = std::move(result_);
      result_.reset();
    }
    if (done) {
      apply(*done);
      outcome = PacketOutcome::kApplied;
    }
  }
  ++packets_online_;
  if (packets_online_ % static_cast<std::uint64_t>(options_.online.every_k_packets) != 0)
    return outcome;
  if (bounded() && bounds_.hover) return outcome;  // nothing moves: M(tau) would fit the noise
  const double lo = bounded() ? bounds_.lo_ms : options_.tau_min_ms;
  const double hi = bounded() ? bounds_.hi_ms : options_.tau_max_ms;
  if (!options_.online.threaded) {
    const auto round = run_search_round([&](double tau) { return score_main(ts, t_ref_ns, tau); },
                                        tau_ms_, options_.online, lo, hi);
    SearchRound r = round;
    r.t_ref_ns = t_ref_ns;
    apply(r);
    return PacketOutcome::kApplied;
  }
  {
    std::unique_lock lock(mutex_, std::try_to_lock);
    if (!lock.owns_lock() || busy_) {
      ++rounds_busy_;
      return outcome == PacketOutcome::kApplied ? outcome : PacketOutcome::kBusy;
    }
    // The worker is idle and does not touch snapshot_ until job_pending_ is set: copy under the
    // lock (a memcpy of the stamp map, ~0.36 MB at 346x260).
    if (snapshot_) {
      *snapshot_ = ts;
    } else {
      snapshot_.emplace(ts);
    }
    job_t_ref_ = t_ref_ns;
    job_tau_ = tau_ms_;
    job_bounds_ = {lo, hi, false};
    job_generation_ = generation_;
    job_pending_ = true;
    busy_ = true;
  }
  cv_.notify_one();
  return outcome == PacketOutcome::kApplied ? outcome : PacketOutcome::kSubmitted;
}

void TauController::wait_idle() {
  std::unique_lock lock(mutex_);
  cv_.wait(lock, [this] { return !busy_; });
}

void TauController::worker_loop() {
  std::unique_lock lock(mutex_);
  for (;;) {
    cv_.wait(lock, [this] { return stop_ || job_pending_; });
    if (stop_) return;
    job_pending_ = false;
    const double tau = job_tau_;
    const TimeNs t_ref = job_t_ref_;
    const std::uint64_t gen = job_generation_;
    const TauBounds range = job_bounds_;
    const TimeSurface& snap = *snapshot_;
    lock.unlock();  // score without holding the lock
    SearchRound r = run_search_round(
        [&](double t) { return scorer_ ? scorer_(snap, t_ref, t) : worker_eval_(snap, t_ref, t); },
        tau, options_.online, range.lo_ms, range.hi_ms);
    r.t_ref_ns = t_ref;
    lock.lock();
    result_ = std::move(r);
    result_generation_ = gen;
    busy_ = false;
    cv_.notify_all();
  }
}

}  // namespace aquaev::representation
