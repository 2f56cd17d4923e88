// SPDX-License-Identifier: MIT
// The passivity observer against hand-computed energy sums (and the sampled spring's closed-form
// generated energy), the controller against its closed form (it dissipates exactly the excess
// over the threshold, within its bounds), and the pair on a 1-DoF mass with a sampled spring:
// the energy stays bounded below with the controller and the oscillation grows without it.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "alloc_guard.hpp"
#include "hapticon/core/haptics/passivity.hpp"

namespace hc = hapticon::core;

namespace {

constexpr double kT = 1e-3;

// The observer driven below zero by one step: a force along the motion gives -f*d < 0.
hc::PassivityObserver observerAt(const hc::Vec3& energy) {
  hc::PassivityObserver o;
  o.reset();
  // E_i = -f_i d_i with d = 1 mm on every axis: f_i = -E_i / 1e-3.
  o.step(-energy / 1e-3, hc::Vec3::Zero(), hc::Vec3::Constant(1e-3));
  return o;
}

}  // namespace

TEST(PassivityObserver, SumsMinusForceTimesDisplacementPerAxisWithTheCreditAndTheControllerApart) {
  hc::PassivityObserver o;
  o.reset(hc::Vec3(0.003, 0.0, 0.001));
  o.step(hc::Vec3(2.0, -1.0, 0.5), hc::Vec3(-0.5, 0.0, 0.0), hc::Vec3(0.001, 0.002, -0.004));
  o.step(hc::Vec3(1.0, 1.0, 1.0), hc::Vec3::Zero(), hc::Vec3(-0.002, 0.0, 0.001));
  // By hand: x: 0.003 - (2)(0.001) + (0.5)(0.001) - (1)(-0.002) = 0.0035;
  //          y: 0 - (-1)(0.002) - 0 = 0.002;  z: 0.001 - (0.5)(-0.004) - (1)(0.001) = 0.002.
  EXPECT_NEAR(o.energy()(0), 0.0035, 1e-15);
  EXPECT_NEAR(o.energy()(1), 0.002, 1e-15);
  EXPECT_NEAR(o.energy()(2), 0.002, 1e-15);
  EXPECT_NEAR(o.totalEnergy(), 0.0075, 1e-15);
  EXPECT_NEAR(o.dissipated()(0), 0.0005, 1e-15);  // the controller's -0.5 N against +1 mm
  EXPECT_NEAR(o.totalDissipated(), 0.0005, 1e-15);
  EXPECT_EQ(o.steps(), 2u);
  EXPECT_NEAR(o.minTotalEnergy(), 0.004, 1e-15);  // the credit; then 0.0065, 0.0075

  o.step(hc::Vec3(NAN, 0.0, 0.0), hc::Vec3::Zero(), hc::Vec3::Zero());  // ignored
  EXPECT_NEAR(o.totalEnergy(), 0.0075, 1e-15);
  o.reset(hc::Vec3(-1.0, 0.0, 0.0));  // a negative credit is no credit
  EXPECT_EQ(o.energy(), hc::Vec3::Zero());
  EXPECT_EQ(o.totalDissipated(), 0.0);
}

TEST(PassivityObserver, SeesTheZeroOrderHoldsGeneratedEnergyOfASampledSpring) {
  // x_k = A sin(w k T) over whole periods, f_k = -K x_k held over [k, k+1]: the energy into the
  // spring is K sum x_k (x_{k+1} - x_k) = K/2 (x_N^2 - x_0^2) - K/2 sum (x_{k+1} - x_k)^2, i.e.
  // exactly -K/2 sum dx^2 over a closed path: energy generated.
  const double K = 3000.0;
  const double A = 0.002;
  const int n_per = 200;
  const double w = 2.0 * 3.14159265358979323846 / (n_per * kT);
  hc::PassivityObserver o;
  o.reset();
  double sum_dx2 = 0.0;
  for (int k = 0; k < 3 * n_per; ++k) {
    const double x = A * std::sin(w * k * kT);
    const double x1 = A * std::sin(w * (k + 1) * kT);
    o.step(hc::Vec3(0.0, -K * x, 0.0), hc::Vec3::Zero(), hc::Vec3(0.0, x1 - x, 0.0));
    sum_dx2 += (x1 - x) * (x1 - x);
  }
  const double x_end = A * std::sin(w * 3 * n_per * kT);
  const double expected = 0.5 * K * x_end * x_end - 0.5 * K * sum_dx2;
  EXPECT_NEAR(o.energy()(1), expected, 1e-12);
  EXPECT_LT(o.energy()(1), -1e-6);  // generated, as the hold does
  EXPECT_EQ(o.energy()(0), 0.0);
}

