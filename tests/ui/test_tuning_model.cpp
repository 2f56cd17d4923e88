// SPDX-License-Identifier: MIT
// The Tuning panel's logic without widgets (ui/tuning/tuning_model.hpp): the slider mapping, typed
// value validation, the live score of a history window (checked against figures computed here
// from the synthetic samples) and the auto-tune input.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "hapticon/core/estimation/estimator_scoring.hpp"
#include "hapticon/ui/tuning/tuning_model.hpp"
#include "qt_app.hpp"

namespace hapticon::ui {
namespace {

core::ParameterInfo logParam() {
  core::ParameterInfo p;
  p.key = "sigma_q";
  p.unit = "rad";
  p.default_value = 4.2e-4;
  p.min_value = 1e-8;
  p.max_value = 1.0;
  p.log_scale = true;
  return p;
}

TEST(TuningModel, LogSliderRoundTripsAndIsGeometric) {
  const core::ParameterInfo p = logParam();
  ASSERT_TRUE(usesLogSlider(p));
  // Every position maps to a value that maps back to it.
  for (int pos = 0; pos <= kTuningSliderSteps; ++pos)
    ASSERT_EQ(sliderPosition(p, sliderValue(p, pos)), pos) << pos;
  // Ends and the geometric middle: 8 decades over 1000 steps, position 500 is 1e-4.
  EXPECT_DOUBLE_EQ(sliderValue(p, 0), 1e-8);
  EXPECT_DOUBLE_EQ(sliderValue(p, kTuningSliderSteps), 1.0);
  EXPECT_NEAR(sliderValue(p, 500), 1e-4, 1e-4 * 1e-12);
  EXPECT_NEAR(sliderValue(p, 125), 1e-7, 1e-7 * 1e-12);  // one decade is 125 steps
  // A value goes to the nearest position: within half a step (a factor 10^(8/2000)).
  for (double v : {3.3e-8, 4.2e-4, 0.07, 0.5}) {
    const double back = sliderValue(p, sliderPosition(p, v));
    EXPECT_LE(std::abs(std::log10(back / v)), 8.0 / 2000.0 + 1e-12) << v;
  }
  // Out of range clamps to the ends.
  EXPECT_EQ(sliderPosition(p, 1e-12), 0);
  EXPECT_EQ(sliderPosition(p, 5.0), kTuningSliderSteps);
}

TEST(TuningModel, LinearSliderWhereTheRangeStartsAtZero) {
  core::ParameterInfo p = logParam();
  p.key = "bias_rw";
  p.min_value = 0.0;
  p.max_value = 1.0;
  p.log_scale = false;
  EXPECT_FALSE(usesLogSlider(p));
  EXPECT_DOUBLE_EQ(sliderValue(p, 250), 0.25);
  EXPECT_EQ(sliderPosition(p, 0.75), 750);
  p.log_scale = true;  // log asked for, but min = 0: linear
  EXPECT_FALSE(usesLogSlider(p));
}

TEST(TuningModel, TypedValuesAreValidatedWithTheReason) {
  const core::ParameterInfo p = logParam();
  double v = 0.0;
  QString error;
  EXPECT_TRUE(parseParameterValue(p, QStringLiteral("  4.2e-4 "), v, error));
  EXPECT_DOUBLE_EQ(v, 4.2e-4);
  EXPECT_TRUE(parseParameterValue(p, QStringLiteral("0.001"), v, error));
  EXPECT_DOUBLE_EQ(v, 0.001);
  EXPECT_FALSE(parseParameterValue(p, QStringLiteral("abc"), v, error));
  EXPECT_TRUE(error.contains(QStringLiteral("sigma_q: 'abc' is not a number")))
      << error.toStdString();
  EXPECT_TRUE(error.contains(QStringLiteral("1.000e-08 to 1 rad"))) << error.toStdString();
  EXPECT_FALSE(parseParameterValue(p, QStringLiteral("2"), v, error));
  EXPECT_TRUE(error.contains(QStringLiteral("out of range"))) << error.toStdString();
  EXPECT_FALSE(parseParameterValue(p, QStringLiteral("0,001"), v, error));  // C locale only
  EXPECT_FALSE(parseParameterValue(p, QStringLiteral("nan"), v, error));
  EXPECT_DOUBLE_EQ(v, 0.001);  // untouched by the failures
  core::ParameterInfo sw = p;
  sw.key = "coriolis";
  sw.unit = "0/1";
  sw.min_value = 0.0;
  sw.log_scale = false;
  EXPECT_TRUE(isSwitchParameter(sw));
  EXPECT_FALSE(parseParameterValue(sw, QStringLiteral("0.5"), v, error));
  EXPECT_TRUE(error.contains(QStringLiteral("expected 0 or 1"))) << error.toStdString();
}

// A synthetic history at 1 kHz: joint 2's truth is a 3 Hz sine; the primary's estimate is the
// truth 6 samples late plus 1e-3 rad; NIS and the innovations are given sequences.
struct Synthetic {
  TelemetryHistory history{5000};
  std::vector<float> est_q, true_q, nis;
  std::vector<std::vector<float>> innov;
};

Synthetic makeHistory(std::size_t n) {
  Synthetic s;
  s.innov.assign(6, {});
  const double w = 2 * 3.14159265358979323846 * 3.0;
  for (std::size_t k = 0; k < n; ++k) {
    core::TelemetrySample x;
    x.t = 1e-3 * double(k);
    const double te = x.t - 6e-3;
    x.has_truth = true;
    x.true_q.setZero();
    x.true_qd.setZero();
    x.true_qdd.setZero();
    x.true_q(1) = 0.3 * std::sin(w * x.t);
    x.true_qd(1) = 0.3 * w * std::cos(w * x.t);
    x.true_qdd(1) = -0.3 * w * w * std::sin(w * x.t);
    x.primary.active = true;
    x.primary.valid = true;
    x.primary.q.setZero();
    x.primary.qd.setZero();
    x.primary.qdd.setZero();
    x.primary.q(1) = 0.3 * std::sin(w * te) + 1e-3;
    x.primary.qd(1) = 0.3 * w * std::cos(w * te);
    x.primary.qdd(1) = -0.3 * w * w * std::sin(w * te);
    x.primary.has_innovation = true;
    x.primary.nis = 4.0 + 4.0 * double(k % 2);  // mean 6
    for (int c = 0; c < 6; ++c)
      x.primary.innovation_norm(c) = std::sin(0.7 * double(k) + c) + ((k * 7919 + c) % 13) / 13.0;
    s.history.append(x);
    s.est_q.push_back(float(x.primary.q(1)));
    s.true_q.push_back(float(x.true_q(1)));
    s.nis.push_back(float(x.primary.nis));
    for (int c = 0; c < 6; ++c)
      s.innov[std::size_t(c)].push_back(float(x.primary.innovation_norm(c)));
  }
  return s;
}

TEST(TuningModel, ScoreOfAHistoryWindowMatchesAnIndependentComputation) {
  const Synthetic s = makeHistory(4000);
  // Window of the last 2 s: samples 2000..3999 (t from 1.999 s on, both ends inclusive).
  const core::WindowScore sc = scoreSlot(s.history, -1, {1}, 2.0 - 0.5e-3, 1000.0);
  ASSERT_TRUE(sc.has_truth);
  double ss = 0.0;
  for (std::size_t k = 2000; k < 4000; ++k) {
    const double e = double(s.est_q[k]) - double(s.true_q[k]);
    ss += e * e;
  }
  EXPECT_EQ(sc.signal[0].samples, 2000u);
  EXPECT_NEAR(sc.signal[0].rmse, std::sqrt(ss / 2000.0), 1e-12);
  EXPECT_NEAR(sc.signal[1].lag_s, 6e-3, 2e-4);
  EXPECT_NEAR(sc.signal[2].lag_s, 6e-3, 2e-4);
  ASSERT_TRUE(sc.has_nis);
  EXPECT_EQ(sc.nis.samples, 2000u);
  EXPECT_DOUBLE_EQ(sc.nis.mean, 6.0);
  // 2000 samples of dof 6: chi² of 12000 dof, normal approximation 6 +- 1.96 sqrt(12/2000).
  EXPECT_NEAR(sc.nis.hi - 6.0, 1.96 * std::sqrt(12.0 / 2000.0), 2e-3);
  ASSERT_TRUE(sc.has_whiteness);
  EXPECT_NEAR(sc.whiteness_bound, 1.96 / std::sqrt(2000.0), 1e-12);
  // Whiteness of component 0 by hand: rho_1 of the sequence; the panel reports the max |rho|.
  double m = 0.0;
  for (std::size_t k = 2000; k < 4000; ++k)
    m += s.innov[0][k];
  m /= 2000.0;
  double c0 = 0.0, c1 = 0.0;
  for (std::size_t k = 2000; k < 4000; ++k) {
    c0 += (s.innov[0][k] - m) * (s.innov[0][k] - m);
    if (k + 1 < 4000) c1 += (s.innov[0][k] - m) * (s.innov[0][k + 1] - m);
  }
  EXPECT_GE(sc.whiteness_max_rho, std::abs(c1 / c0) - 1e-9);
  EXPECT_GT(sc.whiteness_outside, 0.5);  // a sine is far from white
}

TEST(TuningModel, ScoreWithoutTruthOrInnovationSaysSo) {
  TelemetryHistory h(1000);
  for (int k = 0; k < 500; ++k) {
    core::TelemetrySample x;
    x.t = 1e-3 * k;
    x.primary.active = true;
    x.primary.valid = true;
    x.primary.nis = 3.0;  // ignored: no innovation
    h.append(x);
  }
  const core::WindowScore sc = scoreSlot(h, -1, {0}, 1.0, 1000.0);
  EXPECT_FALSE(sc.has_truth);
  EXPECT_FALSE(sc.has_nis);
  EXPECT_FALSE(sc.has_whiteness);
  EXPECT_FALSE(scoreSlot(h, 3, {0}, 1.0, 1000.0).has_nis);  // an unused slot
}

TEST(TuningModel, AutotuneInputPairsEachPositionWithTheEstimatorsTorqueInput) {
  TelemetryHistory h(100);
  for (int k = 0; k < 50; ++k) {
    core::TelemetrySample x;
    x.t = 1e-3 * k;
    x.q_meas = core::Vec7::Constant(0.01 * k);
    // The engine's torque input of this cycle (live: the torque written in the cycle before;
    // replay: the recorded one), not the torque it writes now.
    x.tau_input = core::Vec7::Constant(0.5 * (k - 1));
    x.tau = x.tau_motor = core::Vec7::Constant(0.5 * k);
    h.append(x);
  }
  const std::vector<core::EstimatorInput> in = autotuneInput(h, 0.0195);  // t in [0.0295, 0.049]
  ASSERT_EQ(in.size(), 20u);
  EXPECT_NEAR(in.front().t, 0.030, 1e-12);
  EXPECT_NEAR(in.front().q_meas(3), 0.30, 1e-6);
  EXPECT_NEAR(in.front().tau_m(3), 0.5 * 29, 1e-6);
  EXPECT_NEAR(in.back().tau_m(6), 0.5 * 48, 1e-6);
}

}  // namespace
}  // namespace hapticon::ui
