// The covariance of the newest state: marginal_covariance against ceres::Covariance, its scaling
// with pixel noise, landmark count and depth on synthetic problems, and on the estimator's
// synthetic floor: positive definite while tracking, and its consistency (NEES) against the
// ground truth, reported (docs/backend.md, "Covariance").
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "aquaev/backend/covariance.hpp"
#include "aquaev/backend/estimator.hpp"
#include "aquaev/backend/factors.hpp"
#include "aquaev/backend/so3.hpp"

#include "backend_test_helpers.hpp"

using namespace aquaev;
using namespace aquaev::backend;

namespace {

using Pose = Eigen::Matrix<double, 7, 1>;

Pose pose_block(const Eigen::Isometry3d& T) {
  const Eigen::Quaterniond q(T.linear());
  Pose p;
  p << T.translation(), q.x(), q.y(), q.z(), q.w();
  return p;
}

/// Landmarks anchored in frame 0's left camera at about `depth` m, seen by the other frames
/// (left and right camera), with `noise_px` of pixel noise and `outliers` observations moved by
/// 8 px (so that the robust loss is active on them).
struct SyntheticWindow {
  StereoRig rig = test::make_rig();
  std::vector<Pose> poses;
  std::vector<double> rho;
  std::vector<std::unique_ptr<ceres::CostFunction>> costs;
  std::unique_ptr<ceres::LossFunction> loss;
  PoseManifold manifold;
  std::unique_ptr<ceres::Problem> problem;

  SyntheticWindow(int frames, int landmarks, double depth, double sigma_px, double noise_px,
                  int outliers, bool huber, bool gauge) {
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(-0.45, 0.45), ud(0.85, 1.15);
    std::normal_distribution<double> n(0.0, noise_px);
    std::vector<Eigen::Isometry3d> T(static_cast<std::size_t>(frames));
    for (int k = 0; k < frames; ++k) {
      T[k] = Eigen::Isometry3d::Identity();
      T[k].translation() = Eigen::Vector3d(0.08 * k, 0.02 * k, 0.01 * k);
      T[k].linear() = Eigen::AngleAxisd(0.03 * k, Eigen::Vector3d::UnitY()).toRotationMatrix();
      poses.push_back(pose_block(T[k]));
    }
    ceres::Problem::Options po;
    po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    po.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    problem = std::make_unique<ceres::Problem>(po);
    if (huber) loss = std::make_unique<ceres::HuberLoss>(1.5 / sigma_px);
    for (auto& p : poses) problem->AddParameterBlock(p.data(), kPoseSize, &manifold);
    rho.resize(static_cast<std::size_t>(landmarks));  // no reallocation below: pointers stay
    const double fx = rig.left->fx();
    const Eigen::Isometry3d T_b_cr = rig.T_b_cr();
    int placed_outliers = 0;
    for (int l = 0; l < landmarks; ++l) {
      const Eigen::Vector2d bearing(u(rng), u(rng));
      const double z = depth * ud(rng);
      rho[l] = 1.0 / z;
      const Eigen::Vector3d p_w =
          T[0] * (rig.T_b_cl * (Eigen::Vector3d(bearing.x(), bearing.y(), 1.0) * z));
      problem->AddParameterBlock(&rho[l], 1);
      for (int k = 1; k < frames; ++k) {
        for (const bool right : {false, true}) {
          const Eigen::Isometry3d& T_b_c = right ? T_b_cr : rig.T_b_cl;
          const Eigen::Vector3d p_c = (T[k] * T_b_c).inverse() * p_w;
          Eigen::Vector2d xn = p_c.head<2>() / p_c.z();
          xn += Eigen::Vector2d(n(rng), n(rng)) / fx;
          if (placed_outliers < outliers && !right && k == frames - 1) {
            xn.x() += 8.0 / fx;
            ++placed_outliers;
          }
          costs.push_back(
              std::make_unique<ReprojectionFactor>(bearing, xn, rig.T_b_cl, T_b_c, fx / sigma_px));
          problem->AddResidualBlock(costs.back().get(), loss.get(), poses[0].data(),
                                    poses[static_cast<std::size_t>(k)].data(), &rho[l]);
        }
      }
    }
    if (gauge) {
      costs.push_back(
          std::make_unique<PosePriorFactor>(T[0].translation(), Eigen::Quaterniond(T[0].linear()),
                                            Eigen::Matrix<double, 6, 1>::Constant(1e3)));
      problem->AddResidualBlock(costs.back().get(), nullptr, poses[0].data());
    }
  }
  double* pose(int k) { return poses[static_cast<std::size_t>(k)].data(); }
  void hold_structure() {  // the estimator's local step: landmarks and older poses fixed
    for (double& r : rho) problem->SetParameterBlockConstant(&r);
    for (std::size_t k = 0; k + 1 < poses.size(); ++k) {
      problem->SetParameterBlockConstant(poses[k].data());
    }
  }
};

Eigen::MatrixXd ceres_covariance(ceres::Problem& problem, double* block) {
  ceres::Covariance::Options o;
  o.algorithm_type = ceres::DENSE_SVD;
  o.apply_loss_function = true;
  ceres::Covariance cov(o);
  std::vector<std::pair<const double*, const double*>> pairs{{block, block}};
  EXPECT_TRUE(cov.Compute(pairs, &problem));
  const int n = problem.ParameterBlockTangentSize(block);
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> c(n, n);
  EXPECT_TRUE(cov.GetCovarianceBlockInTangentSpace(block, block, c.data()));
  return c;
}

void expect_spd(const Eigen::MatrixXd& c, const std::string& what) {
  EXPECT_LT((c - c.transpose()).norm(), 1e-12 * c.norm()) << what;
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(c);
  EXPECT_GT(es.eigenvalues().minCoeff(), 0.0) << what;
}

double position_trace(const Eigen::MatrixXd& c) { return c.topLeftCorner<3, 3>().trace(); }

}  // namespace

