#pragma once
/// \file The dual-stage time-decay controller (Sec. III-C): stage 1 Bayesian optimisation before
/// initialisation (tau then frozen until initialisation succeeds), stage 2 periodic local search
/// with the adaptive low-pass filter (Eqs. 15-16) on an owned worker thread.

#include <condition_variable>
#include <cstdint>
#include <functional>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include <opencv2/core.hpp>

#include "aquaev/representation/bayes_opt.hpp"
#include "aquaev/representation/options.hpp"
#include "aquaev/representation/time_surface.hpp"
#include "aquaev/representation/ts_metric.hpp"

namespace aquaev::representation {

/// Scores one tau on one surface: M(tau) of render(t_ref, tau). Owns its image and metric
/// scratch, so use one per thread.
class TauEvaluator {
 public:
  explicit TauEvaluator(MetricOptions options = {}) : metric_(options) {}
  double operator()(const TimeSurface& ts, TimeNs t_ref_ns, double tau_ms) {
    ts.render(t_ref_ns, tau_ms, image_);
    return metric_.evaluate(image_).m;
  }

 private:
  TsMetric metric_;
  cv::Mat image_;
};

/// Eqs. 15-16: tau_{k+1} = (1 - a) tau_k + a tau_hat with a = alpha when
/// M(tau_hat) >= M(tau_k) - delta and a = gamma alpha otherwise.
double low_pass_update(double tau_k, double tau_hat, double m_tau_k, double m_tau_hat,
                       const OnlineSearchOptions& options);

/// The symmetric candidate set tau r^{+-j}, j = 1..N/2, clamped to [tau_min, tau_max]
/// (ascending; the centre tau itself is not included).
std::vector<double> local_candidates(double tau_ms, const OnlineSearchOptions& options,
                                     double tau_min_ms, double tau_max_ms);

/// One online search round (Fig. 3).
struct SearchRound {
  double tau_before_ms = 0.0;
  double m_before = 0.0;  ///< M(tau_k) on the snapshot
  std::vector<double> candidates_ms, candidate_m;
  double tau_hat_ms = 0.0;  ///< best candidate
  double m_hat = 0.0;
  double alpha_eff = 0.0;
  double tau_after_ms = 0.0;  ///< Eq. 15
  TimeNs t_ref_ns = 0;
};

/// Runs one round: scores the centre and the candidates with `score`, then Eqs. 15-16.
SearchRound run_search_round(const std::function<double(double)>& score, double tau_ms,
                             const OnlineSearchOptions& options, double tau_min_ms,
                             double tau_max_ms);

/// Which stage the controller is in.
enum class TauStage {
  kBayesOpt,  ///< waiting for enough events, then stage 1 runs (synchronously)
  kFrozen,    ///< tau fixed (initialisation in progress)
  kOnline,    ///< stage 2: periodic local search
};

/// What the pipeline knows about the scene, for the kBounded rule (TauBoundsOptions).
struct TauContext {
  double residual_noise_hz = 0.0;  ///< background activity that survives denoising [events/s/px]
  double image_speed_px_s = -1.0;  ///< median normal speed of the edges; < 0 = nothing moves
  double eta = 10.0;               ///< valid-set threshold of the metric [grey levels]
};

/// [lo, hi] of the kBounded rule within [tau_min, tau_max] (lo <= hi always).
struct TauBounds {
  double lo_ms = 0.0, hi_ms = 0.0;
  bool hover = false;  ///< the image stands still: no search round
};
TauBounds tau_bounds(const TauOptions& options, const TauContext& context);

/// What on_packet did.
enum class PacketOutcome {
  kNone,          ///< nothing to do in this stage / packet
  kWaiting,       ///< kBayesOpt: not enough events yet
  kBayesOptDone,  ///< stage 1 ran; tau is the prior, stage is kFrozen
  kSubmitted,     ///< a search round was handed to the worker
  kBusy,          ///< a round was due but the worker was still busy (skipped, not queued)
  kApplied,       ///< a finished round was applied to tau (serial mode: the round just run)
};

/// Owns the tau logic of one camera pair. Not thread-safe itself: call it from the tracking thread
/// only. In threaded mode the tracking thread never waits: on_packet copies the last-timestamp
/// map into a snapshot only when the worker is idle, and picks finished results up without
/// blocking. The worker is started in the constructor and joined in the destructor.
class TauController {
 public:
  /// A custom scorer replaces TauEvaluator (tests); it must be callable from the worker thread.
  using Scorer = std::function<double(const TimeSurface&, TimeNs, double)>;

