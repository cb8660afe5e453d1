#include <random>

#include <gtest/gtest.h>

#include "aquaev/backend/preintegration.hpp"
#include "aquaev/backend/so3.hpp"

#include "backend_test_helpers.hpp"

using namespace aquaev;
using namespace aquaev::backend;

namespace {
const Eigen::Vector3d kG(0.0, 0.0, -9.81);

std::vector<ImuSample> samples(const test::Trajectory& tr, TimeNs t0, TimeNs t1, TimeNs dt) {
  std::vector<ImuSample> s;
  for (TimeNs t = t0; t <= t1; t += dt) s.push_back(tr.imu(t));
  return s;
}
}  // namespace

TEST(test_backend_preintegration, MatchesKnownTrajectory) {
  const test::Trajectory tr;
  const TimeNs t0 = 300'000'000, t1 = 500'000'000;  // 0.2 s at 1 kHz
  const auto imu = samples(tr, t0 - 1'000'000, t1 + 1'000'000, 1'000'000);
  Preintegration pre(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), ImuNoise{});
  EXPECT_EQ(integrate_samples(pre, imu, t0, t1), 200);
  EXPECT_NEAR(pre.dt(), 0.2, 1e-12);
  const double a = 0.3, b = 0.5;
  const Eigen::Matrix3d Ri = tr.R(a), Rj = tr.R(b);
  const Eigen::Matrix3d dR = Ri.transpose() * Rj;
  const Eigen::Vector3d dv = Ri.transpose() * (tr.v(b) - tr.v(a) - kG * 0.2);
  const Eigen::Vector3d dp = Ri.transpose() * (tr.p(b) - tr.p(a) - tr.v(a) * 0.2 - 0.5 * kG * 0.04);
  EXPECT_NEAR(so3::log(Eigen::Matrix3d(pre.dR().transpose() * dR)).norm(), 0.0, 1e-5);
  EXPECT_NEAR((pre.dv() - dv).norm(), 0.0, 2e-4);
  EXPECT_NEAR((pre.dp() - dp).norm(), 0.0, 2e-5);
}

TEST(test_backend_preintegration, BiasJacobianCorrectionMatchesReintegration) {
  const test::Trajectory tr;
  const auto imu = samples(tr, 0, 250'000'000, 1'000'000);
  const Eigen::Vector3d ba0(0.02, -0.01, 0.03), bg0(0.002, 0.001, -0.003);
  Preintegration pre(ba0, bg0, ImuNoise{});
  integrate_samples(pre, imu, 0, 250'000'000);
  const Eigen::Vector3d dba(0.03, -0.02, 0.01), dbg(0.004, -0.003, 0.002);
  Preintegration re = pre;
  re.repropagate(ba0 + dba, bg0 + dbg);
  // First-order correction: the error is second order in the bias change.
  const double eR =
      so3::log(Eigen::Matrix3d(pre.corrected_dR(bg0 + dbg).transpose() * re.dR())).norm();
  const double ev = (pre.corrected_dv(ba0 + dba, bg0 + dbg) - re.dv()).norm();
  const double ep = (pre.corrected_dp(ba0 + dba, bg0 + dbg) - re.dp()).norm();
  // Uncorrected errors, for scale.
  const double uR = so3::log(Eigen::Matrix3d(pre.dR().transpose() * re.dR())).norm();
  const double uv = (pre.dv() - re.dv()).norm();
  const double up = (pre.dp() - re.dp()).norm();
  EXPECT_GT(uR, 5e-4);
  EXPECT_LT(eR, 1e-6);
  EXPECT_LT(ev, 0.01 * uv);
  EXPECT_LT(ep, 0.01 * up);
  EXPECT_NEAR(re.ba_lin().x(), ba0.x() + dba.x(), 1e-15);
}

TEST(test_backend_preintegration, CovarianceMatchesMonteCarlo) {
  // Constant rotation and acceleration, 100 steps of 5 ms with white noise on each step.
  ImuNoise noise;
  noise.acc_noise_density = 0.02;
  noise.gyro_noise_density = 0.005;
  noise.acc_random_walk = 0.0;
  noise.gyro_random_walk = 0.0;
  const double dt = 0.005;
  const int steps = 100;
  const Eigen::Vector3d acc(0.5, -0.3, 9.7), gyro(0.3, -0.2, 0.5);
  Preintegration nominal(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), noise);
  for (int k = 0; k < steps; ++k) nominal.integrate(dt, acc, gyro);
  std::mt19937 rng(11);
  std::normal_distribution<double> na(0.0, noise.acc_noise_density / std::sqrt(dt));
  std::normal_distribution<double> ng(0.0, noise.gyro_noise_density / std::sqrt(dt));
  const int runs = 3000;
  Eigen::Matrix<double, 9, 9> S = Eigen::Matrix<double, 9, 9>::Zero();
  for (int r = 0; r < runs; ++r) {
    Preintegration p(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), noise);
    for (int k = 0; k < steps; ++k) {
      p.integrate(dt, acc + Eigen::Vector3d(na(rng), na(rng), na(rng)),
                  gyro + Eigen::Vector3d(ng(rng), ng(rng), ng(rng)));
    }
    Eigen::Matrix<double, 9, 1> e;
    e.segment<3>(kP) = p.dp() - nominal.dp();
    e.segment<3>(kR) = so3::log(Eigen::Matrix3d(nominal.dR().transpose() * p.dR()));
    e.segment<3>(kV) = p.dv() - nominal.dv();
    S += e * e.transpose();
  }
  S /= runs;
  const Eigen::Matrix<double, 9, 9> C = nominal.covariance().topLeftCorner<9, 9>();
  // Diagonal within 10 %, whole matrix within 10 % in Frobenius norm (3000 samples).
  for (int i = 0; i < 9; ++i) EXPECT_NEAR(S(i, i), C(i, i), 0.1 * C(i, i)) << "i = " << i;
  EXPECT_LT((S - C).norm(), 0.1 * C.norm());
}

