// SPDX-License-Identifier: MIT
// Estimators: factory, parameters, tracking of analytic signals, nmkf on a simulated plant,
// determinism, no allocation per step.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <stdexcept>
#include <string>
#include <utility>

#include "alloc_guard.hpp"
#include "estimator_test_signals.hpp"
#include "hapticon/core/estimation/estimator.hpp"
#include "hapticon/core/estimation/estimator_presets.hpp"
#include "hapticon/core/model/device_model.hpp"

namespace hc = hapticon::core;
using hapticon::test::TruthSample;

namespace {

const hc::DeviceModel& model() {
  static const hc::DeviceModel m = hc::referenceDevice();
  return m;
}

struct Errors {
  double q = 0, qd = 0, qdd = 0;  // RMS over joints and samples after `first`
};

Errors runAndScore(hc::Estimator& e, const std::vector<TruthSample>& data, std::size_t first,
                   int joints = 7) {
  hc::EstimatorOutput out;
  double sq = 0, sqd = 0, sqdd = 0;
  std::size_t n = 0;
  for (std::size_t k = 0; k < data.size(); ++k) {
    e.step(data[k].in, out);
    if (k < first) continue;
    EXPECT_TRUE(out.valid) << e.name() << " at sample " << k;
    for (int j = 0; j < joints; ++j) {
      sq += std::pow(out.q(j) - data[k].q(j), 2);
      sqd += std::pow(out.qd(j) - data[k].qd(j), 2);
      sqdd += std::pow(out.qdd(j) - data[k].qdd(j), 2);
      ++n;
    }
  }
  return {std::sqrt(sq / n), std::sqrt(sqd / n), std::sqrt(sqdd / n)};
}

TEST(EstimatorFactory, NamesAreStableAndUnique) {
  const auto names = hc::estimatorNames();
  ASSERT_FALSE(names.empty());
  EXPECT_EQ(names.front(), "nmkf");
  const std::set<std::string> unique(names.begin(), names.end());
  EXPECT_EQ(unique.size(), names.size());
  for (const char* n : {"nmkf", "ti-kf", "kf-pll", "fd-lpf", "window", "levant", "levant-tanh"}) {
    EXPECT_TRUE(unique.count(n)) << n;
  }
  for (const std::string& n : names) {
    const auto e = hc::makeEstimator(n, model(), 1000.0);
    EXPECT_EQ(e->name(), n);
  }
}

TEST(EstimatorFactory, UnknownNameListsKnownOnes) {
  try {
    hc::makeEstimator("kalman", model(), 1000.0);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("'kalman'"), std::string::npos) << what;
    for (const std::string& n : hc::estimatorNames()) {
      EXPECT_NE(what.find(n), std::string::npos) << what;
    }
  }
  EXPECT_THROW(hc::makeEstimator("nmkf", model(), 0.0), std::invalid_argument);
  EXPECT_THROW(hc::makeEstimator("nmkf", model(), std::nan("")), std::invalid_argument);
}

TEST(EstimatorParameters, DocumentedInRangeAndValidated) {
  for (const std::string& n : hc::estimatorNames()) {
    auto e = hc::makeEstimator(n, model(), 1000.0);
    ASSERT_FALSE(e->parameters().empty()) << n;
    for (const hc::ParameterInfo& p : e->parameters()) {
      SCOPED_TRACE(n + "/" + p.key);
      EXPECT_FALSE(p.unit.empty());
      EXPECT_FALSE(p.description.empty());
      EXPECT_LE(p.min_value, p.default_value);
      EXPECT_LE(p.default_value, p.max_value);
      if (p.log_scale) {
        EXPECT_GT(p.min_value, 0.0);
      }
      EXPECT_EQ(e->parameter(p.key), p.default_value);
      e->setParameter(p.key, p.max_value);
      EXPECT_EQ(e->parameter(p.key), p.max_value);
      e->setParameter(p.key, p.default_value);
      try {
        e->setParameter(p.key, p.max_value * 2 + 1);
        FAIL() << "expected a range error";
      } catch (const std::invalid_argument& ex) {
        EXPECT_NE(std::string(ex.what()).find(p.key), std::string::npos) << ex.what();
        EXPECT_NE(std::string(ex.what()).find(p.unit), std::string::npos) << ex.what();
      }
      EXPECT_THROW(e->setParameter(p.key, std::nan("")), std::invalid_argument);
      EXPECT_EQ(e->parameter(p.key), p.default_value);  // a rejected value changes nothing
    }
    EXPECT_THROW(e->parameter("no_such_key"), std::invalid_argument);
    EXPECT_THROW(e->setParameter("no_such_key", 1.0), std::invalid_argument);
  }
}

