// SPDX-License-Identifier: MIT
// Workspace, accuracy and spring analyses: determinism, cancellation, progress, validity of the
// samples, and numbers checked against independent computations (closed forms, the lead's
// kinematics and dynamics, the Jacobian linearisation).

#include <gtest/gtest.h>
#include <time.h>

#include <atomic>
#include <cmath>
#include <random>
#include <stdexcept>

#include "alloc_guard.hpp"
#include "hapticon/core/analysis/analysis.hpp"
#include "hapticon/core/model/dynamics.hpp"
#include "hapticon/core/model/kinematics.hpp"
#include "matrix_compare.hpp"

namespace hapticon::core {
namespace {

using test::matricesNear;

Vec6 randomJoints(const DeviceModel& m, std::mt19937_64& g) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Vec6 q;
  for (int i = 0; i < 6; ++i)
    q[i] = m.limits.lower[i] + (m.limits.upper[i] - m.limits.lower[i]) * u(g);
  return q;
}

WorkspaceSettings smallWorkspace() {
  WorkspaceSettings s;
  s.samples = 40'000;
  s.seed = 7;
  s.threads = 2;
  s.voxel = 0.01;
  s.orientation_cell = 0.04;
  s.keep = 5'000;
  s.reach_points = 20'000;
  return s;
}

TEST(AnalysisSeeds, SplitMixSeedsDifferPerBlockAndSeed) {
  EXPECT_NE(splitMix64(1, 0), splitMix64(1, 1));
  EXPECT_NE(splitMix64(1, 0), splitMix64(2, 0));
  EXPECT_EQ(splitMix64(5, 3), splitMix64(5, 3));
}

TEST(AnalysisFastKinematics, AgreesWithDeltaStateAndHandleForward) {
  const DeviceModel m;
  const detail::FastKinematics fk(m);
  std::mt19937_64 g(3);
  for (int n = 0; n < 500; ++n) {
    const Vec6 q = randomJoints(m, g);
    DeltaState s;
    ASSERT_EQ(deltaState(m, q.head<3>(), s), KinStatus::Ok);
    Vec3 p;
    double cond = 0.0;
    ASSERT_EQ(fk.delta(q.head<3>(), p, cond), KinStatus::Ok);
    EXPECT_TRUE(matricesNear(p, s.p, 1e-12));
    EXPECT_NEAR(cond, s.cond, 1e-8 * s.cond);
    HandlePose pose;
    ASSERT_EQ(handleForward(m, q, pose), KinStatus::Ok);
    EXPECT_TRUE(matricesNear(Vec3(p + fk.handleOffset(q.tail<3>())), pose.position, 1e-12));
  }
  // A configuration that cannot close.
  DeviceModel shortArms;
  shortArms.delta.forearm = 0.01;
  Vec3 p;
  double cond = 0.0;
  EXPECT_EQ(detail::FastKinematics(shortArms).delta(Vec3::Zero(), p, cond),
            KinStatus::NoIntersection);
}

TEST(AnalysisVoxels, AlignedBoxCountsExactly) {
  Box3 b;
  b.min = Vec3(-0.2, -0.2, -0.2);
  b.max = Vec3(0.2, 0.2, 0.2);
  VoxelSet v(b, 0.01);
  // Points filling [0, 0.1)^3 on a 2.5 mm lattice: exactly 10 x 10 x 10 voxels.
  for (int i = 0; i < 40; ++i)
    for (int j = 0; j < 40; ++j)
      for (int k = 0; k < 40; ++k)
        v.insert(Vec3(i + 0.5, j + 0.5, k + 0.5) * 0.0025);
  EXPECT_EQ(v.count(), 1000U);
  EXPECT_NEAR(v.volume(), 1e-3, 1e-12);
  EXPECT_TRUE(v.contains(Vec3(0.05, 0.05, 0.05)));
  EXPECT_FALSE(v.contains(Vec3(0.15, 0.05, 0.05)));
  v.insert(Vec3(1.0, 0.0, 0.0));
  EXPECT_EQ(v.outside(), 1U);
  EXPECT_THROW(VoxelSet(b, 0.0), std::invalid_argument);
  EXPECT_THROW(VoxelSet(b, 1e-6), std::invalid_argument);  // too many cells
}

TEST(AnalysisVoxels, SphereVolumeBetweenInscribedAndCircumscribedVoxelCounts) {
  const double r = 0.1, h = 0.005;
  Box3 b;
  b.min = Vec3::Constant(-0.12);
  b.max = Vec3::Constant(0.12);
  VoxelSet v(b, h);
  std::mt19937_64 g(11);
  std::uniform_real_distribution<double> u(-r, r);
  int inserted = 0;
  while (inserted < 1'000'000) {
    const Vec3 p(u(g), u(g), u(g));
    if (p.norm() > r) continue;
    v.insert(p);
    ++inserted;
  }
  // Independent counts over the same grid: voxels entirely inside the ball (every corner
  // inside) and voxels meeting it (closest point within r).
  std::uint64_t inside = 0, meeting = 0;
  const auto d = v.dims();
  for (std::int64_t i = 0; i < d[0] * d[1] * d[2]; ++i) {
    const Vec3 c = v.centre(i);
    const Vec3 lo = c.array() - 0.5 * h, hi = c.array() + 0.5 * h;
    const Vec3 far = lo.cwiseAbs().cwiseMax(hi.cwiseAbs());
    const Vec3 near = Vec3::Zero().cwiseMax(lo).cwiseMin(hi);
    if (far.norm() <= r) ++inside;
    if (near.norm() <= r) ++meeting;
  }
  EXPECT_GE(v.count(), inside);
  EXPECT_LE(v.count(), meeting);
  // Closed forms: dense sampling hits every voxel inside the ball, and no voxel lies farther out
  // than a voxel diagonal.
  const double ball = 4.0 / 3.0 * kPi * r * r * r;
  const double rd = r + std::sqrt(3.0) * h;
  EXPECT_GT(v.volume(), ball);
  EXPECT_LT(v.volume(), 4.0 / 3.0 * kPi * rd * rd * rd);
}

TEST(AnalysisRegion, LatticeVolumeMatchesClosedForms) {
  for (RegionShape shape : {RegionShape::Sector, RegionShape::Cap}) {
    RequiredWorkspace reg;
    reg.shape = shape;
    Box3 b;
    b.min = Vec3(-0.3, -0.3, -0.05);
    b.max = Vec3(0.3, 0.3, 0.35);
    VoxelSet full(b, 0.005);
    // Fill every voxel of the box: coverage is then the lattice count, whose volume must match
    // the closed form (2/3 pi R^2 h for the sector, pi h^2 (3R - h) / 3 for the cap).
    const auto d = full.dims();
    for (std::int64_t i = 0; i < d[0] * d[1] * d[2]; ++i)
      full.insert(full.centre(i));
    const Coverage c = coverageAt(full, reg, 0.0);
    EXPECT_EQ(c.fraction, 1.0);
    const double lattice_volume = double(c.region_points) * std::pow(0.005, 3);
    EXPECT_NEAR(lattice_volume, reg.volume(), 0.01 * reg.volume());
  }
  RequiredWorkspace sector;
  EXPECT_NEAR(sector.volume(), 2.0 / 3.0 * kPi * 0.28 * 0.28 * 0.13, 1e-15);
  // A point on the axis inside, one outside the cone.
  EXPECT_TRUE(sector.contains(Vec3::Zero(), Vec3(0.0, 0.0, 0.2)));
  EXPECT_FALSE(sector.contains(Vec3::Zero(), Vec3(0.2, 0.0, 0.05)));
}

TEST(AnalysisRegion, BestCoverageFindsThePlacementOfARegionItContains) {
  RequiredWorkspace reg;
  reg.shape = RegionShape::Cap;
  reg.radius = 0.1;
  reg.height = 0.08;
  Box3 b;
  b.min = Vec3(-0.2, -0.2, -0.2);
  b.max = Vec3(0.2, 0.2, 0.4);
  VoxelSet v(b, 0.005);
  const Vec3 apex = reg.apex(0.1);
  const auto d = v.dims();
  for (std::int64_t i = 0; i < d[0] * d[1] * d[2]; ++i) {
    if (reg.contains(apex, v.centre(i))) v.insert(v.centre(i));
  }
  const Coverage best = bestCoverage(v, reg);
  EXPECT_EQ(best.fraction, 1.0);
  EXPECT_NEAR(best.apex_z, 0.1, 1e-9);
  EXPECT_NEAR(best.reachable_outside, 0.0, 1e-15);
  const Coverage shifted = coverageAt(v, reg, 0.14);
  EXPECT_LT(shifted.fraction, 0.9);
}

TEST(AnalysisWorkspace, DeterministicForASeedWhateverTheThreadCount) {
  const DeviceModel m;
  WorkspaceSettings s = smallWorkspace();
  const WorkspaceResult a = runWorkspace(m, s);
  const WorkspaceResult b = runWorkspace(m, s);
  s.threads = 3;
  const WorkspaceResult c = runWorkspace(m, s);
  for (const WorkspaceResult* r : {&b, &c}) {
    EXPECT_EQ(r->valid, a.valid);
    EXPECT_EQ(r->platform.voxels, a.platform.voxels);
    EXPECT_EQ(r->handle.voxels, a.handle.voxels);
    EXPECT_EQ(r->platform.bbox.min, a.platform.bbox.min);
    EXPECT_EQ(r->handle.bbox.max, a.handle.bbox.max);
    EXPECT_EQ(r->platform.coverage.covered_points, a.platform.coverage.covered_points);
    EXPECT_EQ(r->platform.reach.hits, a.platform.reach.hits);
    EXPECT_EQ(r->handle.reach.hits, a.handle.reach.hits);
    EXPECT_EQ(r->handle.reach.coverage.value, a.handle.reach.coverage.value);
    EXPECT_EQ(r->cond_histogram.counts, a.cond_histogram.counts);
    ASSERT_EQ(r->kept.size(), a.kept.size());
    for (std::size_t i = 0; i < a.kept.size(); ++i)
      ASSERT_EQ(r->kept[i].q, a.kept[i].q);
    ASSERT_EQ(r->orientation.size(), a.orientation.size());
    for (std::size_t i = 0; i < a.orientation.size(); ++i) {
      ASSERT_EQ(r->orientation[i].min_angle, a.orientation[i].min_angle);
    }
  }
  s.seed = 8;
  const WorkspaceResult other = runWorkspace(m, s);
  EXPECT_NE(other.kept.front().q, a.kept.front().q);
}

// loop_cpu_seconds sums the worker threads' own CPU clocks: it cannot exceed the CPU time of the
// whole process over the call, nor the loop's wall time times the thread count.
TEST(AnalysisWorkspace, LoopCpuTimeIsBoundedByProcessCpuAndWallTime) {
  const DeviceModel m;
  WorkspaceSettings s = smallWorkspace();
  s.threads = 2;
  timespec t0{}, t1{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t0);
  const WorkspaceResult r = runWorkspace(m, s);
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t1);
  const double process_cpu = double(t1.tv_sec - t0.tv_sec) + 1e-9 * double(t1.tv_nsec - t0.tv_nsec);
  EXPECT_GT(r.loop_cpu_seconds, 0.0);
  EXPECT_LE(r.loop_cpu_seconds, process_cpu + 1e-6);
  EXPECT_LE(r.loop_cpu_seconds, 2.0 * r.loop_seconds + 1e-3);
  AccuracySettings a;
  a.samples = 20'000;
  a.threads = 2;
  const AccuracyResult ar = runAccuracy(m, a);
  EXPECT_GT(ar.loop_cpu_seconds, 0.0);
  EXPECT_LE(ar.loop_cpu_seconds, 2.0 * ar.loop_seconds + 1e-3);
}

