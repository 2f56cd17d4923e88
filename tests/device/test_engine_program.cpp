// SPDX-License-Identifier: MIT
// The engine running a TorqueProgram in place of its control law (engine/torque_program.hpp),
// and the description's encoder zeros taken off every reading, with the simulated device.

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <string>

#include "alloc_guard.hpp"
#include "hapticon/core/calibration/calibration_program.hpp"
#include "hapticon/core/engine/engine.hpp"
#include "hapticon/device/sim/sim_device.hpp"

namespace hapticon::device {
namespace {

using core::DeviceState;
using core::Engine;
using core::ProgramInput;
using core::ProgramState;
using core::TelemetrySample;
using core::Vec7;

// Commands a fixed torque for `cycles` cycles, then finishes; counts its calls.
class ConstantProgram final : public core::TorqueProgram {
 public:
  ConstantProgram(Vec7 tau, int cycles) : tau_(tau), cycles_(cycles) {}
  ProgramState step(const ProgramInput& in, Vec7& tau) override {
    last_q = in.q;
    ++calls;
    setState(ProgramState::Running);
    tau = tau_;
    if (calls >= cycles_) {
      setState(ProgramState::Done);
      return ProgramState::Done;
    }
    return ProgramState::Running;
  }
  void abort(const char* reason) override {
    setAbortReason(reason);
    setState(ProgramState::Aborted);
  }
  int calls = 0;
  Vec7 last_q = Vec7::Zero();

 private:
  Vec7 tau_;
  int cycles_;
};

struct EngineProgram : ::testing::Test {
  core::DeviceModel model;
  std::unique_ptr<Engine> engine;
  std::unique_ptr<core::TelemetrySubscription> sub;

  SimDevice* sim = nullptr;

