// SPDX-License-Identifier: MIT
// The haptic test scene's force law against closed forms (wall, sphere, spring, the clamp), the
// energy of closed paths (zero without damping, the damper's closed-form loss with it), the
// passivity limits, validation and the scene file.

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>

#include "alloc_guard.hpp"
#include "hapticon/core/haptics/haptic_scene.hpp"
#include "hapticon/core/simulation/plant_simulator.hpp"

namespace hc = hapticon::core;

namespace {

constexpr double kPi = 3.14159265358979323846;

hc::Vec3 force(const hc::HapticScene& s, const hc::Vec3& p, const hc::Vec3& v = hc::Vec3::Zero(),
               hc::SceneContact* c = nullptr) {
  const hc::Vec6 w = hc::wrench(s, p, v, c);
  EXPECT_EQ(w.tail<3>(), hc::Vec3::Zero());  // forces only
  return w.head<3>();
}

std::string errorOf(const hc::HapticScene& s, double rate = 1000.0) {
  try {
    hc::validate(s, hc::sceneLimits(rate));
  } catch (const hc::SceneError& e) {
    return e.what();
  }
  return "";
}

hc::HapticScene wallOnly(double k, double b) {
  hc::HapticScene s;
  s.wall.enabled = true;
  s.wall.point = hc::Vec3(0.01, -0.02, 0.03);
  s.wall.normal = hc::Vec3(0.0, 2.0, 0.0);  // not unit: the law normalises it
  s.wall.stiffness = k;
  s.wall.damping = b;
  return s;
}

}  // namespace

TEST(HapticScene, WallPushesAlongItsNormalByStiffnessTimesPenetrationAndNothingOutside) {
  const hc::HapticScene s = wallOnly(1500.0, 0.0);
  const hc::Vec3 n(0.0, 1.0, 0.0);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-0.05, 0.05);
  for (int i = 0; i < 200; ++i) {
    const double d = 0.004 * (i + 1) / 200.0;  // up to 4 mm in
    const hc::Vec3 tangent(u(rng), 0.0, u(rng));
    const hc::Vec3 p = s.wall.point - d * n + tangent;
    hc::SceneContact c;
    const hc::Vec3 f = force(s, p, hc::Vec3::Zero(), &c);
    EXPECT_NEAR((f - 1500.0 * d * n).norm(), 0.0, 1e-12) << i;
    EXPECT_TRUE(c.wall);
    EXPECT_NEAR(c.wall_penetration, d, 1e-15);
    const hc::Vec3 outside = s.wall.point + d * n + tangent;
    EXPECT_EQ(force(s, outside), hc::Vec3::Zero()) << i;
  }
}

TEST(HapticScene, WallDampingAddsAlongTheNormalAndNeverPulls) {
  const hc::HapticScene s = wallOnly(1000.0, 4.0);
  const hc::Vec3 n(0.0, 1.0, 0.0);
  const hc::Vec3 p = s.wall.point - 0.002 * n;  // 2 mm in: k d = 2 N
  // Moving in at 0.1 m/s: 2 + 4*0.1 = 2.4 N; the tangential velocity does not count.
  EXPECT_NEAR((force(s, p, hc::Vec3(0.3, -0.1, 0.2)) - 2.4 * n).norm(), 0.0, 1e-12);
  // Moving out at 0.2 m/s: 2 - 0.8 = 1.2 N; at 1 m/s the law would pull (-2 N): zero instead.
  EXPECT_NEAR((force(s, p, hc::Vec3(0.0, 0.2, 0.0)) - 1.2 * n).norm(), 0.0, 1e-12);
  EXPECT_EQ(force(s, p, hc::Vec3(0.0, 1.0, 0.0)), hc::Vec3::Zero());
}

TEST(HapticScene, SolidSphereForceIsRadialWithMagnitudeStiffnessTimesDepth) {
  hc::HapticScene s;
  s.sphere.enabled = true;
  s.sphere.centre = hc::Vec3(0.02, 0.01, -0.03);
  s.sphere.radius = 0.025;
  s.sphere.stiffness = 300.0;  // at most 7.5 N: below the clamp
  s.sphere.damping = 0.0;
  s.max_force = 10.0;
  std::mt19937 rng(11);
  std::normal_distribution<double> g(0.0, 1.0);
  for (int i = 0; i < 200; ++i) {
    const hc::Vec3 dir = hc::Vec3(g(rng), g(rng), g(rng)).normalized();
    const double dist = 0.025 * (0.05 + 0.9 * i / 200.0);
    const hc::Vec3 p = s.sphere.centre + dist * dir;
    const hc::Vec3 f = force(s, p);
    EXPECT_NEAR((f - 300.0 * (0.025 - dist) * dir).norm(), 0.0, 1e-12) << i;
    EXPECT_NEAR(f.normalized().dot(dir), 1.0, 1e-12);                       // radial, outwards
    EXPECT_EQ(force(s, s.sphere.centre + 0.0251 * dir), hc::Vec3::Zero());  // outside
  }
  // Radial damping: moving inwards at 0.1 m/s adds b * 0.1 along the outward normal.
  s.sphere.damping = 3.0;
  const hc::Vec3 dir(1.0, 0.0, 0.0);
  const hc::Vec3 p = s.sphere.centre + 0.02 * dir;
  EXPECT_NEAR((force(s, p, -0.1 * dir) - (300.0 * 0.005 + 0.3) * dir).norm(), 0.0, 1e-12);
}

