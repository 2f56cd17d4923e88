// SPDX-License-Identifier: MIT
#pragma once
// The remote robot of a teleoperation (docs/teleoperation.md, "The remote robot"): a 3-DoF end
// effector (a point mass with viscous friction) in the robot's own frame, moved by an impedance
// (PD) controller toward a reference that follows the master's handle, against a remote
// environment (a stiff wall and a soft object). It is the robot side of the link:
//
//   in:  the master's state, one MasterSample per packet (seq, device time, handle position and
//        the force rendered at the handle in that cycle: the state stream's seq, t,
//        handle.position and wrench_applied);
//   out: one RobotCommand per control period: the force for the master's hand (the command
//        port's wrench): the contact force measured at the end effector (position-force), or the
//        controller's coupling force (position-position).
//
// The reference x_ref is the registered master position x_r0 + s_m (x_m - x_m0), moved in steps
// through the robot's half of the passivity layer (RobotPassivity): the energy the network may
// deliver to the robot's side is bounded by the energy the operator put in at the handle, which
// the robot computes from the master's own state (the force held over a period times the
// handle's displacement), so no field is added to the packets. Its admittance-type controller
// shortens a step of the reference that would take more; the reference then drifts from the
// handle, and the drift compensator steps it back whenever that costs no energy beyond what is
// available (free motion costs none: Coelho et al. 2019's idea for this drift).
//
// Link loss: with no master sample for `hold_timeout`, the reference stops where it is (the
// robot holds its position) and `holding` is reported; the next sample re-registers the master
// (x_m0, x_r0 := now), so the robot resumes from where it stands, without a jump.
//
// Units SI; the robot frame is the master's base frame scaled by s_m (same axes). Threads: one
// owner; step() allocates nothing and throws nothing.

#include <cstdint>
#include <stdexcept>
#include <string>

#include "hapticon/core/model/types.hpp"

