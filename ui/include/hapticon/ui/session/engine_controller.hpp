// SPDX-License-Identifier: MIT
#pragma once
// EngineController: the console's handle on the real-time engine. It owns the core::Engine and
// the device backend it runs (created by name through core::makeDeviceBackend, so a backend is
// a name plus a key/value settings map: "sim", "canopen", "replay"; the engine runs at the
// backend's rate, which for a replay is its recording's, and settings().config.rate_hz is set
// to it), maps the
// operator's commands to the engine's mailbox, and drains the engine's telemetry subscription
// into a TelemetryHistory with a QTimer (30 Hz by default), emitting telemetryUpdated() after
// each drain. Status (lifecycle state, last fault and its reason, loop rate achieved, p99
// jitter, missed deadlines, real-time scheduling, recording, dropped telemetry) is refreshed at
// about 5 Hz and announced with statusChanged().
//
// Panels that need more (the estimation tuning panel: estimator parameters, estimator
// changes) use engine() for the mailbox and history() for the telemetry stream; they must not
// subscribe to the engine themselves (subscriptions are few), and must drop their pointer to
// the engine on engineChanged() (a new connection makes a new engine).
//
// Threads: GUI thread only. The engine's worker runs on its own thread; this object talks to
// it only through the engine's lock-free command mailbox and telemetry ring and its status().

#include <QElapsedTimer>
#include <QObject>
#include <QString>
#include <QStringList>
#include <QTimer>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "hapticon/core/engine/device_io.hpp"
#include "hapticon/core/engine/engine.hpp"
#include "hapticon/core/recording/recorder.hpp"
#include "hapticon/stream/command_arbiter.hpp"
#include "hapticon/ui/session/telemetry_history.hpp"

namespace hapticon::ui {

class DeviceSession;

// How the engine's worker runs.
enum class EngineMode {
  RealTime,  // absolute-time waits at the rate (the console's normal mode)
  FreeRun,   // as fast as possible in simulated time (simulated devices only)
  Stepped,   // no worker thread: runCycles() steps the engine (tests, offline use)
};

// What Connect uses. Generic over backends: a registry name and its key/value options
// (core::DeviceBackendConfig: rate, seed, options such as {"scenario": "operator"}).
struct ConnectionSettings {
  std::string backend = "sim";
  core::DeviceBackendConfig config;
  std::string estimator;  // primary estimator; empty: the first of core::estimatorNames()
  EngineMode mode = EngineMode::RealTime;
  bool try_realtime = true;       // SCHED_FIFO and mlockall when permitted
  double history_seconds = 60.0;  // kept at the engine's rate, capped at kMaxHistorySamples
};

struct ControllerStatus {
  bool connected = false;  // an engine exists and its device is not disconnected
  bool running = false;    // the worker thread is cycling
  std::string backend;
  core::DeviceState state = core::DeviceState::Disconnected;
  bool force_enabled = false;
  core::FaultCode fault = core::FaultCode::None;  // active fault
  bool has_last_fault = false;
  core::FaultInfo last_fault;  // the newest trip of this connection
  QString last_fault_text;     // describeFault(last_fault)
  std::uint64_t fault_count = 0;
  double rate_hz = 0.0;           // nominal [Hz]
  double achieved_rate_hz = 0.0;  // cycles per wall-clock second over the last ~1 s
  std::uint64_t cycles = 0;
  std::uint64_t missed_deadlines = 0;
  std::uint64_t skipped_periods = 0;
  double jitter_p99_us = 0.0;
  double compute_p99_us = 0.0;
  std::string scheduler;  // "SCHED_FIFO 80", "SCHED_OTHER (EPERM)", ...
  bool memory_locked = false;
  std::string memory_lock_error;
  bool recording = false;
  QString recording_path;
  std::uint64_t recording_rows = 0;
  std::uint64_t telemetry_received = 0;  // samples drained into the history
  std::uint64_t telemetry_dropped = 0;   // samples lost because the console lagged
  QString last_error;                    // last refused command or failed connect
  // External wrench commands (core::EngineStatus): taken by the engine, dropped by seq, timed
  // out, one held now.
  std::uint64_t external_accepted = 0;
  std::uint64_t external_stale = 0;
  std::uint64_t external_timeouts = 0;
  bool external_active = false;
};

// The fault's reason in the console's units: "joint 2 beyond its limit: 93.1° (limit 93.0°)".
QString describeFault(const core::FaultInfo& f);
// "disconnected", "connecting", "configured", "enabled", "fault".
QString stateText(core::DeviceState s);
// Default recording file name: hapticon-YYYYMMDD-HHMMSS.csv (local time).
QString defaultRecordingName();

class EngineController : public QObject {
  Q_OBJECT