  void make(std::shared_ptr<const core::DeviceModel> plant = nullptr, bool holder = false) {
    SimDeviceOptions so;
    so.seed = 5;
    so.plant_model = std::move(plant);
    so.scenario_controller = holder;
    auto d = std::make_unique<SimDevice>(model, so);
    sim = d.get();
    engine =
        std::make_unique<Engine>(model, std::move(d), core::makeEstimator("nmkf", model, 1000.0));
    engine->connect();
    sub = engine->subscribe();
  }
  bool ack(const core::CommandTicket& t) {
    EXPECT_TRUE(t.posted()) << t.error;
    engine->runCycles(1);
    const auto a = engine->commandResult(t.seq);
    return a && a->ok;
  }
  TelemetrySample last() {
    TelemetrySample s, out;
    while (sub->pop(s))
      out = s;
    return out;
  }
};

const Vec7 kTau = (Vec7() << 0.05, -0.04, 0.03, 0.01, -0.01, 0.02, 0.005).finished();

TEST_F(EngineProgram, IsRefusedAndHandedBackWhileForceIsOff) {
  make();
  auto p = std::make_unique<ConstantProgram>(kTau, 100);
  ConstantProgram* raw = p.get();
  EXPECT_FALSE(ack(engine->startProgram(std::move(p))));
  auto back = engine->takeFinishedProgram();
  ASSERT_EQ(back.get(), raw);
  EXPECT_EQ(raw->state(), ProgramState::Aborted);
  EXPECT_NE(std::string(raw->abortReason()).find("force output is off"), std::string::npos);
  EXPECT_EQ(raw->calls, 0);
}

TEST_F(EngineProgram, DrivesTheMotorsInPlaceOfTheControlLawThenHandsBack) {
  make();
  ASSERT_TRUE(ack(engine->enableForce(true)));
  auto p = std::make_unique<ConstantProgram>(kTau, 50);
  ConstantProgram* raw = p.get();
  ASSERT_TRUE(ack(engine->startProgram(std::move(p))));
  engine->runCycles(10);
  TelemetrySample s = last();
  EXPECT_TRUE(s.program_active);
  EXPECT_EQ(s.tau, kTau);  // the program's torque, not gravity compensation
  EXPECT_EQ(engine->takeFinishedProgram(), nullptr);
  engine->runCycles(60);
  auto back = engine->takeFinishedProgram();
  ASSERT_EQ(back.get(), raw);
  EXPECT_EQ(raw->state(), ProgramState::Done);
  EXPECT_EQ(raw->calls, 50);
  s = last();
  EXPECT_FALSE(s.program_active);
  EXPECT_NE(s.tau, kTau);  // the control law again
  EXPECT_EQ(s.tau, s.tau_gravity);
}

TEST_F(EngineProgram, EmergencyStopAbortsWithZeroTorqueInTheSameCycle) {
  make();
  ASSERT_TRUE(ack(engine->enableForce(true)));
  auto p = std::make_unique<ConstantProgram>(kTau, 100000);
  ConstantProgram* raw = p.get();
  ASSERT_TRUE(ack(engine->startProgram(std::move(p))));
  engine->runCycles(5);
  last();
  ASSERT_TRUE(ack(engine->emergencyStop()));
  const TelemetrySample s = last();
  EXPECT_EQ(s.state, DeviceState::Fault);
  EXPECT_EQ(s.tau, Vec7::Zero());
  auto back = engine->takeFinishedProgram();
  ASSERT_EQ(back.get(), raw);
  EXPECT_EQ(raw->state(), ProgramState::Aborted);
  EXPECT_STREQ(raw->abortReason(), "emergency stop");
}

TEST_F(EngineProgram, AFaultAbortsItWithTheFaultsReason) {
  make();
  ASSERT_TRUE(ack(engine->enableForce(true)));
  // Beyond the torque limit of joint 1: the safety check trips in the program's first cycle.
  Vec7 big = kTau;
  big(0) = 10.0 * model.motors.torque_limit(0);
  auto p = std::make_unique<ConstantProgram>(big, 1000);
  ConstantProgram* raw = p.get();
  ASSERT_TRUE(ack(engine->startProgram(std::move(p))));
  engine->runCycles(2);
  const TelemetrySample s = last();
  EXPECT_EQ(s.state, DeviceState::Fault);
  EXPECT_EQ(s.tau, Vec7::Zero());
  auto back = engine->takeFinishedProgram();
  ASSERT_EQ(back.get(), raw);
  EXPECT_EQ(raw->state(), ProgramState::Aborted);
  EXPECT_FALSE(std::string(raw->abortReason()).empty());
}

TEST_F(EngineProgram, OperatorAbortAndForceOffHandItBack) {
  make();
  ASSERT_TRUE(ack(engine->enableForce(true)));
  auto p = std::make_unique<ConstantProgram>(kTau, 100000);
  ASSERT_TRUE(ack(engine->startProgram(std::move(p))));
  engine->runCycles(3);
  ASSERT_TRUE(ack(engine->abortProgram()));
  auto back = engine->takeFinishedProgram();
  ASSERT_NE(back, nullptr);
  EXPECT_STREQ(back->abortReason(), "aborted by the operator");
  EXPECT_FALSE(ack(engine->abortProgram()));  // nothing runs now

  ASSERT_TRUE(ack(engine->startProgram(std::make_unique<ConstantProgram>(kTau, 100000))));
  ASSERT_TRUE(ack(engine->enableForce(false)));
  back = engine->takeFinishedProgram();
  ASSERT_NE(back, nullptr);
  EXPECT_STREQ(back->abortReason(), "force output was disabled");
}

TEST_F(EngineProgram, TheDescriptionsEncoderZerosComeOffEveryReading) {
  // The unit's encoders read true + offset; a description that knows the offsets measures the
  // true angles, one that does not measures the offsets.
  auto unit = std::make_shared<core::DeviceModel>(model);
  for (int i = 0; i < 7; ++i)
    unit->encoders.zero_offset(i) = core::degToRad(0.5 * (i + 1));
  unit->encoders.accuracy_arcsec = 0.0;
  make(unit);
  engine->runCycles(20);
  TelemetrySample s = last();
  EXPECT_LT(((s.q_meas - s.true_q) - unit->encoders.zero_offset).cwiseAbs().maxCoeff(), 2e-5);

  model.encoders.zero_offset = unit->encoders.zero_offset;
  make(unit);
  engine->runCycles(20);
  s = last();
  EXPECT_LT((s.q_meas - s.true_q).cwiseAbs().maxCoeff(), 2e-5);  // the 19-bit quantisation
  EXPECT_LT((s.primary.q - s.true_q).head<6>().cwiseAbs().maxCoeff(), 1e-3);
}

TEST_F(EngineProgram, TheCalibrationRunsInTheCycleWithoutAllocating) {
  make();
  ASSERT_TRUE(ack(engine->enableForce(true)));
  core::SafetyLimits wide;
  wide.joint_limit_margin = core::degToRad(7.0);
  ASSERT_TRUE(ack(engine->setSafetyLimits(wide)));
  core::CalibrationSettings settings;  // all the steps: every kind of segment runs
  settings.steps.check = true;
  auto program = std::make_unique<core::CalibrationProgram>(model, settings, 1000.0);
  const core::CalibrationProgram* raw = program.get();
  ASSERT_TRUE(ack(engine->startProgram(std::move(program))));
  long allocations = 0;
  std::unique_ptr<core::TorqueProgram> back;
  for (int k = 0; k < 400 && !back; ++k) {  // at most 400 s of device time
    {
      test::AllocationGuard guard;
      engine->runCycles(1000);
      allocations += guard.count();
    }
    back = engine->takeFinishedProgram();
  }
  ASSERT_EQ(back.get(), raw);
  EXPECT_EQ(raw->state(), ProgramState::Done) << raw->abortReason();
  EXPECT_GT(raw->poseSampleCount(), 40);
  EXPECT_GT(raw->stopSampleCount(), 100);
  EXPECT_EQ(allocations, 0);
}

TEST_F(EngineProgram, TheScenarioControllerPausesWhileAProgramDrives) {
  // The static scenario's holder (gravity compensation and a soft spring, a second controller at
  // the plant): acting before and after the program, not while it runs, so the plant gets the
  // program's torque alone.
  make(nullptr, /*holder=*/true);
  engine->runCycles(20);
  EXPECT_GT(sim->appliedTorque().head<6>().cwiseAbs().maxCoeff(), 1e-3) << "the holder acts";
  ASSERT_TRUE(ack(engine->enableForce(true)));
  auto p = std::make_unique<ConstantProgram>(kTau, 50);
  ASSERT_TRUE(ack(engine->startProgram(std::move(p))));
  for (int k = 0; k < 40; ++k) {
    engine->runCycles(1);
    ASSERT_EQ(sim->appliedTorque(), kTau) << "cycle " << k;
  }
  engine->runCycles(20);
  ASSERT_NE(engine->takeFinishedProgram(), nullptr);
  ASSERT_TRUE(ack(engine->enableForce(false)));
  engine->runCycles(5);
  EXPECT_GT(sim->appliedTorque().head<6>().cwiseAbs().maxCoeff(), 1e-3) << "the holder is back";
}

TEST_F(EngineProgram, HomingFromTheStaticScenarioWithItsControllerTicked) {
  // The console's default connection (static, "Scenario controller acts too"): the homing ran
  // into "a joint moved faster than twice the calibration's speed cap" within a second when the
  // holder's gravity compensation came on top of the program's.
  make(nullptr, /*holder=*/true);
  ASSERT_TRUE(ack(engine->enableForce(true)));
  core::SafetyLimits wide;
  wide.joint_limit_margin = core::degToRad(7.0);
  ASSERT_TRUE(ack(engine->setSafetyLimits(wide)));
  core::CalibrationSettings settings;
  settings.steps = core::CalibrationSteps{true, false, false, false};
  auto program = std::make_unique<core::CalibrationProgram>(model, settings, 1000.0);
  const core::CalibrationProgram* raw = program.get();
  ASSERT_TRUE(ack(engine->startProgram(std::move(program))));
  std::unique_ptr<core::TorqueProgram> back;
  for (int k = 0; k < 120 && !back; ++k) {  // at most 120 s of device time
    engine->runCycles(1000);
    back = engine->takeFinishedProgram();
  }
  ASSERT_EQ(back.get(), raw);
  EXPECT_EQ(raw->state(), ProgramState::Done) << raw->abortReason();
}

// The simulator as it was before DeviceIo::programDrives: its scenario controller keeps acting
// while a program drives (everything forwarded but that notice).
class HolderAlwaysOn final : public core::DeviceIo {
 public:
  explicit HolderAlwaysOn(std::unique_ptr<SimDevice> d) : d_(std::move(d)) {}
  std::string_view name() const override { return d_->name(); }
  double rateHz() const override { return d_->rateHz(); }
  bool simulated() const override { return true; }
  core::IoResult configure() override { return d_->configure(); }
  core::IoResult activate() override { return d_->activate(); }
  core::IoResult deactivate() override { return d_->deactivate(); }
  core::IoResult read(core::DeviceSample& s) override { return d_->read(s); }
  core::IoResult write(const Vec7& tau) override { return d_->write(tau); }
  core::IoResult shutdown() override { return d_->shutdown(); }
  void completeTruth(const Vec7& tau, core::PlantTruth& t) override { d_->completeTruth(tau, t); }

