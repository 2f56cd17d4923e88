// SPDX-License-Identifier: MIT
// The replay backend (device/replay): a free-run replay of a `simulate` file and of the
// recorder's own CSV gives `estimate`'s estimates sample for sample (both feed the estimator
// each row's t, qm and tau); bad recordings are refused with file, line and column; loop, pause,
// seek and the end of the recording are no faults; force output is refused.

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "alloc_guard.hpp"
#include "hapticon/core/engine/engine.hpp"
#include "hapticon/core/estimation/estimator.hpp"
#include "hapticon/core/estimation/estimator_evaluation.hpp"
#include "hapticon/core/recording/recorder.hpp"
#include "hapticon/core/recording/recording_csv.hpp"
#include "hapticon/core/simulation/simulation.hpp"
#include "hapticon/device/replay/replay_device.hpp"
#include "hapticon/device/sim/sim_device.hpp"
#include "wait_for.hpp"

namespace hapticon::device {
namespace {

using core::Engine;
using core::EngineOptions;
using core::Estimator;
using core::EstimatorInput;
using core::EstimatorOutput;
using core::Vec7;

// A real estimator behind the interface that keeps every output the engine got from it.
class KeepingEstimator final : public Estimator {
 public:
  KeepingEstimator(std::unique_ptr<Estimator> inner, std::vector<EstimatorOutput>* outputs,
                   std::vector<EstimatorInput>* inputs)
      : inner_(std::move(inner)), outputs_(outputs), inputs_(inputs) {}
  std::string_view name() const override { return inner_->name(); }
  const std::vector<core::ParameterInfo>& parameters() const override {
    return inner_->parameters();
  }
  double parameterAt(std::size_t i) const noexcept override { return inner_->parameterAt(i); }
  bool setParameterAt(std::size_t i, double v) noexcept override {
    return inner_->setParameterAt(i, v);
  }
  void reset(const Vec7& q0) override {
    ++resets;
    inner_->reset(q0);
  }
  void step(const EstimatorInput& in, EstimatorOutput& out) override {
    inner_->step(in, out);
    if (outputs_->size() < outputs_->capacity()) outputs_->push_back(out);
    if (inputs_->size() < inputs_->capacity()) inputs_->push_back(in);
  }
  bool pinnedAt(std::size_t i) const noexcept override { return inner_->pinnedAt(i); }
  void releaseParameterAt(std::size_t i) noexcept override { inner_->releaseParameterAt(i); }
  void holdAdaptation(bool hold) override { inner_->holdAdaptation(hold); }
  core::SelfTuneStatus selfTuneStatus() const override { return inner_->selfTuneStatus(); }
  void setAsyncTuning(bool async) override { inner_->setAsyncTuning(async); }
  bool runPendingTune() override { return inner_->runPendingTune(); }
  int resets = 0;

 private:
  std::unique_ptr<Estimator> inner_;
  std::vector<EstimatorOutput>* outputs_;
  std::vector<EstimatorInput>* inputs_;
};

struct ReplayTest : ::testing::Test {
  core::DeviceModel model;
  std::filesystem::path dir;

