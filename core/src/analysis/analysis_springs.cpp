// SPDX-License-Identifier: MIT
// Gravity-compensation springs on joints 1-3: the least-squares stiffness under the constraint
// that the springs balance gravity exactly at the set position (derivation in analysis.hpp and
// docs/analysis-results.md).

#include <chrono>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "analysis/analysis_detail.hpp"
#include "hapticon/core/analysis/analysis.hpp"
#include "hapticon/core/model/dynamics.hpp"
#include "hapticon/core/model/kinematics.hpp"

namespace hapticon::core {

namespace {

struct FitBlock {
  Vec3 dg2 = Vec3::Zero(), dgdt = Vec3::Zero(), dt2 = Vec3::Zero();  // fit sums
  Vec3 g2 = Vec3::Zero(), gabs = Vec3::Zero(), gmax = Vec3::Zero();  // without springs
  Vec3 rabs = Vec3::Zero(), rmax = Vec3::Zero();                     // with springs (pass 2)
  std::uint64_t valid = 0;
};

void checkSettings(const DeviceModel& m, const SpringSettings& s) {
  if (s.samples == 0) throw std::invalid_argument("samples: expected at least 1, got 0");
  if (!(s.cond_max > 1.0) || !std::isfinite(s.cond_max)) {
    throw std::invalid_argument("cond_max: expected a finite number > 1, got " +
                                std::to_string(s.cond_max));
  }
  if (!(s.max_windup > 0.0) || !std::isfinite(s.max_windup)) {
    throw std::invalid_argument("max_windup: expected a positive finite angle [rad], got " +
                                std::to_string(s.max_windup));
  }
  for (int i = 0; i < 6; ++i) {
    const double v = i < 3 ? s.set_position[i] : s.set_wrist[i - 3];
    if (!std::isfinite(v) || v < m.limits.lower[i] || v > m.limits.upper[i]) {
      throw std::invalid_argument("set position: joint " + std::to_string(i + 1) + " = " +
                                  std::to_string(v) + " rad is outside its limits [" +
                                  std::to_string(m.limits.lower[i]) + ", " +
                                  std::to_string(m.limits.upper[i]) + "] rad");
    }
  }
}

}  // namespace

double SpringResult::cost(const Vec3& k) const {
  double c = 0.0;
  for (int i = 0; i < 3; ++i)
    c += sum_dg2[i] + 2.0 * k[i] * sum_dgdt[i] + k[i] * k[i] * sum_dt2[i];
  return c;
}

Springs SpringResult::springs() const {
  Springs sp;
  sp.enabled = true;
  for (int i = 0; i < 3; ++i) {
    sp.stiffness[std::size_t(i)] = stiffness[i];
    sp.rest_angle[std::size_t(i)] = rest_angle[i];
  }
  return sp;
}

SpringResult runSprings(const DeviceModel& m, const SpringSettings& settings,
                        AnalysisControl* control) {
  checkSettings(m, settings);
  const auto t0 = std::chrono::steady_clock::now();
  SpringResult res;
  res.settings = settings;
  SpringSettings& s = res.settings;
  const std::uint64_t total = s.samples;
  const std::uint64_t blocks = detail::blockCount(total);
  s.threads = detail::resolveThreads(s.threads, blocks);
  if (control) {
    control->total = 2 * total;
    control->done = 0;
  }

  Vec6 qset;
  qset << s.set_position, s.set_wrist;
  Vec6 gset;
  const KinStatus st = computeGravity(m, qset, gset);
  if (st != KinStatus::Ok) {
    throw std::invalid_argument("set position: " + std::string(toString(st)));
  }
  res.gravity_at_set = gset.head<3>();
  const Vec3 tset = s.set_position;

  const detail::FastKinematics fk(m);
  std::vector<FitBlock> fb(blocks);
  const std::uint64_t stride = detail::keepStride(total, s.keep);
  const std::uint64_t slots = stride ? (total + stride - 1) / stride : 0;
  std::vector<SpringSample> slot(slots);
  std::vector<unsigned char> slot_ok(slots, 0);
  Vec3 k = Vec3::Zero();

  // Both passes draw the same samples (same seeds); pass 2 knows k.
  auto pass = [&](bool second) {
    return [&, second](unsigned, std::uint64_t b, std::uint64_t begin, std::uint64_t end) {
      FitBlock& f = fb[b];
      detail::BlockRandom rng(s.seed, b);
      for (std::uint64_t i = begin; i < end; ++i) {
        const Vec6 q = detail::drawJoints(m, rng);
        Vec3 p;
        double cond = 0.0;
        if (fk.delta(q.head<3>(), p, cond) != KinStatus::Ok || !(cond <= s.cond_max)) continue;
        Vec6 g;
        if (computeGravity(m, q, g) != KinStatus::Ok) continue;
        const Vec3 G = g.head<3>();
        const Vec3 dg = G - res.gravity_at_set;
        const Vec3 dt = q.head<3>() - tset;
        if (!second) {
          ++f.valid;
          f.dg2 += dg.cwiseAbs2();
          f.dgdt += dg.cwiseProduct(dt);
          f.dt2 += dt.cwiseAbs2();
          f.g2 += G.cwiseAbs2();
          f.gabs += G.cwiseAbs();
          f.gmax = f.gmax.cwiseMax(G.cwiseAbs());
          continue;
        }
        Vec3 r;
        for (int j = 0; j < 3; ++j)
          r[j] = dg[j] + k[j] * dt[j];
        f.rabs += r.cwiseAbs();
        f.rmax = f.rmax.cwiseMax(r.cwiseAbs());
        if (stride && i % stride == 0) {
          const std::size_t kk = std::size_t(i / stride);
          slot[kk] = SpringSample{q, p, G, r};
          slot_ok[kk] = 1;
        }
      }
    };
  };

  res.samples = detail::runBlocks(total, s.threads, control, 0, 2 * total, pass(false));
  res.cancelled = detail::cancelled(control) && res.samples < total;
  if (!res.cancelled) {
    // Sums in block order: independent of the thread count.
    FitBlock a;
    for (const FitBlock& f : fb) {
      a.dg2 += f.dg2;
      a.dgdt += f.dgdt;
      a.dt2 += f.dt2;
      a.g2 += f.g2;
      a.gabs += f.gabs;
      a.gmax = a.gmax.cwiseMax(f.gmax);
      a.valid += f.valid;
    }
    res.valid = a.valid;
    res.sum_dg2 = a.dg2;
    res.sum_dgdt = a.dgdt;
    res.sum_dt2 = a.dt2;
    const double n = double(std::max<std::uint64_t>(1, a.valid));
    for (int j = 0; j < 3; ++j) {
      const double kj = a.dt2[j] > 0.0 ? -a.dgdt[j] / a.dt2[j] : 0.0;
      const double g = res.gravity_at_set[j];
      // A hair inside +-pi, so that the angle survives the description's degree round trip.
      const double edge = kPi - 1e-9;
      const double room = g >= 0.0 ? edge - tset[j] : tset[j] + edge;
      const double kmin = std::abs(g) / std::min(s.max_windup, room);
      res.unconstrained[j] = kj;
      res.at_bound[std::size_t(j)] = !(kj >= kmin);
      k[j] = std::max(kj, kmin);
      res.stiffness[j] = k[j];
      res.rest_angle[j] = k[j] > 0.0 ? tset[j] + res.gravity_at_set[j] / k[j] : tset[j];
      res.preload[j] = res.gravity_at_set[j];
      res.rms_without[j] = std::sqrt(a.g2[j] / n);
      res.mean_abs_without[j] = a.gabs[j] / n;
      res.max_without[j] = a.gmax[j];
      const double r2 = a.dg2[j] + 2.0 * k[j] * a.dgdt[j] + k[j] * k[j] * a.dt2[j];
      res.rms_with[j] = std::sqrt(std::max(0.0, r2) / n);
    }
    res.rms_all_without = std::sqrt(res.rms_without.squaredNorm() / 3.0);
    res.rms_all_with = std::sqrt(res.rms_with.squaredNorm() / 3.0);

    const std::uint64_t done2 =
        detail::runBlocks(total, s.threads, control, total, 2 * total, pass(true));
    res.cancelled = detail::cancelled(control) && done2 < total;
    Vec3 rabs = Vec3::Zero(), rmax = Vec3::Zero();
    for (const FitBlock& f : fb) {
      rabs += f.rabs;
      rmax = rmax.cwiseMax(f.rmax);
    }
    res.mean_abs_with = rabs / n;
    res.max_with = rmax;
  }
  res.kept.reserve(slots);
  for (std::size_t kk = 0; kk < slots; ++kk) {
    if (slot_ok[kk]) res.kept.push_back(slot[kk]);
  }
  res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

}  // namespace hapticon::core
