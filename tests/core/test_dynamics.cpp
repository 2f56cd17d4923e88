// SPDX-License-Identifier: MIT
// Dynamics checked without trusting the code: kinetic energy from finite-difference body
// velocities, the Christoffel form from finite differences of B, G as the gradient of the
// potential, skew-symmetry of B_dot - 2C, and energy conservation in an unforced simulation.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <random>

#include "hapticon/core/model/device_model.hpp"
#include "hapticon/core/model/dynamics.hpp"
#include "hapticon/core/model/kinematics.hpp"
#include "matrix_compare.hpp"

namespace hc = hapticon::core;
using hapticon::test::matricesNear;

namespace {

const hc::DeviceModel& model() {
  static const hc::DeviceModel m = hc::referenceDevice();
  return m;
}

hc::Vec6 randomQ(std::mt19937_64& rng, double shrink = 1.0) {
  const auto& m = model();
  hc::Vec6 q;
  for (int j = 0; j < 6; ++j) {
    const double mid = 0.5 * (m.limits.lower[j] + m.limits.upper[j]);
    const double half = 0.5 * (m.limits.upper[j] - m.limits.lower[j]) * shrink;
    std::uniform_real_distribution<double> u(mid - half, mid + half);
    q[j] = u(rng);
  }
  return q;
}

// Positions of every body point and the wrist rotations, written from device-model.md
// independently of the library's dynamics (only delta FK is reused).
struct Bodies {
  hc::Vec3 E[3], C[3], p;
  hc::Vec3 com[3];
  hc::Mat3 R[3];
};

bool bodies(const hc::Vec6& q, Bodies& b) {
  const auto& m = model();
  if (hc::deltaForward(m, q.head<3>(), b.p) != hc::KinStatus::Ok) return false;
  for (int i = 0; i < 3; ++i) {
    const hc::Vec3 u = m.armDirection(i);
    b.E[i] = m.delta.base_radius * u +
             m.delta.upper_arm * (std::cos(q[i]) * u + std::sin(q[i]) * hc::Vec3::UnitZ());
    b.C[i] = b.p + m.delta.platform_radius * u;
  }
  b.R[0] = Eigen::AngleAxisd(q[3], hc::Vec3::UnitZ()).toRotationMatrix();
  b.R[1] = b.R[0] * Eigen::AngleAxisd(q[4], hc::Vec3::UnitY()).toRotationMatrix();
  b.R[2] = b.R[1] * Eigen::AngleAxisd(q[5], hc::Vec3::UnitX()).toRotationMatrix();
  const hc::Vec3 o5 = b.p + b.R[0] * m.wrist.t5;
  const hc::Vec3 o6 = o5 + b.R[1] * m.wrist.t6;
  b.com[0] = b.p + b.R[0] * m.inertia.wrist[0].com;
  b.com[1] = o5 + b.R[1] * m.inertia.wrist[1].com;
  b.com[2] = o6 + b.R[2] * m.inertia.wrist[2].com;
  return true;
}

// Kinetic energy from body velocities obtained by central differences along q_dot.
double kineticEnergyFd(const hc::Vec6& q, const hc::Vec6& qd) {
  const auto& m = model();
  const double h = 1e-6;
  Bodies a, b, c;
  EXPECT_TRUE(bodies(q + h * qd, a));
  EXPECT_TRUE(bodies(q - h * qd, b));
  EXPECT_TRUE(bodies(q, c));
  const auto vel = [&](const hc::Vec3& xp, const hc::Vec3& xm) {
    return hc::Vec3((xp - xm) / (2 * h));
  };
  const auto& in = m.inertia;
  const double l = m.delta.upper_arm;
  double T = 0.0;
  for (int j = 0; j < 6; ++j)
    T += 0.5 * in.motor_inertia * qd[j] * qd[j];
  T += 0.5 * in.platform_mass * vel(a.p, b.p).squaredNorm();
  for (int i = 0; i < 3; ++i) {
    T += 0.5 * (in.upper_arm_mass * l * l / 3.0) * qd[i] * qd[i];
    const hc::Vec3 ve = vel(a.E[i], b.E[i]), vc = vel(a.C[i], b.C[i]);
    T += in.forearm_mass / 6.0 * (ve.squaredNorm() + ve.dot(vc) + vc.squaredNorm());
  }
  for (int k = 0; k < 3; ++k) {
    T += 0.5 * in.wrist[k].mass * vel(a.com[k], b.com[k]).squaredNorm();
    const hc::Mat3 W = (a.R[k] - b.R[k]) / (2 * h) * c.R[k].transpose();
    const hc::Vec3 w(W(2, 1), W(0, 2), W(1, 0));
    const hc::Mat3 Iw = c.R[k] * in.wrist[k].inertia * c.R[k].transpose();
    T += 0.5 * w.dot(Iw * w);
  }
  return T;
}

hc::Mat6 inertiaAt(const hc::Vec6& q) {
  hc::DynamicsWorkspace ws;
  EXPECT_EQ(hc::computeInertia(model(), q, ws), hc::KinStatus::Ok);
  return ws.terms.B;
}

bool wellConditioned(const hc::Vec6& q) {
  hc::DeltaState s;
  return hc::deltaState(model(), q.head<3>(), s) == hc::KinStatus::Ok && s.cond < 30.0;
}

}  // namespace

