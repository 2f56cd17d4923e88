// SPDX-License-Identifier: MIT
// The gravity-parameter regressor of gravity_model.hpp.

#include "hapticon/core/calibration/gravity_model.hpp"

#include <cmath>

#include "hapticon/core/model/dynamics.hpp"

namespace hapticon::core {

namespace {

constexpr std::array<std::string_view, kGravityParams> kNames{
    "M",    "c_arm", "s4.x", "s4.y", "s4.z",        "s5.x",        "s5.y",        "s5.z",       "s6.x",
    "s6.y", "s6.z",  "k1",   "k2",   "k3",          "k1*theta0_1", "k2*theta0_2", "k3*theta0_3"};
constexpr std::array<std::string_view, kGravityParams> kUnits{
    "kg",   "kg*m", "kg*m",    "kg*m",    "kg*m",    "kg*m", "kg*m", "kg*m", "kg*m",
    "kg*m", "kg*m", "N*m/rad", "N*m/rad", "N*m/rad", "N*m",  "N*m",  "N*m"};

// Derivatives of the elementary rotations with respect to their angle.
Mat3 dRotX(double a) {
  const double c = std::cos(a), s = std::sin(a);
  Mat3 r;
  r << 0, 0, 0, 0, -s, -c, 0, c, -s;
  return r;
}
Mat3 dRotY(double a) {
  const double c = std::cos(a), s = std::sin(a);
  Mat3 r;
  r << -s, 0, c, 0, 0, 0, -c, 0, -s;
  return r;
}
Mat3 dRotZ(double a) {
  const double c = std::cos(a), s = std::sin(a);
  Mat3 r;
  r << -s, -c, 0, c, -s, 0, 0, 0, 0;
  return r;
}

}  // namespace

std::string_view gravityParamName(int index) {
  return index >= 0 && index < kGravityParams ? kNames[static_cast<std::size_t>(index)] : "?";
}
std::string_view gravityParamUnit(int index) {
  return index >= 0 && index < kGravityParams ? kUnits[static_cast<std::size_t>(index)] : "?";
}

Vec7 staticLoad(const DeviceModel& m, const Vec7& q) {
  Vec6 G = Vec6::Zero();
  const Vec6 q6 = q.head<6>();
  if (computeGravity(m, q6, G) != KinStatus::Ok) G.setZero();
  Vec7 out = Vec7::Zero();
  out.head<6>() = G - springTorques(m, q6);
  return out;
}

GravityVec gravityParameters(const DeviceModel& m) {
  const Inertia& in = m.inertia;
  const WristBody& b4 = in.wrist[0];
  const WristBody& b5 = in.wrist[1];
  const WristBody& b6 = in.wrist[2];
  GravityVec pi = GravityVec::Zero();
  pi(kGpMass) = 1.5 * in.forearm_mass + in.platform_mass + b4.mass + b5.mass + b6.mass;
  pi(kGpArm) = 0.5 * m.delta.upper_arm * (in.upper_arm_mass + in.forearm_mass);
  pi.segment<3>(kGpS4) = b4.mass * b4.com + (b5.mass + b6.mass) * m.wrist.t5;
  pi.segment<3>(kGpS5) = b5.mass * b5.com + b6.mass * m.wrist.t6;
  pi.segment<3>(kGpS6) = b6.mass * b6.com;
  if (m.springs.enabled) {
    for (int i = 0; i < 3; ++i) {
      const auto k = static_cast<std::size_t>(i);
      pi(kGpStiff + i) = m.springs.stiffness[k];
      pi(kGpPreload + i) = m.springs.stiffness[k] * m.springs.rest_angle[k];
    }
  }
  return pi;
}

KinStatus gravityRegressor(const DeviceModel& m, const Vec3& g, const Vec6& q, GravityRegressor& Y) {
  if (!q.allFinite() || !g.allFinite()) return KinStatus::NotFinite;
  DeltaState s;
  const KinStatus st = deltaState(m, q.head<3>(), s);
  if (st != KinStatus::Ok) return st;
  Y.setZero();
  // Delta rows: dV/dθ_i = −g·(c_arm d_i' + M ∂p/∂θ_i); springs: τ_s,i = −k_i θ_i + k_i θ0_i, so
  // −τ_s,i contributes θ_i·k_i − 1·(k_i θ0_i).
  for (int i = 0; i < 3; ++i) {
    Y(i, kGpMass) = -g.dot(s.Jd.col(i));
    Y(i, kGpArm) = -g.dot(s.arm_ddir.col(i));
    Y(i, kGpStiff + i) = q(i);
    Y(i, kGpPreload + i) = -1.0;
  }
  // Wrist rows: V_w = −gᵀ (R4 s4 + R4 R5 s5 + R4 R5 R6 s6).
  const Mat3 R4 = rotZ(q(3)), R5 = rotY(q(4)), R6 = rotX(q(5));
  const Mat3 dR4 = dRotZ(q(3)), dR5 = dRotY(q(4)), dR6 = dRotX(q(5));
  const Eigen::RowVector3d gt = -g.transpose();
  Y.block<1, 3>(3, kGpS4) = gt * dR4;
  Y.block<1, 3>(3, kGpS5) = gt * dR4 * R5;
  Y.block<1, 3>(3, kGpS6) = gt * dR4 * R5 * R6;
  Y.block<1, 3>(4, kGpS5) = gt * R4 * dR5;
  Y.block<1, 3>(4, kGpS6) = gt * R4 * dR5 * R6;
  Y.block<1, 3>(5, kGpS6) = gt * R4 * R5 * dR6;
  return KinStatus::Ok;
}

const char* applyGravityParameters(DeviceModel& m, const GravityVec& pi, const Vec3& g,
                                   bool springs) {
  if (!pi.allFinite() || !g.allFinite()) return "a gravity parameter is not finite";
  Inertia& in = m.inertia;
  WristBody& b4 = in.wrist[0];
  WristBody& b5 = in.wrist[1];
  WristBody& b6 = in.wrist[2];
  const double arm_sum = in.upper_arm_mass + in.forearm_mass;
  const double arm_new = 2.0 * pi(kGpArm) / m.delta.upper_arm;
  if (!(arm_new > 0.0)) return "the arms' first moment c_arm is not positive";
  const double scale = arm_new / arm_sum;
  const double m1 = in.upper_arm_mass * scale;
  const double m2 = in.forearm_mass * scale;
  const double mp = pi(kGpMass) - 1.5 * m2 - b4.mass - b5.mass - b6.mass;
  if (!(mp > 0.0)) return "the platform mass that reproduces M is not positive";
  if (!(b4.mass > 0.0 && b5.mass > 0.0 && b6.mass > 0.0)) return "a wrist mass is not positive";
  in.upper_arm_mass = m1;
  in.forearm_mass = m2;
  in.platform_mass = mp;
  b6.com = pi.segment<3>(kGpS6) / b6.mass;
  b5.com = (pi.segment<3>(kGpS5) - b6.mass * m.wrist.t6) / b5.mass;
  b4.com = (pi.segment<3>(kGpS4) - (b5.mass + b6.mass) * m.wrist.t5) / b4.mass;
  m.gravity.g = g;
  if (springs) {
    m.springs.enabled = true;
    for (int i = 0; i < 3; ++i) {
      const auto k = static_cast<std::size_t>(i);
      const double stiffness = pi(kGpStiff + i);
      if (!(stiffness > 0.0)) return "an identified spring stiffness is not positive";
      m.springs.stiffness[k] = stiffness;
      m.springs.rest_angle[k] = pi(kGpPreload + i) / stiffness;
    }
  }
  return nullptr;
}

}  // namespace hapticon::core
