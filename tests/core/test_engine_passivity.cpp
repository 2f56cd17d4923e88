// SPDX-License-Identifier: MIT
// The engine's passivity stage with a scripted device (stepped): the external path's observed
// energy equals the sum, recomputed from the telemetry, of minus the force held over each
// period times the handle's displacement over it; its controller opposes the motion within the
// caps once the rendering has given the hand energy, allocates nothing while it does, and is
// off on request; the environment's observation starts with the wall's stored energy.

#include <gtest/gtest.h>

#include <memory>
#include <vector>

#include "alloc_guard.hpp"
#include "engine_test_support.hpp"
#include "hapticon/core/engine/engine.hpp"
#include "hapticon/core/model/kinematics.hpp"

namespace hapticon::core {
namespace {

using test::DifferenceEstimator;
using test::ScriptedDevice;

const Vec7 kHome = (Vec7() << 0.35, 0.35, 0.35, 0.1, -0.2, 0.15, 0.26).finished();
constexpr double kStep = 2e-4;  // joint 1 per cycle [rad]

struct PassivityFixture : ::testing::Test {
  DeviceModel model;
  ScriptedDevice::Script script;
  std::unique_ptr<Engine> engine;
  std::unique_ptr<TelemetrySubscription> sub;
  std::vector<TelemetrySample> samples;
  std::uint64_t seq = 0;

