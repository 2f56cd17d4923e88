// SPDX-License-Identifier: MIT
// Kinematics checked against device-model.md's closed values, finite differences of the forward
// kinematics, and FK/IK round trips.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <numbers>
#include <random>

#include "hapticon/core/model/device_model.hpp"
#include "hapticon/core/model/kinematics.hpp"
#include "matrix_compare.hpp"

namespace hc = hapticon::core;
using hapticon::test::matricesNear;

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

const hc::DeviceModel& model() {
  static const hc::DeviceModel m = hc::referenceDevice();
  return m;
}

// A configuration drawn uniformly from the joint-limit box (joints 1-6).
hc::Vec6 randomQ(std::mt19937_64& rng) {
  const auto& m = model();
  hc::Vec6 q;
  for (int j = 0; j < 6; ++j) {
    std::uniform_real_distribution<double> u(m.limits.lower[j], m.limits.upper[j]);
    q[j] = u(rng);
  }
  return q;
}

hc::Vec3 handlePosition(const hc::Vec6& q) {
  hc::HandlePose pose;
  EXPECT_EQ(hc::handleForward(model(), q, pose), hc::KinStatus::Ok);
  return pose.position;
}

hc::Mat3 handleRotation(const hc::Vec6& q) {
  hc::HandlePose pose;
  EXPECT_EQ(hc::handleForward(model(), q, pose), hc::KinStatus::Ok);
  return pose.rotation;
}

}  // namespace

TEST(Kinematics, HomePoseMatchesDeviceModel) {
  hc::Vec3 p;
  ASSERT_EQ(hc::deltaForward(model(), hc::Vec3::Zero(), p), hc::KinStatus::Ok);
  EXPECT_TRUE(matricesNear(p, hc::Vec3(0, 0, 0.131718), 1e-6));
  hc::HandlePose pose;
  ASSERT_EQ(hc::handleForward(model(), hc::Vec6::Zero(), pose), hc::KinStatus::Ok);
  EXPECT_TRUE(matricesNear(pose.position, hc::Vec3(0, 0.042, 0.248218), 1e-6));
  EXPECT_TRUE(matricesNear(pose.rotation, hc::Mat3::Identity(), 1e-15));
}

TEST(Kinematics, ClosureHoldsForEveryArm) {
  std::mt19937_64 rng(11);
  const auto& m = model();
  for (int n = 0; n < 200; ++n) {
    const hc::Vec6 q = randomQ(rng);
    hc::Vec3 p;
    if (hc::deltaForward(m, q.head<3>(), p) != hc::KinStatus::Ok) continue;
    for (int i = 0; i < 3; ++i) {
      const hc::Vec3 u = m.armDirection(i);
      const hc::Vec3 e =
          m.delta.base_radius * u +
          m.delta.upper_arm * (std::cos(q[i]) * u + std::sin(q[i]) * hc::Vec3::UnitZ());
      EXPECT_NEAR((p + m.delta.platform_radius * u - e).norm(), m.delta.forearm, 1e-12);
    }
  }
}

TEST(Kinematics, ForwardInverseRoundTripOverJointBox) {
  std::mt19937_64 rng(1);
  int checked = 0;
  for (int n = 0; n < 2000; ++n) {
    const hc::Vec3 theta = randomQ(rng).head<3>();
    hc::Vec3 p, back;
    if (hc::deltaForward(model(), theta, p) != hc::KinStatus::Ok) continue;
    ASSERT_EQ(hc::deltaInverse(model(), p, back), hc::KinStatus::Ok);
    ASSERT_TRUE(matricesNear(back, theta, 1e-9)) << "theta " << theta.transpose();
    hc::Vec3 p2;
    ASSERT_EQ(hc::deltaForward(model(), back, p2), hc::KinStatus::Ok);
    ASSERT_TRUE(matricesNear(p2, p, 1e-12));
    ++checked;
  }
  EXPECT_GT(checked, 1500);  // the joint box is mostly valid
}

TEST(Kinematics, DeltaJacobianMatchesFiniteDifferences) {
  std::mt19937_64 rng(2);
  for (int n = 0; n < 100; ++n) {
    const hc::Vec3 theta = randomQ(rng).head<3>();
    hc::DeltaState s;
    if (hc::deltaState(model(), theta, s) != hc::KinStatus::Ok) continue;
    hc::Mat3 fd;
    const double h = 1e-6;
    for (int j = 0; j < 3; ++j) {
      hc::Vec3 tp = theta, tm = theta, pp, pm;
      tp[j] += h;
      tm[j] -= h;
      ASSERT_EQ(hc::deltaForward(model(), tp, pp), hc::KinStatus::Ok);
      ASSERT_EQ(hc::deltaForward(model(), tm, pm), hc::KinStatus::Ok);
      fd.col(j) = (pp - pm) / (2 * h);
    }
    EXPECT_TRUE(matricesNear(s.Jd, fd, 1e-7 * (1.0 + s.cond)));
  }
}