TEST(Dynamics, InertiaIsSymmetricPositiveDefinite) {
  std::mt19937_64 rng(21);
  int checked = 0;
  for (int n = 0; n < 500; ++n) {
    const hc::Vec6 q = randomQ(rng);
    hc::DynamicsWorkspace ws;
    if (hc::computeInertia(model(), q, ws) != hc::KinStatus::Ok) continue;
    const hc::Mat6& B = ws.terms.B;
    EXPECT_TRUE(matricesNear(B, hc::Mat6(B.transpose()), 0.0));
    Eigen::SelfAdjointEigenSolver<hc::Mat6> es(B);
    EXPECT_GT(es.eigenvalues().minCoeff(), 0.0);
    // Each diagonal entry holds at least the rotor inertia.
    EXPECT_GE(B.diagonal().minCoeff(), model().inertia.motor_inertia);
    ++checked;
  }
  EXPECT_GT(checked, 300);
}

TEST(Dynamics, InertiaReproducesKineticEnergyOfEveryBody) {
  std::mt19937_64 rng(22);
  int checked = 0;
  for (int n = 0; n < 100 && checked < 40; ++n) {
    const hc::Vec6 q = randomQ(rng, 0.9);
    if (!wellConditioned(q)) continue;
    const hc::Vec6 qd = hc::Vec6::Random() * 2.0;
    const double T = 0.5 * qd.dot(inertiaAt(q) * qd);
    EXPECT_NEAR(T, kineticEnergyFd(q, qd), 1e-7 * (1.0 + T));
    ++checked;
  }
  EXPECT_GE(checked, 40);
}

TEST(Dynamics, CoriolisMatchesChristoffelFormByFiniteDifferences) {
  // C q_dot = B_dot q_dot - 1/2 d(q_dot^T B q_dot)/dq.
  std::mt19937_64 rng(23);
  int checked = 0;
  for (int n = 0; n < 100 && checked < 30; ++n) {
    const hc::Vec6 q = randomQ(rng, 0.9);
    if (!wellConditioned(q)) continue;
    const hc::Vec6 qd = hc::Vec6::Random() * 3.0;
    hc::DynamicsWorkspace ws;
    ASSERT_EQ(hc::computeDynamics(model(), q, qd, ws), hc::KinStatus::Ok);
    const double h = 1e-6;
    const hc::Mat6 Bdot = (inertiaAt(q + h * qd) - inertiaAt(q - h * qd)) / (2 * h);
    hc::Vec6 grad;
    for (int j = 0; j < 6; ++j) {
      hc::Vec6 qp = q, qm = q;
      qp[j] += h;
      qm[j] -= h;
      grad[j] = (qd.dot(inertiaAt(qp) * qd) - qd.dot(inertiaAt(qm) * qd)) / (2 * h);
    }
    const hc::Vec6 expected = Bdot * qd - 0.5 * grad;
    EXPECT_TRUE(matricesNear(ws.terms.Cqd, expected, 1e-6 * (1.0 + expected.norm())));
    // Skew symmetry of B_dot - 2C: q_dot^T (B_dot - 2C) q_dot = 0.
    const double s = qd.dot(Bdot * qd) - 2.0 * qd.dot(ws.terms.Cqd);
    EXPECT_NEAR(s, 0.0, 1e-6 * (1.0 + std::abs(qd.dot(Bdot * qd))));
    ++checked;
  }
  EXPECT_GE(checked, 30);
}

