#include "aquaev/backend/preintegration.hpp"

#include <algorithm>

#include "aquaev/backend/so3.hpp"
#include "aquaev/core/time.hpp"

namespace aquaev::backend {

Preintegration::Preintegration(const Eigen::Vector3d& ba, const Eigen::Vector3d& bg,
                               const ImuNoise& noise)
    : noise_(noise), ba_(ba), bg_(bg) {
  reset();
}

void Preintegration::reset() {
  dt_ = 0.0;
  dR_.setIdentity();
  dv_.setZero();
  dp_.setZero();
  J_R_bg_.setZero();
  J_v_ba_.setZero();
  J_v_bg_.setZero();
  J_p_ba_.setZero();
  J_p_bg_.setZero();
  cov_.setZero();
}

void Preintegration::integrate(double dt, const Eigen::Vector3d& acc, const Eigen::Vector3d& gyro) {
  if (!(dt > 0.0)) return;
  steps_.push_back({dt, acc, gyro});
  propagate(steps_.back());
}

void Preintegration::propagate(const Step& s) {
  using so3::skew;
  const double dt = s.dt;
  const double dt2 = dt * dt;
  const Eigen::Vector3d a = s.acc - ba_;
  const Eigen::Vector3d w = s.gyro - bg_;
  const Eigen::Matrix3d R = dR_;  // rotation at the start of the step
  const Eigen::Matrix3d dR_step = so3::exp(w * dt);
  const Eigen::Matrix3d Jr = so3::right_jacobian(w * dt);
  const Eigen::Matrix3d Ra_x = R * skew(a);

  // Covariance (error state [p, theta, v, ba, bg]; noise [na, ng, nba, nbg]).
  Matrix15d A = Matrix15d::Identity();
  A.block<3, 3>(kP, kR) = -0.5 * Ra_x * dt2;
  A.block<3, 3>(kP, kV) = Eigen::Matrix3d::Identity() * dt;
  A.block<3, 3>(kP, kBa) = -0.5 * R * dt2;
  A.block<3, 3>(kR, kR) = dR_step.transpose();
  A.block<3, 3>(kR, kBg) = -Jr * dt;
  A.block<3, 3>(kV, kR) = -Ra_x * dt;
  A.block<3, 3>(kV, kBa) = -R * dt;
  Eigen::Matrix<double, 15, 12> B = Eigen::Matrix<double, 15, 12>::Zero();
  B.block<3, 3>(kP, 0) = -0.5 * R * dt2;
  B.block<3, 3>(kR, 3) = -Jr * dt;
  B.block<3, 3>(kV, 0) = -R * dt;
  B.block<3, 3>(kBa, 6).setIdentity();
  B.block<3, 3>(kBg, 9).setIdentity();
  Eigen::Matrix<double, 12, 1> q;
  const double na = noise_.acc_noise_density * noise_.acc_noise_density / dt;
  const double ng = noise_.gyro_noise_density * noise_.gyro_noise_density / dt;
  const double nba = noise_.acc_random_walk * noise_.acc_random_walk * dt;
  const double nbg = noise_.gyro_random_walk * noise_.gyro_random_walk * dt;
  q << na, na, na, ng, ng, ng, nba, nba, nba, nbg, nbg, nbg;
  cov_ = A * cov_ * A.transpose() + B * q.asDiagonal() * B.transpose();

  // Bias Jacobians (Forster et al., App. B), using the values at the start of the step.
  J_p_ba_ += J_v_ba_ * dt - 0.5 * R * dt2;
  J_p_bg_ += J_v_bg_ * dt - 0.5 * Ra_x * J_R_bg_ * dt2;
  J_v_ba_ += -R * dt;
  J_v_bg_ += -Ra_x * J_R_bg_ * dt;
  J_R_bg_ = dR_step.transpose() * J_R_bg_ - Jr * dt;

  // Deltas.
  dp_ += dv_ * dt + 0.5 * R * a * dt2;
  dv_ += R * a * dt;
  dR_ = R * dR_step;
  // Keep dR_ orthonormal over long intervals.
  dR_ = Eigen::Quaterniond(dR_).normalized().toRotationMatrix();
  dt_ += dt;
}

void Preintegration::repropagate(const Eigen::Vector3d& ba, const Eigen::Vector3d& bg) {
  ba_ = ba;
  bg_ = bg;
  reset();
  for (const auto& s : steps_) propagate(s);
}

void Preintegration::append(const Preintegration& next) {
  // Continuing from the current state with this interval's biases is what a re-propagation of
  // the joined steps would compute, operation for operation, without redoing the first part.
  steps_.reserve(steps_.size() + next.steps_.size());
  for (const Step& s : next.steps_) {
    steps_.push_back(s);
    propagate(steps_.back());
  }
}

Eigen::Matrix3d Preintegration::corrected_dR(const Eigen::Vector3d& bg) const {
  return dR_ * so3::exp(J_R_bg_ * (bg - bg_));
}

Eigen::Vector3d Preintegration::corrected_dv(const Eigen::Vector3d& ba,
                                             const Eigen::Vector3d& bg) const {
  return dv_ + J_v_ba_ * (ba - ba_) + J_v_bg_ * (bg - bg_);
}

Eigen::Vector3d Preintegration::corrected_dp(const Eigen::Vector3d& ba,
                                             const Eigen::Vector3d& bg) const {
  return dp_ + J_p_ba_ * (ba - ba_) + J_p_bg_ * (bg - bg_);
}

int integrate_samples(Preintegration& pre, std::span<const ImuSample> samples, TimeNs t0_ns,
                      TimeNs t1_ns) {
  if (samples.empty() || t1_ns <= t0_ns) return 0;
  int n = 0;
  const auto step = [&](TimeNs a, TimeNs b, const Eigen::Vector3d& acc,
                        const Eigen::Vector3d& gyro) {
    const TimeNs lo = std::max(a, t0_ns);
    const TimeNs hi = std::min(b, t1_ns);
    if (hi <= lo) return;
    pre.integrate(to_seconds(hi - lo), acc, gyro);
    ++n;
  };
  const auto& first = samples.front();
  if (first.t_ns > t0_ns) step(t0_ns, first.t_ns, first.acc, first.gyro);
  for (std::size_t k = 0; k + 1 < samples.size(); ++k) {
    const auto& s0 = samples[k];
    const auto& s1 = samples[k + 1];
    step(s0.t_ns, s1.t_ns, 0.5 * (s0.acc + s1.acc), 0.5 * (s0.gyro + s1.gyro));
  }
  const auto& last = samples.back();
  if (last.t_ns < t1_ns) step(last.t_ns, t1_ns, last.acc, last.gyro);
  return n;
}

}  // namespace aquaev::backend
