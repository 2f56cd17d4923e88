// SPDX-License-Identifier: MIT
#include "hapticon/core/model/kinematics.hpp"

#include <Eigen/Dense>
#include <cmath>
#include <limits>
#include <numbers>

#include "model/kinematics_detail.hpp"

namespace hapticon::core {

std::string_view toString(KinStatus s) {
  switch (s) {
    case KinStatus::Ok:
      return "ok";
    case KinStatus::NotFinite:
      return "input is not finite (NaN or infinity)";
    case KinStatus::NoIntersection:
      return "the delta cannot close: the three forearm spheres do not intersect";
    case KinStatus::Unreachable:
      return "the point is out of reach of the delta's arms";
    case KinStatus::Singular:
      return "singular configuration: the Jacobian cannot be inverted";
  }
  return "unknown";
}

Mat3 rotX(double a) {
  const double c = std::cos(a), s = std::sin(a);
  Mat3 r;
  r << 1, 0, 0, 0, c, -s, 0, s, c;
  return r;
}

Mat3 rotY(double a) {
  const double c = std::cos(a), s = std::sin(a);
  Mat3 r;
  r << c, 0, s, 0, 1, 0, -s, 0, c;
  return r;
}

Mat3 rotZ(double a) {
  const double c = std::cos(a), s = std::sin(a);
  Mat3 r;
  r << c, -s, 0, s, c, 0, 0, 0, 1;
  return r;
}

namespace {

// Elbow E_i, direction d_i and d_i' for one arm of direction u (column i of armDirections).
void armGeometry(const DeviceModel& m, const Vec3& u, double theta, Vec3& elbow, Vec3& d,
                 Vec3& dd) {
  const Vec3 z = Vec3::UnitZ();
  const double c = std::cos(theta), s = std::sin(theta);
  d = c * u + s * z;
  dd = -s * u + c * z;
  elbow = m.delta.base_radius * u + m.delta.upper_arm * d;
}

// Three spheres of equal radius L centred at c0, c1, c2: the intersection with larger z.
KinStatus intersectSpheres(const Vec3& c0, const Vec3& c1, const Vec3& c2, double L, Vec3& p) {
  const Vec3 d01 = c1 - c0;
  const double d = d01.norm();
  if (!(d > 1e-12)) return KinStatus::NoIntersection;
  const Vec3 ex = d01 / d;
  const Vec3 d02 = c2 - c0;
  const double i = ex.dot(d02);
  Vec3 eyv = d02 - i * ex;
  const double j = eyv.norm();
  if (!(j > 1e-12)) return KinStatus::NoIntersection;
  const Vec3 ey = eyv / j;
  const Vec3 ez = ex.cross(ey);
  const double x = 0.5 * d;  // equal radii
  const double y = (i * i + j * j - 2.0 * i * x) / (2.0 * j);
  const double z2 = L * L - x * x - y * y;
  if (!(z2 >= 0.0)) return KinStatus::NoIntersection;
  const double z = std::sqrt(z2);
  const Vec3 base = c0 + x * ex + y * ey;
  const Vec3 pa = base + z * ez;
  const Vec3 pb = base - z * ez;
  p = pa.z() >= pb.z() ? pa : pb;
  return KinStatus::Ok;
}

bool finite(const auto& v) {
  return v.allFinite();
}

}  // namespace

namespace detail {

Mat3 armDirections(const DeviceModel& m) {
  Mat3 U;
  for (int i = 0; i < 3; ++i)
    U.col(i) = m.armDirection(i);
  return U;
}

KinStatus deltaStateFrom(const DeviceModel& m, const Mat3& U, const Vec3& theta, DeltaState& s,
                         bool want_cond) {
  s.theta = theta;
  if (!finite(theta)) return KinStatus::NotFinite;
  const double l = m.delta.upper_arm;
  const double r = m.delta.platform_radius;
  Vec3 centre[3];
  for (int i = 0; i < 3; ++i) {
    Vec3 e, d, dd;
    armGeometry(m, U.col(i), theta[i], e, d, dd);
    s.elbow.col(i) = e;
    s.arm_dir.col(i) = d;
    s.arm_ddir.col(i) = dd;
    centre[i] = e - r * U.col(i);
  }
  const KinStatus st = intersectSpheres(centre[0], centre[1], centre[2], m.delta.forearm, s.p);
  if (st != KinStatus::Ok) return st;
  for (int i = 0; i < 3; ++i) {
    const Vec3 si = s.p - centre[i];  // C_i - E_i
    s.Jx.row(i) = si.transpose();
    s.Jtheta[i] = l * si.dot(s.arm_ddir.col(i));
  }
  const double scale = l * m.delta.forearm;
  if (!(s.Jtheta.cwiseAbs().minCoeff() > 1e-9 * scale)) return KinStatus::Singular;
  // Closed-form inverse: with rows r_i of Jx, Jx^-1 = [r1 x r2, r2 x r0, r0 x r1] / det.
  const Vec3 r0 = s.Jx.row(0).transpose();
  const Vec3 r1 = s.Jx.row(1).transpose();
  const Vec3 r2 = s.Jx.row(2).transpose();
  const Vec3 c0 = r1.cross(r2);
  const double det = r0.dot(c0);
  const double L = m.delta.forearm;
  if (!(std::abs(det) > 1e-12 * (L * L * L))) return KinStatus::Singular;
  const double inv_det = 1.0 / det;
  s.Jx_inv.col(0) = c0 * inv_det;
  s.Jx_inv.col(1) = r2.cross(r0) * inv_det;
  s.Jx_inv.col(2) = r0.cross(r1) * inv_det;
  // Jd = Jx^-1 diag(J_theta).
  for (int j = 0; j < 3; ++j)
    s.Jd.col(j) = s.Jx_inv.col(j) * s.Jtheta[j];
  if (!want_cond) {
    s.cond = std::numeric_limits<double>::quiet_NaN();
    return KinStatus::Ok;
  }
  // cond(Jd) = sqrt(lambda_max / lambda_min) of Jd^T Jd, by the closed-form 3x3 symmetric
  // eigensolver: a tenth of the cost of an SVD.
  Eigen::SelfAdjointEigenSolver<Mat3> es;
  es.computeDirect(s.Jd.transpose() * s.Jd, Eigen::EigenvaluesOnly);
  const Vec3 ev = es.eigenvalues();  // ascending
  s.cond = ev[0] > 0.0 ? std::sqrt(ev[2] / ev[0]) : std::numeric_limits<double>::infinity();
  return KinStatus::Ok;
}

void wristRotations(const Vec6& q, WristRotations& r) {
  // Rz(q4), Rz(q4) Ry(q5) and Rz(q4) Ry(q5) Rx(q6) multiplied out (the products' zeros and ones
  // known): the same matrices as rotZ(q4) * rotY(q5) * rotX(q6) to rounding.
  const double c4 = std::cos(q[3]), s4 = std::sin(q[3]);
  const double c5 = std::cos(q[4]), s5 = std::sin(q[4]);
  const double c6 = std::cos(q[5]), s6 = std::sin(q[5]);
  r.R4 << c4, -s4, 0.0, s4, c4, 0.0, 0.0, 0.0, 1.0;
  r.R5 << c4 * c5, -s4, c4 * s5, s4 * c5, c4, s4 * s5, -s5, 0.0, c5;
  const Vec3 a = r.R5.col(1);
  const Vec3 b = r.R5.col(2);
  r.R6.col(0) = r.R5.col(0);
  r.R6.col(1) = c6 * a + s6 * b;
  r.R6.col(2) = c6 * b - s6 * a;
}

void handleJacobianFrom(const DeviceModel& m, const DeltaState& s, const WristRotations& r,
                        Mat6& J) {
  const Vec3 o5 = s.p + r.R4 * m.wrist.t5;
  const Vec3 o6 = o5 + r.R5 * m.wrist.t6;
  const Vec3 h = o6 + r.R6 * m.wrist.th;
  const Vec3 z4 = Vec3::UnitZ();
  const Vec3 y5 = r.R4.col(1);
  const Vec3 x6 = r.R5.col(0);
  J.block<3, 3>(0, 0) = s.Jd;
  J.block<3, 1>(0, 3) = z4.cross(h - s.p);
  J.block<3, 1>(0, 4) = y5.cross(h - o5);
  J.block<3, 1>(0, 5) = x6.cross(h - o6);
  J.block<3, 3>(3, 0).setZero();
  J.block<3, 1>(3, 3) = z4;
  J.block<3, 1>(3, 4) = y5;
  J.block<3, 1>(3, 5) = x6;
}

}  // namespace detail

KinStatus deltaForward(const DeviceModel& m, const Vec3& theta, Vec3& p) {
  if (!finite(theta)) return KinStatus::NotFinite;
  const Mat3 U = detail::armDirections(m);
  Vec3 centre[3];
  for (int i = 0; i < 3; ++i) {
    Vec3 e, d, dd;
    armGeometry(m, U.col(i), theta[i], e, d, dd);
    centre[i] = e - m.delta.platform_radius * U.col(i);
  }
  return intersectSpheres(centre[0], centre[1], centre[2], m.delta.forearm, p);
}

KinStatus deltaInverse(const DeviceModel& m, const Vec3& p, Vec3& theta) {
  if (!finite(p)) return KinStatus::NotFinite;
  const double l = m.delta.upper_arm;
  const double L = m.delta.forearm;
  for (int i = 0; i < 3; ++i) {
    const Vec3 u = m.armDirection(i);
    const Vec3 D = p + (m.delta.platform_radius - m.delta.base_radius) * u;
    const double a = 2.0 * l * D.dot(u);
    const double b = 2.0 * l * D.z();
    const double c = D.squaredNorm() + l * l - L * L;
    const double h = std::hypot(a, b);
    if (!(h > 0.0) || std::abs(c) > h) return KinStatus::Unreachable;
    double t = std::atan2(b, a) - std::acos(c / h);
    if (t <= -std::numbers::pi) t += 2.0 * std::numbers::pi;
    if (t > std::numbers::pi) t -= 2.0 * std::numbers::pi;
    theta[i] = t;
  }
  return KinStatus::Ok;
}

KinStatus deltaState(const DeviceModel& m, const Vec3& theta, DeltaState& s) {
  return detail::deltaStateFrom(m, detail::armDirections(m), theta, s, true);
}

Vec3 deltaBiasAccel(const DeviceModel& m, const DeltaState& s, const Vec3& theta_dot) {
  // Differentiating |C_i - E_i|^2 = L^2 twice with theta_ddot = 0:
  // s_i . p_ddot = -l theta_dot_i^2 s_i . d_i - |p_dot - E_dot_i|^2.
  const double l = m.delta.upper_arm;
  const Vec3 pd = s.Jd * theta_dot;
  Vec3 rhs;
  for (int i = 0; i < 3; ++i) {
    const Vec3 si = s.Jx.row(i).transpose();
    const Vec3 ed = l * s.arm_ddir.col(i) * theta_dot[i];
    rhs[i] = -l * theta_dot[i] * theta_dot[i] * si.dot(s.arm_dir.col(i)) - (pd - ed).squaredNorm();
  }
  return s.Jx_inv * rhs;
}

KinStatus deltaSingularity(const DeviceModel& m, const Vec3& theta, Singularity& out) {
  DeltaState s;
  const KinStatus st = deltaForward(m, theta, s.p);
  if (st != KinStatus::Ok) return st;
  const KinStatus js = deltaState(m, theta, s);
  const Eigen::JacobiSVD<Mat3> svd(s.Jx);
  const Vec3 sv = svd.singularValues();
  out.cond_jx = sv[2] > 0.0 ? sv[0] / sv[2] : std::numeric_limits<double>::infinity();
  out.min_jtheta = s.Jtheta.cwiseAbs().minCoeff() / (m.delta.upper_arm * m.delta.forearm);
  out.cond_jd = js == KinStatus::Ok ? s.cond : std::numeric_limits<double>::infinity();
  return KinStatus::Ok;
}

KinStatus handleForward(const DeviceModel& m, const Vec6& q, HandlePose& pose) {
  if (!finite(q)) return KinStatus::NotFinite;
  const KinStatus st = deltaForward(m, q.head<3>(), pose.platform);
  if (st != KinStatus::Ok) return st;
  detail::WristRotations r;
  detail::wristRotations(q, r);
  pose.position = pose.platform + r.R4 * m.wrist.t5 + r.R5 * m.wrist.t6 + r.R6 * m.wrist.th;
  pose.rotation = r.R6;
  return KinStatus::Ok;
}

void handleJacobian(const DeviceModel& m, const DeltaState& s, const Vec6& q, Mat6& J) {
  detail::WristRotations r;
  detail::wristRotations(q, r);
  detail::handleJacobianFrom(m, s, r, J);
}

KinStatus handleJacobian(const DeviceModel& m, const Vec6& q, Mat6& J) {
  if (!finite(q)) return KinStatus::NotFinite;
  DeltaState s;
  const KinStatus st = detail::deltaStateFrom(m, detail::armDirections(m), q.head<3>(), s, false);
  if (st != KinStatus::Ok) return st;
  handleJacobian(m, s, q, J);
  return KinStatus::Ok;
}

KinStatus handleKinematics(const DeviceModel& m, const Vec6& q, const Vec6& qd, HandlePose& pose,
                           Mat6& J, Vec6& jdot_qd) {
  if (!finite(q) || !finite(qd)) return KinStatus::NotFinite;
  DeltaState s;
  const KinStatus st = detail::deltaStateFrom(m, detail::armDirections(m), q.head<3>(), s, false);
  if (st != KinStatus::Ok) return st;
  detail::WristRotations r;
  detail::wristRotations(q, r);
  const Vec3 r45 = r.R4 * m.wrist.t5;
  const Vec3 r56 = r.R5 * m.wrist.t6;
  const Vec3 r6h = r.R6 * m.wrist.th;
  pose.platform = s.p;
  pose.position = s.p + r45 + r56 + r6h;
  pose.rotation = r.R6;
  detail::handleJacobianFrom(m, s, r, J);
  // Bias accelerations link by link: a joint axis fixed in the previous link turns with it
  // (alpha += w x qd a), a point fixed in a link accelerates by alpha x r + w x (w x r).
  const Vec3 a4 = Vec3::UnitZ();
  const Vec3 a5 = r.R4.col(1);
  const Vec3 a6 = r.R5.col(0);
  const Vec3 w4 = qd[3] * a4;
  const Vec3 w5 = w4 + qd[4] * a5;
  const Vec3 w6 = w5 + qd[5] * a6;
  const Vec3 alpha5 = w4.cross(qd[4] * a5);
  const Vec3 alpha6 = alpha5 + w5.cross(qd[5] * a6);
  const Vec3 ao4 = deltaBiasAccel(m, s, qd.head<3>());
  const Vec3 ao5 = ao4 + w4.cross(w4.cross(r45));
  const Vec3 ao6 = ao5 + alpha5.cross(r56) + w5.cross(w5.cross(r56));
  jdot_qd.head<3>() = ao6 + alpha6.cross(r6h) + w6.cross(w6.cross(r6h));
  jdot_qd.tail<3>() = alpha6;
  return KinStatus::Ok;
}

KinStatus wrenchToJointTorques(const DeviceModel& m, const Vec6& q, const Vec6& wrench, Vec6& tau) {
  if (!finite(wrench)) return KinStatus::NotFinite;
  Mat6 J;
  const KinStatus st = handleJacobian(m, q, J);
  if (st != KinStatus::Ok) return st;
  tau = J.transpose() * wrench;
  return KinStatus::Ok;
}

}  // namespace hapticon::core
