// SPDX-License-Identifier: MIT
#pragma once
// Engine: the real-time loop of the console. It owns the device (through DeviceLifecycle), the
// estimators (one primary, whose output feeds the control law and the outputs, and up to
// kMaxComparisonEstimators comparison estimators run side by side on the same samples), the
// control law and the safety supervisor. One cycle:
//   apply mailbox commands -> wait for the period -> read -> safety (measurement) -> estimate
//   (primary + comparison) -> handle kinematics -> control law -> safety (state, torque)
//   -> write -> publish telemetry.
// Any safety trip zeroes the torque written in that same cycle, puts the device in fault with the
// reason, and waits for an explicit operator reset (refused while the cause persists).
//
// Modes:
//   - real time (default): a dedicated std::thread, absolute-time waits (clock_nanosleep
//     TIMER_ABSTIME on CLOCK_MONOTONIC), SCHED_FIFO and mlockall when permitted;
//   - free run: the same thread with no sleeping (simulated devices only), cycling as fast as it
//     can with the device's simulated time;
//   - stepped: runCycles(n) runs n cycles on the calling thread (tests, offline runs): fully
//     deterministic with a simulated device.
// Timing (real-time mode): period = wake-up time minus the previous wake-up; jitter = |period -
// T|; wake latency = wake-up minus the scheduled time; compute = end of the cycle's work minus
// wake-up. A cycle misses its deadline when compute > T or wake latency > T. When the loop falls
// more than a period behind, the missed periods are skipped (counted in `skipped_periods`) rather
// than run back to back.
//
// Threads:
//   - constructor, connect(), disconnect(), start(), stop(), wait(), runCycles(): one control
//     thread (the owner);
//   - the command methods (enableForce ... setSafetyLimits), commandResult(), status(),
//     faults(), estimatorTable(), subscribe(): any control thread, also while running (they take
//     a control-side mutex the worker never touches);
//   - everything else runs on the worker. The worker never allocates, locks or does I/O except
//     through the device backend's read/write;
//   - the tuning thread (real-time mode, started and stopped with the worker, normal priority)
//     runs the estimators' self-tuning searches (Estimator::runPendingTune) every few ms. It
//     shares only tune_mutex_ with the control threads, never with the worker, and never holds
//     it during a search (docs/architecture.md, "Threads").
//
// Self-tuning (docs/estimators.md, "Self-tuning"): in real-time and stepped mode every estimator
// the engine runs is put in asynchronous tuning before its first step (the worker only hands a
// window over); the tuning thread runs the searches, and runCycles() runs them on the caller
// after each cycle. In free-run mode they stay synchronous, so a free-run replay gives the
// estimates of an offline run. While force output is on, the engine holds the adaptation of
// every estimator (Estimator::holdAdaptation) unless adapt_with_force is set.

#include <array>
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "hapticon/core/engine/control_law.hpp"
#include "hapticon/core/engine/device_io.hpp"
#include "hapticon/core/engine/device_lifecycle.hpp"
#include "hapticon/core/engine/external_wrench.hpp"
#include "hapticon/core/estimation/estimator.hpp"
#include "hapticon/core/engine/safety.hpp"
#include "hapticon/core/util/latest_value.hpp"
#include "hapticon/core/util/spsc_ring.hpp"
#include "hapticon/core/engine/telemetry.hpp"
#include "hapticon/core/engine/timing_histogram.hpp"
#include "hapticon/core/engine/torque_program.hpp"

