// SPDX-License-Identifier: MIT
#pragma once
// CalibrationRunner: runs a core::CalibrationProgram on the console's engine without blocking
// the GUI thread, as core::runCalibrationProgram does for the CLI: it widens the engine's joint
// margin to the program's box, enables force, hands the program to the engine
// (Engine::startProgram), polls Engine::takeFinishedProgram() from a QTimer (progress and phase
// from the program's atomics meanwhile), then turns force off, restores the safety limits and
// runs the identification (core::identifyCalibration, or core::evaluateCheck for a check-only
// run) on a worker thread (QtConcurrent) with its own copy of the description. cancel() asks the
// engine to abort the program (Engine::abortProgram); it comes back aborted and force goes off.
//
// Threads: GUI thread only. The program runs on the engine's worker (or in the test's
// runCycles() in stepped mode); this object reads only its atomics until the engine hands it
// back. The identification reads the returned program and a copy of the model on a pool thread;
// its result is delivered on the GUI thread (QFutureWatcher).

#include <QFutureWatcher>
#include <QObject>
#include <QString>
#include <QTimer>
#include <cstdint>
#include <memory>

#include "hapticon/core/calibration/calibration.hpp"
#include "hapticon/core/calibration/calibration_program.hpp"
#include "hapticon/core/engine/safety.hpp"

namespace hapticon::ui {

class EngineController;

// Why a calibration cannot be valid on the controller's device (core::DeviceIo::
// calibrationRefusal: e.g. a simulated hand moving the handle), or nullptr (also when not
// connected). start() refuses with it, and the panel's Start is off with it.
const char* calibrationRefusal(const EngineController& controller);

class CalibrationRunner : public QObject {
  Q_OBJECT

 public:
  enum class State {
    Idle,         // nothing run yet, or the result was discarded
    Preparing,    // safety limits and force being set
    Running,      // the engine runs the program
    Restoring,    // force off, limits back
    Identifying,  // the identification runs on a worker thread
    Finished,     // result() holds the outcome
    Aborted,      // the program was aborted (cancel, a fault, its own checks): reason()
  };

  explicit CalibrationRunner(EngineController& controller, QObject* parent = nullptr);
  ~CalibrationRunner() override;

  // Starts a run with `settings` on the connected engine's description. Returns an empty string
  // or why it cannot start (not connected, already running, invalid settings, no plan).
  QString start(const core::CalibrationSettings& settings);
  // Asks the engine to abort the running program (no-op when not running).
  void cancel();
  // Forgets the result (Finished / Aborted -> Idle).
  void discard();
  // One poll step (the timer calls it every 50 ms while busy; tests may call it directly).
  void poll();

  State state() const { return state_; }
  bool busy() const {
    return state_ == State::Preparing || state_ == State::Running || state_ == State::Restoring ||
           state_ == State::Identifying;
  }
  // Progress in [0, 1] and the phase's name while running.
  double progress() const { return progress_; }
  QString phase() const { return phase_; }
  // Why the run was aborted (State::Aborted).
  QString reason() const { return reason_; }
  // The outcome (State::Finished): identified values, or the check only (checkOnly()).
  const core::CalibrationResult& result() const { return result_; }
  bool checkOnly() const { return check_only_; }
  // The description the program ran on.
  const core::DeviceModel& nominal() const { return nominal_; }
  const core::CalibrationSettings& settings() const { return settings_; }

 signals:
  void stateChanged();
  void progressChanged();

 private:
  enum class Wait { None, Limits, Force, ForceOff, Restore };
  void setState(State s);
  void fail(const QString& why);
  bool acked(bool& ok, QString& text);
  void startIdentification();
  void onEngineChanged();

  EngineController& controller_;
  State state_ = State::Idle;
  Wait wait_ = Wait::None;
  std::uint64_t wait_seq_ = 0;
  std::unique_ptr<core::CalibrationProgram> pending_;   // built, not yet handed to the engine
  const core::CalibrationProgram* watch_ = nullptr;     // owned by the engine while running
  std::unique_ptr<core::CalibrationProgram> finished_;  // handed back
  core::SafetyLimits saved_limits_;
  core::DeviceModel nominal_;
  core::CalibrationSettings settings_;
  bool check_only_ = false;
  double progress_ = 0.0;
  QString phase_;
  QString reason_;
  core::CalibrationResult result_;
  QTimer timer_;
  QFutureWatcher<core::CalibrationResult> watcher_;
};

}  // namespace hapticon::ui