TEST(AnalysisWorkspace, ValidSamplesCloseRespectLimitsAndStayAwayFromSingularities) {
  const DeviceModel m;
  WorkspaceSettings s = smallWorkspace();
  s.cond_max = 3.0;  // tight enough to reject part of the box
  const WorkspaceResult r = runWorkspace(m, s);
  EXPECT_EQ(r.samples, s.samples);
  EXPECT_EQ(r.valid + r.rejected_closure + r.rejected_limits + r.rejected_singular, r.samples);
  EXPECT_GT(r.rejected_singular, 0U);
  EXPECT_GT(r.valid, 0U);
  ASSERT_FALSE(r.kept.empty());
  for (const WorkspaceSample& w : r.kept) {
    for (int i = 0; i < 6; ++i) {
      ASSERT_GE(w.q[i], m.limits.lower[i]);
      ASSERT_LE(w.q[i], m.limits.upper[i]);
    }
    HandlePose pose;
    ASSERT_EQ(handleForward(m, w.q, pose), KinStatus::Ok);
    ASSERT_TRUE(matricesNear(pose.platform, w.platform, 1e-12));
    ASSERT_TRUE(matricesNear(pose.position, w.handle, 1e-12));
    Singularity sing;
    ASSERT_EQ(deltaSingularity(m, w.q.head<3>(), sing), KinStatus::Ok);
    ASSERT_LE(sing.cond_jd, s.cond_max * (1 + 1e-9));
    // Closure: every forearm has its length.
    for (int i = 0; i < 3; ++i) {
      const Vec3 u = m.armDirection(i);
      const Vec3 e = m.delta.base_radius * u +
                     m.delta.upper_arm * (std::cos(w.q[i]) * u + std::sin(w.q[i]) * Vec3::UnitZ());
      ASSERT_NEAR((w.platform + m.delta.platform_radius * u - e).norm(), m.delta.forearm, 1e-12);
    }
    ASSERT_TRUE((w.platform.array() >= r.platform.bbox.min.array()).all());
    ASSERT_TRUE((w.handle.array() <= r.handle.bbox.max.array()).all());
  }
  std::uint64_t in_cells = 0;
  for (const OrientationCell& c : r.orientation) {
    in_cells += c.count;
    ASSERT_TRUE((c.min_angle.array() <= c.max_angle.array()).all());
  }
  EXPECT_EQ(in_cells, r.valid);
}