namespace hapticon::core {

inline constexpr double kMinEngineRate = 100.0;   // [Hz]
inline constexpr double kMaxEngineRate = 4000.0;  // [Hz]

struct EngineOptions {
  double rate_hz = 1000.0;   // [kMinEngineRate, kMaxEngineRate]; must equal the device's rate
  bool free_run = false;     // no sleeping (simulated devices only)
  bool try_realtime = true;  // request SCHED_FIFO at rt_priority for the worker
  int rt_priority = 80;      // 1..99
  bool lock_memory = true;   // mlockall(MCL_CURRENT | MCL_FUTURE)
  // Real-time mode: sleep until this long before each deadline, then spin on the clock to the
  // deadline (trades CPU for wake-up precision where timer wake-ups are coarse) [s].
  // 0: sleep to the deadline. At most half a period.
  double spin_s = 0.0;
  std::uint64_t max_cycles = 0;  // the worker stops by itself after this many cycles (0: never)
  // The worker stops by itself once the device is finished (DeviceIo::finished(): a replay at
  // the end of its recording); wait() then joins it.
  bool stop_at_device_end = false;
  // Let the estimators' self-tuning adapt while force output is on (default: held, since the
  // control law's damping uses the estimates). setAdaptWithForce() changes it while running.
  bool adapt_with_force = false;
  ControlParams control;
  SafetyLimits safety;
};

enum class CommandType : std::uint8_t {
  EnableForce,
  DisableForce,
  EmergencyStop,
  ResetFault,
  EnableDrives,
  DisableDrives,
  SetEstimatorParameter,
  SetPrimaryEstimator,
  SetComparisonEstimator,
  SetControlParams,
  SetSafetyLimits,
  StartProgram,
  AbortProgram,
  ReleaseEstimatorParameter,
  SetAdaptWithForce,
};
std::string_view toString(CommandType t);

// What post returns: the command's sequence number (0 when refused before posting, with the
// reason: a validation error or a full mailbox).
struct CommandTicket {
  std::uint64_t seq = 0;
  std::string error;  // empty when posted
  bool posted() const { return seq != 0; }
};

// The engine's answer to a command, once applied between cycles.
struct CommandAck {
  std::uint64_t seq = 0;
  CommandType type = CommandType::EnableForce;
  bool ok = false;
  std::uint64_t cycle = 0;          // cycle before which it was applied
  std::array<char, 128> message{};  // "ok" or why it was refused (NUL-terminated)
  FaultInfo cause;                  // ResetFault refused: the violation still present

  std::string_view text() const { return std::string_view(message.data()); }
};

// Names of the estimators for samples of one epoch. Slot 0 of `comparison` is comparison slot 0.
struct EstimatorTable {
  std::uint64_t epoch = 0;
  std::string primary;
  std::array<std::string, kMaxComparisonEstimators> comparison;  // empty: slot unused
};

// One rendering path's passivity since connect (TelemetrySample::passivity_* per cycle).
struct PassivityStatus {
  bool enabled = false;            // its controller is on (ControlParams)
  double energy = 0.0;             // the observed energy now (0 when not observing) [J]
  double min_energy = 0.0;         // the lowest observed energy of any observation [J]
  double dissipated = 0.0;         // by the controller, over every observation [J]
  std::uint64_t active_cycles = 0; // cycles the controller acted
  std::uint64_t observations = 0;  // observations begun (the path started rendering)
};

struct EngineStatus {
  bool running = false;  // the worker thread is cycling
  bool free_run = false;
  double rate_hz = 0.0;
  DeviceState state = DeviceState::Disconnected;
  bool force_enabled = false;
  FaultCode fault = FaultCode::None;  // active fault
  std::uint64_t fault_count = 0;      // trips since construction
  std::uint64_t cycles = 0;
  std::uint64_t missed_deadlines = 0;
  std::uint64_t skipped_periods = 0;
  double sim_time = 0.0;         // device time of the last cycle [s]
  Percentiles period_jitter_us;  // |period - T| (real-time mode)
  Percentiles compute_us;
  Percentiles wake_latency_us;  // real-time mode
  std::string scheduler;        // "SCHED_FIFO 80", "SCHED_OTHER (EPERM)", "not started"
  bool memory_locked = false;
  std::string memory_lock_error;  // empty when locked or not requested
  std::uint64_t commands_applied = 0;
  bool adapt_with_force = false;       // EngineOptions::adapt_with_force, as last set
  bool tuning_thread = false;          // the tuning thread is running
  std::uint64_t tuning_searches = 0;   // self-tuning searches run off the worker (thread, stepped)
  // Missing samples since connect (cycles run on the prediction; see TelemetrySample), late
  // samples fed to the estimators, the longest run of consecutive missing samples [cycles] and
  // the count tolerated before MissingSample trips (SafetySupervisor::missingTrip() - 1).
  std::uint64_t missed_samples = 0;
  std::uint64_t late_samples = 0;
  std::uint32_t longest_gap_cycles = 0;
  int miss_tolerance = 0;
  // External wrench commands (postExternalWrench, external_wrench.hpp), as of the last cycle:
  // the commands the engine took, the ones it dropped because their seq was not newer than the
  // sender's last, the timeouts (fades started), and whether a command is held now (rendered,
  // fresh or fading). The same counters as TelemetrySample::external, without the telemetry.
  std::uint64_t external_accepted = 0;
  std::uint64_t external_stale = 0;
  std::uint64_t external_timeouts = 0;
  bool external_active = false;
  // Time-domain passivity per rendering path (the engine's passivity stage).
  PassivityStatus passivity_environment;  // the control law's wall and Cartesian spring
  PassivityStatus passivity_external;     // the external command path (clients, the scene)
};

// A slot's self-tuning and parameters, read when the worker is not running.
struct EstimatorSelfTune {
  std::string estimator;  // empty: slot unused
  SelfTuneStatus status;
  std::vector<ParameterInfo> schema;
  std::vector<double> values;  // in force, same order as schema
  std::vector<bool> pinned;    // same order
};

class Engine {
 public:
  // Takes the device backend and the primary estimator (non-null, built for this model and rate).
  // Throws std::invalid_argument for a rate outside [kMinEngineRate, kMaxEngineRate], a device
  // rate that differs, free run on a real device, invalid control or safety parameters.
  Engine(const DeviceModel& model, std::unique_ptr<DeviceIo> device,
         std::unique_ptr<Estimator> primary, EngineOptions options = {});
  ~Engine();  // stops and disconnects
  Engine(const Engine&) = delete;
  Engine& operator=(const Engine&) = delete;

