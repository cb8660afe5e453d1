#pragma once
/// \file Trajectory evaluation compatible with evo (github.com/MichaelGrupp/evo):
/// timestamp association (evo sync.associate_trajectories), Umeyama alignment (evo
/// PosePath3D.align), absolute trajectory error (evo APE, translation part) and relative pose
/// error (evo RPE, translation part and rotation angle, consecutive pairs). See
/// docs/evaluation.md for the algorithms and the evo options each option mirrors.

#include <cstddef>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "aquaev/core/params.hpp"
#include "aquaev/eval/trajectory.hpp"

namespace aquaev::eval {

/// How the estimate is aligned to the ground truth before errors are computed.
enum class Align {
  kNone,  ///< no alignment (evo without -a)
  kSe3,   ///< rotation + translation (evo -a)
  kSim3,  ///< rotation + translation + scale (evo -a -s)
};

/// Unit of the RPE pair distance.
enum class DeltaUnit {
  kFrames,  ///< index distance (evo --delta_unit f)
  kMeters,  ///< travelled path length (evo --delta_unit m)
};

/// The RPE pair distance, e.g. "10f" or "1m".
struct RpeDelta {
  double value = 1.0;
  DeltaUnit unit = DeltaUnit::kFrames;
  friend bool operator==(const RpeDelta&, const RpeDelta&) = default;
};

/// Parses "10f", "1m", "0.5m" (a number followed by f or m; frames must be a positive integer).
/// Throws InputError on anything else.
RpeDelta parse_rpe_delta(const std::string& text);
/// "10f" / "1m" (shortest text that parses back to the same value).
std::string to_string(const RpeDelta& d);
/// "none", "se3", "sim3".
std::string to_string(Align a);

/// Options of one evaluation. Defaults are evo's (t_max_diff 0.01 s, t_offset 0, delta 1 frame).
struct EvalOptions {
  Align align = Align::kSe3;     ///< alignment of the estimate to the ground truth
  double t_max_diff_s = 0.01;    ///< largest |t_gt - (t_est + t_offset)| of an associated pair [s]
  double t_offset_s = 0.0;       ///< added to every estimate stamp before association [s]
  std::string rpe_delta = "1f";  ///< RPE pair distance ("<int>f" frames or "<x>m" metres)
  bool exact_stamps = false;     ///< associate on exact integer ns instead of evo's double seconds

