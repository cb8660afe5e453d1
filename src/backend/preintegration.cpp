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

  // Covariance (error state [p, theta, v, ba, bg]; noise [na, ng, nba, nbg]):
  // cov <- A cov A^T + B Q B^T with the transition
  //   A = I except A_pr = -R [a]x dt^2 / 2, A_pv = I dt, A_pba = -R dt^2 / 2,
  //                A_rr = dR_step^T, A_rbg = -Jr dt, A_vr = -R [a]x dt, A_vba = -R dt,
  // and B = [B_pa = -R dt^2 / 2; B_rg = -Jr dt; B_va = -R dt; I (ba walk); I (bg walk)],
  // evaluated block by block: A is identity but for seven 3x3 blocks, so the dense 15x15
  // products would spend most of their work on zeros and ones.
  const Eigen::Matrix3d A_pr = -0.5 * Ra_x * dt2;
  const Eigen::Matrix3d A_pba = -0.5 * R * dt2;
  const Eigen::Matrix3d A_rr = dR_step.transpose();
  const Eigen::Matrix3d A_rbg = -Jr * dt;
  const Eigen::Matrix3d A_vr = -Ra_x * dt;
  const Eigen::Matrix3d A_vba = -R * dt;
  Matrix15d M;  // A cov
  M.block<3, 15>(kP, 0) = cov_.block<3, 15>(kP, 0) + A_pr * cov_.block<3, 15>(kR, 0) +
                          dt * cov_.block<3, 15>(kV, 0) + A_pba * cov_.block<3, 15>(kBa, 0);
  M.block<3, 15>(kR, 0) = A_rr * cov_.block<3, 15>(kR, 0) + A_rbg * cov_.block<3, 15>(kBg, 0);
  M.block<3, 15>(kV, 0) = A_vr * cov_.block<3, 15>(kR, 0) + cov_.block<3, 15>(kV, 0) +
                          A_vba * cov_.block<3, 15>(kBa, 0);
  M.block<6, 15>(kBa, 0) = cov_.block<6, 15>(kBa, 0);
  // cov = M A^T
  cov_.block<15, 3>(0, kP) = M.block<15, 3>(0, kP) + M.block<15, 3>(0, kR) * A_pr.transpose() +
                             dt * M.block<15, 3>(0, kV) +
                             M.block<15, 3>(0, kBa) * A_pba.transpose();
  cov_.block<15, 3>(0, kR) =
      M.block<15, 3>(0, kR) * A_rr.transpose() + M.block<15, 3>(0, kBg) * A_rbg.transpose();
  cov_.block<15, 3>(0, kV) = M.block<15, 3>(0, kR) * A_vr.transpose() + M.block<15, 3>(0, kV) +
                             M.block<15, 3>(0, kBa) * A_vba.transpose();
  cov_.block<15, 6>(0, kBa) = M.block<15, 6>(0, kBa);
  // + B Q B^T (the same density on each axis of a noise, so each block is n * B_x B_y^T)
  const double na = noise_.acc_noise_density * noise_.acc_noise_density / dt;
  const double ng = noise_.gyro_noise_density * noise_.gyro_noise_density / dt;
  const double nba = noise_.acc_random_walk * noise_.acc_random_walk * dt;
  const double nbg = noise_.gyro_random_walk * noise_.gyro_random_walk * dt;
  const Eigen::Matrix3d B_pa = -0.5 * R * dt2;
  const Eigen::Matrix3d B_va = -R * dt;
  const Eigen::Matrix3d B_rg = -Jr * dt;
  cov_.block<3, 3>(kP, kP) += na * B_pa * B_pa.transpose();
  const Eigen::Matrix3d pv = na * B_pa * B_va.transpose();
  cov_.block<3, 3>(kP, kV) += pv;
  cov_.block<3, 3>(kV, kP) += pv.transpose();
  cov_.block<3, 3>(kV, kV) += na * B_va * B_va.transpose();
  cov_.block<3, 3>(kR, kR) += ng * B_rg * B_rg.transpose();
  cov_.block<3, 3>(kBa, kBa).diagonal().array() += nba;
  cov_.block<3, 3>(kBg, kBg).diagonal().array() += nbg;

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
