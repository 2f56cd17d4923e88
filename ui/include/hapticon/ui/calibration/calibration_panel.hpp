// SPDX-License-Identifier: MIT
#pragma once
// CalibrationPanel: the Calibration tab (id "calibration"; docs/console.md, "Calibration"). The
// steps (homing, gravity, friction, check) with what each does and its planned device time, a
// hands-off confirmation that must be ticked before Start, Start / Cancel, the progress and phase
// of the run, live plots of the joint angles and torques, then the result: the table of
// identified values beside the nominal ones, the gravity residuals per pose, the check's verdict
// and the failed quality checks in red; Apply (reconnects the engine with the calibrated
// description), Revert to the previous description, Save as… (refused for a failed result) and
// Discard. The run itself is CalibrationRunner's; the panel holds no physics.
//
// Threads: GUI thread only.

#include <QString>
#include <QWidget>
#include <array>
#include <optional>

#include "hapticon/core/calibration/calibration_program.hpp"
#include "hapticon/core/model/device_model.hpp"

class QCheckBox;
class QLabel;
class QProgressBar;
class QPushButton;
class QSpinBox;
class QTableWidget;

namespace hapticon::ui {

class CalibrationLivePlots;
class CalibrationResidualPlot;
class CalibrationRunner;
class DeviceSession;
class EngineController;
class MainWindow;

class CalibrationPanel : public QWidget {
  Q_OBJECT

 public:
  static constexpr const char* kId = "calibration";

  CalibrationPanel(DeviceSession& session, EngineController& controller, QWidget* parent = nullptr);

  // The settings shown (steps, poses, seed).
  core::CalibrationSettings settings() const;
  // The buttons' actions; each returns an empty string or why it was refused (also shown).
  QString start();
  void cancel();
  // Reconnects the engine with the calibrated description (the previous one is kept for
  // revert()).
  QString apply();
  QString revert();
  // Writes the calibrated description (core::deviceModelToJson); refused when the result
  // failed its quality checks or nothing was identified.
  QString saveResultAs(const QString& path);
  void discard();

  CalibrationRunner& runner() const { return *runner_; }
  QCheckBox* stepBox(int step) const { return step_boxes_[std::size_t(step)]; }
  QCheckBox* handsOffBox() const { return hands_off_; }
  QSpinBox* posesBox() const { return poses_; }
  QPushButton* startButton() const { return start_button_; }
  QPushButton* cancelButton() const { return cancel_button_; }
  QPushButton* applyButton() const { return apply_button_; }
  QPushButton* revertButton() const { return revert_button_; }
  QPushButton* saveButton() const { return save_button_; }
  QTableWidget* resultTable() const { return table_; }
  CalibrationResidualPlot* residualPlot() const { return residual_plot_; }
  QString message() const;
  QString failuresText() const;

 private:
  void refreshPlan();
  void refreshControls();
  void refreshProgress();
  void onRunnerState();
  void showResult();
  void recordCheck();
  void showMessage(const QString& text, bool error);
  void chooseSaveFile();

  DeviceSession& session_;
  EngineController& controller_;
  CalibrationRunner* runner_ = nullptr;
  std::array<QCheckBox*, 4> step_boxes_{};
  std::array<QLabel*, 4> step_times_{};
  std::array<QLabel*, 4> step_texts_{};
  QSpinBox* poses_ = nullptr;
  QSpinBox* seed_ = nullptr;
  QLabel* total_label_ = nullptr;
  QLabel* scenario_warning_ = nullptr;
  QCheckBox* hands_off_ = nullptr;
  QPushButton* start_button_ = nullptr;
  QPushButton* cancel_button_ = nullptr;
  QProgressBar* progress_ = nullptr;
  QLabel* phase_label_ = nullptr;
  QLabel* message_label_ = nullptr;
  CalibrationLivePlots* live_plots_ = nullptr;
  QTableWidget* table_ = nullptr;
  CalibrationResidualPlot* residual_plot_ = nullptr;
  QLabel* check_label_ = nullptr;
  QLabel* failures_label_ = nullptr;
  QPushButton* apply_button_ = nullptr;
  QPushButton* revert_button_ = nullptr;
  QPushButton* save_button_ = nullptr;
  QPushButton* discard_button_ = nullptr;
  std::optional<core::DeviceModel> previous_;  // what Apply replaced
  bool applied_ = false;
};

// Adds the Calibration tab to the window.
CalibrationPanel* addCalibrationPanel(MainWindow& window, DeviceSession& session,
                                      EngineController& controller);

}  // namespace hapticon::ui