TEST(AnalysisWorkspace, GridModeAgreesWithJointSampling) {
  const DeviceModel m;
  WorkspaceSettings s = smallWorkspace();
  s.samples = 200'000;
  const WorkspaceResult joint = runWorkspace(m, s);
  s.mode = WorkspaceMode::Grid;
  const WorkspaceResult grid = runWorkspace(m, s);
  EXPECT_GT(grid.valid, 1000U);
  EXPECT_GT(grid.rejected_limits, 0U);
  // Grid mode keeps the elbow-out branch only: its centres are a subset of the classified ones.
  const double grid_volume = double(grid.valid) * std::pow(s.voxel, 3);
  EXPECT_LE(grid_volume,
            joint.platform.reach.volume.value + 4.0 * joint.platform.reach.volume.std_error);
  EXPECT_GT(grid_volume, 0.8 * joint.platform.reach.volume.value);
  for (const WorkspaceSample& w : grid.kept) {
    for (int i = 0; i < 6; ++i) {
      ASSERT_GE(w.q[i], m.limits.lower[i]);
      ASSERT_LE(w.q[i], m.limits.upper[i]);
    }
    Vec3 p;
    ASSERT_EQ(deltaForward(m, w.q.head<3>(), p), KinStatus::Ok);
    ASSERT_TRUE(matricesNear(p, w.platform, 1e-9));
  }
}