TEST(test_backend_preintegration, AppendEqualsOneIntegration) {
  const test::Trajectory tr;
  const auto imu = samples(tr, 0, 200'000'000, 1'000'000);
  Preintegration a(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), ImuNoise{});
  Preintegration b = a, all = a;
  integrate_samples(a, imu, 0, 80'000'000);
  integrate_samples(b, imu, 80'000'000, 200'000'000);
  integrate_samples(all, imu, 0, 200'000'000);
  a.append(b);
  // Appending continues the integration: the same operations as one integration, bit for bit.
  EXPECT_TRUE((a.dp().array() == all.dp().array()).all());
  EXPECT_TRUE((a.covariance().array() == all.covariance().array()).all());
  EXPECT_EQ(a.dt(), all.dt());
  EXPECT_NEAR((a.dp() - all.dp()).norm(), 0.0, 1e-12);
  EXPECT_NEAR((a.covariance() - all.covariance()).norm(), 0.0,
              1e-12 + 1e-9 * all.covariance().norm());
}

TEST(test_backend_preintegration, CovarianceEqualsTheDenseTransition) {
  // The block-wise covariance update against cov <- A cov A^T + B Q B^T with dense A and B,
  // integrated here step by step (the deltas as in Forster et al.).
  const test::Trajectory tr;
  const auto imu = samples(tr, 0, 300'000'000, 1'000'000);
  ImuNoise noise;
  noise.acc_noise_density = 0.02;
  noise.gyro_noise_density = 0.003;
  noise.acc_random_walk = 0.001;
  noise.gyro_random_walk = 0.0001;
  const Eigen::Vector3d ba(0.05, -0.02, 0.01), bg(0.003, -0.002, 0.001);
  Preintegration pre(ba, bg, noise);
  Eigen::Matrix<double, 15, 15> C = Eigen::Matrix<double, 15, 15>::Zero();
  Eigen::Matrix3d dR = Eigen::Matrix3d::Identity();
  for (std::size_t k = 0; k + 1 < imu.size(); ++k) {
    const double dt = 1e-3;
    const Eigen::Vector3d acc = 0.5 * (imu[k].acc + imu[k + 1].acc);
    const Eigen::Vector3d gyro = 0.5 * (imu[k].gyro + imu[k + 1].gyro);
    pre.integrate(dt, acc, gyro);
    const Eigen::Vector3d a = acc - ba, w = gyro - bg;
    const Eigen::Matrix3d R = dR, dRs = so3::exp(w * dt), Jr = so3::right_jacobian(w * dt);
    const Eigen::Matrix3d Rax = R * so3::skew(a);
    Eigen::Matrix<double, 15, 15> A = Eigen::Matrix<double, 15, 15>::Identity();
    A.block<3, 3>(kP, kR) = -0.5 * Rax * dt * dt;
    A.block<3, 3>(kP, kV) = Eigen::Matrix3d::Identity() * dt;
    A.block<3, 3>(kP, kBa) = -0.5 * R * dt * dt;
    A.block<3, 3>(kR, kR) = dRs.transpose();
    A.block<3, 3>(kR, kBg) = -Jr * dt;
    A.block<3, 3>(kV, kR) = -Rax * dt;
    A.block<3, 3>(kV, kBa) = -R * dt;
    Eigen::Matrix<double, 15, 12> B = Eigen::Matrix<double, 15, 12>::Zero();
    B.block<3, 3>(kP, 0) = -0.5 * R * dt * dt;
    B.block<3, 3>(kR, 3) = -Jr * dt;
    B.block<3, 3>(kV, 0) = -R * dt;
    B.block<3, 3>(kBa, 6).setIdentity();
    B.block<3, 3>(kBg, 9).setIdentity();
    Eigen::Matrix<double, 12, 1> q;
    const double na = noise.acc_noise_density * noise.acc_noise_density / dt;
    const double ng = noise.gyro_noise_density * noise.gyro_noise_density / dt;
    const double nba = noise.acc_random_walk * noise.acc_random_walk * dt;
    const double nbg = noise.gyro_random_walk * noise.gyro_random_walk * dt;
    q << na, na, na, ng, ng, ng, nba, nba, nba, nbg, nbg, nbg;
    C = A * C * A.transpose() + B * q.asDiagonal() * B.transpose();
    dR = Eigen::Quaterniond(R * dRs).normalized().toRotationMatrix();
  }
  ASSERT_GT(C.norm(), 0.0);
  EXPECT_LT((pre.covariance() - C).norm(), 1e-10 * C.norm());
  EXPECT_LT((pre.covariance() - pre.covariance().transpose()).norm(), 1e-12 * C.norm());
}
