#include <cmath>
#include <filesystem>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "aquaev/core/error.hpp"
#include "aquaev/eval/metrics.hpp"
#include "aquaev/eval/plot.hpp"

namespace aquaev::eval {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;

constexpr TimeNs kMs = 1'000'000;

Trajectory stamps_only(const std::vector<TimeNs>& t) {
  Trajectory out;
  for (TimeNs s : t) {
    PoseStamped p;
    p.t_ns = s;
    out.push_back(p);
  }
  return out;
}

/// A smooth 3-D path (not planar, not collinear) with a varying orientation, 100 Hz.
Trajectory smooth_path(int n, TimeNs t0 = 1'403'636'580'000'000'000LL) {
  Trajectory out;
  for (int i = 0; i < n; ++i) {
    const double t = 0.01 * i;
    PoseStamped p;
    p.t_ns = t0 + i * 10 * kMs;
    p.p_w_b =
        Eigen::Vector3d(3 * std::sin(0.5 * t), 2 * std::cos(0.3 * t), 0.2 * t + 0.5 * std::sin(t));
    p.q_w_b =
        Eigen::Quaterniond(Eigen::AngleAxisd(0.4 * t, Eigen::Vector3d(0.2, 0.3, 1).normalized()));
    out.push_back(p);
  }
  return out;
}

Eigen::Matrix3d some_rotation() {
  return Eigen::AngleAxisd(1.1, Eigen::Vector3d(1, -2, 0.5).normalized()).toRotationMatrix();
}

/// est = T^-1 * gt for the similarity T = (s, R, t): aligning est recovers T.
Trajectory transformed(const Trajectory& gt, double s, const Eigen::Matrix3d& R,
                       const Eigen::Vector3d& t) {
  Trajectory est = gt;
  const Eigen::Quaterniond qRt(R.transpose());
  for (PoseStamped& p : est) {
    p.p_w_b = R.transpose() * (p.p_w_b - t) / s;
    p.q_w_b = qRt * p.q_w_b;
  }
  return est;
}

TEST(EvalAssociate, EqualLengthIteratesTheEstimate) {
  // Same number of poses: evo iterates the second (estimate) trajectory.
  const Trajectory gt = stamps_only({0, 10 * kMs, 20 * kMs, 30 * kMs});
  const Trajectory est = stamps_only({4 * kMs, 16 * kMs, 26 * kMs, 100 * kMs});
  const Association a = associate(gt, est, 0.005);
  EXPECT_THAT(a.est, ElementsAre(0U, 1U, 2U));
  EXPECT_THAT(a.gt, ElementsAre(0U, 2U, 3U));  // 16 ms -> 20 ms (nearer than 10 ms)
}

TEST(EvalAssociate, LongerEstimateIsSearchedAndCanBeReused) {
  // The estimate has more poses: each gt stamp picks its nearest estimate pose.
  const Trajectory gt = stamps_only({0, 50 * kMs, 100 * kMs});
  const Trajectory est = stamps_only({1 * kMs, 12 * kMs, 47 * kMs, 58 * kMs, 90 * kMs});
  const Association a = associate(gt, est, 0.011);  // (0.1 - 0.09 > 0.01 in doubles)
  EXPECT_THAT(a.gt, ElementsAre(0U, 1U, 2U));
  EXPECT_THAT(a.est, ElementsAre(0U, 2U, 4U));
  // The shorter trajectory is iterated: one long pose can serve several pairs.
  const Trajectory gt2 = stamps_only({0, 100 * kMs, 200 * kMs, 300 * kMs});
  const Trajectory est2 = stamps_only({96 * kMs, 104 * kMs});
  const Association b = associate(gt2, est2, 0.01);
  EXPECT_THAT(b.est, ElementsAre(0U, 1U));
  EXPECT_THAT(b.gt, ElementsAre(1U, 1U));
}

TEST(EvalAssociate, TiesDuplicatesAndUnsortedFollowArgmin) {
  for (StampArithmetic mode : {StampArithmetic::kEvo, StampArithmetic::kExactNs}) {
    // Tie (10 ms from 0 and from 20 ms): the first index wins; 10 ms == max_diff is accepted
    // (0.02 - 0.01 == 0.01 holds in doubles too).
    const Association tie =
        associate(stamps_only({0, 20 * kMs}), stamps_only({10 * kMs}), 0.01, 0.0, mode);
    EXPECT_THAT(tie.gt, ElementsAre(0U));
    // Duplicate stamps: the first of them.
    const Association dup = associate(stamps_only({0, 10 * kMs, 10 * kMs, 20 * kMs, 30 * kMs}),
                                      stamps_only({11 * kMs, 29 * kMs}), 0.005, 0.0, mode);
    EXPECT_THAT(dup.gt, ElementsAre(1U, 4U));
    // Unsorted longer trajectory: still the nearest stamp, by index.
    const Association uns = associate(stamps_only({30 * kMs, 0, 20 * kMs, 10 * kMs}),
                                      stamps_only({9 * kMs, 31 * kMs, 18 * kMs}), 0.005, 0.0, mode);
    EXPECT_THAT(uns.gt, ElementsAre(3U, 0U, 2U));
    EXPECT_THAT(uns.est, ElementsAre(0U, 1U, 2U));
  }
}

TEST(EvalAssociate, OffsetShiftsTheEstimate) {
  const Trajectory gt = stamps_only({1000 * kMs, 1010 * kMs, 1020 * kMs});
  const Trajectory est = stamps_only({1250 * kMs, 1260 * kMs, 1270 * kMs});
  EXPECT_EQ(associate(gt, est, 0.01).size(), 0U);
  const Association a = associate(gt, est, 0.001, -0.25);
  EXPECT_THAT(a.gt, ElementsAre(0U, 1U, 2U));
  EXPECT_THAT(a.est, ElementsAre(0U, 1U, 2U));
  // The same when the estimate is the longer trajectory (evo shifts the longer one).
  const Trajectory est_long = stamps_only({1245 * kMs, 1250 * kMs, 1260 * kMs, 1270 * kMs});
  const Association b = associate(gt, est_long, 0.001, -0.25);
  EXPECT_THAT(b.est, ElementsAre(1U, 2U, 3U));
}

TEST(EvalAssociate, EvoArithmeticReproducesDoubleRounding) {
  // 0.4 - 0.3 is 0.10000000000000003 in doubles: evo rejects this pair at max_diff 0.1, exact
  // nanoseconds accept it. kEvo mirrors evo; kExactNs is exact.
  const Trajectory gt = stamps_only({300 * kMs});
  const Trajectory est = stamps_only({400 * kMs});
  EXPECT_EQ(associate(gt, est, 0.1, 0.0, StampArithmetic::kEvo).size(), 0U);
  EXPECT_EQ(associate(gt, est, 0.1, 0.0, StampArithmetic::kExactNs).size(), 1U);
  EXPECT_DOUBLE_EQ(evo_seconds(1403636580838555648LL, TrajectoryFormat::kTum),
                   1403636580.838555648);
  EXPECT_EQ(evo_seconds(1403636580838555648LL, TrajectoryFormat::kEuroc),
            1403636580838555648.0 / 1e9);
}

TEST(EvalAlign, RecoversKnownSe3AndSim3) {
  const Trajectory gt = smooth_path(300);
  const Eigen::Matrix3d R = some_rotation();
  const Eigen::Vector3d t(4.0, -2.0, 0.5);
  for (double s : {1.0, 2.5}) {
    const Trajectory est = transformed(gt, s, R, t);
    EvalOptions opt;
    opt.align = s == 1.0 ? Align::kSe3 : Align::kSim3;
    const AteResult ate = compute_ate(gt, est, opt);
    EXPECT_NEAR((ate.alignment.R - R).norm(), 0.0, 1e-9);
    EXPECT_NEAR((ate.alignment.t - t).norm(), 0.0, 1e-9);
    EXPECT_NEAR(ate.alignment.scale, s, 1e-9);
    EXPECT_LT(ate.stats.max, 1e-9);
    EXPECT_EQ(ate.stats.n, 300U);
    const RpeResult rpe = compute_rpe(gt, est, opt);
    EXPECT_LT(rpe.translation.max, 1e-9);
    EXPECT_LT(rpe.rotation_deg.max, 1e-6);
  }
}

TEST(EvalAlign, DegenerateOrTooFewPointsIsInputError) {
  Trajectory line;
  for (int i = 0; i < 10; ++i) {
    PoseStamped p;
    p.t_ns = i * 10 * kMs;
    p.p_w_b = Eigen::Vector3d(i, 2 * i, 0);
    line.push_back(p);
  }
  EvalOptions opt;
  try {
    compute_ate(line, line, opt);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("degenerate"));
  }
  opt.align = Align::kNone;
  EXPECT_NEAR(compute_ate(line, line, opt).stats.rmse, 0.0, 0.0);
  const Trajectory two(line.begin(), line.begin() + 2);
  try {
    compute_ate(two, two, opt);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("only 2 associated pose"));
  }
  Trajectory late = line;
  for (PoseStamped& p : late) p.t_ns += 5'000 * kMs;
  try {
    compute_ate(line, late, opt);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("no matching timestamps"));
  }
  EXPECT_THROW(compute_ate({}, line, opt), InputError);
}

