#include <memory>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "aquaev/backend/factors.hpp"
#include "aquaev/backend/marginalization.hpp"
#include "aquaev/backend/so3.hpp"

#include "backend_test_helpers.hpp"

using namespace aquaev;
using namespace aquaev::backend;

namespace {
using RowMat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

/// Checks every block's analytic Jacobian (through PoseManifold for 7-blocks) against central
/// differences in the tangent space.
void check_jacobians(const ceres::CostFunction& f, std::vector<std::vector<double>> x, double tol,
                     double h = 1e-6) {
  const int nr = f.num_residuals();
  const auto& sizes = f.parameter_block_sizes();
  std::vector<double*> ptr;
  for (auto& b : x) ptr.push_back(b.data());
  std::vector<RowMat> J;
  std::vector<double*> jp;
  for (int s : sizes) J.emplace_back(nr, s);
  for (auto& j : J) jp.push_back(j.data());
  Eigen::VectorXd r0(nr);
  ASSERT_TRUE(f.Evaluate(ptr.data(), r0.data(), jp.data()));
  const PoseManifold pm;
  for (std::size_t b = 0; b < sizes.size(); ++b) {
    const int t = tangent_size(sizes[b]);
    for (int k = 0; k < t; ++k) {
      Eigen::VectorXd rp(nr), rm(nr);
      for (int sgn : {1, -1}) {
        auto xb = x;
        std::vector<double*> p2;
        for (auto& v : xb) p2.push_back(v.data());
        if (sizes[b] == kPoseSize) {
          Eigen::Matrix<double, 6, 1> d = Eigen::Matrix<double, 6, 1>::Zero();
          d(k) = sgn * h;
          pm.Plus(x[b].data(), d.data(), xb[b].data());
        } else {
          xb[b][k] += sgn * h;
        }
        ASSERT_TRUE(f.Evaluate(p2.data(), (sgn > 0 ? rp : rm).data(), nullptr));
      }
      const Eigen::VectorXd num = (rp - rm) / (2 * h);
      for (int i = 0; i < nr; ++i) {
        EXPECT_NEAR(J[b](i, k), num(i), tol * std::max(1.0, std::abs(num(i))))
            << "block " << b << " col " << k << " row " << i;
      }
    }
    if (sizes[b] == kPoseSize) {  // the lifted 7th column is zero
      for (int i = 0; i < nr; ++i) EXPECT_EQ(J[b](i, 6), 0.0);
    }
  }
}

std::vector<double> pose(const Eigen::Vector3d& p, const Eigen::Quaterniond& q) {
  return {p.x(), p.y(), p.z(), q.x(), q.y(), q.z(), q.w()};
}

Eigen::Quaterniond rot(double x, double y, double z) {
  return so3::exp_quat(Eigen::Vector3d(x, y, z));
}
}  // namespace

TEST(test_backend_factors, PoseManifoldPlusMinusRoundTrip) {
  const PoseManifold m;
  const auto x = pose({1, 2, 3}, rot(0.3, -0.2, 0.5));
  const double d[6] = {0.1, -0.2, 0.3, 0.05, -0.04, 0.02};
  double y[7], back[6];
  ASSERT_TRUE(m.Plus(x.data(), d, y));
  ASSERT_TRUE(m.Minus(y, x.data(), back));
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(back[i], d[i], 1e-12);
}

TEST(test_backend_factors, ReprojectionJacobiansMatchNumerical) {
  const StereoRig rig = test::make_rig();
  const auto Pi = pose({0.1, -0.2, 0.3}, rot(0.1, 0.2, -0.3));
  const auto Pj = pose({0.3, -0.1, 0.25}, rot(0.15, 0.1, -0.2));
  for (bool right : {false, true}) {
    const Eigen::Isometry3d T_b_ct = right ? rig.T_b_cr() : rig.T_b_cl;
    ReprojectionFactor f({0.1, -0.05}, {0.12, -0.03}, rig.T_b_cl, T_b_ct, 260.0);
    check_jacobians(f, {Pi, Pj, {0.4}}, 1e-5);
  }
}