TEST(AnalysisWorkspace, ProgressReachesTotalAndCancelStopsEarly) {
  const DeviceModel m;
  WorkspaceSettings s = smallWorkspace();
  AnalysisControl ctl;
  std::atomic<std::uint64_t> last{0};
  std::atomic<int> calls{0};
  ctl.on_progress = [&](std::uint64_t done, std::uint64_t total) {
    EXPECT_GE(total, s.samples);
    last = done;
    ++calls;
  };
  const WorkspaceResult r = runWorkspace(m, s, &ctl);
  // The joint samples, the platform's voxel centres and the two hit-or-miss passes.
  const auto d = VoxelSet(platformBounds(m), s.voxel).dims();
  const std::uint64_t centres = std::uint64_t(d[0] * d[1] * d[2]);
  const std::uint64_t work = s.samples + centres + 2 * s.reach_points;
  EXPECT_EQ(ctl.done.load(), work);
  EXPECT_EQ(ctl.total.load(), work);
  EXPECT_EQ(last.load(), work);
  auto blocks = [](std::uint64_t n) { return (n + kAnalysisBlock - 1) / kAnalysisBlock; };
  EXPECT_EQ(std::uint64_t(calls.load()),
            blocks(s.samples) + blocks(centres) + 2 * blocks(s.reach_points));
  EXPECT_FALSE(r.cancelled);

  AnalysisControl stop;
  stop.on_progress = [&](std::uint64_t, std::uint64_t) { stop.cancel = true; };
  s.samples = 4'000'000;
  const WorkspaceResult c = runWorkspace(m, s, &stop);
  EXPECT_TRUE(c.cancelled);
  EXPECT_LT(c.samples, s.samples / 10);
  EXPECT_EQ(c.samples, stop.done.load());
}

