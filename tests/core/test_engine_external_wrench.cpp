// SPDX-License-Identifier: MIT
// The external wrench command path of the engine (external_wrench.hpp), in stepped mode with a
// scripted device: J_h^T w against a finite-difference Jacobian of the forward kinematics, the
// caps, the rate limit, the timeout fade, the sequence rules, the e-stop and faults, no
// allocation. No sockets, no wall-clock timing.

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <vector>

#include "alloc_guard.hpp"
#include "engine_test_support.hpp"
#include "hapticon/core/engine/engine.hpp"
#include "hapticon/core/model/dynamics.hpp"
#include "hapticon/core/model/kinematics.hpp"

namespace hapticon::core {
namespace {

using test::DifferenceEstimator;
using test::ScriptedDevice;

const Vec7 kHome = (Vec7() << 0.35, 0.35, 0.35, 0.1, -0.2, 0.15, 0.26).finished();

Vec7 gravityTorque(const DeviceModel& m, const Vec7& q) {
  Vec6 G;
  EXPECT_EQ(computeGravity(m, q.head<6>(), G), KinStatus::Ok);
  Vec7 tau = Vec7::Zero();
  tau.head<6>() = G - springTorques(m, q.head<6>());
  return tau;
}

// The handle Jacobian by central differences of the forward kinematics: linear rows from the
// handle point, angular rows from R(q + h e_j) R(q - h e_j)^T = I + 2h [omega_j]x.
Mat6 finiteDifferenceJacobian(const DeviceModel& m, const Vec6& q) {
  const double h = 1e-6;
  Mat6 J;
  for (int j = 0; j < 6; ++j) {
    Vec6 qp = q, qm = q;
    qp(j) += h;
    qm(j) -= h;
    HandlePose a, b;
    EXPECT_EQ(handleForward(m, qp, a), KinStatus::Ok);
    EXPECT_EQ(handleForward(m, qm, b), KinStatus::Ok);
    J.block<3, 1>(0, j) = (a.position - b.position) / (2 * h);
    const Mat3 d = a.rotation * b.rotation.transpose();
    J.block<3, 1>(3, j) = Vec3(d(2, 1) - d(1, 2), d(0, 2) - d(2, 0), d(1, 0) - d(0, 1)) / (4 * h);
  }
  return J;
}

struct ExternalFixture : ::testing::Test {
  DeviceModel model;
  ScriptedDevice::Script script;
  ScriptedDevice* dev = nullptr;
  std::unique_ptr<Engine> engine;
  std::unique_ptr<TelemetrySubscription> sub;
  std::vector<TelemetrySample> samples;

