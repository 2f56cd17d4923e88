// SPDX-License-Identifier: MIT
#include "hapticon/core/engine/engine.hpp"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <time.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <stdexcept>

#include "hapticon/core/model/kinematics.hpp"

namespace hapticon::core {

std::string_view toString(CommandType t) {
  switch (t) {
    case CommandType::EnableForce:
      return "enable_force";
    case CommandType::DisableForce:
      return "disable_force";
    case CommandType::EmergencyStop:
      return "emergency_stop";
    case CommandType::ResetFault:
      return "reset_fault";
    case CommandType::EnableDrives:
      return "enable_drives";
    case CommandType::DisableDrives:
      return "disable_drives";
    case CommandType::SetEstimatorParameter:
      return "set_estimator_parameter";
    case CommandType::SetPrimaryEstimator:
      return "set_primary_estimator";
    case CommandType::SetComparisonEstimator:
      return "set_comparison_estimator";
    case CommandType::SetControlParams:
      return "set_control_params";
    case CommandType::SetSafetyLimits:
      return "set_safety_limits";
  }
  return "unknown";
}

namespace {

constexpr std::size_t kAckLogSize = 256;
constexpr std::size_t kTableLogSize = 32;
constexpr int kMaxCommandsPerCycle = 16;

double monotonicNow() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

timespec toTimespec(std::int64_t ns) {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(ns / 1000000000);
  ts.tv_nsec = static_cast<long>(ns % 1000000000);
  return ts;
}

std::int64_t monotonicNs() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}

void copyText(std::array<char, 128>& dst, const char* src) {
  std::size_t n = 0;
  while (src[n] != '\0' && n + 1 < dst.size()) {
    dst[n] = src[n];
    ++n;
  }
  dst[n] = '\0';
}

std::vector<double> parameterValues(const Estimator& e) {
  std::vector<double> v;
  v.reserve(e.parameters().size());
  for (const ParameterInfo& p : e.parameters())
    v.push_back(e.parameter(p.key));
  return v;
}

void fillEstimate(EstimateTelemetry& t, const EstimatorOutput& o, bool active) {
  t.active = active;
  t.valid = active && o.valid;
  t.q = o.q;
  t.qd = o.qd;
  t.qdd = o.qdd;
  t.has_tau_ext = o.has_tau_ext;
  t.tau_ext = o.tau_ext;
  t.nis = o.nis;
  t.has_innovation = o.has_innovation;
  if (o.has_innovation) {
    for (int j = 0; j < 6; ++j) {
      const double var = o.innovation_cov(j, j);
      t.innovation_norm(j) = var > 0.0 ? o.innovation(j) / std::sqrt(var) : 0.0;
    }
  } else {
    t.innovation_norm.setZero();
  }
}

std::string errnoName(int e) {
  switch (e) {
    case EPERM:
      return "EPERM";
    case EINVAL:
      return "EINVAL";
    case ENOMEM:
      return "ENOMEM";
    case EAGAIN:
      return "EAGAIN";
    default:
      return "errno " + std::to_string(e);
  }
}

}  // namespace