/// Perturbations e_i with sum e_i = 0 and sum (g_i - mean g) e_i^T = 0: then the identity is
/// the optimal rigid alignment of (g + e) onto g, whatever rigid motion is applied afterwards.
std::vector<Eigen::Vector3d> orthogonal_perturbations(const Trajectory& gt, double sigma) {
  const auto n = static_cast<Eigen::Index>(gt.size());
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const PoseStamped& p : gt) mean += p.p_w_b;
  mean /= static_cast<double>(n);
  Eigen::MatrixXd A(n, 4);
  Eigen::MatrixXd E(n, 3);
  std::mt19937 rng(7);
  std::normal_distribution<double> nd(0.0, sigma);
  for (Eigen::Index i = 0; i < n; ++i) {
    A(i, 0) = 1.0;
    A.block<1, 3>(i, 1) = (gt[static_cast<std::size_t>(i)].p_w_b - mean).transpose();
    for (int k = 0; k < 3; ++k) E(i, k) = nd(rng);
  }
  const Eigen::MatrixXd P = A * (A.transpose() * A).ldlt().solve(A.transpose());
  E -= P * E;
  std::vector<Eigen::Vector3d> out;
  for (Eigen::Index i = 0; i < n; ++i) out.emplace_back(E.row(i).transpose());
  return out;
}