  // Connects the device and enables its drives (disconnected -> configured -> enabled). Force
  // output stays off until enableForce(). Throws std::runtime_error with the backend's reason.
  void connect();
  void disconnect();  // stops the worker first

  // Starts the worker thread (real-time or free run). Throws when not connected or running.
  void start();
  // Asks the worker to stop after the current cycle and joins it.
  void stop();
  // Joins a worker that stops by itself (max_cycles, stop_at_device_end); returns false if it
  // is not bounded.
  bool wait();
  bool running() const { return running_.load(std::memory_order_acquire); }

  // Stepped mode: runs n cycles on the calling thread (the engine must be connected, not
  // started). Mailbox commands are applied between these cycles too.
  void runCycles(std::uint64_t n);

  // Commands (lock-free mailbox, applied before the next cycle). Validation happens here, so an
  // invalid value is refused at once with the reason and never reaches the worker.
  CommandTicket enableForce(bool on);
  CommandTicket emergencyStop();
  CommandTicket resetFault();
  CommandTicket enableDrives(bool on);
  // slot -1: the primary estimator; 0..kMaxComparisonEstimators-1: a comparison slot.
  CommandTicket setEstimatorParameter(int slot, std::string_view key, double value);
  // Estimators are built by the caller (off the real-time thread); the engine resets them to the
  // current position when they take over, and hands the replaced one back to be deleted here.
  CommandTicket setPrimaryEstimator(std::unique_ptr<Estimator> estimator);
  CommandTicket setComparisonEstimator(int slot,
                                       std::unique_ptr<Estimator> estimator);  // null: clear
  // Gives a pinned adaptive parameter of a slot (-1 primary) back to the self-tuning
  // (Estimator::releaseParameter); an empty key releases every adaptive parameter. Refused for
  // an unknown or non-adaptive key.
  CommandTicket releaseEstimatorParameter(int slot, std::string_view key);
  // Whether the estimators may adapt while force output is on.
  CommandTicket setAdaptWithForce(bool allow);
  CommandTicket setControlParams(const ControlParams& params);
  CommandTicket setSafetyLimits(const SafetyLimits& limits);
  // A program that drives the device in place of the control law (torque_program.hpp) while
  // force output is on; refused (and handed back at once, Aborted) when force is off or another
  // program runs. Disabling force, the e-stop and every fault abort it. The engine hands every
  // program back, finished or aborted, through takeFinishedProgram().
  CommandTicket startProgram(std::unique_ptr<TorqueProgram> program);
  CommandTicket abortProgram();
  // The next program the engine has handed back (null when none). The caller may keep a raw
  // pointer to a program it started to read its progress() while the engine runs it.
  std::unique_ptr<TorqueProgram> takeFinishedProgram();

