#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "aquaev/backend/triangulation.hpp"

#include "backend_test_helpers.hpp"

using namespace aquaev;
using namespace aquaev::backend;

namespace {
/// Observation of a left-camera point through the rig, with pixel noise sigma.
FeatureObservation observe(const StereoRig& rig, const Eigen::Vector3d& p_cl, double sigma,
                           std::mt19937& rng, bool stereo = true, int age = 0) {
  std::normal_distribution<double> n(0.0, sigma);
  FeatureObservation o;
  o.age = age;
  Eigen::Vector2d uv;
  EXPECT_TRUE(rig.left->project(p_cl, uv));
  o.uv_left = uv + Eigen::Vector2d(n(rng), n(rng));
  EXPECT_TRUE(rig.left->undistort(o.uv_left, o.xn_left));
  if (stereo) {
    EXPECT_TRUE(rig.right->project(rig.T_cr_cl * p_cl, uv));
    o.uv_right = uv + Eigen::Vector2d(n(rng), n(rng));
    Eigen::Vector2d xn;
    EXPECT_TRUE(rig.right->undistort(*o.uv_right, xn));
    o.xn_right = xn;
  }
  return o;
}
}  // namespace

TEST(test_backend_triangulation, DltRecoversExactPoint) {
  Eigen::Matrix<double, 3, 4> P1 = Eigen::Matrix<double, 3, 4>::Zero(), P2;
  P1.leftCols<3>().setIdentity();
  const Eigen::Isometry3d T = test::make_rig().T_cr_cl;
  P2 = T.matrix().topRows<3>();
  const Eigen::Vector3d X(0.3, -0.2, 2.5);
  const Eigen::Vector3d x2 = T * X;
  const auto p = triangulate_dlt(P1, P2, X.head<2>() / X.z(), x2.head<2>() / x2.z());
  ASSERT_TRUE(p);
  EXPECT_NEAR((*p - X).norm(), 0.0, 1e-9);
}

TEST(test_backend_triangulation, StereoRecoversDepthsWithinNoiseBound) {
  const StereoRig rig = test::make_rig();
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> ux(-0.4, 0.4), uz(0.8, 4.0);
  const TriangulationOptions opt;
  const double sigma = 0.3;  // px
  int accepted = 0;
  for (int i = 0; i < 200; ++i) {
    const double z = uz(rng);
    const Eigen::Vector3d X(ux(rng) * z, ux(rng) * z * 0.7, z);
    const auto o = observe(rig, X, sigma, rng);
    const auto p = triangulate_stereo(rig, o, opt);
    if (!p) continue;
    ++accepted;
    // depth error of stereo: dz ~ z^2 / (f b) * d_disparity; bound at 5 sigma of the disparity
    const double bound = z * z / (260.0 * 0.12) * 5.0 * sigma * std::sqrt(2.0) + 1e-6;
    EXPECT_NEAR(p->p_cl.z(), z, bound) << "z = " << z;
    EXPECT_LE(p->reproj_px, opt.max_reproj_px);
  }
  EXPECT_GT(accepted, 190);
}

TEST(test_backend_triangulation, GatesRejectOutsideDepthAndBadMatches) {
  const StereoRig rig = test::make_rig();
  std::mt19937 rng(8);
  TriangulationOptions opt;
  opt.z_min_m = 1.0;
  opt.z_max_m = 7.0;
  EXPECT_FALSE(triangulate_stereo(rig, observe(rig, {0.1, 0.1, 0.6}, 0.0, rng), opt));
  EXPECT_FALSE(triangulate_stereo(rig, observe(rig, {0.1, 0.1, 9.0}, 0.0, rng), opt));
  EXPECT_TRUE(triangulate_stereo(rig, observe(rig, {0.1, 0.1, 3.0}, 0.0, rng), opt));
  // A wrong vertical match (8 px off the epipolar line) fails the reprojection gate.
  auto o = observe(rig, {0.1, 0.1, 3.0}, 0.0, rng);
  *o.uv_right += Eigen::Vector2d(0.0, 8.0);
  Eigen::Vector2d xn;
  ASSERT_TRUE(rig.right->undistort(*o.uv_right, xn));
  o.xn_right = xn;
  EXPECT_FALSE(triangulate_stereo(rig, o, opt));
  opt.max_reproj_px = 10.0;
  EXPECT_TRUE(triangulate_stereo(rig, o, opt));
  // No right match: nothing.
  EXPECT_FALSE(triangulate_stereo(rig, observe(rig, {0.1, 0.1, 3.0}, 0.0, rng, false), opt));
}