TEST(test_backend_covariance, MatchesCeresCovarianceWithRobustLossAndConstantBlocks) {
  SyntheticWindow w(4, 40, 2.5, 1.5, 0.5, 6, true, true);
  for (const int k : {1, 3}) {
    const auto mine = marginal_covariance(*w.problem, {w.pose(k)});
    ASSERT_TRUE(mine.has_value());
    const Eigen::MatrixXd ref = ceres_covariance(*w.problem, w.pose(k));
    EXPECT_LT((*mine - ref).norm(), 1e-6 * ref.norm()) << "pose " << k << "\n"
                                                       << *mine << "\n\n"
                                                       << ref;
    expect_spd(*mine, "window");
  }
  // Two targets at once: the joint block, whose diagonal blocks are the single marginals.
  const auto joint = marginal_covariance(*w.problem, {w.pose(2), w.pose(3)});
  ASSERT_TRUE(joint.has_value());
  EXPECT_LT((joint->bottomRightCorner<6, 6>() - ceres_covariance(*w.problem, w.pose(3))).norm(),
            1e-6 * joint->norm());
  // Held blocks condition the result (as in the estimator's local step).
  w.problem->SetParameterBlockConstant(w.pose(2));
  const auto held = marginal_covariance(*w.problem, {w.pose(3)});
  ASSERT_TRUE(held.has_value());
  const Eigen::MatrixXd ref = ceres_covariance(*w.problem, w.pose(3));
  EXPECT_LT((*held - ref).norm(), 1e-6 * ref.norm());
  const double joint_trace = joint->bottomRightCorner<6, 6>().trace();
  EXPECT_LT(held->trace(), joint_trace);
  // A constant target, or a gauge left open, has no covariance.
  EXPECT_FALSE(marginal_covariance(*w.problem, {w.pose(2)}).has_value());
  SyntheticWindow free(3, 30, 2.5, 1.5, 0.5, 0, true, false);
  EXPECT_FALSE(marginal_covariance(*free.problem, {free.pose(2)}).has_value());
}

TEST(test_backend_covariance, ScalesWithPixelNoiseLandmarkCountAndDepth) {
  // The local step's problem: one pose against fixed landmarks and a fixed anchor frame; no
  // robust loss, no noise: the covariance is exactly proportional to sigma^2 and to 1/N.
  const auto local = [](int landmarks, double depth, double sigma) {
    SyntheticWindow w(2, landmarks, depth, sigma, 0.0, 0, false, false);
    w.hold_structure();
    const auto c = marginal_covariance(*w.problem, {w.pose(1)});
    EXPECT_TRUE(c.has_value());
    return c.value_or(Eigen::MatrixXd::Zero(6, 6));
  };
  const Eigen::MatrixXd base = local(100, 2.5, 1.5);
  expect_spd(base, "local");
  EXPECT_NEAR(local(100, 2.5, 3.0).trace() / base.trace(), 4.0, 1e-6);  // sigma x2: var x4
  // The same first 25 landmarks: fewer measurements, larger covariance (about x4).
  const double fewer = position_trace(local(25, 2.5, 1.5)) / position_trace(base);
  EXPECT_GT(fewer, 2.0);
  std::printf("position variance: 25 instead of 100 landmarks x%.2f\n", fewer);
  // Closer landmarks (the same bearings at 1 m instead of 2.5 m) pin the position better.
  const double closer = position_trace(local(100, 1.0, 1.5)) / position_trace(base);
  EXPECT_LT(closer, 0.5);
  std::printf("position variance: landmarks at 1.0 m instead of 2.5 m x%.3f\n", closer);
}