Engine::Engine(const DeviceModel& model, std::unique_ptr<DeviceIo> device,
               std::unique_ptr<Estimator> primary, EngineOptions options)
    : model_(model),
      options_(std::move(options)),
      period_(0.0),
      device_(std::move(device)),
      control_law_(model_),
      safety_(model_, options_.safety),
      hub_(std::make_shared<TelemetryHub>()),
      primary_(std::move(primary)) {
  if (!(options_.rate_hz >= kMinEngineRate && options_.rate_hz <= kMaxEngineRate)) {
    throw std::invalid_argument("engine rate " + std::to_string(options_.rate_hz) +
                                " Hz is out of range (expected " +
                                std::to_string(int(kMinEngineRate)) + " to " +
                                std::to_string(int(kMaxEngineRate)) + " Hz)");
  }
  period_ = 1.0 / options_.rate_hz;
  const double dev_rate = device_.backend().rateHz();
  if (std::abs(dev_rate - options_.rate_hz) > 1e-9 * options_.rate_hz) {
    throw std::invalid_argument("device '" + std::string(device_.backend().name()) + "' runs at " +
                                std::to_string(dev_rate) + " Hz but the engine at " +
                                std::to_string(options_.rate_hz) + " Hz (expected equal rates)");
  }
  if (options_.free_run && !device_.backend().simulated()) {
    throw std::invalid_argument("free run needs a simulated device, got '" +
                                std::string(device_.backend().name()) + "'");
  }
  if (!primary_) throw std::invalid_argument("engine: expected a primary estimator, got null");
  if (options_.rt_priority < 1 || options_.rt_priority > 99) {
    throw std::invalid_argument("rt_priority " + std::to_string(options_.rt_priority) +
                                " out of range (expected 1 to 99)");
  }
  if (!(options_.spin_s >= 0.0 && options_.spin_s <= 0.5 * period_)) {
    throw std::invalid_argument("spin_s " + std::to_string(options_.spin_s) +
                                " s out of range (expected 0 to half a period)");
  }
  if (const char* why = validate(options_.control)) {
    throw std::invalid_argument(std::string("control parameters: ") + why);
  }
  if (const char* why = validate(options_.safety)) {
    throw std::invalid_argument(std::string("safety limits: ") + why);
  }
  control_params_ = options_.control;
  shadow_[0] = primary_.get();
  shadow_values_[0] = parameterValues(*primary_);
  EstimatorTable table;
  table.primary = std::string(primary_->name());
  tables_.push_back(table);
  ack_log_.reserve(kAckLogSize);
}

Engine::~Engine() {
  stop();
  device_.disconnect();
  std::lock_guard lock(control_mutex_);
  collectLocked();
  // Commands never applied still own their estimators.
  Command cmd;
  while (commands_.tryPop(cmd))
    delete cmd.estimator;
}

void Engine::connect() {
  if (running()) throw std::runtime_error("connect: the engine is running");
  if (device_.state() != DeviceState::Disconnected) return;
  IoResult r = device_.connect();
  if (!r.ok()) throw std::runtime_error(std::string("connect: ") + r.reason);
  r = device_.enable();
  if (!r.ok()) {
    device_.disconnect();
    throw std::runtime_error(std::string("enable: ") + r.reason);
  }
  safety_.restart();
  have_q_ = false;
  estimators_started_ = false;
  tau_prev_.setZero();
}

void Engine::disconnect() {
  stop();
  device_.disconnect();
  force_enabled_ = false;
  force_flag_.store(false);
}

void Engine::start() {
  if (running() || worker_.joinable()) throw std::runtime_error("start: the engine is running");
  if (stepping_.load()) throw std::runtime_error("start: runCycles() is active");
  const DeviceState s = device_.state();
  if (s == DeviceState::Disconnected || s == DeviceState::Connecting) {
    throw std::runtime_error("start: the device is not connected (call connect() first)");
  }
  stop_requested_.store(false);
  realtime_done_.store(false);
  running_.store(true, std::memory_order_release);
  worker_ = std::thread([this] { threadMain(); });
  // The scheduler and memory-lock results are written by the worker before it cycles.
  while (!realtime_done_.load(std::memory_order_acquire))
    std::this_thread::yield();
}

void Engine::stop() {
  stop_requested_.store(true);
  if (worker_.joinable()) worker_.join();
  running_.store(false, std::memory_order_release);
}

bool Engine::wait() {
  if (!worker_.joinable()) return true;
  if (options_.max_cycles == 0) return false;
  worker_.join();
  running_.store(false, std::memory_order_release);
  return true;
}

void Engine::setupRealtime() {
  if (options_.lock_memory) {
    if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
      memory_locked_ = true;
      memory_lock_error_.clear();
    } else {
      memory_locked_ = false;
      memory_lock_error_ = errnoName(errno);
    }
  }
  if (options_.try_realtime && !options_.free_run) {
    sched_param sp{};
    sp.sched_priority = options_.rt_priority;
    const int rc = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp);
    if (rc == 0) {
      scheduler_ = "SCHED_FIFO " + std::to_string(options_.rt_priority);
    } else {
      scheduler_ = "SCHED_OTHER (" + errnoName(rc) + ")";
    }
  } else {
    scheduler_ = options_.free_run ? "SCHED_OTHER (free run)" : "SCHED_OTHER (not requested)";
  }
  // Pre-fault a generous stack region so the first cycles do not page-fault.
  volatile char stack_touch[64 * 1024];
  for (std::size_t i = 0; i < sizeof(stack_touch); i += 4096)
    stack_touch[i] = 0;
}

