// SPDX-License-Identifier: MIT
#pragma once
// ControlLaw: the torque the engine commands each cycle (haptic rendering):
//   tau = [G(q) - tau_s(q)]            gravity compensation from the model (springs subtracted)
//       + J_h^T (w_env + w_ext)        Cartesian virtual environment and the external wrench
//                                      commanded from outside (external_wrench.hpp) at the handle
//       + tau_7,ext                    the external gripper torque
//       + K_j (q_set - q) - D_j q_dot  joint-space spring to a set point
// with w_env = (f; 0), f the sum of a virtual wall and a Cartesian spring to a set point, then
// clamped per joint to DeviceModel::motors.torque_limit (unless ControlParams::saturate is off).
//
// Virtual wall: a plane through `wall_point` with unit normal `wall_normal` pointing into free
// space. Penetration d = -(n·(x - wall_point)) > 0 gives f = (k d - b n·v) n, never pulling
// (f·n >= 0): a one-sided spring-damper.
//
// Threads: a ControlLaw belongs to the engine's worker thread; compute() is real-time safe.
// ControlParams is plain data copied through the engine's mailbox.

#include <array>

#include "hapticon/core/haptics/passivity.hpp"
#include "hapticon/core/model/device_model.hpp"
#include "hapticon/core/model/kinematics.hpp"
#include "hapticon/core/model/types.hpp"

namespace hapticon::core {

enum class SpringMode : std::uint8_t { Off, Joint, Cartesian };

struct ControlParams {
  bool gravity_compensation = true;

  bool wall_enabled = false;
  Vec3 wall_point = Vec3::Zero();           // a point on the wall [m], base frame
  Vec3 wall_normal = Vec3(0.0, 0.0, -1.0);  // unit normal into free space, base frame
  double wall_stiffness = 2000.0;           // [N/m]
  double wall_damping = 5.0;                // [N·s/m]

  SpringMode spring_mode = SpringMode::Off;
  Vec7 joint_setpoint = Vec7::Zero();      // [rad]
  Vec7 joint_stiffness = Vec7::Zero();     // [N·m/rad]
  Vec7 joint_damping = Vec7::Zero();       // [N·m·s/rad]
  Vec3 cartesian_setpoint = Vec3::Zero();  // handle point set point [m], base frame
  double cartesian_stiffness = 0.0;        // [N/m]
  double cartesian_damping = 0.0;          // [N·s/m]

  bool saturate = true;  // clamp to the motors' torque limits (tests may turn it off)

  // Time-domain passivity (haptics/passivity.hpp, the engine's passivity stage) per rendering
  // path: the virtual environment above (the wall and the Cartesian spring; off by default, so
  // that its force is the closed form) and the external command path (a client on the command
  // port or the haptic scene; on by default). The observers run either way.
  PassivityParams environment_passivity{false};
  PassivityParams external_passivity{true};
};

// Checks a parameter set; returns nullptr when valid, else a reason (a string literal).
const char* validate(const ControlParams& p);

// The handle's state the environment acts on (computed once per cycle by the engine).
struct HandleState {
  bool valid = false;         // kinematics succeeded at q
  HandlePose pose;            // [m], base frame
  Mat6 J = Mat6::Zero();      // geometric Jacobian J_h(q)
  Vec6 twist = Vec6::Zero();  // (v [m/s]; omega [rad/s]), base frame
};

struct ControlInput {
  Vec7 q = Vec7::Zero();   // [rad]
  Vec7 qd = Vec7::Zero();  // [rad/s]
  HandleState handle;
  // An external wrench to render at the handle point (f [N]; n [N·m]), base frame, already
  // capped and shaped by the engine, and a gripper torque [N·m] (joint 7).
  Vec6 external_wrench = Vec6::Zero();
  double external_gripper = 0.0;
  // The passivity controller's force on the environment (f [N], base frame): added to the
  // wall's and the spring's, part of ControlOutput::wrench.
  Vec3 environment_correction = Vec3::Zero();
};

struct ControlOutput {
  Vec7 tau = Vec7::Zero();          // commanded torque after saturation [N·m]
  Vec7 tau_gravity = Vec7::Zero();  // gravity-compensation part [N·m]
  Vec6 wrench = Vec6::Zero();       // environment wrench at the handle (f [N]; n [N·m])
  std::array<bool, kAllJoints> saturated{};
  bool wall_contact = false;
  double wall_penetration = 0.0;     // [m], > 0 inside the wall
  KinStatus status = KinStatus::Ok;  // gravity or Jacobian failure -> only joint terms applied
};

// The energy the virtual environment stores with the handle at x [m], per base axis [J]: the
// wall's (1/2) k d^2 split as n_i^2 (its force is along n) and the Cartesian spring's
// (1/2) k (x_set,i - x_i)^2 (zero for what is off): the passivity observer's credit when it
// starts with the handle already inside.
Vec3 environmentStoredEnergy(const ControlParams& p, const Vec3& x);

class ControlLaw {
 public:
  explicit ControlLaw(const DeviceModel& model) : model_(&model) {}
  void compute(const ControlInput& in, const ControlParams& p, ControlOutput& out) const;

 private:
  const DeviceModel* model_;
};

}  // namespace hapticon::core
