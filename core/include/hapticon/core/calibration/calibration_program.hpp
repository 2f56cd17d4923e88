// SPDX-License-Identifier: MIT
#pragma once
// CalibrationProgram: the motion of the calibration (docs/calibration.md), run by the engine in
// place of its control law (engine/torque_program.hpp). It drives the device by itself, slowly
// and within caps, and records what the identification (calibration.hpp) needs:
//   homing    all 7 joints seek their lower stops at once, push into them with a torque ramp
//             (up and down), then the same at the upper stops: (q, τ) samples in contact;
//   gravity   N static poses over the workspace, each approached from both sides and held by a
//             joint-space PID with integral action until still: mean q and holding torque;
//   friction  constant-speed sweeps along one joint-space path, forward and back, at three
//             speeds: mean torque and speed over the constant-speed part;
//   check     (the short verification) a touch of the lower stops and a few new poses.
// Every step has a timeout; the program never commands more than its torque cap, aborts when a
// joint leaves the joint box (the limits plus the offset allowance and the stop deflection) or
// moves faster than its speed cap, and the engine's own checks and e-stop still apply.
//
// The plan (poses, paths, gains, caps) is made at construction from the description the engine
// runs and a seed, with every record buffer preallocated: step() never allocates.
//
// Threads: as TorqueProgram. The records are read by the control thread once the program is
// over (state() Done or Aborted), after the engine has handed it back.

#include <cstdint>
#include <string>
#include <vector>

#include "hapticon/core/engine/torque_program.hpp"
#include "hapticon/core/model/device_model.hpp"
#include "hapticon/core/model/dynamics.hpp"

namespace hapticon::core {

struct CalibrationSteps {
  bool homing = true;
  bool gravity = true;
  bool friction = true;
  bool check = false;  // runs last, on the model the program was built with
};
// "homing,gravity,friction,check" -> steps; throws std::invalid_argument naming a bad token.
CalibrationSteps parseCalibrationSteps(const std::string& list);
std::string toString(const CalibrationSteps& s);

struct CalibrationSettings {
  CalibrationSteps steps;
  std::uint64_t seed = 1;
  int gravity_poses = 20;               // 20..60
  int check_poses = 3;                  // 3..20
  double speed_cap = 2.0;               // peak joint speed of moves [rad/s] (the gripper too)
  double seek_speed = 0.15;             // speed into a stop [rad/s]
  double push_fraction = 0.2;           // highest push into a stop, x motors.torque_limit
  double torque_fraction = 0.6;         // torque cap of the program, x motors.torque_limit
  double offset_allowance_deg = 5.0;    // how far from its nominal place a stop may be [deg]
  double step_timeout = 8.0;            // longest time one step may take [s]
  double approach_deg = 2.0;            // gravity poses: approached from ±this [deg]
};
// Checks the settings; nullptr when valid, else a reason (a string literal).
const char* validate(const CalibrationSettings& s);

// One sample in contact with the stops (every 10 ms of a push ramp): all joints at once.
struct StopSample {
  int side = -1;  // -1 lower stops, +1 upper stops
  int ramp = 1;   // +1 pushing harder, -1 easing off (friction and damping change sign)
  Vec7 q = Vec7::Zero();
  Vec7 tau = Vec7::Zero();
};
// One held pose.
struct PoseSample {
  int pose = 0;         // index in the plan's pose list
  int approach = -1;    // approached from below (-1) or above (+1)
  bool still = false;   // settled within the step's time
  bool check = false;   // a check pose (not used for the fit)
  Vec7 target = Vec7::Zero();
  Vec7 q = Vec7::Zero();    // mean measured angles over the recording window [rad]
  Vec7 tau = Vec7::Zero();  // mean commanded torque [N·m]
  double speed_max = 0.0;   // max |q_dot| in the window [rad/s]
};
// One constant-speed pass of a friction sweep.
struct SweepSample {
  int level = 0;      // speed level (0 slowest)
  int direction = 1;  // +1 forward (A -> B), -1 back
  Vec7 q = Vec7::Zero();    // mean angles over the window
  Vec7 qd = Vec7::Zero();   // mean rates [rad/s]
  Vec7 tau = Vec7::Zero();  // mean torque [N·m]
  int samples = 0;
};

class CalibrationProgram final : public TorqueProgram {
 public:
  // `model` is the description the engine runs (its gravity model feeds forward; its limits are
  // the nominal stops). Throws std::invalid_argument for invalid settings or when no valid plan
  // exists (no reachable poses). rate_hz: the engine's rate.
  CalibrationProgram(const DeviceModel& model, const CalibrationSettings& settings, double rate_hz);

