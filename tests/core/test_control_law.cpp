// SPDX-License-Identifier: MIT
#include <gtest/gtest.h>

#include <Eigen/LU>

#include "hapticon/core/engine/control_law.hpp"
#include "hapticon/core/model/dynamics.hpp"
#include "hapticon/core/model/kinematics.hpp"

namespace hapticon::core {
namespace {

const Vec7 kQ = (Vec7() << 0.3, 0.4, 0.35, 0.2, -0.1, 0.15, 0.2).finished();

struct ControlLawFixture : ::testing::Test {
  DeviceModel model;
  ControlLaw law{model};

  ControlInput input(const Vec7& q, const Vec7& qd) {
    ControlInput in;
    in.q = q;
    in.qd = qd;
    in.handle.valid = handleForward(model, q.head<6>(), in.handle.pose) == KinStatus::Ok &&
                      handleJacobian(model, q.head<6>(), in.handle.J) == KinStatus::Ok;
    in.handle.twist = in.handle.J * qd.head<6>();
    return in;
  }
  // Linear-velocity Jacobian of the handle point by central differences (independent of J_h).
  Eigen::Matrix<double, 3, 6> jvFiniteDifference(const Vec7& q) {
    Eigen::Matrix<double, 3, 6> J;
    const double h = 1e-7;
    for (int k = 0; k < 6; ++k) {
      Vec6 qp = q.head<6>(), qm = q.head<6>();
      qp(k) += h;
      qm(k) -= h;
      HandlePose a, b;
      EXPECT_EQ(handleForward(model, qp, a), KinStatus::Ok);
      EXPECT_EQ(handleForward(model, qm, b), KinStatus::Ok);
      J.col(k) = (a.position - b.position) / (2.0 * h);
    }
    return J;
  }
  Vec7 gravity(const Vec7& q) {
    Vec6 G;
    EXPECT_EQ(computeGravity(model, q.head<6>(), G), KinStatus::Ok);
    Vec7 t = Vec7::Zero();
    t.head<6>() = G - springTorques(model, q.head<6>());
    return t;
  }
};

TEST_F(ControlLawFixture, GravityCompensationCancelsTheModelsGravityMinusSprings) {
  ControlParams p;
  ControlOutput out;
  law.compute(input(kQ, Vec7::Zero()), p, out);
  EXPECT_TRUE(out.tau.isApprox(gravity(kQ), 1e-12));
  EXPECT_TRUE(out.tau_gravity.isApprox(gravity(kQ), 1e-12));
  p.gravity_compensation = false;
  law.compute(input(kQ, Vec7::Zero()), p, out);
  EXPECT_EQ(out.tau, Vec7::Zero());
}

TEST_F(ControlLawFixture, WallPushesAlongItsNormalOnlyWhenPenetrated) {
  ControlParams p;
  p.gravity_compensation = false;
  p.saturate = false;
  p.wall_enabled = true;
  p.wall_stiffness = 100.0;
  p.wall_damping = 0.0;
  p.wall_normal = Vec3(1.0, 0.0, 0.0);  // free space above (x is up)
  const ControlInput in = input(kQ, Vec7::Zero());
  const Vec3 x = in.handle.pose.position;

  p.wall_point = x - Vec3(0.005, 0.0, 0.0);  // handle 5 mm above the wall: no contact
  ControlOutput out;
  law.compute(in, p, out);
  EXPECT_FALSE(out.wall_contact);
  EXPECT_EQ(out.tau, Vec7::Zero());

  p.wall_point = x + Vec3(0.01, 0.0, 0.0);  // 10 mm inside
  law.compute(in, p, out);
  EXPECT_TRUE(out.wall_contact);
  EXPECT_NEAR(out.wall_penetration, 0.01, 1e-15);
  const Vec3 f(1.0, 0.0, 0.0);  // k d n = 100 * 0.01
  EXPECT_TRUE(out.wrench.head<3>().isApprox(f, 1e-12));
  const Vec6 expected = jvFiniteDifference(kQ).transpose() * f;
  EXPECT_LT((out.tau.head<6>() - expected).norm(), 1e-7) << out.tau.transpose();
  EXPECT_EQ(out.tau(6), 0.0);
}

TEST_F(ControlLawFixture, WallDampingNeverPullsIntoTheWall) {
  ControlParams p;
  p.gravity_compensation = false;
  p.saturate = false;
  p.wall_enabled = true;
  p.wall_stiffness = 100.0;
  p.wall_damping = 50.0;
  p.wall_normal = Vec3(1.0, 0.0, 0.0);
  // Moving out of the wall fast: k d - b v < 0, clamped to zero force.
  Vec7 qd = Vec7::Zero();
  ControlInput in = input(kQ, qd);
  const Eigen::Matrix<double, 3, 6> Jv = in.handle.J.topRows<3>();
  // A joint velocity giving handle velocity +x (out of the wall) of 0.1 m/s.
  const Mat3 JJt = Jv * Jv.transpose();
  const Vec6 qd6 = Jv.transpose() * JJt.inverse() * Vec3(0.1, 0.0, 0.0);
  qd.head<6>() = qd6;
  in = input(kQ, qd);
  p.wall_point = in.handle.pose.position + Vec3(0.001, 0.0, 0.0);
  ControlOutput out;
  law.compute(in, p, out);
  EXPECT_TRUE(out.wall_contact);
  EXPECT_EQ(out.wrench, Vec6::Zero());
  // Moving in: the damping adds to the spring.
  in = input(kQ, -qd);
  law.compute(in, p, out);
  EXPECT_NEAR(out.wrench(0), 100.0 * 0.001 + 50.0 * 0.1, 1e-9);
}

TEST_F(ControlLawFixture, SpringsToASetPoint) {
  ControlParams p;
  p.gravity_compensation = false;
  p.saturate = false;
  p.spring_mode = SpringMode::Joint;
  p.joint_setpoint = kQ + Vec7::Constant(0.01);
  p.joint_stiffness = Vec7::Constant(3.0);
  p.joint_damping = Vec7::Constant(0.5);
  const Vec7 qd = Vec7::Constant(0.02);
  ControlOutput out;
  law.compute(input(kQ, qd), p, out);
  EXPECT_TRUE(out.tau.isApprox(Vec7::Constant(3.0 * 0.01 - 0.5 * 0.02), 1e-12));

  p.spring_mode = SpringMode::Cartesian;
  const ControlInput in = input(kQ, Vec7::Zero());
  p.cartesian_setpoint = in.handle.pose.position + Vec3(0.0, 0.01, -0.02);
  p.cartesian_stiffness = 50.0;
  law.compute(in, p, out);
  const Vec3 f = 50.0 * Vec3(0.0, 0.01, -0.02);
  EXPECT_TRUE(out.wrench.head<3>().isApprox(f, 1e-12));
  EXPECT_LT((out.tau.head<6>() - jvFiniteDifference(kQ).transpose() * f).norm(), 1e-7);
}

TEST_F(ControlLawFixture, SaturationClampsEachJointAndFlagsIt) {
  ControlParams p;
  p.gravity_compensation = false;
  p.spring_mode = SpringMode::Joint;
  p.joint_setpoint = kQ;
  p.joint_setpoint(0) += 10.0;
  p.joint_setpoint(4) -= 10.0;
  p.joint_stiffness = Vec7::Constant(1.0);
  ControlOutput out;
  law.compute(input(kQ, Vec7::Zero()), p, out);
  EXPECT_DOUBLE_EQ(out.tau(0), model.motors.torque_limit(0));
  EXPECT_DOUBLE_EQ(out.tau(4), -model.motors.torque_limit(4));
  EXPECT_TRUE(out.saturated[0]);
  EXPECT_TRUE(out.saturated[4]);
  EXPECT_FALSE(out.saturated[1]);
}

TEST(ControlParamsValidation, NamesTheBadField) {
  ControlParams p;
  EXPECT_EQ(validate(p), nullptr);
  p.wall_stiffness = -1.0;
  EXPECT_STREQ(validate(p), "wall_stiffness must be >= 0 [N/m]");
  p = {};
  p.joint_damping(3) = std::nan("");
  EXPECT_STREQ(validate(p), "joint_damping must be >= 0 [N·m·s/rad]");
}

}  // namespace
}  // namespace hapticon::core
