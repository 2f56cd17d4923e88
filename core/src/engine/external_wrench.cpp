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
