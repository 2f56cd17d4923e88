// SPDX-License-Identifier: MIT
#pragma once
// Internals of kinematics.cpp shared with the dynamics and the plant simulator, whose inner loop
// (every RK4 stage) runs the delta state: the same computation from arm directions computed once
// (no trigonometry of the constant arm azimuths per call) and, where nobody reads it, without
// the condition number's eigen-solve.

#include "hapticon/core/model/kinematics.hpp"

namespace hapticon::core::detail {

// Column i: u_i = m.armDirection(i) (the same values, bit for bit).
Mat3 armDirections(const DeviceModel& m);

// deltaState(m, theta, s) with U = armDirections(m). want_cond false skips the condition number
// (s.cond is then NaN); every other field is the same as deltaState's.
KinStatus deltaStateFrom(const DeviceModel& m, const Mat3& U, const Vec3& theta, DeltaState& s,
                         bool want_cond);

// The wrist rotations R4 = Rz(q4), R5 = R4 Ry(q5), R6 = R5 Rx(q6) (one sincos per joint).
struct WristRotations {
  Mat3 R4, R5, R6;
};
void wristRotations(const Vec6& q, WristRotations& r);

// handleJacobian(m, s, q, J) from already computed wrist rotations of q.
void handleJacobianFrom(const DeviceModel& m, const DeltaState& s, const WristRotations& r,
                        Mat6& J);

}  // namespace hapticon::core::detail