TEST(Kinematics, DeltaBiasAccelerationMatchesSecondDifference) {
  // p(t) along theta(t) = theta0 + w t: p_ddot(0) = Jd*0 + bias(w).
  std::mt19937_64 rng(3);
  for (int n = 0; n < 50; ++n) {
    const hc::Vec3 theta = randomQ(rng).head<3>();
    const hc::Vec3 w = hc::Vec3::Random() * 3.0;
    hc::DeltaState s;
    if (hc::deltaState(model(), theta, s) != hc::KinStatus::Ok || s.cond > 50) continue;
    const double h = 1e-4;
    hc::Vec3 pp, p0, pm;
    ASSERT_EQ(hc::deltaForward(model(), theta + h * w, pp), hc::KinStatus::Ok);
    ASSERT_EQ(hc::deltaForward(model(), theta, p0), hc::KinStatus::Ok);
    ASSERT_EQ(hc::deltaForward(model(), theta - h * w, pm), hc::KinStatus::Ok);
    const hc::Vec3 fd = (pp - 2 * p0 + pm) / (h * h);
    EXPECT_TRUE(matricesNear(hc::deltaBiasAccel(model(), s, w), fd, 1e-4, 1e-4));
  }
}

TEST(Kinematics, HandleJacobianMatchesFiniteDifferences) {
  std::mt19937_64 rng(4);
  int checked = 0;
  for (int n = 0; n < 100; ++n) {
    const hc::Vec6 q = randomQ(rng);
    hc::Mat6 J;
    if (hc::handleJacobian(model(), q, J) != hc::KinStatus::Ok) continue;
    hc::Mat6 fd;
    const double h = 1e-6;
    const hc::Mat3 R = handleRotation(q);
    for (int j = 0; j < 6; ++j) {
      hc::Vec6 qp = q, qm = q;
      qp[j] += h;
      qm[j] -= h;
      fd.block<3, 1>(0, j) = (handlePosition(qp) - handlePosition(qm)) / (2 * h);
      // Angular velocity: skew(w) = R_dot R^T.
      const hc::Mat3 W = (handleRotation(qp) - handleRotation(qm)) / (2 * h) * R.transpose();
      fd.block<3, 1>(3, j) = hc::Vec3(W(2, 1), W(0, 2), W(1, 0));
    }
    EXPECT_TRUE(matricesNear(J, fd, 1e-6));
    ++checked;
  }
  EXPECT_GT(checked, 50);
}

// handleKinematics: the same pose and Jacobian as handleForward / handleJacobian, and its bias
// acceleration J_dot q_dot equal to the second difference of the handle's position along
// q(t) = q + t q_dot (linear) and to the difference of the twist J(q + t q_dot) q_dot (angular).
TEST(Kinematics, HandleKinematicsBiasAccelerationMatchesDifferences) {
  std::mt19937_64 rng(14);
  int checked = 0;
  for (int n = 0; n < 100; ++n) {
    const hc::Vec6 q = randomQ(rng);
    const hc::Vec6 qd = hc::Vec6::Random() * 3.0;
    hc::HandlePose pose, ref_pose;
    hc::Mat6 J, ref_J;
    hc::Vec6 jdot_qd;
    if (hc::handleKinematics(model(), q, qd, pose, J, jdot_qd) != hc::KinStatus::Ok) continue;
    ASSERT_EQ(hc::handleForward(model(), q, ref_pose), hc::KinStatus::Ok);
    ASSERT_EQ(hc::handleJacobian(model(), q, ref_J), hc::KinStatus::Ok);
    EXPECT_TRUE(matricesNear(pose.position, ref_pose.position, 1e-15));
    EXPECT_TRUE(matricesNear(pose.platform, ref_pose.platform, 1e-15));
    EXPECT_TRUE(matricesNear(pose.rotation, ref_pose.rotation, 1e-15));
    EXPECT_TRUE(matricesNear(J, ref_J, 1e-15));
    const double h = 1e-4;
    hc::Mat6 Jp, Jm;
    ASSERT_EQ(hc::handleJacobian(model(), q + h * qd, Jp), hc::KinStatus::Ok);
    ASSERT_EQ(hc::handleJacobian(model(), q - h * qd, Jm), hc::KinStatus::Ok);
    const hc::Vec3 lin_fd =
        (handlePosition(q + h * qd) - 2.0 * handlePosition(q) + handlePosition(q - h * qd)) /
        (h * h);
    const hc::Vec6 twist_fd = (Jp - Jm) * qd / (2.0 * h);
    EXPECT_TRUE(matricesNear(jdot_qd.head<3>(), lin_fd, 1e-4, 1e-4)) << "n " << n;
    EXPECT_TRUE(matricesNear(jdot_qd, twist_fd, 1e-5, 1e-5)) << "n " << n;
    ++checked;
  }
  EXPECT_GT(checked, 50);
  hc::HandlePose pose;
  hc::Mat6 J;
  hc::Vec6 a;
  hc::Vec6 bad = hc::Vec6::Zero();
  bad[4] = std::nan("");
  EXPECT_EQ(hc::handleKinematics(model(), hc::Vec6::Zero(), bad, pose, J, a),
            hc::KinStatus::NotFinite);
}

