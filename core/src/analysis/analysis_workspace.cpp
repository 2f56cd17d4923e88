// SPDX-License-Identifier: MIT
// Workspace Monte Carlo (paper figure 3): reachable platform and handle positions for the views,
// reachable wrist angles per position; the volume and coverage come from analysis_reach.cpp.

#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "analysis/analysis_detail.hpp"
#include "hapticon/core/analysis/analysis.hpp"
#include "hapticon/core/model/kinematics.hpp"

namespace hapticon::core {

namespace {

constexpr std::size_t kCondBins = 50;
constexpr std::uint64_t kMaxOrientationCells = std::uint64_t(1) << 26;

struct OrientationAccumulator {
  float min[3] = {std::numeric_limits<float>::infinity(), std::numeric_limits<float>::infinity(),
                  std::numeric_limits<float>::infinity()};
  float max[3] = {-std::numeric_limits<float>::infinity(), -std::numeric_limits<float>::infinity(),
                  -std::numeric_limits<float>::infinity()};
  std::uint64_t count = 0;
};

// Everything one worker accumulates; merged exactly (OR, min, max, integer sums). Aligned to a
// cache line so that one worker's per-sample writes (counters, boxes) never invalidate the line
// holding its neighbour's voxel-set headers (false sharing cost 17 % per core at 2 threads).
struct alignas(64) WorkerState {
  VoxelSet platform;
  VoxelSet handle;
  std::vector<OrientationAccumulator> orientation;
  Box3 platform_box;
  Box3 handle_box;
  Histogram cond;
  std::uint64_t valid = 0, closure = 0, limits = 0, singular = 0;
};

void checkSettings(const WorkspaceSettings& s) {
  if (s.samples == 0) throw std::invalid_argument("samples: expected at least 1, got 0");
  if (!(s.cond_max > 1.0) || !std::isfinite(s.cond_max)) {
    throw std::invalid_argument(
        "cond_max: expected a finite number > 1 (a condition number), got " +
        std::to_string(s.cond_max));
  }
  detail::requirePositive(s.voxel, "voxel", "m");
  detail::requirePositive(s.orientation_cell, "orientation_cell", "m");
  detail::requirePositive(s.wrist_step, "wrist_step", "rad");
  if (s.reach_points < 2) {
    throw std::invalid_argument("reach_points: expected at least 2 (two halves), got " +
                                std::to_string(s.reach_points));
  }
}

}  // namespace

WorkspaceResult runWorkspace(const DeviceModel& m, const WorkspaceSettings& settings,
                             AnalysisControl* control) {
  checkSettings(settings);
  const auto t0 = std::chrono::steady_clock::now();
  WorkspaceResult res;
  res.settings = settings;
  WorkspaceSettings& s = res.settings;

  const Box3 pbounds = platformBounds(m);
  const Box3 hbounds = handleBounds(m);

  // Grid mode: platform points at the voxel centres of the platform's voxel grid.
  VoxelSet grid_cells;
  std::uint64_t total = s.samples;
  if (s.mode == WorkspaceMode::Grid) {
    grid_cells = VoxelSet(pbounds, s.voxel);
    const auto d = grid_cells.dims();
    total = std::uint64_t(d[0] * d[1] * d[2]);
    s.samples = total;
  }
  const std::uint64_t blocks = detail::blockCount(total);
  s.threads = detail::resolveThreads(s.threads, blocks);
  const std::uint64_t work = total + detail::reachWork(m, s);
  if (control) {
    control->total = work;
    control->done = 0;
  }

  const VoxelSet ogrid(hbounds, s.orientation_cell);  // indexing only
  const auto od = ogrid.dims();
  const auto ocells = std::uint64_t(od[0] * od[1] * od[2]);
  if (ocells > kMaxOrientationCells) {
    throw std::invalid_argument("orientation_cell: " + std::to_string(s.orientation_cell * 1e3) +
                                " mm gives " + std::to_string(ocells) +
                                " cells over the handle's bounds: use a coarser cell");
  }

  std::vector<WorkerState> workers(s.threads);
  for (WorkerState& w : workers) {
    w.platform = VoxelSet(pbounds, s.voxel);
    w.handle = VoxelSet(hbounds, s.voxel);
    w.orientation.assign(ocells, OrientationAccumulator{});
    w.cond.lo = 1.0;
    w.cond.hi = s.cond_max;
    w.cond.counts.assign(kCondBins, 0);
  }

  const std::uint64_t stride = detail::keepStride(total, s.keep);
  const std::uint64_t slots = stride ? (total + stride - 1) / stride : 0;
  std::vector<WorkspaceSample> slot(slots);
  std::vector<unsigned char> slot_ok(slots, 0);

  const detail::FastKinematics fk(m);
  const Vec6 lo = m.limits.lower.head<6>();
  const Vec6 hi = m.limits.upper.head<6>();

  auto block = [&](unsigned worker, std::uint64_t b, std::uint64_t begin, std::uint64_t end) {
    WorkerState& w = workers[worker];
    detail::BlockRandom rng(s.seed, b);
    for (std::uint64_t i = begin; i < end; ++i) {
      Vec6 q;
      Vec3 p;
      double cond = 0.0;
      KinStatus st;
      if (s.mode == WorkspaceMode::Joint) {
        q = detail::drawJoints(m, rng);
        st = fk.delta(q.head<3>(), p, cond);
      } else {
        const Vec3 target = grid_cells.centre(std::int64_t(i));
        for (int k = 3; k < 6; ++k)
          q[k] = rng.uniform(lo[k], hi[k]);
        Vec3 theta;
        if (deltaInverse(m, target, theta) != KinStatus::Ok) {
          ++w.closure;
          continue;
        }
        if ((theta.array() < lo.head<3>().array()).any() ||
            (theta.array() > hi.head<3>().array()).any()) {
          ++w.limits;
          continue;
        }
        q.head<3>() = theta;
        st = fk.delta(theta, p, cond);
        // The forward solution must be the grid point (same assembly mode).
        if (st == KinStatus::Ok && (p - target).norm() > 1e-9) st = KinStatus::NoIntersection;
      }
      if (st == KinStatus::NoIntersection) {
        ++w.closure;
        continue;
      }
      if (st != KinStatus::Ok || !(cond <= s.cond_max)) {
        ++w.singular;
        continue;
      }
      const Vec3 h = p + fk.handleOffset(q.tail<3>());
      ++w.valid;
      w.platform.insert(p);
      w.handle.insert(h);
      w.platform_box.extend(p);
      w.handle_box.extend(h);
      w.cond.add(cond);
      const std::int64_t oi = ogrid.index(h);
      if (oi >= 0) {
        OrientationAccumulator& o = w.orientation[std::size_t(oi)];
        ++o.count;
        for (int k = 0; k < 3; ++k) {
          const auto a = float(q[3 + k]);
          o.min[k] = std::min(o.min[k], a);
          o.max[k] = std::max(o.max[k], a);
        }
      }
      if (stride && i % stride == 0) {
        const std::size_t k = std::size_t(i / stride);
        slot[k] = WorkspaceSample{q, p, h, cond};
        slot_ok[k] = 1;
      }
    }
  };

  const auto t_loop = std::chrono::steady_clock::now();
  res.samples = detail::runBlocks(total, s.threads, control, 0, work, block, &res.loop_cpu_seconds);
  res.loop_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t_loop).count();
  res.cancelled = detail::cancelled(control) && res.samples < total;

