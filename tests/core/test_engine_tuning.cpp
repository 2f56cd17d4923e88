// SPDX-License-Identifier: MIT
// What the console's Tuning panel reads from the engine: the parameter values in force per
// estimator slot (Engine::estimatorParameterValues) and each estimator's normalised innovation
// in the telemetry.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "engine_test_support.hpp"  // ScriptedDevice
#include "hapticon/core/engine/engine.hpp"
#include "hapticon/core/model/device_model.hpp"

namespace hapticon::core {
namespace {

const Vec7 kHome = (Vec7() << 0.35, 0.35, 0.35, 0.0, 0.0, 0.0, 0.26).finished();

// With `innovation`, reports a fixed innovation nu_j = j + 1 [rad] with S = diag((2 (j + 1))²),
// so nu_j / sqrt(S_jj) is 0.5 for every joint; without, none. One parameter, "sigma".
class InnovationEstimator final : public Estimator {
 public:
  explicit InnovationEstimator(bool innovation) : innovation_(innovation) {
    params_.push_back(
        ParameterInfo{"sigma", "rad", "test parameter", 1e-3, 1e-6, 1.0, true, false});
  }
  std::string_view name() const override { return innovation_ ? "test-innov" : "test-plain"; }
  const std::vector<ParameterInfo>& parameters() const override { return params_; }
  double parameterAt(std::size_t i) const noexcept override {
    return i == 0 ? sigma_ : std::nan("");
  }
  bool setParameterAt(std::size_t i, double v) noexcept override {
    if (parameterRefusal(i, v) != nullptr) return false;
    sigma_ = v;
    return true;
  }
  void reset(const Vec7&) override {}
  void step(const EstimatorInput& in, EstimatorOutput& out) override {
    out.q = in.q_meas;
    out.valid = true;
    out.has_innovation = innovation_;
    out.innovation_cov.setZero();
    for (int j = 0; j < 6; ++j) {
      out.innovation(j) = j + 1.0;
      out.innovation_cov(j, j) = 4.0 * (j + 1.0) * (j + 1.0);
    }
    out.nis = innovation_ ? 1.5 : 0.0;
  }

 private:
  bool innovation_;
  std::vector<ParameterInfo> params_;
  double sigma_ = 1e-3;
};

class EngineTuning : public ::testing::Test {
 protected:
  EngineTuning() {
    script.q = kHome;
    engine =
        std::make_unique<Engine>(model, std::make_unique<test::ScriptedDevice>(1000.0, &script),
                                 std::make_unique<InnovationEstimator>(false));
    engine->connect();
  }
  DeviceModel model;
  test::ScriptedDevice::Script script;
  std::unique_ptr<Engine> engine;
};

TEST_F(EngineTuning, ParameterValuesFollowTheAcceptedChanges) {
  EXPECT_EQ(engine->estimatorParameterValues(-1), std::vector<double>{1e-3});
  EXPECT_TRUE(engine->estimatorParameterValues(0).empty());  // unused slot
  EXPECT_TRUE(engine->estimatorParameterValues(99).empty());
  ASSERT_TRUE(engine->setEstimatorParameter(-1, "sigma", 2.5e-3).posted());
  EXPECT_FALSE(engine->setEstimatorParameter(-1, "sigma", 50.0).posted());  // out of range
  EXPECT_FALSE(engine->setEstimatorParameter(-1, "nope", 1.0).posted());
  engine->runCycles(1);
  EXPECT_EQ(engine->estimatorParameterValues(-1), std::vector<double>{2.5e-3});

  // A comparison estimator handed over with a value of its own reads back that value.
  auto c = std::make_unique<InnovationEstimator>(true);
  c->setParameter("sigma", 0.02);
  ASSERT_TRUE(engine->setComparisonEstimator(3, std::move(c)).posted());
  EXPECT_EQ(engine->estimatorParameterValues(3), std::vector<double>{0.02});
  ASSERT_TRUE(engine->setEstimatorParameter(3, "sigma", 0.03).posted());
  engine->runCycles(1);
  EXPECT_EQ(engine->estimatorParameterValues(3), std::vector<double>{0.03});
  ASSERT_TRUE(engine->setComparisonEstimator(3, nullptr).posted());
  EXPECT_TRUE(engine->estimatorParameterValues(3).empty());
  // A new primary brings its own values.
  ASSERT_TRUE(engine->setPrimaryEstimator(std::make_unique<InnovationEstimator>(true)).posted());
  EXPECT_EQ(engine->estimatorParameterValues(-1), std::vector<double>{1e-3});
}

TEST_F(EngineTuning, TelemetryCarriesTheNormalisedInnovation) {
  ASSERT_TRUE(
      engine->setComparisonEstimator(0, std::make_unique<InnovationEstimator>(true)).posted());
  auto sub = engine->subscribe();
  engine->runCycles(3);
  TelemetrySample s;
  int n = 0;
  while (sub->pop(s))
    ++n;
  ASSERT_EQ(n, 3);
  EXPECT_FALSE(s.primary.has_innovation);
  EXPECT_TRUE(s.primary.innovation_norm.isZero());
  ASSERT_TRUE(s.comparison[0].has_innovation);
  for (int j = 0; j < 6; ++j)
    EXPECT_DOUBLE_EQ(s.comparison[0].innovation_norm(j), 0.5) << j;
  EXPECT_DOUBLE_EQ(s.comparison[0].nis, 1.5);
}

}  // namespace
}  // namespace hapticon::core
