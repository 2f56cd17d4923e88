// SPDX-License-Identifier: MIT
// The engine's lifecycle: construction and validation, connect/disconnect, the worker thread
// (start/stop, real-time set-up, the timed loop), stepped mode and the status read-out. The
// cycle itself is in engine_cycle.cpp, the mailbox in engine_mailbox.cpp and the estimator
// slots in engine_estimators.cpp.
#include "hapticon/core/engine/engine.hpp"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <time.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <thread>

#include "engine/engine_detail.hpp"

namespace hapticon::core {

using detail::monotonicNow;

namespace {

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
  wall_period_ = period_;
  external_ = ExternalWrenchShaper(model_.commands, period_);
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
  safety_.setMissTolerance(device_.backend().missTolerance());
  miss_tolerance_.store(safety_.missingTrip() - 1);
  adapt_with_force_ = options_.adapt_with_force;
  adapt_with_force_flag_.store(adapt_with_force_);
  async_tuning_ = !options_.free_run;
  prepareTuning(*primary_);
  tune_list_.push_back(primary_.get());
  shadow_[0] = primary_.get();
  shadow_values_[0] = detail::parameterValues(*primary_);
  EstimatorTable table;
  table.primary = std::string(primary_->name());
  tables_.push_back(table);
  ack_log_.reserve(detail::kAckLogSize);
}

Engine::~Engine() {
  stop();
  device_.disconnect();
  std::lock_guard lock(control_mutex_);
  collectLocked();
  // Commands never applied still own their estimators.
  Command cmd;
  while (commands_.tryPop(cmd)) {
    delete cmd.estimator;
    delete cmd.program;
  }
  delete program_;
  TorqueProgram* p = nullptr;
  while (programs_done_.tryPop(p))
    delete p;
  std::lock_guard tune_lock(tune_mutex_);
  tune_list_.clear();  // the tuning thread is stopped; the worker's estimators go with it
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
  tau_hold_.setZero();
  missed_run_ = 0;
  missed_samples_.store(0);
  late_samples_.store(0);
  longest_gap_.store(0);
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
  startTuning();
}

void Engine::stop() {
  stop_requested_.store(true);
  if (worker_.joinable()) worker_.join();
  running_.store(false, std::memory_order_release);
  stopTuning();
}

bool Engine::wait() {
  if (!worker_.joinable()) return true;
  if (options_.max_cycles == 0 && !options_.stop_at_device_end) return false;
  worker_.join();
  running_.store(false, std::memory_order_release);
  stopTuning();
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
  DeviceIo& io = device_.backend();
  wall_period_ = period_;
  const bool stop_at_end = options_.stop_at_device_end;
  auto more = [&] {
    return !stop_requested_.load(std::memory_order_relaxed) &&
           (options_.max_cycles == 0 || done < options_.max_cycles) &&
           !(stop_at_end && io.finished());
  };
  if (options_.free_run) {
    while (more()) {
      applyCommands();
      cycle(period_, 0.0, monotonicNow());
      if (sample_.hold) {
        // A paused replay: no sample is due until it resumes. Free run is never real time, so
        // wait a little instead of spinning a core on read().
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
        continue;
      }
      ++done;
    }
  } else {
    std::int64_t step_ns = period_ns;  // the wall-clock period: 1/rate over the time scale
    std::int64_t next = monotonicNs() + step_ns;
    std::int64_t prev_wake = -1;
    while (more()) {
      const timespec ts = toTimespec(next - spin_ns);
      while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
      }
      std::int64_t wake = monotonicNs();
      while (wake < next)
        wake = monotonicNs();
      const double latency = 1e-9 * static_cast<double>(wake - next);
      wall_period_ = 1e-9 * static_cast<double>(step_ns);
      const double period =
          prev_wake < 0 ? wall_period_ : 1e-9 * static_cast<double>(wake - prev_wake);
      prev_wake = wake;
      applyCommands();
      cycle(period, latency, 1e-9 * static_cast<double>(wake));
      ++done;
      // The device's pace (a replay's speed) scales the wall-clock period.
      const double scale = io.timeScale();
      step_ns =
          scale == 1.0 || !(scale > 0.0)
              ? period_ns
              : std::max<std::int64_t>(1, std::llround(double(period_ns) / scale));
      next += step_ns;
      const std::int64_t now = monotonicNs();
      if (now > next + step_ns) {
        // More than a period behind: skip the missed periods instead of bursting through them.
        const std::int64_t behind = (now - next) / step_ns;
        next += behind * step_ns;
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
    runPendingTunesInline();
  }
  stepping_.store(false);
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
  s.adapt_with_force = adapt_with_force_flag_.load(std::memory_order_relaxed);
  s.tuning_thread = tuner_.joinable();
  s.tuning_searches = tune_searches_.load(std::memory_order_relaxed);
  s.missed_samples = missed_samples_.load(std::memory_order_relaxed);
  s.late_samples = late_samples_.load(std::memory_order_relaxed);
  s.longest_gap_cycles = longest_gap_.load(std::memory_order_relaxed);
  s.miss_tolerance = miss_tolerance_.load(std::memory_order_relaxed);
  s.external_accepted = external_accepted_.load(std::memory_order_relaxed);
  s.external_stale = external_stale_.load(std::memory_order_relaxed);
  s.external_timeouts = external_timeouts_.load(std::memory_order_relaxed);
  s.external_active = external_active_.load(std::memory_order_relaxed);
  const auto passivity = [](const PassivityAtomics& a) {
    PassivityStatus p;
    p.enabled = a.enabled.load(std::memory_order_relaxed);
    p.energy = a.energy.load(std::memory_order_relaxed);
    p.min_energy = a.min_energy.load(std::memory_order_relaxed);
    p.dissipated = a.dissipated.load(std::memory_order_relaxed);
    p.active_cycles = a.active_cycles.load(std::memory_order_relaxed);
    p.observations = a.observations.load(std::memory_order_relaxed);
    return p;
  };
  s.passivity_environment = passivity(env_passivity_);
  s.passivity_external = passivity(ext_passivity_);
  return s;
}

}  // namespace hapticon::core
