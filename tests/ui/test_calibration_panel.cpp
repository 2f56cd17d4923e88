// SPDX-License-Identifier: MIT
// The Calibration tab end to end on a stepped simulated engine (deterministic: cycles, not
// time) whose plant is an as-built unit (the sim backend's plant_device): Start waits for the
// hands-off confirmation, a homing run through the panel finds the unit's encoder zeros (checked
// against the unit's own offsets, not the identification's output), Save as writes a
// description that loads and refuses a result that failed its checks, Apply reconnects with the
// calibrated description and Revert puts the previous one back, Cancel aborts with zero torque,
// and the Device panel shows the calibration status.
#include <gtest/gtest.h>

#include <QAction>
#include <QCheckBox>
#include <QFile>
#include <QLabel>
#include <QPushButton>
#include <QTableWidget>
#include <QTemporaryDir>
#include <QTest>
#include <QToolButton>
#include <cmath>
#include <fstream>
#include <string>

#include "hapticon/core/calibration/calibration.hpp"
#include "hapticon/core/model/device_model.hpp"
#include "hapticon/core/simulation/as_built.hpp"
#include "hapticon/ui/calibration/calibration_panel.hpp"
#include "hapticon/ui/calibration/calibration_plots.hpp"
#include "hapticon/ui/calibration/calibration_report.hpp"
#include "hapticon/ui/calibration/calibration_runner.hpp"
#include "hapticon/ui/device/device_panel.hpp"
#include "hapticon/ui/session/device_session.hpp"
#include "hapticon/ui/session/engine_controller.hpp"
#include "hapticon/ui/shell/emergency_stop.hpp"
#include "modal_probe.hpp"
#include "qt_app.hpp"

namespace hapticon::ui {
namespace {

constexpr double kRadToArcsec = 180.0 / core::kPi * 3600.0;

class CalibrationPanelTest : public ::testing::Test {
 protected:
  CalibrationPanelTest() : session_(core::DeviceModel{}) { test::qtApp(); }

  // Writes `unit` and connects a stepped simulator whose plant follows it.
  void connectUnit(const core::DeviceModel& unit) {
    ASSERT_TRUE(dir_.isValid());
    const std::string path = dir_.filePath(QStringLiteral("unit.json")).toStdString();
    std::ofstream(path) << core::deviceModelToJson(unit);
    ConnectionSettings s;
    s.backend = "sim";
    s.config.rate_hz = 1000.0;
    s.config.seed = 3;
    s.config.options = {
        {"scenario", "static"}, {"scenario_controller", "0"}, {"plant_device", path}};
    s.mode = EngineMode::Stepped;
    s.try_realtime = false;
    ASSERT_EQ(controller_.connectDevice(s), QString());
    // Force is off: the unit sinks onto its stops under gravity; let it come to rest (a program
    // started on a moving device aborts on its speed check).
    controller_.runCycles(5000);
  }
  void homingOnly(CalibrationPanel& panel) {
    panel.stepBox(0)->setChecked(true);
    for (int k = 1; k < 4; ++k)
      panel.stepBox(k)->setChecked(false);
  }
  // Steps the engine until the run is over (generous bound: a homing run is ~20k cycles).
  bool runToEnd(CalibrationPanel& panel) {
    return QTest::qWaitFor(
        [&] {
          controller_.runCycles(1000);
          panel.runner().poll();
          return !panel.runner().busy();
        },
        300000);
  }
  // The identified value [deg] of a parameter row of the result table.
  static double identified(const QTableWidget& t, const QString& parameter) {
    for (int r = 0; r < t.rowCount(); ++r) {
      if (t.item(r, 0) != nullptr && t.item(r, 0)->text() == parameter && t.item(r, 2) != nullptr)
        return t.item(r, 2)->data(Qt::UserRole).toDouble();
    }
    return std::nan("");
  }