  // An external wrench command (external_wrench.hpp): replaces any not yet taken; the worker
  // takes the newest at the start of its next cycle and renders it, capped, rate-limited and
  // faded after the description's timeout (DeviceModel::commands), while force output is on.
  // One producer thread at a time (the command receiver); lock-free, never blocks, real-time
  // safe. Not the general mailbox, which a stream at the loop rate would fill.
  void postExternalWrench(const ExternalWrenchCommand& cmd) { external_slot_.publish(cmd); }

  // The ack of a posted command once applied; nullopt while pending. Acks are kept for the last
  // 256 commands.
  std::optional<CommandAck> commandResult(std::uint64_t seq);
  // Sequence number of the last command the worker applied.
  std::uint64_t lastAppliedCommand() const { return last_applied_.load(std::memory_order_acquire); }

  // Telemetry: a new subscriber ring (nullptr when kMaxTelemetrySubscribers are taken).
  std::unique_ptr<TelemetrySubscription> subscribe() { return hub_->subscribe(); }

  EngineStatus status();
  // Every fault tripped since construction, oldest first.
  std::vector<FaultInfo> faults();
  // Estimator names for samples whose estimator_epoch == epoch (the latest table if unknown).
  EstimatorTable estimatorTable(std::uint64_t epoch);
  EstimatorTable estimatorTable();  // the latest
  // Parameter schema and current values are read through the estimator objects by the control
  // side only for validation; this lists the schema of a slot (-1 primary). Empty if unused.
  std::vector<ParameterInfo> estimatorParameters(int slot);
  // The current values of that schema, same order (empty if unused): the estimator's values
  // when it was handed to the engine, then every setEstimatorParameter accepted since (a
  // command is applied before the next cycle, so after one cycle these are the filter's).
  std::vector<double> estimatorParameterValues(int slot);
  // The estimator of a slot (-1 primary) itself: self-tuning status, values in force (adapted
  // ones included) and pins. Only while the worker is not running (before start(), after
  // stop() or wait(), between runCycles()); throws std::logic_error while it runs.
  EstimatorSelfTune estimatorSelfTune(int slot);

  const DeviceModel& model() const { return model_; }
  const EngineOptions& options() const { return options_; }
  bool simulatedDevice() const { return device_.backend().simulated(); }

 private:
  struct Command {
    CommandType type = CommandType::EnableForce;
    std::uint64_t seq = 0;
    int slot = -1;
    double value = 0.0;
    std::array<char, 48> key{};
    Estimator* estimator = nullptr;  // ownership passes to the worker with the command
    TorqueProgram* program = nullptr;  // likewise
    ControlParams control;
    SafetyLimits safety;
  };
  using CommandRing = SpscRing<Command, 64>;
  using AckRing = SpscRing<CommandAck, 64>;
  using RetireRing = SpscRing<Estimator*, 256>;
  using FaultRing = SpscRing<FaultInfo, 64>;
  using ProgramRing = SpscRing<TorqueProgram*, 8>;

  // Control side (under control_mutex_).
  CommandTicket post(Command& cmd);
  void collectLocked();
  const Estimator* shadowLocked(int slot) const;

  // The estimator in `slot` (-1: the primary; else a comparison slot; nullptr when empty): the
  // worker's, or anyone's once the worker has stopped.
  Estimator* slotEstimator(int slot) const {
    return slot < 0 ? primary_.get() : comparison_[static_cast<std::size_t>(slot)].get();
  }

