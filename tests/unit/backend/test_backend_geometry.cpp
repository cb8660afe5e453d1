#include <random>

#include <gtest/gtest.h>

#include "aquaev/backend/so3.hpp"

namespace so3 = aquaev::backend::so3;

namespace {
Eigen::Vector3d random_vec(std::mt19937& rng, double scale) {
  std::uniform_real_distribution<double> u(-scale, scale);
  return {u(rng), u(rng), u(rng)};
}
}  // namespace

TEST(test_backend_so3, SkewIsCrossProduct) {
  std::mt19937 rng(1);
  const Eigen::Vector3d a = random_vec(rng, 2), b = random_vec(rng, 2);
  EXPECT_NEAR((so3::skew(a) * b - a.cross(b)).norm(), 0.0, 1e-12);
}

TEST(test_backend_so3, ExpLogRoundTrip) {
  std::mt19937 rng(2);
  for (int i = 0; i < 100; ++i) {
    const Eigen::Vector3d phi = random_vec(rng, 1.7);
    const Eigen::Matrix3d R = so3::exp(phi);
    EXPECT_NEAR((R.transpose() * R - Eigen::Matrix3d::Identity()).norm(), 0.0, 1e-12);
    EXPECT_NEAR((so3::log(R) - phi).norm(), 0.0, 1e-9);
    EXPECT_NEAR((so3::exp_quat(phi).toRotationMatrix() - R).norm(), 0.0, 1e-12);
    const Eigen::AngleAxisd aa(phi.norm(), phi.normalized());
    EXPECT_NEAR((aa.toRotationMatrix() - R).norm(), 0.0, 1e-12);
  }
  EXPECT_NEAR(so3::log(Eigen::Matrix3d::Identity()).norm(), 0.0, 1e-15);
  const Eigen::Vector3d tiny(1e-10, -2e-10, 3e-10);
  EXPECT_NEAR((so3::log(so3::exp(tiny)) - tiny).norm(), 0.0, 1e-16);
}

TEST(test_backend_so3, RightJacobianMatchesNumerical) {
  std::mt19937 rng(3);
  for (int i = 0; i < 20; ++i) {
    const Eigen::Vector3d phi = random_vec(rng, i == 0 ? 1e-7 : 1.5);
    const Eigen::Matrix3d Jr = so3::right_jacobian(phi);
    // Exp(phi + d) = Exp(phi) Exp(Jr d)  =>  column k of Jr = Log(Exp(phi)^T Exp(phi + h e_k)) / h
    const double h = 1e-6;
    for (int k = 0; k < 3; ++k) {
      Eigen::Vector3d e = Eigen::Vector3d::Zero();
      e(k) = h;
      const Eigen::Vector3d col = (so3::log(so3::exp(phi).transpose() * so3::exp(phi + e)) -
                                   so3::log(so3::exp(phi).transpose() * so3::exp(phi - e))) /
                                  (2 * h);
      for (int r = 0; r < 3; ++r) EXPECT_NEAR(Jr(r, k), col(r), 1e-7);
    }
    EXPECT_NEAR((so3::right_jacobian_inv(phi) * Jr - Eigen::Matrix3d::Identity()).norm(), 0.0,
                1e-9);
  }
}
