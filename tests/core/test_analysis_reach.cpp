// SPDX-License-Identifier: MIT
// The workspace's volume and coverage: the hit-or-miss estimator against closed forms, the
// classifiers against the forward kinematics of joint samples, and estimates that agree with
// each other whatever the point count (N against 4N within their stated errors).

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "hapticon/core/analysis/analysis.hpp"
#include "hapticon/core/model/kinematics.hpp"

namespace hapticon::core {
namespace {

WorkspaceSettings reachSettings(std::uint64_t points) {
  WorkspaceSettings s;
  s.samples = 20'000;
  s.seed = 11;
  s.threads = 2;
  s.voxel = 0.01;
  s.orientation_cell = 0.04;
  s.keep = 0;
  s.reach_points = points;
  return s;
}

Box3 cube(double half) {
  Box3 b;
  b.min = Vec3::Constant(-half);
  b.max = Vec3::Constant(half);
  return b;
}

// A ball through the estimator: its volume, and its coverage of a hemisphere twice its radius
// (the hemisphere of radius rho contains the upper half of the ball of radius rho / 2: coverage
// (2/3 pi (rho/2)^3) / (2/3 pi rho^3) = 1/8, the lower half outside).
TEST(AnalysisReach, HitOrMissMatchesTheClosedFormsOfABall) {
  const double rho = 0.1, r = 0.05;
  WorkspaceSettings s = reachSettings(200'000);
  s.required.shape = RegionShape::Sector;
  s.required.radius = rho;
  s.required.height = rho;  // a sector with its cap as high as its radius: a hemisphere
  auto ball = [r](const Vec3& p) { return p.norm() <= r; };
  const ReachEstimate e = detail::hitOrMiss(cube(rho), s, 0.0, 1, ball);
  const double ball_volume = 4.0 / 3.0 * kPi * r * r * r;
  ASSERT_EQ(e.points, s.reach_points);
  EXPECT_NEAR(e.box_volume, 8.0 * rho * rho * rho, 1e-15);
  EXPECT_GT(e.volume.std_error, 0.0);
  EXPECT_LT(e.volume.std_error, 0.02 * ball_volume);
  EXPECT_NEAR(e.volume.value, ball_volume, 3.0 * e.volume.std_error);
  EXPECT_NEAR(e.region_volume, 2.0 / 3.0 * kPi * rho * rho * rho, 1e-15);
  EXPECT_NEAR(e.coverage.value, 0.125, 3.0 * e.coverage.std_error);
  EXPECT_NEAR(e.outside.value, 0.5 * ball_volume, 3.0 * e.outside.std_error);
  EXPECT_TRUE(e.volume_check.consistent);
  // The binomial error of the fraction the estimate implies.
  const double f = ball_volume / e.box_volume;
  EXPECT_NEAR(e.volume.std_error, e.box_volume * std::sqrt(f * (1 - f) / double(e.points)),
              0.05 * e.volume.std_error);

  // Quadrupling the points shrinks the error by about half and keeps the estimate.
  s.reach_points *= 4;
  const ReachEstimate big = detail::hitOrMiss(cube(rho), s, 0.0, 1, ball);
  EXPECT_NEAR(big.volume.std_error, 0.5 * e.volume.std_error, 0.05 * e.volume.std_error);
  EXPECT_TRUE(convergenceCheck(e.volume, big.volume).consistent);
  EXPECT_NEAR(big.volume.value, ball_volume, 3.0 * big.volume.std_error);
}

TEST(AnalysisReach, ConvergenceCheckFlagsAnEstimateThatMoved) {
  const ConvergenceCheck same = convergenceCheck({1.0, 0.02}, {1.01, 0.01});
  EXPECT_NEAR(same.z, 0.01 / std::sqrt(0.02 * 0.02 - 0.01 * 0.01), 1e-12);
  EXPECT_TRUE(same.consistent);
  const ConvergenceCheck moved = convergenceCheck({1.0, 0.02}, {1.1, 0.01});
  EXPECT_FALSE(moved.consistent);
}

// Every platform and handle point the joint sampling produces is in the classifiers' sets (the
// handle up to the wrist grid: a point reached only between two grid poses is missed, at the
// set's edge), and the classifier's volume is what joint sampling bounds from below.
TEST(AnalysisReach, ClassifiersContainTheForwardKinematicsOfJointSamples) {
  const DeviceModel m;
  const detail::ReachClassifier reach(m, 10.0, 2.0 * kPi / 180.0);
  // The reference handle point moves with q4 only (docs/analysis-results.md): 91 poses.
  EXPECT_EQ(reach.wristOffsets().size(), 91U);
  EXPECT_NEAR(reach.wristStep(), 2.0 * kPi / 180.0, 1e-12);
  std::mt19937_64 g(5);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int platform_in = 0, handle_in = 0, n = 0;
  for (int k = 0; k < 4000; ++k) {
    Vec6 q;
    for (int i = 0; i < 6; ++i)
      q[i] = m.limits.lower[i] + (m.limits.upper[i] - m.limits.lower[i]) * u(g);
    HandlePose pose;
    if (handleForward(m, q, pose) != KinStatus::Ok) continue;
    Singularity sing;
    if (deltaSingularity(m, q.head<3>(), sing) != KinStatus::Ok || !(sing.cond_jd <= 10.0)) {
      continue;
    }
    ++n;
    platform_in += reach.platform(pose.platform) ? 1 : 0;
    handle_in += reach.handle(pose.position) ? 1 : 0;
  }
  ASSERT_GT(n, 3000);
  EXPECT_EQ(platform_in, n);
  EXPECT_GE(handle_in, n - n / 200);
  // Points far outside the delta's reach are not in either set.
  EXPECT_FALSE(reach.platform(Vec3(0.0, 0.0, -0.2)));
  EXPECT_FALSE(reach.handle(Vec3(0.0, 0.0, 1.0)));
}

// A device whose handle point is the platform's: the handle set is the platform set.
TEST(AnalysisReach, WithoutAWristOffsetTheHandleSetIsThePlatformSet) {
  DeviceModel m;
  m.wrist.t5.setZero();
  m.wrist.t6.setZero();
  m.wrist.th.setZero();
  const detail::ReachClassifier reach(m, 10.0, 2.0 * kPi / 180.0);
  ASSERT_EQ(reach.wristOffsets().size(), 1U);
  WorkspaceSettings s = reachSettings(40'000);
  const WorkspaceResult r = runWorkspace(m, s);
  EXPECT_EQ(r.wrist_poses, 1U);
  // Two independent estimates (separate random streams) of one volume over one box.
  EXPECT_DOUBLE_EQ(r.platform.reach.box_volume, r.handle.reach.box_volume);
  EXPECT_NEAR(r.platform.reach.volume.value, r.handle.reach.volume.value,
              3.0 * std::hypot(r.platform.reach.volume.std_error, r.handle.reach.volume.std_error));
}

// The estimates do not grow with the sample count: N and 4N agree within their errors (the N
// points are the first of the 4N, so the check is the nested one), while the voxels the joint
// samples touch do grow; the volume also matches a brute-force count of the classified centres
// of a fine grid (a midpoint rule over the same set).
TEST(AnalysisReach, WorkspaceEstimatesAgreeAtNAndFourN) {
  const DeviceModel m;
  WorkspaceSettings s = reachSettings(50'000);
  const WorkspaceResult a = runWorkspace(m, s);
  s.reach_points *= 4;
  s.samples *= 4;
  const WorkspaceResult b = runWorkspace(m, s);
  for (auto get : {+[](const WorkspaceResult& r) { return r.platform.reach; },
                   +[](const WorkspaceResult& r) { return r.handle.reach; }}) {
    const ReachEstimate ea = get(a), eb = get(b);
    EXPECT_TRUE(convergenceCheck(ea.volume, eb.volume).consistent)
        << ea.volume.value << " vs " << eb.volume.value;
    EXPECT_TRUE(convergenceCheck(ea.coverage, eb.coverage).consistent)
        << ea.coverage.value << " vs " << eb.coverage.value;
    EXPECT_TRUE(eb.volume_check.consistent);
    EXPECT_TRUE(eb.coverage_check.consistent);
    EXPECT_GT(eb.volume.value, 0.0);
    EXPECT_LT(eb.volume.std_error, 0.02 * eb.volume.value);
  }
  EXPECT_GT(b.platform.voxels, a.platform.voxels);  // the old estimate's growth
  EXPECT_EQ(a.platform.coverage.apex_z, b.platform.coverage.apex_z);
  EXPECT_EQ(a.handle.coverage.apex_z, b.handle.coverage.apex_z);

  const detail::ReachClassifier reach(m, s.cond_max, s.wrist_step);
  const double h = 0.004;
  const VoxelSet grid(platformBounds(m), h);
  const auto d = grid.dims();
  std::uint64_t inside = 0;
  for (std::int64_t i = 0; i < d[0] * d[1] * d[2]; ++i)
    inside += reach.platform(grid.centre(i)) ? 1 : 0;
  const double midpoint = double(inside) * h * h * h;
  const Estimate& v = b.platform.reach.volume;
  EXPECT_NEAR(midpoint, v.value, 3.0 * v.std_error + 0.01 * v.value);
}

}  // namespace
}  // namespace hapticon::core
