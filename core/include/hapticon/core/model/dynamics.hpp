// SPDX-License-Identifier: MIT
#pragma once
// Rigid-body dynamics of the 6-joint model of docs/device-model.md:
//   B(q) q_ddot + C(q, q_dot) q_dot + G(q) = tau_m + tau_s(q) + tau_ext.
// B is assembled from the kinetic energy of every body (B = sum J_b^T M_b J_b); C(q, q_dot) q_dot
// is computed exactly from the bodies' bias accelerations (sum J_b^T M_b J_b_dot q_dot), which is
// the Christoffel form for this holonomic system; G is the gradient of the potential energy.
// The functions write into a caller-owned DynamicsWorkspace: no allocation, one per thread.

#include <Eigen/Cholesky>
#include <array>
#include <limits>

#include "hapticon/core/model/device_model.hpp"
#include "hapticon/core/model/kinematics.hpp"
#include "hapticon/core/model/types.hpp"

namespace hapticon::core {

struct DynamicsTerms {
  Mat6 B = Mat6::Zero();       // joint-space inertia [kg·m²]
  Vec6 Cqd = Vec6::Zero();     // C(q, q_dot) q_dot [N·m]
  Vec6 G = Vec6::Zero();       // gravity torques dV/dq [N·m] (springs excluded)
  Vec6 spring = Vec6::Zero();  // tau_s(q) [N·m] (joints 1-3; zero when springs are off)
};

// Scratch space reused across calls (per thread).
struct DynamicsWorkspace {
  DeltaState delta;  // at the q of the last successful call (cond not computed: NaN)
  DynamicsTerms terms;
  Eigen::LLT<Mat6> llt;  // scratch for callers (the functions below do not use it)
  // Caches (internal): the model's arm directions, keyed by its arm azimuths, and the wrist
  // rotations R4, R5, R6 at the q of the last successful call.
  std::array<double, 3> arm_azimuth{std::numeric_limits<double>::quiet_NaN(),
                                    std::numeric_limits<double>::quiet_NaN(),
                                    std::numeric_limits<double>::quiet_NaN()};
  Mat3 arm_u = Mat3::Zero();
  std::array<Mat3, 3> wrist_rotation{Mat3::Identity(), Mat3::Identity(), Mat3::Identity()};
};

// Computes B, C q_dot, G and tau_s at (q, q_dot) into ws.terms.
KinStatus computeDynamics(const DeviceModel& m, const Vec6& q, const Vec6& qd,
                          DynamicsWorkspace& ws);

// B(q) only.
KinStatus computeInertia(const DeviceModel& m, const Vec6& q, DynamicsWorkspace& ws);

// Gravity torques G(q) only.
KinStatus computeGravity(const DeviceModel& m, const Vec6& q, Vec6& G);

// Spring torques tau_s(q) (joints 1-3).
Vec6 springTorques(const DeviceModel& m, const Vec6& q);

// Forward dynamics q_ddot = B^-1 (tau - C q_dot - G + tau_s); tau includes motor and external
// torques. Leaves ws.terms filled. B is solved by a fixed-size Cholesky factorisation (not
// positive definite: KinStatus::Singular).
KinStatus forwardDynamics(const DeviceModel& m, const Vec6& q, const Vec6& qd, const Vec6& tau,
                          DynamicsWorkspace& ws, Vec6& qdd);

// The same under an external wrench w at the handle (force f [N]; moment n [N·m] about the
// handle point, base frame): q_ddot = B^-1 (tau + J_h^T w - C q_dot - G + tau_s), and
// tau_ext = J_h^T w, with J_h from the delta state and wrist frames of the same evaluation
// (w exactly zero: tau_ext zero, no Jacobian). For the plant simulator's inner loop.
KinStatus forwardDynamics(const DeviceModel& m, const Vec6& q, const Vec6& qd, const Vec6& tau,
                          const Vec6& wrench, DynamicsWorkspace& ws, Vec6& qdd, Vec6& tau_ext);

// The handle Jacobian (kinematics.hpp's handleJacobian) at the q of the last successful
// computeDynamics / computeInertia / forwardDynamics on ws, from the frames it computed.
void handleJacobian(const DeviceModel& m, const DynamicsWorkspace& ws, Mat6& J);

// Kinetic energy 1/2 q_dot^T B q_dot [J] and gravitational potential V(q) [J] (zero at the
// base origin height), for energy checks.
double kineticEnergy(const DeviceModel& m, const Vec6& q, const Vec6& qd, DynamicsWorkspace& ws);
KinStatus potentialEnergy(const DeviceModel& m, const Vec6& q, double& V);
// Elastic energy of the springs [J].
double springEnergy(const DeviceModel& m, const Vec6& q);

}  // namespace hapticon::core
