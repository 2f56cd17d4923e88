// SPDX-License-Identifier: MIT
#include "hapticon/core/engine/safety.hpp"

#include <algorithm>
#include <cmath>

namespace hapticon::core {

std::string_view toString(FaultCode c) {
  switch (c) {
    case FaultCode::None:
      return "none";
    case FaultCode::EStop:
      return "estop";
    case FaultCode::JointLimit:
      return "joint_limit";
    case FaultCode::Velocity:
      return "velocity";
    case FaultCode::Torque:
      return "torque";
    case FaultCode::NonFinite:
      return "non_finite";
    case FaultCode::Jump:
      return "jump";
    case FaultCode::MissingSample:
      return "missing_sample";
    case FaultCode::StaleSample:
      return "stale_sample";
    case FaultCode::DeviceError:
      return "device_error";
  }
  return "unknown";
}

const char* describe(FaultCode c) {
  switch (c) {
    case FaultCode::None:
      return "no fault";
    case FaultCode::EStop:
      return "emergency stop pressed";
    case FaultCode::JointLimit:
      return "joint beyond its limit (value, limit in rad)";
    case FaultCode::Velocity:
      return "joint velocity over the limit (rad/s)";
    case FaultCode::Torque:
      return "commanded torque not finite or over the motor limit (N*m)";
    case FaultCode::NonFinite:
      return "measured position is NaN or infinite";
    case FaultCode::Jump:
      return "implausible jump of a measured position in one cycle (rad)";
    case FaultCode::MissingSample:
      return "device read failed or reported invalid joints for too many cycles";
    case FaultCode::StaleSample:
      return "device sample time not advancing for too many cycles";
    case FaultCode::DeviceError:
      return "device backend error";
  }
  return "unknown fault";
}

const char* validate(const SafetyLimits& l) {
  if (!std::isfinite(l.joint_limit_margin) || l.joint_limit_margin < 0.0) {
    return "joint_limit_margin must be >= 0 [rad]";
  }
  if (!l.velocity_limit.allFinite() || (l.velocity_limit.array() <= 0.0).any()) {
    return "velocity_limit must be > 0 [rad/s]";
  }
  if (!std::isfinite(l.torque_limit_factor) || l.torque_limit_factor <= 0.0) {
    return "torque_limit_factor must be > 0";
  }
  if (!std::isfinite(l.jump_threshold) || l.jump_threshold <= 0.0) {
    return "jump_threshold must be > 0 [rad]";
  }
  if (l.watchdog_cycles < 1) return "watchdog_cycles must be >= 1";
  return nullptr;
}

SafetySupervisor::SafetySupervisor(const DeviceModel& model, const SafetyLimits& limits)
    : model_(&model), limits_(limits) {}

void SafetySupervisor::restart() {
  missing_ = 0;
  stale_ = 0;
  have_time_ = false;
  have_ref_.fill(false);
  ref_age_.setZero();
}

namespace {
FaultInfo makeFault(FaultCode code, int joint, double value, double limit) {
  FaultInfo f;
  f.code = code;
  f.joint = joint;
  f.value = value;
  f.limit = limit;
  f.text = describe(code);
  return f;
}
}  // namespace

FaultInfo SafetySupervisor::checkMeasurement(const IoResult& read, const DeviceSample& sample,
                                             bool& usable) {
  usable = false;
  for (int i = 0; i < kAllJoints; ++i)
    ++ref_age_(i);

  bool all_valid = read.ok();
  for (bool v : sample.valid)
    all_valid = all_valid && v;
  if (!all_valid) {
    ++missing_;
    if (missing_ >= missingTrip()) {
      FaultInfo f = makeFault(FaultCode::MissingSample, -1, missing_, missingTrip());
      if (!read.ok()) f.text = read.reason;  // the backend's own words (a literal)
      return f;
    }
    return {};
  }
  missing_ = 0;

  FaultInfo result;
  // Non-finite values first: they are the most serious and make the other checks meaningless.
  for (int i = 0; i < kAllJoints; ++i) {
    if (!std::isfinite(sample.q(i))) {
      return makeFault(FaultCode::NonFinite, i, sample.q(i), 0.0);
    }
  }

  if (have_time_ && !(sample.t > last_t_)) {
    ++stale_;
    if (stale_ >= limits_.watchdog_cycles) {
      result = makeFault(FaultCode::StaleSample, -1, stale_, limits_.watchdog_cycles);
    }
  } else {
    stale_ = 0;
  }
  const bool advancing = stale_ == 0;
  have_time_ = true;
  last_t_ = sample.t;

  bool jumped = false;
  for (int i = 0; i < kAllJoints; ++i) {
    const auto k = static_cast<std::size_t>(i);
    if (have_ref_[k]) {
      const double dq = std::abs(sample.q(i) - ref_q_(i));
      const double allowed = limits_.jump_threshold * std::max(1, ref_age_(i));
      if (dq > allowed && !jumped) {
        jumped = true;
        if (!result.tripped()) result = makeFault(FaultCode::Jump, i, dq, allowed);
      }
    }
    ref_q_(i) = sample.q(i);
    ref_age_(i) = 0;
    have_ref_[k] = true;
  }
  usable = advancing && !jumped;
  return result;
}

bool SafetySupervisor::checkLate(double t, const Vec7& q) {
  if (!q.allFinite()) return false;
  if (have_time_ && !(t > last_t_)) return false;
  for (int i = 0; i < kAllJoints; ++i) {
    if (!have_ref_[static_cast<std::size_t>(i)]) continue;
    if (std::abs(q(i) - ref_q_(i)) > limits_.jump_threshold * std::max(1, ref_age_(i)))
      return false;
  }
  have_time_ = true;
  last_t_ = t;
  ref_q_ = q;
  ref_age_.setZero();
  have_ref_.fill(true);
  return true;
}

FaultInfo SafetySupervisor::checkOutput(const Vec7& q, const Vec7& qd, bool have_velocity,
                                        const Vec7& tau) const {
  const DeviceModel& m = *model_;
  for (int i = 0; i < kAllJoints; ++i) {
    const double lo = m.limits.lower(i) - limits_.joint_limit_margin;
    const double hi = m.limits.upper(i) + limits_.joint_limit_margin;
    if (!(q(i) >= lo)) return makeFault(FaultCode::JointLimit, i, q(i), lo);
    if (!(q(i) <= hi)) return makeFault(FaultCode::JointLimit, i, q(i), hi);
  }
  if (have_velocity) {
    for (int i = 0; i < kAllJoints; ++i) {
      if (!(std::abs(qd(i)) <= limits_.velocity_limit(i))) {
        return makeFault(FaultCode::Velocity, i, qd(i), limits_.velocity_limit(i));
      }
    }
  }
  for (int i = 0; i < kAllJoints; ++i) {
    const double lim = m.motors.torque_limit(i) * limits_.torque_limit_factor * (1.0 + 1e-12);
    if (!(std::abs(tau(i)) <= lim)) return makeFault(FaultCode::Torque, i, tau(i), lim);
  }
  return {};
}

}  // namespace hapticon::core