  // Worker side.
  void threadMain();
  void setupRealtime();
  void applyCommands();
  void applyCommand(Command& cmd);
  void ack(const Command& cmd, bool ok, const char* message, const FaultInfo& cause = {});
  void cycle(double period, double wake_latency, double wake_time);
  void trip(FaultInfo f);
  void computeHandle(const Vec7& q, const Vec7& qd, const Vec7& qdd, bool have_rates);
  void retire(Estimator* e);
  void endProgram(const char* abort_reason);  // nullptr: it finished by itself
  // The passivity stage (engine_passivity.cpp): one port per rendering path, observed from the
  // forces held over the last period and the handle's displacement over it; the controllers'
  // corrections for this period go into the control law's input.
  struct PassivityPort {
    PassivityObserver observer;
    PassivityController controller;
    bool observing = false;
    Vec3 held = Vec3::Zero();        // the rendering's force held over the period now ending [N]
    Vec3 held_pc = Vec3::Zero();     // the controller's part of it [N]
    Vec3 fresh = Vec3::Zero();       // the last fresh cycle's (a predicted cycle scales them)
    Vec3 fresh_pc = Vec3::Zero();
    PassivityCorrection correction;  // this cycle's
    std::uint64_t resets = 0;
    std::uint64_t active_before = 0;  // controller cycles of the observations before this one
    double dissipated_before = 0.0;   // [J], likewise
    double min_energy = 0.0;          // over every observation [J]
  };
  struct PassivityAtomics {
    std::atomic<bool> enabled{false};
    std::atomic<double> energy{0.0};
    std::atomic<double> min_energy{0.0};
    std::atomic<double> dissipated{0.0};
    std::atomic<std::uint64_t> active_cycles{0};
    std::atomic<std::uint64_t> observations{0};
  };
  // Inputs of the stage, all of this cycle: whether each path renders (its torque will be
  // written), the handle, and the external path's shaped force. Output: the corrections, into
  // cin (the environment's) and cin.external_wrench (the external path's).
  void passivityStage(bool render_environment, bool render_external, ControlInput& cin);
  void startPort(PassivityPort& port, const Vec3& stored);
  // After the write: the forces each path holds over the coming period (zero when nothing was
  // written; a predicted cycle holds the last fresh ones scaled like its torque).
  void holdPassivity(bool environment_written, bool external_written, double predicted_scale,
                     bool predicted, const ControlInput& cin);
  void publishPassivity(TelemetrySample& s);
  void holdAdaptation();                     // worker: force output holds the self-tuning
  void fillSelfTune(SelfTuneTelemetry& t);   // worker: the primary's, into the telemetry

  // Tuning thread and its registry (engine_tuning.cpp).
  void startTuning();
  void stopTuning();
  void tuningMain();
  // Control side: an estimator handed to the worker joins the registry (made asynchronous
  // before, when async_tuning_); a retired one leaves it and is deleted, by the tuning thread
  // if it is running that estimator's search at the time.
  void prepareTuning(Estimator& e) const;
  void registerTuning(Estimator* e);
  void disposeEstimator(Estimator* e);
  void runPendingTunesInline();  // stepped mode, on the caller

  DeviceModel model_;
  EngineOptions options_;
  double period_;  // 1 / rate [s]
  DeviceLifecycle device_;
  ControlLaw control_law_;
  SafetySupervisor safety_;
  std::shared_ptr<TelemetryHub> hub_;

  // Worker-owned state.
  std::unique_ptr<Estimator> primary_;
  std::array<std::unique_ptr<Estimator>, kMaxComparisonEstimators> comparison_;
  EstimatorOutput primary_out_;
  std::array<EstimatorOutput, kMaxComparisonEstimators> comparison_out_;
  ControlParams control_params_;
  DeviceSample sample_;
  TelemetrySample telemetry_;
  ControlOutput control_out_;
  HandleState handle_;
  Vec6 handle_accel_ = Vec6::Zero();
  Vec7 tau_prev_ = Vec7::Zero();
  Vec7 tau_hold_ = Vec7::Zero();  // torque written in the last cycle with a fresh sample
  std::uint64_t est_cycle_ = 0;   // cycle whose sample the primary estimate is at
  std::uint32_t missed_run_ = 0;  // consecutive cycles without a fresh sample
  Vec7 tau_input_ = Vec7::Zero();  // the estimators' torque input of the last usable sample
  double wall_period_ = 0.0;  // worker: the wall-clock period of this cycle [s] (1/rate / speed)
  Vec7 last_q_ = Vec7::Zero();
  bool have_q_ = false;
  bool estimators_started_ = false;
  bool force_enabled_ = false;
  bool estop_pending_ = false;
  TorqueProgram* program_ = nullptr;  // worker-owned while running
  FaultInfo violation_;  // the first check failing in the last cycle (None: all clear)
  FaultInfo active_fault_;
  std::uint64_t cycle_ = 0;
  std::uint64_t epoch_ = 0;
  bool adapt_with_force_ = false;
  bool self_tune_dirty_ = true;  // the primary's values or pins may have changed

