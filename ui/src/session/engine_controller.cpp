// SPDX-License-Identifier: MIT
#include "hapticon/ui/session/engine_controller.hpp"

#include <QDateTime>
#include <algorithm>
#include <cmath>
#include <exception>
#include <stdexcept>
#include <utility>

#include "hapticon/core/estimation/estimator.hpp"
#include "hapticon/core/estimation/estimator_presets.hpp"
#include "hapticon/core/recording/recording_meta.hpp"
#include "hapticon/device/backends.hpp"
#include "hapticon/device/replay/replay_device.hpp"
#include "hapticon/ui/session/device_session.hpp"

namespace hapticon::ui {

namespace {

constexpr int kStatusEveryTicks = 6;  // status at update_hz / 6 (5 Hz at 30 Hz)

QString degrees(double rad) {
  return QString::number(core::radToDeg(rad), 'f', 1) + "\u00b0";
}

}  // namespace

QString stateText(core::DeviceState s) {
  return QString::fromLatin1(core::toString(s));
}

QString describeFault(const core::FaultInfo& f) {
  if (!f.tripped()) return QStringLiteral("no fault");
  const QString what = QString::fromUtf8(f.text && *f.text ? f.text : core::describe(f.code));
  const QString joint = f.joint >= 0 ? QStringLiteral("joint %1: ").arg(f.joint + 1) : QString();
  QString detail;
  switch (f.code) {
    case core::FaultCode::JointLimit:
    case core::FaultCode::Jump:
      detail = QStringLiteral(" (%1, limit %2)").arg(degrees(f.value), degrees(f.limit));
      break;
    case core::FaultCode::Velocity:
      detail = QStringLiteral(" (%1\u00b0/s, limit %2\u00b0/s)")
                   .arg(core::radToDeg(f.value), 0, 'f', 0)
                   .arg(core::radToDeg(f.limit), 0, 'f', 0);
      break;
    case core::FaultCode::Torque:
      detail = QStringLiteral(" (%1 N\u00b7m, limit %2 N\u00b7m)")
                   .arg(f.value, 0, 'f', 3)
                   .arg(f.limit, 0, 'f', 3);
      break;
    case core::FaultCode::MissingSample:
    case core::FaultCode::StaleSample:
      detail =
          QStringLiteral(" (%1 cycles, limit %2)").arg(f.value, 0, 'f', 0).arg(f.limit, 0, 'f', 0);
      break;
    default:
      break;
  }
  return joint + what + detail + QStringLiteral(" at t = %1 s").arg(f.t, 0, 'f', 3);
}

QString defaultRecordingName() {
  return QStringLiteral("hapticon-") +
         QDateTime::currentDateTime().toString(QStringLiteral("yyyyMMdd-HHmmss")) +
         QStringLiteral(".csv");
}

EngineController::EngineController(DeviceSession& session, QObject* parent)
    : QObject(parent), session_(session), history_(1000) {
  device::registerBuiltinBackends();
  commands_ = std::make_unique<stream::CommandArbiter>([this](const core::ExternalWrenchCommand& c) {
    std::lock_guard lock(command_target_mutex_);
    if (command_target_ != nullptr) command_target_->postExternalWrench(c);
  });
  timer_.setTimerType(Qt::PreciseTimer);
  connect(&timer_, &QTimer::timeout, this, &EngineController::tick);
  setUpdateRate(update_hz_);
}

EngineController::~EngineController() {
  emit closing();
  // Children first (the haptic scene's runner posts into commands_ from its own thread), while
  // the arbiter and the engine still exist.
  qDeleteAll(findChildren<QObject*>(QString(), Qt::FindDirectChildrenOnly));
  setCommandTarget(nullptr);
  timer_.stop();
  recorder_.reset();
  subscription_.reset();
  engine_.reset();
}

void EngineController::setCommandTarget(core::Engine* engine) {
  std::lock_guard lock(command_target_mutex_);
  command_target_ = engine;
}

void EngineController::setUpdateRate(double hz) {
  update_hz_ = std::clamp(std::isfinite(hz) ? hz : 30.0, 10.0, 120.0);
  timer_.setInterval(static_cast<int>(std::lround(1000.0 / update_hz_)));
}

QString EngineController::connectDevice(const ConnectionSettings& settings) {
  if (engine_) disconnectDevice();
  auto fail = [&](const QString& message) {
    status_.last_error = message;
    emit statusChanged();
    return message;
  };
  const core::DeviceModel& model = session_.model();
  std::unique_ptr<core::DeviceIo> device;
  std::unique_ptr<core::Engine> engine;
  core::DeviceIo* backend = nullptr;
  double rate = settings.config.rate_hz;
  try {
    device = core::makeDeviceBackend(settings.backend, model, settings.config);
    backend = device.get();
    // The backend's rate: the settings' for sim and CANopen, a replay's recording's own.
    rate = device->rateHz();
    const std::string est =
        settings.estimator.empty() ? core::estimatorNames().front() : settings.estimator;
    auto primary = core::makeEstimator(est, model, rate);
    // The one tuning rule (core::tuningForScenario): a scenario with noise the description
    // does not know (paper) brings its own tuning; a replay the scenario its recording's
    // sidecar names, as `estimate` and `run --device replay` read the same file.
    std::string scenario;
    if (settings.backend == "sim" || settings.backend == "replay") {
      const auto& opts = settings.config.options;
      if (settings.backend == "sim") {
        const auto it = opts.find("scenario");
        if (it != opts.end()) scenario = it->second;
      } else if (const auto it = opts.find("input"); it != opts.end()) {
        scenario = core::recordingScenario(it->second);
      }
    }
    const std::string preset = core::tuningForScenario(scenario);
    if (!preset.empty()) core::applyPreset(*primary, core::builtinPreset(preset, model, rate));
    core::EngineOptions eo;
    eo.rate_hz = rate;
    eo.free_run = settings.mode == EngineMode::FreeRun;
    eo.try_realtime = settings.try_realtime;
    eo.lock_memory = settings.try_realtime;
    engine = std::make_unique<core::Engine>(model, std::move(device), std::move(primary), eo);
    engine->connect();
  } catch (const std::exception& e) {
    return fail(QStringLiteral("connect %1: %2")
                    .arg(QString::fromStdString(settings.backend), QString::fromUtf8(e.what())));
  }
  auto subscription = engine->subscribe();
  if (!subscription) return fail(QStringLiteral("connect: no telemetry subscription available"));

  settings_ = settings;
  settings_.config.rate_hz = rate;
  const double samples = std::max(1.0, settings.history_seconds * rate);
  history_.reset(static_cast<std::size_t>(std::min(samples, double(kMaxHistorySamples))));
  has_latest_ = false;
  latest_ = core::TelemetrySample{};
  pending_.clear();
  seen_fault_count_ = 0;
  status_ = ControllerStatus{};
  status_.backend = settings.backend;
  subscription_ = std::move(subscription);
  engine_ = std::move(engine);
  backend_ = backend;
  setCommandTarget(engine_.get());
  if (settings.mode != EngineMode::Stepped) {
    try {
      engine_->start();
    } catch (const std::exception& e) {
      setCommandTarget(nullptr);
      subscription_.reset();
      backend_ = nullptr;
      engine_.reset();
      return fail(QStringLiteral("start: ") + QString::fromUtf8(e.what()));
    }
  }
  rate_clock_.start();
  rate_cycles_ = 0;
  ticks_ = 0;
  timer_.start();
  emit engineChanged();
  refreshStatus();
  return {};
}

void EngineController::disconnectDevice() {
  if (!engine_) return;
  stopRecording();
  engine_->disconnect();
  drain();
  refreshStatus();
  timer_.stop();
  pending_.clear();
  setCommandTarget(nullptr);
  subscription_.reset();
  backend_ = nullptr;
  engine_.reset();
  const QString error = status_.last_error;
  status_ = ControllerStatus{};
  status_.last_error = error;
  status_.telemetry_received = history_.endSequence();
  emit engineChanged();
  emit statusChanged();
}

QString EngineController::post(const core::CommandTicket& ticket, core::CommandType type) {
  if (!ticket.posted()) {
    status_.last_error = QString::fromStdString(ticket.error);
    emit statusChanged();
    return status_.last_error;
  }
  pending_.push_back({ticket.seq, type});
  return {};
}

QString EngineController::enableForce(bool on) {
  if (!engine_) return QStringLiteral("not connected");
  return post(engine_->enableForce(on),
              on ? core::CommandType::EnableForce : core::CommandType::DisableForce);
}

QString EngineController::emergencyStop() {
  if (!engine_) return QStringLiteral("not connected");
  return post(engine_->emergencyStop(), core::CommandType::EmergencyStop);
}

QString EngineController::resetFault() {
  if (!engine_) return QStringLiteral("not connected");
  return post(engine_->resetFault(), core::CommandType::ResetFault);
}

QString EngineController::startRecording(const QString& path) {
  if (!engine_) return QStringLiteral("not connected");
  if (recorder_) stopRecording();
  if (path.isEmpty()) return QStringLiteral("no file name given");
  core::RecorderOptions ro;
  // Truth columns for a simulated device, and for a replay of a recording that has them.
  const auto* replay = dynamic_cast<const device::ReplayDevice*>(backend_);
  ro.ground_truth = engine_->simulatedDevice() && (replay == nullptr || replay->hasTruth());
  try {
    recorder_ = std::make_unique<core::Recorder>(engine_->subscribe(), path.toStdString(), ro);
  } catch (const std::exception& e) {
    status_.last_error = QStringLiteral("recording: ") + QString::fromUtf8(e.what());
    emit statusChanged();
    return status_.last_error;
  }
  status_.recording = true;
  status_.recording_path = path;
  status_.recording_rows = 0;
  emit recordingChanged(true);
  emit statusChanged();
  return {};
}

void EngineController::stopRecording() {
  if (!recorder_) return;
  recorder_->stop();
  status_.recording_rows = recorder_->rowsWritten();
  if (!recorder_->error().empty()) {
    status_.last_error = QStringLiteral("recording: ") + QString::fromStdString(recorder_->error());
  }
  recorder_.reset();
  status_.recording = false;
  emit recordingChanged(false);
  emit statusChanged();
}

void EngineController::runCycles(std::uint64_t n) {
  if (!engine_ || engine_->running()) return;
  engine_->runCycles(n);
  drain();
  pollAcks();
  refreshStatus();
}

void EngineController::drain() {
  if (!subscription_) return;
  const std::size_t n = subscription_->drain([this](const core::TelemetrySample& s) {
    history_.append(s);
    latest_ = s;
  });
  ++drains_;
  if (n > 0) {
    has_latest_ = true;
    status_.telemetry_received = history_.endSequence();
    status_.telemetry_dropped = subscription_->dropped();
    emit telemetryUpdated();
  }
}

void EngineController::pollAcks() {
  if (!engine_ || pending_.empty()) return;
  for (auto it = pending_.begin(); it != pending_.end();) {
    const std::optional<core::CommandAck> ack = engine_->commandResult(it->seq);
    if (!ack) {
      ++it;
      continue;
    }
    const QString message = QString::fromUtf8(ack->text().data(), qsizetype(ack->text().size()));
    if (!ack->ok) status_.last_error = message;
    const QString type = QString::fromLatin1(core::toString(it->type));
    it = pending_.erase(it);
    emit commandFinished(type, ack->ok, message);
  }
  refreshStatus();
}

void EngineController::refreshStatus() {
  if (!engine_) return;
  const core::EngineStatus s = engine_->status();
  status_.connected = s.state != core::DeviceState::Disconnected;
  status_.running = s.running;
  status_.state = s.state;
  status_.force_enabled = s.force_enabled;
  status_.fault = s.fault;
  status_.rate_hz = s.rate_hz;
  status_.cycles = s.cycles;
  status_.missed_deadlines = s.missed_deadlines;
  status_.skipped_periods = s.skipped_periods;
  status_.jitter_p99_us = s.period_jitter_us.p99;
  status_.compute_p99_us = s.compute_us.p99;
  status_.scheduler = s.scheduler;
  status_.memory_locked = s.memory_locked;
  status_.memory_lock_error = s.memory_lock_error;
  status_.fault_count = s.fault_count;
  status_.external_accepted = s.external_accepted;
  status_.external_stale = s.external_stale;
  status_.external_timeouts = s.external_timeouts;
  status_.external_active = s.external_active;
  if (s.fault_count != seen_fault_count_) {
    const std::vector<core::FaultInfo> faults = engine_->faults();
    if (!faults.empty()) {
      status_.has_last_fault = true;
      status_.last_fault = faults.back();
      status_.last_fault_text = describeFault(faults.back());
    }
    seen_fault_count_ = s.fault_count;
  }
  const qint64 ms = rate_clock_.elapsed();
  if (settings_.mode == EngineMode::Stepped) {
    status_.achieved_rate_hz = 0.0;
  } else if (ms >= 1000) {
    status_.achieved_rate_hz = double(s.cycles - rate_cycles_) * 1000.0 / double(ms);
    rate_cycles_ = s.cycles;
    rate_clock_.restart();
  } else if (status_.achieved_rate_hz == 0.0 && ms >= 200 && s.cycles > rate_cycles_) {
    status_.achieved_rate_hz = double(s.cycles - rate_cycles_) * 1000.0 / double(ms);
  }
  if (recorder_) {
    status_.recording_rows = recorder_->rowsWritten();
    if (!recorder_->error().empty()) {
      stopRecording();
      return;
    }
  }
  if (subscription_) status_.telemetry_dropped = subscription_->dropped();
  emit statusChanged();
}

void EngineController::tick() {
  drain();
  pollAcks();
  if (++ticks_ % kStatusEveryTicks == 0) refreshStatus();
}

}  // namespace hapticon::ui
