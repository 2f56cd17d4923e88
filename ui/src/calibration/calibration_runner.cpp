// SPDX-License-Identifier: MIT
#include "hapticon/ui/calibration/calibration_runner.hpp"

#include <QtConcurrent/QtConcurrentRun>
#include <algorithm>
#include <exception>
#include <stdexcept>
#include <string>
#include <utility>

#include "hapticon/core/engine/engine.hpp"
#include "hapticon/ui/session/engine_controller.hpp"

namespace hapticon::ui {

CalibrationRunner::CalibrationRunner(EngineController& controller, QObject* parent)
    : QObject(parent), controller_(controller) {
  timer_.setInterval(50);
  connect(&timer_, &QTimer::timeout, this, &CalibrationRunner::poll);
  connect(&controller_, &EngineController::engineChanged, this,
          &CalibrationRunner::onEngineChanged);
  connect(&watcher_, &QFutureWatcher<core::CalibrationResult>::finished, this, [this] {
    result_ = watcher_.result();
    finished_.reset();
    phase_ = QStringLiteral("done");
    emit progressChanged();
    setState(State::Finished);
  });
}

CalibrationRunner::~CalibrationRunner() {
  // The worker reads finished_: let it end before the program goes.
  watcher_.waitForFinished();
}

void CalibrationRunner::setState(State s) {
  state_ = s;
  if (busy()) {
    if (!timer_.isActive()) timer_.start();
  } else {
    timer_.stop();
  }
  emit stateChanged();
}

const char* calibrationRefusal(const EngineController& controller) {
  const core::DeviceIo* device = controller.backend();
  return device != nullptr ? device->calibrationRefusal() : nullptr;
}

QString CalibrationRunner::start(const core::CalibrationSettings& settings) {
  core::Engine* engine = controller_.engine();
  if (engine == nullptr) return QStringLiteral("not connected: connect the device first");
  if (busy()) return QStringLiteral("a calibration is already running");
  if (const char* why = calibrationRefusal(controller_)) return QString::fromUtf8(why);
  const core::CalibrationSteps& st = settings.steps;
  if (!st.homing && !st.gravity && !st.friction && !st.check)
    return QStringLiteral("choose at least one step");
  if (st.check && (st.homing || st.gravity || st.friction)) {
    return QStringLiteral(
        "the check verifies the description the engine runs: run it alone, "
        "after Apply");
  }
  if (const char* why = core::validate(settings)) return QString::fromUtf8(why);
  try {
    pending_ = std::make_unique<core::CalibrationProgram>(engine->model(), settings,
                                                          engine->options().rate_hz);
  } catch (const std::exception& e) {
    return QString::fromUtf8(e.what());
  }
  nominal_ = engine->model();
  settings_ = settings;
  check_only_ = st.check;
  result_ = core::CalibrationResult{};
  reason_.clear();
  progress_ = 0.0;
  phase_ = QStringLiteral("preparing");

  // The program's joint box lies beyond the limits by the offset allowance and the deflection.
  saved_limits_ = engine->options().safety;
  core::SafetyLimits wide = saved_limits_;
  const double box = std::max((pending_->boxUpper() - nominal_.limits.upper).maxCoeff(),
                              (nominal_.limits.lower - pending_->boxLower()).maxCoeff());
  wide.joint_limit_margin = std::max(saved_limits_.joint_limit_margin, box + core::degToRad(0.5));
  const core::CommandTicket t = engine->setSafetyLimits(wide);
  if (!t.posted()) {
    pending_.reset();
    return QString::fromStdString(t.error);
  }
  wait_ = Wait::Limits;
  wait_seq_ = t.seq;
  setState(State::Preparing);
  emit progressChanged();
  return {};
}

void CalibrationRunner::cancel() {
  core::Engine* engine = controller_.engine();
  if (engine == nullptr) return;
  if (state_ == State::Running) {
    engine->abortProgram();
  } else if (state_ == State::Preparing) {
    // Not handed to the engine yet: stop here and put everything back.
    pending_.reset();
    reason_ = QStringLiteral("cancelled before the start");
    wait_seq_ = engine->enableForce(false).seq;
    wait_ = Wait::ForceOff;
    setState(State::Restoring);
  }
}

void CalibrationRunner::discard() {
  if (busy()) return;
  result_ = core::CalibrationResult{};
  reason_.clear();
  progress_ = 0.0;
  phase_.clear();
  setState(State::Idle);
}

bool CalibrationRunner::acked(bool& ok, QString& text) {
  const auto ack = controller_.engine()->commandResult(wait_seq_);
  if (!ack) return false;
  ok = ack->ok;
  text = QString::fromUtf8(ack->text().data(), qsizetype(ack->text().size()));
  return true;
}

void CalibrationRunner::fail(const QString& why) {
  // Something went wrong before the program ran: force off and the limits back, then Aborted.
  pending_.reset();
  reason_ = why;
  core::Engine* engine = controller_.engine();
  wait_seq_ = engine->enableForce(false).seq;
  wait_ = Wait::ForceOff;
  setState(State::Restoring);
}

void CalibrationRunner::poll() {
  core::Engine* engine = controller_.engine();
  if (engine == nullptr || !busy() || state_ == State::Identifying) return;
  bool ok = false;
  QString text;
  switch (wait_) {
    case Wait::Limits:
      if (!acked(ok, text)) return;
      if (!ok) return fail(QStringLiteral("safety limits refused: ") + text);
      wait_seq_ = engine->enableForce(true).seq;
      wait_ = Wait::Force;
      return;
    case Wait::Force: {
      if (wait_seq_ == 0) return fail(QStringLiteral("force output could not be enabled"));
      if (!acked(ok, text)) return;
      if (!ok) return fail(QStringLiteral("force output could not be enabled: ") + text);
      watch_ = pending_.get();
      const core::CommandTicket t = engine->startProgram(std::move(pending_));
      if (!t.posted()) {
        watch_ = nullptr;
        return fail(QString::fromStdString(t.error));
      }
      wait_ = Wait::None;
      setState(State::Running);
      return;
    }
    case Wait::None: {
      std::unique_ptr<core::TorqueProgram> back = engine->takeFinishedProgram();
      if (!back) {
        progress_ = watch_->progress();
        phase_ = QString::fromUtf8(watch_->phase());
        emit progressChanged();
        return;
      }
      watch_ = nullptr;
      finished_.reset(static_cast<core::CalibrationProgram*>(back.release()));
      if (finished_->state() != core::ProgramState::Done) {
        reason_ = QString::fromUtf8(finished_->abortReason());
        if (reason_.isEmpty()) reason_ = QStringLiteral("aborted");
      } else {
        progress_ = 1.0;
        phase_ = QStringLiteral("done");
      }
      emit progressChanged();
      wait_seq_ = engine->enableForce(false).seq;
      wait_ = Wait::ForceOff;
      setState(State::Restoring);
      return;
    }
    case Wait::ForceOff:
      if (wait_seq_ != 0 && !acked(ok, text)) return;
      wait_seq_ = engine->setSafetyLimits(saved_limits_).seq;
      wait_ = Wait::Restore;
      return;
    case Wait::Restore:
      if (wait_seq_ != 0 && !acked(ok, text)) return;
      wait_ = Wait::None;
      if (!reason_.isEmpty() || !finished_) {
        finished_.reset();
        setState(State::Aborted);
      } else {
        startIdentification();
      }
      return;
  }
}

void CalibrationRunner::startIdentification() {
  setState(State::Identifying);
  phase_ = QStringLiteral("identifying");
  emit progressChanged();
  const core::CalibrationProgram* program = finished_.get();
  const bool check_only = check_only_;
  watcher_.setFuture(QtConcurrent::run([nominal = nominal_, program, check_only] {
    core::CalibrationResult r;
    if (check_only) {
      r.steps = program->settings().steps;
      r.duration_s = program->duration();
      r.check = core::evaluateCheck(nominal, *program);
      r.failures = r.check.failures;
      r.calibrated = nominal;
    } else {
      r = core::identifyCalibration(nominal, *program);
    }
    return r;
  }));
}

void CalibrationRunner::onEngineChanged() {
  if (!busy() || state_ == State::Identifying) return;
  // The engine (and the program it owned) went away with the old connection.
  watch_ = nullptr;
  pending_.reset();
  finished_.reset();
  wait_ = Wait::None;
  reason_ = QStringLiteral("the connection ended during the run");
  setState(State::Aborted);
}

}  // namespace hapticon::ui