TEST(EstimatorParameters, DefaultsComeFromTheDeviceDescription) {
  hc::DeviceModel coarse = model();
  coarse.encoders.bits_per_turn = 12;
  coarse.encoders.accuracy_arcsec = 0.0;
  const double lsb = 2 * hc::kPi / 4096.0;
  const auto e = hc::makeEstimator("nmkf", coarse, 1000.0);
  EXPECT_NEAR(e->parameter("sigma_q"), lsb / std::sqrt(12.0), 1e-12);
  coarse.encoders.noise_std = 1e-3;
  const auto f = hc::makeEstimator("ti-kf", coarse, 1000.0);
  EXPECT_NEAR(f->parameter("sigma_q"), std::hypot(lsb / std::sqrt(12.0), 1e-3), 1e-12);
}

// Every estimator follows q = c + a sin(w t + phi) on all 7 joints, quantised like the
// reference encoder, against the closed-form derivatives; bounds are per estimator (their
// lag differs by design: the window lags W/2 = 10 ms).
TEST(EstimatorTracking, AnalyticSineOnAllJoints) {
  const double rate = 1000.0;
  const double lsb = 2 * hc::kPi / std::ldexp(1.0, model().encoders.bits_per_turn);
  const auto data = hapticon::test::sineSignals(4.0, rate, 0.0, lsb, 1);
  const std::size_t first = 1000;
  // Signal scales: a w up to 0.5*2pi*2.5 = 7.9 rad/s, a w² up to 124 rad/s².
  struct Bound {
    const char* name;
    double q, qd, qdd;
  };
  // Truth RMS over the scored samples, for the relative bound every estimator must meet.
  double rms_qd = 0, rms_qdd = 0;
  for (std::size_t k = first; k < data.size(); ++k) {
    rms_qd += data[k].qd.squaredNorm();
    rms_qdd += data[k].qdd.squaredNorm();
  }
  rms_qd = std::sqrt(rms_qd / (7.0 * double(data.size() - first)));
  rms_qdd = std::sqrt(rms_qdd / (7.0 * double(data.size() - first)));
  // Absolute bounds about 1.5 times what each reaches with its device defaults (regression
  // guards); the window's velocity error is its W/2 = 10 ms lag, by design.
  for (const Bound& b : {Bound{"nmkf", 1e-5, 0.006, 3.2}, Bound{"ti-kf", 1e-5, 0.01, 4.2},
                         Bound{"kf-pll", 2.1e-4, 0.17, 2.1}, Bound{"fd-lpf", 1e-5, 0.18, 7.4},
                         Bound{"window", 1e-5, 0.65, 9.6}, Bound{"levant", 1e-5, 0.035, 4.0},
                         Bound{"levant-tanh", 2e-5, 0.036, 4.4}}) {
    auto e = hc::makeFixedEstimator(b.name, model(), rate);  // the fixed defaults
    // nmkf without torques: the motion is all "external torque", tracked by its random walk.
    const Errors err = runAndScore(*e, data, first);
    SCOPED_TRACE(b.name);
    EXPECT_LT(err.q, b.q);
    EXPECT_LT(err.qd, b.qd);
    EXPECT_LT(err.qdd, b.qdd);
    EXPECT_LT(err.qd, 0.25 * rms_qd);
    EXPECT_LT(err.qdd, 0.25 * rms_qdd);
  }
}

// The window's lag is W/2 by construction: for a ramp its velocity is exact and its
// acceleration is zero once the window is full; for a parabola q = a t²/2 the acceleration is
// exact and the velocity is a (t - W/2).
TEST(EstimatorTracking, WindowIsExactOnPolynomials) {
  const double rate = 1000.0, a = 3.0;
  auto e = hc::makeEstimator("window", model(), rate);
  e->reset(hc::Vec7::Zero());
  hc::EstimatorOutput out;
  for (int k = 1; k <= 100; ++k) {
    const double t = k / rate;
    hc::EstimatorInput in;
    in.t = t;
    in.q_meas.setConstant(0.5 * a * t * t);
    e->step(in, out);
    if (k >= 20) {
      EXPECT_NEAR(out.qdd(0), a, 1e-9);
      EXPECT_NEAR(out.qd(3), a * (t - 0.01), 1e-9);
    }
  }
}

