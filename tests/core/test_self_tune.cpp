// SPDX-License-Identifier: MIT
// Self-tuning of the Kalman filters (core/src/estimation/self_tune*.cpp): pinning, hold, the
// synchronous and asynchronous hand-over giving the same estimates, no allocation per step, the
// measurement noise found from the data, and the acceleration error against the truth-tuned
// optimum.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <span>
#include <string>
#include <vector>

#include "alloc_guard.hpp"
#include "estimator_test_signals.hpp"
#include "hapticon/core/estimation/autotune.hpp"
#include "hapticon/core/estimation/estimator.hpp"
#include "hapticon/core/estimation/offline_tune.hpp"
#include "hapticon/core/estimation/self_tune_evaluation.hpp"
#include "hapticon/core/model/device_model.hpp"
#include "hapticon/core/simulation/simulation.hpp"

namespace hc = hapticon::core;
namespace ht = hapticon::test;

namespace {

const hc::DeviceModel& model() {
  static const hc::DeviceModel m;
  return m;
}

// 9 s of the test plant at 1 kHz with white measurement noise `sigma` and a smooth external
// torque, generated apart from the estimators.
std::vector<ht::TruthSample> plant(double sigma, double seconds = 9.0) {
  hc::Vec6 q0;
  q0 << 0.1, 0.1, 0.1, 0.0, 0.0, 0.0;
  return ht::simulatePlant(
      model(), seconds, 1000.0, sigma, 7,
      [](double t) {
        hc::Vec6 tau;
        for (int j = 0; j < 6; ++j)
          tau(j) = (j < 3 ? 0.3 : 0.01) * std::sin(2.0 * 3.14159265358979 * (0.4 + 0.1 * j) * t);
        return tau;
      },
      q0);
}

std::vector<hc::EstimatorOutput> runAll(hc::Estimator& e, const std::vector<ht::TruthSample>& d,
                                        bool drive_async = false) {
  std::vector<hc::EstimatorOutput> out(d.size());
  for (std::size_t k = 0; k < d.size(); ++k) {
    e.step(d[k].in, out[k]);
    if (drive_async) e.runPendingTune();  // a prompt tuning thread
  }
  return out;
}

}  // namespace

TEST(SelfTune, KalmanFiltersSupportItAndOthersDoNot) {
  for (const std::string& n : hc::estimatorNames()) {
    auto e = hc::makeEstimator(n, model(), 1000.0);
    const bool kf = n == "nmkf" || n == "ekf" || n == "ti-kf" || n == "kf-pll";
    EXPECT_EQ(e->selfTuneStatus().supported, kf) << n;
    EXPECT_EQ(hc::hasParameter(*e, "adapt"), kf) << n;
    if (kf) {
      EXPECT_DOUBLE_EQ(e->parameter("adapt"), 1.0) << n << ": on by default";
      EXPECT_EQ(hc::makeFixedEstimator(n, model(), 1000.0)->parameter("adapt"), 0.0) << n;
      bool any_adaptive = false;
      for (const hc::ParameterInfo& p : e->parameters())
        any_adaptive = any_adaptive || p.adaptive;
      EXPECT_TRUE(any_adaptive) << n;
    }
  }
}

TEST(SelfTune, FindsTheMeasurementNoiseAndLeavesPinnedKeysAlone) {
  const double sigma = 0.02;  // far above the encoder's default (about 4e-4 rad)
  const auto data = plant(sigma);
  auto e = hc::makeEstimator("nmkf", model(), 1000.0);
  const double rw0 = 0.5;
  e->setParameter("tau_ext_rw", rw0);
  EXPECT_TRUE(e->pinned("tau_ext_rw"));
  EXPECT_FALSE(e->pinned("sigma_q"));
  runAll(*e, data);
  const hc::SelfTuneStatus st = e->selfTuneStatus();
  // Windows close with the samples at 1.999, 3.999, 5.999, 7.999 s; results are used 1 s later:
  // at 2.999, 4.999, 6.999 and 8.999 s, the last sample.
  EXPECT_EQ(st.tunes, 4u);
  EXPECT_EQ(st.late, 0u);
  EXPECT_NEAR(st.last_tune_t, 8.999, 1e-9);
  EXPECT_NEAR(e->parameter("sigma_q"), sigma, 0.25 * sigma);
  EXPECT_EQ(e->parameter("tau_ext_rw"), rw0) << "pinned by setParameter";
  e->releaseParameter("tau_ext_rw");
  EXPECT_FALSE(e->pinned("tau_ext_rw"));
  // Time restarts at 0 with a window half full: it closes at 0.999 s and its result, with
  // tau_ext_rw free, is used at 1.999 s.
  runAll(*e, plant(sigma, 4.5));
  EXPECT_NE(e->parameter("tau_ext_rw"), rw0) << "released: adapted again";
  EXPECT_THROW(e->releaseParameter("no_such_key"), std::invalid_argument);
}

