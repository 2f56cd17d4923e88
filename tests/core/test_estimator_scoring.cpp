// SPDX-License-Identifier: MIT
// Scoring functions against hand-computed cases and tables; auto-tune on synthetic data with a
// known measurement noise and on the operator scenario, against the truth-based optimum.

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "estimator_test_signals.hpp"
#include "hapticon/core/estimation/autotune.hpp"
#include "hapticon/core/estimation/estimator_evaluation.hpp"
#include "hapticon/core/estimation/estimator_scoring.hpp"
#include "hapticon/core/simulation/simulation.hpp"

namespace hc = hapticon::core;

namespace {

TEST(Statistics, NormalAndChiSquareQuantilesMatchTables) {
  EXPECT_NEAR(hc::normalQuantile(0.975), 1.959963984540054, 1e-12);
  EXPECT_NEAR(hc::normalQuantile(0.5), 0.0, 1e-14);
  EXPECT_NEAR(hc::normalQuantile(0.001), -3.090232306167813, 1e-10);
  // Tabulated chi-square quantiles.
  EXPECT_NEAR(hc::chiSquareQuantile(0.975, 6), 14.449375, 1e-5);
  EXPECT_NEAR(hc::chiSquareQuantile(0.025, 6), 1.237344, 1e-5);
  EXPECT_NEAR(hc::chiSquareQuantile(0.95, 1), 3.841459, 1e-5);
  EXPECT_NEAR(hc::chiSquareQuantile(0.975, 100), 129.561197, 1e-4);
  EXPECT_NEAR(hc::chiSquareQuantile(0.025, 100), 74.221927, 1e-4);
  // Large dof: Wilson-Hilferty is already within 1e-4 relative.
  const double k = 60000.0, z = 1.959963984540054, h = 2.0 / (9.0 * k);
  EXPECT_NEAR(hc::chiSquareQuantile(0.975, k), k * std::pow(1 - h + z * std::sqrt(h), 3), 1e-4 * k);
  EXPECT_NEAR(hc::regularizedGammaP(1.0, 2.0), 1.0 - std::exp(-2.0), 1e-14);
  EXPECT_THROW(hc::chiSquareQuantile(1.0, 6), std::invalid_argument);
}

TEST(Scoring, LagOfAShiftedSignalIsRecovered) {
  const double dt = 1e-3;
  const int n = 5000;
  for (double shift : {7.0, -12.0, 3.4, 0.0}) {
    std::vector<double> truth(n), est(n);
    for (int k = 0; k < n; ++k) {
      const double t = k * dt;
      // Band-limited, aperiodic within the window.
      auto f = [](double x) {
        return std::sin(2 * hc::kPi * 2.1 * x) + 0.5 * std::sin(2 * hc::kPi * 5.3 * x + 1);
      };
      truth[std::size_t(k)] = f(t);
      est[std::size_t(k)] = f(t - shift * dt);
    }
    const double lag = hc::lagByCrossCorrelation(est, truth, dt, 0.05, 1000);
    const bool whole = std::floor(shift) == shift;
    // Whole-sample shifts: the peak sample exactly, the parabola moves it by round-off only.
    EXPECT_NEAR(lag, shift * dt, (whole ? 0.02 : 0.05) * dt) << shift;
    if (whole) {
      EXPECT_EQ(std::lround(lag / dt), std::lround(shift));
    }
  }
}

TEST(Scoring, RmseAndMaxErrorByHand) {
  const std::vector<double> truth{0, 0, 1, 2, 3, 4};
  const std::vector<double> est{9, 9, 2, 2, 1, 4};  // first two are warm-up
  const hc::SignalScore s = hc::scoreSignal(est, truth, 0.01, 2);
  EXPECT_EQ(s.samples, 4u);
  EXPECT_NEAR(s.rmse, std::sqrt((1.0 + 0.0 + 4.0 + 0.0) / 4.0), 1e-15);
  EXPECT_DOUBLE_EQ(s.max_abs, 2.0);
  EXPECT_THROW(hc::scoreSignal(std::vector<double>{1.0}, truth, 0.01, 0), std::invalid_argument);
}

TEST(Scoring, NisOfConsistentFilterIsInsideBounds) {
  std::mt19937_64 rng(3);
  std::normal_distribution<double> n(0.0, 1.0);
  std::vector<double> nis(20000);
  for (double& v : nis) {
    v = 0;
    for (int j = 0; j < 6; ++j)
      v += std::pow(n(rng), 2);
  }
  const hc::NisStats s = hc::nisStatistics(nis, 6);
  EXPECT_NEAR(s.mean, 6.0, 0.1);
  EXPECT_TRUE(s.consistent()) << s.lo << " " << s.mean << " " << s.hi;
  // Bounds: chi²(6N) quantiles / N, about 6 +- 1.96 sqrt(12/N).
  EXPECT_NEAR(s.hi - 6.0, 1.96 * std::sqrt(12.0 / 20000), 2e-3);
  EXPECT_NEAR(6.0 - s.lo, 1.96 * std::sqrt(12.0 / 20000), 2e-3);
  for (double& v : nis)
    v *= 2.0;  // a filter that underestimates S by 2
  EXPECT_FALSE(hc::nisStatistics(nis, 6).consistent());
}

TEST(Scoring, WhitenessSeparatesWhiteFromCorrelated) {
  std::mt19937_64 rng(4);
  std::normal_distribution<double> n(0.0, 1.0);
  std::vector<double> white(10000), ar(10000);
  double a = 0;
  for (std::size_t k = 0; k < white.size(); ++k) {
    white[k] = n(rng);
    a = 0.9 * a + n(rng);
    ar[k] = a;
  }
  const hc::Whiteness w = hc::innovationWhiteness(white, 20);
  EXPECT_NEAR(w.bound, 1.96 / 100.0, 1e-12);
  EXPECT_LE(w.fraction_outside, 0.2);
  const hc::Whiteness c = hc::innovationWhiteness(ar, 20);
  EXPECT_NEAR(c.rho[0], 0.9, 0.02);
  EXPECT_NEAR(c.rho[1], 0.81, 0.03);
  EXPECT_DOUBLE_EQ(c.fraction_outside, 1.0);
}

std::vector<hc::EstimatorInput> plantInputs(double sigma, unsigned seed) {
  hc::Vec6 q0;
  q0 << 0.3, 0.2, 0.25, 0.1, -0.2, 0.15;
  auto tau = [](double t) {
    hc::Vec6 v;
    for (int j = 0; j < 6; ++j)
      v(j) = (j < 3 ? 0.05 : 0.005) * std::sin(2 * hc::kPi * 1.1 * t + j);
    return v;
  };
  const auto data =
      hapticon::test::simulatePlant(hc::referenceDevice(), 3.0, 1000.0, sigma, seed, tau, q0);
  std::vector<hc::EstimatorInput> in;
  for (const auto& s : data)
    in.push_back(s.in);
  return in;
}

// Plant with a known white Gaussian encoder noise and an unknown external torque: the innovation
// likelihood is the right criterion here and recovers sigma.
TEST(Autotune, LikelihoodRecoversTheMeasurementNoise) {
  const double sigma = 2e-4;
  const auto in = plantInputs(sigma, 21);
  hc::AutotuneOptions opt;
  opt.criterion = hc::AutotuneCriterion::InnovationLikelihood;
  opt.grid_points = 5;
  opt.max_refine_evaluations = 30;
  std::vector<double> progress;
  opt.progress = [&](double f) { progress.push_back(f); };
  const hc::AutotuneResult r = hc::autotune(hc::referenceDevice(), 1000.0, in, opt);
  EXPECT_FALSE(r.cancelled);
  EXPECT_NEAR(r.parameters.at("sigma_q"), sigma, 0.1 * sigma);
  EXPECT_GE(r.log_likelihood, r.initial_log_likelihood);
  EXPECT_DOUBLE_EQ(r.cost, -r.log_likelihood);
  EXPECT_GT(r.evaluations, 25);
  ASSERT_FALSE(progress.empty());
  EXPECT_DOUBLE_EQ(progress.back(), 1.0);
  for (std::size_t i = 1; i < progress.size(); ++i)
    EXPECT_GE(progress[i], progress[i - 1]);
}

// The default criterion on the same kind of data: the prediction error picks the noise ratios,
// the NIS rescale the scale, which is then the known sigma; and the acceleration RMSE is within
// 20 % of the best found with the truth (truthTune, same search on the RMSE).
TEST(Autotune, PredictionErrorRecoversNoiseAndNearlyTheTruthOptimum) {
  const double sigma = 2e-4;
  const auto data = hapticon::test::simulatePlant(
      hc::referenceDevice(), 3.0, 1000.0, sigma, 23,
      [](double t) {
        hc::Vec6 v;
        for (int j = 0; j < 6; ++j)
          v(j) = (j < 3 ? 0.05 : 0.005) * std::sin(2 * hc::kPi * 1.1 * t + j);
        return v;
      },
      (hc::Vec6() << 0.3, 0.2, 0.25, 0.1, -0.2, 0.15).finished());
  std::vector<hc::EstimatorInput> in;
  hc::EvaluationTruth truth;
  for (const auto& s : data) {
    in.push_back(s.in);
    truth.q.push_back(s.q);
    truth.qd.push_back(s.qd);
    truth.qdd.push_back(s.qdd);
  }
  const hc::DeviceModel m = hc::referenceDevice();
  hc::AutotuneOptions opt;
  opt.grid_points = 5;
  opt.grid_decades = 3.0;
  opt.max_refine_evaluations = 30;
  opt.per_joint = false;  // the same family of filters as the truth search below
  const hc::AutotuneResult r = hc::autotune(m, 1000.0, in, opt);
  ASSERT_FALSE(r.cancelled);
  EXPECT_EQ(r.criterion, hc::AutotuneCriterion::PredictionError);
  EXPECT_LT(r.cost, r.initial_cost);
  ASSERT_EQ(r.prediction_rms.size(), 2u);
  // A prediction cannot beat the independent noise on the predicted measurement.
  EXPECT_GT(r.prediction_rms[0], 0.9 * sigma);
  EXPECT_NEAR(r.parameters.at("sigma_q"), sigma, 0.15 * sigma);
  EXPECT_NEAR(r.nis_mean, 6.0, 0.2);
  EXPECT_NE(r.scale, 1.0);

  hc::TruthTuneOptions topt;
  topt.grid_points = 5;
  topt.grid_decades = 3.0;
  topt.max_refine_evaluations = 30;
  topt.warmup_s = 0.5;
  // The truth search at the auto-tune's sigma (the RMSE depends only on the noise ratios).
  topt.start["sigma_q"] = r.parameters.at("sigma_q");
  const hc::TruthTuneResult t = hc::truthTune(m, 1000.0, in, truth, topt);
  ASSERT_FALSE(t.cancelled);
  auto e = hc::makeEstimator("nmkf", m, 1000.0);
  for (const auto& [k, v] : r.parameters)
    e->setParameter(k, v);
  const hc::EvaluationReport rep = hc::evaluateEstimator(*e, in, &truth, 1000.0, 0.5);
  EXPECT_LE(t.best.rmse_qdd, t.start.rmse_qdd);
  EXPECT_LE(t.best.rmse_qdd, rep.qdd.rmse * (1 + 1e-9));
  EXPECT_LT(rep.qdd.rmse, 1.2 * t.best.rmse_qdd)
      << "auto-tune " << rep.qdd.rmse << " vs truth optimum " << t.best.rmse_qdd;
  EXPECT_LT(rep.qd.rmse, 1.2 * t.best.rmse_qd);
}

// The operator scenario's encoder (19-bit quantisation, smooth accuracy error, no white noise):
// the case where the one-step likelihood lands far from the best tuning and the prediction
// error must not.
TEST(Autotune, OperatorScenarioLandsNearTheTruthOptimum) {
  const hc::DeviceModel m = hc::referenceDevice();
  hc::SimulationSettings s;
  s.scenario = "operator";
  s.duration_s = 3.0;
  s.seed = 5;
  std::vector<hc::EstimatorInput> in;
  hc::EvaluationTruth truth;
  hc::runSimulation(m, s, [&](const hc::SimulationRow& row) {
    hc::EstimatorInput e;
    e.t = row.t;
    e.q_meas = row.qm;
    e.tau_m = row.tau;
    in.push_back(e);
    truth.q.push_back(row.q);
    truth.qd.push_back(row.qd);
    truth.qdd.push_back(row.qdd);
  });
  auto qddRmse = [&](const std::map<std::string, double>& values) {
    auto e = hc::makeEstimator("nmkf", m, 1000.0);
    for (const auto& [k, v] : values)
      e->setParameter(k, v);
    return hc::evaluateEstimator(*e, in, &truth, 1000.0, 1.0).qdd.rmse;
  };
  hc::AutotuneOptions opt;
  opt.grid_points = 3;
  opt.max_refine_evaluations = 12;
  const hc::AutotuneResult r = hc::autotune(m, 1000.0, in, opt);
  hc::TruthTuneOptions topt;
  topt.grid_points = 3;
  topt.max_refine_evaluations = 12;
  const hc::TruthTuneResult t = hc::truthTune(m, 1000.0, in, truth, topt);
  const double autotuned = qddRmse(r.parameters);
  // Per-joint multipliers were chosen (the joints' best intensities differ) and help.
  EXPECT_TRUE(r.parameters.count("tau_ext_rw_j1"));
  hc::AutotuneOptions common = opt;
  common.per_joint = false;
  const hc::AutotuneResult rc = hc::autotune(m, 1000.0, in, common);
  EXPECT_FALSE(rc.parameters.count("tau_ext_rw_j1"));
  EXPECT_LT(autotuned, qddRmse(rc.parameters));
  EXPECT_LT(autotuned, 1.2 * t.best.rmse_qdd)
      << "auto-tune " << autotuned << " vs truth optimum " << t.best.rmse_qdd;
  // The scale the NIS gives is the quantisation's: LSB / sqrt(12) = 3.46e-6 rad, within 50 %.
  const double lsb = 2 * hc::kPi / std::ldexp(1.0, m.encoders.bits_per_turn);
  EXPECT_NEAR(r.parameters.at("sigma_q"), lsb / std::sqrt(12.0), 0.5 * lsb / std::sqrt(12.0));
  // This recording does discriminate: the one-step likelihood lands much further away.
  hc::AutotuneOptions ml = opt;
  ml.criterion = hc::AutotuneCriterion::InnovationLikelihood;
  const hc::AutotuneResult rl = hc::autotune(m, 1000.0, in, ml);
  EXPECT_GT(qddRmse(rl.parameters), 1.5 * t.best.rmse_qdd);
}

// Multiplying every noise intensity of a Kalman filter by one factor leaves its gains, hence its
// estimates, unchanged: what makes the NIS rescale free.
TEST(Autotune, RescaleLeavesTheEstimatesUnchanged) {
  const auto in = plantInputs(1e-4, 24);
  const hc::DeviceModel m = hc::referenceDevice();
  for (const char* name : {"nmkf", "ti-kf", "kf-pll"}) {
    auto a = hc::makeFixedEstimator(name, m, 1000.0);
    auto b = hc::makeFixedEstimator(name, m, 1000.0);
    for (const std::string& k : hc::autotuneScaleKeys(name)) {
      if (b->parameter(k) > 0) b->setParameter(k, 0.01 * b->parameter(k));
    }
    a->reset(in.front().q_meas);
    b->reset(in.front().q_meas);
    hc::EstimatorOutput oa, ob;
    double worst = 0.0;
    for (std::size_t k = 0; k < in.size(); ++k) {
      a->step(in[k], oa);
      b->step(in[k], ob);
      if (k < 500) continue;  // the initial covariances are not scaled
      worst = std::max(worst, (oa.qdd - ob.qdd).head<6>().cwiseAbs().maxCoeff() /
                                  (1e-9 + oa.qdd.head<6>().cwiseAbs().maxCoeff()));
    }
    EXPECT_LT(worst, 1e-3) << name;
  }
}

// tau_ext_rw_j multiplies tau_ext_rw on joint j: all six at m is tau_ext_rw * m, exactly.
TEST(NmkfPerJoint, MultipliersScaleTheRandomWalkOfTheirJoint) {
  const auto in = plantInputs(1e-4, 26);
  const hc::DeviceModel m = hc::referenceDevice();
  auto a = hc::makeFixedEstimator("nmkf", m, 1000.0);
  auto b = hc::makeFixedEstimator("nmkf", m, 1000.0);
  auto c = hc::makeFixedEstimator("nmkf", m, 1000.0);
  a->setParameter("tau_ext_rw", 0.8);
  b->setParameter("tau_ext_rw", 0.2);
  for (int j = 1; j <= 6; ++j)
    b->setParameter("tau_ext_rw_j" + std::to_string(j), 4.0);
  c->setParameter("tau_ext_rw", 0.8);
  c->setParameter("tau_ext_rw_j6", 10.0);
  a->reset(in.front().q_meas);
  b->reset(in.front().q_meas);
  c->reset(in.front().q_meas);
  hc::EstimatorOutput oa, ob, oc;
  double same = 0.0, moved = 0.0;
  for (const hc::EstimatorInput& x : in) {
    a->step(x, oa);
    b->step(x, ob);
    c->step(x, oc);
    same = std::max(same, (oa.qdd - ob.qdd).head<6>().cwiseAbs().maxCoeff());
    moved = std::max(moved, std::abs(oa.qdd(5) - oc.qdd(5)));
  }
  EXPECT_LT(same, 1e-9);
  EXPECT_GT(moved, 1e-3);  // a larger random walk on joint 6 changes its acceleration
  EXPECT_DOUBLE_EQ(a->parameter("tau_ext_rw_j3"), 1.0);
  EXPECT_THROW(a->setParameter("tau_ext_rw_j1", 0.0), std::invalid_argument);
}

// The EKF on the nmkf's model (linearised at the estimate) against the nmkf on a plant with a
// known white encoder noise and an external torque: on this light device the linearisation in
// q and qd changes the estimate by less than 5 %.
TEST(Ekf, TracksLikeTheModelBasedFilterOnThePlant) {
  const hc::DeviceModel m = hc::referenceDevice();
  const auto data = hapticon::test::simulatePlant(
      m, 3.0, 1000.0, 2e-5, 27,
      [](double t) {
        hc::Vec6 v;
        for (int j = 0; j < 6; ++j)
          v(j) = (j < 3 ? 0.05 : 0.005) * std::sin(2 * hc::kPi * 1.3 * t + j);
        return v;
      },
      (hc::Vec6() << 0.3, 0.2, 0.25, 0.1, -0.2, 0.15).finished());
  std::vector<hc::EstimatorInput> in;
  hc::EvaluationTruth truth;
  double rms_qdd = 0.0;
  for (std::size_t k = 0; k < data.size(); ++k) {
    in.push_back(data[k].in);
    truth.q.push_back(data[k].q);
    truth.qd.push_back(data[k].qd);
    truth.qdd.push_back(data[k].qdd);
    if (k >= 1000) rms_qdd += data[k].qdd.head<6>().squaredNorm() / 6.0;
  }
  rms_qdd = std::sqrt(rms_qdd / double(data.size() - 1000));
  auto ekf = hc::makeEstimator("ekf", m, 1000.0);
  auto nmkf = hc::makeEstimator("nmkf", m, 1000.0);
  for (auto* e : {ekf.get(), nmkf.get()}) {
    e->setParameter("sigma_q", 2e-5);
    e->setParameter("tau_ext_rw", 0.05);
  }
  const hc::EvaluationReport re = hc::evaluateEstimator(*ekf, in, &truth, 1000.0, 1.0);
  const hc::EvaluationReport rn = hc::evaluateEstimator(*nmkf, in, &truth, 1000.0, 1.0);
  EXPECT_EQ(re.invalid, 0u);
  EXPECT_LT(re.qdd.rmse, 0.6 * rms_qdd);
  EXPECT_LT(re.qdd.rmse, 1.05 * rn.qdd.rmse);
  EXPECT_LT(rn.qdd.rmse, 1.05 * re.qdd.rmse);
  EXPECT_LT(re.q.rmse, 2e-5);
  EXPECT_TRUE(re.has_nis);
}

TEST(Autotune, TunesEstimatorsWithoutInnovationByPredictionError) {
  const auto in = plantInputs(1e-4, 25);
  hc::AutotuneOptions opt;
  opt.estimator = "fd-lpf";
  opt.grid_points = 4;
  opt.max_refine_evaluations = 10;
  const hc::AutotuneResult r = hc::autotune(hc::referenceDevice(), 1000.0, in, opt);
  EXPECT_LE(r.cost, r.initial_cost);
  EXPECT_TRUE(r.parameters.count("cutoff_hz"));
  EXPECT_TRUE(r.parameters.count("cutoff_acc_hz"));
  EXPECT_DOUBLE_EQ(r.scale, 1.0);
  EXPECT_EQ(r.nis_mean, 0.0);
  // A grid reaching the top of a range (window_s <= 0.2 s: 10^log10(0.2) rounds above it).
  hc::AutotuneOptions w;
  w.estimator = "window";
  w.start["window_s"] = 0.02;
  w.grid_points = 3;
  w.grid_decades = 1.0;
  w.max_refine_evaluations = 4;
  const hc::AutotuneResult rw = hc::autotune(hc::referenceDevice(), 1000.0, in, w);
  EXPECT_LE(rw.parameters.at("window_s"), 0.2);
  EXPECT_LE(rw.cost, rw.initial_cost);
}

TEST(Autotune, CancelStopsEarlyAndValidatesInput) {
  const auto in = plantInputs(1e-4, 22);
  std::atomic<bool> cancel{false};
  hc::AutotuneOptions opt;
  opt.cancel = &cancel;
  int calls = 0;
  opt.progress = [&](double) {
    if (++calls == 3) cancel = true;
  };
  const hc::AutotuneResult r = hc::autotune(hc::referenceDevice(), 1000.0, in, opt);
  EXPECT_TRUE(r.cancelled);
  EXPECT_LE(r.evaluations, 4);
  EXPECT_TRUE(r.parameters.count("tau_ext_rw"));

  hc::AutotuneOptions bad;
  bad.estimator = "window";
  bad.criterion = hc::AutotuneCriterion::InnovationLikelihood;
  EXPECT_THROW(hc::autotune(hc::referenceDevice(), 1000.0, in, bad), std::invalid_argument);
  bad.estimator = "nmkf";
  bad.criterion = hc::AutotuneCriterion::PredictionError;
  bad.horizons_s = {1e-4};  // below one sample
  EXPECT_THROW(hc::autotune(hc::referenceDevice(), 1000.0, in, bad), std::invalid_argument);
  bad.horizons_s = {0.002};
  bad.keys = {"nope"};
  EXPECT_THROW(hc::autotune(hc::referenceDevice(), 1000.0, in, bad), std::invalid_argument);
  EXPECT_THROW(
      hc::autotune(hc::referenceDevice(), 1000.0,
                   std::span<const hc::EstimatorInput>(in.data(), 100), hc::AutotuneOptions{}),
      std::invalid_argument);
  EXPECT_THROW(hc::autotuneCriterionFromString("ml"), std::invalid_argument);
  hc::TruthTuneOptions tb;
  tb.signal = "jerk";
  EXPECT_THROW(hc::truthTune(hc::referenceDevice(), 1000.0, in, hc::EvaluationTruth{}, tb),
               std::invalid_argument);
}

}  // namespace