  void make(double rate = 1000.0) {
    script.q = kHome;
    EngineOptions o;
    o.rate_hz = rate;
    auto d = std::make_unique<ScriptedDevice>(rate, &script);
    dev = d.get();
    engine = std::make_unique<Engine>(model, std::move(d),
                                      std::make_unique<DifferenceEstimator>(rate), o);
    sub = engine->subscribe();
    engine->connect();
    samples.reserve(4096);
  }
  void enableForce() {
    const CommandTicket t = engine->enableForce(true);
    ASSERT_TRUE(t.posted()) << t.error;
    engine->runCycles(3);  // applied, and the difference estimator at rest
    ASSERT_TRUE(engine->commandResult(t.seq).value_or(CommandAck{}).ok);
  }
  // Runs n cycles and keeps their telemetry.
  void run(int n) {
    engine->runCycles(static_cast<std::uint64_t>(n));
    sub->drain([&](const TelemetrySample& s) { samples.push_back(s); });
  }
  const TelemetrySample& last() const { return samples.back(); }
  void post(std::uint64_t seq, const Vec6& w, double gripper = 0.0, std::uint32_t sender = 1) {
    ExternalWrenchCommand c;
    c.sender = sender;
    c.seq = seq;
    c.wrench = w;
    c.gripper_force = gripper;
    engine->postExternalWrench(c);
  }
  Vec7 externalPart() const { return dev->writes.back().tau - gravityTorque(model, kHome); }
};

TEST_F(ExternalFixture, RendersTheTransposedJacobianTimesTheWrenchOnTopOfGravity) {
  model.inertia.gripper_inertia = 1e-3;  // heavier: its derived cap (below) is over 3 N
  make();
  enableForce();
  const Vec6 w = (Vec6() << 2.0, -1.0, 1.5, 0.05, -0.02, 0.03).finished();
  post(1, w, 1.5);  // a gripper force [N]
  run(5);           // the rate limit reaches it in 1 cycle for f (2 N/ms) and n (0.06 N·m/ms)
  ASSERT_TRUE(last().external.active);
  EXPECT_FALSE(last().external.rate_limited);
  const Mat6 J = finiteDifferenceJacobian(model, kHome.head<6>());
  const Vec6 expected = J.transpose() * w;
  const Vec7 got = externalPart();
  for (int i = 0; i < 6; ++i)
    EXPECT_NEAR(got(i), expected(i), 1e-6) << "joint " << i;
  EXPECT_NEAR(got(6), 1.5 * 0.03, 1e-12);  // tau_7 = F * gripper_lever (0.03 m by default)
  EXPECT_EQ(last().external.gripper_applied, 1.5);
  EXPECT_EQ(last().external.applied, w);
  EXPECT_EQ(last().external.accepted, 1u);
  EXPECT_EQ(last().saturated_mask, 0);
}

TEST_F(ExternalFixture, NothingIsRenderedWithForceOffAndTheCommandIsDropped) {
  make();
  engine->runCycles(3);
  post(1, Vec6::Constant(0.1));
  run(2);
  EXPECT_EQ(last().external.accepted, 1u);
  EXPECT_FALSE(last().external.active);
  EXPECT_EQ(last().external.applied, Vec6::Zero());
  EXPECT_EQ(last().tau, Vec7::Zero());
  // Force on later: the old command is gone, only gravity.
  enableForce();
  run(1);
  EXPECT_FALSE(last().external.active);
  EXPECT_TRUE(externalPart().isZero(1e-12));
}

TEST_F(ExternalFixture, CapsEveryAxis) {
  model.commands.force_rate = 1e6;
  model.commands.torque_rate = 1e6;
  model.commands.gripper_lever = 0.05;
  model.inertia.gripper_inertia = 1e-3;  // heavier: its derived cap (below) is over 3 N
  make();
  enableForce();
  post(1, (Vec6() << 50.0, -50.0, 3.0, 1.0, -1.0, 0.1).finished(), -10.0);
  run(1);
  const Vec6 want = (Vec6() << 10.0, -10.0, 3.0, 0.3, -0.3, 0.1).finished();
  EXPECT_EQ(last().external.applied, want);
  EXPECT_EQ(last().external.gripper_demanded, -10.0);
  EXPECT_EQ(last().external.gripper_applied, -3.0);    // the 3 N cap
  EXPECT_NEAR(externalPart()(6), -3.0 * 0.05, 1e-12);  // through the description's lever
  EXPECT_TRUE(last().external.capped);
  EXPECT_EQ(last().external.demanded(0), 50.0);
  // A non-finite axis counts as capped and renders zero.
  post(2, (Vec6() << std::nan(""), 1.0, 0.0, 0.0, 0.0, 0.0).finished());
  run(1);
  EXPECT_EQ(last().external.applied(0), 0.0);
  EXPECT_EQ(last().external.applied(1), 1.0);
}

TEST_F(ExternalFixture, LimitsTheRateOfChangePerAxis) {
  model.inertia.gripper_inertia = 1e-3;  // heavier: its derived cap (below) is over 3 N
  make();
  enableForce();
  post(1, (Vec6() << 9.0, -3.0, 0.0, 0.2, 0.0, 0.0).finished(), 2.5);
  for (int k = 1; k <= 6; ++k) {
    run(1);
    const ExternalWrenchTelemetry& e = last().external;
    EXPECT_DOUBLE_EQ(e.applied(0), std::min(2.0 * k, 9.0)) << k;  // 2000 N/s at 1 kHz
    EXPECT_DOUBLE_EQ(e.applied(1), -std::min(2.0 * k, 3.0)) << k;
    EXPECT_NEAR(e.applied(3), std::min(0.06 * k, 0.2), 1e-12) << k;      // 60 N·m/s
    EXPECT_NEAR(e.gripper_applied, std::min(2.0 * k, 2.5), 1e-12) << k;  // 2000 N/s too
    EXPECT_EQ(e.rate_limited, k < 5) << k;
  }
}

TEST_F(ExternalFixture, AStaleCommandFadesToZeroWithinTheFadeTime) {
  for (double rate : {1000.0, 4000.0}) {
    samples.clear();
    make(rate);
    enableForce();
    post(1, (Vec6() << 4.0, 0.0, -2.0, 0.0, 0.1, 0.0).finished(), 0.05);
    run(static_cast<int>(0.05 * rate));
    const ExternalCommandLimits& lim = model.commands;
    bool zeroed = false;
    double full_x = 0.0;
    for (const TelemetrySample& s : samples) {
      const ExternalWrenchTelemetry& e = s.external;
      if (e.accepted == 0) continue;  // before the command
      if (!e.active) {
        zeroed = true;
        EXPECT_EQ(e.applied, Vec6::Zero());
        continue;
      }
      EXPECT_FALSE(zeroed) << "active again after it faded";
      EXPECT_LT(e.age, lim.timeout + lim.fade) << rate;
      if (e.age <= lim.timeout) {
        EXPECT_FALSE(e.fading);
        full_x = e.applied(0);
      } else {
        EXPECT_TRUE(e.fading);
        const double scale = 1.0 - (e.age - lim.timeout) / lim.fade;
        EXPECT_NEAR(e.applied(0), full_x * scale, 1e-9) << e.age;
      }
    }
    EXPECT_EQ(full_x, 4.0);
    EXPECT_TRUE(zeroed);
    EXPECT_EQ(last().external.timeouts, 1u);
    EXPECT_TRUE(externalPart().isZero(1e-12));
    // The first cycle at zero is no later than timeout + fade after the command was taken.
    std::size_t first_zero = 0;
    while (samples[first_zero].external.active || samples[first_zero].external.accepted == 0)
      ++first_zero;
    std::size_t taken = 0;
    while (samples[taken].external.accepted == 0)
      ++taken;
    EXPECT_LE(static_cast<double>(first_zero - taken) / rate, lim.timeout + lim.fade + 1e-9);
    engine.reset();
  }
}

TEST_F(ExternalFixture, DropsDuplicateAndOlderSequenceNumbersOfTheSameSender) {
  make();
  enableForce();
  post(5, Vec6::Constant(0.1));
  run(1);
  post(5, Vec6::Constant(0.2));
  run(1);
  post(3, Vec6::Constant(0.3));
  run(1);
  EXPECT_EQ(last().external.seq, 5u);
  EXPECT_EQ(last().external.stale, 2u);
  EXPECT_EQ(last().external.accepted, 1u);
  EXPECT_EQ(last().external.demanded(0), 0.1);
  post(1, Vec6::Constant(0.05), 0.0, 2);  // a new sender starts its own sequence
  run(1);
  EXPECT_EQ(last().external.sender, 2u);
  EXPECT_EQ(last().external.accepted, 2u);
  EXPECT_TRUE(last().external.fresh);
  run(1);
  EXPECT_FALSE(last().external.fresh);
}

// EngineStatus carries the command counters of the last cycle, equal to its telemetry's, so a
// report needs no telemetry: taken, dropped by seq, timeouts, and whether one is held.
TEST_F(ExternalFixture, StatusCountsCommandsAsTheTelemetryDoes) {
  make();
  EngineStatus st = engine->status();
  EXPECT_EQ(st.external_accepted, 0u);
  EXPECT_EQ(st.external_stale, 0u);
  EXPECT_EQ(st.external_timeouts, 0u);
  EXPECT_FALSE(st.external_active);
  enableForce();
  post(1, Vec6::Constant(0.1));
  run(1);
  post(2, Vec6::Constant(0.1));
  run(1);
  post(2, Vec6::Constant(0.2));  // duplicate: the engine drops it
  run(1);
  post(1, Vec6::Constant(0.2));  // older: dropped too
  run(1);
  st = engine->status();
  EXPECT_EQ(st.external_accepted, 2u);
  EXPECT_EQ(st.external_stale, 2u);
  EXPECT_EQ(st.external_timeouts, 0u);
  EXPECT_TRUE(st.external_active);
  EXPECT_EQ(st.external_accepted, last().external.accepted);
  EXPECT_EQ(st.external_stale, last().external.stale);
  // Silence: the held command times out (20 ms) and fades (10 ms) to nothing.
  const ExternalCommandLimits& lim = model.commands;
  const int quiet = static_cast<int>(std::ceil((lim.timeout + lim.fade) * 1000.0)) + 2;
  run(quiet);
  st = engine->status();
  EXPECT_FALSE(last().external.active);
  EXPECT_FALSE(st.external_active);
  EXPECT_EQ(st.external_timeouts, 1u);
  EXPECT_EQ(st.external_timeouts, last().external.timeouts);
  // A new command is held again.
  post(3, Vec6::Constant(0.1));
  run(1);
  st = engine->status();
  EXPECT_TRUE(st.external_active);
  EXPECT_EQ(st.external_accepted, 3u);
}

TEST_F(ExternalFixture, EmergencyStopAndFaultsWinAndDropTheCommand) {
  make();
  enableForce();
  post(1, (Vec6() << 2.0, 0.0, 0.0, 0.0, 0.0, 0.0).finished());
  run(2);
  ASSERT_EQ(last().external.applied(0), 2.0);
  ASSERT_TRUE(engine->emergencyStop().posted());
  post(2, (Vec6() << 2.0, 0.0, 0.0, 0.0, 0.0, 0.0).finished());
  run(1);
  EXPECT_EQ(last().state, DeviceState::Fault);
  EXPECT_EQ(last().tau, Vec7::Zero());
  EXPECT_FALSE(last().external.active);
  EXPECT_EQ(last().external.applied, Vec6::Zero());
  // Commands keep coming while in fault: nothing rendered.
  post(3, Vec6::Constant(1.0));
  run(1);
  EXPECT_EQ(last().tau, Vec7::Zero());
  EXPECT_FALSE(last().external.active);

  // A write failure (a device fault) in a cycle carrying the wrench: zero as well.
  samples.clear();
  make();
  enableForce();
  post(1, (Vec6() << 2.0, 0.0, 0.0, 0.0, 0.0, 0.0).finished());
  run(1);
  script.fail_write = true;
  post(2, (Vec6() << 2.0, 0.0, 0.0, 0.0, 0.0, 0.0).finished());
  run(1);
  EXPECT_EQ(last().state, DeviceState::Fault);
  EXPECT_EQ(last().tau, Vec7::Zero());
  EXPECT_FALSE(last().external.active);
}

TEST_F(ExternalFixture, TheJointClampStillApplies) {
  model.commands.force_cap = Vec3::Constant(1000.0);
  model.commands.force_rate = 1e6;
  make();
  enableForce();
  post(1, (Vec6() << 400.0, 400.0, 400.0, 0.0, 0.0, 0.0).finished());
  run(1);
  EXPECT_NE(last().saturated_mask, 0);
  for (int i = 0; i < 7; ++i)
    EXPECT_LE(std::abs(last().tau(i)), model.motors.torque_limit(i) + 1e-12) << i;
}

TEST_F(ExternalFixture, CyclesWithCommandsAllocateNothing) {
  make();
  enableForce();
  for (int k = 1; k <= 50; ++k) {
    post(static_cast<std::uint64_t>(k), Vec6::Constant(0.01 * k), 0.001 * k);
    test::AllocationGuard guard;
    engine->runCycles(1);
    EXPECT_EQ(guard.count(), 0) << k;
  }
  {
    test::AllocationGuard guard;
    engine->runCycles(40);  // through the timeout and the fade
    EXPECT_EQ(guard.count(), 0);
  }
}

TEST(ExternalWrenchShaper, AFreshCommandDuringAFadeTakesOverFromTheFadedValue) {
  ExternalCommandLimits lim;
  ExternalWrenchShaper s(lim, 1e-3);
  ExternalWrenchCommand c;
  c.sender = 1;
  c.seq = 1;
  c.wrench(2) = 6.0;
  ASSERT_TRUE(s.accept(c, 0.0));
  Vec6 w;
  double g = 0.0;
  for (int k = 0; k < 25; ++k)
    s.step(true, w, g);  // 3 ramp cycles, 21 at 6 N, then fading
  ASSERT_TRUE(s.state().fading);
  const double faded = w(2);
  EXPECT_LT(faded, 6.0);
  c.seq = 2;
  c.wrench(2) = 6.0;
  ASSERT_TRUE(s.accept(c, 0.0));
  s.step(true, w, g);
  EXPECT_FALSE(s.state().fading);
  EXPECT_NEAR(w(2), std::min(6.0, faded + 2.0), 1e-12);
  // A command received long ago starts out fading, and one older than timeout + fade is zero.
  c.seq = 3;
  ASSERT_TRUE(s.accept(c, lim.timeout + lim.fade));
  s.step(true, w, g);
  EXPECT_EQ(w, Vec6::Zero());
  EXPECT_FALSE(s.state().active);
}

}  // namespace
}  // namespace hapticon::core

