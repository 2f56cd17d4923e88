// SPDX-License-Identifier: MIT
#pragma once
// SafetySupervisor: the engine's checks, run every cycle (also while in fault, so a reset can be
// refused while the cause persists).
//
// Measurement checks (after read, before estimation):
//   - watchdog: a read that is not ok or has a joint flagged invalid is a missing sample; a sample
//     whose time does not advance is stale; `watchdog_cycles` consecutive missing (or stale)
//     samples trip MissingSample (StaleSample); a backend with its own count of tolerated
//     missing samples (DeviceIo::missTolerance, setMissTolerance) sets the missing trip to that
//     count + 1 (the engine rides out the tolerated ones on its prediction: docs/architecture.md);
//   - NaN/Inf in any joint trips NonFinite at once;
//   - |q_k - q_prev| over jump_threshold * (cycles since q_prev) trips Jump, where q_prev is the
//     last finite sample of that joint (so a one-sample spike trips at the spike and the cause
//     clears one cycle after the signal is steady again).
// Output checks (after the control law, before write):
//   - joint limits: the primary estimate q (measured q while no estimate) beyond
//     [lower - joint_limit_margin, upper + joint_limit_margin] trips JointLimit;
//   - velocity: |q_dot| of the primary estimate over velocity_limit trips Velocity;
//   - torque: a commanded torque that is not finite or over torque_limit_factor x
//     DeviceModel::motors.torque_limit trips Torque (a second line behind the control law's
//     saturation).
// EStop is raised by the operator's command (the engine reports it through the same FaultInfo).
//
// Threads: belongs to the engine's worker thread; every method is real-time safe.

#include <cstdint>
#include <string_view>

#include "hapticon/core/engine/device_io.hpp"
#include "hapticon/core/model/device_model.hpp"
#include "hapticon/core/model/types.hpp"

namespace hapticon::core {

enum class FaultCode : std::uint8_t {
  None,
  EStop,
  JointLimit,
  Velocity,
  Torque,
  NonFinite,
  Jump,
  MissingSample,
  StaleSample,
  DeviceError,  // the backend refused a write or a transition while enabled
};
std::string_view toString(FaultCode c);  // e.g. "joint_limit"
// One-line explanation of a code (a string literal), e.g. "joint beyond its limit".
const char* describe(FaultCode c);

struct FaultInfo {
  FaultCode code = FaultCode::None;
  int joint = -1;      // 0-based joint index, -1 when not joint-specific
  double value = 0.0;  // the offending value (rad, rad/s, N·m, s, or cycles), SI
  double limit = 0.0;  // the threshold it crossed, same unit
  std::uint64_t cycle = 0;
  double t = 0.0;         // device time of the cycle [s]
  const char* text = "";  // describe(code), or the backend's reason for DeviceError

  bool tripped() const { return code != FaultCode::None; }
};

struct SafetyLimits {
  double joint_limit_margin = degToRad(3.0);   // tolerance beyond the description's limits [rad]
  Vec7 velocity_limit = Vec7::Constant(30.0);  // [rad/s]
  double torque_limit_factor = 1.0;            // x motors.torque_limit
  double jump_threshold = 1.0;                 // max |Δq| per cycle [rad]
  int watchdog_cycles = 3;                     // consecutive missing/stale samples to trip
};

// Checks a limit set; nullptr when valid, else a reason (a string literal).
const char* validate(const SafetyLimits& l);

class SafetySupervisor {
 public:
  SafetySupervisor(const DeviceModel& model, const SafetyLimits& limits);

  void setLimits(const SafetyLimits& limits) { limits_ = limits; }
  // The device backend's own count of tolerated missing samples (DeviceIo::missTolerance): when
  // >= 0 the watchdog trips on missing sample tolerance + 1 instead of watchdog_cycles, so the
  // engine and the backend fault in the same cycle. < 0: watchdog_cycles.
  void setMissTolerance(int tolerance) { miss_tolerance_ = tolerance; }
  // Consecutive missing samples that trip MissingSample (stale samples keep watchdog_cycles).
  int missingTrip() const {
    return miss_tolerance_ >= 0 ? miss_tolerance_ + 1 : limits_.watchdog_cycles;
  }
  const SafetyLimits& limits() const { return limits_; }
  // Forgets the watchdog counters and the jump reference (after reconnecting).
  void restart();

  // Measurement checks. `usable` is set when the sample can be fed to the estimators
  // (read ok, all joints valid and finite, time advancing, no jump).
  FaultInfo checkMeasurement(const IoResult& read, const DeviceSample& sample, bool& usable);
  // A late sample (DeviceSample::has_late), checked before this cycle's checkMeasurement: true
  // when it can be fed to the estimators (finite, later than the last sample fed, no jump
  // against the last finite sample of each joint); it then becomes the jump reference. Never
  // trips: the late sample's cycle was counted missing already.
  bool checkLate(double t, const Vec7& q);
  // Output checks on the state estimate (q [rad], q_dot [rad/s]; q_dot unchecked when
  // !have_velocity) and the commanded torque [N·m].
  FaultInfo checkOutput(const Vec7& q, const Vec7& qd, bool have_velocity, const Vec7& tau) const;

  int missingCount() const { return missing_; }
  int staleCount() const { return stale_; }

 private:
  const DeviceModel* model_;
  SafetyLimits limits_;
  int missing_ = 0;
  int stale_ = 0;
  int miss_tolerance_ = -1;
  bool have_time_ = false;
  double last_t_ = 0.0;
  Vec7 ref_q_ = Vec7::Zero();
  Eigen::Matrix<int, 7, 1> ref_age_ = Eigen::Matrix<int, 7, 1>::Zero();  // cycles since ref_q_
  std::array<bool, kAllJoints> have_ref_{};
};

}  // namespace hapticon::core
