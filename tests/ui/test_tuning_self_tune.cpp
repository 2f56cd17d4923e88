// SPDX-License-Identifier: MIT
// The Tuning tab and the estimators' self-tuning, on a stepped simulated engine (deterministic:
// the engine runs the posted searches after each cycle): the adaptive parameters' sliders and
// typed values follow the primary's telemetry without pinning anything, a slider move and a
// preset pin their keys, the state button and "Release all" give them back, and the check boxes
// reach the engine.
#include <gtest/gtest.h>

#include <QCheckBox>
#include <QLabel>
#include <QLineEdit>
#include <QPushButton>
#include <QSlider>
#include <QToolButton>
#include <cmath>
#include <string>

#include "hapticon/core/engine/engine.hpp"
#include "hapticon/core/estimation/estimator_presets.hpp"
#include "hapticon/core/model/device_model.hpp"
#include "hapticon/ui/session/device_session.hpp"
#include "hapticon/ui/session/engine_controller.hpp"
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
  s.estimator = "ti-kf";  // the cheapest self-tuning filter: fast searches
  return s;
}

QStringList ownWarnings(const test::QtWarningGuard& guard) {
  QStringList out;
  for (const QString& w : guard.warnings()) {
    if (!w.startsWith(QStringLiteral("QStandardPaths:"))) out << w;
  }
  return out;
}

class TuningSelfTuneTest : public ::testing::Test {
 protected:
  TuningSelfTuneTest() : session_(core::DeviceModel{}) { test::qtApp(); }
  void connectSim() {
    ASSERT_EQ(controller_.connectDevice(steppedSim()), QString());
    controller_.runCycles(200);
    ASSERT_NE(controller_.engine(), nullptr);
  }
  core::Engine& engine() { return *controller_.engine(); }
  double engineValue(const std::string& key) {
    const core::EstimatorSelfTune st = engine().estimatorSelfTune(-1);
    for (std::size_t i = 0; i < st.schema.size(); ++i) {
      if (st.schema[i].key == key) return st.values[i];
    }
    return std::nan("");
  }
  bool enginePinned(const std::string& key) {
    const core::EstimatorSelfTune st = engine().estimatorSelfTune(-1);
    for (std::size_t i = 0; i < st.schema.size(); ++i) {
      if (st.schema[i].key == key) return st.pinned[i];
    }
    return false;
  }
  // Runs cycles in chunks, as the console's 30 Hz drain sees them.
  void run(int cycles) {
    for (int done = 0; done < cycles; done += 33)
      controller_.runCycles(33);
  }

  DeviceSession session_;
  EngineController controller_{session_};
  test::QtWarningGuard warnings_;
};

TEST_F(TuningSelfTuneTest, AdaptingValuesFollowTheTelemetryWithoutPinning) {
  connectSim();
  TuningPanel panel(controller_);
  QSlider* slider = panel.slider("jerk_noise");
  QLineEdit* entry = panel.entry("jerk_noise");
  QToolButton* pin = panel.pinButton("jerk_noise");
  ASSERT_NE(slider, nullptr);
  ASSERT_NE(pin, nullptr);
  EXPECT_EQ(panel.pinButton("bias_p0"), nullptr);  // not adaptive
  EXPECT_EQ(pin->text(), QStringLiteral("auto"));
  const int start = slider->value();
  const core::ParameterInfo* info = panel.session().info(-1, "jerk_noise");
  ASSERT_NE(info, nullptr);

  run(3300);  // the first result is applied 3 s after the start
  const double adapted = engineValue("jerk_noise");
  EXPECT_NE(adapted, info->default_value);
  EXPECT_EQ(slider->value(), sliderPosition(*info, adapted));
  EXPECT_NE(slider->value(), start);
  EXPECT_EQ(entry->text(), formatParameterValue(static_cast<float>(adapted)));
  // Following the values is not an operator change: nothing pinned, nothing to undo.
  EXPECT_FALSE(enginePinned("jerk_noise"));
  EXPECT_EQ(pin->text(), QStringLiteral("auto"));
  EXPECT_EQ(panel.undoStack().count(), 0);
  const QString status = panel.selfTuneStatusText();
  EXPECT_TRUE(status.startsWith(QStringLiteral("self-tuning: 1 tune, last at t = 3.0 s")))
      << status.toStdString();
  EXPECT_TRUE(status.endsWith(QStringLiteral("adapting"))) << status.toStdString();
  EXPECT_TRUE(ownWarnings(warnings_).isEmpty()) << ownWarnings(warnings_).join('\n').toStdString();
}

