// SPDX-License-Identifier: MIT
// The engine with the simulated device: faults injected at the device, torque at the plant,
// the allocation guard on a full cycle, and the recorder (valid CSV after each flush and after
// an abrupt end of the process).

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <thread>

#include "alloc_guard.hpp"
#include "csv_test_reader.hpp"
#include "hapticon/core/model/dynamics.hpp"
#include "hapticon/core/engine/engine.hpp"
#include "hapticon/core/recording/recorder.hpp"
#include "hapticon/device/sim/sim_device.hpp"

namespace hapticon::device {
namespace {

using core::DeviceState;
using core::Engine;
using core::EngineOptions;
using core::FaultCode;
using core::TelemetrySample;
using core::Vec3;
using core::Vec6;
using core::Vec7;

struct EngineSimFixture : ::testing::Test {
  core::DeviceModel model;
  SimDevice* sim = nullptr;
  std::unique_ptr<Engine> engine;
  std::unique_ptr<core::TelemetrySubscription> sub;

  void make(const std::string& scenario = "static", bool holder = false, EngineOptions o = {}) {
    SimDeviceOptions so;
    so.scenario = scenario;
    so.rate_hz = o.rate_hz;
    so.seed = 21;
    so.scenario_controller = holder;
    auto d = std::make_unique<SimDevice>(model, so);
    sim = d.get();
    engine = std::make_unique<Engine>(model, std::move(d),
                                      core::makeEstimator("nmkf", model, o.rate_hz), o);
    engine->connect();
    sub = engine->subscribe();
  }
  TelemetrySample last() {
    TelemetrySample s, out;
    bool any = false;
    while (sub->pop(s)) {
      out = s;
      any = true;
    }
    EXPECT_TRUE(any);
    return out;
  }
  void enableForce() {
    const auto t = engine->enableForce(true);
    ASSERT_TRUE(t.posted());
    engine->runCycles(1);
    ASSERT_TRUE(engine->commandResult(t.seq)->ok);
  }
  std::string tempPath(const std::string& name) {
    return (std::filesystem::path(HAPTICON_TEST_BINARY_DIR) /
            ("engine_sim_" + name + "_" + std::to_string(::getpid()) + ".csv"))
        .string();
  }
};

TEST_F(EngineSimFixture, GravityCompensationHoldsTheDeviceWhereZeroTorqueLetsItFall) {
  EngineOptions o;
  o.control.spring_mode = core::SpringMode::Joint;
  o.control.joint_setpoint = core::makeScenario("static", 21)->initialState(model).q;
  // The gains of `run --enable-force`: the gripper's scaled to its inertia (with the joints' 1 and
  // 0.02 it rings at about 100 Hz, +-0.024 rad, against its torque limit: checked below).
  o.control.joint_stiffness = (Vec7() << 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 0.05).finished();
  o.control.joint_damping = (Vec7() << 0.02, 0.02, 0.02, 0.02, 0.02, 0.02, 0.001).finished();
  make("static", false, o);
  const Vec7 q0 = o.control.joint_setpoint;
  enableForce();
  engine->runCycles(500);
  TelemetrySample s = last();
  EXPECT_EQ(s.state, DeviceState::Enabled);
  ASSERT_TRUE(s.has_truth);
  const double held = (s.true_q - q0).cwiseAbs().maxCoeff();  // all 7 joints
  EXPECT_LT(held, 0.02);
  // Held still, not ringing: over the next 500 cycles no joint moves by more than 1 mrad.
  Vec7 lo = s.true_q, hi = s.true_q;
  for (int k = 0; k < 500; ++k) {
    engine->runCycles(1);
    const TelemetrySample x = last();
    lo = lo.cwiseMin(x.true_q);
    hi = hi.cwiseMax(x.true_q);
    s = x;
  }
  EXPECT_LT((hi - lo).maxCoeff(), 1e-3) << (hi - lo).transpose();
  // The primary estimate of every joint, the gripper included, follows the truth.
  EXPECT_LT((s.primary.q - s.true_q).cwiseAbs().maxCoeff(), 1e-3);

  // The joints' gains on the gripper: it rings (the reason for the scaled gains above).
  EngineOptions ringing = o;
  ringing.control.joint_stiffness(6) = 1.0;
  ringing.control.joint_damping(6) = 0.02;
  make("static", false, ringing);
  enableForce();
  engine->runCycles(500);
  double lo7 = 1e9, hi7 = -1e9;
  for (int k = 0; k < 500; ++k) {
    engine->runCycles(1);
    const double q7 = last().true_q(6);
    lo7 = std::min(lo7, q7);
    hi7 = std::max(hi7, q7);
  }
  EXPECT_GT(hi7 - lo7, 0.01);

  // The same start with force off: gravity pulls the delta away.
  make("static", false, o);
  engine->runCycles(500);
  s = last();
  const double fell = (s.true_q - q0).head<6>().cwiseAbs().maxCoeff();
  EXPECT_GT(fell, 10.0 * held);
}

TEST_F(EngineSimFixture, InjectedFaultsZeroTheTorqueAtThePlant) {
  struct Case {
    SimFault fault;
    int cycles;
    FaultCode expected;
  };
  for (const Case& c :
       {Case{SimFault::NaN, 1, FaultCode::NonFinite}, Case{SimFault::Inf, 1, FaultCode::NonFinite},
        Case{SimFault::Jump, 1, FaultCode::Jump}, Case{SimFault::Stale, 3, FaultCode::StaleSample},
        Case{SimFault::Missing, 3, FaultCode::MissingSample},
        Case{SimFault::InvalidJoint, 3, FaultCode::MissingSample}}) {
    SCOPED_TRACE(static_cast<int>(c.fault));
    make();
    enableForce();
    engine->runCycles(20);
    ASSERT_GT(last().tau.norm(), 1e-3);
    sim->inject(c.fault, 1, 2.0, c.cycles);
    for (int k = 0; k < c.cycles; ++k)
      engine->runCycles(1);
    TelemetrySample s;
    std::vector<TelemetrySample> got;
    while (sub->pop(s))
      got.push_back(s);
    ASSERT_EQ(got.size(), static_cast<std::size_t>(c.cycles));
    for (int k = 0; k + 1 < c.cycles; ++k) {
      EXPECT_EQ(got[static_cast<std::size_t>(k)].state, DeviceState::Enabled);
      EXPECT_GT(got[static_cast<std::size_t>(k)].tau.norm(), 1e-3);
    }
    EXPECT_EQ(got.back().state, DeviceState::Fault);
    EXPECT_EQ(got.back().fault, c.expected);
    EXPECT_EQ(got.back().tau, Vec7::Zero());  // zero in the cycle that tripped
    engine->runCycles(1);
    EXPECT_EQ(sim->appliedTorque(), Vec7::Zero());  // and that is what the plant received
    engine->runCycles(5);
    EXPECT_EQ(sim->appliedTorque(), Vec7::Zero());
    const auto t = engine->resetFault();
    engine->runCycles(1);
    EXPECT_TRUE(engine->commandResult(t.seq)->ok) << engine->commandResult(t.seq)->text();
  }
}

TEST_F(EngineSimFixture, NanStillPresentRefusesTheReset) {
  make();
  enableForce();
  sim->inject(SimFault::NaN, 3, 0.0, 1000);
  engine->runCycles(3);
  auto t = engine->resetFault();
  engine->runCycles(1);
  auto ack = engine->commandResult(t.seq);
  ASSERT_TRUE(ack.has_value());
  EXPECT_FALSE(ack->ok);
  EXPECT_EQ(ack->cause.code, FaultCode::NonFinite);
  EXPECT_EQ(ack->cause.joint, 3);
  sim->inject(SimFault::None, 0, 0.0, 0);
  engine->runCycles(1);
  t = engine->resetFault();
  engine->runCycles(1);
  EXPECT_TRUE(engine->commandResult(t.seq)->ok);
}

TEST_F(EngineSimFixture, OneFullCycleAllocatesNothing) {
  EngineOptions o;
  o.control.wall_enabled = true;
  o.control.wall_normal = Vec3(1.0, 0.0, 0.0);
  o.control.wall_point = Vec3(-0.05, 0.0, 0.0);
  make("operator", true, o);
  int slot = 0;
  for (const std::string& name : core::estimatorNames()) {
    if (slot == 3) break;
    ASSERT_TRUE(
        engine->setComparisonEstimator(slot++, core::makeEstimator(name, model, 1000.0)).posted());
  }
  auto second = engine->subscribe();
  const std::string path = tempPath("alloc");
  core::Recorder rec(engine->subscribe(), path);  // its thread allocates; the guard is per thread
  enableForce();
  engine->runCycles(50);
  for (int k = 0; k < 20; ++k) {
    test::AllocationGuard guard;
    engine->runCycles(1);
    ASSERT_EQ(guard.count(), 0) << "cycle " << k;
  }
  sim->inject(SimFault::NaN, 0);
  {
    test::AllocationGuard guard;
    engine->runCycles(1);
    EXPECT_EQ(guard.count(), 0);
  }
  EXPECT_EQ(engine->status().state, DeviceState::Fault);
  rec.stop();
  std::filesystem::remove(path);
}

TEST_F(EngineSimFixture, RecorderFileIsValidAfterEachFlushAndHoldsTheTruth) {
  make("paper", true);
  core::RecorderOptions ro;
  ro.flush_interval_s = 0.02;
  ro.poll_interval_s = 0.002;
  const std::string path = tempPath("flush");
  auto rec = std::make_unique<core::Recorder>(engine->subscribe(), path, ro);
  const auto wait_rows = [&](std::uint64_t n) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    while (rec->rowsWritten() < n && std::chrono::steady_clock::now() < deadline) {
      std::this_thread::yield();
    }
    return rec->rowsWritten();
  };
  enableForce();
  engine->runCycles(299);
  ASSERT_EQ(wait_rows(300), 300u);
  test::CsvTable t = test::readCsvStrict(path);  // while the recorder is still open
  ASSERT_TRUE(t.error.empty()) << t.error;
  EXPECT_EQ(t.header, core::Recorder::columns(ro));
  EXPECT_EQ(t.rows.size(), 300u);
  engine->runCycles(200);
  ASSERT_EQ(wait_rows(500), 500u);
  t = test::readCsvStrict(path);
  ASSERT_TRUE(t.error.empty()) << t.error;
  EXPECT_EQ(t.rows.size(), 500u);
  rec->stop();
  EXPECT_EQ(rec->dropped(), 0u);
  EXPECT_TRUE(rec->error().empty());
  t = test::readCsvStrict(path);
  ASSERT_TRUE(t.error.empty()) << t.error;
  ASSERT_EQ(t.rows.size(), 500u);
  EXPECT_TRUE(t.ends_with_newline);

