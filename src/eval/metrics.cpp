#include "aquaev/eval/metrics.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>
#include <numeric>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <fmt/format.h>

#include "aquaev/core/error.hpp"
#include "aquaev/core/time.hpp"

namespace aquaev::eval {
namespace {

/// Fewest associated poses that an evaluation accepts (Umeyama in 3-D needs 3 non-collinear).
constexpr std::size_t kMinAssociated = 3;

/// |a - b| in the arithmetic of T (integers: exact; doubles: rounded as numpy does).
template <class T>
T abs_diff(T a, T b) {
  return a > b ? a - b : b - a;
}

/// Index of the value of `longer` nearest to `t` with numpy argmin semantics (the first index of
/// the smallest difference, differences computed in T). `sorted`: longer is non-decreasing.
/// For sorted input the difference is monotone on each side of lower_bound(t) (rounding is
/// monotone), so only the two neighbours and the equal-difference run before them are examined.
template <class T>
std::size_t nearest_index(const std::vector<T>& longer, bool sorted, T t) {
  if (!sorted) {
    std::size_t best = 0;
    T best_d = abs_diff(longer[0], t);
    for (std::size_t k = 1; k < longer.size(); ++k) {
      const T d = abs_diff(longer[k], t);
      if (d < best_d) {
        best_d = d;
        best = k;
      }
    }
    return best;
  }
  const auto hi =
      static_cast<std::size_t>(std::lower_bound(longer.begin(), longer.end(), t) - longer.begin());
  if (hi == 0) return 0;
  // Left neighbour: walk back over the run with the same difference (duplicates, float ties).
  std::size_t lo = hi - 1;
  const T dl = abs_diff(longer[lo], t);
  while (lo > 0 && abs_diff(longer[lo - 1], t) == dl) --lo;
  if (hi == longer.size()) return lo;
  return dl <= abs_diff(longer[hi], t) ? lo : hi;  // on a tie the earlier index wins
}

/// The association loop shared by both arithmetics: stamps already shifted as evo shifts them.
template <class T>
Association associate_stamps(const std::vector<T>& short_stamps, const std::vector<T>& long_stamps,
                             T max_diff, bool est_longer) {
  Association out;
  const bool sorted = std::is_sorted(long_stamps.begin(), long_stamps.end());
  for (std::size_t i = 0; i < short_stamps.size(); ++i) {
    const std::size_t j = nearest_index(long_stamps, sorted, short_stamps[i]);
    if (abs_diff(long_stamps[j], short_stamps[i]) <= max_diff) {
      out.gt.push_back(est_longer ? i : j);
      out.est.push_back(est_longer ? j : i);
    }
  }
  return out;
}

std::string format_number(double v) {
  char buf[64];
  const auto [p, ec] = std::to_chars(buf, buf + sizeof(buf), v);
  (void)ec;
  return std::string(buf, p);
}

}  // namespace

RpeDelta parse_rpe_delta(const std::string& text) {
  if (text.size() < 2) {
    throw InputError(fmt::format("RPE delta '{}' must be a number followed by f or m", text));
  }
  const char u = text.back();
  const std::string num = text.substr(0, text.size() - 1);
  double v = 0.0;
  const auto [p, ec] = std::from_chars(num.data(), num.data() + num.size(), v);
  if (ec != std::errc() || p != num.data() + num.size() || !std::isfinite(v) || v <= 0.0) {
    throw InputError(
        fmt::format("RPE delta '{}' must be a positive number followed by f or m", text));
  }
  RpeDelta d;
  d.value = v;
  if (u == 'f') {
    if (v != std::floor(v) || v > 1e9) {
      throw InputError(fmt::format("RPE delta '{}': frames must be a positive integer", text));
    }
    d.unit = DeltaUnit::kFrames;
  } else if (u == 'm') {
    d.unit = DeltaUnit::kMeters;
  } else {
    throw InputError(fmt::format("RPE delta '{}' must end in f (frames) or m (metres)", text));
  }
  return d;
}

std::string to_string(const RpeDelta& d) {
  return format_number(d.value) + (d.unit == DeltaUnit::kFrames ? "f" : "m");
}

std::string to_string(Align a) {
  switch (a) {
    case Align::kNone:
      return "none";
    case Align::kSe3:
      return "se3";
    case Align::kSim3:
      return "sim3";
  }
  return "none";
}

double evo_seconds(TimeNs t_ns, TrajectoryFormat format) {
  if (format == TrajectoryFormat::kEuroc) {
    return static_cast<double>(t_ns) / 1e9;  // evo: float(ns text) / 1e9
  }
  // evo: float() of the decimal text, i.e. the correctly rounded value of t_ns * 1e-9.
  const std::string text = format_seconds(t_ns);
  double v = 0.0;
  std::from_chars(text.data(), text.data() + text.size(), v);
  return v;
}

Association associate(const Trajectory& gt, const Trajectory& est, double max_diff_s,
                      double offset_s, StampArithmetic arithmetic, StampFormats formats) {
  if (gt.empty() || est.empty()) return {};
  // evo: the second (estimate) is the longer one only when it has strictly more poses; the
  // shorter is iterated and the longer is shifted by +offset (estimate) or -offset (gt).
  const bool est_longer = est.size() > gt.size();
  const Trajectory& shorter = est_longer ? gt : est;
  const Trajectory& longer = est_longer ? est : gt;
  if (arithmetic == StampArithmetic::kExactNs) {
    const TimeNs off = from_seconds(offset_s);
    std::vector<TimeNs> s(shorter.size()), l(longer.size());
    for (std::size_t k = 0; k < shorter.size(); ++k) s[k] = shorter[k].t_ns;
    for (std::size_t k = 0; k < longer.size(); ++k) {
      l[k] = longer[k].t_ns + (est_longer ? off : -off);
    }
    return associate_stamps<TimeNs>(s, l, from_seconds(max_diff_s), est_longer);
  }
  const TrajectoryFormat short_fmt = est_longer ? formats.gt : formats.est;
  const TrajectoryFormat long_fmt = est_longer ? formats.est : formats.gt;
  const double off = est_longer ? offset_s : -offset_s;
  std::vector<double> s(shorter.size()), l(longer.size());
  for (std::size_t k = 0; k < shorter.size(); ++k) s[k] = evo_seconds(shorter[k].t_ns, short_fmt);
  for (std::size_t k = 0; k < longer.size(); ++k) {
    l[k] = evo_seconds(longer[k].t_ns, long_fmt) + off;
  }
  return associate_stamps<double>(s, l, max_diff_s, est_longer);
}

Eigen::Matrix4d Alignment::matrix() const {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.topLeftCorner<3, 3>() = scale * R;
  m.topRightCorner<3, 1>() = t;
  return m;
}

/// evo refuses a covariance with fewer than m-1 singular values above machine epsilon.
static void require_non_degenerate(const Eigen::JacobiSVD<Eigen::Matrix3d>& svd,
                                   const Eigen::Matrix3d& cov) {
  const auto above =
      (svd.singularValues().array() > std::numeric_limits<double>::epsilon()).count();
  if (above < 2 || !cov.allFinite()) {
    throw InputError(
        "degenerate trajectory for alignment (positions are collinear or identical); "
        "use --align none");
  }
}

Alignment align_positions(const std::vector<Eigen::Vector3d>& est,
                          const std::vector<Eigen::Vector3d>& gt, Align mode) {
  Alignment a;
  a.mode = mode;
  if (mode == Align::kNone) return a;
  if (est.size() != gt.size()) {
    throw InputError("alignment needs the same number of estimate and ground-truth positions");
  }
  if (est.size() < kMinAssociated) {
    throw InputError(
        fmt::format("alignment needs at least {} poses, got {}", kMinAssociated, est.size()));
  }
  const auto n = static_cast<Eigen::Index>(est.size());
  Eigen::Matrix3Xd src(3, n), dst(3, n);
  for (Eigen::Index k = 0; k < n; ++k) {
    src.col(k) = est[static_cast<std::size_t>(k)];
    dst.col(k) = gt[static_cast<std::size_t>(k)];
  }
  // evo refuses a covariance with fewer than m-1 singular values above machine epsilon.
  Eigen::Vector3d mean_src = Eigen::Vector3d::Zero(), mean_dst = Eigen::Vector3d::Zero();
  for (std::size_t k = 0; k < est.size(); ++k) {
    mean_src += est[k];
    mean_dst += gt[k];
  }
  mean_src /= static_cast<double>(n);
  mean_dst /= static_cast<double>(n);
  const Eigen::Matrix3d cov =
      (dst.colwise() - mean_dst) * (src.colwise() - mean_src).transpose() / static_cast<double>(n);
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(cov);
  require_non_degenerate(svd, cov);
  const Eigen::Matrix4d T = Eigen::umeyama(src, dst, mode == Align::kSim3);
  a.scale = mode == Align::kSim3 ? T.topLeftCorner<3, 3>().col(0).norm() : 1.0;
  a.R = T.topLeftCorner<3, 3>() / a.scale;
  a.t = T.topRightCorner<3, 1>();
  return a;
}

Alignment align_positions_weighted(const std::vector<Eigen::Vector3d>& est,
                                   const std::vector<Eigen::Vector3d>& gt,
                                   const std::vector<double>& weights, Align mode) {
  Alignment a;
  a.mode = mode;
  if (mode == Align::kNone) return a;
  if (est.size() != gt.size() || weights.size() != est.size()) {
    throw InputError("weighted alignment needs as many weights, estimate and ground-truth points");
  }
  double W = 0.0;
  std::size_t used = 0;
  Eigen::Vector3d mean_src = Eigen::Vector3d::Zero(), mean_dst = Eigen::Vector3d::Zero();
  for (std::size_t k = 0; k < est.size(); ++k) {
    if (!(weights[k] >= 0.0) || !std::isfinite(weights[k])) {
      throw InputError("alignment weights must be finite and non-negative");
    }
    if (weights[k] == 0.0) continue;
    ++used;
    W += weights[k];
    mean_src += weights[k] * est[k];
    mean_dst += weights[k] * gt[k];
  }
  if (used < kMinAssociated) {
    throw InputError(
        fmt::format("alignment needs at least {} weighted poses, got {}", kMinAssociated, used));
  }
  mean_src /= W;
  mean_dst /= W;
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  double var_src = 0.0;
  for (std::size_t k = 0; k < est.size(); ++k) {
    const Eigen::Vector3d s = est[k] - mean_src;
    cov += weights[k] * (gt[k] - mean_dst) * s.transpose();
    var_src += weights[k] * s.squaredNorm();
  }
  cov /= W;
  var_src /= W;
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(cov, Eigen::ComputeFullU | Eigen::ComputeFullV);
  require_non_degenerate(svd, cov);
  // Umeyama (1991), Eqs. 39-42: S flips the last axis when U V^T is a reflection.
  Eigen::Vector3d S = Eigen::Vector3d::Ones();
  if (svd.matrixU().determinant() * svd.matrixV().determinant() < 0.0) S(2) = -1.0;
  a.R = svd.matrixU() * S.asDiagonal() * svd.matrixV().transpose();
  a.scale = mode == Align::kSim3 ? svd.singularValues().dot(S) / var_src : 1.0;
  a.t = mean_dst - a.scale * a.R * mean_src;
  return a;
}

Trajectory apply_alignment(const Trajectory& traj, const Alignment& a) {
  Trajectory out = traj;
  const Eigen::Quaterniond qR(a.R);
  for (PoseStamped& p : out) {
    p.p_w_b = a.scale * (a.R * p.p_w_b) + a.t;
    p.q_w_b = (qR * p.q_w_b).normalized();
  }
  return out;
}

ErrorStats compute_stats(const std::vector<double>& e) {
  ErrorStats s;
  s.n = e.size();
  if (e.empty()) return s;
  const double n = static_cast<double>(e.size());
  double sum = 0.0, sq = 0.0;
  for (double v : e) {
    sum += v;
    sq += v * v;
  }
  s.mean = sum / n;
  s.rmse = std::sqrt(sq / n);
  double var = 0.0;
  for (double v : e) var += (v - s.mean) * (v - s.mean);
  s.std = std::sqrt(var / n);
  std::vector<double> sorted = e;
  std::sort(sorted.begin(), sorted.end());
  s.min = sorted.front();
  s.max = sorted.back();
  const std::size_t m = sorted.size() / 2;
  s.median = sorted.size() % 2 == 1 ? sorted[m] : 0.5 * (sorted[m - 1] + sorted[m]);
  return s;
}

static Association associate_checked(const Trajectory& gt, const Trajectory& est,
                                     const EvalOptions& opt, StampFormats formats) {
  if (gt.empty()) throw InputError("ground-truth trajectory has no poses");
  if (est.empty()) throw InputError("estimated trajectory has no poses");
  if (!std::isfinite(opt.t_max_diff_s) || opt.t_max_diff_s < 0.0) {
    throw InputError(
        fmt::format("t_max_diff must be a non-negative number, got {}", opt.t_max_diff_s));
  }
  if (!std::isfinite(opt.t_offset_s)) throw InputError("t_offset must be a finite number");
  Association assoc =
      associate(gt, est, opt.t_max_diff_s, opt.t_offset_s,
                opt.exact_stamps ? StampArithmetic::kExactNs : StampArithmetic::kEvo, formats);
  if (assoc.size() == 0) {
    throw InputError(fmt::format(
        "no matching timestamps between ground truth ({} poses, {:.3f}..{:.3f} s) and estimate "
        "({} poses, {:.3f}..{:.3f} s) with max. difference {} s and offset {} s",
        gt.size(), to_seconds(gt.front().t_ns), to_seconds(gt.back().t_ns), est.size(),
        to_seconds(est.front().t_ns), to_seconds(est.back().t_ns), opt.t_max_diff_s,
        opt.t_offset_s));
  }
  if (assoc.size() < kMinAssociated) {
    throw InputError(fmt::format("only {} associated pose(s) (at least {} are needed)",
                                 assoc.size(), kMinAssociated));
  }
  return assoc;
}

AlignedPair associate_and_align(const Trajectory& gt, const Trajectory& est, const EvalOptions& opt,
                                StampFormats formats) {
  AlignedPair out;
  out.assoc = associate_checked(gt, est, opt, formats);
  out.gt.reserve(out.assoc.size());
  out.est.reserve(out.assoc.size());
  std::vector<Eigen::Vector3d> pg, pe;
  for (std::size_t k = 0; k < out.assoc.size(); ++k) {
    out.gt.push_back(gt[out.assoc.gt[k]]);
    out.est.push_back(est[out.assoc.est[k]]);
    pg.push_back(out.gt.back().p_w_b);
    pe.push_back(out.est.back().p_w_b);
  }
  out.alignment = align_positions(pe, pg, opt.align);
  out.est = apply_alignment(out.est, out.alignment);
  return out;
}

AteResult compute_ate(const AlignedPair& pair) {
  AteResult r;
  r.alignment = pair.alignment;
  r.errors.reserve(pair.gt.size());
  for (std::size_t k = 0; k < pair.gt.size(); ++k) {
    r.errors.push_back((pair.est[k].p_w_b - pair.gt[k].p_w_b).norm());
    r.stamps_ns.push_back(pair.est[k].t_ns);
  }
  r.stats = compute_stats(r.errors);
  return r;
}

AteResult compute_ate(const Trajectory& gt, const Trajectory& est, const EvalOptions& opt,
                      StampFormats formats) {
  AteResult r = compute_ate(associate_and_align(gt, est, opt, formats));
  r.n_gt = gt.size();
  r.n_est = est.size();
  return r;
}

std::vector<double> time_weights(const std::vector<TimeNs>& stamps_ns, double max_gap_s) {
  std::vector<double> w(stamps_ns.size(), 0.0);
  for (std::size_t k = 1; k < stamps_ns.size(); ++k) {
    const double dt = to_seconds(stamps_ns[k] - stamps_ns[k - 1]);
    if (dt <= 0.0 || dt > max_gap_s) continue;
    w[k - 1] += 0.5 * dt;
    w[k] += 0.5 * dt;
  }
  return w;
}

TimeWeightedAte compute_ate_time_weighted(const Trajectory& gt, const Trajectory& est,
                                          const EvalOptions& opt, double max_gap_s,
                                          StampFormats formats) {
  // The association and its checks are compute_ate's; only the weights differ. No unweighted
  // alignment: associate_checked, not associate_and_align.
  const Association assoc = associate_checked(gt, est, opt, formats);
  std::vector<TimeNs> stamps;
  std::vector<Eigen::Vector3d> pe, pg;
  for (std::size_t k = 0; k < assoc.size(); ++k) {
    stamps.push_back(est[assoc.est[k]].t_ns);
    pe.push_back(est[assoc.est[k]].p_w_b);
    pg.push_back(gt[assoc.gt[k]].p_w_b);
  }
  const std::vector<double> w = time_weights(stamps, max_gap_s);
  TimeWeightedAte r;
  r.alignment = align_positions_weighted(pe, pg, w, opt.align);
  double sum = 0.0;
  for (std::size_t k = 0; k < w.size(); ++k) {
    if (w[k] <= 0.0) continue;
    const Eigen::Vector3d p = r.alignment.scale * (r.alignment.R * pe[k]) + r.alignment.t;
    sum += w[k] * (p - pg[k]).squaredNorm();
    r.covered_s += w[k];
    ++r.n;
  }
  r.rmse_m = std::sqrt(sum / r.covered_s);
  return r;
}

std::vector<std::pair<std::size_t, std::size_t>> rpe_pairs(const Trajectory& poses,
                                                           const RpeDelta& delta) {
  std::vector<std::size_t> ids;
  if (delta.unit == DeltaUnit::kFrames) {
    const auto step = static_cast<std::size_t>(delta.value);
    for (std::size_t i = 0; step > 0 && i < poses.size(); i += step) ids.push_back(i);
  } else {
    double path = 0.0;
    for (std::size_t i = 0; i < poses.size(); ++i) {
      if (i > 0) path += (poses[i].p_w_b - poses[i - 1].p_w_b).norm();
      if (path >= delta.value) {
        ids.push_back(i);
        path = 0.0;
      }
    }
  }
  std::vector<std::pair<std::size_t, std::size_t>> pairs;
  for (std::size_t k = 1; k < ids.size(); ++k) pairs.emplace_back(ids[k - 1], ids[k]);
  return pairs;
}

RpeResult compute_rpe(const AlignedPair& pair, const RpeDelta& delta) {
  RpeResult r;
  r.delta = delta;
  std::vector<double> et, er;
  for (const auto& [i, j] : rpe_pairs(pair.est, delta)) {
    const Eigen::Isometry3d Q_rel = pair.gt[i].T_w_b().inverse() * pair.gt[j].T_w_b();
    const Eigen::Isometry3d P_rel = pair.est[i].T_w_b().inverse() * pair.est[j].T_w_b();
    const Eigen::Isometry3d E = Q_rel.inverse() * P_rel;
    et.push_back(E.translation().norm());
    const Eigen::AngleAxisd aa(Eigen::Quaterniond(E.linear()).normalized());
    er.push_back(std::abs(aa.angle()) * 180.0 / M_PI);
    r.first.push_back(i);
    r.second.push_back(j);
  }
  r.translation = compute_stats(et);
  r.rotation_deg = compute_stats(er);
  return r;
}

RpeResult compute_rpe(const Trajectory& gt, const Trajectory& est, const EvalOptions& opt,
                      StampFormats formats) {
  return compute_rpe(associate_and_align(gt, est, opt, formats), parse_rpe_delta(opt.rpe_delta));
}

nlohmann::json to_json(const ErrorStats& s) {
  return {{"rmse", s.rmse}, {"mean", s.mean}, {"median", s.median}, {"std", s.std}, {"min", s.min},
          {"max", s.max},   {"n", s.n}};
}

nlohmann::json to_json(const Alignment& a) {
  nlohmann::json rot = nlohmann::json::array();
  for (int r = 0; r < 3; ++r) rot.push_back({a.R(r, 0), a.R(r, 1), a.R(r, 2)});
  return {{"mode", to_string(a.mode)},
          {"rotation", rot},
          {"translation", {a.t.x(), a.t.y(), a.t.z()}},
          {"scale", a.scale}};
}

nlohmann::json to_json(const AteResult& ate, const RpeResult& rpe, const EvalOptions& opt) {
  nlohmann::json j;
  j["align"] = to_string(opt.align);
  j["alignment"] = to_json(ate.alignment);
  j["ate"] = to_json(ate.stats);
  j["association"] = {{"n_gt", ate.n_gt},
                      {"n_est", ate.n_est},
                      {"n_matched", ate.stats.n},
                      {"t_max_diff_s", opt.t_max_diff_s},
                      {"t_offset_s", opt.t_offset_s},
                      {"exact_stamps", opt.exact_stamps}};
  if (rpe.translation.n == 0) {
    j["rpe"] = nullptr;
  } else {
    j["rpe"] = {{"delta", to_string(rpe.delta)},
                {"translation", to_json(rpe.translation)},
                {"rotation_deg", to_json(rpe.rotation_deg)}};
  }
  return j;
}

}  // namespace aquaev::eval