TEST(PassivityController, DissipatesExactlyTheExcessOverTheThresholdInOnePeriod) {
  hc::PassivityParams p;
  p.max_damping = 200.0;
  p.energy_threshold = 1e-4;
  const hc::Vec3 E(-2.1e-4, 5e-3, -1e-4);  // x: excess 1.1e-4 J; y passive; z at the threshold
  hc::PassivityObserver o = observerAt(E);
  ASSERT_NEAR(o.energy()(0), E(0), 1e-18);
  const hc::Vec3 v(0.1, -0.3, 0.2);
  hc::PassivityController c;
  const hc::PassivityCorrection out =
      c.correct(p, o, v, kT, hc::Vec3::Zero(), hc::Vec3::Constant(10.0));
  // alpha = 1.1e-4 / (1e-3 * 0.1^2) = 11 N*s/m, f_pc = -alpha v = -1.1 N.
  EXPECT_NEAR(out.damping(0), 11.0, 1e-9);
  EXPECT_NEAR(out.force(0), -1.1, 1e-9);
  EXPECT_EQ(out.force(1), 0.0);
  EXPECT_EQ(out.force(2), 0.0);
  EXPECT_NEAR(out.power, 11.0 * 0.01, 1e-9);
  EXPECT_TRUE(out.active);
  EXPECT_FALSE(out.bounded);
  EXPECT_EQ(c.activeCycles(), 1u);
  // Over the next period at that velocity, the observer comes back to exactly -threshold.
  o.step(hc::Vec3::Zero(), out.force, v * kT);
  EXPECT_NEAR(o.energy()(0), -p.energy_threshold, 1e-15);
  EXPECT_NEAR(o.dissipated()(0), 1.1e-4, 1e-15);
}

TEST(PassivityController, IsBoundedByItsDampingAndTheForceCapAndOffWhenDisabled) {
  hc::PassivityParams p;
  p.max_damping = 30.0;
  p.energy_threshold = 0.0;
  const hc::PassivityObserver o = observerAt(hc::Vec3(-0.01, -0.01, -0.01));
  hc::PassivityController c;
  const hc::Vec3 v(0.1, 0.0, -0.5);
  // x: wants 0.01 / (1e-3 * 0.01) = 1000 N*s/m, bounded at 30: -3 N. z: 30 * 0.5 = 15 N wanted,
  // the rendering already pushes +8 N and the cap is 10 N: 2 N of room. y: no velocity.
  const hc::PassivityCorrection out =
      c.correct(p, o, v, kT, hc::Vec3(0.0, 0.0, 8.0), hc::Vec3::Constant(10.0));
  EXPECT_NEAR(out.force(0), -3.0, 1e-12);
  EXPECT_NEAR(out.damping(0), 30.0, 1e-12);
  EXPECT_EQ(out.force(1), 0.0);
  EXPECT_NEAR(out.force(2), 2.0, 1e-12);
  EXPECT_NEAR(out.damping(2), 4.0, 1e-12);
  EXPECT_TRUE(out.bounded);
  // The rendering's force beyond the cap leaves no room, and never flips the correction's sign.
  const hc::PassivityCorrection none =
      c.correct(p, o, v, kT, hc::Vec3(-12.0, 0.0, 12.0), hc::Vec3::Constant(10.0));
  EXPECT_EQ(none.force(0), 0.0);
  EXPECT_EQ(none.force(2), 0.0);
  EXPECT_FALSE(none.active);
  p.enabled = false;
  EXPECT_EQ(c.correct(p, o, v, kT, hc::Vec3::Zero(), hc::Vec3::Constant(10.0)).force,
            hc::Vec3::Zero());
}

TEST(PassivityController, ValidatesItsParameters) {
  hc::PassivityParams p;
  EXPECT_EQ(hc::validate(p), nullptr);
  p.max_damping = -1.0;
  EXPECT_NE(hc::validate(p), nullptr);
  p.max_damping = NAN;
  EXPECT_NE(hc::validate(p), nullptr);
  p.max_damping = 30.0;
  p.energy_threshold = 2.0;
  EXPECT_NE(hc::validate(p), nullptr);
}

