// SPDX-License-Identifier: MIT
// The scene runner live: the engine on the simulated device in stepped mode with force on, the
// runner posting through a CommandArbiter into its external wrench slot. Each cycle's command is
// the scene's closed-form force at the handle of the sample before (one cycle of delay),
// placed at the first valid handle position; switching off posts a zero command and frees the
// slot; with force off nothing is posted.

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <atomic>
#include <chrono>
#include <memory>
#include <optional>
#include <thread>
#include <vector>

#include "alloc_guard.hpp"
#include "hapticon/core/engine/engine.hpp"
#include "hapticon/core/model/kinematics.hpp"
#include "hapticon/core/simulation/plant_simulator.hpp"
#include "hapticon/device/sim/sim_device.hpp"
#include "hapticon/stream/command_arbiter.hpp"
#include "hapticon/stream/scene_runner.hpp"
#include "hapticon/stream/state_packet.hpp"

namespace hapticon::stream {
namespace {

struct SceneFixture : ::testing::Test {
  core::DeviceModel model = core::referenceDevice();
  std::unique_ptr<core::Engine> engine;
  std::unique_ptr<core::TelemetrySubscription> tel;
  std::unique_ptr<CommandArbiter> arbiter;
  int source = 0;
  std::unique_ptr<SceneRunner> runner;
  std::vector<core::TelemetrySample> samples;

  void SetUp() override { start("static", true, core::ControlParams{}); }

  void start(const std::string& scenario, bool scenario_controller,
             const core::ControlParams& control) {
    runner.reset();
    engine.reset();
    device::SimDeviceOptions so;
    so.scenario = scenario;
    so.rate_hz = 1000.0;
    so.seed = 3;
    so.scenario_controller = scenario_controller;
    core::EngineOptions eo;
    eo.rate_hz = 1000.0;
    eo.control = control;
    engine = std::make_unique<core::Engine>(model, std::make_unique<device::SimDevice>(model, so),
                                            core::makeEstimator("nmkf", model, 1000.0), eo);
    engine->connect();
    tel = engine->subscribe();
    arbiter = std::make_unique<CommandArbiter>(
        [this](const core::ExternalWrenchCommand& c) { engine->postExternalWrench(c); });
    source = arbiter->addSource("scene");
    runner = std::make_unique<SceneRunner>(engine->subscribe(), 1000.0, arbiter->sinkFor(source),
                                           [this] { arbiter->release(source); });
  }
  void TearDown() override { runner.reset(); }