TEST(AnalysisWorkspace, RejectsBadSettings) {
  const DeviceModel m;
  WorkspaceSettings s = smallWorkspace();
  s.samples = 0;
  EXPECT_THROW(runWorkspace(m, s), std::invalid_argument);
  s = smallWorkspace();
  s.voxel = -1.0;
  EXPECT_THROW(runWorkspace(m, s), std::invalid_argument);
  s = smallWorkspace();
  s.cond_max = 0.5;
  EXPECT_THROW(runWorkspace(m, s), std::invalid_argument);
  s = smallWorkspace();
  s.required.height = 0.5;  // a sector's cap cannot be higher than its radius
  EXPECT_THROW(runWorkspace(m, s), std::invalid_argument);
}

AccuracySettings smallAccuracy() {
  AccuracySettings s;
  s.samples = 20'000;
  s.seed = 5;
  s.threads = 2;
  s.keep = 2'000;
  return s;
}

// The inner loops allocate nothing: with one thread (worker 0 is the calling thread) the number
// of allocations of a run does not depend on how many samples it draws.
TEST(AnalysisAllocations, LoopsDoNotAllocatePerSample) {
  const DeviceModel m;
  auto workspaceAllocations = [&](std::uint64_t samples) {
    WorkspaceSettings s = smallWorkspace();
    s.threads = 1;
    s.keep = 0;
    s.samples = samples;
    test::AllocationGuard guard;
    const WorkspaceResult r = runWorkspace(m, s);
    const long n = guard.count();
    EXPECT_EQ(r.samples, samples);
    return n;
  };
  EXPECT_EQ(workspaceAllocations(kAnalysisBlock), workspaceAllocations(12 * kAnalysisBlock));
  auto accuracyAllocations = [&](std::uint64_t samples) {
    AccuracySettings s = smallAccuracy();
    s.threads = 1;
    s.keep = 0;
    s.samples = samples;
    test::AllocationGuard guard;
    const AccuracyResult r = runAccuracy(m, s);
    const long n = guard.count();
    EXPECT_EQ(r.samples, samples);
    return n;
  };
  EXPECT_EQ(accuracyAllocations(kAnalysisBlock), accuracyAllocations(6 * kAnalysisBlock));
}