TEST(Dynamics, CoriolisIsQuadraticInVelocity) {
  const hc::Vec6 q(0.2, 0.4, 0.1, 0.3, -0.2, 0.5);
  const hc::Vec6 qd(1, -2, 0.5, 3, -1, 2);
  hc::DynamicsWorkspace a, b, z;
  ASSERT_EQ(hc::computeDynamics(model(), q, qd, a), hc::KinStatus::Ok);
  ASSERT_EQ(hc::computeDynamics(model(), q, 2.5 * qd, b), hc::KinStatus::Ok);
  ASSERT_EQ(hc::computeDynamics(model(), q, hc::Vec6::Zero(), z), hc::KinStatus::Ok);
  EXPECT_TRUE(matricesNear(b.terms.Cqd, hc::Vec6(6.25 * a.terms.Cqd), 1e-12, 1e-10));
  EXPECT_TRUE(matricesNear(z.terms.Cqd, hc::Vec6::Zero(), 1e-15));
}

TEST(Dynamics, GravityIsGradientOfPotential) {
  std::mt19937_64 rng(24);
  int checked = 0;
  for (int n = 0; n < 100 && checked < 50; ++n) {
    const hc::Vec6 q = randomQ(rng, 0.95);
    if (!wellConditioned(q)) continue;
    hc::Vec6 G;
    ASSERT_EQ(hc::computeGravity(model(), q, G), hc::KinStatus::Ok);
    hc::Vec6 fd;
    const double h = 1e-6;
    for (int j = 0; j < 6; ++j) {
      hc::Vec6 qp = q, qm = q;
      qp[j] += h;
      qm[j] -= h;
      double vp = 0, vm = 0;
      ASSERT_EQ(hc::potentialEnergy(model(), qp, vp), hc::KinStatus::Ok);
      ASSERT_EQ(hc::potentialEnergy(model(), qm, vm), hc::KinStatus::Ok);
      fd[j] = (vp - vm) / (2 * h);
    }
    EXPECT_TRUE(matricesNear(G, fd, 1e-8));
    ++checked;
  }
  EXPECT_GE(checked, 50);
}

TEST(Dynamics, SpringsFollowHookesLaw) {
  hc::DeviceModel m = model();
  m.springs.enabled = true;
  m.springs.stiffness = {0.5, 0.6, 0.7};
  m.springs.rest_angle = {0.1, 0.2, 0.3};
  const hc::Vec6 q(0.3, 0.2, 0.0, 1.0, 1.0, 1.0);
  const hc::Vec6 tau = hc::springTorques(m, q);
  EXPECT_NEAR(tau[0], -0.5 * 0.2, 1e-15);
  EXPECT_NEAR(tau[1], 0.0, 1e-15);
  EXPECT_NEAR(tau[2], 0.7 * 0.3, 1e-15);
  EXPECT_TRUE(matricesNear(tau.tail<3>(), hc::Vec3::Zero(), 0.0));
  // tau_s = -d(spring energy)/dq.
  const double h = 1e-6;
  for (int j = 0; j < 3; ++j) {
    hc::Vec6 qp = q, qm = q;
    qp[j] += h;
    qm[j] -= h;
    EXPECT_NEAR(tau[j], -(hc::springEnergy(m, qp) - hc::springEnergy(m, qm)) / (2 * h), 1e-8);
  }
}