TEST(HapticScene, SpringIsMinusStiffnessTimesStretchMinusDampingTimesVelocity) {
  hc::HapticScene s;
  s.spring.enabled = true;
  s.spring.anchor = hc::Vec3(-0.01, 0.02, 0.005);
  s.spring.stiffness = 120.0;
  s.spring.damping = 1.5;
  s.max_force = 10.0;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-0.03, 0.03);
  for (int i = 0; i < 100; ++i) {
    const hc::Vec3 p(u(rng), u(rng), u(rng));
    const hc::Vec3 v(10 * u(rng), 10 * u(rng), 10 * u(rng));
    const hc::Vec3 expected = -120.0 * (p - s.spring.anchor) - 1.5 * v;
    ASSERT_LT(expected.norm(), 10.0);
    EXPECT_NEAR((force(s, p, v) - expected).norm(), 0.0, 1e-12) << i;
  }
}

TEST(HapticScene, TotalForceIsClampedToMaxForceKeepingItsDirection) {
  hc::HapticScene s = wallOnly(5000.0, 0.0);
  s.max_force = 4.0;
  const hc::Vec3 n(0.0, 1.0, 0.0);
  hc::SceneContact c;
  const hc::Vec3 f = force(s, s.wall.point - 0.002 * n, hc::Vec3::Zero(), &c);  // 10 N unclamped
  EXPECT_NEAR((f - 4.0 * n).norm(), 0.0, 1e-12);
  EXPECT_TRUE(c.clamped);
}

TEST(HapticScene, ClosedPathThroughEveryElementDoesNoWorkWithoutDampingAndDampingDissipates) {
  // An ellipse through the wall and the sphere and around the spring's anchor, traversed once
  // in P seconds; the work of the scene's force W = integral of f . dp (trapezoids, 20000 steps).
  hc::HapticScene s;
  s.max_force = 10.0;
  s.wall.enabled = true;
  s.wall.point = hc::Vec3(-0.004, 0.0, 0.0);
  s.wall.normal = hc::Vec3(1.0, 0.0, 0.0);
  s.wall.stiffness = 1500.0;
  s.wall.damping = 0.0;
  s.sphere.enabled = true;
  s.sphere.centre = hc::Vec3(0.0, 0.012, 0.0);
  s.sphere.radius = 0.006;
  s.sphere.stiffness = 800.0;
  s.sphere.damping = 0.0;
  s.spring.enabled = true;
  s.spring.anchor = hc::Vec3(0.001, 0.001, 0.0);
  s.spring.stiffness = 100.0;
  s.spring.damping = 0.0;
  const double A = 0.006, B = 0.010, P = 0.5;
  const auto path = [&](double t, hc::Vec3& p, hc::Vec3& v) {
    const double w = 2.0 * kPi / P;
    p = hc::Vec3(A * std::cos(w * t), B * std::sin(w * t), 0.0);
    v = hc::Vec3(-A * w * std::sin(w * t), B * w * std::cos(w * t), 0.0);
  };
  const auto work = [&](const hc::HapticScene& scene) {
    constexpr int kSteps = 20000;
    double W = 0.0;
    hc::Vec3 p0, v0;
    path(0.0, p0, v0);
    hc::Vec3 f0 = force(scene, p0, v0);
    for (int i = 1; i <= kSteps; ++i) {
      hc::Vec3 p1, v1;
      path(P * i / kSteps, p1, v1);
      const hc::Vec3 f1 = force(scene, p1, v1);
      W += 0.5 * (f0 + f1).dot(p1 - p0);
      p0 = p1;
      f0 = f1;
    }
    return W;
  };
  // The path does go into both contacts.
  hc::SceneContact c;
  force(s, hc::Vec3(-A, 0.0, 0.0), hc::Vec3::Zero(), &c);
  EXPECT_NEAR(c.wall_penetration, 0.002, 1e-15);
  force(s, hc::Vec3(0.0, B, 0.0), hc::Vec3::Zero(), &c);
  EXPECT_NEAR(c.sphere_penetration, 0.004, 1e-15);

  // Without damping the scene's field is conservative: W ~ 0 (the energy stored in the deepest
  // point is k d^2/2 = 3 mJ in the wall: the residual is 4 orders below).
  EXPECT_NEAR(work(s), 0.0, 1e-7);

  // With damping it dissipates. The spring's damper alone loses exactly
  // b * integral |v|^2 dt = b * 2 pi^2 (A^2 + B^2) / P; the contacts' dampers lose more.
  hc::HapticScene spring_only = s;
  spring_only.wall.enabled = false;
  spring_only.sphere.enabled = false;
  spring_only.spring.damping = 2.0;
  const double loss = 2.0 * 2.0 * kPi * kPi * (A * A + B * B) / P;
  EXPECT_NEAR(work(spring_only), -loss, 1e-4 * loss);
  hc::HapticScene damped = s;
  damped.wall.damping = 3.0;
  damped.sphere.damping = 2.0;
  EXPECT_LT(work(damped), -1e-5);
  damped.spring.damping = 2.0;
  EXPECT_LT(work(damped), -loss);
}

