// SPDX-License-Identifier: MIT
// Engine tests with a scripted device and test estimators, in stepped mode (deterministic: no
// wall-clock timing is asserted anywhere).

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <thread>

#include "alloc_guard.hpp"
#include "engine_test_support.hpp"
#include "hapticon/core/model/dynamics.hpp"
#include "hapticon/core/engine/engine.hpp"
#include "hapticon/core/model/kinematics.hpp"

namespace hapticon::core {
namespace {

using test::DifferenceEstimator;
using test::FixedEstimator;
using test::ScriptedDevice;

const Vec7 kHome = (Vec7() << 0.35, 0.35, 0.35, 0.0, 0.0, 0.0, 0.26).finished();

Vec7 gravityTorque(const DeviceModel& m, const Vec7& q) {
  Vec6 G;
  EXPECT_EQ(computeGravity(m, q.head<6>(), G), KinStatus::Ok);
  Vec7 tau = Vec7::Zero();
  tau.head<6>() = G - springTorques(m, q.head<6>());
  return tau;
}

struct EngineFixture : ::testing::Test {
  DeviceModel model;  // the reference device
  ScriptedDevice::Script script;
  ScriptedDevice* dev = nullptr;
  DifferenceEstimator* est = nullptr;
  int deleted = 0;
  std::unique_ptr<Engine> engine;

