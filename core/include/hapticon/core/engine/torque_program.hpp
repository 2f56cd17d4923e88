// SPDX-License-Identifier: MIT
#pragma once
// TorqueProgram: a sequence the engine runs in place of its control law while force output is
// on, e.g. the calibration (calibration/calibration_program.hpp) that drives the device by itself.
// The engine hands it the cycle's measurement and estimate; the program answers the motor torque.
// The engine still applies every safety check to that torque, and any fault or e-stop aborts the
// program (abort() with the reason) in the same cycle, with zero torque written.
//
// Threads: the program is built and read back on a control thread; step() and abort() run on the
// engine's worker only while the engine owns the program. progress() and phase() are atomics that
// any thread may read while it runs. step() and abort() are real-time safe: no allocation, lock
// or I/O (a program preallocates everything it records at construction).

#include <atomic>
#include <cstdint>

#include "hapticon/core/model/types.hpp"

namespace hapticon::core {

struct ProgramInput {
  double t = 0.0;        // device time [s]
  double dt = 0.0;       // control period [s]
  Vec7 q = Vec7::Zero();   // measured angles, encoder offsets removed [rad]
  Vec7 qd = Vec7::Zero();  // the primary estimate's rates [rad/s] (zero when not valid)
  bool qd_valid = false;
};

enum class ProgramState : std::uint8_t { Idle, Running, Done, Aborted };

class TorqueProgram {
 public:
  virtual ~TorqueProgram() = default;
  TorqueProgram(const TorqueProgram&) = delete;
  TorqueProgram& operator=(const TorqueProgram&) = delete;

  // One cycle: writes the torque to command [N·m]; returns Running until the program is over
  // (Done), or Aborted when it stops itself (its own checks: a timeout, the joint box, a speed).
  virtual ProgramState step(const ProgramInput& in, Vec7& tau) = 0;
  // The engine stops the program: `reason` is a string literal (static storage).
  virtual void abort(const char* reason) = 0;

  ProgramState state() const { return state_.load(std::memory_order_acquire); }
  // Why it was aborted (a string literal; "" while not aborted).
  const char* abortReason() const { return abort_reason_.load(std::memory_order_acquire); }
  // Fraction done in [0, 1] and the current phase's name (a string literal).
  double progress() const { return progress_.load(std::memory_order_relaxed); }
  const char* phase() const { return phase_.load(std::memory_order_relaxed); }

 protected:
  TorqueProgram() = default;
  void setState(ProgramState s) { state_.store(s, std::memory_order_release); }
  void setAbortReason(const char* r) { abort_reason_.store(r, std::memory_order_release); }
  void setProgress(double p) { progress_.store(p, std::memory_order_relaxed); }
  void setPhase(const char* p) { phase_.store(p, std::memory_order_relaxed); }

 private:
  std::atomic<ProgramState> state_{ProgramState::Idle};
  std::atomic<const char*> abort_reason_{""};
  std::atomic<double> progress_{0.0};
  std::atomic<const char*> phase_{"idle"};
};

}  // namespace hapticon::core