// Offline, the first search on a whole short recording (core::tuneOn): the same measurement
// noise the online windows find, applied without pinning, pinned keys kept; refused without
// self-tuning, with adapt = 0 or with less than kMinTuneSeconds of samples.
TEST(SelfTune, OfflineTuneOnAShortRecordingFindsTheNoiseWithoutPinning) {
  const double sigma = 0.02;
  const auto data = plant(sigma, 2.5);
  std::vector<hc::EstimatorInput> in;
  for (const ht::TruthSample& d : data)
    in.push_back(d.in);
  auto e = hc::makeEstimator("nmkf", model(), 1000.0);
  const double rw0 = 0.5;
  e->setParameter("tau_ext_rw", rw0);
  ASSERT_TRUE(hc::tuneOn(*e, in));
  EXPECT_NEAR(e->parameter("sigma_q"), sigma, 0.25 * sigma);
  EXPECT_FALSE(e->pinned("sigma_q")) << "adapted, not pinned";
  EXPECT_EQ(e->parameter("tau_ext_rw"), rw0) << "pinned keys are kept";
  EXPECT_EQ(e->selfTuneStatus().tunes, 1u);

  const std::span<const hc::EstimatorInput> all(in);
  auto short_one = hc::makeEstimator("nmkf", model(), 1000.0);
  EXPECT_FALSE(hc::tuneOn(*short_one, all.first(std::size_t(0.9 * 1000.0))));
  EXPECT_EQ(short_one->parameter("sigma_q"),
            hc::makeEstimator("nmkf", model(), 1000.0)->parameter("sigma_q"));
  auto frozen = hc::makeEstimator("nmkf", model(), 1000.0);
  frozen->setParameter("adapt", 0.0);
  EXPECT_FALSE(hc::tuneOn(*frozen, in));
  auto fd = hc::makeEstimator("fd-lpf", model(), 1000.0);
  EXPECT_FALSE(hc::tuneOn(*fd, in));
}

TEST(SelfTune, HoldAndAdaptZeroKeepTheValues) {
  const auto data = plant(0.02, 6.0);
  for (int mode = 0; mode < 2; ++mode) {
    auto e = hc::makeEstimator("ti-kf", model(), 1000.0);
    const double s0 = e->parameter("sigma_q");
    if (mode == 0) e->holdAdaptation(true);
    if (mode == 1) e->setParameter("adapt", 0.0);
    runAll(*e, data);
    EXPECT_EQ(e->selfTuneStatus().tunes, 0u) << mode;
    EXPECT_EQ(e->parameter("sigma_q"), s0) << mode;
    EXPECT_EQ(e->selfTuneStatus().held, mode == 0);
    EXPECT_EQ(e->selfTuneStatus().enabled, mode == 0);
  }
}

TEST(SelfTune, AsynchronousHandOverGivesTheSynchronousEstimates) {
  const auto data = plant(0.005, 6.0);
  for (const char* name : {"nmkf", "kf-pll"}) {
    auto sync = hc::makeEstimator(name, model(), 1000.0);
    auto async = hc::makeEstimator(name, model(), 1000.0);
    async->setAsyncTuning(true);
    const auto a = runAll(*sync, data);
    const auto b = runAll(*async, data, true);
    ASSERT_EQ(sync->selfTuneStatus().tunes, 2u) << name;
    EXPECT_EQ(async->selfTuneStatus().tunes, 2u) << name;
    EXPECT_TRUE(async->selfTuneStatus().async);
    for (std::size_t k = 0; k < data.size(); ++k) {
      ASSERT_EQ(a[k].qdd, b[k].qdd) << name << " sample " << k;
      ASSERT_EQ(a[k].qd, b[k].qd) << name << " sample " << k;
    }
  }
}

