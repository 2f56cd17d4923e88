// SPDX-License-Identifier: MIT
#pragma once
// External wrench commands: forces from outside the console (a client on the command port,
// docs/streams.md, "Commands in") rendered in the operator's hand as tau += J_h^T w, and
// tau_7 += F * gripper_lever for the gripper force F, on top of the control law, before its
// per-joint clamp.
//
// Safety (ExternalWrenchShaper, applied by the engine's worker each cycle):
//   - each axis of the command is capped (ExternalCommandLimits: force [N], torque [N·m],
//     gripper force [N]);
//   - the applied wrench moves toward the capped command at most force_rate [N/s] and
//     torque_rate [N·m/s] per axis (the gripper force at force_rate);
//   - a command older than `timeout` fades linearly to zero over `fade`, from the value applied
//     when it timed out (the fade is not rate-limited, so it always ends in `fade`);
//   - a command from the sender of the last one whose seq is not newer is dropped (the receiver
//     drops these already; the engine checks again);
//   - nothing is rendered unless the device is enabled, force output is on, the handle's
//     kinematics are valid and no program runs; when rendering stops the held command is
//     dropped and the applied wrench is zero at once (e-stop and faults zero the torque anyway).
//
// Threads: ExternalWrenchCommand is plain data, posted by one producer thread (the command
// receiver) through Engine::postExternalWrench. The shaper belongs to the worker.

#include <cstdint>

#include "hapticon/core/model/device_model.hpp"
#include "hapticon/core/model/types.hpp"

namespace hapticon::core {

struct ExternalWrenchCommand {
  std::uint32_t sender = 0;    // the receiver's id of the client (changes with the client)
  std::uint64_t seq = 0;       // the sender's sequence number (increasing)
  double t_send = 0.0;         // the sender's CLOCK_MONOTONIC at sending [s] (0: unknown)
  double t_receive = 0.0;      // CLOCK_MONOTONIC when received [s] (0: when the engine takes it)
  Vec6 wrench = Vec6::Zero();  // (f [N]; n [N·m]) at the handle point, base frame
  // The gripper force at the finger pad [N], positive toward a larger gripper angle (opening);
  // rendered as tau_7 = gripper_force * ExternalCommandLimits::gripper_lever.
  double gripper_force = 0.0;
};

// The external command in one cycle (TelemetrySample::external).
struct ExternalWrenchTelemetry {
  bool active = false;  // a command is held (fresh or fading)
  bool fading = false;  // older than the timeout, fading to zero
  bool fresh = false;   // taken from the mailbox this cycle
  std::uint32_t sender = 0;
  std::uint64_t seq = 0;          // of the held command
  double t_send = 0.0;            // its send time (sender's CLOCK_MONOTONIC) [s]
  double age = 0.0;               // since it was received [s]
  Vec6 demanded = Vec6::Zero();   // as received (f [N]; n [N·m]), base frame
  Vec6 applied = Vec6::Zero();    // after caps, rate limit and fade, added to J_h^T w
  double gripper_demanded = 0.0;  // gripper force [N]
  double gripper_applied = 0.0;   // gripper force [N], rendered as tau_7 = F * gripper_lever
  bool capped = false;            // some axis of the demand exceeded its cap
  bool rate_limited = false;      // some axis is still ramping toward the capped demand
  std::uint64_t accepted = 0;     // commands taken since construction
  std::uint64_t stale = 0;        // dropped by the engine: seq not newer than the sender's last
  std::uint64_t timeouts = 0;     // commands that timed out (fades started)
  // CLOCK_MONOTONIC just after this cycle's torque write [s]: with t_send, the latency from a
  // command's send to the torque written (same machine).
  double t_written = 0.0;
};

// The gripper force [N] no command may exceed, so that none can fault the gripper from rest
// (docs/streams.md, "The gripper's cap"). From rest, a force F held across the gripper's whole
// range Δ (joint 7's limits) [rad] gives it the kinetic energy F·ℓ·Δ (ℓ the lever [m], no
// friction counted); asking that twice that (a stop that gives all of it back, then a second
// push across the range) stays below ½·I·v² at the speed limit v [rad/s], I the gripper's
// inertia [kg·m²], gives F ≤ I·v² / (4·ℓ·Δ): the gripper stays below v/√2 on a first push.
double safeGripperForce(const DeviceModel& m, double speed_limit);
// `limits` with the gripper's cap lowered to safeGripperForce(m, speed_limit) where above it (the
// engine renders these).
ExternalCommandLimits withSafeGripperCap(ExternalCommandLimits limits, const DeviceModel& m,
                                         double speed_limit);

// The speed governor (docs/streams.md, "Caps that cannot fault the device"): an external
// command may drive a joint faster only while it is slow. Per joint, with tau = J^T w (joint 7:
// the gripper torque), where tau_i pushes along the joint's estimated rate qd_i, the command is
// scaled by s_i = clamp((v_i - |qd_i|) / (v_i - v_i/3), 0, 1): whole below v_i/3, none from v_i
// on, v_i = kGovernorFraction times the speed limit. The wrench takes the smallest s_i of joints
// 1-6, the gripper its own. Forces against the motion (a wall, a brake) pass whole. So from rest
// no command reaches a stop faster than about v_i, whatever its size within the caps.
inline constexpr double kGovernorFraction = 0.1;
void governExternalCommand(const Mat6& J, const Vec7& qd, const Vec7& speed_limit, Vec6& wrench,
                           double& gripper_torque);

class ExternalWrenchShaper {
 public:
  // period: the engine's cycle [s].
  ExternalWrenchShaper(const ExternalCommandLimits& limits, double period)
      : limits_(limits), period_(period) {}

  // A command taken from the mailbox; delay: its age when taken [s]. False (counted in `stale`)
  // when its seq is not newer than the last one from the same sender.
  bool accept(const ExternalWrenchCommand& cmd, double delay);
  // One cycle. allowed: the engine may render force now. Returns the wrench and the gripper
  // torque [N·m] (the applied gripper force times the lever) to add, zero when not allowed; then
  // ages the held command by one period.
  void step(bool allowed, Vec6& wrench, double& gripper_torque);
  // Drops the held command (the applied wrench is zero from the next step).
  void drop();

  const ExternalWrenchTelemetry& state() const { return state_; }
  ExternalWrenchTelemetry& state() { return state_; }

 private:
  ExternalCommandLimits limits_;
  double period_;
  ExternalWrenchCommand cmd_;
  double delay_ = 0.0;       // the held command's age when taken [s]
  std::uint64_t steps_ = 0;  // cycles since
  bool have_last_ = false;
  std::uint32_t last_sender_ = 0;
  std::uint64_t last_seq_ = 0;
  Vec6 fade_from_ = Vec6::Zero();
  double fade_from_gripper_ = 0.0;
  ExternalWrenchTelemetry state_;
};

}  // namespace hapticon::core
