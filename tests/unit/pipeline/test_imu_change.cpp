#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "aquaev/pipeline/imu_change.hpp"

namespace aquaev::pipeline {
namespace {

constexpr double kRate = 1000.0;

/// IMU samples at kRate over [t0, t0 + duration) with the calibrated white noise added to the
/// true angular rate and specific force (functions of t in seconds).
template <class Gyro, class Acc>
std::vector<ImuSample> samples(const ImuNoise& noise, double t0, double duration, Gyro gyro,
                               Acc acc, std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  const double sg = noise.gyro_noise_density * std::sqrt(kRate);
  const double sa = noise.acc_noise_density * std::sqrt(kRate);
  std::vector<ImuSample> out;
  // On the global grid of kRate: sample k at k / kRate for every k in [t0, t0 + duration).
  const auto first = static_cast<long>(std::ceil(t0 * kRate - 1e-9));
  const auto end = static_cast<long>(std::ceil((t0 + duration) * kRate - 1e-9));
  for (long k = first; k < end; ++k) {
    const double t = static_cast<double>(k) / kRate;
    ImuSample m;
    m.t_ns = static_cast<TimeNs>(t * 1e9);
    m.gyro = gyro(t) + sg * Eigen::Vector3d(n(rng), n(rng), n(rng));
    m.acc = acc(t) + sa * Eigen::Vector3d(n(rng), n(rng), n(rng));
    out.push_back(m);
  }
  return out;
}

/// The fraction of packets (60 Hz) after the first two windows in which the test says "changed".
template <class Gyro, class Acc>
double changed_fraction(double duration, Gyro gyro, Acc acc, std::uint64_t seed) {
  ImuNoise noise;
  noise.update_rate_hz = kRate;
  ImuChangeTest test(noise, 0.25, 16.27);
  std::mt19937_64 rng(seed);
  const double packet = 1.0 / 60.0;
  int decided = 0, changed = 0;
  for (int p = 0; p * packet < duration; ++p) {
    const double t = p * packet;
    const auto s = samples(noise, t, packet, gyro, acc, rng);
    test.add(s);
    if (const auto c = test.changed()) {
      ++decided;
      changed += *c ? 1 : 0;
    } else {
      EXPECT_LT(t, 0.55) << "two windows of history are there after 0.5 s";
    }
  }
  EXPECT_GT(decided, 0);
  return decided > 0 ? static_cast<double>(changed) / decided : 1.0;
}

const Eigen::Vector3d kGravity(0.0, 0.0, 9.81);

TEST(ImuChangeTest, StillIsSteady) {
  const double f = changed_fraction(
      20.0, [](double) { return Eigen::Vector3d::Zero().eval(); }, [](double) { return kGravity; },
      1);
  // At 99.9 % per sensor about 0.2 % of the decisions are false alarms in expectation; the
  // windows of consecutive packets overlap, so they come in runs.
  EXPECT_LT(f, 0.03);
}

TEST(ImuChangeTest, ASteadyTurnIsSteadyToo) {
  // The IMU cannot tell a steady turn or glide from rest: the test only confirms change.
  const double f = changed_fraction(
      10.0, [](double) { return Eigen::Vector3d(0.0, 0.0, 0.3); }, [](double) { return kGravity; },
      2);
  EXPECT_LT(f, 0.03);
}

TEST(ImuChangeTest, ResumingFromAStopIsAChange) {
  // A stop, then a 1.2 s cosine ramp to 0.12 m/s (acceleration up to 0.16 m/s^2), as in the
  // simulator's stops. The test sees a change of the specific force: most of the ramp, but not
  // where the two windows straddle the peak acceleration symmetrically (equal means).
  constexpr double kRamp = 1.2, kSpeed = 0.12;
  ImuNoise noise;
  noise.update_rate_hz = kRate;
  ImuChangeTest test(noise, 0.25, 16.27);
  std::mt19937_64 rng(3);
  auto acc = [&](double t) {
    const double a = (t < 1.0 || t > 1.0 + kRamp)
                         ? 0.0
                         : kSpeed * M_PI / (2.0 * kRamp) * std::sin(M_PI * (t - 1.0) / kRamp);
    return Eigen::Vector3d(a, 0.0, 9.81);
  };
  auto gyro = [](double) { return Eigen::Vector3d::Zero().eval(); };
  int in_ramp = 0, changed_in_ramp = 0, before = 0, changed_before = 0;
  for (int p = 0; p / 60.0 < 1.0 + kRamp; ++p) {
    const double t = p / 60.0;
    test.add(samples(noise, t, 1.0 / 60.0, gyro, acc, rng));
    const auto c = test.changed();
    if (!c) continue;
    if (t < 1.0) {
      ++before;
      changed_before += *c ? 1 : 0;
    } else if (t > 1.0 + 0.15 && t < 1.0 + kRamp - 0.15) {
      ++in_ramp;
      changed_in_ramp += *c ? 1 : 0;
    }
  }
  ASSERT_GT(before, 10);
  ASSERT_GT(in_ramp, 30);
  EXPECT_EQ(changed_before, 0);
  EXPECT_GE(changed_in_ramp, in_ramp * 3 / 4);
}

TEST(ImuChangeTest, NoNoiseModelDecidesNothing) {
  ImuNoise none;
  none.acc_noise_density = 0.0;
  ImuChangeTest test(none, 0.25, 16.27);
  std::vector<ImuSample> s(1000);
  for (int i = 0; i < 1000; ++i) s[i].t_ns = static_cast<TimeNs>(i) * 1'000'000;
  test.add(s);
  EXPECT_FALSE(test.changed().has_value());
  EXPECT_THROW(ImuChangeTest(ImuNoise{}, 0.0, 16.27), std::invalid_argument);
}

}  // namespace
}  // namespace aquaev::pipeline
