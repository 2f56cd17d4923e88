// SPDX-License-Identifier: MIT
// The calibration over CANopen: the drive emulator simulating an as-built unit
// (EmulatorOptions::plant_model, hapticon-devsim --plant-device) reports the unit's readings in
// increments, offsets included; the engine on the nominal description finds the unit's encoder
// zeros by the homing step of the calibration, through the canopen backend over unix: sockets,
// with its worker in real time (lock-step on both sides: time by SYNC count).

#include <gtest/gtest.h>
#include <stdlib.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "hapticon/core/calibration/calibration.hpp"
#include "hapticon/core/calibration/calibration_program.hpp"
#include "hapticon/core/calibration/calibration_run.hpp"
#include "hapticon/core/engine/engine.hpp"
#include "hapticon/core/estimation/estimator.hpp"
#include "hapticon/core/model/device_model.hpp"
#include "hapticon/core/simulation/as_built.hpp"
#include "hapticon/device/backends.hpp"
#include "hapticon/device/can/can_channel.hpp"
#include "hapticon/device/canopen/can_mapping.hpp"
#include "hapticon/device/canopen/canopen_device.hpp"
#include "hapticon/device/canopen/drive_emulator.hpp"
#include "hapticon/device/sim/sim_device.hpp"

namespace hapticon::device {
namespace {

using core::Vec7;

constexpr double kArcsec = core::kPi / (180.0 * 3600.0);

core::DeviceModel canopenModel() {
  const std::filesystem::path ref = core::referenceDevicePath();
  return core::loadDeviceModel((ref.parent_path() / "reference-canopen.json").string());
}

core::EngineOptions engineOptions() {
  core::EngineOptions eo;
  eo.rate_hz = 1000.0;
  eo.try_realtime = false;
  eo.lock_memory = false;
  return eo;
}

// Stepped, over socket pairs: the emulator simulating the unit reads what the in-process sim
// device simulating the same unit reads (to half an increment), and that is the true angle plus
// the unit's offset.
TEST(CanopenPlantDevice, DrivesReportTheUnitsReadingsWithItsOffsets) {
  const core::DeviceModel model = canopenModel();
  const CanopenMapping mapping = canMappingOf(model);
  auto unit = std::make_shared<const core::DeviceModel>(core::makeAsBuiltUnit(model, 3));
  ASSERT_GT(unit->encoders.zero_offset.cwiseAbs().minCoeff(), 0.1 * core::kPi / 180.0);

  EmulatorOptions eo;
  eo.scenario = "static";
  eo.seed = 9;
  eo.lockstep = true;
  eo.plant_model = unit;
  DriveEmulator emulator(model, mapping, eo);
  std::vector<std::unique_ptr<CanChannel>> ends;
  for (std::size_t b = 0; b < mapping.buses.size(); ++b) {
    auto pair = makeChannelPair("bus" + std::to_string(b));
    ends.push_back(std::move(pair.first));
    emulator.attach(b, std::move(pair.second));
  }
  emulator.start();
  CanopenOptions co;
  co.lockstep = true;
  co.rate_hz = 1000.0;
  co.open = [&ends](std::size_t b, const std::string&) { return std::move(ends[b]); };
  core::Engine can_engine(model, std::make_unique<CanopenDevice>(model, mapping, co),
                          core::makeEstimator("nmkf", model, 1000.0), engineOptions());

  SimDeviceOptions so;
  so.scenario = "static";
  so.seed = 9;
  so.plant_model = unit;
  core::Engine sim_engine(model, std::make_unique<SimDevice>(model, so),
                          core::makeEstimator("nmkf", model, 1000.0), engineOptions());

  auto can_sub = can_engine.subscribe();
  auto sim_sub = sim_engine.subscribe();
  can_engine.connect();
  sim_engine.connect();
  can_engine.runCycles(300);
  sim_engine.runCycles(300);

  // Half an increment of the coarsest drive of the mapping.
  double half_inc = 0.0;
  for (const auto& bus : mapping.buses) {
    for (const DriveMapping& d : bus.drives)
      half_inc = std::max(half_inc, core::kPi / static_cast<double>(d.increments_per_revolution));
  }
  const double bound = model.encoders.accuracy_arcsec * kArcsec + half_inc;
  double worst_match = 0.0, worst_offset = 0.0, motion = 0.0;
  int compared = 0;
  core::TelemetrySample a, b;
  Vec7 q0 = Vec7::Zero();
  while (can_sub->pop(a)) {
    ASSERT_TRUE(sim_sub->pop(b));
    ASSERT_EQ(a.cycle, b.cycle);
    ASSERT_TRUE(a.measurement_usable) << "cycle " << a.cycle;
    ASSERT_TRUE(b.has_truth);
    if (compared == 0) q0 = b.true_q;
    worst_match = std::max(worst_match, (a.q_meas - b.q_meas).cwiseAbs().maxCoeff());
    worst_offset = std::max(
        worst_offset, (a.q_meas - b.true_q - unit->encoders.zero_offset).cwiseAbs().maxCoeff());
    motion = std::max(motion, (b.true_q - q0).cwiseAbs().maxCoeff());
    ++compared;
  }
  EXPECT_EQ(compared, 300);
  EXPECT_EQ(can_engine.status().fault_count, 0u);
  EXPECT_LE(worst_match, half_inc * 1.0001);
  EXPECT_LE(worst_offset, bound) << worst_offset / kArcsec << " arcsec";
  EXPECT_GT(motion, 100.0 * half_inc);  // the unit moved (falls under its own gravity)
}

// The drive emulator listening on unix: sockets in a temporary directory, as hapticon-devsim
// does; the master connects from the test's thread while a helper accepts and starts it.
class UnixEmulator {
 public:
  UnixEmulator(const core::DeviceModel& model, const EmulatorOptions& eo) {
    char dir_template[] = "/tmp/hapticon_calcan_XXXXXX";
    const char* dir = ::mkdtemp(dir_template);
    if (dir == nullptr) throw std::runtime_error("mkdtemp failed");
    dir_ = dir;
    const CanopenMapping mapping = canMappingOf(model);
    emulator_ = std::make_unique<DriveEmulator>(model, mapping, eo);
    for (std::size_t b = 0; b < mapping.buses.size(); ++b) {
      const std::string path = dir_ + "/hc" + std::to_string(b);
      listeners_.push_back(std::make_unique<UnixCanListener>(path));
      endpoints_ += (endpoints_.empty() ? "unix:" : ",unix:") + path;
    }
    acceptor_ = std::thread([this] {
      for (std::size_t b = 0; b < listeners_.size(); ++b) {
        auto ch = listeners_[b]->accept(20.0);
        if (!ch) return;
        emulator_->attach(b, std::move(ch));
      }
      emulator_->start();
    });
  }
  ~UnixEmulator() {
    if (acceptor_.joinable()) acceptor_.join();
    emulator_->stop();
    listeners_.clear();
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }
  const std::string& endpoints() const { return endpoints_; }

