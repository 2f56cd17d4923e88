// SPDX-License-Identifier: MIT
// Accuracy Monte Carlo (paper figures 4-5, Table 1): encoder errors propagated to the platform
// and handle position and the handle orientation through the full forward kinematics.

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

constexpr double kFixedPoint = 1e12;      // map sums in units of 1e-12 m: exact, order-free
constexpr double kMaxEncoderError = 0.1;  // [rad]

// One evaluated error: the errors of one perturbation (Uniform) or a pose's worst case (Corners).
struct Observation {
  Vec3 ep = Vec3::Zero(), eh = Vec3::Zero();  // [m]
  double np = 0.0, nh = 0.0;                  // error norms [m]
  double eo = 0.0;                            // orientation error angle [rad]
};

// The quantities with a histogram, in the order of `Quantities::v`.
constexpr int kQuantities = 9;  // |ep| x,y,z, |ep|, |eh| x,y,z, |eh|, angle
struct Quantities {
  double v[kQuantities];
  explicit Quantities(const Observation& o) {
    for (int a = 0; a < 3; ++a) {
      v[a] = std::abs(o.ep[a]);
      v[4 + a] = std::abs(o.eh[a]);
    }
    v[3] = o.np;
    v[7] = o.nh;
    v[8] = o.eo;
  }
};

// One block's moments. Cache-line aligned: consecutive blocks usually run on different workers
// at the same time, and each writes its block's moments per sample.
struct alignas(64) BlockStats {
  detail::Moments m[kQuantities];
};

struct MapAccumulator {
  int au = 0, av = 1;
  double u0 = 0.0, v0 = 0.0, cell = 0.01;
  int nu = 0, nv = 0;
  std::vector<std::uint64_t> count, sum;
  std::vector<double> max;
  void init(const Box3& b, int a_u, int a_v, double c) {
    au = a_u;
    av = a_v;
    cell = c;
    u0 = std::floor(b.min[au] / c) * c;
    v0 = std::floor(b.min[av] / c) * c;
    nu = int(std::floor((b.max[au] - u0) / c)) + 1;
    nv = int(std::floor((b.max[av] - v0) / c)) + 1;
    const auto n = std::size_t(nu) * std::size_t(nv);
    count.assign(n, 0);
    sum.assign(n, 0);
    max.assign(n, 0.0);
  }
  void add(const Vec3& pos, double norm) {
    const double fu = (pos[au] - u0) / cell, fv = (pos[av] - v0) / cell;
    if (!(fu >= 0.0 && fv >= 0.0 && fu < nu && fv < nv)) return;
    const std::size_t k = std::size_t(int(fv)) * std::size_t(nu) + std::size_t(int(fu));
    ++count[k];
    sum[k] += std::uint64_t(std::llround(norm * kFixedPoint));
    max[k] = std::max(max[k], norm);
  }
  void merge(const MapAccumulator& o) {
    for (std::size_t k = 0; k < count.size(); ++k) {
      count[k] += o.count[k];
      sum[k] += o.sum[k];
      max[k] = std::max(max[k], o.max[k]);
    }
  }
  // The map cropped to its non-empty cells.
  ErrorMap result() const {
    ErrorMap m;
    m.axis_u = au;
    m.axis_v = av;
    m.cell = cell;
    int iu0 = nu, iu1 = -1, iv0 = nv, iv1 = -1;
    for (int iv = 0; iv < nv; ++iv) {
      for (int iu = 0; iu < nu; ++iu) {
        if (count[std::size_t(iv) * std::size_t(nu) + std::size_t(iu)] == 0) continue;
        iu0 = std::min(iu0, iu);
        iu1 = std::max(iu1, iu);
        iv0 = std::min(iv0, iv);
        iv1 = std::max(iv1, iv);
      }
    }
    if (iu1 < 0) return m;
    m.u0 = u0 + iu0 * cell;
    m.v0 = v0 + iv0 * cell;
    m.nu = iu1 - iu0 + 1;
    m.nv = iv1 - iv0 + 1;
    const auto cells = std::size_t(m.nu) * std::size_t(m.nv);
    m.count.reserve(cells);
    m.mean_norm.reserve(cells);
    m.max_norm.reserve(cells);
    for (int iv = iv0; iv <= iv1; ++iv) {
      for (int iu = iu0; iu <= iu1; ++iu) {
        const std::size_t k = std::size_t(iv) * std::size_t(nu) + std::size_t(iu);
        m.count.push_back(count[k]);
        m.mean_norm.push_back(count[k] ? double(sum[k]) / kFixedPoint / double(count[k]) : 0.0);
        m.max_norm.push_back(max[k]);
      }
    }
    return m;
  }
};

struct alignas(64) WorkerState {  // aligned against false sharing between workers
  MapAccumulator pmap[3], hmap[3];
  Histogram hist[kQuantities];
  std::uint64_t valid = 0, rejected = 0, failed = 0;
};

constexpr int kPlaneU[3] = {0, 0, 1};
constexpr int kPlaneV[3] = {1, 2, 2};