// nmkf with the exact motor torques of a simulated plant and a constant external torque:
// tau_ext is recovered, and the acceleration is far better than a model-free filter's.
TEST(Nmkf, RecoversConstantExternalTorque) {
  const double rate = 1000.0;
  hc::Vec6 tau_e;
  tau_e << 0.05, -0.03, 0.02, 0.004, -0.003, 0.002;
  hc::Vec6 q0;
  q0 << 0.3, 0.2, 0.25, 0.1, -0.2, 0.15;
  const auto data = hapticon::test::simulatePlant(
      model(), 3.0, rate, 1e-5, 7, [&](double) { return tau_e; }, q0);
  auto e = hc::makeEstimator("nmkf", model(), rate);
  e->setParameter("sigma_q", 1e-5);
  e->setParameter("tau_ext_rw", 0.02);  // a slowly varying torque is expected
  hc::EstimatorOutput out;
  for (const TruthSample& s : data)
    e->step(s.in, out);
  ASSERT_TRUE(out.valid);
  ASSERT_TRUE(out.has_tau_ext);
  for (int j = 0; j < 6; ++j) {
    EXPECT_NEAR(out.tau_ext(j), tau_e(j), 0.05 * std::abs(tau_e(j)) + 2e-4) << "joint " << j + 1;
  }
}

TEST(Nmkf, ModelBasedAccelerationBeatsTripleIntegratorOnAPlant) {
  const double rate = 1000.0;
  hc::Vec6 q0;
  q0 << 0.3, 0.2, 0.25, 0.1, -0.2, 0.15;
  // A changing external torque (a smooth push on every joint).
  auto tau = [](double t) {
    hc::Vec6 v;
    for (int j = 0; j < 6; ++j)
      v(j) = (j < 3 ? 0.05 : 0.005) * std::sin(2 * hc::kPi * 1.5 * t + j);
    return v;
  };
  const auto data = hapticon::test::simulatePlant(model(), 3.0, rate, 1e-5, 3, tau, q0);
  auto nmkf = hc::makeEstimator("nmkf", model(), rate);
  auto tikf = hc::makeEstimator("ti-kf", model(), rate);
  nmkf->setParameter("sigma_q", 1e-5);
  nmkf->setParameter("tau_ext_rw", 0.5);  // about the torque's rate, 0.05 * 2 pi 1.5 N·m/s
  tikf->setParameter("sigma_q", 1e-5);
  const Errors en = runAndScore(*nmkf, data, 1000, 6);
  const Errors et = runAndScore(*tikf, data, 1000, 6);
  EXPECT_LT(en.qdd, et.qdd);
  EXPECT_LT(en.qd, 0.05);
}

// A diverging nmkf (an absurd but finite torque drives the state to infinity) restarts from the
// measurement instead of emitting NaN, and is valid again on the next sane sample.
TEST(Nmkf, DivergenceRestartsInsteadOfNan) {
  auto e = hc::makeEstimator("nmkf", model(), 1000.0);
  hc::EstimatorInput in;
  in.q_meas << 0.3, 0.2, 0.25, 0.1, -0.2, 0.15, 0.1;
  hc::EstimatorOutput out;
  for (int k = 0; k < 10; ++k)
    e->step(in, out);
  ASSERT_TRUE(out.valid);
  in.tau_m.setConstant(1e300);
  bool restarted = false;
  for (int k = 0; k < 5; ++k) {
    e->step(in, out);
    EXPECT_TRUE(out.q.allFinite() && out.qd.allFinite() && out.qdd.allFinite()) << k;
    restarted = restarted || !out.valid;
  }
  EXPECT_TRUE(restarted);
  in.tau_m.setZero();
  for (int k = 0; k < 3; ++k)
    e->step(in, out);
  EXPECT_TRUE(out.valid);
  EXPECT_TRUE(out.qdd.allFinite());
  EXPECT_NEAR(out.q(0), 0.3, 1e-3);
}

TEST(Estimators, DeterministicAndResettable) {
  const auto data = hapticon::test::sineSignals(0.5, 1000.0, 1e-4, 0.0, 5);
  for (const std::string& n : hc::estimatorNames()) {
    auto a = hc::makeEstimator(n, model(), 1000.0);
    auto b = hc::makeEstimator(n, model(), 1000.0);
    hc::EstimatorOutput oa, ob;
    for (const TruthSample& s : data) {
      a->step(s.in, oa);
      b->step(s.in, ob);
      ASSERT_EQ(oa.q, ob.q) << n;
      ASSERT_EQ(oa.qd, ob.qd) << n;
      ASSERT_EQ(oa.qdd, ob.qdd) << n;
    }
    // After a reset, the same samples give the same outputs as a fresh estimator.
    a->reset(data.front().in.q_meas);
    auto c = hc::makeEstimator(n, model(), 1000.0);
    for (const TruthSample& s : data) {
      a->step(s.in, oa);
      c->step(s.in, ob);
    }
    EXPECT_EQ(oa.qdd, ob.qdd) << n;
  }
}

