// Scoring functions against hand-computed cases and tables; auto-tune on synthetic data with a
// known measurement noise.

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <random>
#include <vector>

#include "estimator_test_signals.hpp"
#include "hapticon/core/autotune.hpp"
#include "hapticon/core/estimator_scoring.hpp"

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

TEST(Autotune, RecoversTheMeasurementNoise) {
  const double sigma = 2e-4;
  const auto in = plantInputs(sigma, 21);
  hc::AutotuneOptions opt;
  opt.grid_points = 5;
  opt.max_refine_evaluations = 30;
  std::vector<double> progress;
  opt.progress = [&](double f) { progress.push_back(f); };
  const hc::AutotuneResult r = hc::autotune(hc::referenceDevice(), 1000.0, in, opt);
  EXPECT_FALSE(r.cancelled);
  EXPECT_NEAR(r.parameters.at("sigma_q"), sigma, 0.1 * sigma);
  EXPECT_GE(r.log_likelihood, r.initial_log_likelihood);
  EXPECT_GT(r.evaluations, 25);
  ASSERT_FALSE(progress.empty());
  EXPECT_DOUBLE_EQ(progress.back(), 1.0);
  for (std::size_t i = 1; i < progress.size(); ++i)
    EXPECT_GE(progress[i], progress[i - 1]);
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
  EXPECT_TRUE(r.parameters.count("sigma_q"));

  hc::AutotuneOptions bad;
  bad.estimator = "window";
  EXPECT_THROW(hc::autotune(hc::referenceDevice(), 1000.0, in, bad), std::invalid_argument);
  bad.estimator = "nmkf";
  bad.keys = {"nope"};
  EXPECT_THROW(hc::autotune(hc::referenceDevice(), 1000.0, in, bad), std::invalid_argument);
  EXPECT_THROW(
      hc::autotune(hc::referenceDevice(), 1000.0,
                   std::span<const hc::EstimatorInput>(in.data(), 100), hc::AutotuneOptions{}),
      std::invalid_argument);
}

}  // namespace