TEST(test_backend_triangulation, LatestFirstRecoversTrackWhoseFirstMatchFailed) {
  const StereoRig rig = test::make_rig();
  std::mt19937 rng(9);
  // A track seen in 4 frames while the camera moves along x; the first stereo match failed
  // (no right match), frames 2 and 3 have valid matches, frame 3 is the most recent.
  std::vector<FeatureObservation> obs;
  const Eigen::Vector3d X_w(0.2, 0.1, 2.0);
  for (int k = 0; k < 4; ++k) {
    const Eigen::Vector3d X_c = X_w - Eigen::Vector3d(0.05 * k, 0.0, 0.0);
    obs.push_back(observe(rig, X_c, 0.0, rng, k >= 2, k));
  }
  // Frame 1: a wrong match that fails the gate.
  obs[1].uv_right = obs[0].uv_left + Eigen::Vector2d(-3.0, 6.0);
  Eigen::Vector2d xn;
  ASSERT_TRUE(rig.right->undistort(*obs[1].uv_right, xn));
  obs[1].xn_right = xn;
  std::vector<const FeatureObservation*> hist;
  for (const auto& o : obs) hist.push_back(&o);

  TriangulationOptions latest;
  const auto s = seed_depth(rig, hist, latest);
  ASSERT_TRUE(s);
  EXPECT_EQ(s->index, 3u);  // the most recent valid stereo observation
  EXPECT_NEAR(s->point.p_cl.z(), 2.0, 1e-6);
  EXPECT_NEAR(s->point.p_cl.x(), 0.2 - 0.15, 1e-6);

  TriangulationOptions first = latest;
  first.mode = TriangulationMode::kFirstOnly;
  EXPECT_FALSE(seed_depth(rig, hist, first));
  // Baseline mode does give a depth when the first observation itself is a valid stereo match.
  obs[0] = observe(rig, X_w, 0.0, rng, true, 0);
  const auto s0 = seed_depth(rig, hist, first);
  ASSERT_TRUE(s0);
  EXPECT_EQ(s0->index, 0u);
  // ...but never from a later frame when the history no longer starts at the track's birth.
  std::vector<const FeatureObservation*> tail(hist.begin() + 2, hist.end());
  EXPECT_FALSE(seed_depth(rig, tail, first));
  EXPECT_TRUE(seed_depth(rig, tail, latest));
}

TEST(test_backend_triangulation, RightCorrectionUndoesAShiftedAndScaledRightCamera) {
  // The right observation as a right camera with an offset b and a scale s sees it: without the
  // correction the depth is off by several per cent, with it exact.
  const StereoRig rig = test::make_rig();
  std::mt19937 rng(3);
  const Eigen::Vector3d p_cl(0.25, -0.15, 1.8);
  FeatureObservation o = observe(rig, p_cl, 0.0, rng);
  const double b = 0.01, s = 0.008;
  const Eigen::Vector2d xn = (1.0 + s) * *o.xn_right + Eigen::Vector2d(b, 0.0);
  Eigen::Vector2d uv;
  ASSERT_TRUE(rig.right->project(Eigen::Vector3d(xn.x(), xn.y(), 1.0), uv));
  o.xn_right = xn;
  o.uv_right = uv;
  TriangulationOptions opt;
  opt.max_reproj_px = 1.0;
  const auto raw = triangulate_stereo(rig, o, opt);
  ASSERT_TRUE(raw);
  EXPECT_GT(std::abs(raw->p_cl.z() - p_cl.z()), 0.03 * p_cl.z());
  const auto fixed = triangulate_stereo(rig, o, opt, Eigen::Vector2d(b, s));
  ASSERT_TRUE(fixed);
  EXPECT_NEAR((fixed->p_cl - p_cl).norm(), 0.0, 1e-9);
  EXPECT_LT(fixed->reproj_px, 1e-6);
}