TEST(test_backend_factors, ReprojectionIsZeroAtTruth) {
  const StereoRig rig = test::make_rig();
  const Eigen::Isometry3d Twi = Eigen::Translation3d(0.1, 0.2, 0.0) * rot(0.1, 0.0, 0.2);
  const Eigen::Isometry3d Twj = Eigen::Translation3d(0.3, 0.1, 0.1) * rot(0.0, 0.1, 0.3);
  const Eigen::Vector3d p_ci(0.3, -0.2, 2.5);
  const Eigen::Vector3d p_cj = (Twj * rig.T_b_cl).inverse() * Twi * rig.T_b_cl * p_ci;
  ReprojectionFactor f(p_ci.head<2>() / p_ci.z(), p_cj.head<2>() / p_cj.z(), rig.T_b_cl, rig.T_b_cl,
                       260.0);
  const auto Pi = pose(Twi.translation(), Eigen::Quaterniond(Twi.linear()));
  const auto Pj = pose(Twj.translation(), Eigen::Quaterniond(Twj.linear()));
  const double rho = 1.0 / p_ci.z();
  const double* params[3] = {Pi.data(), Pj.data(), &rho};
  double r[2];
  ASSERT_TRUE(f.Evaluate(params, r, nullptr));
  EXPECT_NEAR(r[0], 0.0, 1e-9);
  EXPECT_NEAR(r[1], 0.0, 1e-9);
}

TEST(test_backend_factors, StereoAnchorJacobianMatchesNumerical) {
  const StereoRig rig = test::make_rig();
  StereoAnchorFactor f({0.1, -0.05}, {0.06, -0.04}, rig.T_cr_cl, 260.0);
  check_jacobians(f, {{0.5}}, 1e-5);
}

TEST(test_backend_factors, RightCorrectionJacobiansMatchNumerical) {
  const StereoRig rig = test::make_rig();
  const auto Pi = pose({0.1, -0.2, 0.3}, rot(0.1, 0.2, -0.3));
  const auto Pj = pose({0.3, -0.1, 0.25}, rot(0.15, 0.1, -0.2));
  const Eigen::Vector2d obs(0.12, -0.03);
  for (const std::vector<double>& c : {std::vector<double>{0.0, 0.0}, {0.008, -0.012}}) {
    RightReprojectionFactor f(obs, 260.0, Eigen::Vector2d(0.1, -0.05), obs, rig.T_b_cl,
                              rig.T_b_cr(), 260.0);
    check_jacobians(f, {Pi, Pj, {0.4}, c}, 1e-5);
    RightAnchorFactor a(Eigen::Vector2d(0.06, -0.04), 260.0, Eigen::Vector2d(0.1, -0.05),
                        Eigen::Vector2d(0.06, -0.04), rig.T_cr_cl, 260.0);
    check_jacobians(a, {{0.5}, c}, 1e-5);
  }
}

TEST(test_backend_factors, RightCorrectionModelsAShiftedAndScaledObservation) {
  // A right camera whose observations sit (1 + s) pi + (b, 0): with that c the residual is zero.
  const StereoRig rig = test::make_rig();
  const Eigen::Vector3d p_cl(0.3, -0.2, 2.5);
  const Eigen::Vector3d p_cr = rig.T_cr_cl * p_cl;
  const double b = 0.007, s = 0.009;
  const Eigen::Vector2d obs = (1.0 + s) * p_cr.head<2>() / p_cr.z() + Eigen::Vector2d(b, 0.0);
  RightAnchorFactor f(obs, 260.0, Eigen::Vector2d(p_cl.head<2>() / p_cl.z()), obs, rig.T_cr_cl,
                      260.0);
  const double rho = 1.0 / p_cl.z();
  const double c[2] = {b, s};
  const double* params[2] = {&rho, c};
  double r[2];
  ASSERT_TRUE(f.Evaluate(params, r, nullptr));
  EXPECT_NEAR(r[0], 0.0, 1e-9);
  EXPECT_NEAR(r[1], 0.0, 1e-9);
  const double zero[2] = {0.0, 0.0};
  const double* uncorrected[2] = {&rho, zero};
  ASSERT_TRUE(f.Evaluate(uncorrected, r, nullptr));
  EXPECT_GT(std::abs(r[0]), 260.0 * b * 0.5);  // without the correction the offset shows
}