  template <class V>
  void visit(V& v) {
    params::choice(v, "align", align,
                   {{"none", Align::kNone}, {"se3", Align::kSe3}, {"sim3", Align::kSim3}});
    v("t_max_diff_s", t_max_diff_s, params::non_negative());
    v("t_offset_s", t_offset_s);
    v("rpe_delta", rpe_delta);
    v("exact_stamps", exact_stamps);
  }
  friend bool operator==(const EvalOptions&, const EvalOptions&) = default;
};

/// Index pairs (gt[i], est[i]) of associated poses, in evo's order.
struct Association {
  std::vector<std::size_t> gt;
  std::vector<std::size_t> est;
  [[nodiscard]] std::size_t size() const { return gt.size(); }
};

/// How stamp differences are computed during association.
enum class StampArithmetic {
  kEvo,      ///< double seconds exactly as evo parses the file, rounded differences (default)
  kExactNs,  ///< exact integer nanoseconds (max_diff and offset rounded to ns)
};

/// File formats the trajectories were read from (evo's double seconds depend on them).
struct StampFormats {
  TrajectoryFormat gt = TrajectoryFormat::kTum;
  TrajectoryFormat est = TrajectoryFormat::kTum;
};

/// The double seconds evo reads for a stamp: TUM text -> correctly rounded t_ns * 1e-9 (exact
/// for texts with at most 9 decimals); EuRoC -> double(t_ns) / 1e9.
double evo_seconds(TimeNs t_ns, TrajectoryFormat format);

/// evo's associate_trajectories: the trajectory with fewer poses (the estimate when both have the
/// same number) is iterated in file order; each of its stamps is paired with the nearest stamp of
/// the other trajectory (numpy argmin: the first such pose on a tie) when |difference| <=
/// max_diff. A pose of the longer trajectory can be used by several pairs; stamps need not be
/// sorted. Estimate stamps are shifted by +offset. With kEvo the differences are rounded exactly
/// as evo rounds them, so ties and pairs at exactly max_diff are decided as evo decides them.
Association associate(const Trajectory& gt, const Trajectory& est, double max_diff_s,
                      double offset_s = 0.0, StampArithmetic arithmetic = StampArithmetic::kEvo,
                      StampFormats formats = {});

/// Similarity transform p_gt ~ scale * R * p_est + t.
struct Alignment {
  Align mode = Align::kNone;
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  double scale = 1.0;
  /// The 4x4 matrix [scale*R t; 0 1].
  [[nodiscard]] Eigen::Matrix4d matrix() const;
};

/// Umeyama least-squares alignment of est positions onto gt positions (Eigen::umeyama; same
/// algorithm as evo's geometry.umeyama_alignment). Throws InputError when there are fewer than
/// 3 points or the covariance is degenerate (rank < 2, as evo checks).
Alignment align_positions(const std::vector<Eigen::Vector3d>& est,
                          const std::vector<Eigen::Vector3d>& gt, Align mode);

/// Weighted Umeyama alignment: minimises sum_k w_k |gt_k - (s R est_k + t)|^2 (weighted means and
/// cross-covariance, the same SVD and sign rule). Equal weights give align_positions' result.
/// Weights must be non-negative with a positive sum; zero-weight pairs do not count. Throws
/// InputError like align_positions (fewer than 3 weighted points, degenerate covariance).
Alignment align_positions_weighted(const std::vector<Eigen::Vector3d>& est,
                                   const std::vector<Eigen::Vector3d>& gt,
                                   const std::vector<double>& weights, Align mode);

/// Applies an alignment to poses: p' = s R p + t, q' = R q (evo scale() then transform()).
Trajectory apply_alignment(const Trajectory& traj, const Alignment& a);

/// evo's statistics of an error vector (std is the population standard deviation, numpy.std).
struct ErrorStats {
  double rmse = 0.0, mean = 0.0, median = 0.0, std = 0.0, min = 0.0, max = 0.0;
  std::size_t n = 0;
};
/// Statistics of errors (all zero with n = 0 for an empty vector).
ErrorStats compute_stats(const std::vector<double>& errors);

/// Associated, aligned pair of trajectories (the common input of ATE and RPE).
struct AlignedPair {
  Trajectory gt;        ///< associated ground-truth poses, in association order
  Trajectory est;       ///< associated estimate poses after alignment
  Association assoc;    ///< indices into the input trajectories
  Alignment alignment;  ///< transform applied to the estimate
};

/// Associates and aligns. Throws InputError when fewer than 3 poses are associated.
AlignedPair associate_and_align(const Trajectory& gt, const Trajectory& est, const EvalOptions& opt,
                                StampFormats formats = {});

/// Absolute trajectory error (translation part, evo APE after alignment).
struct AteResult {
  Alignment alignment;
  ErrorStats stats;               ///< of errors [m]
  std::vector<double> errors;     ///< ||p_est' - p_gt|| per associated pair [m]
  std::vector<TimeNs> stamps_ns;  ///< estimate stamp of each pair (evo's timestamps array)
  std::size_t n_gt = 0, n_est = 0;
};

/// The time each pose of a stamp-sorted list stands for [s]: half the interval to each neighbour;
/// an interval longer than max_gap_s is not covered (as RunSummary::coverage counts it) and gives
/// nothing to either end. The weights sum to the covered time.
std::vector<double> time_weights(const std::vector<TimeNs>& stamps_ns, double max_gap_s);

/// ATE with every second of the estimate weighted alike instead of every pose: the same
/// association, then the weighted alignment and a weighted RMSE with time_weights of the
/// associated estimate stamps. The per-pose ATE (evo's) depends on the pose rate: an estimate with
/// poses at 60 Hz in hovers and at 20 Hz in motion counts each hover second three times; this
/// one does not (docs/evaluation.md, "Time-weighted ATE").
struct TimeWeightedAte {
  Alignment alignment;
  double rmse_m = 0.0;     ///< sqrt(sum w e^2 / sum w) [m]
  double covered_s = 0.0;  ///< sum of the weights [s]
  std::size_t n = 0;       ///< associated poses with a positive weight
};
/// Throws InputError as compute_ate does, and when the covered time is zero.
TimeWeightedAte compute_ate_time_weighted(const Trajectory& gt, const Trajectory& est,
                                          const EvalOptions& opt, double max_gap_s,
                                          StampFormats formats = {});

/// Relative pose error over pairs (i, j) chosen on the aligned estimate as evo does
/// (pairs_from_reference = false, all_pairs = false).
struct RpeResult {
  RpeDelta delta;
  ErrorStats translation;           ///< ||trans((Q_i^-1 Q_j)^-1 (P_i^-1 P_j))|| [m]
  ErrorStats rotation_deg;          ///< rotation angle of the same error pose [deg]
  std::vector<std::size_t> first;   ///< i of each pair (index into the associated poses)
  std::vector<std::size_t> second;  ///< j of each pair
};

/// ATE after associate_and_align (evo_ape translation_part with -a / -as / nothing).
AteResult compute_ate(const Trajectory& gt, const Trajectory& est, const EvalOptions& opt,
                      StampFormats formats = {});
/// ATE of an already associated and aligned pair.
AteResult compute_ate(const AlignedPair& pair);

/// evo's consecutive RPE pairs over poses: frames: ids 0, d, 2d, ...; metres: the running path
/// length is reset at every id where it reaches delta (the first id is where it first does).
std::vector<std::pair<std::size_t, std::size_t>> rpe_pairs(const Trajectory& poses,
                                                           const RpeDelta& delta);

/// RPE after associate_and_align (evo_rpe with the same alignment, trans_part and angle_deg).
/// The result has n = 0 when the delta yields no pair.
RpeResult compute_rpe(const Trajectory& gt, const Trajectory& est, const EvalOptions& opt,
                      StampFormats formats = {});
/// RPE of an already associated and aligned pair.
RpeResult compute_rpe(const AlignedPair& pair, const RpeDelta& delta);

/// Statistics as {"rmse", "mean", "median", "std", "min", "max", "n"}.
nlohmann::json to_json(const ErrorStats& s);
/// {"mode", "rotation" (3x3 rows), "translation", "scale"}.
nlohmann::json to_json(const Alignment& a);
/// {"align", "alignment", "ate", "association", "rpe"} as `aquaev eval --json` prints it;
/// "rpe" is null when there was no RPE pair.
nlohmann::json to_json(const AteResult& ate, const RpeResult& rpe, const EvalOptions& opt);

}  // namespace aquaev::eval
