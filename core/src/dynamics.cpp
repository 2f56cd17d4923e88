#include "hapticon/core/dynamics.hpp"

#include <Eigen/Dense>

namespace hapticon::core {

namespace {

struct WristFrames {
  Mat3 R[3];      // link 4, 5, 6 rotations
  Vec3 o[3];      // link origins
  Vec3 axis[3];   // joint 4, 5, 6 axes (base frame)
  Vec3 w[3];      // angular velocities
  Vec3 alpha[3];  // angular bias accelerations
  Vec3 ao[3];     // origin bias accelerations
};

void wristFrames(const DeviceModel& m, const Vec6& q, const Vec6& qd, const Vec3& p, const Vec3& ap,
                 WristFrames& f) {
  f.R[0] = rotZ(q[3]);
  f.R[1] = f.R[0] * rotY(q[4]);
  f.R[2] = f.R[1] * rotX(q[5]);
  f.axis[0] = Vec3::UnitZ();
  f.axis[1] = f.R[0].col(1);
  f.axis[2] = f.R[1].col(0);
  const Vec3 r45 = f.R[0] * m.wrist.t5;
  const Vec3 r56 = f.R[1] * m.wrist.t6;
  f.o[0] = p;
  f.o[1] = p + r45;
  f.o[2] = f.o[1] + r56;
  f.w[0] = qd[3] * f.axis[0];
  f.alpha[0].setZero();
  f.w[1] = f.w[0] + qd[4] * f.axis[1];
  f.alpha[1] = f.alpha[0] + f.w[0].cross(qd[4] * f.axis[1]);
  f.w[2] = f.w[1] + qd[5] * f.axis[2];
  f.alpha[2] = f.alpha[1] + f.w[1].cross(qd[5] * f.axis[2]);
  f.ao[0] = ap;
  f.ao[1] = f.ao[0] + f.alpha[0].cross(r45) + f.w[0].cross(f.w[0].cross(r45));
  f.ao[2] = f.ao[1] + f.alpha[1].cross(r56) + f.w[1].cross(f.w[1].cross(r56));
}

// Assembles B (when want_b), C q_dot and G.
KinStatus assemble(const DeviceModel& m, const Vec6& q, const Vec6& qd, bool want_b,
                   DynamicsWorkspace& ws) {
  if (!q.allFinite() || !qd.allFinite()) return KinStatus::NotFinite;
  DeltaState& s = ws.delta;
  const KinStatus st = deltaState(m, q.head<3>(), s);
  if (st != KinStatus::Ok) return st;
  DynamicsTerms& t = ws.terms;
  const Vec3& g = m.gravity.g;
  const Inertia& in = m.inertia;
  const double l = m.delta.upper_arm;

  if (want_b) {
    t.B.setZero();
    t.B.diagonal().setConstant(in.motor_inertia);
  }
  t.Cqd.setZero();
  t.G.setZero();

  // Every translating point (platform, each forearm's lower end C_i, the wrist bodies) moves with
  // p_dot = Jd theta_dot on the delta joints, so their delta-delta blocks share Jd^T Jd and are
  // summed by mass first; the structure of each Jacobian is used instead of 3x6 products.
  const Mat3& Jd = s.Jd;
  const Vec3 ap = deltaBiasAccel(m, s, qd.head<3>());
  const double k = in.forearm_mass / 3.0;  // forearm: M = (m2/3)[[I, I/2], [I/2, I]]

  double m_trans = in.platform_mass + in.forearm_mass;       // inertia: platform + 3k for the C_i
  double m_grav = in.platform_mass + 1.5 * in.forearm_mass;  // gravity: half of each forearm
  Vec3 f_delta = (in.platform_mass + 3.0 * k) * ap;          // sum of m a over translating points
  Vec3 row_e;  // per arm: the E_i rows of the forearm terms
  Mat3 X;      // row i: l d_i'^T
  for (int i = 0; i < 3; ++i) {
    const Vec3 d = s.arm_dir.col(i);
    const Vec3 dd = s.arm_ddir.col(i);
    X.row(i) = l * dd.transpose();
    const Vec3 aE = -l * d * qd[i] * qd[i];
    // Forearm E_i rows: J_E^T M (aE + a_C / 2); C_i side: J_p^T (aE / 2 + a_C).
    row_e[i] = k * l * dd.dot(aE + 0.5 * ap);
    f_delta += 0.5 * k * aE;
    // Upper arm gravity at its midpoint (l/2 d_i); forearm gravity at (E + C)/2.
    t.G[i] -= (0.5 * in.upper_arm_mass + 0.5 * in.forearm_mass) * l * g.dot(dd);
  }
  t.Cqd.head<3>() += row_e;
  if (want_b) {
    t.B.diagonal().head<3>().array() += (in.upper_arm_mass / 3.0 + k) * l * l;
    const Mat3 cross = X * Jd;  // J_E^T J_p, delta block
    t.B.topLeftCorner<3, 3>() += 0.5 * k * (cross + cross.transpose());
  }

  // Wrist bodies: link 4, link 5, handle. Linear Jacobian [Jd | W], angular [0 | Jw].
  WristFrames f;
  wristFrames(m, q, qd, s.p, ap, f);
  Mat3 Bdw = Mat3::Zero();  // sum m W (delta-wrist coupling, before Jd^T)
  for (int b = 0; b < 3; ++b) {
    const WristBody& body = in.wrist[b];
    const Vec3 r = f.R[b] * body.com;
    const Vec3 c = f.o[b] + r;
    Mat3 W = Mat3::Zero();
    Mat3 Jw = Mat3::Zero();
    for (int j = 0; j <= b; ++j) {
      W.col(j) = f.axis[j].cross(c - f.o[j]);
      Jw.col(j) = f.axis[j];
    }
    const Vec3 ac = f.ao[b] + f.alpha[b].cross(r) + f.w[b].cross(f.w[b].cross(r));
    const Mat3 Iw = f.R[b] * body.inertia * f.R[b].transpose();
    m_trans += body.mass;
    m_grav += body.mass;
    f_delta += body.mass * ac;
    t.Cqd.tail<3>().noalias() += body.mass * W.transpose() * ac;
    t.Cqd.tail<3>().noalias() += Jw.transpose() * (Iw * f.alpha[b] + f.w[b].cross(Iw * f.w[b]));
    t.G.tail<3>().noalias() -= body.mass * W.transpose() * g;
    if (want_b) {
      Bdw.noalias() += body.mass * W;
      t.B.bottomRightCorner<3, 3>().noalias() += body.mass * W.transpose() * W;
      t.B.bottomRightCorner<3, 3>().noalias() += Jw.transpose() * Iw * Jw;
    }
  }
  t.Cqd.head<3>().noalias() += Jd.transpose() * f_delta;
  t.G.head<3>().noalias() -= m_grav * (Jd.transpose() * g);
  if (want_b) {
    t.B.topLeftCorner<3, 3>().noalias() += m_trans * Jd.transpose() * Jd;
    const Mat3 coupling = Jd.transpose() * Bdw;
    t.B.topRightCorner<3, 3>() += coupling;
    t.B.bottomLeftCorner<3, 3>() += coupling.transpose();
  }
  if (want_b) t.B = 0.5 * (t.B + t.B.transpose()).eval();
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
  ws.llt.compute(ws.terms.B);
  if (ws.llt.info() != Eigen::Success) return KinStatus::Singular;
  qdd = ws.llt.solve(tau - ws.terms.Cqd - ws.terms.G + ws.terms.spring);
  return KinStatus::Ok;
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
  const Mat3 R4 = rotZ(q[3]);
  const Mat3 R5 = R4 * rotY(q[4]);
  const Mat3 R6 = R5 * rotX(q[5]);
  const Vec3 o5 = p + R4 * m.wrist.t5;
  const Vec3 o6 = o5 + R5 * m.wrist.t6;
  v -= in.wrist[0].mass * g.dot(p + R4 * in.wrist[0].com);
  v -= in.wrist[1].mass * g.dot(o5 + R5 * in.wrist[1].com);
  v -= in.wrist[2].mass * g.dot(o6 + R6 * in.wrist[2].com);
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