  TauController(TauOptions options, MetricOptions metric = {}, Scorer scorer = {});
  ~TauController();
  TauController(const TauController&) = delete;
  TauController& operator=(const TauController&) = delete;

  [[nodiscard]] TauStage stage() const { return stage_; }
  /// The active tau [ms].
  [[nodiscard]] double tau_ms() const { return tau_ms_; }
  /// kBounded rule: updates the bounds and holds tau inside them (ignored by kPaper).
  void set_context(const TauContext& context);
  [[nodiscard]] const TauBounds& bounds() const { return bounds_; }

  /// Stage 1 now on `ts` at t_ref: tau becomes the BO result, stage kFrozen.
  BayesOptResult run_bayes_opt(const TimeSurface& ts, TimeNs t_ref_ns);
  /// Skips or ends stage 1 keeping the current tau; stage kFrozen.
  void freeze();
  /// Initialisation succeeded: stage kOnline (periodic search starts counting packets).
  void start_online();
  /// Back to stage 1 (re-initialisation); a round in flight is discarded.
  void reset();
  /// Call once per packet after the surface has been updated with the packet's events.
  PacketOutcome on_packet(const TimeSurface& ts, TimeNs t_ref_ns);
  /// Blocks until no round is in flight (tests and shutdown only; never used by on_packet).
  void wait_idle();

  /// The last applied round, if any.
  [[nodiscard]] const std::optional<SearchRound>& last_round() const { return last_round_; }
  /// The stage-1 result, if it ran.
  [[nodiscard]] const std::optional<BayesOptResult>& bayes_opt_result() const { return bo_; }
  [[nodiscard]] std::uint64_t rounds_applied() const { return rounds_applied_; }
  [[nodiscard]] std::uint64_t rounds_skipped_busy() const { return rounds_busy_; }

 private:
  void worker_loop();
  double score_main(const TimeSurface& ts, TimeNs t, double tau);
  void apply(const SearchRound& round);
  [[nodiscard]] bool bounded() const { return options_.rule == TauRule::kBounded; }

  TauOptions options_;
  Scorer scorer_;
  TauEvaluator main_eval_, worker_eval_;
  TauStage stage_ = TauStage::kBayesOpt;
  double tau_ms_;
  std::uint64_t packets_online_ = 0, rounds_applied_ = 0, rounds_busy_ = 0;
  std::optional<SearchRound> last_round_;
  std::optional<BayesOptResult> bo_;
  TimeNs first_packet_ns_ = -1;  ///< t_ref of the first packet seen (stage-1 history gate)
  TauBounds bounds_;             ///< kBounded: the range tau is held in (else tau_min..tau_max)

  // Hand-off with the worker (guarded by mutex_; the worker never holds it while scoring).
  std::mutex mutex_;
  std::condition_variable cv_;
  bool stop_ = false;
  bool job_pending_ = false;  // snapshot_ holds a job the worker has not started
  bool busy_ = false;         // a job is pending or running
  std::uint64_t generation_ = 0, job_generation_ = 0;
  std::optional<SearchRound> result_;
  std::uint64_t result_generation_ = 0;
  std::optional<TimeSurface> snapshot_;
  TimeNs job_t_ref_ = 0;
  double job_tau_ = 0.0;
  TauBounds job_bounds_;
  std::thread worker_;
};

}  // namespace aquaev::representation
