// SPDX-License-Identifier: MIT
// The console on a replay: the Device panel's replay form connects a recording, its transport
// (play / pause, seek, speed, loop) reaches the backend, force output is refused, and the Tuning
// tab (comparison, scores against the recording's truth, auto-tune) works on it as on a live
// device. Stepped where the check is about counts; one test runs the real-time worker.
#include <gtest/gtest.h>

#include <QApplication>
#include <QCheckBox>
#include <QLabel>
#include <QPushButton>
#include <QSignalSpy>
#include <QTableWidget>
#include <QTemporaryDir>
#include <QTest>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include "hapticon/core/estimation/estimator_presets.hpp"
#include "hapticon/core/model/device_model.hpp"
#include "hapticon/core/recording/recording_csv.hpp"
#include "hapticon/core/simulation/simulation.hpp"
#include "hapticon/device/replay/replay_device.hpp"
#include "hapticon/ui/device/device_panel.hpp"
#include "hapticon/ui/device/replay_controls.hpp"
#include "hapticon/ui/device/replay_settings_form.hpp"
#include "hapticon/ui/session/device_session.hpp"
#include "hapticon/ui/session/engine_controller.hpp"
#include "hapticon/ui/shell/main_window.hpp"
#include "hapticon/ui/tuning/tuning_model.hpp"
#include "hapticon/ui/tuning/tuning_panel.hpp"
#include "qt_app.hpp"

namespace hapticon::ui {
namespace {

class ReplayPanelTest : public ::testing::Test {
 protected:
  ReplayPanelTest() : session_(core::DeviceModel{}) { test::qtApp(); }

  // The operator scenario with its truth, `seconds` at 1 kHz.
  QString recording(double seconds) {
    const QString path = dir_.filePath(QStringLiteral("run.csv"));
    core::SimulationSettings st;
    st.scenario = "operator";
    st.seed = 9;
    st.duration_s = seconds;
    core::CsvWriter w(path.toStdString(), core::simulationCsvColumns());
    core::runSimulation(session_.model(), st, [&](const core::SimulationRow& r) { w.writeRow(r); });
    w.close();
    return path;
  }
  ConnectionSettings stepped(const QString& path) {
    ConnectionSettings s;
    s.backend = "replay";
    s.config.options["input"] = path.toStdString();
    s.mode = EngineMode::Stepped;
    s.try_realtime = false;
    s.estimator = "nmkf";
    return s;
  }
  device::ReplayDevice* replay() {
    return dynamic_cast<device::ReplayDevice*>(controller_.backend());
  }

