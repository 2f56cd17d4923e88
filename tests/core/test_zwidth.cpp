// SPDX-License-Identifier: MIT
// The Z-width bench (zwidth.hpp): on the 1-DoF linear plant its bisected boundary reproduces the
// closed loop's eigenvalue boundary (zwidth_theory.hpp) within 5 %; on the 7-DoF plant the
// classifier separates a soft damped wall from a stiff undamped one, the result does not depend
// on the thread count, and a cancel stops it with the unfinished searches marked.

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <stdexcept>

#include "hapticon/core/haptics/zwidth.hpp"
#include "hapticon/core/haptics/zwidth_theory.hpp"
#include "hapticon/core/model/device_model.hpp"

namespace hapticon::core {
namespace {

ZWidthSettings oneDof(double mass, double damping, int delay) {
  ZWidthSettings s;
  s.plant = ZWidthPlant::OneDof;
  s.one_dof = OneDofPlant{mass, damping, 1e-3, delay};
  s.sources = {"backward"};
  s.rates_hz = {1000.0};
  s.hands = {HandCondition::Released};
  s.k_min = 10.0;
  s.k_max = 1e6;
  s.b_min = 0.5;
  s.b_max = 8.0;
  s.damping_points = 3;
  s.bisection_steps = 14;  // the bracket 1e5 wide to within 0.07 %
  s.duration_s = 4.0;
  s.threads = 1;
  return s;
}

void expectTheoryReproduced(const ZWidthSettings& s) {
  const ZWidthResult r = runZWidth(DeviceModel{}, s);
  ASSERT_EQ(r.curves.size(), 1u);
  EXPECT_FALSE(r.cancelled);
  for (const ZWidthBoundaryPoint& p : r.curves[0].boundary) {
    const double exact = exactMaxStiffness(s.one_dof, p.damping);
    ASSERT_GT(exact, 0.0);
    EXPECT_NEAR(p.max_stiffness / exact, 1.0, 0.05)
        << "B " << p.damping << " bench " << p.max_stiffness << " exact " << exact;
  }
}

TEST(ZWidthBench, OneDofBoundaryReproducesTheEigenvalueBoundaryWithoutDelay) {
  expectTheoryReproduced(oneDof(0.2, 0.2, 0));
}

TEST(ZWidthBench, OneDofBoundaryReproducesTheEigenvalueBoundaryWithDelay) {
  expectTheoryReproduced(oneDof(0.5, 0.5, 1));
  expectTheoryReproduced(oneDof(0.3, 0.0, 2));
}

ZWidthSettings deviceSmall() {
  ZWidthSettings s;
  s.sources = {"window"};
  s.rates_hz = {1000.0};
  s.hands = {HandCondition::Released};
  s.duration_s = 2.0;
  s.damping_points = 2;
  s.b_min = 1.0;
  s.b_max = 10.0;
  s.bisection_steps = 2;
  return s;
}

TEST(ZWidthBench, DeviceWallTestSeparatesASoftDampedWallFromAStiffUndampedOne) {
  const DeviceModel m = loadDeviceModel(referenceDevicePath());
  const ZWidthSettings s = deviceSmall();
  const WallTestContext c =
      makeWallTestContext(m, s, parseVelocitySource("fd-lpf:100"), 1000.0, HandCondition::Released);
  const WallTest soft = runWallTest(m, s, c, WallTestPoint{300.0, 2.0});
  EXPECT_TRUE(soft.stable) << "p2p " << soft.p2p_last << " threshold " << soft.threshold;
  EXPECT_FALSE(soft.diverged);
  // At rest on the wall, the preload over the stiffness deep (within the friction's band).
  EXPECT_NEAR(soft.mean_depth, s.preload_n / 300.0, 0.5 * s.preload_n / 300.0);
  const WallTest stiff = runWallTest(m, s, c, WallTestPoint{40000.0, 0.1});
  EXPECT_FALSE(stiff.stable);
  EXPECT_TRUE(stiff.diverged || stiff.p2p_last > stiff.threshold);
}

TEST(ZWidthBench, TheResultDoesNotDependOnTheThreadCount) {
  const DeviceModel m = loadDeviceModel(referenceDevicePath());
  ZWidthSettings s = deviceSmall();
  s.threads = 1;
  const ZWidthResult one = runZWidth(m, s);
  s.threads = 3;
  const ZWidthResult three = runZWidth(m, s);
  ASSERT_EQ(one.curves.size(), three.curves.size());
  for (std::size_t i = 0; i < one.curves.size(); ++i) {
    for (std::size_t j = 0; j < one.curves[i].boundary.size(); ++j) {
      EXPECT_EQ(one.curves[i].boundary[j].max_stiffness, three.curves[i].boundary[j].max_stiffness);
      EXPECT_EQ(one.curves[i].boundary[j].unstable_above,
                three.curves[i].boundary[j].unstable_above);
    }
    EXPECT_EQ(one.curves[i].area, three.curves[i].area);
  }
  EXPECT_EQ(one.wall_tests, three.wall_tests);
  EXPECT_EQ(one.wall_tests, 2u * (2u + 2u));
}

TEST(ZWidthBench, ACancelStopsTheSweepAndMarksWhatIsNotDone) {
  ZWidthSettings s = oneDof(0.2, 0.2, 0);
  s.damping_points = 4;
  std::atomic<bool> cancel{false};
  std::size_t calls = 0;
  // Cancel after the fifth wall test: the first search (16 tests) cannot finish.
  const ZWidthResult r = runZWidth(
      DeviceModel{}, s,
      [&](std::size_t done, std::size_t total) {
        ++calls;
        EXPECT_EQ(total, 4u * 16u);
        if (done == 5) cancel.store(true);
      },
      &cancel);
  EXPECT_TRUE(r.cancelled);
  EXPECT_EQ(r.wall_tests, 5u);
  EXPECT_EQ(calls, 5u);
  ASSERT_EQ(r.curves.size(), 1u);
  EXPECT_FALSE(r.curves[0].complete);
  for (const ZWidthBoundaryPoint& p : r.curves[0].boundary)
    EXPECT_FALSE(p.done);
}

TEST(ZWidthBench, AreaIsTheTrapezoidInLogKLogB) {
  // K = k_min * 10 at B = 1 and k_min * 1000 at B = 100: heights 1 and 3 over 2 decades.
  const std::vector<ZWidthBoundaryPoint> b{{1.0, 500.0, 0.0, true}, {100.0, 50000.0, 0.0, true}};
  EXPECT_NEAR(stableArea(b, 50.0), 4.0, 1e-12);
}

TEST(ZWidthBench, SourcesAndSettingsAreChecked) {
  EXPECT_EQ(parseVelocitySource("window").parameters.at(0).second, 0.02);
  EXPECT_EQ(parseVelocitySource("fd-lpf:50").parameters.at(0).second, 50.0);
  EXPECT_TRUE(parseVelocitySource("nmkf").self_tuned);
  EXPECT_FALSE(parseVelocitySource("nmkf:fixed").self_tuned);
  EXPECT_FALSE(parseVelocitySource("ekf").self_tuned);
  EXPECT_THROW(parseVelocitySource("fd-lpf"), std::invalid_argument);
  EXPECT_THROW(parseVelocitySource("fd-lpf:-3"), std::invalid_argument);
  EXPECT_THROW(parseVelocitySource("kalman"), std::invalid_argument);
  ZWidthSettings s;
  EXPECT_EQ(validate(s), nullptr);
  s.k_max = s.k_min;
  EXPECT_NE(validate(s), nullptr);
  s = ZWidthSettings{};
  s.duration_s = 1.0;
  EXPECT_NE(validate(s), nullptr);
  s = ZWidthSettings{};
  s.sources = {"backward"};
  EXPECT_THROW(runZWidth(DeviceModel{}, s), std::invalid_argument);
}

}  // namespace
}  // namespace hapticon::core