TEST(EvalAte, MatchesAnalyticErrorsUnderSe3AndSim3) {
  const Trajectory gt = smooth_path(400);
  const auto e = orthogonal_perturbations(gt, 0.05);
  Trajectory noisy = gt;
  for (std::size_t i = 0; i < gt.size(); ++i) noisy[i].p_w_b += e[i];
  const Eigen::Matrix3d R = some_rotation();
  const Eigen::Vector3d t(-1.0, 3.0, 2.0);
  // SE(3): after alignment the errors are exactly |e_i|.
  std::vector<double> expected;
  for (const auto& v : e) expected.push_back(v.norm());
  const ErrorStats want = compute_stats(expected);
  EvalOptions opt;
  const AteResult se3 = compute_ate(gt, transformed(noisy, 1.0, R, t), opt);
  EXPECT_NEAR(se3.stats.rmse, want.rmse, 1e-12);
  EXPECT_NEAR(se3.stats.mean, want.mean, 1e-12);
  EXPECT_NEAR(se3.stats.median, want.median, 1e-12);
  EXPECT_NEAR(se3.stats.std, want.std, 1e-12);
  EXPECT_NEAR(se3.stats.min, want.min, 1e-12);
  EXPECT_NEAR(se3.stats.max, want.max, 1e-12);
  // Sim(3): scale c = tr(G) / (tr(G) + sum |e|^2) with G = sum g~ g~^T, and the errors are
  // |(c - 1) g~_i + c e_i| (g~ = g - mean g).
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const PoseStamped& p : gt) mean += p.p_w_b;
  mean /= static_cast<double>(gt.size());
  double trG = 0.0, sumE = 0.0;
  for (std::size_t i = 0; i < gt.size(); ++i) {
    trG += (gt[i].p_w_b - mean).squaredNorm();
    sumE += e[i].squaredNorm();
  }
  const double c = trG / (trG + sumE);
  std::vector<double> expected_sim;
  for (std::size_t i = 0; i < gt.size(); ++i) {
    expected_sim.push_back(((c - 1.0) * (gt[i].p_w_b - mean) + c * e[i]).norm());
  }
  const ErrorStats want_sim = compute_stats(expected_sim);
  opt.align = Align::kSim3;
  const double s = 0.4;
  const AteResult sim3 = compute_ate(gt, transformed(noisy, s, R, t), opt);
  EXPECT_NEAR(sim3.alignment.scale, s * c, 1e-12);
  EXPECT_NEAR(sim3.stats.rmse, want_sim.rmse, 1e-12);
  EXPECT_NEAR(sim3.stats.median, want_sim.median, 1e-12);
  EXPECT_NEAR(sim3.stats.std, want_sim.std, 1e-12);
  EXPECT_NEAR(sim3.stats.max, want_sim.max, 1e-12);
}

