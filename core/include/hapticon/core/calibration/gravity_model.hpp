// SPDX-License-Identifier: MIT
#pragma once
// The static load of the device, G(q) − τ_s(q), written as a linear function of a small set of
// gravity parameters for a given gravity vector g (docs/calibration.md, "Gravity and springs"):
//
//   V(q) = −g·[ c_arm Σ_i d_i(θ_i) + M p(θ) + R4 s4 + R4 R5 s5 + R4 R5 R6 s6 ]  (+ constants)
//   G(q) − τ_s(q) = Y(q; g) π
//
// with the potential of docs/device-model.md regrouped by what moves together:
//   M       = 3/2 m2 + m_p + m4 + m5 + m6   mass carried by the platform [kg]
//   c_arm   = l/2 (m1 + m2)                  first moment of an arm about its shoulder [kg·m]
//   s4      = m4 c4 + (m5 + m6) t5           first moments of the wrist links, each in its own
//   s5      = m5 c5 + m6 t6                  frame (R4 = Rz(q4), R5 = Ry(q5), R6 = Rx(q6))
//   s6      = m6 c6                          [kg·m]
//   k_i, k_i θ0_i                            the springs of joints 1-3 [N·m/rad], [N·m]
// Every term of G − τ_s is a product of one parameter and a function of q, so the regressor Y
// is exact (tests check Y π against computeGravity − springTorques of the same model).
//
// Pure functions; no allocation.

#include <array>
#include <string_view>

#include "hapticon/core/model/device_model.hpp"
#include "hapticon/core/model/kinematics.hpp"
#include "hapticon/core/model/types.hpp"

namespace hapticon::core {

inline constexpr int kGravityParams = 17;
using GravityVec = Eigen::Matrix<double, kGravityParams, 1>;
using GravityRegressor = Eigen::Matrix<double, 6, kGravityParams>;

// Index of each parameter in the vector π.
enum GravityParam : int {
  kGpMass = 0,      // M [kg]
  kGpArm = 1,       // c_arm [kg·m]
  kGpS4 = 2,        // s4 x, y, z [kg·m]
  kGpS5 = 5,        // s5 x, y, z
  kGpS6 = 8,        // s6 x, y, z
  kGpStiff = 11,    // k1..k3 [N·m/rad]
  kGpPreload = 14,  // k_i θ0_i [N·m]
};
// Short names ("M", "c_arm", "s4.x", ..., "k1", ..., "k1*theta0_1", ...) and units.
std::string_view gravityParamName(int index);
std::string_view gravityParamUnit(int index);

// The static load G(q) − τ_s(q) of a description from its dynamics, for joints 1-7 (the gripper
// carries none); zero where the configuration is not valid.
Vec7 staticLoad(const DeviceModel& m, const Vec7& q);

// π of a description (springs: zero when disabled).
GravityVec gravityParameters(const DeviceModel& m);

// Y(q; g) at q (joints 1-6) for the gravity vector g [m/s²]; geometry from m (masses unused).
KinStatus gravityRegressor(const DeviceModel& m, const Vec3& g, const Vec6& q, GravityRegressor& Y);

// Writes π and g into a copy of m: the physical values that reproduce π exactly. Arm masses keep
// their nominal ratio m1:m2; the wrist masses keep their nominal values and their centres of mass
// follow from s4..s6; the platform mass takes the rest of M. Springs are written (and enabled)
// only when `springs` is true. Returns the reason when no physical model reproduces π (a
// negative mass), else nullptr.
const char* applyGravityParameters(DeviceModel& m, const GravityVec& pi, const Vec3& g,
                                   bool springs);

}  // namespace hapticon::core