  void make(EngineOptions o = {}) {
    script.q = kHome;
    auto d = std::make_unique<ScriptedDevice>(o.rate_hz, &script);
    dev = d.get();
    auto e = std::make_unique<DifferenceEstimator>(o.rate_hz, &deleted);
    est = e.get();
    engine = std::make_unique<Engine>(model, std::move(d), std::move(e), o);
    engine->connect();
  }
  // Runs one cycle so the command is applied, and returns its ack.
  CommandAck apply(const CommandTicket& t) {
    EXPECT_TRUE(t.posted()) << t.error;
    engine->runCycles(1);
    const auto ack = engine->commandResult(t.seq);
    EXPECT_TRUE(ack.has_value());
    return ack.value_or(CommandAck{});
  }
  const Vec7& lastTau() const { return dev->writes.back().tau; }
  void enableForce() {
    const CommandAck a = apply(engine->enableForce(true));
    ASSERT_TRUE(a.ok) << a.text();
  }
  FaultInfo lastFault() {
    const auto f = engine->faults();
    return f.empty() ? FaultInfo{} : f.back();
  }
};

TEST_F(EngineFixture, RefusesRatesOutsideTheRangeAndMismatchedDevices) {
  for (double rate : {0.0, 50.0, 99.0, 4001.0, 10000.0, std::nan("")}) {
    EngineOptions o;
    o.rate_hz = rate;
    auto d = std::make_unique<ScriptedDevice>(rate, &script);
    try {
      Engine e(model, std::move(d), std::make_unique<DifferenceEstimator>(1000.0), o);
      ADD_FAILURE() << "rate " << rate << " accepted";
    } catch (const std::invalid_argument& ex) {
      EXPECT_NE(std::string(ex.what()).find("out of range (expected 100 to 4000 Hz)"),
                std::string::npos)
          << ex.what();
    }
  }
  EngineOptions o;
  o.rate_hz = 2000.0;
  try {
    Engine e(model, std::make_unique<ScriptedDevice>(1000.0, &script),
             std::make_unique<DifferenceEstimator>(2000.0), o);
    ADD_FAILURE() << "mismatched rates accepted";
  } catch (const std::invalid_argument& ex) {
    EXPECT_NE(std::string(ex.what()).find("expected equal rates"), std::string::npos);
  }
  EXPECT_THROW(Engine(model, std::make_unique<ScriptedDevice>(1000.0, &script), nullptr),
               std::invalid_argument);
  EngineOptions fr;
  fr.free_run = true;
  EXPECT_THROW(Engine(model, std::make_unique<ScriptedDevice>(1000.0, &script, false),
                      std::make_unique<DifferenceEstimator>(1000.0), fr),
               std::invalid_argument);
  for (double rate : {100.0, 1000.0, 4000.0}) {
    EngineOptions ok;
    ok.rate_hz = rate;
    EXPECT_NO_THROW(Engine(model, std::make_unique<ScriptedDevice>(rate, &script),
                           std::make_unique<DifferenceEstimator>(rate), ok));
  }
}

TEST_F(EngineFixture, ConnectEnablesDrivesAndRunCyclesNeedsAConnection) {
  script.q = kHome;
  auto d = std::make_unique<ScriptedDevice>(1000.0, &script);
  dev = d.get();
  Engine e(model, std::move(d), std::make_unique<DifferenceEstimator>(1000.0));
  EXPECT_THROW(e.runCycles(1), std::runtime_error);
  EXPECT_THROW(e.start(), std::runtime_error);
  e.connect();
  EXPECT_EQ(e.status().state, DeviceState::Enabled);
  EXPECT_EQ(dev->configures, 1);
  EXPECT_EQ(dev->activates, 1);
  e.disconnect();
  EXPECT_EQ(e.status().state, DeviceState::Disconnected);
  EXPECT_EQ(dev->shutdowns, 1);
}

TEST_F(EngineFixture, ZeroTorqueUntilTheOperatorEnablesForce) {
  make();
  engine->runCycles(5);
  ASSERT_EQ(dev->writes.size(), 5u);
  for (const auto& w : dev->writes)
    EXPECT_EQ(w.tau, Vec7::Zero());

  enableForce();
  const Vec7 expected = gravityTorque(model, kHome);
  ASSERT_GT(expected.norm(), 1e-3);  // gravity is visible at the home pose
  EXPECT_TRUE(lastTau().isApprox(expected, 1e-12)) << lastTau().transpose();
  EXPECT_TRUE(engine->status().force_enabled);

  // The estimator sees the torque written in the previous cycle.
  engine->runCycles(1);
  EXPECT_TRUE(est->last_tau.isApprox(expected, 1e-12));

  EXPECT_TRUE(apply(engine->enableForce(false)).ok);
  EXPECT_EQ(lastTau(), Vec7::Zero());
}

TEST_F(EngineFixture, TorquesAreClampedToTheMotorLimits) {
  EngineOptions o;
  o.control.spring_mode = SpringMode::Joint;
  o.control.joint_setpoint = kHome;
  o.control.joint_setpoint(0) += 1.0;
  o.control.joint_stiffness = Vec7::Constant(50.0);
  make(o);
  enableForce();
  EXPECT_DOUBLE_EQ(lastTau()(0), model.motors.torque_limit(0));
  EXPECT_EQ(engine->status().state, DeviceState::Enabled);
}

// --- Safety: each fault injected, torque zero in that very cycle and after. ----------------

TEST_F(EngineFixture, NanTripsInTheSameCycleAndResetWaitsForTheCause) {
  make();
  enableForce();
  engine->runCycles(3);
  ASSERT_GT(lastTau().norm(), 1e-3);
  script.q(2) = std::numeric_limits<double>::quiet_NaN();
  engine->runCycles(1);
  EXPECT_EQ(dev->writes.back().read_index, dev->reads);  // written in this very cycle
  EXPECT_EQ(lastTau(), Vec7::Zero());
  EXPECT_EQ(engine->status().state, DeviceState::Fault);
  const FaultInfo f = lastFault();
  EXPECT_EQ(f.code, FaultCode::NonFinite);
  EXPECT_EQ(f.joint, 2);
  EXPECT_TRUE(std::isnan(f.value));
  EXPECT_EQ(engine->status().fault, FaultCode::NonFinite);

  engine->runCycles(3);
  EXPECT_EQ(lastTau(), Vec7::Zero());
  EXPECT_FALSE(apply(engine->enableForce(true)).ok);  // refused in fault

  const CommandAck refused = apply(engine->resetFault());
  EXPECT_FALSE(refused.ok);
  EXPECT_EQ(refused.cause.code, FaultCode::NonFinite);
  EXPECT_EQ(refused.cause.joint, 2);
  EXPECT_NE(refused.text().find("cause persists"), std::string_view::npos);
  EXPECT_EQ(engine->status().state, DeviceState::Fault);

  script.q(2) = kHome(2);
  engine->runCycles(1);
  const CommandAck accepted = apply(engine->resetFault());
  EXPECT_TRUE(accepted.ok) << accepted.text();
  EXPECT_EQ(engine->status().state, DeviceState::Enabled);
  EXPECT_EQ(engine->status().fault, FaultCode::None);
  EXPECT_EQ(lastTau(), Vec7::Zero());  // force stays off after a reset
  enableForce();
  EXPECT_TRUE(lastTau().isApprox(gravityTorque(model, kHome), 1e-12));
}

TEST_F(EngineFixture, InfTrips) {
  make();
  enableForce();
  script.q(5) = -std::numeric_limits<double>::infinity();
  engine->runCycles(1);
  EXPECT_EQ(lastTau(), Vec7::Zero());
  EXPECT_EQ(lastFault().code, FaultCode::NonFinite);
  EXPECT_EQ(lastFault().joint, 5);
  EXPECT_FALSE(apply(engine->resetFault()).ok);
  script.q(5) = kHome(5);
  engine->runCycles(1);
  EXPECT_TRUE(apply(engine->resetFault()).ok);
}

TEST_F(EngineFixture, JumpTripsAndClearsOnceTheSignalIsSteady) {
  EngineOptions o;
  o.safety.jump_threshold = 0.2;
  make(o);
  enableForce();
  engine->runCycles(2);
  script.q(1) -= 0.5;
  engine->runCycles(1);
  EXPECT_EQ(lastTau(), Vec7::Zero());
  const FaultInfo f = lastFault();
  EXPECT_EQ(f.code, FaultCode::Jump);
  EXPECT_EQ(f.joint, 1);
  EXPECT_NEAR(f.value, 0.5, 1e-12);
  EXPECT_DOUBLE_EQ(f.limit, 0.2);
  // The next cycle still sees the cause of the last one.
  EXPECT_FALSE(apply(engine->resetFault()).ok);
  engine->runCycles(3);  // steady at the new value: the velocity transient passes
  EXPECT_TRUE(apply(engine->resetFault()).ok);
  EXPECT_EQ(engine->status().state, DeviceState::Enabled);
}

TEST_F(EngineFixture, StaleSamplesTripAfterTheWatchdogCount) {
  make();
  enableForce();
  script.freeze_time = true;
  engine->runCycles(2);  // two stale samples: still driving
  EXPECT_GT(lastTau().norm(), 1e-3);
  EXPECT_EQ(engine->status().state, DeviceState::Enabled);
  engine->runCycles(1);  // the third trips
  EXPECT_EQ(lastTau(), Vec7::Zero());
  EXPECT_EQ(lastFault().code, FaultCode::StaleSample);
  EXPECT_EQ(lastFault().value, 3.0);
  EXPECT_FALSE(apply(engine->resetFault()).ok);
  script.freeze_time = false;
  engine->runCycles(1);
  EXPECT_TRUE(apply(engine->resetFault()).ok);
}

TEST_F(EngineFixture, MissingSamplesTripAfterTheWatchdogCount) {
  make();
  enableForce();
  const std::size_t writes_before = dev->writes.size();
  script.read_status = IoStatus::NoData;
  engine->runCycles(2);
  ASSERT_EQ(dev->writes.size(), writes_before + 2);
  EXPECT_GT(lastTau().norm(), 1e-3);  // held estimate, still driving
  engine->runCycles(1);
  EXPECT_EQ(lastTau(), Vec7::Zero());
  EXPECT_EQ(lastFault().code, FaultCode::MissingSample);
  engine->runCycles(2);
  EXPECT_EQ(lastTau(), Vec7::Zero());
  EXPECT_FALSE(apply(engine->resetFault()).ok);
  script.read_status = IoStatus::Ok;
  engine->runCycles(1);
  EXPECT_TRUE(apply(engine->resetFault()).ok);
}

TEST_F(EngineFixture, JointLimitTripsWithItsMarginAndResetWaitsUntilInside) {
  make();
  enableForce();
  const double trip_at = model.limits.upper(0) + engine->options().safety.joint_limit_margin;
  int cycles = 0;
  while (engine->status().state == DeviceState::Enabled && cycles < 400) {
    script.q(0) += 0.01;  // 10 rad/s: under the velocity limit
    engine->runCycles(1);
    ++cycles;
    if (engine->status().state == DeviceState::Enabled) {
      EXPECT_LE(script.q(0), trip_at);
      EXPECT_GT(lastTau().norm(), 1e-3);
    }
  }
  ASSERT_EQ(engine->status().state, DeviceState::Fault);
  EXPECT_GT(script.q(0), trip_at);
  EXPECT_LT(script.q(0), trip_at + 0.01 + 1e-12);
  EXPECT_EQ(lastTau(), Vec7::Zero());
  EXPECT_EQ(lastFault().code, FaultCode::JointLimit);
  EXPECT_EQ(lastFault().joint, 0);
  EXPECT_DOUBLE_EQ(lastFault().limit, trip_at);
  EXPECT_FALSE(apply(engine->resetFault()).ok);
  while (script.q(0) > model.limits.upper(0)) {
    script.q(0) -= 0.01;
    engine->runCycles(1);
    EXPECT_EQ(lastTau(), Vec7::Zero());
  }
  engine->runCycles(1);
  EXPECT_TRUE(apply(engine->resetFault()).ok);
}

TEST_F(EngineFixture, VelocityTrips) {
  make();
  enableForce();
  script.q(3) += 0.04;  // 40 rad/s from the difference estimator (limit 30)
  engine->runCycles(1);
  EXPECT_EQ(lastTau(), Vec7::Zero());
  EXPECT_EQ(lastFault().code, FaultCode::Velocity);
  EXPECT_EQ(lastFault().joint, 3);
  EXPECT_NEAR(lastFault().value, 40.0, 1e-9);
  EXPECT_FALSE(apply(engine->resetFault()).ok);  // still moving in that cycle
  engine->runCycles(1);
  EXPECT_TRUE(apply(engine->resetFault()).ok);
}

TEST_F(EngineFixture, TorqueOverTheLimitTripsWhenNotSaturated) {
  EngineOptions o;
  o.control.saturate = false;
  make(o);
  enableForce();
  ControlParams p = o.control;
  p.spring_mode = SpringMode::Joint;
  p.joint_setpoint = kHome;
  p.joint_setpoint(0) += 1.0;
  p.joint_stiffness(0) = 50.0;  // 50 N·m demanded, limit 2 N·m
  EXPECT_TRUE(apply(engine->setControlParams(p)).ok);
  EXPECT_EQ(lastTau(), Vec7::Zero());
  EXPECT_EQ(lastFault().code, FaultCode::Torque);
  EXPECT_EQ(lastFault().joint, 0);
  EXPECT_NEAR(lastFault().value, 50.0 + gravityTorque(model, kHome)(0), 1e-9);
  // The trip cycle's violation refuses a reset applied just after it; with force output off
  // the demand no longer reaches the check, so the next cycle is clear and the reset works.
  const CommandAck refused = apply(engine->resetFault());
  EXPECT_FALSE(refused.ok);
  EXPECT_EQ(refused.cause.code, FaultCode::Torque);
  EXPECT_TRUE(apply(engine->resetFault()).ok);
}

TEST_F(EngineFixture, EmergencyStopZeroesTorqueAtOnceAndNeedsAReset) {
  make();
  enableForce();
  EXPECT_GT(lastTau().norm(), 1e-3);
  const CommandAck a = apply(engine->emergencyStop());
  EXPECT_TRUE(a.ok);
  EXPECT_EQ(lastTau(), Vec7::Zero());
  EXPECT_EQ(engine->status().state, DeviceState::Fault);
  EXPECT_EQ(lastFault().code, FaultCode::EStop);
  engine->runCycles(5);
  EXPECT_EQ(lastTau(), Vec7::Zero());
  EXPECT_EQ(engine->status().state, DeviceState::Fault);
  EXPECT_TRUE(apply(engine->resetFault()).ok);
  EXPECT_EQ(engine->status().state, DeviceState::Enabled);
  EXPECT_EQ(engine->status().fault_count, 1u);
}

TEST_F(EngineFixture, DeviceWriteFailureTrips) {
  make();
  enableForce();
  script.fail_write = true;
  engine->runCycles(1);
  EXPECT_EQ(engine->status().state, DeviceState::Fault);
  EXPECT_EQ(lastFault().code, FaultCode::DeviceError);
  EXPECT_STREQ(lastFault().text, "scripted: write failed");
}

TEST_F(EngineFixture, DrivesCanBeDisabledAndEnabledThroughTheMailbox) {
  make();
  enableForce();
  const std::size_t before = dev->writes.size();
  EXPECT_TRUE(apply(engine->enableDrives(false)).ok);
  EXPECT_EQ(engine->status().state, DeviceState::Configured);
  EXPECT_FALSE(engine->status().force_enabled);
  EXPECT_EQ(dev->writes.size(), before + 1);  // the zero written when disabling
  EXPECT_EQ(lastTau(), Vec7::Zero());
  EXPECT_EQ(dev->deactivates, 1);
  engine->runCycles(3);
  EXPECT_EQ(dev->writes.size(), before + 1);  // nothing written while disabled
  EXPECT_TRUE(apply(engine->enableDrives(true)).ok);
  EXPECT_EQ(engine->status().state, DeviceState::Enabled);
}

// --- Mailbox. -----------------------------------------------------------------------------

TEST_F(EngineFixture, InvalidCommandsAreRefusedBeforePosting) {
  make();
  ControlParams p;
  p.wall_normal = Vec3(0.0, 0.0, 2.0);
  CommandTicket t = engine->setControlParams(p);
  EXPECT_FALSE(t.posted());
  EXPECT_NE(t.error.find("wall_normal must be a unit vector"), std::string::npos);
  SafetyLimits s;
  s.watchdog_cycles = 0;
  t = engine->setSafetyLimits(s);
  EXPECT_FALSE(t.posted());
  EXPECT_NE(t.error.find("watchdog_cycles"), std::string::npos);

  t = engine->setEstimatorParameter(-1, "gian", 1.0);
  EXPECT_FALSE(t.posted());
  EXPECT_NE(t.error.find("no parameter 'gian' (known: gain)"), std::string::npos) << t.error;
  t = engine->setEstimatorParameter(-1, "gain", 20.0);
  EXPECT_FALSE(t.posted());
  EXPECT_NE(t.error.find("out of range (expected 0.1"), std::string::npos) << t.error;
  t = engine->setEstimatorParameter(-1, "gain", std::nan(""));
  EXPECT_FALSE(t.posted());
  t = engine->setEstimatorParameter(3, "gain", 1.0);
  EXPECT_FALSE(t.posted());
  EXPECT_NE(t.error.find("is empty"), std::string::npos);
  t = engine->setEstimatorParameter(8, "gain", 1.0);
  EXPECT_FALSE(t.posted());
  EXPECT_NE(t.error.find("out of range"), std::string::npos);
  EXPECT_EQ(engine->lastAppliedCommand(), 0u);
}

TEST_F(EngineFixture, EstimatorParameterIsAppliedBetweenCyclesWithAnAck) {
  make();
  const CommandTicket t = engine->setEstimatorParameter(-1, "gain", 2.5);
  ASSERT_TRUE(t.posted());
  EXPECT_FALSE(engine->commandResult(t.seq).has_value());  // pending until the next cycle
  EXPECT_DOUBLE_EQ(est->parameter("gain"), 1.0);
  const CommandAck a = apply(t);
  EXPECT_TRUE(a.ok);
  EXPECT_EQ(a.type, CommandType::SetEstimatorParameter);
  EXPECT_EQ(engine->lastAppliedCommand(), t.seq);
  EXPECT_DOUBLE_EQ(est->parameter("gain"), 2.5);
  EXPECT_EQ(engine->estimatorParameters(-1).size(), 1u);
}

TEST_F(EngineFixture, PrimaryEstimatorSwapResetsTheNewOneAndRetiresTheOld) {
  make();
  auto sub = engine->subscribe();
  engine->runCycles(3);
  int new_deleted = 0;
  auto incoming = std::make_unique<DifferenceEstimator>(1000.0, &new_deleted, "test-new");
  DifferenceEstimator* fresh = incoming.get();
  const CommandTicket t = engine->setPrimaryEstimator(std::move(incoming));
  ASSERT_TRUE(t.posted());
  EXPECT_TRUE(apply(t).ok);
  engine->status();  // the control side deletes what the worker retired
  EXPECT_EQ(deleted, 1);
  EXPECT_EQ(new_deleted, 0);
  EXPECT_EQ(fresh->resets, 1);
  EXPECT_EQ(fresh->steps, 1);
  EXPECT_DOUBLE_EQ(fresh->parameter("gain"), 1.0);

  TelemetrySample s;
  std::uint64_t old_epoch = 999, new_epoch = 999;
  int n = 0;
  while (sub->pop(s)) {
    if (n == 0) old_epoch = s.estimator_epoch;
    new_epoch = s.estimator_epoch;
    ++n;
  }
  EXPECT_EQ(n, 4);
  EXPECT_EQ(engine->estimatorTable(old_epoch).primary, "test-diff");
  EXPECT_EQ(new_epoch, t.seq);
  EXPECT_EQ(engine->estimatorTable(new_epoch).primary, "test-new");
  // Parameters now validate against the new estimator.
  EXPECT_TRUE(engine->setEstimatorParameter(-1, "gain", 3.0).posted());
  engine->runCycles(1);
  EXPECT_DOUBLE_EQ(fresh->parameter("gain"), 3.0);
  engine.reset();
  EXPECT_EQ(new_deleted, 1);
}

TEST_F(EngineFixture, ComparisonEstimatorsRunBesideThePrimary) {
  make();
  auto sub = engine->subscribe();
  const Vec7 q_fixed = Vec7::Constant(0.1);
  const CommandTicket t = engine->setComparisonEstimator(
      2, std::make_unique<FixedEstimator>(q_fixed, Vec7::Zero(), Vec7::Zero()));
  ASSERT_TRUE(t.posted());
  EXPECT_TRUE(apply(t).ok);
  TelemetrySample s;
  ASSERT_TRUE(sub->pop(s));
  EXPECT_TRUE(s.comparison[2].active);
  EXPECT_TRUE(s.comparison[2].valid);
  EXPECT_EQ(s.comparison[2].q, q_fixed);
  EXPECT_FALSE(s.comparison[0].active);
  EXPECT_EQ(s.primary.q, kHome);  // the primary still drives the outputs
  const EstimatorTable table = engine->estimatorTable(s.estimator_epoch);
  EXPECT_EQ(table.primary, "test-diff");
  EXPECT_EQ(table.comparison[2], "test-fixed");
  EXPECT_TRUE(table.comparison[0].empty());

  EXPECT_TRUE(apply(engine->setComparisonEstimator(2, nullptr)).ok);
  ASSERT_TRUE(sub->pop(s));
  EXPECT_FALSE(s.comparison[2].active);
  EXPECT_TRUE(engine->estimatorTable(s.estimator_epoch).comparison[2].empty());
  EXPECT_FALSE(engine->setComparisonEstimator(8, nullptr).posted());
}

TEST_F(EngineFixture, FullMailboxRefusesAndNothingLeaks) {
  make();
  int posted = 0;
  CommandTicket t;
  for (int i = 0; i < 100; ++i) {
    t = engine->enableForce(i % 2 == 0);
    if (!t.posted()) break;
    ++posted;
  }
  EXPECT_EQ(posted, 64);
  EXPECT_NE(t.error.find("mailbox is full"), std::string::npos);
  int lost = 0;
  EXPECT_FALSE(
      engine->setPrimaryEstimator(std::make_unique<DifferenceEstimator>(1000.0, &lost)).posted());
  EXPECT_EQ(lost, 1);    // refused estimators are destroyed, not leaked
  engine->runCycles(4);  // 16 commands per cycle
  EXPECT_TRUE(engine->enableForce(true).posted());
}

// --- Telemetry. ---------------------------------------------------------------------------

TEST_F(EngineFixture, EverySubscriberGetsEveryCycleInOrder) {
  make();
  enableForce();
  auto a = engine->subscribe();
  auto b = engine->subscribe();
  engine->runCycles(50);
  for (auto* sub : {a.get(), b.get()}) {
    TelemetrySample s;
    std::uint64_t expected_cycle = 1;  // cycle 0 applied the force command before subscribing
    int n = 0;
    while (sub->pop(s)) {
      EXPECT_EQ(s.cycle, expected_cycle++);
      EXPECT_NEAR(s.t, 1e-3 * static_cast<double>(s.cycle), 1e-12);
      EXPECT_EQ(s.q_meas, kHome);
      EXPECT_TRUE(s.measurement_usable);
      EXPECT_TRUE(s.force_enabled);
      EXPECT_EQ(s.state, DeviceState::Enabled);
      EXPECT_TRUE(s.tau.isApprox(gravityTorque(model, kHome), 1e-12));
      EXPECT_FALSE(s.has_truth);
      ++n;
    }
    EXPECT_EQ(n, 50);
    EXPECT_EQ(sub->dropped(), 0u);
  }
}

TEST_F(EngineFixture, ASlowSubscriberLosesAndCountsOnlyItsOwnSamples) {
  make();
  auto slow = engine->subscribe();
  auto fast = engine->subscribe();
  const std::uint64_t cycles = kTelemetryRingCapacity + 10;
  std::uint64_t fast_got = 0;
  for (std::uint64_t i = 0; i < cycles; ++i) {
    engine->runCycles(1);
    fast_got += fast->drain([](const TelemetrySample&) {});
  }
  EXPECT_EQ(fast_got, cycles);
  EXPECT_EQ(fast->dropped(), 0u);
  EXPECT_EQ(slow->dropped(), 10u);
  EXPECT_EQ(slow->queued(), kTelemetryRingCapacity);
  TelemetrySample s;
  ASSERT_TRUE(slow->pop(s));
  EXPECT_EQ(s.cycle, 0u);  // the oldest are kept, the newest dropped
}

TEST_F(EngineFixture, SubscriberSlotsAreLimitedAndReusable) {
  make();
  std::vector<std::unique_ptr<TelemetrySubscription>> subs;
  for (int i = 0; i < kMaxTelemetrySubscribers; ++i) {
    subs.push_back(engine->subscribe());
    ASSERT_NE(subs.back(), nullptr);
  }
  EXPECT_EQ(engine->subscribe(), nullptr);
  subs.erase(subs.begin());
  EXPECT_NE(engine->subscribe(), nullptr);
}

TEST_F(EngineFixture, HandleTwistAndAccelerationMatchFiniteDifferences) {
  const Vec7 q = kHome;
  const Vec7 qd = (Vec7() << 0.3, -0.2, 0.1, 0.5, -0.4, 0.6, 0.0).finished();
  const Vec7 qdd = (Vec7() << -1.0, 2.0, 0.5, 1.5, -2.0, 1.0, 0.0).finished();
  script.q = q;
  auto d = std::make_unique<ScriptedDevice>(1000.0, &script);
  Engine e(model, std::move(d), std::make_unique<FixedEstimator>(q, qd, qdd));
  e.connect();
  auto sub = e.subscribe();
  e.runCycles(1);
  TelemetrySample s;
  ASSERT_TRUE(sub->pop(s));
  ASSERT_TRUE(s.handle_valid);

  // Independent: the handle point along q(t) = q + qd t + qdd t²/2, by central differences.
  const auto pose = [&](double t) {
    const Vec7 qt = q + qd * t + 0.5 * qdd * t * t;
    HandlePose p;
    EXPECT_EQ(handleForward(model, qt.head<6>(), p), KinStatus::Ok);
    return p;
  };
  const double h = 1e-4;
  const HandlePose p0 = pose(0.0), pp = pose(h), pm = pose(-h);
  const Vec3 v_fd = (pp.position - pm.position) / (2.0 * h);
  const Vec3 a_fd = (pp.position - 2.0 * p0.position + pm.position) / (h * h);
  EXPECT_TRUE(s.handle_position.isApprox(p0.position, 1e-12));
  EXPECT_TRUE(s.handle_rotation.isApprox(p0.rotation, 1e-12));
  EXPECT_LT((s.handle_twist.head<3>() - v_fd).norm(), 1e-6 * (1.0 + v_fd.norm()));
  EXPECT_LT((s.handle_accel.head<3>() - a_fd).norm(), 1e-4 * (1.0 + a_fd.norm()))
      << s.handle_accel.head<3>().transpose() << " vs " << a_fd.transpose();
  // Angular velocity: skew(omega) = R_dot R^T.
  const Mat3 W = (pp.rotation - pm.rotation) / (2.0 * h) * p0.rotation.transpose();
  const Vec3 w_fd(W(2, 1), W(0, 2), W(1, 0));
  EXPECT_LT((s.handle_twist.tail<3>() - w_fd).norm(), 1e-6 * (1.0 + w_fd.norm()));
  // Angular acceleration: derivative of omega(t) by central differences of omega.
  const auto omega = [&](double t) {
    const HandlePose a = pose(t + h), b = pose(t - h), c = pose(t);
    const Mat3 Wt = (a.rotation - b.rotation) / (2.0 * h) * c.rotation.transpose();
    return Vec3(Wt(2, 1), Wt(0, 2), Wt(1, 0));
  };
  const double H = 1e-3;
  const Vec3 alpha_fd = (omega(H) - omega(-H)) / (2.0 * H);
  EXPECT_LT((s.handle_accel.tail<3>() - alpha_fd).norm(), 1e-3 * (1.0 + alpha_fd.norm()))
      << s.handle_accel.tail<3>().transpose() << " vs " << alpha_fd.transpose();
}

// --- Threads. -----------------------------------------------------------------------------

TEST_F(EngineFixture, FreeRunThreadRunsExactlyMaxCycles) {
  EngineOptions o;
  o.free_run = true;
  o.max_cycles = 300;
  o.lock_memory = false;
  make(o);
  auto sub = engine->subscribe();
  engine->start();
  EXPECT_TRUE(engine->wait());
  const EngineStatus s = engine->status();
  EXPECT_FALSE(s.running);
  EXPECT_EQ(s.cycles, 300u);
  EXPECT_EQ(s.missed_deadlines, 0u);
  EXPECT_NEAR(s.sim_time, 299e-3, 1e-9);
  EXPECT_EQ(s.compute_us.count, 300u);
  EXPECT_NE(s.scheduler.find("free run"), std::string::npos);
  std::uint64_t n = 0, expected = 0;
  TelemetrySample t;
  while (sub->pop(t)) {
    EXPECT_EQ(t.cycle, expected++);
    ++n;
  }
  EXPECT_EQ(n, 300u);
}

TEST_F(EngineFixture, RealTimeThreadReportsItsSchedulerAndStopsOnRequest) {
  EngineOptions o;
  o.lock_memory = false;
  make(o);
  engine->start();
  EXPECT_THROW(engine->start(), std::runtime_error);
  EXPECT_THROW(engine->runCycles(1), std::runtime_error);
  EXPECT_FALSE(engine->wait());  // unbounded: wait() does not block
  // A command round trip while running.
  const CommandTicket t = engine->enableForce(true);
  ASSERT_TRUE(t.posted());
  while (!engine->commandResult(t.seq))
    std::this_thread::yield();
  EXPECT_TRUE(engine->commandResult(t.seq)->ok);
  while (engine->status().cycles < 5)
    std::this_thread::yield();
  engine->stop();
  const EngineStatus s = engine->status();
  EXPECT_FALSE(s.running);
  EXPECT_GE(s.cycles, 5u);
  EXPECT_EQ(s.scheduler.rfind("SCHED_", 0), 0u) << s.scheduler;
  EXPECT_TRUE(s.force_enabled);
  const std::uint64_t cycles = s.cycles;
  engine->runCycles(2);  // stepped mode works again once stopped
  EXPECT_EQ(engine->status().cycles, cycles + 2);
}

// --- Allocation guard. --------------------------------------------------------------------

TEST_F(EngineFixture, OneCycleAllocatesNothing) {
  EngineOptions o;
  o.control.wall_enabled = true;
  o.control.wall_point = Vec3(0.0, 0.0, 0.2);
  o.control.wall_stiffness = 100.0;
  o.control.spring_mode = SpringMode::Cartesian;
  o.control.cartesian_setpoint = Vec3(0.0, 0.04, 0.25);
  o.control.cartesian_stiffness = 10.0;
  // Both paths' passivity stages on (the controller acting in a cycle under the guard is
  // EnginePassivity.* and PassivityFixture.*).
  o.control.environment_passivity.enabled = true;
  make(o);
  auto a = engine->subscribe();
  auto b = engine->subscribe();
  ASSERT_TRUE(
      engine->setComparisonEstimator(0, std::make_unique<DifferenceEstimator>(1000.0)).posted());
  enableForce();
  engine->runCycles(10);
  {
    test::AllocationGuard guard;
    engine->runCycles(1);
    EXPECT_EQ(guard.count(), 0);
  }
  // A cycle that applies mailbox commands and one that trips a fault allocate nothing either.
  ControlParams p = o.control;
  p.wall_stiffness = 200.0;
  ASSERT_TRUE(engine->setControlParams(p).posted());
  ASSERT_TRUE(engine->setEstimatorParameter(0, "gain", 2.0).posted());
  {
    test::AllocationGuard guard;
    engine->runCycles(1);
    EXPECT_EQ(guard.count(), 0);
  }
  script.q(0) = std::numeric_limits<double>::quiet_NaN();
  {
    test::AllocationGuard guard;
    engine->runCycles(1);
    EXPECT_EQ(guard.count(), 0);
  }
  EXPECT_EQ(engine->status().state, DeviceState::Fault);
  EXPECT_EQ(a->queued(), 14u);  // every cycle since subscribing, none lost
}

TEST_F(EngineFixture, OneCycleWithRealEstimatorsAllocatesNothing) {
  script.q = kHome;
  auto d = std::make_unique<ScriptedDevice>(1000.0, &script);
  dev = d.get();
  Engine e(model, std::move(d), makeEstimator("nmkf", model, 1000.0));
  e.connect();
  int slot = 0;
  for (const std::string& name : estimatorNames()) {
    if (slot == kMaxComparisonEstimators) break;
    ASSERT_TRUE(e.setComparisonEstimator(slot++, makeEstimator(name, model, 1000.0)).posted());
  }
  auto sub = e.subscribe();
  ASSERT_TRUE(e.enableForce(true).posted());
  for (int i = 0; i < 20; ++i) {
    script.q(0) = kHome(0) + 0.01 * std::sin(0.1 * i);
    e.runCycles(1);
  }
  for (int i = 0; i < 5; ++i) {
    script.q(0) = kHome(0) + 0.01 * std::sin(0.1 * (20 + i));
    test::AllocationGuard guard;
    e.runCycles(1);
    EXPECT_EQ(guard.count(), 0) << "cycle " << i;
  }
  EXPECT_EQ(e.status().state, DeviceState::Enabled);
  EXPECT_TRUE(e.status().force_enabled);
}

// An estimator whose guard restarted it reports valid = false with whatever state it holds
// (here a wild one): the engine's safety then acts on the last measurement at rest, so neither
// the estimate's position nor its velocity trips anything and the control law holds the
// measured pose; the restart count and reason reach the telemetry.
class RestartedEstimator final : public Estimator {
 public:
  std::string_view name() const override { return "test-restarted"; }
  const std::vector<ParameterInfo>& parameters() const override { return params_; }
  double parameter(std::string_view) const override { throw std::invalid_argument("none"); }
  void setParameter(std::string_view, double) override { throw std::invalid_argument("none"); }
  void reset(const Vec7&) override {}
  void step(const EstimatorInput& in, EstimatorOutput& out) override {
    out.q = in.q_meas + Vec7::Constant(2.0);  // far beyond the joint limits
    out.qd = Vec7::Constant(1e3);             // far beyond the 30 rad/s velocity limit
    out.qdd = Vec7::Constant(1e6);
    out.valid = false;
    out.restarted = true;
    out.restarts = ++restarts_;
    out.last_restart = RestartReason::Velocity;
  }