TEST(EvalAte, NonCoincidingStampsUseTheNearestPose) {
  // gt at 100 Hz on a straight-ish path; estimate at 30 Hz, stamps 3 ms after a gt stamp,
  // positions copied from that gt pose plus a known offset pattern (align none).
  const Trajectory gt = smooth_path(300, 0);
  Trajectory est;
  std::vector<double> expected;
  for (std::size_t i = 0; i < gt.size(); i += 3) {
    PoseStamped p = gt[i];
    p.t_ns += 3 * kMs;
    const double d = 0.01 * static_cast<double>(i % 7);
    p.p_w_b += Eigen::Vector3d(d, 0, 0);
    est.push_back(p);
    expected.push_back(d);
  }
  EvalOptions opt;
  opt.align = Align::kNone;
  const AteResult ate = compute_ate(gt, est, opt);
  const ErrorStats want = compute_stats(expected);
  EXPECT_EQ(ate.stats.n, est.size());
  EXPECT_NEAR(ate.stats.rmse, want.rmse, 1e-12);
  EXPECT_NEAR(ate.stats.median, want.median, 1e-12);
  // With t_max_diff below 3 ms nothing associates.
  opt.t_max_diff_s = 0.002;
  EXPECT_THROW(compute_ate(gt, est, opt), InputError);
}

TEST(EvalStats, MatchNumpyConventions) {
  const ErrorStats s = compute_stats({1.0, 2.0, 3.0, 4.0});
  EXPECT_DOUBLE_EQ(s.mean, 2.5);
  EXPECT_DOUBLE_EQ(s.median, 2.5);           // mean of the two middle values
  EXPECT_DOUBLE_EQ(s.std, std::sqrt(1.25));  // population std (numpy.std, ddof = 0)
  EXPECT_DOUBLE_EQ(s.rmse, std::sqrt(7.5));
  EXPECT_DOUBLE_EQ(s.min, 1.0);
  EXPECT_DOUBLE_EQ(s.max, 4.0);
  EXPECT_EQ(s.n, 4U);
  EXPECT_DOUBLE_EQ(compute_stats({3.0, 1.0, 2.0}).median, 2.0);
  EXPECT_EQ(compute_stats({}).n, 0U);
}

TEST(EvalAlignWeighted, EqualWeightsGiveTheUnweightedUmeyama) {
  // Noisy points, so the optimum is not exact and both solvers must find the same one.
  const Trajectory gt = smooth_path(200);
  const Trajectory est = transformed(gt, 1.7, some_rotation(), Eigen::Vector3d(1, 2, 3));
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 0.05);
  std::vector<Eigen::Vector3d> pe, pg;
  for (std::size_t k = 0; k < gt.size(); ++k) {
    pe.push_back(est[k].p_w_b + Eigen::Vector3d(noise(rng), noise(rng), noise(rng)));
    pg.push_back(gt[k].p_w_b);
  }
  for (Align mode : {Align::kSe3, Align::kSim3}) {
    const Alignment a = align_positions(pe, pg, mode);
    const Alignment w = align_positions_weighted(pe, pg, std::vector<double>(pe.size(), 0.3), mode);
    EXPECT_NEAR((a.R - w.R).norm(), 0.0, 1e-9) << to_string(mode);
    EXPECT_NEAR((a.t - w.t).norm(), 0.0, 1e-9) << to_string(mode);
    EXPECT_NEAR(a.scale, w.scale, 1e-9) << to_string(mode);
  }
}

