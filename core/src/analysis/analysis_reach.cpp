// SPDX-License-Identifier: MIT
// Reachable volume and coverage that do not depend on the sample count: exact membership of the
// platform and handle sets (inverse kinematics on every branch, the wrist searched on a grid),
// hit-or-miss estimates with their standard errors, and the placement of the required workspace
// on the voxel centres classified the same way.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "analysis/analysis_detail.hpp"
#include "hapticon/core/analysis/analysis.hpp"

namespace hapticon::core {

ConvergenceCheck convergenceCheck(const Estimate& half, const Estimate& full) {
  ConvergenceCheck c;
  c.half = half;
  c.full = full;
  const double d = std::abs(full.value - half.value);
  // Nested halves: var(half - full) = var(half) - var(full); fall back on var(half) when the
  // estimated errors do not order that way (a fraction of 0 or 1 in one of them).
  double v = half.std_error * half.std_error - full.std_error * full.std_error;
  if (!(v > 0.0)) v = half.std_error * half.std_error;
  if (v > 0.0) {
    c.z = d / std::sqrt(v);
  } else {
    c.z = d == 0.0 ? 0.0 : std::numeric_limits<double>::infinity();
  }
  c.consistent = c.z <= 3.0;
  return c;
}

Estimate hitOrMissVolume(std::uint64_t hits, std::uint64_t points, double box_volume) {
  Estimate e;
  if (points == 0) return e;
  const double f = double(hits) / double(points);
  e.value = box_volume * f;
  e.std_error = box_volume * std::sqrt(f * (1.0 - f) / double(points));
  return e;
}

namespace detail {

namespace {

bool inBox(const Box3& b, const Vec3& p) {
  return (p.array() >= b.min.array()).all() && (p.array() <= b.max.array()).all();
}

double wrapAngle(double t) {
  if (t <= -kPi) t += 2.0 * kPi;
  if (t > kPi) t -= 2.0 * kPi;
  return t;
}

// Does the handle point move with wrist joint k (checked on a 3 x 3 x 3 grid of the other two)?
bool dependsOn(const FastKinematics& fk, const Vec3& lo, const Vec3& hi, int k) {
  const Vec3 mid = 0.5 * (lo + hi);
  for (int a = 0; a < 27; ++a) {
    Vec3 w;
    int code = a;
    for (int j = 0; j < 3; ++j, code /= 3)
      w[j] = code % 3 == 0 ? lo[j] : (code % 3 == 1 ? mid[j] : hi[j]);
    Vec3 v = w;
    v[k] = lo[k];
    const Vec3 o_lo = fk.handleOffset(v);
    for (double t : {mid[k], hi[k]}) {
      v[k] = t;
      if ((fk.handleOffset(v) - o_lo).norm() > 1e-12) return true;
    }
  }
  return false;
}

}  // namespace

ReachClassifier::ReachClassifier(const DeviceModel& m, double cond_max, double wrist_step)
    : fk_(m),
      lo_(m.limits.lower.head<3>()),
      hi_(m.limits.upper.head<3>()),
      cond_max_(cond_max),
      platform_box_(platformBounds(m)) {
  requirePositive(wrist_step, "wrist_step", "rad");
  const Vec3 wlo = m.limits.lower.segment<3>(3), whi = m.limits.upper.segment<3>(3);
  bool dep[3];
  for (int k = 0; k < 3; ++k)
    dep[k] = whi[k] > wlo[k] && dependsOn(fk_, wlo, whi, k);
  // Poses per joint; the step grows until the grid fits kMaxWristPoses.
  std::size_t n[3];
  double step = wrist_step;
  for (;;) {
    std::size_t total = 1;
    for (int k = 0; k < 3; ++k) {
      n[k] = dep[k] ? std::size_t(std::ceil((whi[k] - wlo[k]) / step)) + 1 : 1;
      total *= n[k];
    }
    if (total <= kMaxWristPoses) break;
    step *= 1.25;
  }
  step_ = 0.0;
  for (int k = 0; k < 3; ++k) {
    if (n[k] > 1) step_ = std::max(step_, (whi[k] - wlo[k]) / double(n[k] - 1));
  }
  auto angle = [&](int k, std::size_t j) {
    return n[k] > 1 ? wlo[k] + (whi[k] - wlo[k]) * double(j) / double(n[k] - 1)
                    : 0.5 * (wlo[k] + whi[k]);
  };
  offsets_.reserve(n[0] * n[1] * n[2]);
  for (std::size_t a = 0; a < n[0]; ++a) {
    for (std::size_t b = 0; b < n[1]; ++b) {
      for (std::size_t c = 0; c < n[2]; ++c)
        offsets_.push_back(fk_.handleOffset(Vec3(angle(0, a), angle(1, b), angle(2, c))));
    }
  }
}

bool ReachClassifier::platform(const Vec3& p) const {
  if (!inBox(platform_box_, p)) return false;
  // Both inverse-kinematics solutions of every arm: a cos t + b sin t = c (kinematics.cpp).
  double cand[3][2];
  int count[3];
  for (int i = 0; i < 3; ++i) {
    const Vec3& u = fk_.u[i];
    const Vec3 d = p + (fk_.r - fk_.R) * u;
    const double a = 2.0 * fk_.l * d.dot(u);
    const double b = 2.0 * fk_.l * d.z();
    const double c = d.squaredNorm() + fk_.l * fk_.l - fk_.L * fk_.L;
    const double h = std::hypot(a, b);
    if (!(h > 0.0) || std::abs(c) > h) return false;
    const double base = std::atan2(b, a), spread = std::acos(c / h);
    count[i] = 0;
    for (double t : {base - spread, base + spread}) {
      t = wrapAngle(t);
      if (t >= lo_[i] && t <= hi_[i]) cand[i][count[i]++] = t;
    }
    if (count[i] == 0) return false;
  }
  for (int a = 0; a < count[0]; ++a) {
    for (int b = 0; b < count[1]; ++b) {
      for (int c = 0; c < count[2]; ++c) {
        Vec3 q;
        double cond = 0.0;
        const KinStatus st = fk_.delta(Vec3(cand[0][a], cand[1][b], cand[2][c]), q, cond);
        // The forward solution (the closing mode the sampling uses) must give p back.
        if (st == KinStatus::Ok && (q - p).norm() <= 1e-9 && cond <= cond_max_) return true;
      }
    }
  }
  return false;
}

bool ReachClassifier::handle(const Vec3& h) const {
  for (const Vec3& o : offsets_) {
    if (platform(h - o)) return true;
  }
  return false;
}

namespace {

// Random streams of the two passes (distinct from the joint samples' seed).
constexpr std::uint64_t kPlatformStream = 0x706c6174ULL;  // "plat"
constexpr std::uint64_t kHandleStream = 0x68616e64ULL;    // "hand"

struct alignas(64) HitCounts {
  std::uint64_t hits = 0, in_region = 0, half_hits = 0, half_in_region = 0;
};

}  // namespace

ReachEstimate hitOrMiss(const Box3& box, const WorkspaceSettings& s, double apex_z,
                        std::uint64_t stream, const std::function<bool(const Vec3&)>& classify,
                        AnalysisControl* control, std::uint64_t offset, std::uint64_t total) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::uint64_t n = s.reach_points, half = n / 2;
  const unsigned threads = resolveThreads(s.threads, blockCount(n));
  std::vector<HitCounts> counts(threads);
  const Vec3 extent = box.max - box.min;
  const Vec3 apex = s.required.apex(apex_z);
  const std::uint64_t seed = splitMix64(s.seed, stream);
  auto block = [&](unsigned worker, std::uint64_t b, std::uint64_t begin, std::uint64_t end) {
    HitCounts& c = counts[worker];
    BlockRandom rng(seed, b);
    for (std::uint64_t i = begin; i < end; ++i) {
      Vec3 x;
      for (int k = 0; k < 3; ++k)
        x[k] = box.min[k] + extent[k] * rng.uniform();
      if (!classify(x)) continue;
      const bool inside = s.required.contains(apex, x);
      ++c.hits;
      c.in_region += inside ? 1 : 0;
      if (i < half) {
        ++c.half_hits;
        c.half_in_region += inside ? 1 : 0;
      }
    }
  };
  ReachEstimate r;
  const std::uint64_t done = runBlocks(n, threads, control, offset, total, block);
  if (cancelled(control) && done < n) return r;  // a partial pass is no estimate
  HitCounts sum;
  for (const HitCounts& c : counts) {
    sum.hits += c.hits;
    sum.in_region += c.in_region;
    sum.half_hits += c.half_hits;
    sum.half_in_region += c.half_in_region;
  }
  r.points = n;
  r.hits = sum.hits;
  r.box_volume = extent.x() * extent.y() * extent.z();
  r.region_volume = s.required.volume();
  r.volume = hitOrMissVolume(sum.hits, n, r.box_volume);
  r.volume_check = convergenceCheck(hitOrMissVolume(sum.half_hits, half, r.box_volume), r.volume);
  auto fraction = [&](std::uint64_t k, std::uint64_t m) {
    const Estimate v = hitOrMissVolume(k, m, r.box_volume);
    return Estimate{v.value / r.region_volume, v.std_error / r.region_volume};
  };
  r.coverage = fraction(sum.in_region, n);
  r.coverage_check = convergenceCheck(fraction(sum.half_in_region, half), r.coverage);
  r.outside = hitOrMissVolume(sum.hits - sum.in_region, n, r.box_volume);
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

namespace {

// Voxel centres of the platform's bounds classified reachable (one bit set per worker, ORed).
VoxelSet classifiedCentres(const ReachClassifier& reach, const VoxelSet& grid, unsigned threads,
                           AnalysisControl* control, std::uint64_t offset, std::uint64_t total) {
  const auto d = grid.dims();
  const auto cells = std::uint64_t(d[0] * d[1] * d[2]);
  const unsigned t = resolveThreads(threads, blockCount(cells));
  std::vector<VoxelSet> sets(t, grid);
  auto block = [&](unsigned worker, std::uint64_t, std::uint64_t begin, std::uint64_t end) {
    for (std::uint64_t i = begin; i < end; ++i) {
      const Vec3 c = grid.centre(std::int64_t(i));
      if (reach.platform(c)) sets[worker].insert(c);
    }
  };
  runBlocks(cells, t, control, offset, total, block);
  for (std::size_t k = 1; k < sets.size(); ++k)
    sets[0].merge(sets[k]);
  return sets[0];
}

}  // namespace

std::uint64_t reachWork(const DeviceModel& m, const WorkspaceSettings& s) {
  const auto d = VoxelSet(platformBounds(m), s.voxel).dims();
  return std::uint64_t(d[0] * d[1] * d[2]) + 2 * s.reach_points;
}

ReachResults estimateReach(const DeviceModel& m, const WorkspaceSettings& s,
                           AnalysisControl* control, std::uint64_t offset, std::uint64_t total) {
  ReachResults out;
  const ReachClassifier reach(m, s.cond_max, s.wrist_step);
  out.wrist_step = reach.wristStep();
  out.wrist_poses = reach.wristOffsets().size();
  const VoxelSet empty_grid(platformBounds(m), s.voxel);
  const VoxelSet centres = classifiedCentres(reach, empty_grid, s.threads, control, offset, total);
  const auto d = centres.dims();
  offset += std::uint64_t(d[0] * d[1] * d[2]);
  if (cancelled(control)) return out;

  // The handle's placement set: the reachable centres swept by the wrist grid (placement only:
  // the estimates below classify every point exactly).
  Box3 offsets_box;
  for (const Vec3& o : reach.wristOffsets())
    offsets_box.extend(o);
  Box3 hbox;
  hbox.min = platformBounds(m).min + offsets_box.min;
  hbox.max = platformBounds(m).max + offsets_box.max;
  VoxelSet swept(hbox, s.voxel);
  centres.forEach([&](std::int64_t i) {
    const Vec3 c = centres.centre(i);
    for (const Vec3& o : reach.wristOffsets())
      swept.insert(c + o);
  });
  out.platform_placement = bestCoverage(centres, s.required);
  out.handle_placement = bestCoverage(swept, s.required);

  out.platform = hitOrMiss(
      platformBounds(m), s, out.platform_placement.apex_z, kPlatformStream,
      [&](const Vec3& p) { return reach.platform(p); }, control, offset, total);
  offset += s.reach_points;
  if (cancelled(control)) return out;
  out.handle = hitOrMiss(
      hbox, s, out.handle_placement.apex_z, kHandleStream,
      [&](const Vec3& h) { return reach.handle(h); }, control, offset, total);
  return out;
}

}  // namespace detail

}  // namespace hapticon::core