TEST(HapticScene, WrenchAllocatesNothing) {
  hc::HapticScene s = wallOnly(1000.0, 2.0);
  s.sphere.enabled = true;
  s.spring.enabled = true;
  hapticon::test::AllocationGuard guard;
  double sum = 0.0;
  for (int i = 0; i < 1000; ++i)
    sum += hc::wrench(s, hc::Vec3(1e-5 * i, -0.02, 0.03), hc::Vec3(0.0, -0.1, 0.0)).norm();
  EXPECT_EQ(guard.count(), 0);
  EXPECT_GT(sum, 0.0);
}

TEST(HapticScene, LimitsFollowThePassivityBudgetAtTheLoopRate) {
  // sum of K (T/2 + T) + B <= 10 N*s/m: one element with B = 0 gets K = 10 / (1.5 T).
  const hc::SceneLimits l1 = hc::sceneLimits(1000.0);
  const hc::SceneLimits l4 = hc::sceneLimits(4000.0);
  EXPECT_NEAR(l1.max_stiffness, 10.0 / 1.5e-3, 1e-9);
  EXPECT_NEAR(l4.max_stiffness, 10.0 / (1.5 / 4000.0), 1e-9);
  EXPECT_DOUBLE_EQ(l1.max_damping, 10.0);
  // The defaults, all on, fit at 1 kHz: 1500*1.5e-3 + 3 + 800*1.5e-3 + 2 + 100*1.5e-3 + 1.
  hc::HapticScene s;
  s.wall.enabled = s.sphere.enabled = s.spring.enabled = true;
  EXPECT_NEAR(l1.used(s), 2.25 + 3.0 + 1.2 + 2.0 + 0.15 + 1.0, 1e-12);
  EXPECT_EQ(errorOf(s), "");
  // A wall of 5000 N/m alone fits at 1 kHz (7.5 + 3), not with the sphere on too.
  s.wall.stiffness = 4000.0;  // 6 + 3 + 3.2 + 1.15: 13.35
  EXPECT_EQ(errorOf(s),
            "scene: passivity: the enabled elements need sum(K*1.5*T + B) = 13.35 N*s/m at 1000 "
            "Hz, above the budget of 10 N*s/m (lower a stiffness or a damping, or switch an "
            "element off; docs/haptics.md)");
  EXPECT_EQ(errorOf(s, 4000.0), "");  // at 4 kHz: 1.5 + 3 + 0.3 + 2 + 0.0375 + 1
}

TEST(HapticScene, ValidationNamesTheParameterAndTheExpectedRange) {
  hc::HapticScene s;
  s.wall.stiffness = 8000.0;
  EXPECT_EQ(errorOf(s),
            "scene: wall.stiffness: expected a number from 0 to 6666.67 [N/m], got 8000");
  s = hc::HapticScene{};
  s.sphere.damping = -1.0;
  EXPECT_EQ(errorOf(s), "scene: sphere.damping: expected a number from 0 to 10 [N*s/m], got -1");
  s = hc::HapticScene{};
  s.wall.normal = hc::Vec3::Zero();
  EXPECT_EQ(errorOf(s), "scene: wall.normal: expected a non-zero finite direction, got [0, 0, 0]");
  s = hc::HapticScene{};
  s.sphere.radius = 0.5;
  EXPECT_EQ(errorOf(s), "scene: sphere.radius: expected a number from 0.001 to 0.2 [m], got 0.5");
  s = hc::HapticScene{};
  s.spring.anchor = hc::Vec3(0.0, 0.9, 0.0);
  EXPECT_EQ(errorOf(s),
            "scene: spring.anchor: expected 3 finite coordinates within +-0.5 [m], got [0, 0.9, "
            "0]");
  s = hc::HapticScene{};
  s.max_force = 0.0;
  EXPECT_EQ(errorOf(s), "scene: max_force: expected a positive force [N], got 0");
  s.max_force = std::nan("");
  EXPECT_EQ(errorOf(s), "scene: max_force: expected a number from 0 to 10 [N], got nan");
}