TEST(EvalAlignWeighted, ZeroWeightsIgnoreOutliersAndBadWeightsAreInputErrors) {
  const Trajectory gt = smooth_path(100);
  const Eigen::Matrix3d R = some_rotation();
  const Eigen::Vector3d t(-1.0, 0.5, 2.0);
  const Trajectory est = transformed(gt, 2.0, R, t);
  std::vector<Eigen::Vector3d> pe, pg;
  std::vector<double> w;
  for (std::size_t k = 0; k < gt.size(); ++k) {
    pe.push_back(est[k].p_w_b);
    pg.push_back(gt[k].p_w_b);
    w.push_back(k % 10 == 0 ? 0.0 : 1.0 + 0.01 * static_cast<double>(k));
    if (k % 10 == 0) pe.back() += Eigen::Vector3d(5, -5, 5);  // outliers with no weight
  }
  const Alignment a = align_positions_weighted(pe, pg, w, Align::kSim3);
  EXPECT_NEAR((a.R - R).norm(), 0.0, 1e-9);
  EXPECT_NEAR((a.t - t).norm(), 0.0, 1e-9);
  EXPECT_NEAR(a.scale, 2.0, 1e-9);
  w[3] = -1.0;
  EXPECT_THROW(align_positions_weighted(pe, pg, w, Align::kSe3), InputError);
  EXPECT_THROW(align_positions_weighted(pe, pg, std::vector<double>(pe.size(), 0.0), Align::kSe3),
               InputError);
  EXPECT_THROW(align_positions_weighted(pe, pg, {1.0}, Align::kSe3), InputError);
}

TEST(EvalTimeWeights, HalfIntervalsAndGapsCoverNothing) {
  const std::vector<TimeNs> t{0, 100 * kMs, 200 * kMs, 1000 * kMs, 1100 * kMs};
  const std::vector<double> w = time_weights(t, 0.5);
  ASSERT_EQ(w.size(), 5U);
  EXPECT_NEAR(w[0], 0.05, 1e-12);
  EXPECT_NEAR(w[1], 0.10, 1e-12);
  EXPECT_NEAR(w[2], 0.05, 1e-12);  // the 0.8 s gap after it is not covered
  EXPECT_NEAR(w[3], 0.05, 1e-12);
  EXPECT_NEAR(w[4], 0.05, 1e-12);
  EXPECT_TRUE(time_weights({}, 0.5).empty());
  EXPECT_THAT(time_weights({5 * kMs}, 0.5), ElementsAre(0.0));
}

TEST(EvalAteTimeWeighted, DoesNotDependOnThePoseRate) {
  // 2 s of ground truth at 100 Hz. The estimate has a constant error of 1 cm in the first second,
  // sampled at 100 Hz, and 4 cm in the second, sampled at 10 Hz: the per-pose RMSE is dominated
  // by the densely sampled second, the time-weighted one counts both seconds alike.
  const Trajectory gt = smooth_path(201);
  Trajectory est;
  for (std::size_t k = 0; k < gt.size(); ++k) {
    const bool first = k < 100;
    if (!first && k % 10 != 0) continue;
    PoseStamped p = gt[k];
    p.p_w_b += Eigen::Vector3d(0, 0, first ? 0.01 : 0.04);
    est.push_back(p);
  }
  EvalOptions opt;
  opt.align = Align::kNone;
  const AteResult ate = compute_ate(gt, est, opt);
  const TimeWeightedAte tw = compute_ate_time_weighted(gt, est, opt, 0.5);
  EXPECT_NEAR(ate.stats.rmse, std::sqrt((100 * 1e-4 + 11 * 16e-4) / 111), 1e-9);
  // Weights: 1 s at 1 cm (less the half step into the sparse part), 1 s at 4 cm.
  EXPECT_NEAR(tw.covered_s, 2.0, 1e-9);
  const double w_first = 0.995, w_second = 1.005;
  EXPECT_NEAR(tw.rmse_m, std::sqrt((w_first * 1e-4 + w_second * 16e-4) / 2.0), 1e-9);
  EXPECT_EQ(tw.n, est.size());
  // Resampling the estimate uniformly changes the per-pose figure, not the time-weighted one
  // (a constant offset per second: the same errors at every rate).
  Trajectory uniform;
  for (std::size_t k = 0; k < gt.size(); k += 10) {
    PoseStamped p = gt[k];
    p.p_w_b += Eigen::Vector3d(0, 0, k < 100 ? 0.01 : 0.04);
    uniform.push_back(p);
  }
  const TimeWeightedAte tu = compute_ate_time_weighted(gt, uniform, opt, 0.5);
  EXPECT_NEAR(tu.rmse_m, std::sqrt((0.95 * 1e-4 + 1.05 * 16e-4) / 2.0), 1e-9);
  EXPECT_NEAR(tu.rmse_m, tw.rmse_m, 1e-3);  // only the boundary half-steps differ
  EXPECT_GT(std::abs(compute_ate(gt, uniform, opt).stats.rmse - ate.stats.rmse), 0.005);
}