TEST(SelfTune, ALateSearchIsAppliedWhenReadyAndCounted) {
  const auto data = plant(0.005, 6.0);
  auto e = hc::makeEstimator("ti-kf", model(), 1000.0);
  e->setAsyncTuning(true);
  std::vector<hc::EstimatorOutput> out(data.size());
  const std::size_t ready_at = 3500;  // the first window's result was due at 3.0 s
  for (std::size_t k = 0; k < data.size(); ++k) {
    e->step(data[k].in, out[k]);
    if (k == ready_at) {
      EXPECT_TRUE(e->runPendingTune());
    }
  }
  const hc::SelfTuneStatus st = e->selfTuneStatus();
  EXPECT_EQ(st.tunes, 1u);
  EXPECT_EQ(st.late, 1u);
  EXPECT_NEAR(st.last_tune_t, 3.501, 1e-9);
  EXPECT_EQ(st.skipped, 1u) << "the 6 s window found the second search still pending";
}

TEST(SelfTune, AsynchronousStepsNeverAllocate) {
  const auto data = plant(0.005, 3.5);
  for (const char* name : {"nmkf", "ekf", "ti-kf", "kf-pll"}) {
    auto e = hc::makeEstimator(name, model(), 1000.0);
    e->setAsyncTuning(true);
    hc::EstimatorOutput out;
    long allocations = 0;
    for (std::size_t k = 0; k < data.size(); ++k) {
      {
        ht::AllocationGuard guard;
        e->step(data[k].in, out);
        allocations += guard.count();
      }
      e->runPendingTune();  // the search allocates, off the guarded step
    }
    EXPECT_EQ(allocations, 0) << name;
    EXPECT_GT(e->selfTuneStatus().tunes, 0u) << name;
  }
}

TEST(SelfTune, DeterministicAcrossRuns) {
  const auto data = plant(0.01, 5.0);
  auto a = hc::makeEstimator("nmkf", model(), 1000.0);
  auto b = hc::makeEstimator("nmkf", model(), 1000.0);
  const auto oa = runAll(*a, data);
  const auto ob = runAll(*b, data);
  for (std::size_t k = 0; k < data.size(); ++k)
    ASSERT_EQ(oa[k].qdd, ob[k].qdd) << k;
  EXPECT_EQ(a->parameter("tau_ext_rw"), b->parameter("tau_ext_rw"));
}

// The goal on the operator scenario: after the 5 s warm-up, the self-tuning nmkf's acceleration
// error is within 15 % of the best fixed tuning found with the truth.
TEST(SelfTune, OperatorScenarioWithinFifteenPercentOfTheTruthOptimum) {
  hc::SimulationSettings s;
  s.scenario = "operator";
  s.duration_s = 10.0;
  s.seed = 2;
  const hc::SimulatedSamples sim = hc::simulateSamples(model(), s);
  ASSERT_EQ(sim.result.status, hc::KinStatus::Ok);
  const std::vector<hc::EstimatorInput>& in = sim.in;
  const hc::EvaluationTruth& truth = sim.truth;
  hc::SelfTuneEvaluationOptions o;
  o.estimator = "nmkf";
  o.truth_grid_points = 5;
  o.truth_refine = 12;
  const hc::SelfTuneEvaluation r = hc::evaluateSelfTune(model(), 1000.0, in, truth, o);
  EXPECT_GT(r.status.tunes, 0u);
  EXPECT_LE(r.ratio, 1.15) << "self-tuning " << r.adaptive.qdd << " vs optimum " << r.optimum.qdd;
  EXPECT_LE(r.optimum.qdd, r.fixed_default.qdd * 1.0001) << "the optimum is at least the default";
  EXPECT_GE(r.warmup_needed_s, 0.0);
  EXPECT_LE(r.warmup_needed_s, 5.0);
  EXPECT_EQ(r.invalid, 0u);
}

