// SPDX-License-Identifier: MIT
// The Tuning panel end to end on a stepped simulated engine (deterministic: cycles, not time):
// slider drags and typed values reach the engine and undo as one step each, presets round-trip
// through a file, a malformed file is refused with the file, key and what was expected, the
// auto-tune result is one undo step, and the panel renders offscreen without Qt warnings.
#include <gtest/gtest.h>

#include <QApplication>
#include <QLabel>
#include <QLineEdit>
#include <QMenuBar>
#include <QSlider>
#include <QTableWidget>
#include <QTemporaryDir>
#include <QTest>
#include <cmath>
#include <fstream>
#include <string>

#include "hapticon/core/model/device_model.hpp"
#include "hapticon/core/engine/engine.hpp"
#include "hapticon/core/estimation/estimator_presets.hpp"
#include "hapticon/ui/session/device_session.hpp"
#include "hapticon/ui/session/engine_controller.hpp"
#include "hapticon/ui/shell/main_window.hpp"
#include "hapticon/ui/tuning/tuning_model.hpp"
#include "hapticon/ui/tuning/tuning_panel.hpp"
#include "qt_app.hpp"

namespace hapticon::ui {
namespace {

ConnectionSettings steppedSim() {
  ConnectionSettings s;
  s.backend = "sim";
  s.config.rate_hz = 1000.0;
  s.config.seed = 5;
  s.config.options["scenario"] = "operator";
  s.config.options["scenario_controller"] = "1";
  s.mode = EngineMode::Stepped;
  s.try_realtime = false;
  s.estimator = "nmkf";
  return s;
}

// Qt warnings of our code (the offscreen session's missing XDG_RUNTIME_DIR notice is not ours).
QStringList ownWarnings(const test::QtWarningGuard& guard) {
  QStringList out;
  for (const QString& w : guard.warnings()) {
    if (!w.startsWith(QStringLiteral("QStandardPaths:"))) out << w;
  }
  return out;
}

// The engine's current value of a parameter of a slot, read back from the engine.
double engineValue(core::Engine& e, int slot, const std::string& key) {
  const std::vector<core::ParameterInfo> schema = e.estimatorParameters(slot);
  const std::vector<double> values = e.estimatorParameterValues(slot);
  for (std::size_t i = 0; i < schema.size() && i < values.size(); ++i) {
    if (schema[i].key == key) return values[i];
  }
  return std::nan("");
}

double defaultOf(core::Engine& e, int slot, const std::string& key) {
  for (const core::ParameterInfo& p : e.estimatorParameters(slot)) {
    if (p.key == key) return p.default_value;
  }
  return std::nan("");
}

class TuningPanelTest : public ::testing::Test {
 protected:
  TuningPanelTest() : session_(core::DeviceModel{}) { test::qtApp(); }
  void connectSim() {
    ASSERT_EQ(controller_.connectDevice(steppedSim()), QString());
    controller_.runCycles(200);
    ASSERT_NE(controller_.engine(), nullptr);
  }
  core::Engine& engine() { return *controller_.engine(); }