void Engine::threadMain() {
  setupRealtime();
  realtime_done_.store(true, std::memory_order_release);
  const auto period_ns = static_cast<std::int64_t>(std::llround(period_ * 1e9));
  const auto spin_ns = static_cast<std::int64_t>(std::llround(options_.spin_s * 1e9));
  std::uint64_t done = 0;
  if (options_.free_run) {
    while (!stop_requested_.load(std::memory_order_relaxed) &&
           (options_.max_cycles == 0 || done < options_.max_cycles)) {
      applyCommands();
      cycle(period_, 0.0, monotonicNow());
      ++done;
    }
  } else {
    std::int64_t next = monotonicNs() + period_ns;
    std::int64_t prev_wake = -1;
    while (!stop_requested_.load(std::memory_order_relaxed) &&
           (options_.max_cycles == 0 || done < options_.max_cycles)) {
      const timespec ts = toTimespec(next - spin_ns);
      while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
      }
      std::int64_t wake = monotonicNs();
      while (wake < next)
        wake = monotonicNs();
      const double latency = 1e-9 * static_cast<double>(wake - next);
      const double period = prev_wake < 0 ? period_ : 1e-9 * static_cast<double>(wake - prev_wake);
      prev_wake = wake;
      applyCommands();
      cycle(period, latency, 1e-9 * static_cast<double>(wake));
      ++done;
      next += period_ns;
      const std::int64_t now = monotonicNs();
      if (now > next + period_ns) {
        // More than a period behind: skip the missed periods instead of bursting through them.
        const std::int64_t behind = (now - next) / period_ns;
        next += behind * period_ns;
        skipped_.store(
            skipped_.load(std::memory_order_relaxed) + static_cast<std::uint64_t>(behind),
            std::memory_order_relaxed);
      }
    }
  }
  running_.store(false, std::memory_order_release);
}

void Engine::runCycles(std::uint64_t n) {
  if (running() || worker_.joinable()) throw std::runtime_error("runCycles: the engine is running");
  const DeviceState s = device_.state();
  if (s == DeviceState::Disconnected || s == DeviceState::Connecting) {
    throw std::runtime_error("runCycles: the device is not connected (call connect() first)");
  }
  stepping_.store(true);
  for (std::uint64_t i = 0; i < n; ++i) {
    applyCommands();
    cycle(period_, 0.0, monotonicNow());
  }
  stepping_.store(false);
}

void Engine::trip(FaultInfo f) {
  f.cycle = cycle_;
  f.t = sample_.t;
  active_fault_ = f;
  force_enabled_ = false;
  if (device_.state() == DeviceState::Enabled) device_.fault();
  fault_code_.store(f.code, std::memory_order_release);
  fault_count_.store(fault_count_.load(std::memory_order_relaxed) + 1, std::memory_order_release);
  fault_ring_.tryPush(f);
}

void Engine::computeHandle(const Vec7& q, const Vec7& qd, const Vec7& qdd, bool have_rates) {
  const Vec6 q6 = q.head<6>();
  const Vec6 qd6 = have_rates ? Vec6(qd.head<6>()) : Vec6::Zero();
  // Pose, Jacobian and J_dot q_dot from one delta state (exact bias acceleration).
  Vec6 jdot_qd;
  handle_.valid =
      handleKinematics(model_, q6, qd6, handle_.pose, handle_.J, jdot_qd) == KinStatus::Ok;
  if (!handle_.valid || !have_rates) {
    handle_.twist.setZero();
    handle_accel_.setZero();
    return;
  }
  handle_.twist = handle_.J * qd6;
  handle_accel_ = handle_.J * qdd.head<6>() + jdot_qd;
}

