// SPDX-License-Identifier: MIT
#include "hapticon/core/model/dynamics.hpp"

#include <Eigen/Dense>
#include <cmath>

#include "model/kinematics_detail.hpp"

namespace hapticon::core {

namespace {

// The model's arm directions, recomputed only when its azimuths change.
const Mat3& armDirections(const DeviceModel& m, DynamicsWorkspace& ws) {
  const auto& az = m.delta.arm_azimuth;
  if (!(az[0] == ws.arm_azimuth[0] && az[1] == ws.arm_azimuth[1] && az[2] == ws.arm_azimuth[2])) {
    ws.arm_u = detail::armDirections(m);
    for (std::size_t i = 0; i < 3; ++i)
      ws.arm_azimuth[i] = az[i];
  }
  return ws.arm_u;
}

// Solves A x = b for a symmetric positive definite 6x6 A (lower triangle read) by a Cholesky
// factorisation, fully unrolled (constant trip counts). False when a pivot is not positive (or
// not finite).
bool solveSpd6(const Mat6& A, const Vec6& b, Vec6& x) {
  double L[6][6] = {};
  double inv[6];
#pragma GCC unroll 6
  for (int j = 0; j < 6; ++j) {
    double d = A(j, j);
#pragma GCC unroll 6
    for (int k = 0; k < 6; ++k)
      if (k < j) d -= L[j][k] * L[j][k];
    if (!(d > 0.0 && d < std::numeric_limits<double>::infinity())) return false;
    inv[j] = 1.0 / std::sqrt(d);
#pragma GCC unroll 6
    for (int i = 0; i < 6; ++i) {
      if (i <= j) continue;
      double v = A(i, j);
#pragma GCC unroll 6
      for (int k = 0; k < 6; ++k)
        if (k < j) v -= L[i][k] * L[j][k];
      L[i][j] = v * inv[j];
    }
  }
  double y[6];
#pragma GCC unroll 6
  for (int i = 0; i < 6; ++i) {
    double v = b[i];
#pragma GCC unroll 6
    for (int k = 0; k < 6; ++k)
      if (k < i) v -= L[i][k] * y[k];
    y[i] = v * inv[i];
  }
#pragma GCC unroll 6
  for (int i = 5; i >= 0; --i) {
    double v = y[i];
#pragma GCC unroll 6
    for (int k = 0; k < 6; ++k)
      if (k > i) v -= L[k][i] * x[k];
    x[i] = v * inv[i];
  }
  return true;
}

// Assembles B (when want_b), C q_dot and G. Written out per column: the wrist body b moves with
// joints 4..4+b only, B is built as its lower triangle and mirrored (exactly symmetric).
KinStatus assemble(const DeviceModel& m, const Vec6& q, const Vec6& qd, bool want_b,
                   DynamicsWorkspace& ws) {
  if (!q.allFinite() || !qd.allFinite()) return KinStatus::NotFinite;
  DeltaState& s = ws.delta;
  const KinStatus st =
      detail::deltaStateFrom(m, armDirections(m, ws), q.head<3>(), s, /*want_cond=*/false);
  if (st != KinStatus::Ok) return st;
  {
    detail::WristRotations r;
    detail::wristRotations(q, r);
    ws.wrist_rotation = {r.R4, r.R5, r.R6};
  }
  DynamicsTerms& t = ws.terms;
  const Vec3& g = m.gravity.g;
  const Inertia& in = m.inertia;
  const double l = m.delta.upper_arm;

  t.Cqd.setZero();
  t.G.setZero();

  // Every translating point (platform, each forearm's lower end C_i, the wrist bodies) moves with
  // p_dot = Jd theta_dot on the delta joints, so their delta-delta blocks share Jd^T Jd and are
  // summed by mass first.
  const Mat3& Jd = s.Jd;
  const Vec3 ap = deltaBiasAccel(m, s, qd.head<3>());
  const double k = in.forearm_mass / 3.0;  // forearm: M = (m2/3)[[I, I/2], [I/2, I]]

  double m_trans = in.platform_mass + in.forearm_mass;       // inertia: platform + 3k for the C_i
  double m_grav = in.platform_mass + 1.5 * in.forearm_mass;  // gravity: half of each forearm
  Vec3 f_delta = (in.platform_mass + 3.0 * k) * ap;          // sum of m a over translating points
  Vec3 Jdg;                                                  // Jd^T g
  for (int i = 0; i < 3; ++i) {
    const Vec3 d = s.arm_dir.col(i);
    const Vec3 dd = s.arm_ddir.col(i);
    const Vec3 aE = -l * d * qd[i] * qd[i];
    // Forearm E_i rows: J_E^T M (aE + a_C / 2); C_i side: J_p^T (aE / 2 + a_C).
    t.Cqd[i] = k * l * dd.dot(aE + 0.5 * ap);
    f_delta += 0.5 * k * aE;
    // Upper arm gravity at its midpoint (l/2 d_i); forearm gravity at (E + C)/2.
    t.G[i] = -(0.5 * in.upper_arm_mass + 0.5 * in.forearm_mass) * l * g.dot(dd);
    Jdg[i] = Jd.col(i).dot(g);
  }

  // Wrist frames: rotations, joint axes (base frame), origins, angular velocities, angular and
  // origin bias accelerations (q_ddot = 0) of link 4, link 5 and the handle.
  const std::array<Mat3, 3>& R = ws.wrist_rotation;
  const Vec3 axis[3] = {Vec3::UnitZ(), R[0].col(1), R[1].col(0)};
  const Vec3 r45 = R[0] * m.wrist.t5;
  const Vec3 r56 = R[1] * m.wrist.t6;
  const Vec3 o[3] = {s.p, s.p + r45, s.p + r45 + r56};
  Vec3 w[3], alpha[3], ao[3];
  w[0] = qd[3] * axis[0];
  alpha[0].setZero();
  w[1] = w[0] + qd[4] * axis[1];
  alpha[1] = w[0].cross(qd[4] * axis[1]);
  w[2] = w[1] + qd[5] * axis[2];
  alpha[2] = alpha[1] + w[1].cross(qd[5] * axis[2]);
  ao[0] = ap;
  ao[1] = ao[0] + w[0].cross(w[0].cross(r45));
  ao[2] = ao[1] + alpha[1].cross(r56) + w[1].cross(w[1].cross(r56));

  // Wrist-wrist block (lower triangle) and sum of m W (delta-wrist coupling, before Jd^T).
  double Bww[3][3] = {{0.0, 0.0, 0.0}, {0.0, 0.0, 0.0}, {0.0, 0.0, 0.0}};
  Vec3 Bdw[3] = {Vec3::Zero(), Vec3::Zero(), Vec3::Zero()};
  for (int b = 0; b < 3; ++b) {
    const WristBody& body = in.wrist[static_cast<std::size_t>(b)];
    const Mat3& Rb = R[static_cast<std::size_t>(b)];
    const Vec3 r = Rb * body.com;
    const Vec3 c = o[b] + r;
    const Vec3 ac = ao[b] + alpha[b].cross(r) + w[b].cross(w[b].cross(r));
    const Mat3 Iw = Rb * body.inertia * Rb.transpose();
    const Vec3 torque = Iw * alpha[b] + w[b].cross(Iw * w[b]);
    m_trans += body.mass;
    m_grav += body.mass;
    f_delta += body.mass * ac;
    // Column j of the body's linear Jacobian on the wrist joints: axis_j x (c - o_j).
    Vec3 W[3];
    Vec3 IwA[3];
    for (int j = 0; j <= b; ++j) {
      W[j] = axis[j].cross(c - o[j]);
      t.Cqd[3 + j] += body.mass * W[j].dot(ac) + axis[j].dot(torque);
      t.G[3 + j] -= body.mass * W[j].dot(g);
      if (want_b) {
        Bdw[j] += body.mass * W[j];
        IwA[j] = Iw * axis[j];
      }
    }
    if (want_b) {
      for (int j = 0; j <= b; ++j) {
        for (int i = j; i <= b; ++i) {
          // Symmetric part of axis_i^T Iw axis_j (Iw is symmetric to the description's 1e-9).
          Bww[i][j] +=
              body.mass * W[i].dot(W[j]) + 0.5 * (axis[i].dot(IwA[j]) + axis[j].dot(IwA[i]));
        }
      }
    }
  }
  for (int i = 0; i < 3; ++i) {
    t.Cqd[i] += Jd.col(i).dot(f_delta);
    t.G[i] -= m_grav * Jdg[i];
  }
  if (want_b) {
    Mat6& B = t.B;
    for (int j = 0; j < 3; ++j) {
      const Vec3 Jj = Jd.col(j);
      for (int i = j; i < 3; ++i) {
        // Delta block: motor and upper arm (+ the forearm's E_i end) on the diagonal, the
        // forearms' E-C cross terms 0.5 k (X Jd + (X Jd)^T) with X row i = l d_i'^T, and the
        // translating masses m_trans Jd^T Jd.
        const double cross_ij = l * s.arm_ddir.col(i).dot(Jj);
        const double cross_ji = l * s.arm_ddir.col(j).dot(Jd.col(i));
        double v = 0.5 * k * (cross_ij + cross_ji) + m_trans * Jd.col(i).dot(Jj);
        if (i == j) v += in.motor_inertia + (in.upper_arm_mass / 3.0 + k) * l * l;
        B(i, j) = v;
        B(j, i) = v;
      }
      for (int i = 0; i < 3; ++i) {
        // Coupling: row 3 + i (wrist joint i), column j (delta joint j) = Jd_j . sum m W_i.
        const double v = Jj.dot(Bdw[i]);
        B(3 + i, j) = v;
        B(j, 3 + i) = v;
      }
    }
    for (int j = 0; j < 3; ++j) {
      for (int i = j; i < 3; ++i) {
        const double v = Bww[i][j] + (i == j ? in.motor_inertia : 0.0);
        B(3 + i, 3 + j) = v;
        B(3 + j, 3 + i) = v;
      }
    }
  }
  t.spring = springTorques(m, q);
  return KinStatus::Ok;
}

}  // namespace

Vec6 springTorques(const DeviceModel& m, const Vec6& q) {
  Vec6 tau = Vec6::Zero();
  if (!m.springs.enabled) return tau;
  for (int i = 0; i < 3; ++i)
    tau[i] = -m.springs.stiffness[i] * (q[i] - m.springs.rest_angle[i]);
  return tau;
}

KinStatus computeDynamics(const DeviceModel& m, const Vec6& q, const Vec6& qd,
                          DynamicsWorkspace& ws) {
  return assemble(m, q, qd, true, ws);
}

KinStatus computeInertia(const DeviceModel& m, const Vec6& q, DynamicsWorkspace& ws) {
  return assemble(m, q, Vec6::Zero(), true, ws);
}

KinStatus computeGravity(const DeviceModel& m, const Vec6& q, Vec6& G) {
  DynamicsWorkspace ws;
  const KinStatus st = assemble(m, q, Vec6::Zero(), false, ws);
  if (st == KinStatus::Ok) G = ws.terms.G;
  return st;
}

KinStatus forwardDynamics(const DeviceModel& m, const Vec6& q, const Vec6& qd, const Vec6& tau,
                          DynamicsWorkspace& ws, Vec6& qdd) {
  if (!tau.allFinite()) return KinStatus::NotFinite;
  const KinStatus st = assemble(m, q, qd, true, ws);
  if (st != KinStatus::Ok) return st;
  const Vec6 rhs = tau - ws.terms.Cqd - ws.terms.G + ws.terms.spring;
  if (!solveSpd6(ws.terms.B, rhs, qdd)) return KinStatus::Singular;
  return KinStatus::Ok;
}

KinStatus forwardDynamics(const DeviceModel& m, const Vec6& q, const Vec6& qd, const Vec6& tau,
                          const Vec6& wrench, DynamicsWorkspace& ws, Vec6& qdd, Vec6& tau_ext) {
  if (!tau.allFinite() || !wrench.allFinite()) return KinStatus::NotFinite;
  const KinStatus st = assemble(m, q, qd, true, ws);
  if (st != KinStatus::Ok) return st;
  Vec6 rhs = tau - ws.terms.Cqd - ws.terms.G + ws.terms.spring;
  if (wrench.isZero(0.0)) {
    tau_ext.setZero();
  } else {
    Mat6 J;
    handleJacobian(m, ws, J);
    tau_ext.noalias() = J.transpose() * wrench;
    rhs += tau_ext;
  }
  if (!solveSpd6(ws.terms.B, rhs, qdd)) return KinStatus::Singular;
  return KinStatus::Ok;
}

void handleJacobian(const DeviceModel& m, const DynamicsWorkspace& ws, Mat6& J) {
  const detail::WristRotations r{ws.wrist_rotation[0], ws.wrist_rotation[1], ws.wrist_rotation[2]};
  detail::handleJacobianFrom(m, ws.delta, r, J);
}

double kineticEnergy(const DeviceModel& m, const Vec6& q, const Vec6& qd, DynamicsWorkspace& ws) {
  if (computeInertia(m, q, ws) != KinStatus::Ok) return std::numeric_limits<double>::quiet_NaN();
  return 0.5 * qd.dot(ws.terms.B * qd);
}

KinStatus potentialEnergy(const DeviceModel& m, const Vec6& q, double& V) {
  if (!q.allFinite()) return KinStatus::NotFinite;
  Vec3 p;
  const KinStatus st = deltaForward(m, q.head<3>(), p);
  if (st != KinStatus::Ok) return st;
  const Vec3& g = m.gravity.g;
  const Inertia& in = m.inertia;
  const double l = m.delta.upper_arm;
  double v = -in.platform_mass * g.dot(p);
  for (int i = 0; i < 3; ++i) {
    const Vec3 u = m.armDirection(i);
    const Vec3 a = m.delta.base_radius * u;
    const Vec3 e = a + l * (std::cos(q[i]) * u + std::sin(q[i]) * Vec3::UnitZ());
    const Vec3 c = p + m.delta.platform_radius * u;
    v -= in.upper_arm_mass * g.dot(0.5 * (a + e));
    v -= in.forearm_mass * g.dot(0.5 * (e + c));
  }
  detail::WristRotations r;
  detail::wristRotations(q, r);
  const Vec3 o5 = p + r.R4 * m.wrist.t5;
  const Vec3 o6 = o5 + r.R5 * m.wrist.t6;
  v -= in.wrist[0].mass * g.dot(p + r.R4 * in.wrist[0].com);
  v -= in.wrist[1].mass * g.dot(o5 + r.R5 * in.wrist[1].com);
  v -= in.wrist[2].mass * g.dot(o6 + r.R6 * in.wrist[2].com);
  V = v;
  return KinStatus::Ok;
}

double springEnergy(const DeviceModel& m, const Vec6& q) {
  if (!m.springs.enabled) return 0.0;
  double e = 0.0;
  for (int i = 0; i < 3; ++i) {
    const double d = q[i] - m.springs.rest_angle[i];
    e += 0.5 * m.springs.stiffness[i] * d * d;
  }
  return e;
}

}  // namespace hapticon::core