  ProgramState step(const ProgramInput& in, Vec7& tau) override;
  void abort(const char* reason) override;

  const CalibrationSettings& settings() const { return settings_; }
  const DeviceModel& model() const { return model_; }
  // Planned device time of the whole program [s] (an estimate; settling may take longer).
  double plannedDuration() const { return planned_duration_; }
  // Device time from the first step to the end [s].
  double duration() const { return t_end_ - t_start_; }

  // Records (read once the program is over).
  const std::vector<StopSample>& stopSamples() const { return stops_; }
  int stopSampleCount() const { return n_stops_; }
  const std::vector<PoseSample>& poseSamples() const { return poses_; }
  int poseSampleCount() const { return n_poses_; }
  const std::vector<SweepSample>& sweepSamples() const { return sweeps_; }
  int sweepSampleCount() const { return n_sweeps_; }
  // Device time at which each planned segment began (NaN: not reached), and the segments.
  const std::vector<double>& segmentStarts() const { return segment_start_; }
  // The planned gravity and check poses (joint targets).
  const std::vector<Vec7>& gravityPoses() const { return gravity_targets_; }
  const std::vector<Vec7>& checkPoses() const { return check_targets_; }
  // Torque caps per joint [N·m], and the joint box [rad].
  const Vec7& torqueCap() const { return tau_cap_; }
  const Vec7& boxLower() const { return box_lo_; }
  const Vec7& boxUpper() const { return box_hi_; }

  enum class Kind : std::uint8_t { Move, Hold, Seek, Push, Sweep };
  struct Segment {
    Kind kind = Kind::Move;
    const char* phase = "";
    Vec7 target = Vec7::Zero();  // Move/Hold/Sweep end; Seek/Push: direction per joint (±1)
    double speed = 0.0;          // Sweep: fraction of the speed cap
    int pose = -1;               // Hold: pose index
    int approach = 0;            // Hold: approach side
    bool check = false;          // Hold: a check pose
    int level = 0;               // Sweep: speed level
    int direction = 0;           // Sweep: +1 / -1
    int side = 0;                // Seek/Push: -1 lower, +1 upper
  };

 private:
  void plan();
  void addMove(const Vec7& target, const char* phase);
  void addHold(const Vec7& target, int pose, int approach, bool check, const char* phase);
  void addStops(int side, const char* phase);
  void beginSegment(const ProgramInput& in);
  // The PID with the feed-forward ff (the static load at in.q, computed once per cycle).
  Vec7 pid(const ProgramInput& in, const Vec7& ref, const Vec7& ref_rate, const Vec7& ff);
  Vec7 feedForward(const Vec7& q);
  bool finish(const char* reason);  // abort from inside; returns false
  bool guard(const ProgramInput& in);

  DeviceModel model_;
  CalibrationSettings settings_;
  double dt_;
  Vec7 kp_, kd_, ki_;
  Vec7 tau_cap_, push_cap_;
  Vec7 box_lo_, box_hi_;
  Vec7 speed_cap_;
  Vec7 home_;
  std::vector<Vec7> gravity_targets_;
 public:
  const std::vector<Segment>& segments() const { return segments_; }
 private:
  std::vector<Vec7> check_targets_;
  Vec7 sweep_a_, sweep_b_;
  std::vector<Segment> segments_;
  double planned_duration_ = 0.0;

  // Run state (worker).
  bool started_ = false;
  std::size_t seg_ = 0;
  double seg_t0_ = 0.0;     // device time the segment began
  double seg_len_ = 0.0;    // Move/Sweep duration [s]
  Vec7 seg_from_ = Vec7::Zero();
  Vec7 ref_ = Vec7::Zero();
  Vec7 integral_ = Vec7::Zero();
  std::array<bool, kAllJoints> contact_{};
  Vec7 hold_q_sum_ = Vec7::Zero();
  Vec7 hold_tau_sum_ = Vec7::Zero();
  Vec7 hold_qd_sum_ = Vec7::Zero();
  double hold_speed_max_ = 0.0;
  int hold_n_ = 0;
  double still_since_ = -1.0;
  Vec7 still_q_ = Vec7::Zero();
  bool recording_ = false;
  double record_t0_ = 0.0;
  int decim_ = 0;
  Vec7 last_tau_ = Vec7::Zero();
  double t_start_ = 0.0, t_end_ = 0.0;
  DynamicsWorkspace ws_;

  std::vector<double> segment_start_;
  std::vector<StopSample> stops_;
  int n_stops_ = 0;
  std::vector<PoseSample> poses_;
  int n_poses_ = 0;
  std::vector<SweepSample> sweeps_;
  int n_sweeps_ = 0;
};

}  // namespace hapticon::core