TEST(test_backend_factors, ImuJacobiansMatchNumerical) {
  const test::Trajectory tr;
  ImuNoise noise;
  Preintegration pre(Eigen::Vector3d(0.01, -0.02, 0.03), Eigen::Vector3d(0.001, 0.002, -0.001),
                     noise);
  std::vector<ImuSample> imu;
  for (TimeNs t = 0; t <= 150'000'000; t += 2'000'000) imu.push_back(tr.imu(t));
  integrate_samples(pre, imu, 0, 150'000'000);
  ImuFactor f(&pre, Eigen::Vector3d(0, 0, -9.81));
  // States near, but not at, the truth; biases away from the linearisation point.
  const auto Pi = pose(tr.p(0.0) + Eigen::Vector3d(0.01, 0, 0),
                       Eigen::Quaterniond(tr.R(0.0)) * rot(0.02, 0, 0));
  const auto Pj = pose(tr.p(0.15), Eigen::Quaterniond(tr.R(0.15)) * rot(0, -0.03, 0.01));
  std::vector<double> sbi = {0.35, 0.3, 0.1, 0.02, -0.01, 0.02, 0.004, 0.0, -0.003};
  std::vector<double> sbj = {0.3, 0.25, 0.08, 0.03, -0.02, 0.01, 0.002, 0.001, -0.002};
  Eigen::Map<Eigen::Vector3d>(sbi.data()) = tr.v(0.0);
  check_jacobians(f, {Pi, sbi, Pj, sbj}, 2e-4);
}

TEST(test_backend_factors, ImuResidualIsSmallAtTruth) {
  const test::Trajectory tr;
  Preintegration pre(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), ImuNoise{});
  std::vector<ImuSample> imu;
  for (TimeNs t = 0; t <= 200'000'000; t += 1'000'000) imu.push_back(tr.imu(t));
  integrate_samples(pre, imu, 0, 200'000'000);
  ImuFactor f(&pre, Eigen::Vector3d(0, 0, -9.81));
  const auto Pi = pose(tr.p(0.0), Eigen::Quaterniond(tr.R(0.0)));
  const auto Pj = pose(tr.p(0.2), Eigen::Quaterniond(tr.R(0.2)));
  std::vector<double> sbi(9, 0.0), sbj(9, 0.0);
  Eigen::Map<Eigen::Vector3d>(sbi.data()) = tr.v(0.0);
  Eigen::Map<Eigen::Vector3d>(sbj.data()) = tr.v(0.2);
  const double* params[4] = {Pi.data(), sbi.data(), Pj.data(), sbj.data()};
  Eigen::Matrix<double, 15, 1> r;
  ASSERT_TRUE(f.Evaluate(params, r.data(), nullptr));
  EXPECT_LT(r.norm(), 1.0);  // whitened: well inside one sigma
}

TEST(test_backend_factors, PosePriorJacobianMatchesNumerical) {
  Eigen::Matrix<double, 6, 1> w;
  w << 10, 20, 30, 40, 50, 60;
  PosePriorFactor f({0.1, 0.2, 0.3}, rot(0.1, 0.2, 0.3), w);
  check_jacobians(f, {pose({0.2, 0.1, 0.4}, rot(0.3, 0.1, 0.2))}, 1e-5);
}

TEST(test_backend_factors, YawPositionPriorJacobianMatchesNumerical) {
  YawPositionPriorFactor f({0.1, 0.2, 0.3}, rot(0.1, 0.2, 0.3), 30.0, 70.0);
  check_jacobians(f, {pose({0.2, 0.1, 0.4}, rot(0.3, 0.1, 0.2))}, 1e-5);
  check_jacobians(f, {pose({0.1, 0.2, 0.3}, rot(0.1, 0.2, 0.3))}, 1e-5);  // at the prior
}