  PassivityPort env_port_;
  PassivityPort ext_port_;
  Vec3 passivity_position_ = Vec3::Zero();  // the handle at the last cycle's stage [m]
  bool have_passivity_position_ = false;
  bool environment_changed_ = true;  // new control parameters: the environment starts over

  ExternalWrenchShaper external_{ExternalCommandLimits{}, 1e-3};  // set up in the constructor
  ExternalWrenchCommand external_cmd_;

  // Shared with control threads.
  LatestValue<ExternalWrenchCommand> external_slot_;  // command receiver -> worker
  CommandRing commands_;
  AckRing acks_;
  RetireRing retired_;
  FaultRing fault_ring_;
  ProgramRing programs_done_;
  std::atomic<std::uint64_t> last_applied_{0};
  std::atomic<std::uint64_t> commands_applied_{0};
  std::atomic<std::uint64_t> cycles_done_{0};
  std::atomic<std::uint64_t> missed_{0};
  std::atomic<std::uint64_t> skipped_{0};
  std::atomic<std::uint64_t> fault_count_{0};
  std::atomic<std::uint64_t> missed_samples_{0};
  std::atomic<std::uint64_t> late_samples_{0};
  std::atomic<std::uint32_t> longest_gap_{0};
  std::atomic<int> miss_tolerance_{0};
  std::atomic<std::uint64_t> external_accepted_{0};
  std::atomic<std::uint64_t> external_stale_{0};
  std::atomic<std::uint64_t> external_timeouts_{0};
  std::atomic<bool> external_active_{false};
  PassivityAtomics env_passivity_;
  PassivityAtomics ext_passivity_;
  std::atomic<FaultCode> fault_code_{FaultCode::None};
  std::atomic<bool> force_flag_{false};
  std::atomic<double> sim_time_{0.0};
  std::atomic<bool> running_{false};
  std::atomic<bool> stop_requested_{false};
  std::atomic<bool> stepping_{false};
  std::atomic<bool> realtime_done_{false};
  std::atomic<bool> adapt_with_force_flag_{false};
  TimingHistogram jitter_hist_;
  TimingHistogram compute_hist_;
  TimingHistogram latency_hist_;
  std::thread worker_;
  std::string scheduler_ = "not started";  // written before running_ is set, read after
  bool memory_locked_ = false;
  std::string memory_lock_error_;

  // Control side.
  std::mutex control_mutex_;
  std::uint64_t next_seq_ = 1;
  std::vector<CommandAck> ack_log_;  // last 256
  std::vector<FaultInfo> fault_log_;
  std::vector<EstimatorTable> tables_;  // recent tables by epoch (= seq of the change)

  // Self-tuning off the worker. tune_mutex_ is taken by control threads (after control_mutex_
  // when both are held) and by the tuning thread, never by the worker, and never held during a
  // search.
  bool async_tuning_ = false;  // real-time engine: estimators tune asynchronously
  std::mutex tune_mutex_;
  std::condition_variable tune_cv_;
  std::vector<Estimator*> tune_list_;       // every estimator the worker owns or will own
  Estimator* tune_busy_ = nullptr;          // whose search the tuning thread is running
  std::vector<Estimator*> tune_graveyard_;  // retired while busy: the tuning thread deletes it
  bool tune_stop_ = false;
  std::thread tuner_;
  std::atomic<std::uint64_t> tune_searches_{0};
  std::array<const Estimator*, kMaxComparisonEstimators + 1> shadow_{};          // [0] primary
  std::array<std::vector<double>, kMaxComparisonEstimators + 1> shadow_values_;  // by schema
};

}  // namespace hapticon::core