double rotationAngle(const Mat3& R) {
  const Vec3 w(R(2, 1) - R(1, 2), R(0, 2) - R(2, 0), R(1, 0) - R(0, 1));
  return std::atan2(0.5 * w.norm(), 0.5 * (R.trace() - 1.0));
}

void checkSettings(const AccuracySettings& s) {
  if (s.samples == 0) throw std::invalid_argument("samples: expected at least 1, got 0");
  if (s.mode == ErrorMode::Uniform && s.perturbations == 0) {
    throw std::invalid_argument("perturbations: expected at least 1 per pose, got 0");
  }
  if (!(s.encoder_error > 0.0) || !(s.encoder_error <= kMaxEncoderError)) {
    throw std::invalid_argument("encoder error: expected a bound in (0, " +
                                std::to_string(kMaxEncoderError) + "] rad, got " +
                                std::to_string(s.encoder_error) + " rad");
  }
  if (!(s.cond_max > 1.0) || !std::isfinite(s.cond_max)) {
    throw std::invalid_argument("cond_max: expected a finite number > 1, got " +
                                std::to_string(s.cond_max));
  }
  detail::requirePositive(s.map_cell, "map_cell", "m");
  if (s.histogram_bins == 0 || s.histogram_bins > 100000) {
    throw std::invalid_argument("histogram_bins: expected 1..100000, got " +
                                std::to_string(s.histogram_bins));
  }
}

// Evaluates the pose q; calls sink(observation) once per perturbation (Uniform) or once with the
// pose's worst case (Corners). Returns false when the pose is rejected.
template <typename Sink>
bool evaluatePose(const DeviceModel& m, const AccuracySettings& s, const detail::FastKinematics& fk,
                  const Vec6& q, detail::BlockRandom& rng, std::uint64_t& failed, HandlePose& nom,
                  Sink&& sink) {
  Vec3 p;
  double cond = 0.0;
  if (fk.delta(q.head<3>(), p, cond) != KinStatus::Ok || !(cond <= s.cond_max)) return false;
  if (handleForward(m, q, nom) != KinStatus::Ok) return false;
  const double e = s.encoder_error;
  HandlePose pert;
  if (s.mode == ErrorMode::Uniform) {
    for (std::uint64_t k = 0; k < s.perturbations; ++k) {
      Vec6 dq;
      for (int j = 0; j < 6; ++j)
        dq[j] = rng.uniform(-e, e);
      if (handleForward(m, q + dq, pert) != KinStatus::Ok) {
        ++failed;
        continue;
      }
      Observation o;
      o.ep = pert.platform - nom.platform;
      o.eh = pert.position - nom.position;
      o.np = o.ep.norm();
      o.nh = o.eh.norm();
      o.eo = rotationAngle(nom.rotation.transpose() * pert.rotation);
      sink(o);
    }
    return true;
  }
  Observation w;
  bool any = false;
  for (int c = 0; c < 64; ++c) {
    Vec6 dq;
    for (int j = 0; j < 6; ++j)
      dq[j] = (c >> j) & 1 ? e : -e;
    if (handleForward(m, q + dq, pert) != KinStatus::Ok) {
      ++failed;
      continue;
    }
    const Vec3 ep = pert.platform - nom.platform;
    const Vec3 eh = pert.position - nom.position;
    for (int a = 0; a < 3; ++a) {
      if (std::abs(ep[a]) > std::abs(w.ep[a])) w.ep[a] = ep[a];
      if (std::abs(eh[a]) > std::abs(w.eh[a])) w.eh[a] = eh[a];
    }
    w.np = std::max(w.np, ep.norm());
    w.nh = std::max(w.nh, eh.norm());
    w.eo = std::max(w.eo, rotationAngle(nom.rotation.transpose() * pert.rotation));
    any = true;
  }
  if (any) sink(w);
  return true;
}

}  // namespace

