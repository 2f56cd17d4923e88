// SPDX-License-Identifier: MIT
// Which simulated worlds a calibration refuses (core::DeviceIo::calibrationRefusal): every
// scenario that moves the handle or the gripper, found by evaluating its wrench, not its name.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <string>

#include "hapticon/core/simulation/plant_simulator.hpp"
#include "hapticon/device/sim/sim_device.hpp"

namespace hapticon::device {
namespace {

TEST(CalibrationRefusal, EveryScenarioThatMovesTheHandleIsRefused) {
  const core::DeviceModel m = core::referenceDevice();
  for (const std::string& name : core::scenarioNames()) {
    SimDeviceOptions so;
    so.scenario = name;
    SimDevice sim(m, so);
    // Independently of the flag: does anything push the handle or the gripper over 2 s?
    auto world = core::makeScenario(name, 1);
    const core::PlantState s0 = world->initialState(m);
    double pushed = 0.0;
    for (int k = 0; k < 2000; ++k) {
      core::PlantState s = s0;
      s.t = 1e-3 * k;
      pushed = std::max({pushed, world->externalWrench(m, s).cwiseAbs().maxCoeff(),
                         std::abs(world->gripperExternalTorque(m, s))});
    }
    if (pushed > 0.0) {
      ASSERT_NE(sim.calibrationRefusal(), nullptr) << name;
      EXPECT_NE(std::string(sim.calibrationRefusal()).find("static"), std::string::npos);
    } else {
      EXPECT_EQ(sim.calibrationRefusal(), nullptr) << name;
    }
  }
  EXPECT_EQ(SimDevice(m, SimDeviceOptions{}).calibrationRefusal(), nullptr);  // static
  SimDeviceOptions op;
  op.scenario = "operator";
  EXPECT_NE(SimDevice(m, op).calibrationRefusal(), nullptr);
}

}  // namespace
}  // namespace hapticon::device