  DeviceSession session_;
  EngineController controller_{session_};
  test::QtWarningGuard warnings_;
};

TEST_F(TuningPanelTest, ASliderDragOfManyMovesIsOneUndoStep) {
  connectSim();
  TuningPanel panel(controller_);
  QSlider* slider = panel.slider("tau_ext_rw");
  ASSERT_NE(slider, nullptr);
  const double before = engineValue(engine(), -1, "tau_ext_rw");
  EXPECT_DOUBLE_EQ(before, defaultOf(engine(), -1, "tau_ext_rw"));
  const int start = slider->value();
  slider->setSliderDown(true);  // emits sliderPressed: a new drag
  for (int i = 1; i <= 40; ++i) {
    slider->setValue(start - 5 * i);
    controller_.runCycles(2);  // the engine applies each move between cycles
  }
  slider->setSliderDown(false);
  controller_.runCycles(1);
  EXPECT_EQ(panel.undoStack().count(), 1);
  const core::ParameterInfo* info = panel.session().info(-1, "tau_ext_rw");
  ASSERT_NE(info, nullptr);
  const double expected = sliderValue(*info, start - 200);
  EXPECT_DOUBLE_EQ(engineValue(engine(), -1, "tau_ext_rw"), expected);
  // 200 steps of a log slider over [min, max]: the value moved by (max/min)^(-0.2).
  EXPECT_NEAR(std::log10(before / expected), 0.2 * std::log10(info->max_value / info->min_value),
              0.01);
  EXPECT_EQ(panel.entry("tau_ext_rw")->text(), formatParameterValue(expected));

  // A second drag is a second step.
  slider->setSliderDown(true);
  slider->setValue(slider->value() + 50);
  slider->setValue(slider->value() + 50);
  slider->setSliderDown(false);
  EXPECT_EQ(panel.undoStack().count(), 2);

  panel.undoStack().undo();
  panel.undoStack().undo();
  controller_.runCycles(1);
  EXPECT_DOUBLE_EQ(engineValue(engine(), -1, "tau_ext_rw"), before);
  EXPECT_EQ(slider->value(), start);
  panel.undoStack().redo();
  controller_.runCycles(1);
  EXPECT_DOUBLE_EQ(engineValue(engine(), -1, "tau_ext_rw"), expected);
  // The acks came back ok: nothing refused.
  panel.session().pollAcks();
  EXPECT_FALSE(panel.statusText().contains(QStringLiteral("refused")));
  EXPECT_TRUE(ownWarnings(warnings_).isEmpty()) << ownWarnings(warnings_).join('\n').toStdString();
}

TEST_F(TuningPanelTest, ParameterChangesDoNotResetTheFilter) {
  connectSim();
  TuningPanel panel(controller_);
  controller_.runCycles(300);
  const std::uint64_t change_at = controller_.history().endSequence();
  ASSERT_EQ(panel.session().setParameter(-1, "sigma_q", 1e-3), QString());
  controller_.runCycles(50);
  // A reset or a new estimator would show as invalid (NaN) estimates right after the change.
  const TelemetryHistory& h = controller_.history();
  for (std::uint64_t s = change_at - 5; s < h.endSequence(); ++s)
    ASSERT_TRUE(std::isfinite(h.value({Quantity::EstimateQd, 0, -1}, s))) << s;
  EXPECT_EQ(engine().estimatorTable().epoch, 0u);  // still the estimator the engine started with
  EXPECT_DOUBLE_EQ(engineValue(engine(), -1, "sigma_q"), 1e-3);
}

// The divergence guard's count of the tuned estimator, beside the status: none on a well-tuned
// run; the text names the count and the last reason.
TEST_F(TuningPanelTest, ShowsTheTunedEstimatorsRestarts) {
  connectSim();
  TuningPanel panel(controller_);
  controller_.runCycles(100);
  panel.refresh(true);
  EXPECT_EQ(panel.restartsText(), QStringLiteral("restarts: 0"));
  const auto* label = panel.findChild<QLabel*>(QStringLiteral("tuningRestarts"));
  ASSERT_NE(label, nullptr);
  EXPECT_EQ(label->text(), QStringLiteral("restarts: 0"));
  core::EstimateTelemetry e;
  e.restarts = 3;
  e.last_restart = core::RestartReason::ExternalTorque;
  EXPECT_EQ(TuningPanel::restartsText(e), QStringLiteral("restarts: 3 (last: external-torque)"));
}

TEST_F(TuningPanelTest, TypedEntriesAreOneStepEachAndBadTextIsRefused) {
  connectSim();
  TuningPanel panel(controller_);
  QLineEdit* edit = panel.entry("sigma_q");
  ASSERT_NE(edit, nullptr);
  const double before = engineValue(engine(), -1, "sigma_q");
  edit->setText(QStringLiteral("2.5e-4"));
  EXPECT_EQ(panel.commitEntry("sigma_q"), QString());
  edit->setText(QStringLiteral("3e-4"));
  EXPECT_EQ(panel.commitEntry("sigma_q"), QString());
  controller_.runCycles(1);
  EXPECT_EQ(panel.undoStack().count(), 2);
  EXPECT_DOUBLE_EQ(engineValue(engine(), -1, "sigma_q"), 3e-4);

  edit->setText(QStringLiteral("fast"));
  const QString error = panel.commitEntry("sigma_q");
  EXPECT_TRUE(error.contains(QStringLiteral("sigma_q: 'fast' is not a number")))
      << error.toStdString();
  EXPECT_EQ(panel.statusText(), error);
  edit->setText(QStringLiteral("5"));
  EXPECT_TRUE(panel.commitEntry("sigma_q").contains(QStringLiteral("out of range")));
  EXPECT_EQ(panel.undoStack().count(), 2);
  controller_.runCycles(1);
  EXPECT_DOUBLE_EQ(engineValue(engine(), -1, "sigma_q"), 3e-4);
  panel.undoStack().undo();
  controller_.runCycles(1);
  EXPECT_DOUBLE_EQ(engineValue(engine(), -1, "sigma_q"), 2.5e-4);
  panel.undoStack().undo();
  controller_.runCycles(1);
  EXPECT_DOUBLE_EQ(engineValue(engine(), -1, "sigma_q"), before);
}

TEST_F(TuningPanelTest, PresetsRoundTripThroughAFileAndTheirLoadIsOneStep) {
  connectSim();
  TuningPanel panel(controller_);
  ASSERT_EQ(panel.session().setComparison("ti-kf", true), QString());
  controller_.runCycles(1);
  const int tikf = panel.session().comparisonSlotOf("ti-kf");
  ASSERT_GE(tikf, 0);
  ASSERT_EQ(panel.session().setParameter(-1, "sigma_q", 7e-4), QString());
  ASSERT_EQ(panel.session().setParameter(-1, "tau_ext_rw", 0.5), QString());
  ASSERT_EQ(panel.session().setParameter(tikf, "jerk_noise", 123.0), QString());
  QTemporaryDir dir;
  const QString path = dir.filePath(QStringLiteral("mine.json"));
  ASSERT_EQ(panel.savePresetFile(path, QStringLiteral("mine")), QString());

  // Back to the device defaults (one step), then the file (one step).
  const int steps = panel.undoStack().count();
  ASSERT_EQ(panel.applyPreset(core::builtinPreset("device-default", engine().model(), 1000.0)),
            QString());
  controller_.runCycles(1);
  EXPECT_DOUBLE_EQ(engineValue(engine(), -1, "sigma_q"), defaultOf(engine(), -1, "sigma_q"));
  EXPECT_DOUBLE_EQ(engineValue(engine(), tikf, "jerk_noise"),
                   defaultOf(engine(), tikf, "jerk_noise"));
  ASSERT_EQ(panel.loadPresetFile(path), QString());
  controller_.runCycles(1);
  EXPECT_EQ(panel.undoStack().count(), steps + 2);
  EXPECT_DOUBLE_EQ(engineValue(engine(), -1, "sigma_q"), 7e-4);
  EXPECT_DOUBLE_EQ(engineValue(engine(), -1, "tau_ext_rw"), 0.5);
  EXPECT_DOUBLE_EQ(engineValue(engine(), tikf, "jerk_noise"), 123.0);

  // The paper's values are a built-in preset.
  ASSERT_EQ(panel.applyPreset(core::builtinPreset("paper", engine().model(), 1000.0)), QString());
  controller_.runCycles(1);
  EXPECT_DOUBLE_EQ(engineValue(engine(), -1, "sigma_q"), 0.1);
  EXPECT_DOUBLE_EQ(engineValue(engine(), tikf, "sigma_q"), 0.1);
  panel.undoStack().undo();  // one step back: the file's values again
  controller_.runCycles(1);
  EXPECT_DOUBLE_EQ(engineValue(engine(), -1, "sigma_q"), 7e-4);
  EXPECT_DOUBLE_EQ(engineValue(engine(), tikf, "sigma_q"), defaultOf(engine(), tikf, "sigma_q"));
}

TEST_F(TuningPanelTest, AMalformedPresetFileIsRefusedNamingFileKeyAndExpectation) {
  connectSim();
  TuningPanel panel(controller_);
  QTemporaryDir dir;
  const QString path = dir.filePath(QStringLiteral("bad.json"));
  {
    std::ofstream f(path.toStdString());
    f << R"({"format": "hapticon-estimator-preset", "version": 1, "name": "bad",
             "estimators": {"nmkf": {"sigma_q": "small"}}})";
  }
  const double before = engineValue(engine(), -1, "sigma_q");
  const QString error = panel.loadPresetFile(path);
  ASSERT_FALSE(error.isEmpty());
  EXPECT_TRUE(error.contains(path)) << error.toStdString();
  EXPECT_TRUE(error.contains(QStringLiteral("sigma_q"))) << error.toStdString();
  EXPECT_EQ(panel.statusText(), error);
  EXPECT_EQ(panel.undoStack().count(), 0);
  // A well-formed file with an unknown key and one with a value out of range.
  {
    std::ofstream f(path.toStdString());
    f << R"({"format": "hapticon-estimator-preset", "version": 1, "name": "bad",
             "estimators": {"nmkf": {"sigma_qq": 1e-3}}})";
  }
  const QString unknown = panel.loadPresetFile(path);
  EXPECT_TRUE(unknown.contains(QStringLiteral("has no parameter 'sigma_qq' (known: sigma_q")))
      << unknown.toStdString();
  {
    std::ofstream f(path.toStdString());
    f << R"({"format": "hapticon-estimator-preset", "version": 1, "name": "bad",
             "estimators": {"nmkf": {"sigma_q": 50}}})";
  }
  const QString range = panel.loadPresetFile(path);
  EXPECT_TRUE(range.contains(QStringLiteral("out of range (expected"))) << range.toStdString();
  controller_.runCycles(1);
  EXPECT_DOUBLE_EQ(engineValue(engine(), -1, "sigma_q"), before);
  EXPECT_EQ(panel.undoStack().count(), 0);
}