TEST(AnalysisAccuracy, DeterministicForASeedWhateverTheThreadCount) {
  const DeviceModel m;
  AccuracySettings s = smallAccuracy();
  const AccuracyResult a = runAccuracy(m, s);
  s.threads = 1;
  const AccuracyResult b = runAccuracy(m, s);
  s.threads = 4;
  const AccuracyResult c = runAccuracy(m, s);
  for (const AccuracyResult* r : {&b, &c}) {
    EXPECT_EQ(r->valid, a.valid);
    EXPECT_EQ(r->platform.mean_abs, a.platform.mean_abs);
    EXPECT_EQ(r->platform.std_abs, a.platform.std_abs);
    EXPECT_EQ(r->handle.norm_max, a.handle.norm_max);
    EXPECT_EQ(r->orientation.mean, a.orientation.mean);
    EXPECT_EQ(r->platform_norm_hist.counts, a.platform_norm_hist.counts);
    EXPECT_EQ(r->platform_maps[0].mean_norm, a.platform_maps[0].mean_norm);
    ASSERT_EQ(r->kept.size(), a.kept.size());
  }
  std::uint64_t in_hist = a.platform_norm_hist.overflow;
  for (std::uint64_t n : a.platform_norm_hist.counts)
    in_hist += n;
  EXPECT_EQ(in_hist, a.valid);
  std::uint64_t in_map = 0;
  for (std::uint64_t n : a.platform_maps[1].count)
    in_map += n;
  EXPECT_EQ(in_map, a.valid);
}

// First order, the worst corner of a linear map J dq with |dq_j| <= e has |(J dq)_a| =
// e sum_j |J_aj|; the full-FK Monte Carlo must agree for a small e.
TEST(AnalysisAccuracy, CornersMatchTheJacobianLinearisation) {
  const DeviceModel m;
  AccuracySettings s = smallAccuracy();
  s.mode = ErrorMode::Corners;
  s.samples = 300;
  s.keep = 300;
  s.encoder_error = 1e-6;
  const AccuracyResult r = runAccuracy(m, s);
  ASSERT_GT(r.kept.size(), 200U);
  for (const AccuracySample& k : r.kept) {
    Mat6 J;
    ASSERT_EQ(handleJacobian(m, k.q, J), KinStatus::Ok);
    const double e = s.encoder_error;
    for (int a = 0; a < 3; ++a) {
      const double plat = e * J.block<1, 3>(a, 0).cwiseAbs().sum();
      const double hand = e * J.row(a).cwiseAbs().sum();
      ASSERT_NEAR(std::abs(k.platform_error[a]), plat, 1e-4 * plat + 1e-15);
      ASSERT_NEAR(std::abs(k.handle_error[a]), hand, 1e-4 * hand + 1e-15);
    }
    double worst_angle = 0.0;
    for (int c = 0; c < 64; ++c) {
      Vec6 dq;
      for (int j = 0; j < 6; ++j)
        dq[j] = (c >> j) & 1 ? e : -e;
      worst_angle = std::max(worst_angle, (J.bottomRows<3>() * dq).norm());
    }
    ASSERT_NEAR(k.orientation_error, worst_angle, 1e-4 * worst_angle);
  }
}

TEST(AnalysisAccuracy, UniformErrorsScaleLinearlyAndRespectTheBound) {
  const DeviceModel m;
  AccuracySettings s = smallAccuracy();
  s.encoder_error = 2e-6;
  const AccuracyResult a = runAccuracy(m, s);
  s.encoder_error = 4e-6;
  const AccuracyResult b = runAccuracy(m, s);
  // Same seed: the same poses and the same dq up to the factor 2.
  for (int i = 0; i < 3; ++i)
    EXPECT_NEAR(b.platform.mean_abs[i], 2.0 * a.platform.mean_abs[i],
                1e-4 * b.platform.mean_abs[i]);
  EXPECT_NEAR(b.handle.norm_std, 2.0 * a.handle.norm_std, 1e-4 * b.handle.norm_std);
  // Every error within the linear worst case e sum_j |J_aj| (small e: first order is exact).
  for (const AccuracySample& k : a.kept) {
    Mat6 J;
    ASSERT_EQ(handleJacobian(m, k.q, J), KinStatus::Ok);
    for (int ax = 0; ax < 3; ++ax) {
      ASSERT_LE(std::abs(k.handle_error[ax]), 2e-6 * J.row(ax).cwiseAbs().sum() * (1 + 1e-4));
    }
    ASSERT_LE(k.orientation_error, 2e-6 * 3.0 * (1 + 1e-6));
  }
  EXPECT_LT(a.platform.mean_abs[0], a.platform.max_abs[0]);
}

