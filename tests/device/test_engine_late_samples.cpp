// SPDX-License-Identifier: MIT
// The engine's missed-sample tolerance with the simulated device (deterministic, no CAN): a
// missing sample within the tolerance runs on the prediction and ramps the last torque toward
// zero; the count comes from the backend when it has one; a late sample handed in the next
// cycle steps the estimators at its own time.

#include <gtest/gtest.h>

#include <memory>
#include <vector>

#include "alloc_guard.hpp"
#include "hapticon/core/engine/engine.hpp"
#include "hapticon/core/estimation/estimator.hpp"
#include "hapticon/device/sim/sim_device.hpp"

namespace hapticon::device {
namespace {

using core::DeviceSample;
using core::DeviceState;
using core::Engine;
using core::EngineOptions;
using core::FaultCode;
using core::IoResult;
using core::IoStatus;
using core::TelemetrySample;
using core::Vec7;

// A simulated device with a missed-sample tolerance of its own, that can withhold one sample
// (read() NoData) and hand it in late with the next one.
class LateSim final : public core::DeviceIo {
 public:
  LateSim(const core::DeviceModel& m, const SimDeviceOptions& o, int tolerance)
      : inner_(m, o), tolerance_(tolerance) {}
  std::string_view name() const override { return "late-sim"; }
  double rateHz() const override { return inner_.rateHz(); }
  bool simulated() const override { return true; }
  IoResult configure() override { return inner_.configure(); }
  IoResult activate() override { return inner_.activate(); }
  IoResult deactivate() override { return inner_.deactivate(); }
  IoResult write(const Vec7& tau) override { return inner_.write(tau); }
  IoResult shutdown() override { return inner_.shutdown(); }
  void completeTruth(const Vec7& tau, core::PlantTruth& t) override {
    inner_.completeTruth(tau, t);
  }
  int missTolerance() const override { return tolerance_; }
  IoResult read(DeviceSample& s) override {
    const IoResult r = inner_.read(s);
    ++reads_;
    if (held_pending_) {
      held_pending_ = false;
      if (hand_late_) {
        s.has_late = true;
        s.late_t = held_.t;
        s.late_q = held_.q;
      }
    }
    if (reads_ == withhold_at_ || missing_left_ > 0) {
      if (missing_left_ > 0) --missing_left_;
      held_ = s;
      held_pending_ = true;
      return {IoStatus::NoData, "late-sim: withheld"};
    }
    return r;
  }
  // The read number `n` (1-based) is withheld; with `late`, handed in with the next read.
  void withhold(int n, bool late) {
    withhold_at_ = n;
    hand_late_ = late;
  }
  void missNext(int count) { missing_left_ = count; }
  int reads() const { return reads_; }

 private:
  SimDevice inner_;
  int tolerance_;
  int reads_ = 0;
  int withhold_at_ = -1;
  int missing_left_ = 0;
  bool hand_late_ = false;
  bool held_pending_ = false;
  DeviceSample held_;
};

struct LateFixture : ::testing::Test {
  core::DeviceModel model;
  std::unique_ptr<Engine> engine;
  std::unique_ptr<core::TelemetrySubscription> sub;
  LateSim* dev = nullptr;