TEST(Dynamics, ForwardDynamicsSatisfiesEquationOfMotion) {
  const hc::Vec6 q(0.2, 0.4, 0.1, 0.3, -0.2, 0.5);
  const hc::Vec6 qd(1, -2, 0.5, 3, -1, 2);
  const hc::Vec6 tau(0.1, -0.2, 0.05, 0.01, 0.02, -0.03);
  hc::DynamicsWorkspace ws;
  hc::Vec6 qdd;
  ASSERT_EQ(hc::forwardDynamics(model(), q, qd, tau, ws, qdd), hc::KinStatus::Ok);
  const hc::Vec6 lhs = ws.terms.B * qdd + ws.terms.Cqd + ws.terms.G;
  EXPECT_TRUE(matricesNear(lhs, tau, 1e-12));
}

namespace {

struct State {
  hc::Vec6 q, qd;
};

State rk4(const State& s, double h, hc::DynamicsWorkspace& ws) {
  const auto f = [&](const State& x) {
    hc::Vec6 a;
    EXPECT_EQ(hc::forwardDynamics(model(), x.q, x.qd, hc::Vec6::Zero(), ws, a), hc::KinStatus::Ok);
    return State{x.qd, a};
  };
  const State k1 = f(s);
  const State k2 = f({s.q + 0.5 * h * k1.q, s.qd + 0.5 * h * k1.qd});
  const State k3 = f({s.q + 0.5 * h * k2.q, s.qd + 0.5 * h * k2.qd});
  const State k4 = f({s.q + h * k3.q, s.qd + h * k3.qd});
  return {s.q + h / 6 * (k1.q + 2 * k2.q + 2 * k3.q + k4.q),
          s.qd + h / 6 * (k1.qd + 2 * k2.qd + 2 * k3.qd + k4.qd)};
}

double energy(const State& s, hc::DynamicsWorkspace& ws) {
  double V = 0.0;
  EXPECT_EQ(hc::potentialEnergy(model(), s.q, V), hc::KinStatus::Ok);
  return hc::kineticEnergy(model(), s.q, s.qd, ws) + V;
}

double energyDrift(double h, double duration) {
  hc::DynamicsWorkspace ws;
  State s{hc::Vec6(0.3, 0.5, 0.2, 0.2, -0.3, 0.4), hc::Vec6(1.0, -0.5, 0.8, 2.0, -1.5, 1.0)};
  const double e0 = energy(s, ws);
  double worst = 0.0;
  const int steps = static_cast<int>(std::lround(duration / h));
  for (int k = 0; k < steps; ++k) {
    s = rk4(s, h, ws);
    worst = std::max(worst, std::abs(energy(s, ws) - e0));
  }
  return worst;
}

}  // namespace

TEST(Dynamics, EnergyIsConservedUnforcedWithGravityToIntegratorOrder) {
  const double coarse = energyDrift(4e-4, 0.1);
  const double fine = energyDrift(2e-4, 0.1);
  // The kinetic energy here is ~1e-3 J; the drift is orders of magnitude below it and falls
  // with the fourth power of the step (ratio 16 for RK4; allow 10).
  EXPECT_LT(coarse, 1e-7);
  EXPECT_GT(coarse / fine, 10.0) << "coarse " << coarse << " fine " << fine;
}

TEST(Dynamics, InvalidConfigurationIsReportedNotNaN) {
  hc::DynamicsWorkspace ws;
  hc::Vec6 q = hc::Vec6::Zero();
  q[0] = -3.0;
  hc::Vec6 qdd;
  EXPECT_EQ(hc::forwardDynamics(model(), q, hc::Vec6::Zero(), hc::Vec6::Zero(), ws, qdd),
            hc::KinStatus::NoIntersection);
  q.setZero();
  q[2] = std::nan("");
  EXPECT_EQ(hc::computeDynamics(model(), q, hc::Vec6::Zero(), ws), hc::KinStatus::NotFinite);
  hc::Vec6 G;
  EXPECT_EQ(hc::computeGravity(model(), q, G), hc::KinStatus::NotFinite);
}