TEST(Estimators, CorruptSampleIsSkipped) {
  for (const std::string& n : hc::estimatorNames()) {
    auto e = hc::makeEstimator(n, model(), 1000.0);
    hc::EstimatorInput in;
    in.q_meas.setConstant(0.1);
    hc::EstimatorOutput out;
    for (int k = 0; k < 50; ++k)
      e->step(in, out);
    in.q_meas(2) = std::nan("");
    e->step(in, out);
    EXPECT_FALSE(out.valid) << n;
    in.q_meas(2) = 0.1;
    e->step(in, out);
    EXPECT_TRUE(out.valid) << n;
    EXPECT_TRUE(out.q.allFinite() && out.qd.allFinite() && out.qdd.allFinite()) << n;
    EXPECT_NEAR(out.q(2), 0.1, 1e-6) << n;
  }
}

// A parameter change without resets_state keeps the estimate continuous; one with it restarts.
TEST(Estimators, ParameterChangeDoesNotResetUnlessDeclared) {
  const auto data = hapticon::test::sineSignals(1.001, 1000.0, 0.0, 0.0, 2);
  auto e = hc::makeEstimator("ti-kf", model(), 1000.0);
  auto twin = hc::makeEstimator("ti-kf", model(), 1000.0);
  hc::EstimatorOutput out, out_twin;
  for (std::size_t k = 0; k + 1 < data.size(); ++k) {
    e->step(data[k].in, out);
    twin->step(data[k].in, out_twin);
  }
  ASSERT_GT(std::abs(out.qd(0)), 0.1);
  e->setParameter("jerk_noise", 2.0 * e->parameter("jerk_noise"));
  e->step(data.back().in, out);
  twin->step(data.back().in, out_twin);
  EXPECT_NEAR(out.qd(0), out_twin.qd(0), 0.01 * std::abs(out_twin.qd(0)));

  auto w = hc::makeEstimator("window", model(), 1000.0);
  for (const TruthSample& s : data)
    w->step(s.in, out);
  EXPECT_GT(std::abs(out.qd(0)), 0.1);
  w->setParameter("window_s", 0.05);  // resets_state: history refilled at the last position
  w->step(data.back().in, out);
  EXPECT_NEAR(out.qd(0), 0.0, 1e-12);
}

TEST(Estimators, StepDoesNotAllocate) {
  const auto data = hapticon::test::sineSignals(0.2, 1000.0, 1e-4, 0.0, 9);
  for (const std::string& n : hc::estimatorNames()) {
    auto e = hc::makeEstimator(n, model(), 4000.0);
    hc::EstimatorOutput out;
    e->step(data[0].in, out);  // first sample (lazy reset) outside the guard too
    long count = 0;
    {
      hapticon::test::AllocationGuard guard;
      for (std::size_t k = 1; k < data.size(); ++k)
        e->step(data[k].in, out);
      e->setParameter(e->parameters().front().key, e->parameters().front().default_value);
      count = guard.count();
    }
    EXPECT_EQ(count, 0) << n << " allocated " << count << " times in " << data.size() << " steps";
  }
}

