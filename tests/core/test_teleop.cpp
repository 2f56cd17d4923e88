// SPDX-License-Identifier: MIT
// The teleoperation core (core/teleop): the link model, the remote robot with its half of the
// passivity layer and the drift compensator, the master's port, and the bench. Every figure is
// checked against an independent computation: closed forms of the contact statics, the sums the
// observers must equal, binomial bounds on the link's draws, forward dynamics for the reflected
// mass.

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <vector>

#include "hapticon/core/model/device_model.hpp"
#include "hapticon/core/model/dynamics.hpp"
#include "hapticon/core/simulation/plant_simulator.hpp"
#include "hapticon/core/teleop/link_model.hpp"
#include "hapticon/core/teleop/master_port.hpp"
#include "hapticon/core/teleop/remote_robot.hpp"
#include "hapticon/core/teleop/teleop_bench.hpp"

namespace hapticon::core::teleop {
namespace {

constexpr double kT = 1e-3;

// ---------------------------------------------------------------- link model

TEST(TeleopLink, AnIdealLinkDeliversEveryPacketAtOnce) {
  LinkDirection link(LinkParams{}, 7);
  for (int i = 0; i < 100; ++i) {
    const LinkFate f = link.fate(i * kT);
    ASSERT_EQ(f.deliveries, 1);
    EXPECT_DOUBLE_EQ(f.arrival[0], i * kT);
  }
}

TEST(TeleopLink, JitterStaysWithinItsBoundsAndNeverReorders) {
  LinkParams p;
  p.delay = 0.025;
  p.jitter = 0.010;
  LinkDirection link(p, 3);
  double last = -1.0, sum = 0.0;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    const double t = i * kT;
    const LinkFate f = link.fate(t);
    ASSERT_EQ(f.deliveries, 1);
    const double d = f.arrival[0] - t;
    // In a queue, a packet waits at most for the one before, which left at most d + j after it
    // was sent: the delay stays in [d - j, d + j].
    ASSERT_GE(d, p.delay - p.jitter - 1e-12);
    ASSERT_LE(d, p.delay + p.jitter + 1e-12);
    ASSERT_GE(f.arrival[0], last);  // no reordering without `reorder`
    last = f.arrival[0];
    sum += d;
  }
  // The queue only lengthens delays: the mean is at least the nominal delay's.
  EXPECT_GE(sum / n, p.delay - 1e-3);
}

TEST(TeleopLink, LossDuplicationAndReorderingHappenAtTheirRates) {
  LinkParams p;
  p.delay = 0.01;
  p.loss = 0.1;
  p.duplicate = 0.05;
  p.reorder = 0.2;
  p.reorder_extra = 0.005;
  LinkDirection link(p, 11);
  const int n = 100000;
  int lost = 0, doubled = 0, overtaken = 0;
  double last = -1.0;
  for (int i = 0; i < n; ++i) {
    const LinkFate f = link.fate(i * 1e-4);
    if (f.deliveries == 0) ++lost;
    if (f.deliveries == 2) {
      ++doubled;
      EXPECT_GE(f.arrival[1], f.arrival[0]);
      EXPECT_LE(f.arrival[1] - f.arrival[0], p.duplicate_lag + 1e-12);
    }
    if (f.deliveries > 0) {
      if (f.arrival[0] < last) ++overtaken;
      last = std::max(last, f.arrival[0]);
    }
  }
  // Binomial: within 5 standard deviations.
  const auto within = [n](int count, double prob) {
    const double sd = std::sqrt(n * prob * (1.0 - prob));
    return std::abs(count - n * prob) < 5.0 * sd;
  };
  EXPECT_TRUE(within(lost, p.loss)) << lost;
  EXPECT_TRUE(within(doubled, p.duplicate * (1.0 - p.loss))) << doubled;
  EXPECT_GT(overtaken, 0);
  EXPECT_EQ(link.lost(), static_cast<std::uint64_t>(lost));
  EXPECT_EQ(link.duplicated(), static_cast<std::uint64_t>(doubled));
}

TEST(TeleopLink, ASeedGivesOneSequence) {
  LinkParams p;
  p.delay = 0.1;
  p.jitter = 0.02;
  p.loss = 0.3;
  LinkDirection a(p, 5), b(p, 5), c(p, 6);
  int differ = 0;
  for (int i = 0; i < 1000; ++i) {
    const LinkFate fa = a.fate(i * kT), fb = b.fate(i * kT), fc = c.fate(i * kT);
    ASSERT_EQ(fa.deliveries, fb.deliveries);
    if (fa.deliveries > 0) {
      ASSERT_EQ(fa.arrival[0], fb.arrival[0]);
    }
    if (fa.deliveries != fc.deliveries) ++differ;
  }
  EXPECT_GT(differ, 100);
}

TEST(TeleopLink, BadParametersAreRefusedByName) {
  LinkParams p;
  p.delay = 0.6;
  try {
    validate(p, "--forward");
    FAIL() << "accepted a 600 ms delay";
  } catch (const LinkParamsError& e) {
    EXPECT_NE(std::string(e.what()).find("--forward: delay: expected a number from 0 to 0.5"),
              std::string::npos)
        << e.what();
  }
  p.delay = 0.01;
  p.jitter = 0.02;
  EXPECT_THROW(validate(p, "x"), LinkParamsError);
  p.jitter = 0.0;
  p.loss = 1.0;
  EXPECT_THROW(validate(p, "x"), LinkParamsError);
  p.loss = std::nan("");
  EXPECT_THROW(validate(p, "x"), LinkParamsError);
}

TEST(TeleopLink, TheDelayLineReleasesPacketsInArrivalOrder) {
  LinkParams p;
  p.delay = 0.005;
  p.jitter = 0.004;
  DelayLine<int> line(p, 2);
  std::vector<int> got;
  for (int k = 0; k < 200; ++k) {
    line.push(k * kT, k);
    int v = 0;
    while (line.pop(k * kT, v))
      got.push_back(v);
  }
  int v = 0;
  while (line.pop(1.0, v))
    got.push_back(v);
  ASSERT_EQ(got.size(), 200u);
  for (std::size_t i = 0; i < got.size(); ++i)
    EXPECT_EQ(got[i], static_cast<int>(i));  // a queue: jitter never reorders
}

// ---------------------------------------------------------------- remote robot

// Runs the robot for `steps` periods with the master holding still at `x` (sample every
// period), the force rendered at the handle `f`.
void holdMaster(RemoteRobot& r, std::uint64_t& seq, const Vec3& x, const Vec3& f, int steps) {
  for (int i = 0; i < steps; ++i) {
    r.receive(MasterSample{++seq, seq * kT, x, f, 0});
    r.step();
  }
}

RobotParams plainRobot() {
  RobotParams p;
  p.passivity = false;
  p.drift_compensation = false;
  return p;
}

TEST(TeleopRobot, InContactTheForceIsTheSeriesSpringsClosedForm) {
  RemoteEnvironment env;
  env.soft = false;
  const RobotParams p = plainRobot();
  RemoteRobot robot(p, env);
  std::uint64_t seq = 0;
  holdMaster(robot, seq, Vec3::Zero(), Vec3::Zero(), 10);  // registers at the origin
  const Vec3 x_ref(-0.015, 0.0, 0.0);                      // 5 mm into the wall plane
  holdMaster(robot, seq, x_ref, Vec3::Zero(), 4000);
  // PD spring Kp from the reference to the robot, the wall Kw from the robot to its plane: in
  // series, f = Kp Kw / (Kp + Kw) (x_w - x_ref), the robot at (Kp x_ref + Kw x_w)/(Kp + Kw).
  const double kp = p.stiffness, kw = env.wall_stiffness;
  const double f = kp * kw / (kp + kw) * (env.wall_point(0) - x_ref(0));
  const double x = (kp * x_ref(0) + kw * env.wall_point(0)) / (kp + kw);
  EXPECT_NEAR(robot.status().contact_force(0), f, 1e-6 * f);
  EXPECT_NEAR(robot.status().position(0), x, 1e-9);
  EXPECT_TRUE(robot.status().wall_contact);
  // Position-force sends the contact force back; position-position the coupling's reaction,
  // which equals it at rest.
  const RobotCommand c = robot.step();
  EXPECT_NEAR(c.force(0), f, 1e-6 * f);
  RobotParams pp = p;
  pp.architecture = Architecture::PositionPosition;
  RemoteRobot robot2(pp, env);
  seq = 0;
  holdMaster(robot2, seq, Vec3::Zero(), Vec3::Zero(), 10);
  holdMaster(robot2, seq, x_ref, Vec3::Zero(), 4000);
  EXPECT_NEAR(robot2.step().force(0), f, 1e-4 * f);
}

TEST(TeleopRobot, TheSoftObjectPushesRadially) {
  RemoteEnvironment env;
  env.wall = false;
  RemoteRobot robot(plainRobot(), env);
  std::uint64_t seq = 0;
  holdMaster(robot, seq, Vec3::Zero(), Vec3::Zero(), 10);
  const Vec3 dir = Vec3(1.0, -1.0, 0.5).normalized();
  const Vec3 target = env.soft_centre + (env.soft_radius - 0.004) * dir;
  holdMaster(robot, seq, target, Vec3::Zero(), 6000);
  const double kp = robot.params().stiffness, ks = env.soft_stiffness;
  const double f = kp * ks / (kp + ks) * 0.004;
  EXPECT_NEAR(robot.status().contact_force.norm(), f, 1e-5);
  EXPECT_NEAR(robot.status().contact_force.normalized().dot(dir), 1.0, 1e-9);
}

TEST(TeleopRobot, ItFollowsTheScaledHandleAndHoldsWhenTheLinkIsLost) {
  RemoteEnvironment env;
  env.wall = false;
  env.soft = false;
  RobotParams p = plainRobot();
  p.motion_scale = 2.0;
  const Vec3 start(0.1, 0.0, 0.0);
  RemoteRobot robot(p, env, start);
  std::uint64_t seq = 0;
  const Vec3 m0(0.01, 0.02, 0.03);
  holdMaster(robot, seq, m0, Vec3::Zero(), 10);
  holdMaster(robot, seq, m0 + Vec3(0.0, 0.01, 0.0), Vec3::Zero(), 3000);
  EXPECT_LT((robot.status().position - (start + Vec3(0.0, 0.02, 0.0))).norm(), 1e-6);
  EXPECT_FALSE(robot.status().holding);
  // The link goes quiet: after hold_timeout the reference stops where it is.
  const Vec3 held = robot.status().reference;
  for (int i = 0; i < 500; ++i)
    robot.step();
  EXPECT_TRUE(robot.status().holding);
  EXPECT_EQ(robot.status().reference, held);
  // The master comes back 5 cm away: it is registered again where the robot stands.
  const Vec3 m1 = m0 + Vec3(0.05, 0.0, 0.0);
  holdMaster(robot, seq, m1, Vec3::Zero(), 200);
  EXPECT_EQ(robot.status().registrations, 2u);
  EXPECT_LT((robot.status().position - held).norm(), 1e-6);  // no jump
  holdMaster(robot, seq, m1 + Vec3(0.0, 0.0, 0.005), Vec3::Zero(), 3000);
  EXPECT_LT((robot.status().position - (held + Vec3(0.0, 0.0, 0.01))).norm(), 1e-6);
}

TEST(TeleopRobot, OlderOrRepeatedSamplesAreDropped) {
  RemoteRobot robot(plainRobot(), RemoteEnvironment{});
  robot.receive(MasterSample{5, 0.005, Vec3::Zero(), Vec3::Zero(), 0});
  robot.receive(MasterSample{5, 0.005, Vec3(0.01, 0, 0), Vec3::Zero(), 0});
  robot.receive(MasterSample{3, 0.003, Vec3(0.01, 0, 0), Vec3::Zero(), 0});
  EXPECT_EQ(robot.status().out_of_order, 2u);
  EXPECT_EQ(robot.status().samples, 1u);
}

TEST(TeleopRobot, TheMastersEnergyIsTheHeldForceTimesTheHandlesDisplacement) {
  RemoteRobot robot(RobotParams{}, RemoteEnvironment{});
  // The hand pushes down (-x) against +x forces, then the force pushes the hand back up.
  const std::vector<double> xs = {0.0, -0.001, -0.003, -0.004, -0.002, -0.0015};
  const std::vector<double> fs = {0.5, 1.0, 2.0, 2.5, 1.5, 1.0};
  double in = 0.0, out = 0.0;
  for (std::size_t k = 0; k < xs.size(); ++k) {
    // Sample 2 is lost: the force of sample 1 is held over both periods.
    if (k == 2) continue;
    robot.receive(MasterSample{k + 1, k * kT, Vec3(xs[k], 0, 0), Vec3(fs[k], 0, 0), 0});
  }
  const auto work = [&](std::size_t a, std::size_t b) { return fs[a] * (xs[b] - xs[a]); };
  for (const double w : {work(0, 1), work(1, 3), work(3, 4), work(4, 5)})
    (w < 0.0 ? in : out) += std::abs(w);
  EXPECT_DOUBLE_EQ(robot.status().passivity.master_in, in);
  EXPECT_DOUBLE_EQ(robot.status().passivity.master_out, out);
}

TEST(TeleopRobot, ItsPassivityHalfNeverTakesMoreThanTheOperatorPutIn) {
  RemoteEnvironment env;
  env.soft = false;
  RobotParams p;  // passivity and drift compensation on
  RemoteRobot robot(p, env);
  std::uint64_t seq = 0;
  holdMaster(robot, seq, Vec3::Zero(), Vec3::Zero(), 10);
  // The master moves 8 mm down into the wall's plane while rendering a force of 1 N against
  // the motion: the operator puts in 1 N x 8 mm = 8 mJ, all the robot side may take.
  double x = 0.0;
  for (int i = 0; i < 800; ++i) {
    x -= 0.015 / 800.0;
    robot.receive(MasterSample{++seq, seq * kT, Vec3(x, 0, 0), Vec3(1.0, 0, 0), 0});
    robot.step();
    const RobotPassivityState& e = robot.status().passivity;
    ASSERT_LE(e.robot_out, e.master_in + 1e-12) << i;
  }
  holdMaster(robot, seq, Vec3(x, 0, 0), Vec3(1.0, 0, 0), 2000);
  const RobotPassivityState& e = robot.status().passivity;
  // 1 N over 15 mm, less the first step (its sample before held no force).
  EXPECT_NEAR(e.master_in, 0.015 - 0.015 / 800.0, 1e-12);
  EXPECT_LE(e.robot_out, e.master_in + 1e-12);
  EXPECT_GT(e.active_steps, 0u);  // it had to shorten steps
  // Without the force at the handle, nothing enters, and the reference stays out of the wall.
  RemoteRobot starved(p, env);
  seq = 0;
  holdMaster(starved, seq, Vec3::Zero(), Vec3::Zero(), 10);
  holdMaster(starved, seq, Vec3(-0.02, 0, 0), Vec3::Zero(), 3000);
  EXPECT_EQ(starved.status().passivity.master_in, 0.0);
  EXPECT_LT(starved.status().contact_force.norm(), 0.5);
  EXPECT_GT(starved.status().drift(), 0.005);
}

TEST(TeleopRobot, TheDriftCompensatorClosesTheDriftInFreeMotion) {
  RemoteEnvironment env;
  env.soft = false;
  RemoteRobot robot(RobotParams{}, env);
  std::uint64_t seq = 0;
  holdMaster(robot, seq, Vec3::Zero(), Vec3::Zero(), 10);
  holdMaster(robot, seq, Vec3(-0.02, 0, 0), Vec3::Zero(), 1000);  // drift builds in contact
  ASSERT_GT(robot.status().drift(), 0.005);
  holdMaster(robot, seq, Vec3(0.0, 0.01, 0), Vec3::Zero(), 3000);  // back in free space
  EXPECT_LT(robot.status().drift(), 1e-6);
  EXPECT_LT((robot.status().position - Vec3(0.0, 0.01, 0)).norm(), 1e-5);
}

// ---------------------------------------------------------------- master port

TEST(TeleopMasterPort, TheObserverSumsTheWorkOnTheHand) {
  MasterPort port;
  const std::vector<Vec3> f = {Vec3(1, 0, 0), Vec3(2, 1, 0), Vec3(-1, 0, 3)};
  const std::vector<Vec3> dx = {Vec3(-1e-3, 0, 0), Vec3(1e-3, -2e-3, 0), Vec3(0, 0, 1e-3)};
  double in = 0.0, out = 0.0;
  for (std::size_t k = 0; k < f.size(); ++k) {
    port.observe(f[k], dx[k], kT);
    const double w = f[k].dot(dx[k]);
    (w > 0.0 ? out : in) += std::abs(w);
  }
  EXPECT_DOUBLE_EQ(port.energyIn(), in);
  EXPECT_DOUBLE_EQ(port.energyOut(), out);
  EXPECT_DOUBLE_EQ(port.energy(), in - out);
  // W: +1 mJ, +1 mJ (the second period's work is 2 - 2 = 0), then 3 mJ out: -2 mJ.
  EXPECT_DOUBLE_EQ(port.minEnergy(), 1e-3 - 3e-3);
}

TEST(TeleopMasterPort, TheControllerGivesTheHandAtMostTheEnergyAvailable) {
  MasterPort port;
  port.params().reserve = 0.0;
  port.observe(Vec3(2, 0, 0), Vec3(-1e-3, 0, 0), kT);  // 2 mJ in
  const Vec3 v(0.5, 0.2, 0.0);                         // the handle moves with the force
  const Vec3 f(8.0, 0.0, 0.0);                         // would give 4 mJ over a period
  const Vec3 g = port.limit(f, v, kT);
  EXPECT_NEAR(g.dot(v) * kT, 2e-3, 1e-15);  // exactly the 2 mJ available
  EXPECT_GT(port.lastDamping(), 0.0);
  // A force that works against the motion is left alone.
  EXPECT_EQ(port.limit(-f, v, kT), -f);
  // The reserve is kept: with E_r = 1.5 mJ, 0.5 mJ of the 2 mJ may go.
  MasterPort kept;
  kept.params().reserve = 1.5e-3;
  kept.observe(Vec3(2, 0, 0), Vec3(-1e-3, 0, 0), kT);
  EXPECT_NEAR(kept.limit(f, v, kT).dot(v) * kT, 0.5e-3, 1e-15);
  // With nothing available the force's component along v goes, and it never pulls.
  MasterPort empty;
  const Vec3 h = empty.limit(f, v, kT);
  EXPECT_NEAR(h.dot(v), 0.0, 1e-12);
  EXPECT_NEAR((f - h).cross(v).norm(), 0.0, 1e-12);  // removed along v only
  // Disabled: the observer runs, the force passes.
  MasterPort off;
  off.params().enabled = false;
  EXPECT_EQ(off.limit(f, v, kT), f);
}

TEST(TeleopMasterPort, TwoPortModeBudgetsTheRemoteInput) {
  MasterPort port;
  port.observe(Vec3(1, 0, 0), Vec3(-1e-3, 0, 0), kT);  // E_in = 1 mJ
  port.observe(Vec3(1, 0, 0), Vec3(4e-4, 0, 0), kT);   // E_out = 0.4 mJ
  EXPECT_DOUBLE_EQ(port.energy(), 0.6e-3);
  port.remoteInput(0.3e-3);
  EXPECT_TRUE(port.twoPort());
  EXPECT_DOUBLE_EQ(port.energy(), 0.3e-3 - 0.4e-3);
  port.remoteInput(0.1e-3);  // older: ignored
  EXPECT_DOUBLE_EQ(port.remoteIn(), 0.3e-3);
  EXPECT_DOUBLE_EQ(port.minEnergy(), -0.1e-3);
}

// ---------------------------------------------------------------- the bench

TEST(TeleopBench, TheReflectedMassMatchesForwardDynamics) {
  const DeviceModel m = referenceDevice();
  const Vec7 q = makeScenario("static", 1)->initialState(m).q;
  const Mat3 lambda = reflectedMass(m, q);
  // A force f at rest accelerates the handle point by J_v B^-1 J_v^T f: Lambda times that
  // acceleration must give f back. The acceleration comes from forward dynamics (a Cholesky
  // solve), the difference of two calls removing gravity.
  const Vec6 q6 = q.head<6>(), zero = Vec6::Zero();
  const Vec3 f(0.7, -0.4, 1.1);
  DynamicsWorkspace ws;
  Vec6 qdd0, qdd1, tau_ext;
  Vec6 w = Vec6::Zero();
  ASSERT_EQ(forwardDynamics(m, q6, zero, zero, w, ws, qdd0, tau_ext), KinStatus::Ok);
  w.head<3>() = f;
  ASSERT_EQ(forwardDynamics(m, q6, zero, zero, w, ws, qdd1, tau_ext), KinStatus::Ok);
  Mat6 J;
  handleJacobian(m, ws, J);
  const Vec3 a = J.topRows<3>() * (qdd1 - qdd0);
  EXPECT_LT((lambda * a - f).norm(), 1e-9 * f.norm());
  EXPECT_LT((lambda - lambda.transpose()).norm(), 1e-9 * lambda.norm());
}

BenchOptions shortBench(double rtt, bool layer) {
  BenchOptions o;
  o.script.cycles = 1;
  o.layer = layer;
  for (LinkParams* l : {&o.forward, &o.backward}) {
    l->delay = rtt / 2;
    l->jitter = std::min(0.01, rtt / 2);
    l->loss = 0.1;
  }
  return o;
}

TEST(TeleopBench, ASeedGivesOneRun) {
  const BenchResult a = runTeleopBench(shortBench(0.05, true));
  const BenchResult b = runTeleopBench(shortBench(0.05, true));
  EXPECT_EQ(a.wall_oscillation_pp, b.wall_oscillation_pp);
  EXPECT_EQ(a.observer_min, b.observer_min);
  EXPECT_EQ(a.forward_lost, b.forward_lost);
  BenchOptions o = shortBench(0.05, true);
  o.seed = 2;
  EXPECT_NE(runTeleopBench(o).forward_lost, a.forward_lost);
}

TEST(TeleopBench, WithoutDelayTheHandFeelsTheRemoteForce) {
  const BenchResult r = runTeleopBench(shortBench(0.0, true));
  EXPECT_EQ(r.wall_holds, 1);
  EXPECT_LT(r.force_error, 0.2);
  EXPECT_GT(r.remote_force, 1.0);
  EXPECT_LT(r.drift_end, 1e-4);
  EXPECT_EQ(r.forward_sent, r.cycles);
}

TEST(TeleopBench, TheLayerTurnsAnUnstableContactStable) {
  const BenchResult off = runTeleopBench(shortBench(0.05, false));
  const BenchResult on = runTeleopBench(shortBench(0.05, true));
  EXPECT_GT(off.wall_oscillation_pp, 10 * 0.5e-3);  // a limit cycle of centimetres
  EXPECT_LT(off.observer_min, -0.1);                // the port gave the hand > 100 mJ
  EXPECT_FALSE(off.stable);
  EXPECT_LT(on.wall_oscillation_pp, 0.5e-3);
  EXPECT_GT(on.observer_min, -2e-3);
  EXPECT_LT(on.drift_end, 5e-3);
}

}  // namespace
}  // namespace hapticon::core::teleop