  QTemporaryDir dir_;
  DeviceSession session_;
  EngineController controller_{session_};
};

TEST_F(ReplayPanelTest, TheTransportHoldsSeeksAndEndsWithoutAFault) {
  DevicePanel panel(controller_);
  ReplayControls* controls = panel.replayControls();
  EXPECT_FALSE(controls->isVisibleTo(&panel));
  ASSERT_EQ(controller_.connectDevice(stepped(recording(0.5))), QString());
  ASSERT_NE(replay(), nullptr);
  EXPECT_TRUE(controls->isVisibleTo(&panel));
  EXPECT_EQ(controls->stateText().toStdString(), "playing");
  controller_.runCycles(100);
  EXPECT_EQ(controller_.status().telemetry_received, 100u);
  EXPECT_NEAR(controller_.latest().t, 0.099, 1e-12);

  controls->setPaused(true);
  EXPECT_EQ(controls->stateText().toStdString(), "paused");
  controller_.runCycles(50);  // the engine waits: no sample, no fault
  EXPECT_EQ(controller_.status().telemetry_received, 100u);
  controls->seek(0.3);
  controls->setPaused(false);
  controller_.runCycles(1);
  EXPECT_NEAR(controller_.latest().t, 0.3, 1e-12);
  EXPECT_TRUE(controller_.latest().primary.valid);

  controls->setSpeed(25.0);  // clamped
  EXPECT_DOUBLE_EQ(replay()->speed(), device::kReplayMaxSpeed);
  controls->setSpeed(0.5);
  EXPECT_DOUBLE_EQ(replay()->speed(), 0.5);
  controller_.runCycles(300);  // 199 rows to the end, then it holds
  EXPECT_EQ(controls->stateText().toStdString(), "end of recording");
  EXPECT_EQ(controller_.status().telemetry_received, 300u);
  controls->setLoop(true);
  EXPECT_TRUE(replay()->loop());
  controller_.runCycles(10);  // starts over
  EXPECT_EQ(controls->stateText().toStdString(), "playing");
  EXPECT_NEAR(controller_.latest().t, 0.009, 1e-12);
  EXPECT_EQ(controller_.status().fault_count, 0u);

  // Force output is impossible, and says so.
  const QString refused = controller_.enableForce(true);
  EXPECT_TRUE(refused.contains(QStringLiteral("impossible on a recording")))
      << refused.toStdString();
  auto* enable = panel.findChild<QPushButton*>(QStringLiteral("deviceEnableForce"));
  ASSERT_NE(enable, nullptr);
  controller_.refreshStatus();
  EXPECT_FALSE(enable->isEnabled());
  EXPECT_TRUE(enable->toolTip().contains(QStringLiteral("impossible")));
}

TEST_F(ReplayPanelTest, TheTuningTabScoresAndAutoTunesOnAReplay) {
  MainWindow window(session_);
  TuningPanel* panel = addTuningPanel(window, controller_);
  ASSERT_TRUE(window.showPanel(QStringLiteral("tuning")));
  window.resize(1280, 800);
  window.show();
  QApplication::processEvents();
  const QString path = recording(2.2);
  ASSERT_EQ(controller_.connectDevice(stepped(path)), QString());
  ASSERT_EQ(panel->session().setComparison("ti-kf", true), QString());
  controller_.runCycles(2100);
  // The auto-tune's samples carry the recorded torques (what the estimators stepped on).
  const core::Recording rec = core::Recording::read(path.toStdString());
  const std::vector<core::EstimatorInput> in = autotuneInput(controller_.history(), 1.0);
  ASSERT_GT(in.size(), 900u);
  double tau_max = 0.0;
  for (const core::EstimatorInput& x : in) {
    const auto row = static_cast<std::size_t>(std::lround(x.t * 1000.0));
    const core::Vec7 tau = rec.joints7(row, "tau");
    tau_max = std::max(tau_max, tau.cwiseAbs().maxCoeff());
    EXPECT_LT((x.tau_m - tau).cwiseAbs().maxCoeff(), 1e-6 * (1.0 + tau.cwiseAbs().maxCoeff()));
  }
  EXPECT_GT(tau_max, 0.01);  // the operator scenario's controller torques are in the file
  panel->refresh(true);
  panel->refreshScores();
  QApplication::processEvents();
  ASSERT_EQ(panel->scoreTable()->rowCount(), 2);
  EXPECT_NE(panel->scoreTable()->item(0, 1)->text(), QStringLiteral("\u2014"));  // truth known
  EXPECT_GT(panel->feed().pointCount(0), 0u);
  EXPECT_TRUE(panel->feed().series(0)[0].truth);
  panel->setAutotuneBudget(3, 4);
  ASSERT_EQ(panel->startAutotune(2.0), QString());
  ASSERT_TRUE(QTest::qWaitFor([&] { return !panel->autotuneRunning(); }, 60000));
  QApplication::processEvents();
  EXPECT_EQ(panel->lastAutotuneError(), QString());
  EXPECT_EQ(panel->undoStack().count(), 1);
}

TEST_F(ReplayPanelTest, TheFormConnectsARecordingInRealTimeAndPauseStopsTheSamples) {
  DevicePanel panel(controller_);
  ASSERT_TRUE(panel.selectBackend(QStringLiteral("replay")));
  EXPECT_FALSE(panel.connectSelected().isEmpty());  // no recording chosen yet
  panel.replayForm()->setInput(dir_.filePath(QStringLiteral("missing.csv")));
  EXPECT_TRUE(panel.connectSelected().contains(QStringLiteral("cannot open")));
  panel.replayForm()->setInput(recording(2.0));
  panel.replayForm()->setLoop(true);
  ASSERT_EQ(panel.connectSelected(), QString());
  ASSERT_NE(replay(), nullptr);
  EXPECT_TRUE(replay()->loop());
  EXPECT_EQ(controller_.status().rate_hz, 1000.0);
  QSignalSpy spy(&controller_, &EngineController::telemetryUpdated);
  ASSERT_TRUE(
      QTest::qWaitFor([&] { return controller_.status().telemetry_received >= 50; }, 15000));
  panel.replayControls()->setPaused(true);
  // The worker has found the replay paused once: every sample before that is in the ring now.
  ASSERT_TRUE(QTest::qWaitFor([&] { return replay()->pausedReads() > 0; }, 15000))
      << "the worker never found the replay paused";
  controller_.drain();
  const std::uint64_t seen = controller_.status().telemetry_received;
  const std::uint64_t cycles = controller_.engine()->status().cycles;
  // A hundred more cycles of the worker find it paused (a condition, not a time), and nothing
  // comes out of them: no cycle counted, no sample published.
  const std::uint64_t held = replay()->pausedReads();
  ASSERT_TRUE(QTest::qWaitFor([&] { return replay()->pausedReads() >= held + 100; }, 15000))
      << "the worker stopped reading while paused";
  controller_.drain();
  EXPECT_EQ(controller_.status().telemetry_received, seen);
  EXPECT_EQ(controller_.engine()->status().cycles, cycles);
  panel.replayControls()->setPaused(false);
  ASSERT_TRUE(
      QTest::qWaitFor([&] { return controller_.status().telemetry_received > seen; }, 15000));
  EXPECT_EQ(controller_.status().fault_count, 0u);
  controller_.disconnectDevice();
  EXPECT_FALSE(panel.replayControls()->isVisibleTo(&panel));
}

// The one tuning rule on a replay: a recording whose sidecar names the paper scenario starts the
// primary from the paper preset (as `estimate` and `run --device replay` on the same file); a
// malformed sidecar refuses the connection, naming the sidecar and the field.
TEST_F(ReplayPanelTest, AReplayStartsFromTheTuningRuleOfTheScenarioItsSidecarNames) {
  const QString path = recording(0.2);
  const core::EstimatorPreset paper = core::builtinPreset("paper", session_.model(), 1000.0);
  const std::map<std::string, double>& values = paper.values.at("nmkf");
  ASSERT_FALSE(values.empty());
  auto primaryValue = [&](const std::string& key) {
    const std::vector<core::ParameterInfo> info = controller_.engine()->estimatorParameters(-1);
    const std::vector<double> v = controller_.engine()->estimatorParameterValues(-1);
    for (std::size_t i = 0; i < info.size(); ++i) {
      if (info[i].key == key) return v[i];
    }
    ADD_FAILURE() << "no parameter " << key;
    return 0.0;
  };
  // Without a sidecar: the estimator's defaults, which differ from the preset's values.
  ASSERT_EQ(controller_.connectDevice(stepped(path)), QString());
  int differing = 0;
  for (const auto& [key, value] : values)
    differing += primaryValue(key) != value ? 1 : 0;
  EXPECT_GT(differing, 0);
  controller_.disconnectDevice();

  const std::string meta = path.toStdString() + ".meta.json";
  {
    std::ofstream f(meta);
    f << R"({"format": "hapticon-recording-meta", "version": 1, "scenario": "paper"})";
  }
  ASSERT_EQ(controller_.connectDevice(stepped(path)), QString());
  for (const auto& [key, value] : values)
    EXPECT_EQ(primaryValue(key), value) << key;
  controller_.disconnectDevice();

  {
    std::ofstream f(meta);
    f << R"({"format": "hapticon-recording-meta", "version": 1, "scenario": 3})";
  }
  const std::string error = controller_.connectDevice(stepped(path)).toStdString();
  EXPECT_NE(error.find(meta + ": /scenario: expected a string"), std::string::npos) << error;
  EXPECT_EQ(controller_.engine(), nullptr);
}

}  // namespace
}  // namespace hapticon::ui