namespace hapticon::core {
namespace {

TEST(GripperCap, TheEngineRendersNoMoreThanTheGrippersDerivedCap) {
  // The reference gripper (2e-5 kg·m², 30 deg, 0.03 m, 30 rad/s): 3 N asked, 0.29 N rendered.
  DeviceModel m;
  const double cap = safeGripperForce(m, 30.0);
  EXPECT_NEAR(cap, 2e-5 * 900.0 / (4.0 * 0.03 * degToRad(30.0)), 1e-12);
  ScriptedDevice::Script script;
  script.q = kHome;
  Engine engine(m, std::make_unique<ScriptedDevice>(1000.0, &script),
                std::make_unique<DifferenceEstimator>(1000.0), EngineOptions{});
  auto sub = engine.subscribe();
  engine.connect();
  ASSERT_TRUE(engine.enableForce(true).posted());
  engine.runCycles(3);
  ExternalWrenchCommand c;
  c.sender = 1;
  c.seq = 1;
  c.gripper_force = 3.0;
  engine.postExternalWrench(c);
  engine.runCycles(5);
  TelemetrySample s, last;
  while (sub->pop(s))
    last = s;
  EXPECT_TRUE(last.external.capped);
  EXPECT_NEAR(last.external.gripper_applied, cap, 1e-12);
}

TEST(SpeedGovernor, ScalesOnlyWhatPushesAlongTheMotionAndOnlyAboveAThirdOfItsSpeed) {
  const Vec7 limit = Vec7::Constant(30.0);  // governed from 1 rad/s, nothing left at 3 rad/s
  const Mat6 J = Mat6::Identity();          // tau = w, joint by joint
  auto govern = [&](const Vec7& qd, const Vec6& w0, double g0) {
    Vec6 w = w0;
    double g = g0;
    governExternalCommand(J, qd, limit, w, g);
    return std::make_pair(w, g);
  };
  const Vec6 w = (Vec6() << 1.0, -2.0, 0.5, 0.1, -0.1, 0.2).finished();
  // At rest and below 1 rad/s: whole.
  EXPECT_EQ(govern(Vec7::Zero(), w, 0.05).first, w);
  EXPECT_EQ(govern(Vec7::Constant(0.9), w, 0.05).second, 0.05);
  // Joint 2 at -2 rad/s, pushed along (-2 N·m): (3 - 2) / (3 - 1) = 1/2 for the whole wrench.
  Vec7 qd = Vec7::Zero();
  qd(1) = -2.0;
  EXPECT_TRUE(govern(qd, w, 0.0).first.isApprox(0.5 * w, 1e-15));
  // The same speed against the push: whole.
  qd(1) = 2.0;
  EXPECT_EQ(govern(qd, w, 0.0).first, w);
  // At 3 rad/s and beyond along the push: nothing; the gripper by its own rate.
  qd(1) = -3.5;
  EXPECT_TRUE(govern(qd, w, 0.0).first.isZero());
  Vec7 g = Vec7::Zero();
  g(6) = 2.5;
  EXPECT_NEAR(govern(g, Vec6::Zero(), 0.04).second, 0.04 * 0.25, 1e-15);
  EXPECT_EQ(govern(g, Vec6::Zero(), -0.04).second, -0.04);
}

}  // namespace
}  // namespace hapticon::core