TEST(EvalRpe, PairsFollowEvoConsecutiveRules) {
  Trajectory line;
  for (int i = 0; i < 10; ++i) {
    PoseStamped p;
    p.p_w_b = Eigen::Vector3d(0.4 * i, 0, 0);
    line.push_back(p);
  }
  using P = std::pair<std::size_t, std::size_t>;
  EXPECT_THAT(rpe_pairs(line, parse_rpe_delta("3f")), ElementsAre(P{0, 3}, P{3, 6}, P{6, 9}));
  EXPECT_THAT(rpe_pairs(line, parse_rpe_delta("1f")).size(), 9U);
  // Path 0.4 m per step: the running length first reaches 1 m at index 3, then again at 6, 9.
  EXPECT_THAT(rpe_pairs(line, parse_rpe_delta("1m")), ElementsAre(P{3, 6}, P{6, 9}));
  EXPECT_THAT(rpe_pairs(line, parse_rpe_delta("0.7m")), ElementsAre(P{2, 4}, P{4, 6}, P{6, 8}));
  EXPECT_TRUE(rpe_pairs(line, parse_rpe_delta("20f")).empty());
}

TEST(EvalRpe, DeltaParsing) {
  EXPECT_EQ(parse_rpe_delta("10f"), (RpeDelta{10.0, DeltaUnit::kFrames}));
  EXPECT_EQ(parse_rpe_delta("0.5m"), (RpeDelta{0.5, DeltaUnit::kMeters}));
  EXPECT_EQ(to_string(parse_rpe_delta("0.5m")), "0.5m");
  EXPECT_EQ(to_string(parse_rpe_delta("10f")), "10f");
  for (const char* bad : {"", "f", "10", "1.5f", "0f", "-1m", "xm", "1s", "nanm"}) {
    EXPECT_THROW(parse_rpe_delta(bad), InputError) << bad;
  }
}