TEST(test_backend_factors, YawPositionPriorIgnoresRollAndPitch) {
  const Eigen::Quaterniond q0 = rot(0.0, 0.0, 0.4);
  YawPositionPriorFactor f({0, 0, 0}, q0, 1.0, 1.0);
  auto residual = [&](const Eigen::Quaterniond& q) {
    std::vector<double> x = pose({0, 0, 0}, q);
    const double* blocks[] = {x.data()};
    Eigen::Vector4d r;
    f.Evaluate(blocks, r.data(), nullptr);
    return r;
  };
  // A small rotation about the world x axis (roll-like) leaves the yaw residual near zero; one
  // about world z gives its angle.
  const Eigen::Quaterniond roll(Eigen::AngleAxisd(0.01, Eigen::Vector3d::UnitX()));
  const Eigen::Quaterniond yaw(Eigen::AngleAxisd(0.01, Eigen::Vector3d::UnitZ()));
  EXPECT_NEAR(residual(roll * q0)(3), 0.0, 1e-9);
  EXPECT_NEAR(residual(yaw * q0)(3), 0.01, 1e-9);
}

TEST(test_backend_factors, BiasPriorJacobianMatchesNumerical) {
  BiasPriorFactor f({0.1, -0.2, 0.05}, {0.01, 0.0, -0.02}, 0.2, 0.02);
  std::vector<double> sb = {0.3, 0.1, -0.1, 0.2, -0.1, 0.0, 0.02, 0.01, -0.01};
  check_jacobians(f, {sb}, 1e-6);
  const double* blocks[] = {sb.data()};
  Eigen::Matrix<double, 6, 1> r;
  f.Evaluate(blocks, r.data(), nullptr);
  EXPECT_NEAR(r(0), (0.2 - 0.1) / 0.2, 1e-12);
  EXPECT_NEAR(r(5), (-0.01 + 0.02) / 0.02, 1e-12);
}

TEST(test_backend_factors, VelocityPriorJacobianMatchesNumerical) {
  VelocityPriorFactor f({0.1, -0.2, 0.05}, 0.5);
  std::vector<double> sb = {0.3, 0.1, -0.1, 0.2, -0.1, 0.0, 0.02, 0.01, -0.01};
  check_jacobians(f, {sb}, 1e-6);
  const double* blocks[] = {sb.data()};
  Eigen::Vector3d r;
  f.Evaluate(blocks, r.data(), nullptr);
  EXPECT_NEAR(r(0), (0.3 - 0.1) / 0.5, 1e-12);
  EXPECT_NEAR(r(1), (0.1 + 0.2) / 0.5, 1e-12);
  EXPECT_NEAR(r(2), (-0.1 - 0.05) / 0.5, 1e-12);
}