TEST_F(TuningPanelTest, AutoTuneResultIsOneUndoStep) {
  connectSim();
  TuningPanel panel(controller_);
  EXPECT_TRUE(panel.startAutotune(5.0).contains(QStringLiteral("expected at least")));
  controller_.runCycles(2000);
  panel.setAutotuneBudget(3, 4);
  const double sigma = engineValue(engine(), -1, "sigma_q");
  const double rw = engineValue(engine(), -1, "tau_ext_rw");
  ASSERT_EQ(panel.startAutotune(2.0), QString());
  EXPECT_TRUE(panel.autotuneRunning());
  ASSERT_TRUE(QTest::qWaitFor([&] { return !panel.autotuneRunning(); }, 60000));
  QApplication::processEvents();  // the watcher's finished() signal
  ASSERT_FALSE(panel.autotuneRunning());
  ASSERT_EQ(panel.lastAutotuneError(), QString());
  ASSERT_EQ(panel.undoStack().count(), 1);
  controller_.runCycles(1);
  const double sigma_tuned = engineValue(engine(), -1, "sigma_q");
  const double rw_tuned = engineValue(engine(), -1, "tau_ext_rw");
  EXPECT_TRUE(sigma_tuned != sigma || rw_tuned != rw);
  panel.undoStack().undo();
  controller_.runCycles(1);
  EXPECT_DOUBLE_EQ(engineValue(engine(), -1, "sigma_q"), sigma);
  EXPECT_DOUBLE_EQ(engineValue(engine(), -1, "tau_ext_rw"), rw);
}