  void make(int tolerance, const std::string& scenario = "operator") {
    SimDeviceOptions so;
    so.scenario = scenario;
    so.seed = 5;
    so.scenario_controller = true;  // the scenario moves the joints
    auto d = std::make_unique<LateSim>(model, so, tolerance);
    dev = d.get();
    EngineOptions o;
    engine = std::make_unique<Engine>(model, std::move(d),
                                      core::makeEstimator("nmkf", model, o.rate_hz), o);
    engine->connect();
    sub = engine->subscribe();
  }
  void enableForce() {
    const auto t = engine->enableForce(true);
    ASSERT_TRUE(t.posted());
    engine->runCycles(1);
    ASSERT_TRUE(engine->commandResult(t.seq)->ok);
  }
  std::vector<TelemetrySample> drain() {
    std::vector<TelemetrySample> out;
    TelemetrySample s;
    while (sub->pop(s))
      out.push_back(s);
    return out;
  }
};

TEST_F(LateFixture, TheSimDeviceKeepsTheWatchdogCountAndRampsTheTorque) {
  // The plain simulated device has no count of its own: watchdog_cycles (3) trips, so 2 are
  // tolerated, at 2/3 and 1/3 of the last fresh torque.
  SimDeviceOptions so;
  so.scenario = "operator";
  so.seed = 5;
  so.scenario_controller = true;
  auto d = std::make_unique<SimDevice>(model, so);
  SimDevice* sim = d.get();
  engine = std::make_unique<Engine>(model, std::move(d), core::makeEstimator("nmkf", model, 1000.0),
                                    EngineOptions{});
  engine->connect();
  sub = engine->subscribe();
  enableForce();
  engine->runCycles(50);
  const TelemetrySample fresh = drain().back();
  ASSERT_FALSE(fresh.predicted);
  ASSERT_GT(fresh.tau.norm(), 1e-3);
  EXPECT_EQ(engine->status().miss_tolerance, 2);
  sim->inject(SimFault::Missing, 0, 0.0, 2);
  engine->runCycles(3);
  const auto got = drain();
  ASSERT_EQ(got.size(), 3u);
  EXPECT_TRUE(got[0].predicted);
  EXPECT_TRUE(got[1].predicted);
  EXPECT_FALSE(got[2].predicted);
  for (int j = 0; j < 7; ++j) {
    EXPECT_NEAR(got[0].tau(j), fresh.tau(j) * 2.0 / 3.0, 1e-12);
    EXPECT_NEAR(got[1].tau(j), fresh.tau(j) / 3.0, 1e-12);
  }
  EXPECT_EQ(got[2].state, DeviceState::Enabled);
  EXPECT_EQ(engine->status().fault_count, 0u);
  EXPECT_EQ(engine->status().missed_samples, 2u);
  EXPECT_EQ(engine->status().longest_gap_cycles, 2u);
}

TEST_F(LateFixture, MissedSamplesRunOnThePredictionUpToTheBackendsCount) {
  make(4);
  enableForce();
  engine->runCycles(100);
  const TelemetrySample fresh = drain().back();
  ASSERT_GT(fresh.tau.norm(), 1e-3);
  ASSERT_GT(fresh.primary.qd.norm(), 1e-3) << "the joints should move for a non-trivial test";
  EXPECT_EQ(engine->status().miss_tolerance, 4);
  dev->missNext(4);
  engine->runCycles(4);
  const auto got = drain();
  ASSERT_EQ(got.size(), 4u);
  const double dt = 1e-3;
  for (int k = 0; k < 4; ++k) {
    const TelemetrySample& s = got[static_cast<std::size_t>(k)];
    SCOPED_TRACE(k);
    EXPECT_TRUE(s.predicted);
    EXPECT_EQ(s.state, DeviceState::Enabled);
    EXPECT_EQ(s.missed_run, static_cast<std::uint32_t>(k + 1));
    // The torque: (N + 1 - k) / (N + 1) of the last fresh one, N = 4.
    const double scale = (4.0 - k) / 5.0;
    for (int j = 0; j < 7; ++j)
      EXPECT_NEAR(s.tau(j), fresh.tau(j) * scale, 1e-12);
    // The state: the last fresh estimate carried forward at constant acceleration.
    const double h = dt * (k + 1);
    for (int j = 0; j < 7; ++j) {
      const double q =
          fresh.primary.q(j) + fresh.primary.qd(j) * h + 0.5 * fresh.primary.qdd(j) * h * h;
      EXPECT_NEAR(s.primary.q(j), q, 1e-12);
      EXPECT_NEAR(s.primary.qd(j), fresh.primary.qd(j) + fresh.primary.qdd(j) * h, 1e-12);
    }
  }
  engine->runCycles(1);
  auto after = drain();
  ASSERT_EQ(after.size(), 1u);
  EXPECT_FALSE(after[0].predicted);
  EXPECT_EQ(after[0].missed_run, 0u);
  EXPECT_EQ(after[0].missed_total, 4u);
  EXPECT_EQ(after[0].longest_gap, 4u);
  EXPECT_EQ(engine->status().fault_count, 0u);

  // One more than the count trips, with zero torque in that cycle.
  dev->missNext(5);
  engine->runCycles(5);
  after = drain();
  ASSERT_EQ(after.size(), 5u);
  EXPECT_EQ(after[3].state, DeviceState::Enabled);
  EXPECT_EQ(after.back().state, DeviceState::Fault);
  EXPECT_EQ(after.back().fault, FaultCode::MissingSample);
  EXPECT_EQ(after.back().tau, Vec7::Zero());
  ASSERT_FALSE(engine->faults().empty());
  EXPECT_STREQ(engine->faults().back().text, "late-sim: withheld");
  EXPECT_EQ(engine->status().longest_gap_cycles, 5u);
}

TEST_F(LateFixture, ALateSampleStepsTheEstimatorsAtItsOwnTime) {
  // Force off: the plant does not depend on what the engine writes, so three engines on the same
  // seed see the same plant. The one handed the withheld sample late ends with the estimate of
  // the one that never missed it; the one that lost it does not.
  auto run = [&](int withhold, bool late) {
    make(2);
    if (withhold > 0) dev->withhold(withhold, late);
    engine->runCycles(60);
    return drain();
  };
  const auto ref = run(-1, false);
  const auto handed = run(40, true);
  const auto lost = run(40, false);
  ASSERT_EQ(ref.size(), 60u);
  ASSERT_EQ(handed.size(), 60u);
  ASSERT_EQ(lost.size(), 60u);
  EXPECT_TRUE(handed[39].predicted);
  EXPECT_TRUE(handed[40].late_used);
  EXPECT_FALSE(lost[40].late_used);
  EXPECT_EQ(engine->status().late_samples, 0u);  // the last engine is `lost`
  double diff_handed = 0.0, diff_lost = 0.0;
  for (std::size_t k = 40; k < 60; ++k) {
    diff_handed =
        std::max(diff_handed, (handed[k].primary.q - ref[k].primary.q).cwiseAbs().maxCoeff());
    diff_lost = std::max(diff_lost, (lost[k].primary.q - ref[k].primary.q).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(diff_handed, 1e-12);
  EXPECT_GT(diff_lost, 1e-9);
}

TEST_F(LateFixture, MissedAndLateCyclesAllocateNothing) {
  make(2);
  enableForce();
  engine->runCycles(50);
  dev->withhold(dev->reads() + 1, true);  // a missed cycle, then its sample late
  for (int k = 0; k < 2; ++k) {
    test::AllocationGuard guard;
    engine->runCycles(1);
    ASSERT_EQ(guard.count(), 0) << "cycle " << k;
  }
  dev->missNext(2);
  for (int k = 0; k < 3; ++k) {
    test::AllocationGuard guard;
    engine->runCycles(1);
    ASSERT_EQ(guard.count(), 0) << "cycle " << k;
  }
  const auto got = drain();
  ASSERT_GE(got.size(), 5u);
  EXPECT_TRUE(got[got.size() - 5].predicted);
  EXPECT_TRUE(got[got.size() - 4].late_used);
  EXPECT_TRUE(got[got.size() - 3].predicted);
  EXPECT_EQ(engine->status().fault_count, 0u);
}

}  // namespace
}  // namespace hapticon::device
