// SPDX-License-Identifier: MIT
#include "hapticon/core/engine/external_wrench.hpp"

#include <algorithm>
#include <cmath>

namespace hapticon::core {

namespace {

double clampAbs(double x, double cap, bool& capped) {
  if (!std::isfinite(x)) {
    capped = true;
    return 0.0;
  }
  if (x > cap) {
    capped = true;
    return cap;
  }
  if (x < -cap) {
    capped = true;
    return -cap;
  }
  return x;
}

// Moves `applied` toward `target` by at most `step`; true when it could not reach it.
bool approach(double& applied, double target, double step) {
  const double d = target - applied;
  if (d > step) {
    applied += step;
    return true;
  }
  if (d < -step) {
    applied -= step;
    return true;
  }
  applied = target;
  return false;
}

}  // namespace

bool ExternalWrenchShaper::accept(const ExternalWrenchCommand& cmd, double delay) {
  if (have_last_ && cmd.sender == last_sender_ && cmd.seq <= last_seq_) {
    ++state_.stale;
    return false;
  }
  have_last_ = true;
  last_sender_ = cmd.sender;
  last_seq_ = cmd.seq;
  cmd_ = cmd;
  ++state_.accepted;
  state_.active = true;
  state_.fading = false;
  state_.fresh = true;
  state_.sender = cmd.sender;
  state_.seq = cmd.seq;
  state_.t_send = cmd.t_send;
  delay_ = std::max(0.0, delay);
  steps_ = 0;
  state_.age = delay_;
  state_.demanded = cmd.wrench;
  state_.gripper_demanded = cmd.gripper_force;
  return true;
}

double safeGripperForce(const DeviceModel& m, double speed_limit) {
  const double range = m.limits.upper(6) - m.limits.lower(6);
  const double lever = m.commands.gripper_lever;
  const double inertia = m.inertia.gripper_inertia;
  if (!(range > 0.0 && lever > 0.0 && inertia > 0.0 && speed_limit > 0.0)) return 0.0;
  return inertia * speed_limit * speed_limit / (4.0 * lever * range);
}

ExternalCommandLimits withSafeGripperCap(ExternalCommandLimits limits, const DeviceModel& m,
                                         double speed_limit) {
  limits.gripper_cap = std::min(limits.gripper_cap, safeGripperForce(m, speed_limit));
  return limits;
}

namespace {

// The governor's factor for a joint torque tau at rate v [rad/s], governed up to v_stop.
double governorScale(double tau, double v, double v_stop) {
  if (!(tau * v > 0.0)) return 1.0;  // at rest, or against the motion
  const double v_free = v_stop / 3.0;
  return std::clamp((v_stop - std::abs(v)) / (v_stop - v_free), 0.0, 1.0);
}

}  // namespace

void governExternalCommand(const Mat6& J, const Vec7& qd, const Vec7& speed_limit, Vec6& wrench,
                           double& gripper_torque) {
  const Vec6 tau = J.transpose() * wrench;
  double s = 1.0;
  for (int i = 0; i < 6; ++i)
    s = std::min(s, governorScale(tau(i), qd(i), kGovernorFraction * speed_limit(i)));
  wrench *= s;
  gripper_torque *= governorScale(gripper_torque, qd(6), kGovernorFraction * speed_limit(6));
}

void ExternalWrenchShaper::drop() {
  state_.active = false;
  state_.fading = false;
  state_.applied.setZero();
  state_.gripper_applied = 0.0;
}

void ExternalWrenchShaper::step(bool allowed, Vec6& wrench, double& gripper_torque) {
  ExternalWrenchTelemetry& s = state_;
  // The age in this cycle, counted in periods (not summed), so the fade ends on the cycle it
  // should.
  if (s.active) s.age = delay_ + static_cast<double>(steps_++) * period_;
  if (!allowed || !s.active) {
    drop();
    s.capped = false;
    s.rate_limited = false;
  } else {
    bool capped = false;
    Vec6 target;
    for (int i = 0; i < 3; ++i) {
      target(i) = clampAbs(cmd_.wrench(i), limits_.force_cap(i), capped);
      target(i + 3) = clampAbs(cmd_.wrench(i + 3), limits_.torque_cap(i), capped);
    }
    const double target_gripper = clampAbs(cmd_.gripper_force, limits_.gripper_cap, capped);
    s.capped = capped;
    if (s.age <= limits_.timeout) {
      bool limited = false;
      for (int i = 0; i < 3; ++i) {
        limited |= approach(s.applied(i), target(i), limits_.force_rate * period_);
        limited |= approach(s.applied(i + 3), target(i + 3), limits_.torque_rate * period_);
      }
      limited |= approach(s.gripper_applied, target_gripper, limits_.force_rate * period_);
      s.rate_limited = limited;
    } else {
      if (!s.fading) {
        s.fading = true;
        ++s.timeouts;
        fade_from_ = s.applied;
        fade_from_gripper_ = s.gripper_applied;
      }
      s.rate_limited = false;
      const double scale = std::max(0.0, 1.0 - (s.age - limits_.timeout) / limits_.fade);
      if (scale <= 1e-9) {
        drop();
      } else {
        s.applied = fade_from_ * scale;
        s.gripper_applied = fade_from_gripper_ * scale;
      }
    }
  }
  wrench = s.applied;
  gripper_torque = s.gripper_applied * limits_.gripper_lever;
}

}  // namespace hapticon::core
