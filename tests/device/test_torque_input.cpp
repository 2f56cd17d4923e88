// SPDX-License-Identifier: MIT
// The estimators' motor-torque input comes from the device sample (DeviceSample::tau,
// docs/recording.md "The torque's timing"): the simulated device gives the engine's torque it
// applied over the last step (not the scenario controller's), the CANopen master the drives'
// torque actual (0x6077) when the mapping carries it, and none otherwise.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <memory>
#include <vector>

#include "hapticon/core/engine/engine.hpp"
#include "hapticon/core/estimation/estimator.hpp"
#include "hapticon/core/model/device_model.hpp"
#include "hapticon/device/canopen/can_mapping.hpp"
#include "hapticon/device/canopen/canopen_device.hpp"
#include "hapticon/device/canopen/drive_emulator.hpp"
#include "hapticon/device/sim/sim_device.hpp"

namespace hapticon::device {
namespace {

using core::DeviceSample;
using core::Vec7;

TEST(TorqueInput, TheSimulatedDeviceGivesTheEnginesTorqueOfTheLastStep) {
  const core::DeviceModel model;
  SimDeviceOptions so;
  so.scenario = "operator";
  so.seed = 4;
  so.scenario_controller = true;  // its torque acts too, but is external to the engine
  core::EngineOptions eo;
  eo.try_realtime = false;
  eo.lock_memory = false;
  core::Engine engine(model, std::make_unique<SimDevice>(model, so),
                      core::makeEstimator("nmkf", model, 1000.0), eo);
  engine.connect();
  auto sub = engine.subscribe();
  ASSERT_TRUE(engine.enableForce(true).posted());
  engine.runCycles(300);
  std::vector<core::TelemetrySample> s;
  core::TelemetrySample x;
  while (sub->pop(x))
    s.push_back(x);
  ASSERT_EQ(s.size(), 300u);
  double largest = 0.0;
  for (std::size_t k = 1; k < s.size(); ++k) {
    EXPECT_EQ(s[k].tau_input, s[k - 1].tau) << k;  // written in cycle k-1, applied until t_k
    EXPECT_EQ(s[k].tau_motor, s[k].tau) << k;
    largest = std::max(largest, s[k].tau.cwiseAbs().maxCoeff());
  }
  EXPECT_GT(largest, 0.01);  // the engine's gravity compensation

  // At the device: the sample carries the engine's torque of the step, without the scenario
  // controller's share that the plant also got.
  SimDevice dev(model, so);
  ASSERT_TRUE(dev.configure().ok());
  ASSERT_TRUE(dev.activate().ok());
  DeviceSample sample;
  ASSERT_TRUE(dev.read(sample).ok());
  EXPECT_TRUE(sample.has_tau);
  EXPECT_EQ(sample.tau, Vec7::Zero());
  const Vec7 tau = (Vec7() << 0.05, -0.04, 0.03, 0.002, -0.001, 0.001, 0.0).finished();
  for (int i = 0; i < 3; ++i) {
    ASSERT_TRUE(dev.write(tau).ok());
    ASSERT_TRUE(dev.read(sample).ok());
    EXPECT_TRUE(sample.has_tau);
    EXPECT_EQ(sample.tau, tau);
    EXPECT_NE(dev.appliedTorque(), tau);  // the scenario controller's torque acted too
  }
  ASSERT_TRUE(dev.deactivate().ok());
  ASSERT_TRUE(dev.read(sample).ok());
  EXPECT_EQ(sample.tau, Vec7::Zero());  // drives off: nothing applied
}

core::DeviceModel canopenModel() {
  const std::filesystem::path ref = core::referenceDevicePath();
  return core::loadDeviceModel((ref.parent_path() / "reference-canopen.json").string());
}

// The master against the emulator over socket pairs in lock-step; `torque_actual` adds 0x6077
// to the TPDO.
struct Rig {
  explicit Rig(bool torque_actual) : model(canopenModel()), mapping(canMappingOf(model)) {
    if (torque_actual) mapping.tpdos.front().objects.push_back(PdoObject::TorqueActual);
    EmulatorOptions eo;
    eo.scenario = "static";
    eo.seed = 3;
    eo.lockstep = true;
    emulator = std::make_unique<DriveEmulator>(model, mapping, eo);
    for (std::size_t b = 0; b < mapping.buses.size(); ++b) {
      auto pair = makeChannelPair("bus" + std::to_string(b));
      ends.push_back(std::move(pair.first));
      emulator->attach(b, std::move(pair.second));
    }
    emulator->start();
    CanopenOptions o;
    o.lockstep = true;
    o.rate_hz = 1000.0;
    o.open = [this](std::size_t b, const std::string&) { return std::move(ends[b]); };
    device = std::make_unique<CanopenDevice>(model, mapping, o);
  }
  ~Rig() { emulator->stop(); }

  core::DeviceModel model;
  CanopenMapping mapping;
  std::unique_ptr<DriveEmulator> emulator;
  std::vector<std::unique_ptr<CanChannel>> ends;
  std::unique_ptr<CanopenDevice> device;
};

TEST(TorqueInput, TheCanopenMasterGivesTorqueActualWhenTheTpdoCarriesIt) {
  for (const bool mapped : {false, true}) {
    Rig rig(mapped);
    CanopenDevice& dev = *rig.device;
    ASSERT_TRUE(dev.configure().ok()) << dev.lastErrorDetail();
    ASSERT_TRUE(dev.activate().ok());
    DeviceSample sample;
    Vec7 tau;
    tau << 0.5, -0.25, 0.1234, 0.05, -0.02, 0.01, 0.03;
    for (int i = 0; i < 8; ++i) {
      const core::IoResult r = dev.read(sample);
      ASSERT_TRUE(r.ok()) << r.reason << " | " << dev.lastErrorDetail();
      ASSERT_TRUE(dev.write(i < 3 ? Vec7::Zero().eval() : tau).ok());
    }
    EXPECT_EQ(sample.has_tau, mapped);
    if (!mapped) continue;
    for (int j = 0; j < 7; ++j) {
      const DriveMapping& d =
          rig.mapping.buses[j < 3 ? 0 : 1].drives[std::size_t(j < 3 ? j : j - 3)];
      // The torque applied since the SYNC before, in per-mille of the rated torque.
      EXPECT_NEAR(sample.tau(j), tau(j), 0.5e-3 * d.rated_torque + 1e-12) << "joint " << j + 1;
    }
  }
}

}  // namespace
}  // namespace hapticon::device
