// SPDX-License-Identifier: MIT
// The divergence guard (docs/estimators.md, "Divergence guard"): a finite runaway restarts the
// filter from the measurement, is counted with its reason, marks the step invalid, and the
// filter recovers; well-tuned runs on every built-in scenario never trip it; each bound trips
// for its own reason on a synthetic input.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "hapticon/core/estimation/estimator.hpp"
#include "hapticon/core/estimation/estimator_presets.hpp"
#include "hapticon/core/model/device_model.hpp"
#include "hapticon/core/simulation/plant_simulator.hpp"
#include "hapticon/core/simulation/simulation.hpp"

namespace hc = hapticon::core;

namespace {

const hc::DeviceModel& model() {
  static const hc::DeviceModel m = hc::referenceDevice();
  return m;
}

std::vector<hc::EstimatorInput> simulate(const std::string& scenario, double seconds,
                                         std::uint64_t seed) {
  hc::SimulationSettings s;
  s.scenario = scenario;
  s.duration_s = seconds;
  s.seed = seed;
  std::vector<hc::EstimatorInput> in;
  const hc::SimulationResult r = hc::runSimulation(model(), s, [&](const hc::SimulationRow& row) {
    hc::EstimatorInput i;
    i.t = row.t;
    i.q_meas = row.qm;
    i.tau_m = row.tau;
    in.push_back(i);
  });
  EXPECT_EQ(r.status, hc::KinStatus::Ok);
  return in;
}

bool finite(const hc::EstimatorOutput& o) {
  return o.q.allFinite() && o.qd.allFinite() && o.qdd.allFinite() && o.tau_ext.allFinite();
}

// The paper's tuning as printed (tau_ext constant) on the paper scenario runs away (q of 1e100
// and more without the guard). With it: restarts, each counted, marked invalid and at rest at
// the measurement, and valid estimates again on the next sample.
TEST(DivergenceGuard, PapersConstantTauExtRestartsCountsAndRecovers) {
  const auto in = simulate("paper", 4.0, 1);
  auto e = hc::makeEstimator("nmkf", model(), 1000.0);
  e->setParameter("sigma_q", 0.1);
  e->setParameter("torque_noise", std::sqrt(1e-4 * 1e-3));
  e->setParameter("tau_ext_rw", 1e-9);
  hc::EstimatorOutput out;
  std::uint32_t seen = 0;
  std::size_t valid = 0, recovered = 0;
  bool after_restart = false;
  for (std::size_t k = 0; k < in.size(); ++k) {
    e->step(in[k], out);
    ASSERT_TRUE(finite(out)) << "sample " << k;
    // A runaway never gets near the old 1e100: the bounds stop it at the device's scale.
    ASSERT_LT(out.qd.cwiseAbs().maxCoeff(), 300.0 + 1e-9) << "sample " << k;
    ASSERT_LT((out.q - in[k].q_meas).cwiseAbs().maxCoeff(), 3.2) << "sample " << k;
    if (after_restart && out.valid) ++recovered;
    after_restart = out.restarted;
    if (out.restarted) {
      ++seen;
      EXPECT_FALSE(out.valid);
      EXPECT_NE(out.last_restart, hc::RestartReason::None);
      EXPECT_EQ(out.q, in[k].q_meas);
      EXPECT_TRUE(out.qd.isZero() && out.qdd.isZero() && out.tau_ext.isZero());
    }
    EXPECT_EQ(out.restarts, seen);
    valid += out.valid ? 1 : 0;
  }
  EXPECT_GE(seen, 2u);
  EXPECT_EQ(recovered, seen);  // valid again on the sample after every restart
  EXPECT_GT(double(valid), 0.98 * double(in.size()));
  // reset() restarts the estimate but not the count.
  e->reset(in.front().q_meas);
  e->step(in.front(), out);
  EXPECT_EQ(out.restarts, seen);
  EXPECT_FALSE(out.restarted);
}

// The tuning rule's choice on every built-in scenario, every estimator: no restart at all.
TEST(DivergenceGuard, NeverTripsOnTheBuiltinScenariosWithTheTuningRule) {
  for (const std::string& scenario : hc::scenarioNames()) {
    const auto in = simulate(scenario, 3.0, 2);
    const std::string preset = hc::tuningForScenario(scenario);
    for (const std::string& name : hc::estimatorNames()) {
      auto e = hc::makeEstimator(name, model(), 1000.0);
      if (!preset.empty()) hc::applyPreset(*e, hc::builtinPreset(preset, model(), 1000.0));
      hc::EstimatorOutput out;
      for (const hc::EstimatorInput& i : in)
        e->step(i, out);
      EXPECT_EQ(out.restarts, 0u) << name << " on " << scenario << ": last "
                                  << hc::toString(out.last_restart);
    }
  }
}

// NIS far beyond its bounds (a filter 1e5 times over-confident) for 200 valid samples in a row.
TEST(DivergenceGuard, AnInnovationRunRestartsAfterItsLength) {
  auto e = hc::makeEstimator("ti-kf", model(), 1000.0);
  e->setParameter("sigma_q", 1e-8);
  hc::EstimatorInput in;
  in.q_meas.setConstant(0.2);
  hc::EstimatorOutput out;
  int first = -1;
  std::uint64_t lcg = 1;  // independent +-0.5 mrad per joint and sample: white, not trackable
  for (int k = 0; k < 1000 && first < 0; ++k) {
    in.t = k * 1e-3;
    for (int j = 0; j < hc::kAllJoints; ++j) {
      lcg = lcg * 6364136223846793005ull + 1442695040888963407ull;
      in.q_meas(j) = 0.2 + 1e-3 * (double(lcg >> 11) * 0x1.0p-53 - 0.5);
    }
    e->step(in, out);
    ASSERT_TRUE(finite(out));
    if (out.restarted) first = k;
  }
  EXPECT_EQ(out.last_restart, hc::RestartReason::Innovation);
  // Samples 0 and 1 (reset, then the prior's large covariance) are below the bound; from
  // sample 2 on every NIS is above it, so the 200th in a row is sample 201.
  EXPECT_EQ(first, 201);
}

// A reading moving at 400 rad/s (the guard's bound: 300) restarts a differentiator that follows
// it; a q_hat 3 rad from the measurement (beyond any joint's travel) restarts a filter whose
// position is its own.
TEST(DivergenceGuard, SpeedAndPositionBoundsTripForTheirOwnReason) {
  auto fd = hc::makeEstimator("fd-lpf", model(), 1000.0);
  hc::EstimatorInput in;
  hc::EstimatorOutput out;
  for (int k = 0; k < 200 && !out.restarted; ++k) {
    in.q_meas.setConstant(0.4 * k);
    fd->step(in, out);
  }
  EXPECT_TRUE(out.restarted);
  EXPECT_EQ(out.last_restart, hc::RestartReason::Velocity);
  EXPECT_EQ(out.qd, hc::Vec7::Zero());

  auto lv = hc::makeEstimator("levant-tanh", model(), 1000.0);
  in.q_meas.setConstant(0.1);
  for (int k = 0; k < 10; ++k)
    lv->step(in, out);
  ASSERT_EQ(out.restarts, 0u);
  in.q_meas(4) = 3.3;  // the wrist's travel is pi
  lv->step(in, out);   // levant-tanh's estimate at t_k is from the samples before it
  EXPECT_TRUE(out.restarted);
  EXPECT_EQ(out.last_restart, hc::RestartReason::Position);
  EXPECT_EQ(out.q, in.q_meas);
  lv->step(in, out);
  EXPECT_TRUE(out.valid);
}

TEST(DivergenceGuard, ReasonsHaveNames) {
  EXPECT_STREQ(hc::toString(hc::RestartReason::None), "none");
  EXPECT_STREQ(hc::toString(hc::RestartReason::ExternalTorque), "external-torque");
  EXPECT_STREQ(hc::toString(hc::RestartReason::Innovation), "innovation");
}

}  // namespace