  // One engine cycle, then waits (bounded) until the runner has handled its sample.
  void step() {
    engine->runCycles(1);
    const std::uint64_t want = engine->status().cycles;
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while (runner->status().samples < want && std::chrono::steady_clock::now() < until)
      std::this_thread::sleep_for(std::chrono::microseconds(50));
    ASSERT_EQ(runner->status().samples, want);
    core::TelemetrySample s;
    while (tel->pop(s))
      samples.push_back(s);
  }
};

core::HapticScene wallScene() {
  core::HapticScene s;
  s.relative = true;
  s.wall.enabled = true;
  s.wall.point = core::Vec3(0.002, 0.0, 0.0);  // 2 mm above the first handle position
  s.wall.normal = core::Vec3(1.0, 0.0, 0.0);
  s.wall.stiffness = 1500.0;
  s.wall.damping = 3.0;
  return s;
}

TEST_F(SceneFixture, EachCommandIsTheWallsClosedFormAtThePreviousSamplesHandle) {
  runner->setScene(wallScene());
  ASSERT_TRUE(engine->enableForce(true).posted());
  constexpr int kCycles = 150;
  for (int k = 0; k < kCycles; ++k)
    ASSERT_NO_FATAL_FAILURE(step());
  ASSERT_EQ(samples.size(), std::size_t(kCycles));

  // The origin: the first sample with a valid estimate and handle.
  std::size_t first = 0;
  while (first < samples.size() && !(samples[first].primary.valid && samples[first].handle_valid))
    ++first;
  ASSERT_LT(first, samples.size());
  const core::Vec3 wall_point = samples[first].handle_position + core::Vec3(0.002, 0.0, 0.0);
  const SceneRunnerStatus st = runner->status();
  EXPECT_EQ(st.origin, samples[first].handle_position);

  int checked = 0;
  double max_applied = 0.0;
  for (std::size_t j = first + 1; j < samples.size(); ++j) {
    const core::ExternalWrenchTelemetry& e = samples[j].external;
    if (!e.fresh) continue;
    // The wall's law at sample j - 1, written out: d = -(x - x_w), f = max(0, k d - b v_x) e_x.
    const core::TelemetrySample& src = samples[j - 1];
    const double d = wall_point.x() - src.handle_position.x();
    const double f = d > 0.0 ? std::max(0.0, 1500.0 * d - 3.0 * src.handle_twist(0)) : 0.0;
    EXPECT_NEAR(e.demanded(0), f, 1e-12) << j;
    EXPECT_EQ(e.demanded.tail<5>(), (core::Vec6::Zero().tail<5>())) << j;
    EXPECT_TRUE(samples[j].force_enabled);
    ++checked;
    max_applied = std::max(max_applied, e.applied(0));
  }
  // Every cycle after the first valid one took the command of the cycle before.
  EXPECT_EQ(checked, int(samples.size() - first - 1));
  // The wall pushed (about 3 N at 2 mm) and threw the free handle out: nothing holds it there.
  EXPECT_GT(max_applied, 2.0);
  EXPECT_EQ(samples.back().external.applied, core::Vec6::Zero());
  EXPECT_EQ(st.delay_cycles[1], std::uint64_t(checked));
  EXPECT_EQ(st.latency_count, std::uint64_t(checked));
  EXPECT_GT(st.wall_contact_cycles, 0u);
  EXPECT_NEAR(st.peak_wall_penetration, 0.002, 2e-4);
  EXPECT_EQ(arbiter->owner(monotonicSeconds()), source);

  // Off: one zero command, then the slot is free.
  core::HapticScene off = wallScene();
  off.wall.enabled = false;
  runner->setScene(off);
  const std::uint64_t posted = runner->status().posted;
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (runner->status().releases == 0 && std::chrono::steady_clock::now() < until) {
    ASSERT_NO_FATAL_FAILURE(step());
  }
  ASSERT_EQ(runner->status().releases, 1u);
  EXPECT_EQ(runner->status().posted, posted + 1);
  EXPECT_EQ(arbiter->owner(monotonicSeconds()), 0);
  ASSERT_NO_FATAL_FAILURE(step());
  EXPECT_TRUE(samples.back().external.fresh);
  EXPECT_EQ(samples.back().external.demanded, core::Vec6::Zero());
  EXPECT_EQ(runner->status().posted, posted + 1);  // nothing more
}

TEST_F(SceneFixture, NothingIsPostedWhileForceOutputIsOff) {
  runner->setScene(wallScene());
  for (int k = 0; k < 20; ++k)
    ASSERT_NO_FATAL_FAILURE(step());
  const SceneRunnerStatus st = runner->status();
  EXPECT_EQ(st.posted, 0u);
  EXPECT_GT(st.skipped_force_off, 0u);
  EXPECT_EQ(st.skipped_force_off + st.skipped_invalid, 20u);
  EXPECT_GT(st.force.x(), 0.0);  // evaluated for the read-out all the same
  EXPECT_EQ(arbiter->owner(monotonicSeconds()), 0);
  for (const core::TelemetrySample& s : samples)
    EXPECT_FALSE(s.external.active);
}

// Between two of its posts the runner's thread goes once round its loop (take the parameters,
// drain and copy the samples, evaluate, publish its status, sleep): an allocation guard opened
// in one post and read in the next sees every allocation of that round.
TEST_F(SceneFixture, TheRunnersCycleAllocatesNothing) {
  runner.reset();
  std::optional<hapticon::test::AllocationGuard> guard;  // the runner's thread only
  std::atomic<long> worst{0};
  std::atomic<int> rounds{0};
  runner = std::make_unique<SceneRunner>(
      engine->subscribe(), 1000.0,
      [&](const core::ExternalWrenchCommand& c) {
        if (guard) {
          if (rounds.load() >= 2) worst.store(std::max(worst.load(), guard->count()));
          rounds.fetch_add(1);
        }
        engine->postExternalWrench(c);
        guard.emplace();
      },
      [this] {});
  core::HapticScene s = wallScene();
  s.sphere.enabled = s.spring.enabled = true;
  runner->setScene(s);
  ASSERT_TRUE(engine->enableForce(true).posted());
  for (int k = 0; k < 100; ++k)
    ASSERT_NO_FATAL_FAILURE(step());
  EXPECT_GT(rounds.load(), 90);
  EXPECT_EQ(worst.load(), 0);
  runner.reset();  // joins the thread before the guard goes
}

TEST_F(SceneFixture, AnInvalidSceneIsRefusedWithItsReasonAndTheOldOneKept) {
  core::HapticScene bad = wallScene();
  bad.wall.stiffness = 1e5;
  try {
    runner->setScene(bad);
    FAIL() << "accepted";
  } catch (const core::SceneError& e) {
    EXPECT_EQ(std::string(e.what()),
              "scene: wall.stiffness: expected a number from 0 to 6666.67 [N/m], got 100000");
  }
  ASSERT_NO_FATAL_FAILURE(step());
  EXPECT_FALSE(runner->status().scene.anyEnabled());
}

// The push scenario's hand (3 N down from 0.5 s to 1.5 s) against a 1500 N/m wall at the
// handle's first position, the engine holding the set point with the CLI's soft joint spring
// (1 N*m/rad on joints 1-6) and compensating gravity; the scene one cycle behind. The true
// penetration while held matches the static closed form of the wall and the joint spring in
// parallel, d = f [(J K^-1 J^T)^-1 + k e_x e_x^T]^-1_xx (a little below f/k); it does not ring
// up, and after the hand lets go the handle comes back out and settles.
TEST_F(SceneFixture, TheWallHoldsTheScriptedPushAtTheClosedFormPenetrationAndStaysStable) {
  core::ControlParams cp;
  cp.spring_mode = core::SpringMode::Joint;
  const core::Vec7 q0 = core::makeScenario("push", 3)->initialState(model).q;
  cp.joint_setpoint = q0;
  cp.joint_stiffness = (core::Vec7() << 1, 1, 1, 1, 1, 1, 0.05).finished();
  cp.joint_damping = (core::Vec7() << 0.02, 0.02, 0.02, 0.02, 0.02, 0.02, 0.001).finished();
  ASSERT_NO_FATAL_FAILURE(start("push", false, cp));
  constexpr double k = 1500.0, f = 3.0;
  core::HapticScene scene;
  scene.wall.enabled = true;
  scene.wall.point = core::Vec3::Zero();
  scene.wall.normal = core::Vec3(1.0, 0.0, 0.0);
  scene.wall.stiffness = k;
  scene.wall.damping = 3.0;
  runner->setScene(scene);
  ASSERT_TRUE(engine->enableForce(true).posted());
  constexpr int kCycles = 2500;
  for (int i = 0; i < kCycles; ++i)
    ASSERT_NO_FATAL_FAILURE(step());
  const SceneRunnerStatus st = runner->status();
  ASSERT_TRUE(st.placed);
  EXPECT_EQ(st.delay_cycles[1], st.latency_count);  // always one cycle behind
  EXPECT_GT(st.posted, std::uint64_t(kCycles - 10));
  EXPECT_TRUE(engine->faults().empty());

  // The closed form at the set point.
  core::Mat6 J;
  ASSERT_EQ(core::handleJacobian(model, q0.head<6>(), J), core::KinStatus::Ok);
  const core::Mat6 C = J * cp.joint_stiffness.head<6>().cwiseInverse().asDiagonal() * J.transpose();
  core::Mat6 K = C.inverse();
  K(0, 0) += k;
  const double d_expected = f * K.inverse()(0, 0);
  EXPECT_LT(d_expected, f / k);
  EXPECT_GT(d_expected, 0.9 * f / k);

  // The true penetration, from the plant's state.
  const double x_wall = st.origin.x();
  std::vector<double> t, d, speed;
  for (const core::TelemetrySample& s : samples) {
    ASSERT_TRUE(s.has_truth);
    core::HandlePose pose;
    ASSERT_EQ(core::handleForward(model, s.true_q.head<6>(), pose), core::KinStatus::Ok);
    core::Mat6 Jt;
    ASSERT_EQ(core::handleJacobian(model, s.true_q.head<6>(), Jt), core::KinStatus::Ok);
    t.push_back(s.t);
    d.push_back(x_wall - pose.position.x());
    speed.push_back((Jt * s.true_qd.head<6>()).head<3>().norm());
  }
  const auto window = [&](double a, double b, double& lo, double& hi, double& mean, double& vmax) {
    lo = 1e9, hi = -1e9, mean = 0.0, vmax = 0.0;
    int n = 0;
    for (std::size_t i = 0; i < t.size(); ++i) {
      if (t[i] < a || t[i] >= b) continue;
      lo = std::min(lo, d[i]);
      hi = std::max(hi, d[i]);
      mean += d[i];
      vmax = std::max(vmax, speed[i]);
      ++n;
    }
    mean /= n;
  };
  double lo1, hi1, mean1, v1, lo2, hi2, mean2, v2, lo3, hi3, mean3, v3;
  window(0.9, 1.2, lo1, hi1, mean1, v1);
  window(1.2, 1.5, lo2, hi2, mean2, v2);
  window(2.2, 2.5, lo3, hi3, mean3, v3);
  // Held: at the closed form within 0.05 mm (the wall sits at the estimated first position; the
  // encoders' +-150 arcsec put it within a few hundredths of a millimetre of the true one).
  // Measured: 1.9017 mm against 1.8952 mm (f/k = 2 mm).
  EXPECT_NEAR(mean2, d_expected, 5e-5) << "f/k " << f / k;
  double peak = 0.0;
  for (double v : d)
    peak = std::max(peak, v);
  EXPECT_LT(peak, 1.1 * f / k);  // the slow rise barely overshoots
  // No growing oscillation: the later window's spread is not larger and is small.
  // (Measured spreads 5.6 and 1.5 µm, speeds 0.26 and 0.11 mm/s.)
  EXPECT_LT(hi2 - lo2, 0.01 * f / k);
  EXPECT_LE(hi2 - lo2, hi1 - lo1 + 1e-6);
  EXPECT_LT(v2, 1e-3);  // [m/s]
  // Let go: back out of the wall (within 0.02 mm of its surface) and nearly at rest.
  EXPECT_LT(hi3, 0.01 * f / k);
  EXPECT_LT(v3, 2e-3);
}

}  // namespace
}  // namespace hapticon::stream