  void SetUp() override {
    dir = std::filesystem::temp_directory_path() /
          ("hapticon_replay_" + std::to_string(::getpid()) + "_" +
           ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(dir);
  }
  void TearDown() override { std::filesystem::remove_all(dir); }

  std::string simulateFile(const std::string& scenario, double seconds, std::uint64_t seed) {
    const std::string path = (dir / (scenario + ".csv")).string();
    core::SimulationSettings st;
    st.scenario = scenario;
    st.seed = seed;
    st.duration_s = seconds;
    core::CsvWriter w(path, core::simulationCsvColumns());
    core::runSimulation(model, st, [&](const core::SimulationRow& r) { w.writeRow(r); });
    w.close();
    return path;
  }
  std::string writeText(const std::string& name, const std::string& text) {
    const std::string path = (dir / name).string();
    std::ofstream(path) << text;
    return path;
  }

  // What `hapticon-cli estimate` computes: each row's t, qm, tau into a fresh estimator.
  std::vector<EstimatorOutput> offline(const std::string& path, const std::string& estimator) {
    const core::Recording rec = core::Recording::read(path, core::recordingInputColumns());
    const double rate = core::recordingRate(rec);
    std::vector<EstimatorInput> in(rec.rows());
    for (std::size_t k = 0; k < rec.rows(); ++k) {
      in[k].t = rec.value(k, rec.column("t"));
      in[k].q_meas = rec.joints7(k, "qm");
      in[k].tau_m = rec.joints7(k, "tau");
    }
    auto e = core::makeEstimator(estimator, model, rate);
    std::vector<EstimatorOutput> out;
    core::evaluateEstimator(*e, in, nullptr, rate, 0.0, &out);
    return out;
  }

  // The engine in free run over the whole file, until the end of the recording.
  std::vector<EstimatorOutput> replayed(const std::string& path, const std::string& estimator,
                                        std::uint64_t* cycles = nullptr,
                                        std::uint64_t* tunes = nullptr) {
    ReplayOptions ro;
    ro.input = path;
    auto dev = std::make_unique<ReplayDevice>(model, ro);
    const double rate = dev->rateHz();
    std::vector<EstimatorOutput> out;
    std::vector<EstimatorInput> in;
    out.reserve(dev->rows());
    EngineOptions eo;
    eo.rate_hz = rate;
    eo.free_run = true;
    eo.try_realtime = false;
    eo.lock_memory = false;
    eo.stop_at_device_end = true;
    auto primary =
        std::make_unique<KeepingEstimator>(core::makeEstimator(estimator, model, rate), &out, &in);
    Engine engine(model, std::move(dev), std::move(primary), eo);
    engine.connect();
    engine.start();
    EXPECT_TRUE(engine.wait());
    EXPECT_EQ(engine.faults().size(), 0u);
    if (cycles) *cycles = engine.status().cycles;
    if (tunes) *tunes = engine.estimatorSelfTune(-1).status.tunes;
    return out;
  }

  static std::size_t firstDifference(const std::vector<EstimatorOutput>& a,
                                     const std::vector<EstimatorOutput>& b) {
    const std::size_t n = std::min(a.size(), b.size());
    for (std::size_t k = 0; k < n; ++k) {
      if (a[k].q != b[k].q || a[k].qd != b[k].qd || a[k].qdd != b[k].qdd ||
          a[k].valid != b[k].valid) {
        return k;
      }
    }
    return a.size() == b.size() ? std::numeric_limits<std::size_t>::max() : n;
  }
};

TEST_F(ReplayTest, FreeRunReplayOfASimulateFileEqualsEstimateSampleForSample) {
  const std::string path = simulateFile("operator", 4.0, 7);  // 4000 rows: a self-tune at 3 s
  for (const char* est : {"ti-kf"}) {  // nmkf: the recorder test and the CLI's
    std::uint64_t cycles = 0, tunes = 0;
    const auto a = replayed(path, est, &cycles, &tunes);
    const auto b = offline(path, est);
    ASSERT_EQ(b.size(), 4000u);
    EXPECT_EQ(cycles, b.size()) << "one engine cycle per row, none at the end";
    EXPECT_GE(tunes, 1u) << "the self-tuning searched (synchronously, as offline)";
    EXPECT_EQ(firstDifference(a, b), std::numeric_limits<std::size_t>::max()) << est;
  }
}

TEST_F(ReplayTest, TheRecordersOwnCsvReplaysAsEstimateReadsIt) {
  // Record a simulated run (the engine's own torque acts: force on, gravity compensation).
  const std::string path = (dir / "recorded.csv").string();
  {
    SimDeviceOptions so;
    so.scenario = "operator";
    so.seed = 3;
    so.scenario_controller = true;
    EngineOptions eo;
    eo.try_realtime = false;
    eo.lock_memory = false;
    auto engine = std::make_unique<Engine>(model, std::make_unique<SimDevice>(model, so),
                                           core::makeEstimator("nmkf", model, 1000.0), eo);
    engine->connect();
    ASSERT_TRUE(engine->enableForce(true).posted());
    core::RecorderOptions ro;
    ro.flush_interval_s = 0.01;
    ro.poll_interval_s = 0.001;
    core::Recorder rec(engine->subscribe(), path, ro);
    for (std::uint64_t done = 500; done <= 2500; done += 500) {
      engine->runCycles(500);
      // The recorder drains its own ring on its thread: wait for it before the ring of 2048
      // samples could fill.
      ASSERT_TRUE(hapticon::test::waitFor([&] { return rec.rowsWritten() >= done; }))
          << "the recorder wrote " << rec.rowsWritten() << " of " << done << " rows";
    }
    rec.stop();
    ASSERT_EQ(rec.dropped(), 0u);
    ASSERT_EQ(rec.rowsWritten(), 2500u);
  }
  const core::Recording rec = core::Recording::read(path);
  ASSERT_TRUE(rec.hasTruth());
  ASSERT_TRUE(rec.findColumn("est_nis").has_value());
  double torque = 0.0;
  for (std::size_t k = 0; k < rec.rows(); ++k)
    torque = std::max(torque, rec.joints7(k, "tau").cwiseAbs().maxCoeff());
  EXPECT_GT(torque, 0.01) << "the engine's torque is in the file";

  const auto a = replayed(path, "nmkf");
  const auto b = offline(path, "nmkf");
  ASSERT_EQ(b.size(), 2500u);
  EXPECT_EQ(firstDifference(a, b), std::numeric_limits<std::size_t>::max());
}

TEST_F(ReplayTest, BadRecordingsAreRefusedWithFileLineAndColumn) {
  auto header = [] {
    std::string h;
    for (const std::string& c : core::recordingInputColumns())
      h += (h.empty() ? "" : ",") + c;
    return h + "\n";
  };
  auto row = [](double t, double q1) {
    std::string r = std::to_string(t) + "," + std::to_string(q1);
    for (int i = 1; i < 14; ++i)
      r += ",0.1";
    return r + "\n";
  };
  auto expectError = [&](const std::string& path, std::size_t line, std::size_t column,
                         const std::string& words) {
    ReplayOptions o;
    o.input = path;
    try {
      ReplayDevice d(model, o);
      ADD_FAILURE() << "accepted " << path;
    } catch (const core::RecordingCsvError& e) {
      EXPECT_EQ(e.file(), path);
      EXPECT_EQ(e.line(), line) << e.what();
      EXPECT_EQ(e.column(), column) << e.what();
      EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
    }
  };
  std::string ok = header();
  for (int k = 0; k < 5; ++k)
    ok += row(0.001 * k, 0.2);
  {
    ReplayOptions o;
    o.input = writeText("ok.csv", ok);
    ReplayDevice d(model, o);
    EXPECT_NEAR(d.rateHz(), 1000.0, 1e-6);
    EXPECT_FALSE(d.hasTruth());
  }
  // A missing column: the header line.
  expectError(writeText("missing.csv", "t,qm1\n0,0\n0.001,0\n"), 1, 0, "missing column(s) qm2");
  // Time going back on the 4th data row (line 5), column 1 (t).
  expectError(writeText("back.csv", header() + row(0.0, 0) + row(0.001, 0) + row(0.002, 0) +
                                        row(0.0015, 0) + row(0.004, 0)),
              5, 1, "does not increase");
  // A rate change: steps of 1 ms, then 2 ms from the 4th data row (line 5) on.
  expectError(writeText("rate.csv", header() + row(0.0, 0) + row(0.001, 0) + row(0.002, 0) +
                                        row(0.004, 0) + row(0.006, 0)),
              5, 1, "expected a constant rate");
  // NaN in qm1 (column 2) on the 3rd data row (line 4).
  expectError(writeText("nan.csv",
                        header() + row(0.0, 0) + row(0.001, 0) + row(0.002, NAN) + row(0.003, 0)),
              4, 2, "(qm1): expected a finite number");
  // Not a number at all: the reader's own error.
  expectError(writeText("text.csv", header() + row(0.0, 0) + "0.001,abc" + row(0, 0).substr(3)), 3,
              2, "expected a number");
  // One row: no rate.
  expectError(writeText("short.csv", header() + row(0.0, 0)), 0, 0, "at least 2 samples");
}

// A 200 ms recording whose joint 4 ramps by 1.5 rad, so the loop wrap jumps back by 1.5 rad.
std::string rampFile(const std::filesystem::path& dir) {
  const std::string path = (dir / "ramp.csv").string();
  core::CsvWriter w(path, core::recordingInputColumns());
  const Vec7 home = (Vec7() << 0.35, 0.35, 0.35, 0.0, 0.0, 0.0, 0.26).finished();
  for (int k = 0; k < 200; ++k) {
    Vec7 q = home;
    q(3) = -0.75 + 1.5 * k / 199.0;
    w.add(0.5 + 0.001 * k);
    w.add(q);
    w.add(Vec7::Zero().eval());
    w.endRow();
  }
  w.close();
  return path;
}

struct SteppedReplay {
  ReplayDevice* dev = nullptr;
  std::unique_ptr<Engine> engine;
  std::unique_ptr<core::TelemetrySubscription> sub;
  std::vector<core::TelemetrySample> seen;