namespace {

struct EstimatorRun {
  std::vector<FrameResult> results;
  std::vector<Eigen::Isometry3d> gt;
};

EstimatorRun run(const StereoRig& rig, const test::SimData& d, BackendOptions opt) {
  opt.solver.max_solve_time_s = 10.0;  // iteration-limited: the same result on a loaded machine
  Estimator est(rig, opt);
  EstimatorRun r;
  for (std::size_t k = 0; k < d.frames.size(); ++k) {
    r.results.push_back(est.add_frame(d.frames[k], d.imu[k]));
    r.gt.push_back(d.gt[k]);
  }
  return r;
}

/// Median of the position variance (trace) over the frames with a covariance.
double median_position_variance(const EstimatorRun& r) {
  std::vector<double> v;
  for (const auto& f : r.results) {
    if (f.covariance_dim >= 6) v.push_back(position_trace(f.covariance.topLeftCorner<6, 6>()));
  }
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

struct Nees {
  double window_mean = 0.0, local_mean = 0.0;  ///< pose NEES (6 dof), by the solve that gave it
  int window_n = 0, local_n = 0;
  double window_within99 = 0.0, local_within99 = 0.0;  ///< fraction under chi2(6) 99 % = 16.81
  bool finite = true;
  double cov_ms_mean = 0.0, cov_ms_window = 0.0, cov_ms_local = 0.0, cov_ms_max = 0.0;
};

/// Normalised estimation error squared of the pose, e = [p - p_gt, Log(R_gt R^T)] (world frame,
/// as the covariance), against the ground truth carried into the estimator's world at the first
/// pose: whole pose without an IMU (the gauge fixes it), position and yaw with it (roll and pitch
/// are estimated from gravity).
Nees nees(const EstimatorRun& r, bool imu) {
  Nees out;
  std::optional<Eigen::Isometry3d> T_w_gt;
  double ms = 0.0, ms_w = 0.0, ms_l = 0.0;
  int n_w = 0, n_l = 0;
  for (std::size_t k = 0; k < r.results.size(); ++k) {
    const FrameResult& f = r.results[k];
    const bool window = f.keyframe || f.escalated;
    ms += f.covariance_ms;
    out.cov_ms_max = std::max(out.cov_ms_max, f.covariance_ms);
    (window ? ms_w : ms_l) += f.covariance_ms;
    (window ? n_w : n_l) += 1;
    if (!f.pose_valid) continue;
    if (!T_w_gt) {
      Eigen::Isometry3d A = f.T_w_b * r.gt[k].inverse();
      if (imu) {  // yaw only
        const Eigen::Vector3d x = A.linear().col(0);
        A.linear() = Eigen::AngleAxisd(std::atan2(x.y(), x.x()), Eigen::Vector3d::UnitZ())
                         .toRotationMatrix();
        A.translation() = f.T_w_b.translation() - A.linear() * r.gt[k].translation();
      }
      T_w_gt = A;
    }
    if (f.covariance_dim < 6 || f.reinitialisations > 0) continue;
    const Eigen::Isometry3d G = *T_w_gt * r.gt[k];
    Eigen::Matrix<double, 6, 1> e;
    e.head<3>() = f.T_w_b.translation() - G.translation();
    e.tail<3>() = so3::log(Eigen::Matrix3d(G.linear() * f.T_w_b.linear().transpose()));
    const Eigen::Matrix<double, 6, 6> P = f.covariance.topLeftCorner<6, 6>();
    const double q = e.dot(P.ldlt().solve(e));
    out.finite = out.finite && std::isfinite(q);
    (window ? out.window_mean : out.local_mean) += q;
    (window ? out.window_within99 : out.local_within99) += q <= 16.81 ? 1.0 : 0.0;
    (window ? out.window_n : out.local_n) += 1;
  }
  if (out.window_n > 0) {
    out.window_mean /= out.window_n;
    out.window_within99 /= out.window_n;
  }
  if (out.local_n > 0) {
    out.local_mean /= out.local_n;
    out.local_within99 /= out.local_n;
  }
  out.cov_ms_mean = ms / static_cast<double>(std::max<std::size_t>(r.results.size(), 1));
  out.cov_ms_window = ms_w / std::max(n_w, 1);
  out.cov_ms_local = ms_l / std::max(n_l, 1);
  return out;
}

void print(const char* name, const Nees& n) {
  std::printf(
      "[%s] pose NEES (6 dof, expected 6): window solves mean %.1f over %d frames (%.0f %% under "
      "the chi2 99 %% bound), local steps mean %.1f over %d (%.0f %%); covariance cost %.3f "
      "ms/frame (window %.3f, local %.3f, max %.3f)\n",
      name, n.window_mean, n.window_n, 100.0 * n.window_within99, n.local_mean, n.local_n,
      100.0 * n.local_within99, n.cov_ms_mean, n.cov_ms_window, n.cov_ms_local, n.cov_ms_max);
}

}  // namespace

TEST(test_backend_covariance, PositiveDefiniteWhileTrackingAndUnknownOtherwise) {
  const StereoRig rig = test::make_rig();
  test::SimOptions so;
  so.duration_s = 3.0;
  const test::SimData d = test::simulate(rig, so);
  for (const bool imu : {false, true}) {
    BackendOptions opt;
    opt.use_imu = imu;
    const EstimatorRun r = run(rig, d, opt);
    int with = 0, valid = 0;
    for (std::size_t k = 0; k < r.results.size(); ++k) {
      const FrameResult& f = r.results[k];
      if (!f.pose_valid || f.coasting) {
        EXPECT_EQ(f.covariance_dim, 0) << "frame " << k;
        EXPECT_TRUE(std::isnan(f.position_sigma_m()));
        continue;
      }
      ++valid;
      if (f.covariance_dim == 0) continue;  // the first frame of a start: no solve
      ++with;
      ASSERT_EQ(f.covariance_dim, imu ? 15 : 6) << "frame " << k;
      const int n = f.covariance_dim;
      expect_spd(f.covariance.topLeftCorner(n, n), "frame " + std::to_string(k));
      EXPECT_GT(f.position_sigma_m(), 0.0);
      EXPECT_LT(f.position_sigma_m(), 0.5);
      EXPECT_GT(f.rotation_sigma_deg(), 0.0);
    }
    EXPECT_GE(with, valid - 1) << "imu " << imu;
    EXPECT_GT(valid, 20) << "imu " << imu;
    // Switched off: unknown everywhere.
    opt.covariance.enabled = false;
    for (const auto& f : run(rig, d, opt).results) EXPECT_EQ(f.covariance_dim, 0);
  }
}

TEST(test_backend_covariance, GrowsWithPixelSigmaAndWithFewerLandmarks) {
  const StereoRig rig = test::make_rig();
  test::SimOptions so;
  so.duration_s = 3.0;
  const test::SimData d = test::simulate(rig, so);
  so.n_points = 500;
  const test::SimData sparse = test::simulate(rig, so);
  for (const bool imu : {false, true}) {
    BackendOptions opt;
    opt.use_imu = imu;
    const double base = median_position_variance(run(rig, d, opt));
    BackendOptions noisy = opt;
    noisy.solver.pixel_sigma = 2.0 * opt.solver.pixel_sigma;
    const double sigma2 = median_position_variance(run(rig, d, noisy));
    const double fewer = median_position_variance(run(rig, sparse, opt));
    std::printf(
        "imu %d: median position variance %.3g m^2; pixel_sigma x2: x%.2f; 500 instead "
        "of 1500 floor points: x%.2f\n",
        imu, base, sigma2 / base, fewer / base);
    ASSERT_GT(base, 0.0);
    // Vision only, the whole information scales with 1/sigma^2 (about x4); with the IMU only the
    // visual part does.
    EXPECT_GT(sigma2 / base, imu ? 1.2 : 2.5) << "imu " << imu;
    EXPECT_GT(fewer / base, 1.2) << "imu " << imu;
  }
}

TEST(test_backend_covariance, ConsistencyAgainstGroundTruthIsReported) {
  const StereoRig rig = test::make_rig();
  const test::SimData d = test::simulate(rig, test::SimOptions{});
  for (const bool imu : {false, true}) {
    BackendOptions opt;
    opt.use_imu = imu;
    const Nees n = nees(run(rig, d, opt), imu);
    print(imu ? "stereo+imu, composed" : "stereo, composed", n);
    opt.covariance.local_step = LocalCovariance::kConditional;
    const Nees c = nees(run(rig, d, opt), imu);
    print(imu ? "stereo+imu, conditional" : "stereo, conditional", c);
    for (const Nees* x : {&n, &c}) {
      EXPECT_TRUE(x->finite);
      EXPECT_GT(x->window_n, 5);
      EXPECT_GT(x->local_n, 5);
      EXPECT_GT(x->window_mean, 0.0);
    }
    // The composed local covariance adds the keyframe's: its NEES is lower than the
    // conditional one's (which ignores the error of everything the local step held fixed).
    EXPECT_LT(n.local_mean, c.local_mean);
  }
}
