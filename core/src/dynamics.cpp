#include "hapticon/core/dynamics.hpp"

#include <Eigen/Dense>

namespace hapticon::core {

namespace {

// Adds the body with linear Jacobian Jv (3x6) of a point of mass `mass`, its bias acceleration
// a (Jv_dot q_dot) and gravity.
void addPointMass(double mass, const Mat36& Jv, const Vec3& a, const Vec3& g, bool want_b,
                  DynamicsTerms& t) {
  if (want_b) t.B.noalias() += mass * Jv.transpose() * Jv;
  t.Cqd.noalias() += mass * Jv.transpose() * a;
  t.G.noalias() -= mass * Jv.transpose() * g;
}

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

  Mat36 Jp = Mat36::Zero();  // platform (and every forearm's lower end C_i)
  Jp.leftCols<3>() = s.Jd;
  const Vec3 ap = deltaBiasAccel(m, s, qd.head<3>());

  // Platform.
  addPointMass(in.platform_mass, Jp, ap, g, want_b, t);

  for (int i = 0; i < 3; ++i) {
    const Vec3 d = s.arm_dir.col(i);
    const Vec3 dd = s.arm_ddir.col(i);
    // Upper arm: uniform rod about its joint; gravity at its midpoint (l/2 d_i).
    if (want_b) t.B(i, i) += in.upper_arm_mass * l * l / 3.0;
    t.G[i] -= in.upper_arm_mass * g.dot(0.5 * l * dd);
    // Forearm: T = (m2/6)(|E'|^2 + E'.C' + |C'|^2) = 1/2 [vE;vC]^T M [vE;vC],
    // M = (m2/3)[[I, I/2], [I/2, I]]; gravity at the midpoint (E + C)/2.
    Mat36 JE = Mat36::Zero();
    JE.col(i) = l * dd;
    const Vec3 aE = -l * d * qd[i] * qd[i];
    const double k = in.forearm_mass / 3.0;
    if (want_b) {
      t.B.noalias() += k * (JE.transpose() * JE + Jp.transpose() * Jp);
      const Mat6 cross = JE.transpose() * Jp;
      t.B.noalias() += 0.5 * k * (cross + cross.transpose());
    }
    t.Cqd.noalias() += k * (JE.transpose() * (aE + 0.5 * ap) + Jp.transpose() * (0.5 * aE + ap));
    t.G.noalias() -= 0.5 * in.forearm_mass * (JE + Jp).transpose() * g;
  }

  // Wrist bodies: link 4, link 5, handle.
  WristFrames f;
  wristFrames(m, q, qd, s.p, ap, f);
  for (int b = 0; b < 3; ++b) {
    const WristBody& body = in.wrist[b];
    const Vec3 r = f.R[b] * body.com;
    const Vec3 c = f.o[b] + r;
    Mat36 Jv = Jp;
    Mat36 Jw = Mat36::Zero();
    for (int j = 0; j <= b; ++j) {
      Jv.col(3 + j) = f.axis[j].cross(c - f.o[j]);
      Jw.col(3 + j) = f.axis[j];
    }
    const Vec3 ac = f.ao[b] + f.alpha[b].cross(r) + f.w[b].cross(f.w[b].cross(r));
    addPointMass(body.mass, Jv, ac, g, want_b, t);
    const Mat3 Iw = f.R[b] * body.inertia * f.R[b].transpose();
    if (want_b) t.B.noalias() += Jw.transpose() * Iw * Jw;
    t.Cqd.noalias() += Jw.transpose() * (Iw * f.alpha[b] + f.w[b].cross(Iw * f.w[b]));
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