TEST(EvalRpe, MatchesAnalyticScaleAndYawDrift) {
  // Yaw-only ground truth; the estimate's positions are scaled by k about the origin and its yaw
  // drifts by alpha per frame. Without alignment, for a pair (i, j):
  //   translation error = (k - 1) * |R_i^T (p_j - p_i)| = (k - 1) |p_j - p_i| (yaw-only rotations
  //   commute, so the drift rotates but does not lengthen), rotation error = alpha * (j - i).
  // The translation formula needs equal rotations, so the two effects are tested separately.
  Trajectory gt;
  for (int i = 0; i < 50; ++i) {
    PoseStamped p;
    p.t_ns = i * 10 * kMs;
    p.p_w_b = Eigen::Vector3d(std::cos(0.1 * i) * 5, std::sin(0.1 * i) * 5, 0.05 * i);
    p.q_w_b = Eigen::Quaterniond(Eigen::AngleAxisd(0.1 * i, Eigen::Vector3d::UnitZ()));
    gt.push_back(p);
  }
  EvalOptions opt;
  opt.align = Align::kNone;
  opt.rpe_delta = "5f";
  const double k = 1.1;
  Trajectory scaled = gt;
  for (PoseStamped& p : scaled) p.p_w_b *= k;
  const RpeResult rs = compute_rpe(gt, scaled, opt);
  ASSERT_EQ(rs.translation.n, 9U);
  std::vector<double> want_t;
  for (std::size_t m = 0; m < rs.first.size(); ++m) {
    want_t.push_back((k - 1.0) * (gt[rs.second[m]].p_w_b - gt[rs.first[m]].p_w_b).norm());
  }
  EXPECT_NEAR(rs.translation.rmse, compute_stats(want_t).rmse, 1e-12);
  EXPECT_NEAR(rs.translation.max, compute_stats(want_t).max, 1e-12);
  EXPECT_NEAR(rs.rotation_deg.max, 0.0, 1e-9);

  const double alpha_deg = 0.3;
  Trajectory drift = gt;
  for (std::size_t i = 0; i < drift.size(); ++i) {
    drift[i].q_w_b = drift[i].q_w_b * Eigen::Quaterniond(Eigen::AngleAxisd(
                                          alpha_deg * M_PI / 180.0 * static_cast<double>(i),
                                          Eigen::Vector3d::UnitZ()));
  }
  const RpeResult rd = compute_rpe(gt, drift, opt);
  EXPECT_NEAR(rd.rotation_deg.min, 5 * alpha_deg, 1e-9);
  EXPECT_NEAR(rd.rotation_deg.max, 5 * alpha_deg, 1e-9);
}

TEST(EvalJson, HasTheDocumentedKeys) {
  const Trajectory gt = smooth_path(200);
  const Trajectory est = transformed(gt, 1.0, some_rotation(), Eigen::Vector3d(1, 2, 3));
  EvalOptions opt;
  opt.rpe_delta = "10f";
  const AlignedPair pair = associate_and_align(gt, est, opt);
  AteResult ate = compute_ate(pair);
  const RpeResult rpe = compute_rpe(pair, parse_rpe_delta(opt.rpe_delta));
  const nlohmann::json j = to_json(ate, rpe, opt);
  EXPECT_EQ(j["align"], "se3");
  for (const char* k : {"rmse", "mean", "median", "std", "min", "max", "n"}) {
    EXPECT_TRUE(j["ate"].contains(k)) << k;
    EXPECT_TRUE(j["rpe"]["translation"].contains(k)) << k;
    EXPECT_TRUE(j["rpe"]["rotation_deg"].contains(k)) << k;
  }
  EXPECT_EQ(j["ate"]["n"], 200);
  EXPECT_EQ(j["rpe"]["delta"], "10f");
  EXPECT_EQ(j["rpe"]["translation"]["n"], 19);
  EXPECT_EQ(j["alignment"]["rotation"].size(), 3U);
  EXPECT_DOUBLE_EQ(j["alignment"]["scale"].get<double>(), 1.0);
  const RpeResult none = compute_rpe(pair, parse_rpe_delta("1000f"));
  EXPECT_TRUE(to_json(ate, none, opt)["rpe"].is_null());
}

TEST(EvalOptions, DescribeThemselves) {
  std::ostringstream out;
  params::print_yaml(out, EvalOptions{});
  EXPECT_THAT(out.str(), HasSubstr("align: se3"));
  EXPECT_THAT(out.str(), HasSubstr("t_max_diff_s: 0.01"));
  EXPECT_THAT(out.str(), HasSubstr("rpe_delta: \"1f\""));
  EXPECT_THAT(out.str(), HasSubstr("exact_stamps: false"));
  EvalOptions changed;
  changed.align = Align::kSim3;
  EXPECT_FALSE(changed == EvalOptions{});
}

TEST(EvalPlot, WritesAPng) {
  const Trajectory gt = smooth_path(100);
  const AlignedPair pair = associate_and_align(gt, gt, EvalOptions{});
  const AteResult ate = compute_ate(pair);
  const auto path = std::filesystem::temp_directory_path() / "aquaev_test_eval_plot.png";
  save_evaluation_plot(path.string(), pair, ate);
  EXPECT_GT(std::filesystem::file_size(path), 1000U);
  std::filesystem::remove(path);
  EXPECT_EQ(evaluation_panels(pair, ate).size(), 2U);
}

}  // namespace
}  // namespace aquaev::eval