TEST_F(TuningPanelTest, RendersOffscreenWithComparisonsAndScores) {
  MainWindow window(session_);
  TuningPanel* panel = addTuningPanel(window, controller_);
  ASSERT_TRUE(window.showPanel(QStringLiteral("tuning")));
  window.resize(1600, 1000);
  window.show();
  QApplication::processEvents();
  EXPECT_FALSE(panel->statusText().isEmpty());  // "Connect a device ..."
  connectSim();
  ASSERT_EQ(panel->session().setComparison("ti-kf", true), QString());
  ASSERT_EQ(panel->session().setComparison("fd-lpf", true), QString());
  controller_.runCycles(3000);
  panel->refresh(true);
  panel->refreshScores();
  QApplication::processEvents();
  EXPECT_EQ(panel->scoreTable()->rowCount(), 3);
  EXPECT_EQ(panel->scoreTable()->item(0, 0)->text(), QStringLiteral("nmkf (primary)"));
  EXPECT_NE(panel->scoreTable()->item(0, 1)->text(), QStringLiteral("\u2014"));  // truth known
  EXPECT_EQ(panel->scoreTable()->item(2, 6)->text(), QStringLiteral("n/a"));     // fd-lpf: none
  EXPECT_GT(panel->feed().pointCount(0), 0u);
  ASSERT_EQ(panel->feed().series(0).size(), 4u);  // the truth and three estimators
  EXPECT_TRUE(panel->feed().series(0)[0].truth);
  EXPECT_EQ(panel->feed().series(0)[1].signal, (SignalId{Quantity::EstimateQ, 0, -1}));
  const QImage image = window.grab().toImage();
  EXPECT_FALSE(image.isNull());
  // The Edit menu carries the panel's undo / redo with the standard shortcuts.
  QAction* undo = window.findChild<QAction*>(QStringLiteral("actionUndo"));
  ASSERT_NE(undo, nullptr);
  EXPECT_EQ(undo->shortcut(), QKeySequence(QKeySequence::Undo));
  EXPECT_TRUE(ownWarnings(warnings_).isEmpty()) << ownWarnings(warnings_).join('\n').toStdString();
  window.hide();
  controller_.disconnectDevice();
  QApplication::processEvents();
  EXPECT_TRUE(panel->statusText().startsWith(QStringLiteral("Connect a device")));
}

}  // namespace
}  // namespace hapticon::ui