 private:
  std::unique_ptr<SimDevice> d_;
};

// The Check step alone on the static scenario with its controller on, as after Apply in the
// console; returns the program handed back.
const core::CalibrationProgram* runCheck(Engine& engine, std::unique_ptr<core::TorqueProgram>& back,
                                         std::uint64_t seed) {
  engine.connect();
  engine.runCycles(500);
  core::SafetyLimits wide;
  wide.joint_limit_margin = core::degToRad(7.0);
  engine.setSafetyLimits(wide);
  engine.enableForce(true);
  engine.runCycles(5);
  core::CalibrationSettings settings;
  settings.steps = core::CalibrationSteps{false, false, false, true};
  settings.seed = seed;
  auto program = std::make_unique<core::CalibrationProgram>(engine.model(), settings, 1000.0);
  const core::CalibrationProgram* raw = program.get();
  EXPECT_TRUE(engine.startProgram(std::move(program)).posted());
  for (int k = 0; k < 200 && !back; ++k) {  // at most 100 s of device time
    engine.runCycles(500);
    back = engine.takeFinishedProgram();
  }
  EXPECT_EQ(back.get(), raw);
  return raw;
}

TEST_F(EngineProgram, TheCheckAbortedAtFourPercentWhileTheHolderActedAndNowPasses) {
  // docs/calibration.md, "The Check aborted at 4 %": with the holder acting under the program,
  // the check's seek of the lower stops (segment 2 of 23: 1/23 = 4 %) ran a joint past twice the
  // speed cap, 32 of 32 runs over seeds, settling and force-on delays; with the holder paused,
  // none did.
  SimDeviceOptions so;
  so.seed = 5;
  so.scenario_controller = true;
  for (std::uint64_t seed : {1u, 2u}) {
    Engine now(model, std::make_unique<SimDevice>(model, so),
               core::makeEstimator("nmkf", model, 1000.0));
    std::unique_ptr<core::TorqueProgram> back;
    const core::CalibrationProgram* raw = runCheck(now, back, seed);
    EXPECT_EQ(raw->state(), ProgramState::Done) << "seed " << seed << ": " << raw->abortReason();
  }
  Engine before(model, std::make_unique<HolderAlwaysOn>(std::make_unique<SimDevice>(model, so)),
                core::makeEstimator("nmkf", model, 1000.0));
  std::unique_ptr<core::TorqueProgram> back;
  const core::CalibrationProgram* raw = runCheck(before, back, 1);
  EXPECT_EQ(raw->state(), ProgramState::Aborted);
  EXPECT_NE(std::string(raw->abortReason()).find("twice the calibration's speed cap"),
            std::string::npos)
      << raw->abortReason();
  EXPECT_EQ(std::lround(100.0 * raw->progress()), 4);
}

}  // namespace
}  // namespace hapticon::device
