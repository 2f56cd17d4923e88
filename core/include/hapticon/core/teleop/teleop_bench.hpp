// SPDX-License-Identifier: MIT
#pragma once
// The teleoperation bench (docs/teleoperation.md, "The bench"): a simulated master, a link in
// each direction and the remote robot in one simulated time base, for one operator script,
// deterministic for a seed. `hapticon-cli teleop-bench` runs it for a table of round trips.
//
// The master: the handle point as a mass (the reference device's reflected translational
// inertia at its start pose, given by the caller) with the device's own damping, held by an
// operator's hand (a spring-damper to the hand's target, the script) and pushed by the network's
// force through the engine's own command path: ExternalWrenchShaper (caps, rate limit, timeout
// and fade, the description's `commands` limits) and then the master's passivity half
// (MasterPort). Every cycle the master sends its state (seq, t, handle position, force rendered)
// and the robot sends its command (the force) back, each through its DelayLine.
//
// The script (TeleopScript): cycles of 10 s, each free motion in a Lissajous figure, a press on
// the remote wall held 3 s, a press on the soft object held 2 s, and a rest; a final rest of 1 s.
//
// Threads: runTeleopBench is a pure function of its options (allocates; not real-time).

#include <cstdint>
#include <string>
#include <vector>

#include "hapticon/core/model/device_model.hpp"
#include "hapticon/core/model/types.hpp"
#include "hapticon/core/teleop/link_model.hpp"
#include "hapticon/core/teleop/master_port.hpp"
#include "hapticon/core/teleop/remote_robot.hpp"

namespace hapticon::core::teleop {

struct MasterParams {
  Mat3 mass = Mat3::Identity() * 0.3;  // reflected translational inertia of the handle [kg]
  double damping = 0.0;                // the device's own [N·s/m]
  double hand_stiffness = 300.0;       // the operator's grasp [N/m]
  double hand_damping = 10.0;          // [N·s/m]
  double rate_hz = 1000.0;
  double force_scale = 1.0;  // s_f, applied to the robot's force before the command path
  ExternalCommandLimits limits;
  MasterPortParams port;
};

// The hand's target over time, master base frame (relative to the start).
// The hand holds the handle with its grasp impedance (MasterParams) around this target: in a
// hold the target is below the contact surface, so the hand presses with the grasp's spring.
struct HandTarget {
  Vec3 position = Vec3::Zero();  // [m]
  Vec3 velocity = Vec3::Zero();  // [m/s]
};
// The ends of the holds within a script's 10 s cycle [s].
inline constexpr double kWallHoldEnd = 6.2;
inline constexpr double kSoftHoldEnd = 9.2;
enum class ScriptPhase : std::uint8_t { Free, WallApproach, WallHold, SoftApproach, SoftHold };

struct ScriptParams {
  int cycles = 6;                          // 10 s each
  double final_rest = 1.0;                 // [s]
  double wall_depth = 0.0225;              // the hand's target below the start in the wall hold [m]
  double soft_depth = 0.0125;              // below soft_above in the soft hold [m]
  Vec3 soft_above = Vec3(0.0, 0.04, 0.0);  // where the hand goes above the soft object [m]
  double free_amplitude = 0.02;            // Lissajous half-amplitude [m]
};

class TeleopScript {
 public:
  explicit TeleopScript(const ScriptParams& p) : p_(p) {}
  double duration() const { return 10.0 * p_.cycles + p_.final_rest; }
  HandTarget at(double t, ScriptPhase* phase = nullptr) const;
  const ScriptParams& params() const { return p_; }

 private:
  ScriptParams p_;
};

struct BenchOptions {
  MasterParams master;
  RobotParams robot;
  RemoteEnvironment environment;
  LinkParams forward;   // master -> robot
  LinkParams backward;  // robot -> master
  ScriptParams script;
  bool layer = true;      // both halves of the passivity layer and the drift compensator
  bool two_port = false;  // the master's half takes the robot's input energy (else one-port)
  std::uint64_t seed = 1;
};

// Figures of one run (docs/teleoperation.md, "What the bench measures").
struct BenchResult {
  double duration = 0.0;  // simulated [s]
  std::uint64_t cycles = 0;
  // Stability: the handle's peak to peak along any axis from 1 s after the robot touched the
  // wall to the end of each wall hold; the largest over the holds [m]; and for the soft object.
  double wall_oscillation_pp = 0.0;
  double wall_oscillation_late_pp = 0.0;  // the same over each wall hold's last second [m]
  double soft_oscillation_pp = 0.0;
  double observer_min = 0.0;       // the master port's lowest W [J]
  double observer_end = 0.0;       // W at the end [J]
  double dissipated_master = 0.0;  // by the master's controller [J]
  double dissipated_robot = 0.0;   // by the robot's [J]
  // Steady contact: the force in the hand against the remote one (times s_f), mean over the last
  // 0.5 s of each wall hold; the worst relative error over the holds.
  double hand_force = 0.0;    // [N], of the worst hold
  double remote_force = 0.0;  // [N], of the same hold, times s_f
  double force_error = 0.0;   // |hand - remote| / remote
  // Drift: |robot - registered handle position| at the end, at rest [m]; and the most the
  // reference drifted from the target at any time [m].
  double drift_end = 0.0;
  double drift_max = 0.0;
  // Transparency.
  double contact_force_rms_error = 0.0;  // hand vs s_f * remote force over the wall holds [N]
  double free_tracking_rms = 0.0;        // |robot - s_m handle| in free motion [m]
  double peak_hand_force = 0.0;          // [N]
  double peak_remote_force = 0.0;        // [N]
  double peak_handle_speed = 0.0;        // [m/s]
  // The link and the command path.
  std::uint64_t forward_sent = 0, forward_lost = 0, backward_sent = 0, backward_lost = 0;
  std::uint64_t command_timeouts = 0;  // the shaper's fades started
  std::uint64_t robot_holds = 0;       // registrations after the first (link loss)
  std::uint64_t master_active_cycles = 0;
  std::uint64_t robot_active_steps = 0;
  int wall_holds = 0;   // wall holds in which the robot touched the wall
  bool stable = false;  // wall_oscillation_pp <= 0.5 mm and observer_min >= -1 mJ
};

// Throws std::invalid_argument (or LinkParamsError) for bad options.
BenchResult runTeleopBench(const BenchOptions& options);

// The reference device's reflected translational inertia at the handle point at q [kg]:
// (J_v B^-1 J_v^T)^-1 with J_v the linear rows of the handle Jacobian.
Mat3 reflectedMass(const DeviceModel& model, const Vec7& q);

}  // namespace hapticon::core::teleop
