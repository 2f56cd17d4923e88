// SPDX-License-Identifier: MIT
// No command inside the caps faults a device at rest (docs/streams.md, "Caps"): the simulated
// reference device and two as-built units, held by gravity compensation with force on, take the
// full cap of one axis (each force and torque axis, both signs, and the gripper) for a second,
// re-sent every cycle as a client would; none may trip a fault. The gripper's cap comes from its
// inertia and speed limit (core::safeGripperForce), checked against its closed form here, and the
// description's 3 N is shown to fault the gripper within milliseconds when not capped so.

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <string>

#include "hapticon/core/engine/engine.hpp"
#include "hapticon/core/engine/external_wrench.hpp"
#include "hapticon/core/estimation/estimator.hpp"
#include "hapticon/core/simulation/as_built.hpp"
#include "hapticon/device/sim/sim_device.hpp"

namespace hapticon::device {
namespace {

using core::DeviceState;
using core::FaultCode;
using core::Vec6;

struct Outcome {
  bool faulted = false;
  core::FaultInfo fault;
  double max_speed7 = 0.0;  // the gripper's true speed [rad/s]
};

// The engine on the static scenario (no holder: force on, gravity compensation holds it) with
// `plant` as the simulated unit; `cycles` of the command (wrench, gripper force) re-sent each
// cycle.
Outcome holdCommand(const core::DeviceModel& model, std::shared_ptr<const core::DeviceModel> plant,
                    const Vec6& wrench, double gripper, int cycles,
                    const core::EngineOptions& eo = {}) {
  SimDeviceOptions so;
  so.scenario = "static";
  so.seed = 5;
  so.plant_model = std::move(plant);
  core::Engine engine(model, std::make_unique<SimDevice>(model, so),
                      core::makeFixedEstimator(core::estimatorNames().front(), model, 1000.0), eo);
  engine.connect();
  auto sub = engine.subscribe();
  const core::CommandTicket t = engine.enableForce(true);
  EXPECT_TRUE(t.posted());
  engine.runCycles(5);
  Outcome out;
  core::TelemetrySample s;
  for (int k = 0; k < cycles && !out.faulted; ++k) {
    core::ExternalWrenchCommand c;
    c.sender = 1;
    c.seq = std::uint64_t(k) + 1;
    c.wrench = wrench;
    c.gripper_force = gripper;
    engine.postExternalWrench(c);
    engine.runCycles(1);
    while (sub->pop(s)) {
      out.max_speed7 = std::max(out.max_speed7, std::abs(s.true_qd(6)));
      out.faulted |= s.state == DeviceState::Fault;
    }
  }
  const std::vector<core::FaultInfo> faults = engine.faults();
  if (!faults.empty()) out.fault = faults.front();
  engine.disconnect();
  return out;
}

std::string describe(const Outcome& o) {
  return std::string(core::toString(o.fault.code)) + " on joint " +
         std::to_string(o.fault.joint + 1) + ": " + std::to_string(o.fault.value) + " (limit " +
         std::to_string(o.fault.limit) + ")";
}

TEST(CommandCaps, TheGrippersCapIsItsInertiaTimesTheSpeedLimitSquaredOverFourLeverRange) {
  const core::DeviceModel m = core::referenceDevice();
  const double v = 30.0;
  const double range = core::degToRad(30.0);  // the reference gripper: 0 to 30 deg
  const double expected = 2e-5 * v * v / (4.0 * 0.03 * range);
  EXPECT_NEAR(core::safeGripperForce(m, v), expected, 1e-12);
  // The energy argument itself: a first push across the range at that force reaches v/sqrt(2).
  const double tau = core::safeGripperForce(m, v) * m.commands.gripper_lever;
  EXPECT_NEAR(std::sqrt(2.0 * tau * range / m.inertia.gripper_inertia), v / std::sqrt(2.0), 1e-9);
  EXPECT_LT(core::safeGripperForce(m, v), m.commands.gripper_cap);
  // A description's smaller cap stays.
  core::ExternalCommandLimits small = m.commands;
  small.gripper_cap = 0.1;
  EXPECT_EQ(core::withSafeGripperCap(small, m, v).gripper_cap, 0.1);
  EXPECT_NEAR(core::withSafeGripperCap(m.commands, m, v).gripper_cap, expected, 1e-12);
}

TEST(CommandCaps, TheDescriptionsThreeNewtonsWouldFaultTheGripperFromRest) {
  // Why the cap is derived: with the 3 N of the description rendered as such (the engine told a
  // speed limit so high that the derived cap does not bind, and its trip point set back to 30
  // rad/s would be crossed), the gripper passes 30 rad/s within its range.
  const core::DeviceModel m = core::referenceDevice();
  core::EngineOptions eo;
  eo.safety.velocity_limit(6) = 1e4;
  const Outcome o = holdCommand(m, nullptr, Vec6::Zero(), m.commands.gripper_cap, 100, eo);
  EXPECT_GT(o.max_speed7, 30.0);
}

class CapsAtRest : public ::testing::TestWithParam<int> {};  // 0: the reference; n: unit n

TEST_P(CapsAtRest, NoCommandInsideTheCapsFaultsTheDevice) {
  // A unit runs with its own description (as once calibrated): an uncalibrated one reads its
  // stops up to its encoder offset (3 degrees) beyond the limits, which is the calibration's
  // business, not the caps'.
  const core::DeviceModel reference = core::referenceDevice();
  const core::DeviceModel m =
      GetParam() > 0 ? core::makeAsBuiltUnit(reference, std::uint64_t(GetParam())) : reference;
  const core::ExternalCommandLimits& caps = m.commands;
  for (int axis = 0; axis < 7; ++axis) {
    for (const double sign : {1.0, -1.0}) {
      Vec6 w = Vec6::Zero();
      double grip = 0.0;
      if (axis < 3) w(axis) = sign * caps.force_cap(axis);
      if (axis >= 3 && axis < 6) w(axis) = sign * caps.torque_cap(axis - 3);
      if (axis == 6) grip = sign * caps.gripper_cap;  // capped by the engine to the safe force
      const Outcome o = holdCommand(m, nullptr, w, grip, 1000);
      EXPECT_FALSE(o.faulted) << "axis " << axis << " sign " << sign << ": " << describe(o);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Units, CapsAtRest, ::testing::Values(0, 1, 2));

}  // namespace
}  // namespace hapticon::device