  // Columns as `simulate` names them, and the truth obeys the equation of motion (paper:
  // no springs, friction or end stops): B qdd + C qd + G = tau + text.
  const int c_t = t.column("t"), c_tau = t.column("tau1"), c_q = t.column("q1"),
            c_qd = t.column("qd1"), c_qdd = t.column("qdd1"), c_text = t.column("text1"),
            c_qm = t.column("qm1");
  ASSERT_GE(c_t, 0);
  ASSERT_GE(c_tau, 0);
  ASSERT_GE(c_q, 0);
  ASSERT_GE(c_qd, 0);
  ASSERT_GE(c_qdd, 0);
  ASSERT_GE(c_text, 0);
  ASSERT_GE(c_qm, 0);
  core::DynamicsWorkspace ws;
  double max_residual = 0.0;
  double max_noise = 0.0;
  for (std::size_t k = 0; k < t.rows.size(); ++k) {
    const auto& r = t.rows[k];
    EXPECT_NEAR(r[static_cast<std::size_t>(c_t)], 1e-3 * static_cast<double>(k), 1e-12);
    Vec6 q, qd, qdd, tau, text;
    for (int i = 0; i < 6; ++i) {
      const auto at = [&](int c) { return r[static_cast<std::size_t>(c + i)]; };
      q(i) = at(c_q);
      qd(i) = at(c_qd);
      qdd(i) = at(c_qdd);
      tau(i) = at(c_tau);
      text(i) = at(c_text);
      max_noise = std::max(max_noise, std::abs(at(c_qm) - at(c_q)));
    }
    ASSERT_EQ(core::computeDynamics(model, q, qd, ws), core::KinStatus::Ok);
    const Vec6 residual = ws.terms.B * qdd + ws.terms.Cqd + ws.terms.G - tau - text;
    max_residual = std::max(max_residual, residual.norm() / (1.0 + text.norm()));
  }
  EXPECT_LT(max_residual, 1e-9);
  EXPECT_GT(max_noise, 0.1);  // sigma = 0.1 rad measurement noise in the qm columns
  std::filesystem::remove(path);
}

// The process dies without stopping the recorder: the file still parses, every line complete.
TEST_F(EngineSimFixture, RecorderFileSurvivesAnAbruptEnd) {
  const std::string path = tempPath("abrupt");
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    make("operator");
    core::RecorderOptions ro;
    ro.flush_interval_s = 0.01;
    ro.poll_interval_s = 0.001;
    auto* rec = new core::Recorder(engine->subscribe(), path, ro);  // never destroyed
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    while ((rec->flushes() < 3 || rec->rowsWritten() < 200) &&
           std::chrono::steady_clock::now() < deadline) {
      engine->runCycles(10);
    }
    engine->runCycles(7);  // some rows still in memory when the process ends
    std::_Exit(rec->rowsWritten() >= 200 ? 3 : 4);
  }
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status));
  ASSERT_EQ(WEXITSTATUS(status), 3);
  const test::CsvTable t = test::readCsvStrict(path);
  ASSERT_TRUE(t.error.empty()) << t.error;
  EXPECT_TRUE(t.ends_with_newline);
  EXPECT_EQ(t.header, core::Recorder::columns({}));
  ASSERT_GE(t.rows.size(), 200u);
  for (std::size_t k = 0; k < t.rows.size(); ++k) {
    EXPECT_NEAR(t.rows[k][0], 1e-3 * static_cast<double>(k), 1e-12);
  }
  std::filesystem::remove(path);
}

TEST(Recorder, RejectsBadOptionsAndUnwritablePaths) {
  core::DeviceModel model;
  auto d = std::make_unique<SimDevice>(model, SimDeviceOptions{});
  Engine e(model, std::move(d), core::makeEstimator("nmkf", model, 1000.0));
  core::RecorderOptions ro;
  ro.flush_interval_s = 2.0;
  EXPECT_THROW(core::Recorder(e.subscribe(), "/tmp/x.csv", ro), std::invalid_argument);
  EXPECT_THROW(core::Recorder(nullptr, "/tmp/x.csv"), std::invalid_argument);
  try {
    core::Recorder r(e.subscribe(), "/nonexistent-dir/rec.csv");
    ADD_FAILURE();
  } catch (const std::runtime_error& ex) {
    EXPECT_NE(std::string(ex.what()).find("cannot open '/nonexistent-dir/rec.csv'"),
              std::string::npos);
  }
}

}  // namespace
}  // namespace hapticon::device