namespace hapticon::core::teleop {

enum class Architecture : std::uint8_t {
  PositionForce,     // the measured contact force goes back
  PositionPosition,  // the PD coupling force goes back
};

// The remote environment, robot frame.
struct RemoteEnvironment {
  // A one-sided wall: plane through wall_point with unit normal wall_normal into free space.
  bool wall = true;
  Vec3 wall_point = Vec3(-0.01, 0.0, 0.0);  // [m]
  Vec3 wall_normal = Vec3(1.0, 0.0, 0.0);
  double wall_stiffness = 10000.0;  // [N/m]
  double wall_damping = 5.0;        // [N·s/m], only while penetrating, never pulling
  // A soft object: a solid sphere, centre and radius [m].
  bool soft = true;
  Vec3 soft_centre = Vec3(-0.025, 0.04, 0.0);
  double soft_radius = 0.02;
  double soft_stiffness = 300.0;  // [N/m]
  double soft_damping = 2.0;      // [N·s/m]
};

struct RobotParams {
  double mass = 1.0;          // end effector [kg], each axis
  double friction = 2.0;      // viscous [N·s/m]
  double stiffness = 1500.0;  // PD: Kp [N/m]
  double damping = 100.0;     // PD: Kd [N·s/m]
  double max_force = 60.0;    // the controller's force is clamped to |F_c| <= this [N]
  double period = 1e-3;       // control period [s]
  int substeps = 5;           // integration steps per period
  Architecture architecture = Architecture::PositionForce;
  double motion_scale = 1.0;   // s_m: robot displacement per handle displacement, [0.1, 10]
  double force_scale = 1.0;    // s_f: force in the hand per robot force, [0.1, 10]; energy only
  double hold_timeout = 0.05;  // no master sample this long: hold [s]
  // The reference moves at most this fast [m/s]: a jump of the target (a burst of losses, a
  // master that jumps) becomes drift for the compensator, and the passivity half sees the contact
  // force build up instead of a step through a wall.
  double max_speed = 2.0;
  // The robot's half of the passivity layer and the drift compensator.
  bool passivity = true;
  bool drift_compensation = true;
  double drift_time_constant = 0.2;  // the compensator closes a drift with this time [s]
  double drift_max_speed = 0.05;     // at most this fast [m/s]
};

// Throws std::invalid_argument naming the field, its value and its range.
void validate(const RobotParams& p);
void validate(const RemoteEnvironment& e);

struct MasterSample {
  std::uint64_t seq = 0;
  double t = 0.0;                // master device time [s]
  Vec3 position = Vec3::Zero();  // handle point [m], master base frame
  Vec3 force = Vec3::Zero();     // rendered at the handle over this cycle [N]
  std::uint32_t generation = 0;  // changes when the master re-registers (a clutch)
};

struct RobotCommand {
  std::uint64_t seq = 0;
  double t = 0.0;              // robot time at sending [s]
  Vec3 force = Vec3::Zero();   // for the hand, before the master's force scaling [N]
  std::uint64_t echo_seq = 0;  // the newest master sample used
  double echo_t = 0.0;         // its device time [s]
  // The robot side's input energy to the network, E_in,r [J] in handle units (monotonic): the
  // master's half in two-port mode (MasterPort::remoteInput).
  double energy_in = 0.0;
};

// The robot's half of the passivity layer (docs/teleoperation.md, "The two halves"), in the
// master's units (energies [J] at the handle: the robot's work times s_f / s_m).
struct RobotPassivityState {
  double master_in = 0.0;   // E_in,m: the operator's energy into the network, from the state
  double master_out = 0.0;  // E_out,m: the network's energy out to the hand, from the state
  double robot_out = 0.0;   // E_out,r: delivered by the reference's steps to the robot side
  double robot_in = 0.0;    // E_in,r: given back by the robot side
  double dissipated = 0.0;  // taken out by the admittance controller
  std::uint64_t active_steps = 0;
  double observer() const { return master_in - robot_out; }  // W_r >= 0 while passive
};

struct RobotStatus {
  double t = 0.0;
  Vec3 position = Vec3::Zero();       // end effector [m]
  Vec3 velocity = Vec3::Zero();       // [m/s]
  Vec3 reference = Vec3::Zero();      // x_ref [m]
  Vec3 target = Vec3::Zero();         // the registered master position x_r0 + s_m (x_m - x_m0) [m]
  Vec3 contact_force = Vec3::Zero();  // from the environment on the end effector [N]
  Vec3 controller_force = Vec3::Zero();  // the PD's [N]
  bool wall_contact = false;
  bool soft_contact = false;
  bool holding = true;             // no master (yet, or lost): the reference holds
  bool registered = false;         // a master sample has been registered
  std::uint64_t samples = 0;       // master samples used
  std::uint64_t out_of_order = 0;  // master samples dropped: seq not newer
  std::uint64_t registrations = 0;
  RobotPassivityState passivity;
  double drift() const { return (target - reference).norm(); }  // [m]
};

class RemoteRobot {
 public:
  // Starts at rest at `start` [m]. Throws std::invalid_argument for bad parameters.
  RemoteRobot(const RobotParams& params, const RemoteEnvironment& env,
              const Vec3& start = Vec3::Zero());

  // A master sample arrived (any order; older or repeated seq are dropped).
  void receive(const MasterSample& s);
  // One control period from robot time t to t + period: the reference's step, the controller,
  // the dynamics; returns the command to send back.
  RobotCommand step();

  const RobotStatus& status() const { return status_; }
  const RobotParams& params() const { return params_; }
  // Changes the scales while running (validated; re-registers so nothing jumps).
  void setScales(double motion_scale, double force_scale);

 private:
  void registerMaster(const MasterSample& s);
  void observeMaster(const MasterSample& s);
  Vec3 referenceStep();
  Vec3 compensationStep(const Vec3& port_force) const;
  Vec3 limitStep(const Vec3& step, const Vec3& port_force);
  Vec3 portForce() const;
  Vec3 controllerForce(const Vec3& reference_velocity) const;
  void integrate(const Vec3& controller_force);
  Vec3 environmentForce(const Vec3& x, const Vec3& v, bool* wall, bool* soft) const;

  RobotParams params_;
  RemoteEnvironment env_;
  RobotStatus status_;
  MasterSample last_;  // the newest master sample taken
  bool have_last_ = false;
  bool reregister_ = true;         // the next sample registers the master
  double last_sample_time_ = 0.0;  // robot time of the last sample taken [s]
  Vec3 master_origin_ = Vec3::Zero();
  Vec3 robot_origin_ = Vec3::Zero();
  Vec3 commanded_ = Vec3::Zero();  // the target the reference had stepped toward [m]
  std::uint64_t seq_ = 0;
};

}  // namespace hapticon::core::teleop