  // Exact merge into worker 0.
  WorkerState& acc = workers[0];
  for (std::size_t k = 1; k < workers.size(); ++k) {
    WorkerState& w = workers[k];
    acc.platform.merge(w.platform);
    acc.handle.merge(w.handle);
    acc.platform_box.extend(w.platform_box);
    acc.handle_box.extend(w.handle_box);
    for (std::size_t c = 0; c < kCondBins; ++c)
      acc.cond.counts[c] += w.cond.counts[c];
    acc.cond.underflow += w.cond.underflow;
    acc.cond.overflow += w.cond.overflow;
    acc.valid += w.valid;
    acc.closure += w.closure;
    acc.limits += w.limits;
    acc.singular += w.singular;
    for (std::size_t c = 0; c < ocells; ++c) {
      OrientationAccumulator& a = acc.orientation[c];
      const OrientationAccumulator& o = w.orientation[c];
      if (o.count == 0) continue;
      a.count += o.count;
      for (int j = 0; j < 3; ++j) {
        a.min[j] = std::min(a.min[j], o.min[j]);
        a.max[j] = std::max(a.max[j], o.max[j]);
      }
    }
    w = WorkerState{};  // release memory early
  }
  res.valid = acc.valid;
  res.rejected_closure = acc.closure;
  res.rejected_limits = acc.limits;
  res.rejected_singular = acc.singular;
  res.cond_histogram = acc.cond;

  res.platform.bbox = acc.platform_box;
  res.platform.voxels = acc.platform.count();
  res.handle.bbox = acc.handle_box;
  res.handle.voxels = acc.handle.count();
  if (!res.cancelled) {
    const detail::ReachResults reach = detail::estimateReach(m, s, control, total, work);
    res.platform.coverage = reach.platform_placement;
    res.platform.reach = reach.platform;
    res.handle.coverage = reach.handle_placement;
    res.handle.reach = reach.handle;
    res.wrist_step = reach.wrist_step;
    res.wrist_poses = reach.wrist_poses;
    res.cancelled = detail::cancelled(control) && res.handle.reach.points == 0;
  }

  std::size_t occupied = 0;
  for (std::size_t c = 0; c < ocells; ++c)
    occupied += acc.orientation[c].count ? 1 : 0;
  res.orientation.reserve(occupied);
  for (std::size_t c = 0; c < ocells; ++c) {
    const OrientationAccumulator& a = acc.orientation[c];
    if (a.count == 0) continue;
    OrientationCell cell;
    cell.centre = ogrid.centre(std::int64_t(c));
    cell.count = a.count;
    cell.min_angle = Vec3(a.min[0], a.min[1], a.min[2]);
    cell.max_angle = Vec3(a.max[0], a.max[1], a.max[2]);
    res.orientation.push_back(cell);
  }

  res.kept.reserve(slots);
  for (std::size_t k = 0; k < slots; ++k) {
    if (slot_ok[k]) res.kept.push_back(slot[k]);
  }
  res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

}  // namespace hapticon::core