  void make(const ControlParams& control = {}) {
    script.q = kHome;
    EngineOptions o;
    o.control = control;
    engine = std::make_unique<Engine>(model, std::make_unique<ScriptedDevice>(1000.0, &script),
                                      std::make_unique<DifferenceEstimator>(1000.0), o);
    sub = engine->subscribe();
    engine->connect();
    samples.reserve(4096);
    ASSERT_TRUE(engine->enableForce(true).posted());
    engine->runCycles(3);
    sub->drain([](const TelemetrySample&) {});
  }
  // The handle's direction of motion when joint 1 turns by +kStep.
  Vec3 motionDirection() const {
    HandlePose a, b;
    Vec7 q = kHome;
    EXPECT_EQ(handleForward(model, q.head<6>(), a), KinStatus::Ok);
    q(0) += kStep;
    EXPECT_EQ(handleForward(model, q.head<6>(), b), KinStatus::Ok);
    return (b.position - a.position).normalized();
  }
  // One cycle with joint 1 moved on and a fresh command of force f.
  void cycle(const Vec3& f) {
    ExternalWrenchCommand c;
    c.sender = 1;
    c.seq = ++seq;
    c.wrench.head<3>() = f;
    engine->postExternalWrench(c);
    script.q(0) += kStep;
    engine->runCycles(1);
    sub->drain([&](const TelemetrySample& s) { samples.push_back(s); });
  }
};

TEST_F(PassivityFixture, TheExternalPathsEnergyIsTheHeldForceAgainstTheDisplacementAndIsDamped) {
  make();
  // 2 N along the motion: the rendering pushes the handle the way it goes, giving it energy.
  const Vec3 f = 2.0 * motionDirection();
  for (int k = 0; k < 40; ++k)
    cycle(f);
  // The recomputation: from the first observed sample, minus the force held over each period
  // (the applied command plus the controller's correction of that cycle) times the displacement
  // to the next sample.
  std::size_t first = 0;
  while (first < samples.size() && !samples[first].passivity_external.observing) ++first;
  ASSERT_LT(first + 10, samples.size());
  Vec3 energy = Vec3::Zero();
  bool acted = false;
  for (std::size_t j = first; j + 1 < samples.size(); ++j) {
    const TelemetrySample& s = samples[j];
    const Vec3 held = s.external.applied.head<3>() + s.passivity_external.correction;
    energy -= held.cwiseProduct(samples[j + 1].handle_position - s.handle_position);
    const PassivityTelemetry& p = samples[j + 1].passivity_external;
    ASSERT_TRUE(p.observing);
    EXPECT_NEAR(p.energy_total, energy.sum(), 1e-12) << j;
    EXPECT_LT((p.energy - energy).cwiseAbs().maxCoeff(), 1e-12) << j;
    if (p.active) {
      acted = true;
      const Vec3 v = samples[j + 1].handle_twist.head<3>();
      EXPECT_LT(p.correction.dot(v), 0.0) << j;  // it opposes the motion
      EXPECT_NEAR(p.power, -p.correction.dot(v), 1e-12);
      const Vec3 total = samples[j + 1].external.applied.head<3>() + p.correction;
      EXPECT_LE(total.cwiseAbs().maxCoeff(), model.commands.force_cap.maxCoeff() + 1e-12);
      EXPECT_LE(p.damping.maxCoeff(), 30.0 + 1e-12);
    }
  }
  EXPECT_TRUE(acted);
  // It held the energy near the threshold where a 2 N push over 40 steps would have given more.
  const PassivityTelemetry& end = samples.back().passivity_external;
  EXPECT_GT(end.dissipated_total, 0.0);
  EXPECT_GT(end.active_cycles, 0u);
  const EngineStatus st = engine->status();
  EXPECT_TRUE(st.passivity_external.enabled);
  EXPECT_EQ(st.passivity_external.observations, 1u);
  EXPECT_GT(st.passivity_external.active_cycles, 0u);

  // A cycle with the controller acting allocates nothing.
  {
    test::AllocationGuard guard;
    cycle(f);
    EXPECT_EQ(guard.count(), 0);
  }
  EXPECT_TRUE(samples.back().passivity_external.active);
}

TEST_F(PassivityFixture, OffTheObserverStillSeesTheEnergyTheRenderingGives) {
  ControlParams cp;
  cp.external_passivity.enabled = false;
  make(cp);
  const Vec3 f = 2.0 * motionDirection();
  for (int k = 0; k < 40; ++k)
    cycle(f);
  const PassivityTelemetry& end = samples.back().passivity_external;
  EXPECT_FALSE(end.enabled);
  EXPECT_EQ(end.active_cycles, 0u);
  EXPECT_EQ(end.correction, Vec3::Zero());
  // Roughly 2 N over the handle's path (the first cycles ramp at the rate limit).
  EXPECT_LT(end.energy_total, -1e-4);
  EXPECT_EQ(engine->status().passivity_external.dissipated, 0.0);
}

TEST_F(PassivityFixture, TheEnvironmentsObservationStartsWithTheWallsStoredEnergy) {
  HandlePose p0;
  ASSERT_EQ(handleForward(model, kHome.head<6>(), p0), KinStatus::Ok);
  ControlParams cp;
  cp.wall_enabled = true;
  cp.wall_normal = Vec3(0.0, 0.6, 0.8);
  cp.wall_point = p0.position + 0.003 * cp.wall_normal;  // the handle 3 mm inside
  cp.wall_stiffness = 1000.0;
  cp.wall_damping = 0.0;
  make(cp);
  engine->runCycles(1);
  TelemetrySample s;
  ASSERT_TRUE(sub->pop(s));
  // (1/2) k d^2 = 4.5 mJ, split along the normal as n_i^2; the handle has not moved since.
  const double u = 0.5 * 1000.0 * 0.003 * 0.003;
  EXPECT_TRUE(s.passivity_environment.observing);
  EXPECT_FALSE(s.passivity_environment.enabled);  // the environment's controller: off by default
  EXPECT_NEAR(s.passivity_environment.energy_total, u, 1e-9);
  EXPECT_NEAR(s.passivity_environment.energy(1), u * 0.36, 1e-9);
  EXPECT_NEAR(s.passivity_environment.energy(2), u * 0.64, 1e-9);
  // Force off: the path no longer renders, and its observation ends.
  ASSERT_TRUE(engine->enableForce(false).posted());
  engine->runCycles(2);
  while (sub->pop(s)) {
  }
  EXPECT_FALSE(s.passivity_environment.observing);
  EXPECT_EQ(s.passivity_environment.energy_total, 0.0);
}

}  // namespace
}  // namespace hapticon::core