namespace {
// With HAPTICON_EIGEN_NO_MALLOC_CHECK, Eigen aborts on a heap allocation inside the cycle.
struct EigenNoMalloc {
#ifdef HAPTICON_EIGEN_NO_MALLOC_CHECK
  EigenNoMalloc() {
    Eigen::internal::set_is_malloc_allowed(false);
  }
  ~EigenNoMalloc() {
    Eigen::internal::set_is_malloc_allowed(true);
  }
#endif
};
}  // namespace

void Engine::cycle(double period, double wake_latency, double wake_time) {
  [[maybe_unused]] const EigenNoMalloc no_malloc{};
  const double t_start = monotonicNow();
  ++cycle_;
  const IoResult read = device_.read(sample_);
  bool usable = false;
  const FaultInfo measurement_fault = safety_.checkMeasurement(read, sample_, usable);

  if (usable) {
    if (!estimators_started_) {
      primary_->reset(sample_.q);
      for (auto& e : comparison_) {
        if (e) e->reset(sample_.q);
      }
      estimators_started_ = true;
    }
    EstimatorInput in;
    in.t = sample_.t;
    in.q_meas = sample_.q;
    in.tau_m = tau_prev_;
    primary_->step(in, primary_out_);
    for (std::size_t i = 0; i < comparison_.size(); ++i) {
      if (comparison_[i]) comparison_[i]->step(in, comparison_out_[i]);
    }
    last_q_ = sample_.q;
    have_q_ = true;
  }

  // The state the control law and the checks act on: the primary estimate, else the last
  // usable measurement at rest.
  const bool est_valid = primary_out_.valid;
  const Vec7 q = est_valid ? primary_out_.q : last_q_;
  const Vec7 qd = est_valid ? primary_out_.qd : Vec7::Zero();
  const Vec7 qdd = est_valid ? primary_out_.qdd : Vec7::Zero();
  computeHandle(q, qd, qdd, est_valid);

  ControlInput cin;
  cin.q = q;
  cin.qd = qd;
  cin.handle = handle_;
  control_law_.compute(cin, control_params_, control_out_);

  DeviceState state = device_.state();
  Vec7 tau = Vec7::Zero();
  if (state == DeviceState::Enabled && force_enabled_ && have_q_) tau = control_out_.tau;

  // Safety: the first failing check is this cycle's violation.
  FaultInfo violation = measurement_fault;
  if (!violation.tripped() && have_q_) violation = safety_.checkOutput(q, qd, est_valid, tau);
  violation_ = violation;
  if (estop_pending_) {
    estop_pending_ = false;
    if (state == DeviceState::Enabled) {
      FaultInfo f;
      f.code = FaultCode::EStop;
      f.text = describe(FaultCode::EStop);
      trip(f);
    }
  }
  if (violation.tripped() && device_.state() == DeviceState::Enabled) trip(violation);
  state = device_.state();

  if (state == DeviceState::Enabled) {
    const IoResult w = device_.write(tau);
    if (!w.ok()) {
      FaultInfo f;
      f.code = FaultCode::DeviceError;
      f.text = w.reason;
      trip(f);
      tau.setZero();
      device_.writeZero();
      state = device_.state();
    }
  } else {
    tau.setZero();
    if (state == DeviceState::Fault) device_.writeZero();
  }
  tau_prev_ = tau;
  if (sample_.has_truth) device_.backend().completeTruth(tau, sample_.truth);

  // Telemetry.
  TelemetrySample& s = telemetry_;
  s.t = sample_.t;
  s.cycle = cycle_ - 1;
  s.q_meas = sample_.q;
  s.measurement_usable = usable;
  s.read_status = static_cast<std::uint8_t>(read.status);
  fillEstimate(s.primary, primary_out_, true);
  for (std::size_t i = 0; i < comparison_.size(); ++i) {
    fillEstimate(s.comparison[i], comparison_out_[i], comparison_[i] != nullptr);
  }
  s.estimator_epoch = epoch_;
  s.tau = tau;
  s.tau_gravity = control_out_.tau_gravity;
  s.env_wrench = control_out_.wrench;
  s.wall_contact = control_out_.wall_contact;
  std::uint8_t mask = 0;
  for (int i = 0; i < kAllJoints; ++i) {
    if (control_out_.saturated[static_cast<std::size_t>(i)])
      mask |= static_cast<std::uint8_t>(1u << i);
  }
  s.saturated_mask = mask;
  s.handle_valid = handle_.valid;
  s.handle_position = handle_.pose.position;
  s.handle_rotation = handle_.pose.rotation;
  s.handle_twist = handle_.twist;
  s.handle_accel = handle_accel_;
  s.has_truth = sample_.has_truth;
  if (sample_.has_truth) {
    s.true_q = sample_.truth.state.q;
    s.true_qd = sample_.truth.state.qd;
    s.true_qdd = sample_.truth.qdd;
    s.true_tau_ext = sample_.truth.tau_ext;
    s.true_wrench = sample_.truth.wrench;
  }
  s.state = state;
  s.fault = state == DeviceState::Fault ? active_fault_.code : FaultCode::None;
  s.force_enabled = force_enabled_;
  s.period = period;
  s.wake_latency = wake_latency;
  const bool realtime = running() && !options_.free_run;
  s.compute = monotonicNow() - t_start;
  s.deadline_missed = realtime && (s.compute > period_ || wake_latency > period_);
  hub_->publish(s);

  const double compute = monotonicNow() - (realtime ? wake_time : t_start);
  compute_hist_.add(compute);
  if (realtime) {
    if (cycle_ > 1) jitter_hist_.add(std::abs(period - period_));
    latency_hist_.add(wake_latency);
    if (compute > period_ || wake_latency > period_) {
      missed_.store(missed_.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
    }
  }
  force_flag_.store(force_enabled_, std::memory_order_relaxed);
  sim_time_.store(sample_.t, std::memory_order_relaxed);
  cycles_done_.store(cycle_, std::memory_order_release);
}

// ---------------------------------------------------------------------------------------------
// Mailbox, worker side.

void Engine::ack(const Command& cmd, bool ok, const char* message, const FaultInfo& cause) {
  CommandAck a;
  a.seq = cmd.seq;
  a.type = cmd.type;
  a.ok = ok;
  a.cycle = cycle_;
  copyText(a.message, message);
  a.cause = cause;
  acks_.tryPush(a);
  last_applied_.store(cmd.seq, std::memory_order_release);
  commands_applied_.store(commands_applied_.load(std::memory_order_relaxed) + 1,
                          std::memory_order_relaxed);
}

void Engine::retire(Estimator* e) {
  if (e != nullptr && !retired_.tryPush(e)) {
    // Cannot happen with the control side's bookkeeping (see post()); never leak silently.
    std::terminate();
  }
}

void Engine::applyCommands() {
  Command cmd;
  for (int i = 0; i < kMaxCommandsPerCycle && commands_.tryPop(cmd); ++i)
    applyCommand(cmd);
}

void Engine::applyCommand(Command& cmd) {
  const DeviceState state = device_.state();
  switch (cmd.type) {
    case CommandType::EnableForce:
      if (state != DeviceState::Enabled) {
        ack(cmd, false,
            state == DeviceState::Fault ? "refused: device in fault (reset it first)"
                                        : "refused: drives are not enabled");
        return;
      }
      force_enabled_ = true;
      ack(cmd, true, "ok");
      return;
    case CommandType::DisableForce:
      force_enabled_ = false;
      ack(cmd, true, "ok");
      return;
    case CommandType::EmergencyStop:
      force_enabled_ = false;
      if (state == DeviceState::Enabled) {
        estop_pending_ = true;
        ack(cmd, true, "ok: emergency stop, torques zero from this cycle");
      } else {
        ack(cmd, true, "ok: drives already not producing torque");
      }
      return;
    case CommandType::ResetFault:
      if (state != DeviceState::Fault) {
        ack(cmd, false, "refused: device is not in fault");
        return;
      }
      if (violation_.tripped()) {
        ack(cmd, false, "refused: the cause persists", violation_);
        return;
      }
      if (const IoResult r = device_.reset(); !r.ok()) {
        ack(cmd, false, r.reason);  // the backend refuses: its cause persists
        return;
      }
      active_fault_ = {};
      fault_code_.store(FaultCode::None, std::memory_order_release);
      force_enabled_ = false;
      ack(cmd, true, "ok: fault cleared, force output off until enabled");
      return;
    case CommandType::EnableDrives: {
      if (state == DeviceState::Enabled) {
        ack(cmd, true, "ok: already enabled");
        return;
      }
      const IoResult r = device_.enable();
      ack(cmd, r.ok(), r.ok() ? "ok" : device_.lastError());
      return;
    }
    case CommandType::DisableDrives: {
      force_enabled_ = false;
      if (state == DeviceState::Configured) {
        ack(cmd, true, "ok: already disabled");
        return;
      }
      const IoResult r = device_.disable();
      if (state == DeviceState::Fault) {
        active_fault_ = {};
        fault_code_.store(FaultCode::None, std::memory_order_release);
      }
      ack(cmd, r.ok(), r.ok() ? "ok" : r.reason);
      return;
    }
    case CommandType::SetEstimatorParameter: {
      Estimator* e =
          cmd.slot < 0 ? primary_.get() : comparison_[static_cast<std::size_t>(cmd.slot)].get();
      if (e == nullptr) {
        ack(cmd, false, "refused: estimator slot is empty");
        return;
      }
      try {
        e->setParameter(std::string_view(cmd.key.data()), cmd.value);
        ack(cmd, true, "ok");
      } catch (const std::exception& ex) {
        ack(cmd, false, ex.what());
      }
      return;
    }
    case CommandType::SetPrimaryEstimator: {
      Estimator* incoming = cmd.estimator;
      cmd.estimator = nullptr;
      if (estimators_started_ && have_q_) incoming->reset(last_q_);
      retire(primary_.release());
      primary_.reset(incoming);
      primary_out_ = EstimatorOutput{};
      epoch_ = cmd.seq;
      ack(cmd, true, "ok");
      return;
    }
    case CommandType::SetComparisonEstimator: {
      Estimator* incoming = cmd.estimator;
      cmd.estimator = nullptr;
      auto& slot = comparison_[static_cast<std::size_t>(cmd.slot)];
      if (incoming != nullptr && estimators_started_ && have_q_) incoming->reset(last_q_);
      retire(slot.release());
      slot.reset(incoming);
      comparison_out_[static_cast<std::size_t>(cmd.slot)] = EstimatorOutput{};
      epoch_ = cmd.seq;
      ack(cmd, true, "ok");
      return;
    }
    case CommandType::SetControlParams:
      control_params_ = cmd.control;
      ack(cmd, true, "ok");
      return;
    case CommandType::SetSafetyLimits:
      safety_.setLimits(cmd.safety);
      ack(cmd, true, "ok");
      return;
  }
}

// ---------------------------------------------------------------------------------------------
// Control side.

void Engine::collectLocked() {
  CommandAck a;
  while (acks_.tryPop(a)) {
    if (ack_log_.size() == kAckLogSize) ack_log_.erase(ack_log_.begin());
    ack_log_.push_back(a);
  }
  FaultInfo f;
  while (fault_ring_.tryPop(f))
    fault_log_.push_back(f);
  Estimator* e = nullptr;
  while (retired_.tryPop(e))
    delete e;
}

const Estimator* Engine::shadowLocked(int slot) const {
  return shadow_[static_cast<std::size_t>(slot + 1)];
}

CommandTicket Engine::post(Command& cmd) {
  // Called with control_mutex_ held. Retired estimators are collected before every post, so
  // at most the commands in flight (<= CommandRing capacity) can retire one estimator each
  // before the next collection: the RetireRing (256) never fills.
  collectLocked();
  cmd.seq = next_seq_;
  if (!commands_.tryPush(cmd)) {
    CommandTicket t;
    t.error = "the engine's mailbox is full (the worker is not running or is stalled)";
    return t;
  }
  ++next_seq_;
  CommandTicket t;
  t.seq = cmd.seq;
  return t;
}

namespace {
CommandTicket refused(std::string why) {
  CommandTicket t;
  t.error = std::move(why);
  return t;
}
}  // namespace

CommandTicket Engine::enableForce(bool on) {
  std::lock_guard lock(control_mutex_);
  Command c;
  c.type = on ? CommandType::EnableForce : CommandType::DisableForce;
  return post(c);
}

CommandTicket Engine::emergencyStop() {
  std::lock_guard lock(control_mutex_);
  Command c;
  c.type = CommandType::EmergencyStop;
  return post(c);
}

CommandTicket Engine::resetFault() {
  std::lock_guard lock(control_mutex_);
  Command c;
  c.type = CommandType::ResetFault;
  return post(c);
}

CommandTicket Engine::enableDrives(bool on) {
  std::lock_guard lock(control_mutex_);
  Command c;
  c.type = on ? CommandType::EnableDrives : CommandType::DisableDrives;
  return post(c);
}

CommandTicket Engine::setEstimatorParameter(int slot, std::string_view key, double value) {
  std::lock_guard lock(control_mutex_);
  if (slot < -1 || slot >= kMaxComparisonEstimators) {
    return refused("estimator slot " + std::to_string(slot) + " out of range (expected -1 to " +
                   std::to_string(kMaxComparisonEstimators - 1) + ")");
  }
  const Estimator* e = shadowLocked(slot);
  if (e == nullptr) return refused("estimator slot " + std::to_string(slot) + " is empty");
  const ParameterInfo* info = nullptr;
  for (const ParameterInfo& p : e->parameters()) {
    if (p.key == key) info = &p;
  }
  if (info == nullptr) {
    std::string known;
    for (const ParameterInfo& p : e->parameters())
      known += (known.empty() ? "" : ", ") + p.key;
    return refused("estimator '" + std::string(e->name()) + "' has no parameter '" +
                   std::string(key) + "' (known: " + known + ")");
  }
  if (!std::isfinite(value) || value < info->min_value || value > info->max_value) {
    return refused("estimator '" + std::string(e->name()) + "' parameter '" + info->key +
                   "' = " + std::to_string(value) + " " + info->unit + " out of range (expected " +
                   std::to_string(info->min_value) + " to " + std::to_string(info->max_value) +
                   ")");
  }
  Command c;
  c.type = CommandType::SetEstimatorParameter;
  c.slot = slot;
  c.value = value;
  if (key.size() + 1 > c.key.size()) return refused("parameter key too long");
  std::copy(key.begin(), key.end(), c.key.begin());
  CommandTicket t = post(c);
  if (t.posted()) {
    auto& values = shadow_values_[static_cast<std::size_t>(slot + 1)];
    const std::size_t i = static_cast<std::size_t>(info - e->parameters().data());
    if (i < values.size()) values[i] = value;
  }
  return t;
}

CommandTicket Engine::setPrimaryEstimator(std::unique_ptr<Estimator> estimator) {
  std::lock_guard lock(control_mutex_);
  if (!estimator) return refused("setPrimaryEstimator: expected an estimator, got null");
  Command c;
  c.type = CommandType::SetPrimaryEstimator;
  c.estimator = estimator.get();
  std::vector<double> values = parameterValues(*estimator);  // before the worker owns it
  CommandTicket t = post(c);
  if (!t.posted()) return t;
  EstimatorTable table = tables_.back();
  table.primary = std::string(estimator->name());
  table.epoch = t.seq;
  shadow_values_[0] = std::move(values);
  shadow_[0] = estimator.release();
  if (tables_.size() == kTableLogSize) tables_.erase(tables_.begin());
  tables_.push_back(std::move(table));
  return t;
}

CommandTicket Engine::setComparisonEstimator(int slot, std::unique_ptr<Estimator> estimator) {
  std::lock_guard lock(control_mutex_);
  if (slot < 0 || slot >= kMaxComparisonEstimators) {
    return refused("comparison slot " + std::to_string(slot) + " out of range (expected 0 to " +
                   std::to_string(kMaxComparisonEstimators - 1) + ")");
  }
  Command c;
  c.type = CommandType::SetComparisonEstimator;
  c.slot = slot;
  c.estimator = estimator.get();
  std::vector<double> values = estimator ? parameterValues(*estimator) : std::vector<double>{};
  CommandTicket t = post(c);
  if (!t.posted()) return t;
  EstimatorTable table = tables_.back();
  table.comparison[static_cast<std::size_t>(slot)] =
      estimator ? std::string(estimator->name()) : std::string();
  table.epoch = t.seq;
  shadow_values_[static_cast<std::size_t>(slot + 1)] = std::move(values);
  shadow_[static_cast<std::size_t>(slot + 1)] = estimator.release();
  if (tables_.size() == kTableLogSize) tables_.erase(tables_.begin());
  tables_.push_back(std::move(table));
  return t;
}

CommandTicket Engine::setControlParams(const ControlParams& params) {
  if (const char* why = validate(params)) return refused(std::string("control parameters: ") + why);
  std::lock_guard lock(control_mutex_);
  Command c;
  c.type = CommandType::SetControlParams;
  c.control = params;
  return post(c);
}

CommandTicket Engine::setSafetyLimits(const SafetyLimits& limits) {
  if (const char* why = validate(limits)) return refused(std::string("safety limits: ") + why);
  std::lock_guard lock(control_mutex_);
  Command c;
  c.type = CommandType::SetSafetyLimits;
  c.safety = limits;
  return post(c);
}

std::optional<CommandAck> Engine::commandResult(std::uint64_t seq) {
  std::lock_guard lock(control_mutex_);
  collectLocked();
  for (auto it = ack_log_.rbegin(); it != ack_log_.rend(); ++it) {
    if (it->seq == seq) return *it;
  }
  return std::nullopt;
}

EngineStatus Engine::status() {
  std::lock_guard lock(control_mutex_);
  collectLocked();
  EngineStatus s;
  s.running = running();
  s.free_run = options_.free_run;
  s.rate_hz = options_.rate_hz;
  s.state = device_.state();
  s.force_enabled = force_flag_.load(std::memory_order_relaxed);
  s.fault = fault_code_.load(std::memory_order_acquire);
  s.fault_count = fault_count_.load(std::memory_order_acquire);
  s.cycles = cycles_done_.load(std::memory_order_acquire);
  s.missed_deadlines = missed_.load(std::memory_order_relaxed);
  s.skipped_periods = skipped_.load(std::memory_order_relaxed);
  s.sim_time = sim_time_.load(std::memory_order_relaxed);
  s.period_jitter_us = jitter_hist_.percentiles();
  s.compute_us = compute_hist_.percentiles();
  s.wake_latency_us = latency_hist_.percentiles();
  if (realtime_done_.load(std::memory_order_acquire)) {
    s.scheduler = scheduler_;
    s.memory_locked = memory_locked_;
    s.memory_lock_error = memory_lock_error_;
  } else {
    s.scheduler = "not started";
  }
  s.commands_applied = commands_applied_.load(std::memory_order_relaxed);
  return s;
}

std::vector<FaultInfo> Engine::faults() {
  std::lock_guard lock(control_mutex_);
  collectLocked();
  return fault_log_;
}

EstimatorTable Engine::estimatorTable(std::uint64_t epoch) {
  std::lock_guard lock(control_mutex_);
  for (auto it = tables_.rbegin(); it != tables_.rend(); ++it) {
    if (it->epoch == epoch) return *it;
  }
  return tables_.back();
}

EstimatorTable Engine::estimatorTable() {
  std::lock_guard lock(control_mutex_);
  return tables_.back();
}

std::vector<ParameterInfo> Engine::estimatorParameters(int slot) {
  std::lock_guard lock(control_mutex_);
  if (slot < -1 || slot >= kMaxComparisonEstimators) return {};
  const Estimator* e = shadowLocked(slot);
  return e != nullptr ? e->parameters() : std::vector<ParameterInfo>{};
}

std::vector<double> Engine::estimatorParameterValues(int slot) {
  std::lock_guard lock(control_mutex_);
  if (slot < -1 || slot >= kMaxComparisonEstimators) return {};
  if (shadowLocked(slot) == nullptr) return {};
  return shadow_values_[static_cast<std::size_t>(slot + 1)];
}

}  // namespace hapticon::core