TEST_F(TuningSelfTuneTest, ASliderMoveOrAPresetPinsAndReleaseUnpins) {
  connectSim();
  TuningPanel panel(controller_);
  QSlider* slider = panel.slider("sigma_q");
  QToolButton* pin = panel.pinButton("sigma_q");
  ASSERT_NE(slider, nullptr);
  ASSERT_NE(pin, nullptr);
  slider->setValue(slider->value() + 100);
  controller_.runCycles(2);
  EXPECT_TRUE(enginePinned("sigma_q"));
  EXPECT_EQ(pin->text(), QStringLiteral("pinned"));
  EXPECT_TRUE(pin->isChecked());
  const double pinned_value = engineValue("sigma_q");
  const double jerk = engineValue("jerk_noise");

  // The self-tuning moves the free key and leaves the pinned one alone.
  run(3300);
  EXPECT_GE(engine().estimatorSelfTune(-1).status.tunes, 1u);
  EXPECT_EQ(engineValue("sigma_q"), pinned_value);
  EXPECT_NE(engineValue("jerk_noise"), jerk);
  EXPECT_EQ(pin->text(), QStringLiteral("pinned"));
  EXPECT_EQ(panel.pinButton("jerk_noise")->text(), QStringLiteral("auto"));

  pin->click();  // release
  controller_.runCycles(2);
  EXPECT_FALSE(enginePinned("sigma_q"));
  EXPECT_EQ(pin->text(), QStringLiteral("auto"));
  EXPECT_EQ(panel.undoStack().count(), 1);  // the slider move; the release is not a step

  // Clicking "auto" pins the value in force.
  const double now = engineValue("jerk_noise");
  panel.pinButton("jerk_noise")->click();
  controller_.runCycles(2);
  EXPECT_TRUE(enginePinned("jerk_noise"));
  // The value shown (the telemetry's float) is the one pinned.
  EXPECT_NEAR(engineValue("jerk_noise"), now, 1e-6 * now);
  EXPECT_EQ(panel.pinButton("jerk_noise")->text(), QStringLiteral("pinned"));

  // A preset pins the keys it sets; Release all gives every one back.
  ASSERT_EQ(panel.applyPreset(core::builtinPreset("paper", core::DeviceModel{}, 1000.0)),
            QString());
  controller_.runCycles(2);
  EXPECT_TRUE(enginePinned("sigma_q"));
  EXPECT_EQ(panel.pinButton("sigma_q")->text(), QStringLiteral("pinned"));
  auto* release_all = panel.findChild<QPushButton*>(QStringLiteral("tuningReleaseAll"));
  ASSERT_NE(release_all, nullptr);
  EXPECT_TRUE(release_all->isEnabled());
  release_all->click();
  controller_.runCycles(2);
  EXPECT_FALSE(enginePinned("sigma_q"));
  EXPECT_FALSE(enginePinned("jerk_noise"));
  EXPECT_EQ(panel.pinButton("sigma_q")->text(), QStringLiteral("auto"));
  EXPECT_FALSE(release_all->isEnabled());
  EXPECT_TRUE(ownWarnings(warnings_).isEmpty()) << ownWarnings(warnings_).join('\n').toStdString();
}

TEST_F(TuningSelfTuneTest, TheCheckBoxesReachTheEngine) {
  connectSim();
  TuningPanel panel(controller_);
  auto* adapt = panel.findChild<QCheckBox*>(QStringLiteral("tuningSelfTune"));
  auto* with_force = panel.findChild<QCheckBox*>(QStringLiteral("tuningAdaptWithForce"));
  ASSERT_NE(adapt, nullptr);
  ASSERT_NE(with_force, nullptr);
  EXPECT_TRUE(adapt->isChecked());
  EXPECT_FALSE(with_force->isChecked());

  // Force output on: held.
  ASSERT_EQ(controller_.enableForce(true), QString());
  controller_.runCycles(40);
  EXPECT_TRUE(engine().estimatorSelfTune(-1).status.held);
  EXPECT_TRUE(panel.selfTuneStatusText().endsWith(QStringLiteral("held (force output on)")))
      << panel.selfTuneStatusText().toStdString();
  with_force->click();
  controller_.runCycles(40);
  EXPECT_TRUE(engine().status().adapt_with_force);
  EXPECT_FALSE(engine().estimatorSelfTune(-1).status.held);
  EXPECT_TRUE(with_force->isChecked());
  EXPECT_TRUE(panel.selfTuneStatusText().endsWith(QStringLiteral("adapting")));

  adapt->click();  // off: the values freeze
  controller_.runCycles(40);
  EXPECT_FALSE(engine().estimatorSelfTune(-1).status.enabled);
  EXPECT_TRUE(panel.selfTuneStatusText().endsWith(QStringLiteral("off (values frozen)")))
      << panel.selfTuneStatusText().toStdString();
  EXPECT_EQ(panel.undoStack().count(), 1);  // `adapt` is a tuning change
  panel.undoStack().undo();
  controller_.runCycles(40);
  EXPECT_TRUE(engine().estimatorSelfTune(-1).status.enabled);
  EXPECT_TRUE(adapt->isChecked());

  // An estimator without self-tuning says so.
  ASSERT_EQ(panel.session().setPrimaryEstimator("fd-lpf"), QString());
  controller_.runCycles(40);
  EXPECT_FALSE(adapt->isEnabled());
  EXPECT_TRUE(panel.selfTuneStatusText().contains(QStringLiteral("not available for fd-lpf")))
      << panel.selfTuneStatusText().toStdString();
  EXPECT_TRUE(ownWarnings(warnings_).isEmpty()) << ownWarnings(warnings_).join('\n').toStdString();
}

}  // namespace
}  // namespace hapticon::ui
