// SPDX-License-Identifier: MIT
// The simulated drives (PlantOptions::drives, the description's "drives"): the command reaches
// the joints compute_delay_cycles steps late, through a first-order current loop whose mean over
// each step is checked against the lag's step response integrated here numerically; and the
// description's drives section reads, writes back and refuses bad values.

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "hapticon/core/model/device_model.hpp"
#include "hapticon/core/simulation/plant_simulator.hpp"

namespace hapticon::core {
namespace {

// The mean over [kT, (k+1)T] of the lag's response to a unit step that starts at t0 = dT:
// y(t) = 1 - exp(-w (t - t0)) for t >= t0, by the trapezoid rule on 20000 intervals.
double meanLaggedStep(int k, int d, double T, double w) {
  const int n = 20000;
  double sum = 0.0;
  for (int i = 0; i <= n; ++i) {
    const double t = (k + double(i) / n) * T;
    const double y = t < d * T ? 0.0 : 1.0 - std::exp(-w * (t - d * T));
    sum += (i == 0 || i == n) ? 0.5 * y : y;
  }
  return sum / n;
}

TEST(PlantDrives, TheTorqueArrivesLateAndThroughTheCurrentLoop) {
  DeviceModel m;
  m.drives.current_loop_bandwidth_hz = 500.0;
  m.drives.compute_delay_cycles = 2;
  PlantOptions o;
  o.end_stops = false;
  PlantSimulator sim(m, o);
  sim.reset(PlantState{0.0, (Vec7() << 0.35, 0.35, 0.35, 0, 0, 0, 0.2).finished(), Vec7::Zero()});
  const double T = 1e-3;
  const double w = 2.0 * kPi * 500.0;
  const Vec7 u = Vec7::Constant(0.01);
  for (int k = 0; k < 8; ++k) {
    const Vec7 held = sim.appliedTorque(u);
    // Before the first step the lag's step length is unknown (ideal), but nothing is due yet.
    EXPECT_NEAR(held(0) / u(0), meanLaggedStep(k, 2, T, w), 1e-6) << "step " << k;
    sim.step(u, T, nullptr);
  }
}

TEST(PlantDrives, IdealDrivesAndTheSwitchLeaveTheCommandAlone) {
  DeviceModel m;
  PlantSimulator ideal(m);
  const Vec7 u = Vec7::Constant(0.02);
  EXPECT_EQ(ideal.appliedTorque(u), u);
  m.drives.current_loop_bandwidth_hz = 100.0;
  m.drives.compute_delay_cycles = 1;
  PlantOptions off;
  off.drives = false;
  PlantSimulator bypassed(m, off);
  EXPECT_EQ(bypassed.appliedTorque(u), u);
}

TEST(PlantDrives, TheDescriptionReadsWritesAndChecksTheDrives) {
  DeviceModel m;
  m.name = "unit";
  m.drives.current_loop_bandwidth_hz = 1500.0;
  m.drives.compute_delay_cycles = 1;
  const std::string text = deviceModelToJson(m);
  const DeviceModel back = parseDeviceModel(text, "unit.json");
  EXPECT_EQ(back.drives.current_loop_bandwidth_hz, 1500.0);
  EXPECT_EQ(back.drives.compute_delay_cycles, 1);
  // Absent: ideal.
  DeviceModel plain;
  plain.name = "plain";
  EXPECT_EQ(parseDeviceModel(deviceModelToJson(plain), "x").drives.compute_delay_cycles, 0);
  std::string bad = text;
  bad.replace(bad.find("\"compute_delay_cycles\": 1"), 25, "\"compute_delay_cycles\": 9");
  try {
    (void)parseDeviceModel(bad, "unit.json");
    ADD_FAILURE() << "a delay of 9 cycles was accepted";
  } catch (const DeviceModelError& e) {
    EXPECT_NE(std::string(e.what()).find("/drives/compute_delay_cycles"), std::string::npos)
        << e.what();
  }
  // The shipped reference has them.
  const DeviceModel ref = referenceDevice();
  EXPECT_EQ(ref.drives.current_loop_bandwidth_hz, 2000.0);
  EXPECT_GT(ref.friction.coulomb(0), 0.0);
}

}  // namespace
}  // namespace hapticon::core