namespace {

struct SpringRun {
  double min_energy = 0.0;  // lowest observed total [J]
  double last_peak = 0.0;   // largest |x| over the last 10 % [m]
  double first_peak = 0.0;  // largest |x| over the first 10 % [m]
  std::uint64_t active = 0;
};

// A 1-DoF mass m (no damping) on a sampled spring K, the force held over each period (exact
// integration of the mass under a constant force), the rendering's velocity by backward
// difference. Released at x0 with the spring's stored energy as the observer's credit.
SpringRun runSpring(bool controller, bool storage_known, double K, double m, double x0, int steps) {
  hc::PassivityParams p;
  p.enabled = controller;
  p.max_damping = 30.0;
  p.energy_threshold = 1e-4;
  hc::PassivityObserver o;
  hc::PassivityController c;
  o.reset(hc::Vec3(0.5 * K * x0 * x0, 0.0, 0.0));
  double x = x0;
  double v = 0.0;
  double x_prev = x0;
  SpringRun r;
  const int window = steps / 10;
  for (int k = 0; k < steps; ++k) {
    const double f = -K * x;
    const hc::Vec3 v_est((x - x_prev) / kT, 0.0, 0.0);
    const hc::Vec3 stored(storage_known ? 0.5 * K * x * x : 0.0, 0.0, 0.0);
    const hc::PassivityCorrection pc =
        c.correct(p, o, v_est, kT, hc::Vec3(f, 0.0, 0.0), hc::Vec3::Constant(1e9), stored);
    const double total = f + pc.force(0);
    const double x_next = x + v * kT + 0.5 * total / m * kT * kT;
    v += total / m * kT;
    o.step(hc::Vec3(f, 0.0, 0.0), pc.force, hc::Vec3(x_next - x, 0.0, 0.0));
    x_prev = x;
    x = x_next;
    r.min_energy = std::min(r.min_energy, o.totalEnergy());
    if (k < window) r.first_peak = std::max(r.first_peak, std::abs(x));
    if (k >= steps - window) r.last_peak = std::max(r.last_peak, std::abs(x));
  }
  r.active = c.activeCycles();
  return r;
}

}  // namespace

TEST(PassivityController, KeepsASampledSpringFromGainingEnergyWhichItDoesWithout) {
  // K T / 2 = 2 N*s/m of missing damping: without the controller the hold pumps energy in.
  const double K = 4000.0;
  const double m = 0.2;
  const SpringRun off = runSpring(false, false, K, m, 0.001, 2000);
  EXPECT_GT(off.last_peak, 3.0 * off.first_peak);
  EXPECT_LT(off.min_energy, -1e-3);
  // With the controller, on the port's energy alone (storage unknown) and on the energy
  // dissipated so far (storage known, which catches each period's generation at once).
  const SpringRun port = runSpring(true, false, K, m, 0.001, 2000);
  const SpringRun dissipated = runSpring(true, true, K, m, 0.001, 2000);
  for (const SpringRun& on : {port, dissipated}) {
    EXPECT_GE(on.min_energy, -1e-3);
    EXPECT_LE(on.last_peak, 1.05 * on.first_peak);
    EXPECT_GT(on.active, 0u);
  }
  // Acting on the dissipated energy keeps the port's energy closer to zero.
  EXPECT_GT(dissipated.min_energy, port.min_energy);
}

TEST(PassivityController, WithTheStorageKnownActsOnTheEnergyDissipatedSoFar) {
  hc::PassivityParams p;
  p.max_damping = 200.0;
  p.energy_threshold = 1e-4;
  // E = 1 mJ into the rendering, of which it stores 1.3 mJ: 0.3 mJ generated, 0.2 mJ past the
  // threshold: alpha = 2e-4 / (1e-3 * 0.2^2) = 5 N*s/m.
  const hc::PassivityObserver o = observerAt(hc::Vec3(1e-3, 0.0, 0.0));
  hc::PassivityController c;
  const hc::Vec3 v(-0.2, 0.0, 0.0);
  const hc::PassivityCorrection none =
      c.correct(p, o, v, kT, hc::Vec3::Zero(), hc::Vec3::Constant(10.0));
  EXPECT_FALSE(none.active);  // the port's energy alone is positive
  const hc::PassivityCorrection out =
      c.correct(p, o, v, kT, hc::Vec3::Zero(), hc::Vec3::Constant(10.0), hc::Vec3(1.3e-3, 0, 0));
  EXPECT_NEAR(out.damping(0), 5.0, 1e-9);
  EXPECT_NEAR(out.force(0), 1.0, 1e-9);
}

TEST(Passivity, ObserverAndControllerAllocateNothing) {
  hc::PassivityParams p;
  hc::PassivityObserver o;
  hc::PassivityController c;
  hapticon::test::AllocationGuard guard;
  o.reset();
  for (int k = 0; k < 100; ++k) {
    o.step(hc::Vec3(1.0, 2.0, 3.0), hc::Vec3::Zero(), hc::Vec3::Constant(1e-4));
    (void)c.correct(p, o, hc::Vec3::Constant(0.1), kT, hc::Vec3::Zero(), hc::Vec3::Constant(10.0));
  }
  EXPECT_EQ(guard.count(), 0);
}
