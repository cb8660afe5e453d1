// marginal_covariance: against ceres::Covariance, and its scaling with pixel noise, landmark
// count and depth on synthetic problems (docs/backend.md, "Covariance").
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "aquaev/backend/covariance.hpp"
#include "aquaev/backend/factors.hpp"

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