TEST(AnalysisAccuracy, RejectsBadSettings) {
  const DeviceModel m;
  AccuracySettings s = smallAccuracy();
  s.encoder_error = 0.0;
  EXPECT_THROW(runAccuracy(m, s), std::invalid_argument);
  s = smallAccuracy();
  s.histogram_bins = 0;
  EXPECT_THROW(runAccuracy(m, s), std::invalid_argument);
}

SpringSettings smallSprings() {
  SpringSettings s;
  s.samples = 8'000;
  s.seed = 9;
  s.threads = 2;
  s.set_position = Vec3(0.3, 0.3, 0.3);
  s.keep = 1'000;
  return s;
}

TEST(AnalysisSprings, FittedSpringsBalanceGravityAtTheSetPosition) {
  const DeviceModel m;
  const SpringSettings s = smallSprings();
  const SpringResult r = runSprings(m, s);
  DeviceModel sprung = m;
  sprung.springs = r.springs();
  Vec6 qset;
  qset << s.set_position, s.set_wrist;
  Vec6 g;
  ASSERT_EQ(computeGravity(m, qset, g), KinStatus::Ok);
  const Vec6 tau = springTorques(sprung, qset);
  EXPECT_TRUE(matricesNear(tau.head<3>(), g.head<3>(), 1e-12));
  // The residual of every kept sample is G - tau_s, both from the dynamics module.
  for (const SpringSample& k : r.kept) {
    Vec6 gk;
    ASSERT_EQ(computeGravity(m, k.q, gk), KinStatus::Ok);
    ASSERT_TRUE(matricesNear(k.residual, Vec3((gk - springTorques(sprung, k.q)).head<3>()), 1e-12));
  }
  EXPECT_LT(r.rms_all_with, r.rms_all_without);
  for (int i = 0; i < 3; ++i)
    EXPECT_GT(r.stiffness[i], 0.0);
  EXPECT_NEAR(r.rms_with.squaredNorm() * double(r.valid), r.cost(r.stiffness),
              1e-9 * r.cost(r.stiffness));
}

TEST(AnalysisSprings, TheFitIsTheConstrainedMinimumOfTheCost) {
  const DeviceModel m;
  const SpringResult r = runSprings(m, smallSprings());
  const double c0 = r.cost(r.stiffness);
  bool some_free = false;
  for (int i = 0; i < 3; ++i) {
    const double dk = 1e-3 * std::max(1e-3, r.stiffness[i]);
    Vec3 up = r.stiffness, down = r.stiffness;
    up[i] += dk;
    down[i] -= dk;
    EXPECT_GT(r.cost(up), c0);
    if (!r.at_bound[std::size_t(i)]) {
      EXPECT_GT(r.cost(down), c0);
      EXPECT_NEAR(r.stiffness[i], r.unconstrained[i], 1e-15);
      some_free = true;
    } else {
      // The bound is the wind-up limit (or the rest angle at +-pi); the unconstrained optimum
      // lies below it.
      EXPECT_LT(r.unconstrained[i], r.stiffness[i]);
      const double g = r.gravity_at_set[i], t = r.settings.set_position[i];
      const double room = g >= 0.0 ? kPi - t : t + kPi;
      EXPECT_NEAR(std::abs(r.rest_angle[i] - t), std::min(r.settings.max_windup, room), 1e-8);
      EXPECT_LT(std::abs(r.rest_angle[i]), kPi);
    }
  }
  EXPECT_TRUE(some_free);
  // Direct check of the cost against a brute-force sum over fresh samples is the residual
  // identity of the previous test; here check determinism across thread counts.
  SpringSettings s1 = smallSprings();
  s1.threads = 1;
  const SpringResult r1 = runSprings(m, s1);
  EXPECT_EQ(r1.stiffness, r.stiffness);
  EXPECT_EQ(r1.max_with, r.max_with);
}

TEST(AnalysisSprings, RejectsASetPositionOutsideTheLimits) {
  const DeviceModel m;
  SpringSettings s = smallSprings();
  s.set_position[1] = 3.0;
  EXPECT_THROW(runSprings(m, s), std::invalid_argument);
}

}  // namespace
}  // namespace hapticon::core