// The NIS rescale multiplies all noise intensities by one factor. On `smooth` it carried ti-kf's
// jerk_noise to its minimum, where the next searches' grids were clipped: the self-tuning then
// stayed 1.5x off the optimum. The intensities are kept a decade inside their ranges; that
// leaves the estimates alone, because a Kalman filter's gain depends only on their ratios.
TEST(SelfTune, TheRescaleKeepsTheIntensitiesADecadeInsideTheirRanges) {
  hc::SimulationSettings s;
  s.scenario = "smooth";
  s.duration_s = 5.0;
  const hc::SimulatedSamples sim = hc::simulateSamples(model(), s);
  ASSERT_EQ(sim.result.status, hc::KinStatus::Ok);
  auto e = hc::makeEstimator("ti-kf", model(), 1000.0);
  hc::EstimatorOutput out;
  for (const hc::EstimatorInput& in : sim.in)
    e->step(in, out);
  ASSERT_EQ(e->selfTuneStatus().tunes, 2u);
  double jerk_min = 0.0, sigma_max = 0.0;
  for (const hc::ParameterInfo& p : e->parameters()) {
    if (p.key == "jerk_noise") jerk_min = p.min_value;
    if (p.key == "sigma_q") sigma_max = p.max_value;
  }
  EXPECT_GE(e->parameter("jerk_noise"), 10.0 * jerk_min * (1.0 - 1e-12));
  EXPECT_LE(e->parameter("sigma_q"), 0.1 * sigma_max * (1.0 + 1e-12));
  EXPECT_LT(e->parameter("jerk_noise") / e->parameter("sigma_q"), 1e6) << "a slow filter";

  // The premise: the same ratios, ten times the intensities, give the same estimates once the
  // initial covariance (not scaled with them) is forgotten.
  auto a = hc::makeFixedEstimator("ti-kf", model(), 1000.0);
  auto b = hc::makeFixedEstimator("ti-kf", model(), 1000.0);
  a->setParameter("sigma_q", 1e-5);
  a->setParameter("jerk_noise", 20.0);
  b->setParameter("sigma_q", 1e-4);
  b->setParameter("jerk_noise", 200.0);
  hc::EstimatorOutput oa, ob;
  double worst = 0.0, scale = 0.0;
  for (std::size_t k = 0; k < sim.in.size(); ++k) {
    a->step(sim.in[k], oa);
    b->step(sim.in[k], ob);
    if (k < 2000) continue;
    worst = std::max(worst, (oa.qdd - ob.qdd).head<6>().cwiseAbs().maxCoeff());
    scale = std::max(scale, oa.qdd.head<6>().cwiseAbs().maxCoeff());
  }
  EXPECT_LE(worst, 1e-6 * scale);
}

// Under heavy white noise (`noisy`, the paper's 0.1 rad on hand motion, a seed no one tuned
// for), ti-kf and kf-pll predict 0.2 and 0.4 s ahead: with 2-5 ms (ti-kf) and 50-100 ms
// (kf-pll) they were 1.30x and 1.38x off the optimum on this recording. nmkf uses its filtered
// positions and chooses both process noises by the likelihood (1.33x off at 20 s without).
TEST(SelfTune, UnderHeavyWhiteNoiseTheKalmanFiltersWithinFifteenPercentOfTheTruthOptimum) {
  hc::SimulationSettings s;
  s.scenario = "noisy";
  s.duration_s = 12.0;
  s.seed = 2;
  const hc::SimulatedSamples sim = hc::simulateSamples(model(), s);
  ASSERT_EQ(sim.result.status, hc::KinStatus::Ok);
  for (const char* name : {"ti-kf", "kf-pll", "nmkf"}) {
    hc::SelfTuneEvaluationOptions o;
    o.estimator = name;
    o.truth_grid_points = 5;
    o.truth_refine = 12;
    const hc::SelfTuneEvaluation r = hc::evaluateSelfTune(model(), 1000.0, sim.in, sim.truth, o);
    EXPECT_LE(r.ratio, 1.15) << name << ": self-tuning " << r.adaptive.qdd << " vs optimum "
                             << r.optimum.qdd;
  }
}

// The self-tuning kf-pll against its truth optimum on one simulated scenario.
hc::SelfTuneEvaluation kfPllAgainstOptimum(const char* scenario, double duration_s, double rate_hz,
                                           std::uint64_t seed) {
  hc::SimulationSettings s;
  s.scenario = scenario;
  s.duration_s = duration_s;
  s.rate_hz = rate_hz;
  s.seed = seed;
  const hc::SimulatedSamples sim = hc::simulateSamples(model(), s);
  EXPECT_EQ(sim.result.status, hc::KinStatus::Ok);
  hc::SelfTuneEvaluationOptions o;
  o.estimator = "kf-pll";
  o.truth_grid_points = 5;
  o.truth_refine = 12;
  return hc::evaluateSelfTune(model(), rate_hz, sim.in, sim.truth, o);
}