TEST(Kinematics, RotationIsZyxEuler) {
  const hc::Vec6 q(0.1, 0.2, 0.3, 0.4, -0.5, 0.6);
  const hc::Mat3 expected = Eigen::AngleAxisd(0.4, hc::Vec3::UnitZ()).toRotationMatrix() *
                            Eigen::AngleAxisd(-0.5, hc::Vec3::UnitY()).toRotationMatrix() *
                            Eigen::AngleAxisd(0.6, hc::Vec3::UnitX()).toRotationMatrix();
  EXPECT_TRUE(matricesNear(handleRotation(q), expected, 1e-14));
}

TEST(Kinematics, WrenchMapsThroughVirtualWork) {
  // A constant force f at the handle: tau = -dV/dq with V = -f.h(q).
  std::mt19937_64 rng(5);
  const hc::Vec3 f(1.5, -2.0, 0.7);
  for (int n = 0; n < 30; ++n) {
    const hc::Vec6 q = randomQ(rng);
    hc::Vec6 tau;
    hc::Vec6 w;
    w << f, hc::Vec3::Zero();
    if (hc::wrenchToJointTorques(model(), q, w, tau) != hc::KinStatus::Ok) continue;
    hc::Vec6 fd;
    const double h = 1e-6;
    for (int j = 0; j < 6; ++j) {
      hc::Vec6 qp = q, qm = q;
      qp[j] += h;
      qm[j] -= h;
      fd[j] = f.dot(handlePosition(qp) - handlePosition(qm)) / (2 * h);
    }
    EXPECT_TRUE(matricesNear(tau, fd, 1e-6));
  }
}

TEST(Kinematics, InvalidInputsAreStatusesNotNaN) {
  hc::Vec3 p, theta;
  EXPECT_EQ(hc::deltaForward(model(), hc::Vec3(std::nan(""), 0, 0), p), hc::KinStatus::NotFinite);
  EXPECT_EQ(hc::deltaInverse(model(), hc::Vec3(0, 0, 2.0), theta), hc::KinStatus::Unreachable);
  EXPECT_EQ(hc::deltaInverse(model(), hc::Vec3(0, 0, INFINITY), theta), hc::KinStatus::NotFinite);
  // Arms folded far apart: the spheres cannot meet.
  EXPECT_EQ(hc::deltaForward(model(), hc::Vec3(-3.0, 0.0, 0.0), p), hc::KinStatus::NoIntersection);
  hc::HandlePose pose;
  hc::Vec6 q = hc::Vec6::Zero();
  q[4] = std::numeric_limits<double>::infinity();
  EXPECT_EQ(hc::handleForward(model(), q, pose), hc::KinStatus::NotFinite);
  hc::Mat6 J;
  EXPECT_EQ(hc::handleJacobian(model(), q, J), hc::KinStatus::NotFinite);
}

TEST(Kinematics, SingularityMeasureGrowsNearSerialSingularity) {
  // Sweep joint 1: where J_theta,11 = l (C1 - E1).d1' changes sign, the forearm is aligned with
  // the upper arm's motion and the delta is singular.
  hc::Singularity prev{}, cur{};
  double prev_jt = 0.0;
  bool found = false;
  hc::DeltaState s;
  for (double t = -90 * kDeg; t < 180 * kDeg; t += 0.01 * kDeg) {
    const hc::Vec3 theta(t, 0.0, 0.0);
    hc::Vec3 p;
    if (hc::deltaForward(model(), theta, p) != hc::KinStatus::Ok) continue;
    hc::deltaState(model(), theta, s);
    const double jt = s.Jtheta[0];
    if (prev_jt != 0.0 && jt * prev_jt < 0.0) {
      ASSERT_EQ(hc::deltaSingularity(model(), theta, cur), hc::KinStatus::Ok);
      EXPECT_LT(cur.min_jtheta, 1e-3);
      EXPECT_GT(cur.cond_jd, 1e3);
      found = true;
      break;
    }
    prev_jt = jt;
  }
  EXPECT_TRUE(found);
  ASSERT_EQ(hc::deltaSingularity(model(), hc::Vec3::Zero(), prev), hc::KinStatus::Ok);
  EXPECT_LT(prev.cond_jd, 10.0);
  EXPECT_GT(prev.min_jtheta, 0.1);
}