// The worker's path (Engine::applyParameterCommand): by schema index, refused indices and values
// change nothing and report false, accepted ones take effect; none of it throws or allocates.
TEST(Estimators, SettingByIndexNeverThrowsOrAllocatesAndRefusesWhatTheSchemaRefuses) {
  static_assert(noexcept(std::declval<hc::Estimator&>().setParameterAt(0, 1.0)));
  static_assert(noexcept(std::declval<hc::Estimator&>().releaseParameterAt(0)));
  static_assert(noexcept(std::declval<hc::Estimator&>().releaseAll()));
  static_assert(noexcept(std::declval<const hc::Estimator&>().parameterAt(0)));
  for (const std::string& n : hc::estimatorNames()) {
    SCOPED_TRACE(n);
    auto e = hc::makeEstimator(n, model(), 1000.0);
    const std::vector<hc::ParameterInfo> schema = e->parameters();
    long count = 0;
    {
      hapticon::test::AllocationGuard guard;
      for (std::size_t i = 0; i < schema.size(); ++i) {
        const hc::ParameterInfo& p = schema[i];
        const double before = e->parameterAt(i);
        const double below = p.min_value - std::max(1e-12, 1e-6 * std::abs(p.min_value));
        for (double bad : {std::nan(""), std::numeric_limits<double>::infinity(), below,
                           p.max_value + std::max(1e-12, 1e-6 * std::abs(p.max_value))}) {
          EXPECT_FALSE(e->setParameterAt(i, bad)) << p.key << " = " << bad;
          EXPECT_EQ(e->parameterAt(i), before) << p.key;
        }
        EXPECT_TRUE(e->setParameterAt(i, p.max_value)) << p.key;
        EXPECT_EQ(e->parameterAt(i), p.max_value) << p.key;
        EXPECT_TRUE(e->setParameterAt(i, p.default_value)) << p.key;
        EXPECT_EQ(e->pinnedAt(i), p.adaptive) << p.key;  // an explicit value pins an adaptive key
        e->releaseParameterAt(i);
        EXPECT_FALSE(e->pinnedAt(i)) << p.key;
      }
      EXPECT_FALSE(e->setParameterAt(schema.size(), schema.front().default_value));
      e->releaseParameterAt(schema.size());  // ignored
      EXPECT_TRUE(std::isnan(e->parameterAt(schema.size())));
      e->releaseAll();
      count = guard.count();
    }
    EXPECT_EQ(count, 0) << "allocations";
    // The key-based setter (control side) names what it refuses.
    try {
      e->setParameter(schema.front().key, std::nan(""));
      ADD_FAILURE() << "NaN accepted";
    } catch (const std::invalid_argument& ex) {
      EXPECT_NE(std::string(ex.what()).find(schema.front().key), std::string::npos) << ex.what();
    }
    EXPECT_THROW(e->setParameter("no-such-key", 1.0), std::invalid_argument);
    EXPECT_EQ(e->parameterIndex("no-such-key"), -1);
    EXPECT_EQ(e->parameterIndex(schema.back().key), static_cast<int>(schema.size() - 1));
  }
}

TEST(EstimatorPresets, BuiltinsApplyAndRoundTripThroughJson) {
  const auto presets = hc::estimatorPresets(model(), 1000.0);
  ASSERT_EQ(presets.size(), hc::estimatorPresetNames().size());
  const hc::EstimatorPreset paper = hc::builtinPreset("paper", model(), 1000.0);
  auto e = hc::makeEstimator("nmkf", model(), 1000.0);
  hc::applyPreset(*e, paper);
  EXPECT_DOUBLE_EQ(e->parameter("sigma_q"), 0.1);
  const hc::EstimatorPreset dev = hc::builtinPreset("device-default", model(), 1000.0);
  hc::applyPreset(*e, dev);
  EXPECT_DOUBLE_EQ(e->parameter("sigma_q"),
                   hc::makeEstimator("nmkf", model(), 1000.0)->parameter("sigma_q"));
  for (const std::string& n : hc::estimatorNames())
    EXPECT_TRUE(dev.values.count(n)) << n;

  const std::string text = hc::presetToJson(paper);
  const hc::EstimatorPreset back = hc::presetFromJson(text, "mem");
  EXPECT_EQ(back.name, paper.name);
  EXPECT_EQ(back.values, paper.values);
  const std::string path = std::string(HAPTICON_TEST_BINARY_DIR) + "/est_preset_test.json";
  hc::savePreset(dev, path);
  EXPECT_EQ(hc::loadPreset(path).values, dev.values);

  EXPECT_THROW(hc::builtinPreset("nope", model(), 1000.0), std::invalid_argument);
  try {
    hc::presetFromJson(
        R"({"format":"hapticon-estimator-preset","version":1,"estimators":{"nmkf":{"sigma_q":"x"}}})",
        "f.json");
    FAIL();
  } catch (const hc::PresetError& ex) {
    EXPECT_NE(std::string(ex.what()).find("f.json: /estimators/nmkf/sigma_q"), std::string::npos)
        << ex.what();
  }
  EXPECT_THROW(hc::presetFromJson("{", "g.json"), hc::PresetError);
  hc::EstimatorPreset bad;
  bad.values["nmkf"]["sigma_q"] = -1.0;
  EXPECT_THROW(hc::applyPreset(*e, bad), std::invalid_argument);
}

}  // namespace
