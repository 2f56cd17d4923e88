// SPDX-License-Identifier: MIT
// Soak: every estimator for 200 000 steps of seeded adversarial input (core::runSoak): never a
// non-finite output, every restart at rest at the measurement and counted, the Kalman filters'
// covariances positive definite, no allocation, and the same result for the same seed. The
// 10-million-step runs are `hapticon-cli soak` (docs/estimation-results.md, "Soak").
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>

#include <string>

#include "alloc_guard.hpp"
#include "hapticon/core/estimation/estimator.hpp"
#include "hapticon/core/estimation/estimator_soak.hpp"
#include "hapticon/core/model/device_model.hpp"

namespace hc = hapticon::core;

namespace {

const hc::DeviceModel& model() {
  static const hc::DeviceModel m = hc::referenceDevice();
  return m;
}

class Soak : public ::testing::TestWithParam<std::string> {};

TEST_P(Soak, TwoHundredThousandAdversarialSteps) {
  auto e = hc::makeEstimator(GetParam(), model(), 1000.0);
  // As the engine runs it: self-tuning windows handed to a second thread, which searches them
  // while the soak goes on (its allocations are its own thread's, not counted by the guard).
  e->setAsyncTuning(true);
  std::atomic<bool> done{false};
  std::thread tuner([&] {
    while (!done.load()) {
      if (!e->runPendingTune()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  });
  hc::SoakOptions opt;
  opt.steps = 200000;
  opt.seed = 7;
  hc::SoakResult r;
  long allocations = 0;
  {
    hapticon::test::AllocationGuard guard;
    r = hc::runSoak(*e, model(), opt);
    allocations = guard.count();
  }
  done = true;
  tuner.join();
  EXPECT_EQ(allocations, 0);
  EXPECT_EQ(r.steps, opt.steps);
  EXPECT_EQ(r.non_finite_outputs, 0u);
  EXPECT_EQ(r.restart_mismatches, 0u);
  EXPECT_TRUE(r.counter_consistent);
  EXPECT_GT(r.nan_inputs, 0u);  // the generator did feed NaN samples
  EXPECT_GT(r.restarts, 0u);    // and runaways: the guard had work
  EXPECT_EQ(r.restarts_by_reason[std::size_t(hc::RestartReason::None)], 0u);
  const bool kalman = GetParam() == "nmkf" || GetParam() == "ekf" || GetParam() == "ti-kf" ||
                      GetParam() == "kf-pll";
  EXPECT_EQ(r.has_covariance, kalman);
  if (kalman) {
    EXPECT_EQ(r.covariance_checks, opt.steps / opt.covariance_every);
    EXPECT_GT(r.min_eigenvalue, 0.0);
    EXPECT_GT(r.min_correlation_eigenvalue, 0.0);
    EXPECT_LT(r.max_asymmetry, 1e-12);
    EXPECT_EQ(r.restarts_by_reason[std::size_t(hc::RestartReason::Covariance)], 0u);
  }
}

INSTANTIATE_TEST_SUITE_P(EveryEstimator, Soak, ::testing::ValuesIn(hc::estimatorNames()),
                         [](const ::testing::TestParamInfo<std::string>& param) {
                           std::string n = param.param;
                           for (char& c : n)
                             c = c == '-' ? '_' : c;
                           return n;
                         });

TEST(SoakRun, DependsOnTheSeedOnly) {
  hc::SoakOptions opt;
  opt.steps = 20000;
  opt.seed = 3;
  auto a = hc::makeEstimator("nmkf", model(), 1000.0);
  auto b = hc::makeEstimator("nmkf", model(), 1000.0);
  const hc::SoakResult ra = hc::runSoak(*a, model(), opt);
  const hc::SoakResult rb = hc::runSoak(*b, model(), opt);
  EXPECT_EQ(ra.restarts_by_reason, rb.restarts_by_reason);
  EXPECT_EQ(ra.invalid_outputs, rb.invalid_outputs);
  EXPECT_EQ(ra.min_correlation_eigenvalue, rb.min_correlation_eigenvalue);
  opt.seed = 4;
  auto c = hc::makeEstimator("nmkf", model(), 1000.0);
  const hc::SoakResult rc = hc::runSoak(*c, model(), opt);
  EXPECT_NE(ra.restarts_by_reason, rc.restarts_by_reason);
}

}  // namespace
