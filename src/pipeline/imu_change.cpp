#include "aquaev/pipeline/imu_change.hpp"

#include <stdexcept>

namespace aquaev::pipeline {

ImuChangeTest::ImuChangeTest(const ImuNoise& noise, double window_s, double chi2_threshold)
    : noise_(noise), window_ns_(static_cast<TimeNs>(window_s * 1e9)), chi2_(chi2_threshold) {
  if (!(window_s > 0.0) || !(chi2_threshold > 0.0))
    throw std::invalid_argument("ImuChangeTest: window_s and chi2_threshold must be > 0");
}

void ImuChangeTest::add(std::span<const ImuSample> samples) {
  samples_.insert(samples_.end(), samples.begin(), samples.end());
  if (samples_.empty()) return;
  const TimeNs oldest = samples_.back().t_ns - 2 * window_ns_;
  while (!samples_.empty() && samples_.front().t_ns < oldest) samples_.pop_front();
}

std::optional<bool> ImuChangeTest::changed() const {
  // No noise model (a rig without an IMU calibration): nothing to test against.
  if (!(noise_.acc_noise_density > 0.0) || !(noise_.gyro_noise_density > 0.0) ||
      !(noise_.update_rate_hz > 0.0) || samples_.empty())
    return std::nullopt;
  const TimeNs t_end = samples_.back().t_ns;
  // Two windows of history, to within a tenth of a window (sample jitter and gaps).
  if (samples_.front().t_ns > t_end - 2 * window_ns_ + window_ns_ / 10) return std::nullopt;
  Eigen::Vector3d g1 = Eigen::Vector3d::Zero(), g2 = g1, a1 = g1, a2 = g1;
  int n1 = 0, n2 = 0;
  for (const ImuSample& m : samples_) {
    if (m.t_ns < t_end - window_ns_) {
      g1 += m.gyro;
      a1 += m.acc;
      ++n1;
    } else {
      g2 += m.gyro;
      a2 += m.acc;
      ++n2;
    }
  }
  if (n1 < 4 || n2 < 4) return std::nullopt;
  // Discrete white noise per sample: density^2 x rate; the difference of the two means has
  // variance sigma^2 (1/n1 + 1/n2) per axis.
  const double k = 1.0 / n1 + 1.0 / n2;
  const double var_g =
      noise_.gyro_noise_density * noise_.gyro_noise_density * noise_.update_rate_hz * k;
  const double var_a =
      noise_.acc_noise_density * noise_.acc_noise_density * noise_.update_rate_hz * k;
  const double chi_g = (g2 / n2 - g1 / n1).squaredNorm() / var_g;
  const double chi_a = (a2 / n2 - a1 / n1).squaredNorm() / var_a;
  return chi_g > chi2_ || chi_a > chi2_;
}

}  // namespace aquaev::pipeline