 public:
  explicit EngineController(DeviceSession& session, QObject* parent = nullptr);
  ~EngineController() override;

  // Creates the backend and the engine for the session's current model, connects the device
  // and (unless Stepped) starts the worker. Returns an empty string, or why it failed (unknown
  // backend, bad option, the device refused); nothing changes on failure but last_error.
  QString connectDevice(const ConnectionSettings& settings);
  // Stops recording, stops the engine, disconnects; the history is kept until the next connect.
  void disconnectDevice();

  // Commands through the engine's mailbox. Each returns an empty string when posted (the
  // engine's answer arrives later through commandFinished()), else why it was refused.
  QString enableForce(bool on);
  QString emergencyStop();
  QString resetFault();

  // Recording through core::Recorder (its own thread and subscription). Returns an empty string
  // or the reason it could not start.
  QString startRecording(const QString& path);
  void stopRecording();

  // Stepped mode: runs n engine cycles on this thread, then drains the telemetry.
  void runCycles(std::uint64_t n);
  // Drains the telemetry into the history now (the timer does it every tick).
  void drain();
  // Reads the engine's status now (the timer does it at ~5 Hz).
  void refreshStatus();

  // Drain timer rate [Hz], clamped to 10..120 (default 30).
  void setUpdateRate(double hz);
  double updateRate() const { return update_hz_; }

  core::Engine* engine() const { return engine_.get(); }
  // The device backend the engine runs (owned by the engine; nullptr when not connected). Panels
  // use it only for the backend's own thread-safe view API (e.g. CanopenDevice::pollStatus).
  core::DeviceIo* backend() const { return backend_; }
  const ConnectionSettings& settings() const { return settings_; }
  const TelemetryHistory& history() const { return history_; }
  // The newest sample drained (valid when hasLatest()).
  const core::TelemetrySample& latest() const { return latest_; }
  bool hasLatest() const { return has_latest_; }
  // Every external command source of the console (the command port, DDS, the haptic scene)
  // posts through this arbiter (stream/command_arbiter.hpp: one source at a time) into the
  // current engine's external wrench slot. It lives as long as the controller; with no engine
  // connected, what is posted goes nowhere. Any thread may post (the sources' own threads).
  stream::CommandArbiter& commands() { return *commands_; }
  const ControllerStatus& status() const { return status_; }
  const DeviceSession& session() const { return session_; }
  // Telemetry drains performed since construction (one per timer tick while connected).
  std::uint64_t drains() const { return drains_; }

 signals:
  void telemetryUpdated();
  void statusChanged();
  // A new engine was made (connect) or the current one went away (disconnect).
  void engineChanged();
  // Emitted first thing in the destructor, while everything is still alive: a command source
  // posting through commands() from a thread of its own stops it here, before the arbiter goes.
  void closing();
  // The engine's answer to a command: type ("enable_force", ...), ok, the engine's message.
  void commandFinished(const QString& type, bool ok, const QString& message);
  void recordingChanged(bool on);

 private:
  struct Pending {
    std::uint64_t seq;
    core::CommandType type;
  };
  QString post(const core::CommandTicket& ticket, core::CommandType type);
  void tick();
  void pollAcks();

  DeviceSession& session_;
  ConnectionSettings settings_;
  std::unique_ptr<core::Engine> engine_;
  core::DeviceIo* backend_ = nullptr;  // owned by engine_
  std::unique_ptr<core::TelemetrySubscription> subscription_;
  std::unique_ptr<core::Recorder> recorder_;
  TelemetryHistory history_;
  core::TelemetrySample latest_;
  bool has_latest_ = false;
  ControllerStatus status_;
  std::vector<Pending> pending_;
  QTimer timer_;
  double update_hz_ = 30.0;
  int ticks_ = 0;
  std::uint64_t drains_ = 0;
  std::uint64_t seen_fault_count_ = 0;
  QElapsedTimer rate_clock_;
  std::uint64_t rate_cycles_ = 0;
  // The engine the arbiter posts to: set once the engine exists, cleared before it is destroyed.
  void setCommandTarget(core::Engine* engine);
  std::mutex command_target_mutex_;
  core::Engine* command_target_ = nullptr;
  std::unique_ptr<stream::CommandArbiter> commands_;
};

}  // namespace hapticon::ui