TEST(test_backend_factors, MarginalizationPriorEqualsSchurComplementAndJacobianChecks) {
  const StereoRig rig = test::make_rig();
  // Three poses, one landmark, a pose prior on pose 0; marginalise pose 0 and the landmark.
  std::vector<std::vector<double>> P = {pose({0, 0, 0}, rot(0, 0, 0)),
                                        pose({0.1, 0, 0}, rot(0.02, 0, 0.01)),
                                        pose({0.2, 0.05, 0}, rot(0.03, -0.01, 0.02))};
  double rho = 0.5;
  Eigen::Matrix<double, 6, 1> w = Eigen::Matrix<double, 6, 1>::Constant(100.0);
  PosePriorFactor prior0({0, 0, 0}, rot(0, 0, 0), w);
  std::vector<std::unique_ptr<ceres::CostFunction>> costs;
  Marginalizer marg;
  marg.add(&prior0, nullptr, {P[0].data()});
  for (int k = 0; k < 6; ++k) {
    const Eigen::Vector2d b(0.1 * (k - 3), 0.05 * k);
    for (int j : {1, 2}) {
      costs.push_back(std::make_unique<ReprojectionFactor>(b, b + Eigen::Vector2d(0.01, -0.005),
                                                           rig.T_b_cl, rig.T_b_cl, 260.0));
      marg.add(costs.back().get(), nullptr, {P[0].data(), P[j].data(), &rho});
    }
  }
  // A factor between the kept poses only.
  costs.push_back(std::make_unique<ReprojectionFactor>(
      Eigen::Vector2d(0.0, 0.0), Eigen::Vector2d(0.02, 0.0), rig.T_b_cl, rig.T_b_cl, 260.0));
  double rho2 = 0.3;
  marg.add(costs.back().get(), nullptr, {P[1].data(), P[2].data(), &rho2});
  const auto prior = marg.marginalize({P[0].data(), &rho});
  ASSERT_TRUE(prior);
  ASSERT_EQ(prior->blocks.size(), 3u);  // P1, P2, rho2
  EXPECT_EQ(prior->tangent_dim(), 13);
  MarginalizationFactor mf(prior);
  // Jacobian check at a perturbed point (the pose part goes through Jr^-1).
  std::vector<std::vector<double>> x = {P[1], P[2], {rho2}};
  const PoseManifold pm;
  const double d[6] = {0.01, -0.02, 0.01, 0.05, -0.03, 0.04};
  pm.Plus(P[1].data(), d, x[0].data());
  check_jacobians(mf, x, 1e-5);
  // J^T J equals the Schur complement computed by inverting the full information matrix.
  // Build the full H (tangent) numerically from the same factors via the prior on all blocks.
  Marginalizer full = marg;
  const auto all = full.marginalize({});
  ASSERT_TRUE(all);
  const Eigen::MatrixXd H = all->J.transpose() * all->J;  // first-seen order: P0 P1 rho P2 rho2
  // Reorder to [P0 rho | P1 P2 rho2]: offsets P0 0-5, P1 6-11, rho 12, P2 13-18, rho2 19.
  std::vector<int> idx_m = {0, 1, 2, 3, 4, 5, 12};
  std::vector<int> idx_k = {6, 7, 8, 9, 10, 11, 13, 14, 15, 16, 17, 18, 19};
  Eigen::MatrixXd Hmm(7, 7), Hkm(13, 7), Hkk(13, 13);
  for (int a = 0; a < 13; ++a)
    for (int b = 0; b < 13; ++b) Hkk(a, b) = H(idx_k[a], idx_k[b]);
  for (int a = 0; a < 13; ++a)
    for (int b = 0; b < 7; ++b) Hkm(a, b) = H(idx_k[a], idx_m[b]);
  for (int a = 0; a < 7; ++a)
    for (int b = 0; b < 7; ++b) Hmm(a, b) = H(idx_m[a], idx_m[b]);
  const Eigen::MatrixXd schur = Hkk - Hkm * Hmm.inverse() * Hkm.transpose();
  const Eigen::MatrixXd got = prior->J.transpose() * prior->J;
  EXPECT_NEAR((got - schur).norm(), 0.0, 1e-6 * schur.norm());
}

TEST(test_backend_factors, SmoothMotionJacobiansMatchNumerical) {
  const auto A = pose({0.0, 0.0, 1.0}, rot(0.1, -0.05, 0.3));
  const auto B = pose({0.05, 0.01, 1.02}, rot(0.12, -0.02, 0.35));
  const auto C = pose({0.09, 0.03, 0.99}, rot(0.16, -0.04, 0.42));
  SmoothMotionFactor f(0.2, 0.15, 3.0, 5.0);
  check_jacobians(f, {A, B, C}, 1e-5);
}

TEST(test_backend_factors, SmoothMotionIsZeroAtConstantVelocityAndTurnRate) {
  // Constant world velocity and a constant body turn rate: no residual, whatever the intervals.
  const Eigen::Vector3d v(0.2, -0.1, 0.05), w(0.1, 0.3, -0.2);
  const double dt1 = 0.2, dt2 = 0.35;
  const Eigen::Quaterniond q0 = rot(0.3, 0.1, -0.2);
  const auto A = pose({1, 2, 3}, q0);
  const auto B = pose(Eigen::Vector3d(1, 2, 3) + v * dt1, q0 * so3::exp_quat(w * dt1));
  const auto C =
      pose(Eigen::Vector3d(1, 2, 3) + v * (dt1 + dt2), q0 * so3::exp_quat(w * (dt1 + dt2)));
  SmoothMotionFactor f(dt1, dt2, 10.0, 10.0);
  const double* params[3] = {A.data(), B.data(), C.data()};
  double r[6];
  ASSERT_TRUE(f.Evaluate(params, r, nullptr));
  for (double x : r) EXPECT_NEAR(x, 0.0, 1e-12);
  // A velocity change of 0.1 m/s along x between the intervals shows as w_p x 0.1.
  auto C2 = C;
  C2[0] += 0.1 * dt2;
  const double* params2[3] = {A.data(), B.data(), C2.data()};
  ASSERT_TRUE(f.Evaluate(params2, r, nullptr));
  EXPECT_NEAR(r[0], 10.0 * 0.1, 1e-12);
}
