// SPDX-License-Identifier: MIT
// Window scores of the live score panel (core/estimation/estimator_window_score.hpp), checked against
// figures computed here by hand from the synthetic signals.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "hapticon/core/estimation/estimator_window_score.hpp"

namespace hapticon::core {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kPi = 3.14159265358979323846;

// A joint whose truth is a sine and whose estimate is the sine `delay` samples late plus a
// constant offset.
JointWindow delayedSine(std::size_t n, double dt, int delay, double offset) {
  JointWindow j;
  const double w = 2 * kPi * 2.0;  // 2 Hz
  for (std::size_t k = 0; k < n; ++k) {
    const double t = double(k) * dt;
    const double te = t - delay * dt;
    j.true_q.push_back(std::sin(w * t));
    j.true_qd.push_back(w * std::cos(w * t));
    j.true_qdd.push_back(-w * w * std::sin(w * t));
    j.q.push_back(std::sin(w * te) + offset);
    j.qd.push_back(w * std::cos(w * te) + offset);
    j.qdd.push_back(-w * w * std::sin(w * te) + offset);
  }
  return j;
}

TEST(EstimatorWindowScore, RmseAndLagAgainstHandComputation) {
  const double dt = 1e-3;
  const std::size_t n = 2000;
  EstimatorWindow w;
  w.dt = dt;
  w.joints.push_back(delayedSine(n, dt, 0, 0.01));  // only an offset: RMSE = 0.01, no lag
  w.joints.push_back(delayedSine(n, dt, 8, 0.0));   // 8 ms late
  const WindowScore s = scoreEstimatorWindow(w);
  ASSERT_TRUE(s.has_truth);
  // Joint 2's RMSE by hand: error sin(w(t - d)) - sin(wt), mean square over the samples.
  for (int sig = 0; sig < 3; ++sig) {
    const auto& j = w.joints[1];
    const std::vector<double>& e = sig == 0 ? j.q : sig == 1 ? j.qd : j.qdd;
    const std::vector<double>& t = sig == 0 ? j.true_q : sig == 1 ? j.true_qd : j.true_qdd;
    double ss = 0;
    for (std::size_t k = 0; k < n; ++k)
      ss += (e[k] - t[k]) * (e[k] - t[k]);
    const double rmse2 = std::sqrt(ss / double(n));
    EXPECT_NEAR(s.signal[std::size_t(sig)].rmse, 0.5 * (0.01 + rmse2), 1e-9) << sig;
    // Mean lag over the two joints: (0 + 8 ms) / 2.
    EXPECT_NEAR(s.signal[std::size_t(sig)].lag_s, 0.004, 3e-4) << sig;
    EXPECT_EQ(s.signal[std::size_t(sig)].samples, n);
  }
}

TEST(EstimatorWindowScore, OnlyTheNewestGapFreeStretchIsScored) {
  const double dt = 1e-3;
  EstimatorWindow w;
  w.dt = dt;
  JointWindow j = delayedSine(1000, dt, 0, 0.02);
  for (std::size_t k = 0; k < 300; ++k)
    j.q[k] = 100.0;  // another filter's output before the reset ...
  j.q[300] = kNaN;   // ... and the gap of the reset
  w.joints.push_back(j);
  const WindowScore s = scoreEstimatorWindow(w);
  ASSERT_TRUE(s.has_truth);
  EXPECT_EQ(s.signal[0].samples, 699u);
  EXPECT_NEAR(s.signal[0].rmse, 0.02, 1e-12);
  EXPECT_NEAR(s.signal[0].max_abs, 0.02, 1e-12);
}

TEST(EstimatorWindowScore, NoTruthNoErrorFigures) {
  EstimatorWindow w;
  JointWindow j = delayedSine(500, 1e-3, 0, 0.0);
  j.true_q.clear();
  j.true_qd.clear();
  j.true_qdd.clear();
  w.joints.push_back(j);
  EXPECT_FALSE(scoreEstimatorWindow(w).has_truth);
  j.true_q.assign(500, kNaN);  // truth columns present but unknown
  j.true_qd.assign(500, kNaN);
  j.true_qdd.assign(500, kNaN);
  w.joints[0] = j;
  EXPECT_FALSE(scoreEstimatorWindow(w).has_truth);
}

TEST(EstimatorWindowScore, NisMeanAndBoundsSkipMissingSamples) {
  EstimatorWindow w;
  std::mt19937 rng(7);
  std::chi_squared_distribution<double> chi(6.0);
  double sum = 0;
  int count = 0;
  for (int k = 0; k < 4000; ++k) {
    if (k % 10 == 3) {
      w.nis.push_back(kNaN);
      continue;
    }
    const double v = chi(rng);
    w.nis.push_back(v);
    sum += v;
    ++count;
  }
  const WindowScore s = scoreEstimatorWindow(w);
  ASSERT_TRUE(s.has_nis);
  EXPECT_EQ(s.nis.samples, std::size_t(count));
  EXPECT_NEAR(s.nis.mean, sum / count, 1e-12);
  // Bounds by the normal approximation of chi²(6N)/N: 6 +- 1.96 sqrt(12 / N) (N large).
  const double half = 1.96 * std::sqrt(12.0 / count);
  EXPECT_NEAR(s.nis.lo, 6.0 - half, 0.01 * half);
  EXPECT_NEAR(s.nis.hi, 6.0 + half, 0.01 * half);
  EXPECT_TRUE(s.nis.consistent());
  for (double& v : w.nis)
    v *= 2.0;  // a filter whose S is half the true spread
  EXPECT_FALSE(scoreEstimatorWindow(w).nis.consistent());
}

TEST(EstimatorWindowScore, WhitenessSeparatesWhiteFromCorrelatedInnovations) {
  std::mt19937 rng(11);
  std::normal_distribution<double> g(0.0, 1.0);
  EstimatorWindow white, coloured;
  white.innovation.assign(6, {});
  coloured.innovation.assign(6, {});
  for (int c = 0; c < 6; ++c) {
    double ar = 0.0;
    for (int k = 0; k < 3000; ++k) {
      const double e = g(rng);
      ar = 0.9 * ar + e;  // AR(1): rho_j = 0.9^j
      white.innovation[std::size_t(c)].push_back(e);
      coloured.innovation[std::size_t(c)].push_back(ar);
    }
  }
  const WindowScore sw = scoreEstimatorWindow(white);
  const WindowScore sc = scoreEstimatorWindow(coloured);
  ASSERT_TRUE(sw.has_whiteness);
  ASSERT_TRUE(sc.has_whiteness);
  EXPECT_NEAR(sw.whiteness_bound, 1.96 / std::sqrt(3000.0), 1e-12);
  EXPECT_LT(sw.whiteness_outside, 0.2);
  EXPECT_LT(sw.whiteness_max_rho, 0.1);
  EXPECT_GT(sc.whiteness_outside, 0.9);  // rho_20 = 0.9^20 = 0.12 against a band of 0.036
  EXPECT_NEAR(sc.whiteness_max_rho, 0.9, 0.03);
}

TEST(EstimatorWindowScore, BadInputIsRefusedWithTheReason) {
  EstimatorWindow w;
  w.dt = 0.0;
  EXPECT_THROW(scoreEstimatorWindow(w), std::invalid_argument);
  w.dt = 1e-3;
  JointWindow j = delayedSine(100, 1e-3, 0, 0.0);
  j.qd.pop_back();
  w.joints.push_back(j);
  try {
    scoreEstimatorWindow(w);
    FAIL() << "expected an error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("qd has 99 samples, expected 100"), std::string::npos);
  }
}

}  // namespace
}  // namespace hapticon::core