 private:
  std::string dir_;
  std::unique_ptr<DriveEmulator> emulator_;
  std::vector<std::unique_ptr<UnixCanListener>> listeners_;
  std::string endpoints_;
  std::thread acceptor_;
};

TEST(CanopenCalibration, HomingFindsTheEncoderZerosOfAnAsBuiltUnit) {
  const core::DeviceModel model = canopenModel();
  ASSERT_TRUE(model.encoders.zero_offset.isZero(0.0));
  auto unit = std::make_shared<const core::DeviceModel>(core::makeAsBuiltUnit(model, 2));

  EmulatorOptions eo;
  eo.scenario = "static";
  eo.seed = 4;
  eo.lockstep = true;
  eo.plant_model = unit;
  UnixEmulator emu(model, eo);

  registerBuiltinBackends();
  core::DeviceBackendConfig cfg;
  cfg.rate_hz = 1000.0;
  cfg.options["can"] = emu.endpoints();
  cfg.options["lockstep"] = "1";
  core::Engine engine(model, core::makeDeviceBackend("canopen", model, cfg),
                      core::makeEstimator("nmkf", model, 1000.0), engineOptions());
  engine.connect();

  core::CalibrationSettings settings;
  settings.steps = core::CalibrationSteps{true, false, false, false};
  settings.seed = 4;
  // The fastest seek the program accepts: about 4 s less device (and wall) time than 0.15 rad/s.
  settings.seek_speed = 0.5;
  auto program = std::make_unique<core::CalibrationProgram>(model, settings, 1000.0);
  const double planned = program->plannedDuration();
  auto done = core::runCalibrationProgram(engine, std::move(program), /*stepped=*/false);
  const core::EngineStatus status = engine.status();
  engine.disconnect();
  ASSERT_EQ(done->state(), core::ProgramState::Done) << done->abortReason();
  EXPECT_EQ(status.fault_count, 0u);

  const core::CalibrationResult r = core::identifyCalibration(model, *done);
  ASSERT_TRUE(r.offsets.done);
  for (const std::string& f : r.failures)
    ADD_FAILURE() << f;
  // The encoders' accuracy (the stops are read through it) plus the method's own error.
  const double tolerance = (model.encoders.accuracy_arcsec + 20.0) * kArcsec;
  double worst = 0.0;
  for (int j = 0; j < core::kAllJoints; ++j) {
    const double e = r.calibrated.encoders.zero_offset(j) - unit->encoders.zero_offset(j);
    worst = std::max(worst, std::abs(e));
    EXPECT_LT(std::abs(e), tolerance) << "joint " << j + 1 << ": " << e / kArcsec << " arcsec";
  }
  std::printf(
      "[ figure   ] homing over CANopen: %.1f s device time (planned %.1f s), %llu cycles, "
      "%llu skipped periods, worst offset error %.1f arcsec\n",
      done->duration(), planned, static_cast<unsigned long long>(status.cycles),
      static_cast<unsigned long long>(status.skipped_periods), worst / kArcsec);
}

}  // namespace
}  // namespace hapticon::device
