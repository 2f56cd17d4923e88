// SPDX-License-Identifier: MIT
#pragma once
// Kinematics of the delta (joints 1-3) and the serial wrist (joints 4-6), as defined in
// docs/device-model.md. Pure functions of (const DeviceModel&, inputs); no allocation.
// Invalid or unreachable configurations are reported through a status, never as NaN.

#include <string_view>

#include "hapticon/core/model/device_model.hpp"
#include "hapticon/core/model/types.hpp"

namespace hapticon::core {

enum class KinStatus {
  Ok,
  NotFinite,       // an input was NaN or infinite
  NoIntersection,  // FK: the three spheres do not meet (the delta cannot close)
  Unreachable,     // IK: the point is out of reach of an arm
  Singular,        // a Jacobian could not be inverted
};
std::string_view toString(KinStatus s);

// Delta forward kinematics: platform centre p [m, base frame] from shoulder angles [rad].
// Closed form (three-sphere intersection, larger-z solution).
KinStatus deltaForward(const DeviceModel& m, const Vec3& theta, Vec3& p);

// Delta inverse kinematics, elbow-out branch: shoulder angles [rad] wrapped to (-pi, pi].
KinStatus deltaInverse(const DeviceModel& m, const Vec3& p, Vec3& theta);

// Everything about the delta at one configuration, computed once and reused by the Jacobian,
// dynamics and analysis code.
struct DeltaState {
  Vec3 theta = Vec3::Zero();
  Vec3 p = Vec3::Zero();         // platform centre [m]
  Mat3 elbow = Mat3::Zero();     // column i: elbow E_i [m]
  Mat3 arm_dir = Mat3::Zero();   // column i: d_i (upper-arm direction)
  Mat3 arm_ddir = Mat3::Zero();  // column i: d_i' = d d_i / d theta_i
  Mat3 Jx = Mat3::Zero();        // rows s_i^T = (C_i - E_i)^T
  Mat3 Jx_inv = Mat3::Zero();    // Jx^-1 (closed form; used by deltaBiasAccel)
  Vec3 Jtheta = Vec3::Zero();    // diagonal of J_theta: l (C_i - E_i)·d_i'
  Mat3 Jd = Mat3::Zero();        // p_dot = Jd theta_dot [m/rad]
  double cond = 0.0;             // condition number of Jd (2-norm); large near singularities
};

// Fills DeltaState (FK + velocity Jacobian). Singular Jx or J_theta -> KinStatus::Singular.
KinStatus deltaState(const DeviceModel& m, const Vec3& theta, DeltaState& s);

// Platform bias acceleration: p_ddot = Jd theta_ddot + deltaBiasAccel(s, theta_dot), with s
// filled by deltaState.
Vec3 deltaBiasAccel(const DeviceModel& m, const DeltaState& s, const Vec3& theta_dot);

// Singularity measures at a configuration.
struct Singularity {
  double cond_jd = 0.0;     // condition number of Jd
  double cond_jx = 0.0;     // condition number of Jx (forward / parallel singularity)
  double min_jtheta = 0.0;  // min |J_theta,ii| / (l L) (inverse / serial singularity), in [0,1]
};
KinStatus deltaSingularity(const DeviceModel& m, const Vec3& theta, Singularity& out);

// Handle pose: position of the handle point [m] and orientation R = Rz(q4) Ry(q5) Rx(q6),
// both in the base frame.
struct HandlePose {
  Vec3 platform = Vec3::Zero();
  Vec3 position = Vec3::Zero();
  Mat3 rotation = Mat3::Identity();
};
KinStatus handleForward(const DeviceModel& m, const Vec6& q, HandlePose& pose);

// The 6x6 geometric Jacobian of the handle: rows 0-2 the handle point's linear velocity
// [m/s], rows 3-5 the handle's angular velocity [rad/s], both in the base frame.
KinStatus handleJacobian(const DeviceModel& m, const Vec6& q, Mat6& J);
// The same from an already computed delta state (s = deltaState(m, q.head<3>())), for callers
// such as the dynamics and the simulator that have one.
void handleJacobian(const DeviceModel& m, const DeltaState& s, const Vec6& q, Mat6& J);

// Pose, Jacobian and bias acceleration of the handle in one pass (one delta state, one set of
// wrist rotations): jdot_qd = J_dot(q, q_dot) q_dot, the handle point's linear and the handle's
// angular acceleration at q_ddot = 0 (exact, by the velocity-product recursion over the links),
// so that the handle's acceleration is J q_ddot + jdot_qd. For the engine's cycle.
KinStatus handleKinematics(const DeviceModel& m, const Vec6& q, const Vec6& qd, HandlePose& pose,
                           Mat6& J, Vec6& jdot_qd);

// Joint torques [N·m] of a wrench (force f [N]; moment n [N·m] about the handle point, base
// frame) applied at the handle: tau = J_h^T (f; n).
KinStatus wrenchToJointTorques(const DeviceModel& m, const Vec6& q, const Vec6& wrench, Vec6& tau);

// Rotation matrices about the base axes.
Mat3 rotX(double a);
Mat3 rotY(double a);
Mat3 rotZ(double a);

}  // namespace hapticon::core