// kf-pll scores its q̈ against the central second difference of the measurements at 10 and
// 20 ms. Predicting 50-100 ms ahead, as before, the taps of `impacts` made any acceleration
// predict worse than none: the search put omega_n at its minimum, 4.7x off the optimum.
TEST(SelfTune, KfPllOnImpactsWithinFifteenPercentOfTheTruthOptimum) {
  const hc::SelfTuneEvaluation r = kfPllAgainstOptimum("impacts", 12.0, 1000.0, 2);
  EXPECT_GT(r.status.tunes, 0u);
  EXPECT_LE(r.ratio, 1.15) << "self-tuning " << r.adaptive.qdd << " vs optimum " << r.optimum.qdd;
}

// That score favours a slow PLL on a window without acceleration; on `static` at 4 kHz it put
// omega_n at its minimum (1 rad/s), and the acceleration the previous tuning left decayed over
// seconds (1.21x). omega_n is kept half a decade above its minimum.
TEST(SelfTune, KfPllAtRestKeepsOmegaNAboveItsMinimum) {
  const hc::SelfTuneEvaluation r = kfPllAgainstOptimum("static", 10.0, 4000.0, 1);
  EXPECT_GT(r.status.tunes, 0u);
  EXPECT_LE(r.ratio, 1.15) << "self-tuning " << r.adaptive.qdd << " vs optimum " << r.optimum.qdd;
}

namespace {

// A fixed nmkf at `values` over `sim`, scored from `first` on, computed here apart from
// truthTune: the invalid outputs and the mean over joints 1-6 of the per-joint q̈ RMSE.
struct DirectScore {
  std::size_t invalid = 0, scored = 0;
  double rmse_qdd = 0.0;
};
DirectScore scoreFixedNmkf(const hc::SimulatedSamples& sim,
                           const std::map<std::string, double>& values, std::size_t first) {
  auto e = hc::makeFixedEstimator("nmkf", model(), 1000.0);
  for (const auto& [k, v] : values)
    e->setParameter(k, v);
  e->reset(sim.in.front().q_meas);
  DirectScore d;
  hc::Vec6 sq = hc::Vec6::Zero();
  hc::EstimatorOutput out;
  for (std::size_t k = 0; k < sim.in.size(); ++k) {
    e->step(sim.in[k], out);
    if (k < first) continue;
    ++d.scored;
    if (!out.valid) ++d.invalid;
    for (int j = 0; j < 6; ++j)
      sq(j) += std::pow(out.qdd(j) - sim.truth.qdd[k](j), 2);
  }
  for (int j = 0; j < 6; ++j)
    d.rmse_qdd += std::sqrt(sq(j) / double(d.scored)) / 6.0;
  return d;
}

}  // namespace

// Under the paper's 0.1 rad noise an nmkf at the encoder-level sigma_q is restarted by the
// divergence guard about every other sample, and each restart outputs q̈ = 0: on `noisy` that
// scored better (4.38 rad/s²) than any consistent filter, and was the "optimum" the self-tuning
// was measured against. A tuning with more than 1 % invalid outputs is not a candidate.
TEST(TruthTune, ATuningTheGuardRestartsIsNotACandidate) {
  hc::SimulationSettings s;
  s.scenario = "noisy";
  s.duration_s = 4.0;
  const hc::SimulatedSamples sim = hc::simulateSamples(model(), s);
  ASSERT_EQ(sim.result.status, hc::KinStatus::Ok);
  const std::size_t first = 1000;  // truthTune's default warm-up of 1 s at 1 kHz
  // The premise: the description's tuning is invalid for far more than 1 % of the samples.
  const DirectScore defaults = scoreFixedNmkf(sim, {}, first);
  EXPECT_GT(defaults.invalid * 10, defaults.scored) << defaults.invalid << " invalid";

  hc::TruthTuneOptions o;
  o.grid_points = 3;
  o.max_refine_evaluations = 0;
  // Around the defaults (sigma_q at the encoder's 4.2e-4 rad) every point is restarted.
  const hc::TruthTuneResult near = hc::truthTune(model(), 1000.0, sim.in, sim.truth, o);
  EXPECT_FALSE(near.best.feasible());
  for (const hc::TruthTunePoint& p : near.trace) {
    EXPECT_FALSE(p.feasible());
    EXPECT_EQ(p.scored, defaults.scored);
  }
  const DirectScore at_best = scoreFixedNmkf(sim, near.best.parameters, first);
  EXPECT_EQ(near.best.invalid, at_best.invalid);

  // At the noise's sigma_q the search finds consistent filters; the best is one of them, and
  // its score is the direct one.
  o.start["sigma_q"] = 0.1;
  o.start["tau_ext_rw"] = 1e-4;
  const hc::TruthTuneResult far = hc::truthTune(model(), 1000.0, sim.in, sim.truth, o);
  ASSERT_TRUE(far.best.feasible());
  std::map<std::string, double> values = far.best.parameters;
  values["sigma_q"] = 0.1;
  const DirectScore d = scoreFixedNmkf(sim, values, first);
  EXPECT_LE(d.invalid * 100, d.scored);
  EXPECT_EQ(far.best.invalid, d.invalid);
  EXPECT_NEAR(far.best.rmse_qdd, d.rmse_qdd, 1e-9 * d.rmse_qdd);
  for (const hc::TruthTunePoint& p : far.trace) {
    if (p.feasible()) {
      EXPECT_GE(p.rmse_qdd, far.best.rmse_qdd);
    }
  }
}