TEST(HapticScene, FileRoundTripsAndNamesTheJsonPointerOfABadValue) {
  const hc::SceneLimits l = hc::sceneLimits(1000.0);
  hc::HapticScene s;
  s.relative = false;
  s.wall.enabled = true;
  s.wall.point = hc::Vec3(0.01, 0.02, -0.03);
  s.wall.stiffness = 2000.0;
  s.sphere.radius = 0.04;
  const hc::HapticScene back = hc::parseHapticScene(hc::hapticSceneToJson(s), "x.json", l);
  EXPECT_EQ(back.wall.point, s.wall.point);
  EXPECT_EQ(back.wall.stiffness, 2000.0);
  EXPECT_TRUE(back.wall.enabled);
  EXPECT_FALSE(back.sphere.enabled);
  EXPECT_EQ(back.sphere.radius, 0.04);
  EXPECT_FALSE(back.relative);

  const auto err = [&](const std::string& text) {
    try {
      hc::parseHapticScene(text, "scene.json", l);
    } catch (const hc::SceneError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  const std::string head = R"({"format": "hapticon-haptic-scene", "version": 1, )";
  EXPECT_EQ(err(head + R"("wall": {"stiffness": 9000}})"),
            "scene: scene.json: /wall/stiffness: expected a number from 0 to 6666.67 [N/m], got "
            "9000");
  EXPECT_EQ(err(head + R"("wall": {"stifness": 900}})"),
            "scene: scene.json: /wall/stifness: unknown key (expected one of: damping, enabled, "
            "normal, point, stiffness)");
  EXPECT_EQ(err(head + R"("sphere": {"centre": [0, 0]}})"),
            "scene: scene.json: /sphere/centre: expected an array of 3 numbers [m], got [0,0]");
  EXPECT_EQ(err(R"({"format": "x", "version": 1})"),
            "scene: scene.json: /format: expected \"hapticon-haptic-scene\"");
  EXPECT_EQ(err(head + R"("relative": 1})"),
            "scene: scene.json: /relative: expected true or false, got 1");
  // An element present in the file is on unless it says otherwise.
  EXPECT_TRUE(hc::parseHapticScene(head + R"("spring": {}})", "s.json", l).spring.enabled);
}

TEST(HapticScene, ParametersSetByDottedKey) {
  hc::HapticScene s;
  hc::setSceneParameter(s, "wall.enabled", "true");
  hc::setSceneParameter(s, "wall.stiffness", "1200");
  hc::setSceneParameter(s, "sphere.centre", "0,0.01,0.05");
  EXPECT_TRUE(s.wall.enabled);
  EXPECT_EQ(s.wall.stiffness, 1200.0);
  EXPECT_EQ(s.sphere.centre, hc::Vec3(0.0, 0.01, 0.05));
  const auto err = [&](const std::string& k, const std::string& v) {
    try {
      hc::setSceneParameter(s, k, v);
    } catch (const hc::SceneError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(err("wall.stiffness", "hard"), "scene: wall.stiffness: expected a number, got 'hard'");
  EXPECT_EQ(err("sphere.centre", "1,2"),
            "scene: sphere.centre: expected 3 comma-separated numbers [m], got '1,2'");
  EXPECT_EQ(err("cube.size", "1").rfind("scene: cube.size: unknown parameter (expected ", 0), 0u);
}

TEST(HapticScene, PushScenarioPressesDownWithThreeNewtonsAndLetsGo) {
  // The wall test's hand (scenario_push.cpp): -x, raised-cosine rise 0.3-0.5 s, fall 1.5-1.7 s.
  const auto push = hc::makeScenario("push", 1);
  const hc::DeviceModel m;
  hc::PlantState s = push->initialState(m);
  const auto fx = [&](double t) {
    s.t = t;
    const hc::Vec6 w = push->externalWrench(m, s);
    EXPECT_EQ(w.tail<5>(), (hc::Vec6::Zero().tail<5>()));
    return w(0);
  };
  EXPECT_EQ(fx(0.0), 0.0);
  EXPECT_EQ(fx(0.3), 0.0);
  EXPECT_NEAR(fx(0.4), -1.5, 1e-12);  // half-way up the rise: 3 (1 - cos(pi/2)) / 2
  EXPECT_NEAR(fx(0.45), -3.0 * (0.5 - 0.5 * std::cos(0.75 * kPi)), 1e-12);
  EXPECT_EQ(fx(0.5), -3.0);
  EXPECT_EQ(fx(1.2), -3.0);
  EXPECT_NEAR(fx(1.6), -1.5, 1e-12);
  EXPECT_EQ(fx(1.7), 0.0);
  EXPECT_EQ(fx(3.0), 0.0);
}