  DeviceSession session_;
  EngineController controller_{session_};
  QTemporaryDir dir_;
};

TEST_F(CalibrationPanelTest, StartNeedsAConnectionAndTheHandsOffConfirmation) {
  test::QtWarningGuard guard;
  CalibrationPanel panel(session_, controller_);
  EXPECT_FALSE(panel.startButton()->isEnabled());
  panel.handsOffBox()->setChecked(true);
  EXPECT_FALSE(panel.startButton()->isEnabled()) << "not connected";
  panel.handsOffBox()->setChecked(false);
  connectUnit(core::makeAsBuiltUnit(core::DeviceModel{}, 7));
  EXPECT_FALSE(panel.startButton()->isEnabled());
  EXPECT_NE(panel.start(), QString());
  EXPECT_EQ(panel.runner().state(), CalibrationRunner::State::Idle);
  panel.handsOffBox()->setChecked(true);
  EXPECT_TRUE(panel.startButton()->isEnabled());
  // The check verifies the description the engine runs: alone only.
  panel.stepBox(3)->setChecked(true);
  EXPECT_FALSE(panel.startButton()->isEnabled());
  homingOnly(panel);
  EXPECT_TRUE(panel.startButton()->isEnabled());
  EXPECT_TRUE(guard.warnings().isEmpty()) << guard.warnings().join('\n').toStdString();
}

TEST_F(CalibrationPanelTest, StartIsOffWithTheReasonWhileASimulatedHandMovesTheHandle) {
  // The operator scenario: a hand moves the handle, so no calibration on it can be valid. Start
  // stays off (not just a warning beside it), says why, and a start by other means is refused.
  CalibrationPanel panel(session_, controller_);
  ConnectionSettings s;
  s.backend = "sim";
  s.config.rate_hz = 1000.0;
  s.config.options = {{"scenario", "operator"}, {"scenario_controller", "0"}};
  s.mode = EngineMode::Stepped;
  s.try_realtime = false;
  ASSERT_EQ(controller_.connectDevice(s), QString());
  controller_.runCycles(10);
  panel.handsOffBox()->setChecked(true);
  homingOnly(panel);
  EXPECT_FALSE(panel.startButton()->isEnabled());
  EXPECT_TRUE(panel.startButton()->toolTip().contains(QStringLiteral("static")))
      << panel.startButton()->toolTip().toStdString();
  bool reason_shown = false;
  for (const QLabel* l : panel.findChildren<QLabel*>())
    reason_shown |=
        l->isVisibleTo(&panel) && l->text().contains(QStringLiteral("moves the handle"));
  EXPECT_TRUE(reason_shown);
  EXPECT_TRUE(panel.start().contains(QStringLiteral("moves the handle")))
      << panel.message().toStdString();
  EXPECT_EQ(panel.runner().state(), CalibrationRunner::State::Idle);
  EXPECT_TRUE(panel.runner().start(panel.settings()).contains(QStringLiteral("moves the handle")));
  EXPECT_FALSE(controller_.status().force_enabled);
}

TEST_F(CalibrationPanelTest, PlannedTimesComeFromTheProgram) {
  CalibrationPanel panel(session_, controller_);
  const auto steps = calibrationSteps(session_.model(), panel.settings(), 1000.0);
  ASSERT_EQ(steps.size(), 4u);
  core::CalibrationSettings s = panel.settings();
  s.steps = core::CalibrationSteps{false, true, false, false};
  const core::CalibrationProgram gravity(session_.model(), s, 1000.0);
  EXPECT_DOUBLE_EQ(steps[1].planned_s, gravity.plannedDuration());
  for (const auto& st : steps)
    EXPECT_GT(st.planned_s, 0.0) << st.id.toStdString() << ": " << st.error.toStdString();
}

TEST_F(CalibrationPanelTest, HomingRunFindsTheEncoderZerosOfAnAsBuiltUnit) {
  test::QtWarningGuard guard;
  const core::DeviceModel unit = core::makeAsBuiltUnit(core::DeviceModel{}, 7);
  ASSERT_GT(unit.encoders.zero_offset.cwiseAbs().maxCoeff(), 0.01);  // offsets worth finding
  CalibrationPanel panel(session_, controller_);
  DevicePanel device(controller_);
  connectUnit(unit);
  homingOnly(panel);
  panel.handsOffBox()->setChecked(true);
  QTest::mouseClick(panel.startButton(), Qt::LeftButton);
  EXPECT_TRUE(panel.runner().busy());
  EXPECT_FALSE(panel.startButton()->isEnabled());
  ASSERT_TRUE(runToEnd(panel));
  ASSERT_EQ(panel.runner().state(), CalibrationRunner::State::Finished)
      << panel.runner().reason().toStdString();
  EXPECT_FALSE(panel.handsOffBox()->isChecked()) << "confirm again before the next run";
  EXPECT_TRUE(panel.runner().result().ok()) << panel.failuresText().toStdString();
  EXPECT_FALSE(controller_.engine()->status().force_enabled);

  for (int j = 0; j < core::kAllJoints; ++j) {
    const double shown =
        identified(*panel.resultTable(), QStringLiteral("q%1 zero offset").arg(j + 1));
    ASSERT_TRUE(std::isfinite(shown)) << "joint " << j + 1;
    EXPECT_LT(std::abs(shown * 3600.0 - unit.encoders.zero_offset(j) * kRadToArcsec), 200.0)
        << "joint " << j + 1;
  }

  // Save as: the file loads and carries the offsets and the calibration time.
  const QString out = dir_.filePath(QStringLiteral("calibrated.json"));
  ASSERT_EQ(panel.saveResultAs(out), QString());
  const LoadResult loaded = loadDeviceDescription(out.toStdString());
  ASSERT_TRUE(loaded.ok()) << loaded.error;
  EXPECT_NE(loaded.model->calibration.json.find("time_utc"), std::string::npos);
  // The file holds degrees: the round trip rad -> deg -> rad is exact to rounding only.
  EXPECT_LT(
      (loaded.model->encoders.zero_offset - panel.runner().result().calibrated.encoders.zero_offset)
          .cwiseAbs()
          .maxCoeff(),
      1e-12);

  // The Save as… dialog (the calibration's one): with force on, F12 inside it stops the device
  // in the next cycle with zero torque, and it has the red button (docs/console.md).
  {
    QAction estop;
    QObject::connect(&estop, &QAction::triggered, &controller_,
                     [this] { controller_.emergencyStop(); });
    EmergencyStopGuard stop_guard(estop, nullptr);
    ASSERT_EQ(controller_.enableForce(true), QString());
    controller_.runCycles(3);
    ASSERT_TRUE(controller_.status().force_enabled);
    bool stopped = false, has_button = false;
    test::ModalProbe probe([&](QWidget& dialog, int) {
      has_button = dialog.findChild<QToolButton*>(QStringLiteral("dialogEmergencyStopButton"));
      QTest::keyClick(dialog.focusWidget() ? dialog.focusWidget() : &dialog, Qt::Key_F12);
      controller_.runCycles(1);
      stopped = controller_.status().state == core::DeviceState::Fault &&
                controller_.status().last_fault.code == core::FaultCode::EStop &&
                controller_.latest().tau.isZero();
      QMetaObject::invokeMethod(&dialog, "reject", Qt::QueuedConnection);
    });
    panel.saveButton()->click();
    EXPECT_EQ(probe.seen(), QStringList{QStringLiteral("Save the calibrated description")});
    EXPECT_TRUE(has_button);
    EXPECT_TRUE(stopped);
    ASSERT_EQ(controller_.resetFault(), QString());
    controller_.runCycles(2);
  }

  // Apply reconnects with the calibrated description; Revert puts the nominal back.
  EXPECT_FALSE(calibrationStatus(session_.model()).calibrated);
  ASSERT_EQ(panel.apply(), QString());
  ASSERT_NE(controller_.engine(), nullptr);
  EXPECT_EQ(controller_.engine()->model().encoders.zero_offset,
            panel.runner().result().calibrated.encoders.zero_offset);
  const CalibrationStatus st = calibrationStatus(session_.model());
  EXPECT_TRUE(st.calibrated);
  EXPECT_TRUE(st.summary.startsWith(QStringLiteral("calibrated 20"))) << st.summary.toStdString();
  const auto* label = device.findChild<QLabel*>(QStringLiteral("deviceCalibration"));
  ASSERT_NE(label, nullptr);
  EXPECT_TRUE(label->text().contains(st.summary)) << label->text().toStdString();
  EXPECT_TRUE(panel.revertButton()->isEnabled());
  ASSERT_EQ(panel.revert(), QString());
  EXPECT_TRUE(controller_.engine()->model().encoders.zero_offset.isZero());
  EXPECT_FALSE(calibrationStatus(session_.model()).calibrated);
  EXPECT_TRUE(guard.warnings().isEmpty()) << guard.warnings().join('\n').toStdString();
}

TEST_F(CalibrationPanelTest, SaveAsRefusesAResultThatFailedItsChecks) {
  // A unit whose joint 1 stops are 0.5 deg closer together than the limits say: the homing's
  // range check must fail (tolerance 2 x 150 arcsec + 0.05 deg).
  core::DeviceModel unit = core::makeAsBuiltUnit(core::DeviceModel{}, 7);
  unit.limits.upper(0) -= core::degToRad(0.5);
  CalibrationPanel panel(session_, controller_);
  connectUnit(unit);
  homingOnly(panel);
  panel.handsOffBox()->setChecked(true);
  ASSERT_EQ(panel.start(), QString());
  ASSERT_TRUE(runToEnd(panel));
  ASSERT_EQ(panel.runner().state(), CalibrationRunner::State::Finished)
      << panel.runner().reason().toStdString();
  ASSERT_FALSE(panel.runner().result().ok());
  EXPECT_TRUE(panel.failuresText().contains(QStringLiteral("joint 1's stops")))
      << panel.failuresText().toStdString();
  EXPECT_FALSE(panel.applyButton()->isEnabled());
  const QString out = dir_.filePath(QStringLiteral("failed.json"));
  EXPECT_TRUE(panel.saveResultAs(out).startsWith(QStringLiteral("Save refused: the result failed")))
      << panel.message().toStdString();
  EXPECT_FALSE(QFile::exists(out));
  EXPECT_NE(panel.apply(), QString());
  panel.discard();
  EXPECT_EQ(panel.runner().state(), CalibrationRunner::State::Idle);
  EXPECT_EQ(panel.resultTable()->rowCount(), 0);
}

TEST_F(CalibrationPanelTest, CancelAbortsWithZeroTorqueAndForceOff) {
  CalibrationPanel panel(session_, controller_);
  connectUnit(core::makeAsBuiltUnit(core::DeviceModel{}, 7));
  homingOnly(panel);
  panel.handsOffBox()->setChecked(true);
  ASSERT_EQ(panel.start(), QString());
  ASSERT_TRUE(QTest::qWaitFor(
      [&] {
        controller_.runCycles(100);
        panel.runner().poll();
        return panel.runner().state() == CalibrationRunner::State::Running &&
               panel.runner().progress() > 0.05;
      },
      60000));
  EXPECT_TRUE(controller_.latest().program_active);
  EXPECT_GT(controller_.latest().tau.cwiseAbs().maxCoeff(), 0.0) << "the program drives";
  QTest::mouseClick(panel.cancelButton(), Qt::LeftButton);
  ASSERT_TRUE(runToEnd(panel));
  EXPECT_EQ(panel.runner().state(), CalibrationRunner::State::Aborted);
  EXPECT_FALSE(panel.runner().reason().isEmpty());
  EXPECT_TRUE(panel.message().startsWith(QStringLiteral("Aborted: ")))
      << panel.message().toStdString();
  controller_.runCycles(10);
  EXPECT_FALSE(controller_.latest().program_active);
  EXPECT_FALSE(controller_.engine()->status().force_enabled);
  EXPECT_TRUE(controller_.latest().tau.isZero()) << controller_.latest().tau.transpose();
  EXPECT_EQ(panel.resultTable()->rowCount(), 0);
}

}  // namespace
}  // namespace hapticon::ui
