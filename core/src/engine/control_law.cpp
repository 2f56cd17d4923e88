// SPDX-License-Identifier: MIT
#include "hapticon/core/engine/control_law.hpp"

#include <algorithm>
#include <cmath>

#include "hapticon/core/model/dynamics.hpp"

namespace hapticon::core {

namespace {
bool finite(const Vec3& v) {
  return v.allFinite();
}
bool finiteNonNegative(double x) {
  return std::isfinite(x) && x >= 0.0;
}
}  // namespace

const char* validate(const ControlParams& p) {
  if (!finite(p.wall_point)) return "wall_point must be finite [m]";
  if (!finite(p.wall_normal) || std::abs(p.wall_normal.norm() - 1.0) > 1e-6) {
    return "wall_normal must be a unit vector";
  }
  if (!finiteNonNegative(p.wall_stiffness)) return "wall_stiffness must be >= 0 [N/m]";
  if (!finiteNonNegative(p.wall_damping)) return "wall_damping must be >= 0 [N·s/m]";
  if (!p.joint_setpoint.allFinite()) return "joint_setpoint must be finite [rad]";
  if (!p.joint_stiffness.allFinite() || (p.joint_stiffness.array() < 0.0).any()) {
    return "joint_stiffness must be >= 0 [N·m/rad]";
  }
  if (!p.joint_damping.allFinite() || (p.joint_damping.array() < 0.0).any()) {
    return "joint_damping must be >= 0 [N·m·s/rad]";
  }
  if (!finite(p.cartesian_setpoint)) return "cartesian_setpoint must be finite [m]";
  if (!finiteNonNegative(p.cartesian_stiffness)) return "cartesian_stiffness must be >= 0 [N/m]";
  if (!finiteNonNegative(p.cartesian_damping)) return "cartesian_damping must be >= 0 [N·s/m]";
  if (const char* why = validate(p.environment_passivity)) return why;
  if (const char* why = validate(p.external_passivity)) return why;
  return nullptr;
}

Vec3 environmentStoredEnergy(const ControlParams& p, const Vec3& x) {
  Vec3 e = Vec3::Zero();
  if (p.wall_enabled) {
    const double d = -p.wall_normal.dot(x - p.wall_point);
    if (d > 0.0) e += 0.5 * p.wall_stiffness * d * d * p.wall_normal.cwiseProduct(p.wall_normal);
  }
  if (p.spring_mode == SpringMode::Cartesian) {
    const Vec3 s = p.cartesian_setpoint - x;
    e += 0.5 * p.cartesian_stiffness * s.cwiseProduct(s);
  }
  return e;
}

void ControlLaw::compute(const ControlInput& in, const ControlParams& p, ControlOutput& out) const {
  const DeviceModel& m = *model_;
  out.tau.setZero();
  out.tau_gravity.setZero();
  out.wrench.setZero();
  out.saturated.fill(false);
  out.wall_contact = false;
  out.wall_penetration = 0.0;
  out.status = KinStatus::Ok;

  const Vec6 q6 = in.q.head<6>();
  if (p.gravity_compensation) {
    Vec6 G;
    const KinStatus s = computeGravity(m, q6, G);
    if (s == KinStatus::Ok) {
      out.tau_gravity.head<6>() = G - springTorques(m, q6);
    } else {
      out.status = s;
    }
  }
  out.tau += out.tau_gravity;

  const bool external =
      !in.external_wrench.isZero(0.0) || !in.environment_correction.isZero(0.0);
  if (p.wall_enabled || p.spring_mode == SpringMode::Cartesian || external) {
    if (in.handle.valid) {
      const Vec3 x = in.handle.pose.position;
      const Vec3 v = in.handle.twist.head<3>();
      Vec3 f = Vec3::Zero();
      if (p.wall_enabled) {
        const double d = -p.wall_normal.dot(x - p.wall_point);
        if (d > 0.0) {
          out.wall_contact = true;
          out.wall_penetration = d;
          const double fn = p.wall_stiffness * d - p.wall_damping * p.wall_normal.dot(v);
          f += std::max(0.0, fn) * p.wall_normal;
        }
      }
      if (p.spring_mode == SpringMode::Cartesian) {
        f += p.cartesian_stiffness * (p.cartesian_setpoint - x) - p.cartesian_damping * v;
      }
      f += in.environment_correction;
      out.wrench.head<3>() = f;
      out.tau.head<6>() += in.handle.J.transpose() * (out.wrench + in.external_wrench);
    } else if (out.status == KinStatus::Ok) {
      out.status = KinStatus::Singular;
    }
  }

  if (p.spring_mode == SpringMode::Joint) {
    out.tau += (p.joint_stiffness.array() * (p.joint_setpoint - in.q).array() -
                p.joint_damping.array() * in.qd.array())
                   .matrix();
  }

  out.tau(6) += in.external_gripper;

  if (p.saturate) {
    for (int i = 0; i < kAllJoints; ++i) {
      const double lim = m.motors.torque_limit(i);
      if (out.tau(i) > lim) {
        out.tau(i) = lim;
        out.saturated[static_cast<std::size_t>(i)] = true;
      } else if (out.tau(i) < -lim) {
        out.tau(i) = -lim;
        out.saturated[static_cast<std::size_t>(i)] = true;
      }
    }
  }
}

}  // namespace hapticon::core
