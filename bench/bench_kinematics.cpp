// SPDX-License-Identifier: MIT
// Kinematics and dynamics of the reference device, ns per call. Each benchmark cycles through a
// fixed set of seeded pseudo-random valid configurations, so branch prediction and caches see a
// realistic stream rather than one repeated input. Aim (issue 2): B, C(q,qd) qd and G together
// in under 2 us.
//
//   hapticon_bench --benchmark_filter='Kin|Dyn'

#include <benchmark/benchmark.h>

#include <cstddef>
#include <random>
#include <vector>

#include "hapticon/core/model/dynamics.hpp"
#include "hapticon/core/model/kinematics.hpp"

namespace {

using hapticon::core::DeviceModel;
using hapticon::core::KinStatus;
using hapticon::core::Mat6;
using hapticon::core::Vec3;
using hapticon::core::Vec6;

constexpr std::size_t kConfigurations = 256;  // a power of two: index by mask
constexpr unsigned kSeed = 20260213;

struct Sample {
  Vec6 q;
  Vec6 qd;
  Vec3 p;  // platform centre at q (for IK)
};

// The reference device (a default-constructed DeviceModel is the reference description).
const DeviceModel& model() {
  static const DeviceModel m;
  return m;
}

// Configurations drawn uniformly from the joint box, keeping only those whose delta state and
// dynamics are valid; joint rates uniform in +-3 rad/s.
const std::vector<Sample>& samples() {
  static const std::vector<Sample> s = [] {
    const DeviceModel& m = model();
    std::mt19937 rng(kSeed);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    std::uniform_real_distribution<double> rate(-3.0, 3.0);
    std::vector<Sample> out;
    hapticon::core::DynamicsWorkspace ws;
    while (out.size() < kConfigurations) {
      Sample x;
      for (int i = 0; i < 6; ++i) {
        x.q(i) = m.limits.lower(i) + unit(rng) * (m.limits.upper(i) - m.limits.lower(i));
        x.qd(i) = rate(rng);
      }
      if (hapticon::core::deltaForward(m, x.q.head<3>(), x.p) != KinStatus::Ok) continue;
      if (hapticon::core::computeDynamics(m, x.q, x.qd, ws) != KinStatus::Ok) continue;
      out.push_back(x);
    }
    return out;
  }();
  return s;
}

const Sample& next(std::size_t& i) {
  const Sample& x = samples()[i & (kConfigurations - 1)];
  ++i;
  return x;
}

void BM_KinDeltaForward(benchmark::State& state) {
  const DeviceModel& m = model();
  std::size_t i = 0;
  Vec3 p;
  for (auto _ : state) {
    const Sample& x = next(i);
    benchmark::DoNotOptimize(hapticon::core::deltaForward(m, x.q.head<3>(), p));
    benchmark::DoNotOptimize(p);
  }
}
BENCHMARK(BM_KinDeltaForward);

void BM_KinDeltaInverse(benchmark::State& state) {
  const DeviceModel& m = model();
  std::size_t i = 0;
  Vec3 theta;
  for (auto _ : state) {
    const Sample& x = next(i);
    benchmark::DoNotOptimize(hapticon::core::deltaInverse(m, x.p, theta));
    benchmark::DoNotOptimize(theta);
  }
}
BENCHMARK(BM_KinDeltaInverse);

void BM_KinDeltaState(benchmark::State& state) {
  const DeviceModel& m = model();
  std::size_t i = 0;
  hapticon::core::DeltaState s;
  for (auto _ : state) {
    const Sample& x = next(i);
    benchmark::DoNotOptimize(hapticon::core::deltaState(m, x.q.head<3>(), s));
    benchmark::DoNotOptimize(s);
  }
}
BENCHMARK(BM_KinDeltaState);

void BM_KinHandleForward(benchmark::State& state) {
  const DeviceModel& m = model();
  std::size_t i = 0;
  hapticon::core::HandlePose pose;
  for (auto _ : state) {
    const Sample& x = next(i);
    benchmark::DoNotOptimize(hapticon::core::handleForward(m, x.q, pose));
    benchmark::DoNotOptimize(pose);
  }
}
BENCHMARK(BM_KinHandleForward);

void BM_KinHandleJacobian(benchmark::State& state) {
  const DeviceModel& m = model();
  std::size_t i = 0;
  Mat6 J;
  for (auto _ : state) {
    const Sample& x = next(i);
    benchmark::DoNotOptimize(hapticon::core::handleJacobian(m, x.q, J));
    benchmark::DoNotOptimize(J);
  }
}
BENCHMARK(BM_KinHandleJacobian);

// Pose, Jacobian and J_dot q_dot of the handle in one pass (the engine's per-cycle kinematics).
void BM_KinHandleKinematics(benchmark::State& state) {
  const DeviceModel& m = model();
  std::size_t i = 0;
  hapticon::core::HandlePose pose;
  Mat6 J;
  Vec6 jdot_qd;
  for (auto _ : state) {
    const Sample& x = next(i);
    benchmark::DoNotOptimize(hapticon::core::handleKinematics(m, x.q, x.qd, pose, J, jdot_qd));
    benchmark::DoNotOptimize(jdot_qd);
  }
}
BENCHMARK(BM_KinHandleKinematics);

void BM_DynInertia(benchmark::State& state) {
  const DeviceModel& m = model();
  std::size_t i = 0;
  hapticon::core::DynamicsWorkspace ws;
  for (auto _ : state) {
    const Sample& x = next(i);
    benchmark::DoNotOptimize(hapticon::core::computeInertia(m, x.q, ws));
    benchmark::DoNotOptimize(ws.terms.B);
  }
}
BENCHMARK(BM_DynInertia);

void BM_DynGravity(benchmark::State& state) {
  const DeviceModel& m = model();
  std::size_t i = 0;
  Vec6 G;
  for (auto _ : state) {
    const Sample& x = next(i);
    benchmark::DoNotOptimize(hapticon::core::computeGravity(m, x.q, G));
    benchmark::DoNotOptimize(G);
  }
}
BENCHMARK(BM_DynGravity);

// B(q), C(q, qd) qd, G(q) and tau_s(q) in one call: the "all three together" figure.
// C qd has no separate entry point; it costs the difference between this and BM_DynInertia
// plus BM_DynGravity at most.
void BM_DynAllTerms(benchmark::State& state) {
  const DeviceModel& m = model();
  std::size_t i = 0;
  hapticon::core::DynamicsWorkspace ws;
  for (auto _ : state) {
    const Sample& x = next(i);
    benchmark::DoNotOptimize(hapticon::core::computeDynamics(m, x.q, x.qd, ws));
    benchmark::DoNotOptimize(ws.terms);
  }
}
BENCHMARK(BM_DynAllTerms);

// Forward dynamics: the terms above plus a Cholesky solve of B.
void BM_DynForward(benchmark::State& state) {
  const DeviceModel& m = model();
  std::size_t i = 0;
  hapticon::core::DynamicsWorkspace ws;
  const Vec6 tau = (Vec6() << 0.1, -0.2, 0.15, 0.01, -0.02, 0.03).finished();
  Vec6 qdd;
  for (auto _ : state) {
    const Sample& x = next(i);
    benchmark::DoNotOptimize(hapticon::core::forwardDynamics(m, x.q, x.qd, tau, ws, qdd));
    benchmark::DoNotOptimize(qdd);
  }
}
BENCHMARK(BM_DynForward);

// Forward dynamics under a wrench at the handle: one RK4 stage of the plant simulator (the
// wrench's J_h^T w joins the same solve, J_h from the same delta state).
void BM_DynForwardWithWrench(benchmark::State& state) {
  const DeviceModel& m = model();
  std::size_t i = 0;
  hapticon::core::DynamicsWorkspace ws;
  const Vec6 tau = (Vec6() << 0.1, -0.2, 0.15, 0.01, -0.02, 0.03).finished();
  const Vec6 w = (Vec6() << 3.0, -1.0, 4.0, 0.5, -0.2, 0.3).finished();
  Vec6 qdd, tau_ext;
  for (auto _ : state) {
    const Sample& x = next(i);
    benchmark::DoNotOptimize(
        hapticon::core::forwardDynamics(m, x.q, x.qd, tau, w, ws, qdd, tau_ext));
    benchmark::DoNotOptimize(qdd);
  }
}
BENCHMARK(BM_DynForwardWithWrench);

}  // namespace
