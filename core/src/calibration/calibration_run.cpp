// SPDX-License-Identifier: MIT
// Running a calibration program on the engine (calibration_run.hpp).

#include "hapticon/core/calibration/calibration_run.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <string>
#include <thread>

namespace hapticon::core {

namespace {

// Waits for a command's ack (stepping the engine when it is not running).
CommandAck awaitAck(Engine& engine, const CommandTicket& t, bool stepped) {
  if (!t.posted()) throw std::runtime_error("calibration: " + t.error);
  for (int i = 0; i < 2000; ++i) {
    if (stepped) {
      engine.runCycles(1);
    } else {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    if (auto a = engine.commandResult(t.seq)) return *a;
  }
  throw std::runtime_error("calibration: the engine did not answer a command");
}

}  // namespace

std::unique_ptr<CalibrationProgram> runCalibrationProgram(
    Engine& engine, std::unique_ptr<CalibrationProgram> program, bool stepped,
    const std::function<void(double, const char*)>& progress) {
  if (stepped && engine.running()) throw std::logic_error("calibration: stepped, but the engine runs");
  if (!stepped && !engine.running()) engine.start();
  const double rate = engine.options().rate_hz;

  // The program's joint box lies beyond the limits by the offset allowance and the deflection.
  const SafetyLimits saved = engine.options().safety;
  SafetyLimits wide = saved;
  const double box = std::max((program->boxUpper() - engine.model().limits.upper).maxCoeff(),
                              (engine.model().limits.lower - program->boxLower()).maxCoeff());
  wide.joint_limit_margin = std::max(saved.joint_limit_margin, box + degToRad(0.5));
  const CommandAck limits = awaitAck(engine, engine.setSafetyLimits(wide), stepped);
  if (!limits.ok) throw std::runtime_error(std::string("calibration: ") + std::string(limits.text()));

  const CommandAck force = awaitAck(engine, engine.enableForce(true), stepped);
  if (!force.ok) {
    throw std::runtime_error("calibration: force output could not be enabled: " +
                             std::string(force.text()));
  }
  const CalibrationProgram* watch = program.get();
  const double budget = 3.0 * watch->plannedDuration() + 30.0;  // device time [s]
  const CommandTicket start = engine.startProgram(std::move(program));
  if (!start.posted()) throw std::runtime_error("calibration: " + start.error);

  std::unique_ptr<TorqueProgram> back;
  const auto wall0 = std::chrono::steady_clock::now();
  const std::uint64_t cycle0 = engine.status().cycles;
  bool aborted = false;
  while (!back) {
    if (stepped) {
      engine.runCycles(static_cast<std::uint64_t>(std::max(1.0, rate / 10.0)));
    } else {
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    back = engine.takeFinishedProgram();
    if (progress && !back) progress(watch->progress(), watch->phase());
    const double device_s = static_cast<double>(engine.status().cycles - cycle0) / rate;
    const double wall_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
    if (!back && !aborted && (device_s > budget || (!stepped && wall_s > budget * 2.0))) {
      engine.abortProgram();  // comes back on the next turns, aborted
      aborted = true;
    }
    if (!back && aborted && (device_s > budget + 5.0)) {
      throw std::runtime_error("calibration: the engine did not hand the program back");
    }
  }
  awaitAck(engine, engine.enableForce(false), stepped);
  awaitAck(engine, engine.setSafetyLimits(saved), stepped);
  return std::unique_ptr<CalibrationProgram>(static_cast<CalibrationProgram*>(back.release()));
}

}  // namespace hapticon::core
