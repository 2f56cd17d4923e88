// SPDX-License-Identifier: MIT
// One engine cycle, the real-time step (docs/architecture.md, "One engine cycle"): read,
// check, estimate, handle kinematics, control law, check, write, publish. Runs on the worker
// (or on the caller in stepped mode): no allocation, lock or I/O beyond the device's transfer.
#include <algorithm>
#include <cmath>
#include <cstdint>

#include "engine/engine_detail.hpp"
#include "hapticon/core/engine/engine.hpp"
#include "hapticon/core/model/kinematics.hpp"

namespace hapticon::core {

using detail::monotonicNow;

namespace {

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
  t.restarts = o.restarts;
  t.last_restart = o.last_restart;
  t.restarted = active && o.restarted;
  if (o.has_innovation) {
    for (int j = 0; j < 6; ++j) {
      const double var = o.innovation_cov(j, j);
      t.innovation_norm(j) = var > 0.0 ? o.innovation(j) / std::sqrt(var) : 0.0;
    }
  } else {
    t.innovation_norm.setZero();
  }
}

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

void Engine::trip(FaultInfo f) {
  f.cycle = cycle_;
  f.t = sample_.t;
  active_fault_ = f;
  force_enabled_ = false;
  if (program_ != nullptr) endProgram(f.text);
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

void Engine::cycle(double period, double wake_latency, double wake_time) {
  [[maybe_unused]] const EigenNoMalloc no_malloc{};
  const double t_start = monotonicNow();
  ++cycle_;
  // The newest external wrench command, if one came since the last cycle.
  external_.state().fresh = false;
  if (external_slot_.take(external_cmd_)) {
    const double delay = external_cmd_.t_receive > 0.0 ? t_start - external_cmd_.t_receive : 0.0;
    external_.accept(external_cmd_, delay);
  }
  sample_.has_late = false;
  sample_.hold = false;
  sample_.restart = false;
  const IoResult read = device_.read(sample_);
  if (read.ok() && sample_.hold) {  // a paused replay: no sample due, nothing to do
    --cycle_;
    return;
  }
  if (read.ok() && sample_.restart) {  // the device's time starts over (a replay's loop, seek)
    safety_.restart();
    estimators_started_ = false;
  }
  // The description's encoder zeros come off every reading before anything else sees it.
  if (read.ok() && !sample_.recorded) sample_.q -= model_.encoders.zero_offset;
  // A late sample (the previous cycle's, in after its wait budget) steps the estimators at its
  // own time before this cycle's sample.
  bool late_used = false;
  if (sample_.has_late && estimators_started_) {
    sample_.late_q -= model_.encoders.zero_offset;
    if (safety_.checkLate(sample_.late_t, sample_.late_q)) {
      holdAdaptation();
      EstimatorInput in;
      in.t = sample_.late_t;
      in.q_meas = sample_.late_q;
      in.tau_m = tau_prev_;
      primary_->step(in, primary_out_);
      for (std::size_t i = 0; i < comparison_.size(); ++i) {
        if (comparison_[i]) comparison_[i]->step(in, comparison_out_[i]);
      }
      last_q_ = sample_.late_q;
      est_cycle_ = cycle_ - 1;
      late_used = true;
      late_samples_.store(late_samples_.load(std::memory_order_relaxed) + 1,
                          std::memory_order_relaxed);
    }
  }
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
    holdAdaptation();
    EstimatorInput in;
    in.t = sample_.t;
    in.q_meas = sample_.q;
    in.tau_m = sample_.has_tau ? sample_.tau : tau_prev_;
    tau_input_ = in.tau_m;
    primary_->step(in, primary_out_);
    for (std::size_t i = 0; i < comparison_.size(); ++i) {
      if (comparison_[i]) comparison_[i]->step(in, comparison_out_[i]);
    }
    last_q_ = sample_.q;
    have_q_ = true;
    est_cycle_ = cycle_;
  }
  // A missing sample the watchdog tolerates is a late sample, not a fault: this cycle runs on
  // the primary estimate predicted to now and writes the last fresh torque scaled toward zero.
  const int missing = safety_.missingCount();
  const bool predicted = missing > 0 && !measurement_fault.tripped() && have_q_;
  if (missing > 0) {
    ++missed_run_;
    missed_samples_.store(missed_samples_.load(std::memory_order_relaxed) + 1,
                          std::memory_order_relaxed);
    if (missed_run_ > longest_gap_.load(std::memory_order_relaxed))
      longest_gap_.store(missed_run_, std::memory_order_relaxed);
  } else {
    missed_run_ = 0;
  }

  // The state the control law and the checks act on: the primary estimate (predicted over a
  // gap: q + qd dt + qdd dt^2 / 2, qd + qdd dt), else the last usable measurement at rest.
  const bool est_valid = primary_out_.valid;
  Vec7 q = est_valid ? primary_out_.q : last_q_;
  Vec7 qd = est_valid ? primary_out_.qd : Vec7::Zero();
  const Vec7 qdd = est_valid ? primary_out_.qdd : Vec7::Zero();
  if (predicted && est_valid && cycle_ > est_cycle_) {
    const double dt = static_cast<double>(cycle_ - est_cycle_) * period_;
    q += qd * dt + qdd * (0.5 * dt * dt);
    qd += qdd * dt;
  }
  computeHandle(q, qd, qdd, est_valid);

  ControlInput cin;
  cin.q = q;
  cin.qd = qd;
  cin.handle = handle_;
  DeviceState state = device_.state();
  const bool render_external = state == DeviceState::Enabled && force_enabled_ && have_q_ &&
                               handle_.valid && program_ == nullptr && !estop_pending_;
  external_.step(render_external, cin.external_wrench, cin.external_gripper);
  const bool render_environment = state == DeviceState::Enabled && force_enabled_ && have_q_ &&
                                  program_ == nullptr && !estop_pending_;
  passivityStage(render_environment, render_external, cin);
  control_law_.compute(cin, control_params_, control_out_);

  Vec7 tau = Vec7::Zero();
  if (state == DeviceState::Enabled && force_enabled_ && have_q_) tau = control_out_.tau;
  if (program_ != nullptr && state == DeviceState::Enabled && force_enabled_ && have_q_) {
    ProgramInput pin;
    pin.t = sample_.t;
    pin.dt = period_;
    pin.q = last_q_;
    pin.qd = qd;
    pin.qd_valid = est_valid;
    const ProgramState ps = program_->step(pin, tau);
    if (ps == ProgramState::Done || ps == ProgramState::Aborted) endProgram(nullptr);
  }

  double predicted_scale = 1.0;
  if (predicted) {
    // Linearly toward zero, reaching it in the cycle that would trip: (N + 1 - k) / (N + 1) at
    // the k-th of N tolerated misses (N = 2: 2/3, 1/3, then the fault's zero).
    const int tolerated = safety_.missingTrip() - 1;
    predicted_scale = std::max(0.0, 1.0 - static_cast<double>(missing) / (tolerated + 1));
    tau = tau_hold_ * predicted_scale;
  }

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
  external_.state().t_written = monotonicNow();
  if (state != DeviceState::Enabled) external_.drop();
  {
    const ExternalWrenchTelemetry& x = external_.state();
    external_accepted_.store(x.accepted, std::memory_order_relaxed);
    external_stale_.store(x.stale, std::memory_order_relaxed);
    external_timeouts_.store(x.timeouts, std::memory_order_relaxed);
    external_active_.store(x.active, std::memory_order_relaxed);
  }
  {
    const bool written = state == DeviceState::Enabled && force_enabled_ && have_q_ &&
                         program_ == nullptr;
    holdPassivity(written, written && render_external, predicted_scale, predicted, cin);
  }
  tau_prev_ = tau;
  if (!predicted) tau_hold_ = tau;
  if (sample_.has_truth) device_.backend().completeTruth(tau, sample_.truth);

  // Telemetry.
  TelemetrySample& s = telemetry_;
  s.t = sample_.t;
  s.cycle = cycle_ - 1;
  s.q_meas = sample_.q;
  s.measurement_usable = usable;
  s.read_status = static_cast<std::uint8_t>(read.status);
  s.predicted = predicted;
  s.late_used = late_used;
  s.missed_run = missed_run_;
  s.missed_total = missed_samples_.load(std::memory_order_relaxed);
  s.longest_gap = longest_gap_.load(std::memory_order_relaxed);
  fillEstimate(s.primary, primary_out_, true);
  if (predicted && est_valid) {
    s.primary.q = q;  // what the control law and the checks used: the prediction
    s.primary.qd = qd;
  }
  for (std::size_t i = 0; i < comparison_.size(); ++i) {
    fillEstimate(s.comparison[i], comparison_out_[i], comparison_[i] != nullptr);
  }
  s.estimator_epoch = epoch_;
  fillSelfTune(s.self_tune);
  s.tau = tau;
  s.tau_gravity = control_out_.tau_gravity;
  s.tau_motor = sample_.recorded && sample_.has_tau ? sample_.tau : tau;
  s.tau_input = tau_input_;
  s.env_wrench = control_out_.wrench;
  s.external = external_.state();
  publishPassivity(s);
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
  s.program_active = program_ != nullptr;
  s.period = period;
  s.wake_latency = wake_latency;
  s.t_mono = t_start;
  const bool realtime = running() && !options_.free_run;
  s.compute = monotonicNow() - t_start;
  // Against the wall-clock period (1/rate over a replay's speed).
  const double wall = wall_period_;
  s.deadline_missed = realtime && (s.compute > wall || wake_latency > wall);
  hub_->publish(s);

  const double compute = monotonicNow() - (realtime ? wake_time : t_start);
  compute_hist_.add(compute);
  if (realtime) {
    if (cycle_ > 1) jitter_hist_.add(std::abs(period - wall));
    latency_hist_.add(wake_latency);
    if (compute > wall || wake_latency > wall) {
      missed_.store(missed_.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
    }
  }
  force_flag_.store(force_enabled_, std::memory_order_relaxed);
  sim_time_.store(sample_.t, std::memory_order_relaxed);
  cycles_done_.store(cycle_, std::memory_order_release);
}

}  // namespace hapticon::core