 private:
  std::uint32_t restarts_ = 0;
  std::vector<ParameterInfo> params_;
};

TEST_F(EngineFixture, InvalidEstimateFallsBackToTheMeasurementAtRest) {
  script.q = kHome;
  auto d = std::make_unique<ScriptedDevice>(1000.0, &script);
  dev = d.get();
  engine = std::make_unique<Engine>(model, std::move(d), std::make_unique<RestartedEstimator>());
  engine->connect();
  auto sub = engine->subscribe();
  enableForce();
  engine->runCycles(4);
  EXPECT_TRUE(engine->faults().empty()) << lastFault().text;
  EXPECT_TRUE(engine->status().force_enabled);
  EXPECT_TRUE(lastTau().isApprox(gravityTorque(model, kHome), 1e-12)) << lastTau().transpose();
  TelemetrySample s, last;
  int n = 0;
  while (sub->pop(s)) {
    last = s;
    ++n;
  }
  ASSERT_EQ(n, 5);
  EXPECT_FALSE(last.primary.valid);
  EXPECT_TRUE(last.primary.restarted);
  EXPECT_EQ(last.primary.restarts, 5u);
  EXPECT_EQ(last.primary.last_restart, RestartReason::Velocity);
  EXPECT_EQ(last.handle_twist, Vec6::Zero());  // no rates from an invalid estimate
}

}  // namespace
}  // namespace hapticon::core