AccuracyResult runAccuracy(const DeviceModel& m, const AccuracySettings& settings,
                           AnalysisControl* control) {
  checkSettings(settings);
  const auto t0 = std::chrono::steady_clock::now();
  AccuracyResult res;
  res.settings = settings;
  AccuracySettings& s = res.settings;
  const std::uint64_t total = s.samples;
  const std::uint64_t blocks = detail::blockCount(total);
  s.threads = detail::resolveThreads(s.threads, blocks);
  if (control) {
    control->total = total;
    control->done = 0;
  }
  const detail::FastKinematics fk(m);

  // Histogram ranges: 1.25 x the largest value seen in block 0 (the same block whatever the
  // thread count); anything larger is counted as overflow.
  double range[kQuantities] = {};
  {
    detail::BlockRandom rng(s.seed, 0);
    std::uint64_t failed = 0;
    HandlePose nom;
    for (std::uint64_t i = 0; i < std::min(total, kAnalysisBlock); ++i) {
      const Vec6 q = detail::drawJoints(m, rng);
      evaluatePose(m, s, fk, q, rng, failed, nom, [&](const Observation& o) {
        const Quantities v(o);
        for (int k = 0; k < kQuantities; ++k)
          range[k] = std::max(range[k], v.v[k]);
      });
    }
    for (double& r : range)
      r = r > 0.0 ? 1.25 * r : 1e-12;
  }

  const Box3 pb = platformBounds(m), hb = handleBounds(m);
  std::vector<WorkerState> workers(s.threads);
  for (WorkerState& w : workers) {
    for (int k = 0; k < 3; ++k) {
      w.pmap[k].init(pb, kPlaneU[k], kPlaneV[k], s.map_cell);
      w.hmap[k].init(hb, kPlaneU[k], kPlaneV[k], s.map_cell);
    }
    for (int k = 0; k < kQuantities; ++k) {
      w.hist[k].lo = 0.0;
      w.hist[k].hi = range[k];
      w.hist[k].counts.assign(s.histogram_bins, 0);
    }
  }
  std::vector<BlockStats> block_stats(blocks);
  const std::uint64_t stride = detail::keepStride(total, s.keep);
  const std::uint64_t slots = stride ? (total + stride - 1) / stride : 0;
  std::vector<AccuracySample> slot(slots);
  std::vector<unsigned char> slot_ok(slots, 0);

  auto block = [&](unsigned worker, std::uint64_t b, std::uint64_t begin, std::uint64_t end) {
    WorkerState& w = workers[worker];
    BlockStats& bs = block_stats[b];
    detail::BlockRandom rng(s.seed, b);
    HandlePose nom;
    for (std::uint64_t i = begin; i < end; ++i) {
      const Vec6 q = detail::drawJoints(m, rng);
      bool first = true;
      const bool ok = evaluatePose(m, s, fk, q, rng, w.failed, nom, [&](const Observation& o) {
        const Quantities v(o);
        for (int k = 0; k < kQuantities; ++k) {
          bs.m[k].add(v.v[k]);
          w.hist[k].add(v.v[k]);
        }
        for (int k = 0; k < 3; ++k) {
          w.pmap[k].add(nom.platform, o.np);
          w.hmap[k].add(nom.position, o.nh);
        }
        if (first && stride && i % stride == 0) {
          const std::size_t k = std::size_t(i / stride);
          slot[k] = AccuracySample{q, nom.platform, nom.position, o.ep, o.eh, o.eo};
          slot_ok[k] = 1;
        }
        first = false;
      });
      if (ok) {
        ++w.valid;
      } else {
        ++w.rejected;
      }
    }
  };

  const auto t_loop = std::chrono::steady_clock::now();
  res.samples =
      detail::runBlocks(total, s.threads, control, 0, total, block, &res.loop_cpu_seconds);
  res.loop_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t_loop).count();
  res.cancelled = detail::cancelled(control) && res.samples < total;

  BlockStats all;
  for (const BlockStats& bs : block_stats) {
    for (int k = 0; k < kQuantities; ++k)
      all.m[k].merge(bs.m[k]);
  }
  auto errorStats = [&](int first) {
    ErrorStats e;
    for (int a = 0; a < 3; ++a) {
      e.max_abs[a] = all.m[first + a].max;
      e.mean_abs[a] = all.m[first + a].mean;
      e.std_abs[a] = all.m[first + a].stddev();
    }
    e.norm_max = all.m[first + 3].max;
    e.norm_mean = all.m[first + 3].mean;
    e.norm_std = all.m[first + 3].stddev();
    return e;
  };
  res.platform = errorStats(0);
  res.handle = errorStats(4);
  res.orientation = ScalarStats{all.m[8].max, all.m[8].mean, all.m[8].stddev()};

  WorkerState& acc = workers[0];
  for (std::size_t k = 1; k < workers.size(); ++k) {
    for (int j = 0; j < 3; ++j) {
      acc.pmap[j].merge(workers[k].pmap[j]);
      acc.hmap[j].merge(workers[k].hmap[j]);
    }
    for (int j = 0; j < kQuantities; ++j) {
      for (std::size_t c = 0; c < s.histogram_bins; ++c) {
        acc.hist[j].counts[c] += workers[k].hist[j].counts[c];
      }
      acc.hist[j].overflow += workers[k].hist[j].overflow;
      acc.hist[j].underflow += workers[k].hist[j].underflow;
    }
    acc.valid += workers[k].valid;
    acc.rejected += workers[k].rejected;
    acc.failed += workers[k].failed;
  }
  res.valid = acc.valid;
  res.rejected = acc.rejected;
  res.failed_perturbations = acc.failed;
  for (int j = 0; j < 3; ++j) {
    res.platform_maps[std::size_t(j)] = acc.pmap[j].result();
    res.handle_maps[std::size_t(j)] = acc.hmap[j].result();
    res.platform_abs_hist[std::size_t(j)] = acc.hist[j];
    res.handle_abs_hist[std::size_t(j)] = acc.hist[4 + j];
  }
  res.platform_norm_hist = acc.hist[3];
  res.handle_norm_hist = acc.hist[7];
  res.orientation_hist = acc.hist[8];
  res.kept.reserve(slots);
  for (std::size_t k = 0; k < slots; ++k) {
    if (slot_ok[k]) res.kept.push_back(slot[k]);
  }
  res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

}  // namespace hapticon::core
