// SPDX-License-Identifier: MIT
#pragma once
// DevicePanel: choose a device backend and its settings, Connect / Disconnect, Enable /
// Disable force, Reset fault; shows the lifecycle state and the last fault with its reason,
// whether the loaded description is calibrated (when, and its last check),
// per-joint readouts (angle [°], motor torque [N·m], proximity to the nearer joint limit) and the
// loop timing. All of it reads EngineController's status and newest telemetry; the panel
// holds no physics.
//
// Backends appear in the panel through BackendSettingsForm objects (the simulator's, the
// CANopen form, can_settings_form.hpp, and the replay form, replay_settings_form.hpp, are built
// in; others are added with addBackendForm()). A connected replay shows its transport
// (ReplayControls: play, pause, seek, speed, loop) under the connection. A
// form turns its widgets into ConnectionSettings (backend name + key/value options). With the
// CANopen backend the panel also shows the drive table (CanDriveTableModel, fed at 5 Hz by the
// controller's CanopenLink from the master's lock-free status snapshots) and the bus counters.
//
// Threads: GUI thread only.

#include <QString>
#include <QWidget>
#include <array>
#include <vector>

#include "hapticon/core/model/device_model.hpp"
#include "hapticon/core/engine/telemetry.hpp"
#include "hapticon/ui/session/engine_controller.hpp"

class QCheckBox;
class QComboBox;
class QLabel;
class QLineEdit;
class QProgressBar;
class QPushButton;
class QSpinBox;
class QGroupBox;
class QStackedWidget;
class QTableView;
class QTableWidget;

namespace hapticon::ui {

class LoopTimingView;

// One joint's readout (Qt-free, tested without a screen).
struct JointReadout {
  double angle_deg = 0.0;     // measured angle [°]
  double torque = 0.0;        // motor torque [N·m]: written, on a replay the recorded one
  double margin_deg = 0.0;    // distance to the nearer limit [°] (negative: beyond it)
  bool nearer_upper = false;  // the nearer limit is the upper one
  double proximity = 0.0;     // 0 at mid-range, 1 at (or beyond) the nearer limit
};
JointReadout jointReadout(const core::DeviceModel& model, const core::TelemetrySample& s,
                          int joint);

// A backend's settings form.
class BackendSettingsForm : public QWidget {
  Q_OBJECT

 public:
  using QWidget::QWidget;
  // Registry key ("sim") and the name shown ("Simulator").
  virtual QString backendName() const = 0;
  virtual QString title() const = 0;
  // Fills `out` (backend, rate, seed, options). Returns an empty string or what is wrong.
  virtual QString fill(ConnectionSettings& out) const = 0;
};

// The simulator's form: scenario (core::scenarioNames()), rate 1000/2000/4000 Hz, seed,
// whether the scenario's own controller (its holding impedance or rendered floor) also acts, and
// the plant's as-built unit (a description file passed as the backend's `plant_device` option;
// empty: the plant follows the loaded description).
class SimSettingsForm : public BackendSettingsForm {
  Q_OBJECT

 public:
  explicit SimSettingsForm(QWidget* parent = nullptr);
  QString backendName() const override { return QStringLiteral("sim"); }
  QString title() const override { return QStringLiteral("Simulator"); }
  QString fill(ConnectionSettings& out) const override;

  void setScenario(const QString& name);
  void setRate(double hz);
  void setSeed(int seed);
  void setPlantDevice(const QString& path);
  QString plantDevice() const;

 private:
  void choosePlantDevice();
  QComboBox* scenario_ = nullptr;
  QComboBox* rate_ = nullptr;
  QSpinBox* seed_ = nullptr;
  QCheckBox* controller_ = nullptr;
  QLineEdit* plant_ = nullptr;
};

class CanDriveTableModel;
class CanopenLink;
class CanopenSettingsForm;
class ReplayControls;
class ReplaySettingsForm;

class DevicePanel : public QWidget {
  Q_OBJECT

 public:
  static constexpr const char* kId = "device";

  explicit DevicePanel(EngineController& controller, QWidget* parent = nullptr);

  // Adds a backend to the choice (the panel takes ownership).
  void addBackendForm(BackendSettingsForm* form);
  BackendSettingsForm* currentForm() const;
  SimSettingsForm* simForm() const { return sim_form_; }
  CanopenSettingsForm* canopenForm() const { return can_form_; }
  ReplaySettingsForm* replayForm() const { return replay_form_; }
  // The transport of a connected replay (hidden otherwise).
  ReplayControls* replayControls() const { return replay_controls_; }
  // Chooses a backend by registry name ("sim", "canopen", "replay"); false if there is no such
  // form.
  bool selectBackend(const QString& name);
  CanDriveTableModel& driveTable() const { return *drive_model_; }

  // The buttons' actions; each returns an empty string or the reason it failed (also shown).
  QString connectSelected();
  void disconnectDevice();
  QString setForce(bool on);
  QString resetFault();

 signals:
  // Shown in the status bar by the window (one line).
  void message(const QString& text);

 private:
  void refreshStatus();
  void refreshReadouts();
  void refreshDrives();
  void refreshCalibration();
  void showMessage(const QString& text, bool error);

  EngineController& controller_;
  std::vector<BackendSettingsForm*> forms_;
  SimSettingsForm* sim_form_ = nullptr;
  QComboBox* backend_box_ = nullptr;
  QStackedWidget* form_stack_ = nullptr;
  QPushButton* connect_button_ = nullptr;
  QPushButton* disconnect_button_ = nullptr;
  QPushButton* enable_button_ = nullptr;
  QPushButton* disable_button_ = nullptr;
  QPushButton* reset_button_ = nullptr;
  QLabel* state_label_ = nullptr;
  QLabel* force_label_ = nullptr;
  QLabel* fault_label_ = nullptr;
  QLabel* message_label_ = nullptr;
  QTableWidget* joints_ = nullptr;
  std::array<QProgressBar*, core::kAllJoints> bars_{};
  LoopTimingView* timing_ = nullptr;
  QLabel* calibration_label_ = nullptr;
  CanopenSettingsForm* can_form_ = nullptr;
  ReplaySettingsForm* replay_form_ = nullptr;
  ReplayControls* replay_controls_ = nullptr;
  CanopenLink* link_ = nullptr;
  QGroupBox* drives_box_ = nullptr;
  QTableView* drives_view_ = nullptr;
  CanDriveTableModel* drive_model_ = nullptr;
  QLabel* drives_summary_ = nullptr;
};

}  // namespace hapticon::ui