// Under a white noise well above the description's, the self-tuning nmkf evaluates its model at
// its filtered positions: at the measured ones the noise enters q̈ through G(q), B(q), tau_s(q)
// unfiltered. On encoder-level noise it keeps the measured ones, and a pinned value stays.
TEST(SelfTune, NmkfUnderHeavyWhiteNoiseUsesItsFilteredPositions) {
  const std::vector<ht::TruthSample> noisy = plant(0.1, 4.0);
  const std::vector<ht::TruthSample> clean = plant(0.0, 4.0);
  auto heavy = hc::makeEstimator("nmkf", model(), 1000.0);
  auto quiet = hc::makeEstimator("nmkf", model(), 1000.0);
  auto pinned = hc::makeEstimator("nmkf", model(), 1000.0);
  EXPECT_EQ(heavy->parameter("filtered_positions"), 0.0);
  pinned->setParameter("filtered_positions", 0.0);
  runAll(*heavy, noisy);
  runAll(*quiet, clean);
  runAll(*pinned, noisy);
  ASSERT_GT(heavy->selfTuneStatus().tunes, 0u);
  ASSERT_GT(quiet->selfTuneStatus().tunes, 0u);
  EXPECT_EQ(heavy->parameter("filtered_positions"), 1.0);
  EXPECT_EQ(quiet->parameter("filtered_positions"), 0.0);
  EXPECT_EQ(pinned->parameter("filtered_positions"), 0.0);
  // When the noise is gone, the measured positions again (time goes back: a new recording).
  runAll(*heavy, clean);
  EXPECT_EQ(heavy->parameter("filtered_positions"), 0.0);
}

// The innovation likelihood by the same rule: a restart reports a zero innovation, so a tuning
// the guard restarts every other sample hid its largest innovations and won (on `paper` the
// self-tuning's search chose tau_ext_rw = 1000 that way). More than 1 % invalid is -inf.
TEST(Autotune, TheLikelihoodOfATuningTheGuardRestartsIsMinusInfinity) {
  hc::SimulationSettings s;
  s.scenario = "noisy";
  s.duration_s = 2.0;
  const hc::SimulatedSamples sim = hc::simulateSamples(model(), s);
  ASSERT_EQ(sim.result.status, hc::KinStatus::Ok);
  const std::size_t warmup = 500;
  const DirectScore restarted = scoreFixedNmkf(sim, {}, warmup);
  ASSERT_GT(restarted.invalid * 100, restarted.scored);  // the premise, counted directly
  auto e = hc::makeFixedEstimator("nmkf", model(), 1000.0);
  EXPECT_EQ(hc::innovationLogLikelihood(*e, sim.in, warmup), -HUGE_VAL);
  const std::map<std::string, double> consistent{{"sigma_q", 0.1}, {"tau_ext_rw", 1e-4}};
  const DirectScore valid = scoreFixedNmkf(sim, consistent, warmup);
  ASSERT_LE(valid.invalid * 100, valid.scored);
  for (const auto& [k, v] : consistent)
    e->setParameter(k, v);
  EXPECT_TRUE(std::isfinite(hc::innovationLogLikelihood(*e, sim.in, warmup)));
}