  SteppedReplay(const core::DeviceModel& model, const std::string& path, bool loop) {
    ReplayOptions ro;
    ro.input = path;
    ro.loop = loop;
    auto d = std::make_unique<ReplayDevice>(model, ro);
    dev = d.get();
    EngineOptions eo;
    eo.try_realtime = false;
    eo.lock_memory = false;
    eo.rate_hz = d->rateHz();
    engine = std::make_unique<Engine>(model, std::move(d),
                                      core::makeEstimator("nmkf", model, eo.rate_hz), eo);
    engine->connect();
    sub = engine->subscribe();
  }
  void run(int cycles) {
    engine->runCycles(static_cast<std::uint64_t>(cycles));
    core::TelemetrySample s;
    while (sub->pop(s))
      seen.push_back(s);
  }
};

TEST_F(ReplayTest, LoopStartsOverWithoutAFaultAndRestartsTheEstimators) {
  SteppedReplay r(model, rampFile(dir), true);
  r.run(450);
  ASSERT_EQ(r.seen.size(), 450u);
  EXPECT_TRUE(r.engine->faults().empty()) << core::toString(r.engine->faults().front().code);
  EXPECT_EQ(r.dev->loops(), 2u);
  // Rows 0..199, 0..199, 0..49: the time follows the recording.
  EXPECT_DOUBLE_EQ(r.seen[199].t, 0.5 + 0.199);
  EXPECT_DOUBLE_EQ(r.seen[200].t, 0.5);
  EXPECT_DOUBLE_EQ(r.seen[449].t, 0.5 + 0.049);
  for (const auto& s : r.seen)
    EXPECT_TRUE(s.measurement_usable);
  // Restarted at the wrap: the estimate starts again at the first row's angle.
  EXPECT_NEAR(r.seen[200].primary.q(3), -0.75, 1e-3);
  EXPECT_EQ(r.engine->status().state, core::DeviceState::Enabled);
}

TEST_F(ReplayTest, PauseHoldsTheEngineAndSeekContinuesElsewhere) {
  SteppedReplay r(model, rampFile(dir), false);
  r.run(50);
  r.dev->setPaused(true);
  r.run(100);  // no sample, no fault, no telemetry while paused
  EXPECT_EQ(r.seen.size(), 50u);
  EXPECT_EQ(r.engine->status().cycles, 50u);
  EXPECT_TRUE(r.engine->faults().empty());
  r.dev->setPaused(false);
  r.run(1);
  ASSERT_EQ(r.seen.size(), 51u);
  EXPECT_DOUBLE_EQ(r.seen.back().t, 0.5 + 0.050);  // continues with the next row
  r.dev->seek(0.5 + 0.150);
  EXPECT_DOUBLE_EQ(r.dev->position(), 0.5 + 0.150);
  r.run(1);
  EXPECT_DOUBLE_EQ(r.seen.back().t, 0.5 + 0.150);
  EXPECT_NEAR(r.seen.back().primary.q(3), -0.75 + 1.5 * 150 / 199.0, 1e-9);  // restarted there
  r.run(100);  // 49 rows to the end, then the engine holds
  EXPECT_EQ(r.seen.size(), 52u + 49u);
  EXPECT_TRUE(r.dev->finished());
  EXPECT_TRUE(r.engine->faults().empty());
  r.dev->seek(0.0);  // back to the start (clamped) leaves the end
  r.run(1);
  EXPECT_FALSE(r.dev->finished());
  EXPECT_DOUBLE_EQ(r.seen.back().t, 0.5);
}

TEST_F(ReplayTest, CyclesDoNotAllocateThroughPauseSeekAndLoop) {
  SteppedReplay r(model, rampFile(dir), true);
  r.run(20);
  auto cycles = [&](int n) {
    test::AllocationGuard guard;
    r.engine->runCycles(static_cast<std::uint64_t>(n));
    return guard.count();
  };
  EXPECT_EQ(cycles(50), 0);
  r.dev->setPaused(true);
  EXPECT_EQ(cycles(5), 0);
  r.dev->setPaused(false);
  r.dev->seek(0.6);
  EXPECT_EQ(cycles(200), 0);  // the seek, then a loop wrap
  EXPECT_EQ(r.dev->loops(), 1u);
  EXPECT_TRUE(r.engine->faults().empty());
}

TEST_F(ReplayTest, ForceOutputIsRefusedWithTheReason) {
  SteppedReplay r(model, rampFile(dir), false);
  const core::CommandTicket t = r.engine->enableForce(true);
  EXPECT_FALSE(t.posted());
  EXPECT_NE(t.error.find("force output is impossible on a recording"), std::string::npos)
      << t.error;
  EXPECT_FALSE(r.dev->write(Vec7::Constant(0.1)).ok());
  EXPECT_TRUE(r.dev->write(Vec7::Zero()).ok());
}

TEST_F(ReplayTest, TruthAndSpeedOptionsReachTheEngine) {
  const std::string path = simulateFile("static", 0.3, 1);
  core::DeviceBackendConfig cfg;
  cfg.options = {{"input", path}, {"speed", "2.5"}, {"loop", "1"}};
  registerReplayBackend();
  auto dev = core::makeDeviceBackend("replay", model, cfg);
  EXPECT_DOUBLE_EQ(dev->timeScale(), 2.5);
  auto* replay = dynamic_cast<ReplayDevice*>(dev.get());
  ASSERT_NE(replay, nullptr);
  EXPECT_TRUE(replay->loop());
  EXPECT_TRUE(replay->hasTruth());
  replay->setSpeed(50.0);
  EXPECT_DOUBLE_EQ(replay->speed(), kReplayMaxSpeed);
  cfg.options = {{"input", path}, {"speed", "20"}};
  EXPECT_THROW(core::makeDeviceBackend("replay", model, cfg), std::invalid_argument);
  cfg.options = {{"input", path}, {"colour", "red"}};
  EXPECT_THROW(core::makeDeviceBackend("replay", model, cfg), std::invalid_argument);

  const core::Recording rec = core::Recording::read(path);
  SteppedReplay r(model, path, false);
  r.run(3);
  ASSERT_EQ(r.seen.size(), 3u);
  EXPECT_TRUE(r.seen[2].has_truth);
  EXPECT_EQ(r.seen[2].true_q, rec.joints7(2, "q"));
  EXPECT_EQ(r.seen[2].true_qdd, rec.joints7(2, "qdd"));
  EXPECT_EQ(r.seen[2].q_meas, rec.joints7(2, "qm"));  // zeros not removed twice
  EXPECT_EQ(r.seen[2].tau_motor, rec.joints7(2, "tau"));
  EXPECT_EQ(r.seen[2].tau_input, rec.joints7(2, "tau"));
}

}  // namespace
}  // namespace hapticon::device
