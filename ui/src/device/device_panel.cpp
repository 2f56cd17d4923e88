// SPDX-License-Identifier: MIT
#include "hapticon/ui/device/device_panel.hpp"

#include <QCheckBox>
#include <QComboBox>
#include <QFileDialog>
#include <QFileInfo>
#include <QFormLayout>
#include <QGridLayout>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QLabel>
#include <QLineEdit>
#include <QProgressBar>
#include <QPushButton>
#include <QSpinBox>
#include <QStackedWidget>
#include <QTableView>
#include <QTableWidget>
#include <QVBoxLayout>
#include <algorithm>
#include <cmath>
#include <map>
#include <string>
#include <utility>

#include "hapticon/core/simulation/plant_simulator.hpp"
#include "hapticon/ui/calibration/calibration_report.hpp"
#include "hapticon/ui/can/can_drive_table.hpp"
#include "hapticon/ui/can/can_link.hpp"
#include "hapticon/ui/can/can_settings_form.hpp"
#include "hapticon/ui/device/loop_timing_view.hpp"
#include "hapticon/ui/device/replay_controls.hpp"
#include "hapticon/ui/device/replay_settings_form.hpp"
#include "hapticon/ui/session/device_session.hpp"

namespace hapticon::ui {

namespace {

const char* stateColour(core::DeviceState s) {
  switch (s) {
    case core::DeviceState::Enabled:
      return "#1b7a2e";
    case core::DeviceState::Configured:
    case core::DeviceState::Connecting:
      return "#1f5fa8";
    case core::DeviceState::Fault:
      return "#c0171d";
    case core::DeviceState::Disconnected:
      break;
  }
  return "#5a5a5a";
}

QTableWidgetItem* cell(const QString& text, Qt::Alignment align = Qt::AlignRight) {
  auto* item = new QTableWidgetItem(text);
  item->setTextAlignment(align | Qt::AlignVCenter);
  item->setFlags(Qt::ItemIsEnabled);
  return item;
}

}  // namespace

JointReadout jointReadout(const core::DeviceModel& model, const core::TelemetrySample& s,
                          int joint) {
  JointReadout r;
  const auto j = static_cast<Eigen::Index>(joint);
  const double q = s.q_meas(j);
  const double lo = model.limits.lower(j);
  const double hi = model.limits.upper(j);
  r.angle_deg = core::radToDeg(q);
  r.torque = s.tau_motor(j);
  const double to_lower = q - lo;
  const double to_upper = hi - q;
  r.nearer_upper = to_upper < to_lower;
  const double margin = std::min(to_lower, to_upper);
  r.margin_deg = core::radToDeg(margin);
  const double half = 0.5 * (hi - lo);
  r.proximity = half > 0.0 ? std::clamp(1.0 - margin / half, 0.0, 1.0) : 1.0;
  return r;
}

SimSettingsForm::SimSettingsForm(QWidget* parent) : BackendSettingsForm(parent) {
  auto* form = new QFormLayout(this);
  form->setContentsMargins(0, 0, 0, 0);
  scenario_ = new QComboBox;
  scenario_->setObjectName(QStringLiteral("simScenario"));
  for (const std::string& n : core::scenarioNames()) {
    const QString name = QString::fromStdString(n);
    scenario_->addItem(name, name);
    const auto sc = core::makeScenario(n, 1);
    scenario_->setItemData(
        scenario_->count() - 1,
        QString::fromUtf8(sc->description().data(), qsizetype(sc->description().size())),
        Qt::ToolTipRole);
  }
  rate_ = new QComboBox;
  rate_->setObjectName(QStringLiteral("simRate"));
  for (int hz : {1000, 2000, 4000})
    rate_->addItem(QStringLiteral("%1 Hz").arg(hz), hz);
  seed_ = new QSpinBox;
  seed_->setObjectName(QStringLiteral("simSeed"));
  seed_->setRange(0, 1000000000);
  seed_->setValue(1);
  seed_->setToolTip(QStringLiteral("Seed of the scenario's motion and the encoder noise"));
  controller_ = new QCheckBox(QStringLiteral("Scenario controller acts too"));
  controller_->setObjectName(QStringLiteral("simScenarioController"));
  controller_->setChecked(true);
  controller_->setToolTip(
      QStringLiteral("Apply the scenario's own controller at the simulated plant (the paper "
                     "scenario's holding impedance, the operator scenario's rendered floor), as "
                     "a second controller sharing the drives. The engine's torque adds to it."));
  form->addRow(QStringLiteral("Scenario:"), scenario_);
  form->addRow(QStringLiteral("Rate:"), rate_);
  form->addRow(QStringLiteral("Seed:"), seed_);
  plant_ = new QLineEdit;
  plant_->setObjectName(QStringLiteral("simPlantDevice"));
  plant_->setPlaceholderText(QStringLiteral("none: the loaded description"));
  plant_->setClearButtonEnabled(true);
  plant_->setToolTip(QStringLiteral(
      "The unit the simulated plant and its encoders follow (an as-built description, e.g. from "
      "hapticon-cli as-built --seed N --out unit.json); the engine knows only the loaded one"));
  auto* browse = new QPushButton(QStringLiteral("…"));
  browse->setObjectName(QStringLiteral("simPlantBrowse"));
  browse->setToolTip(QStringLiteral("Choose the as-built unit's description"));
  connect(browse, &QPushButton::clicked, this, &SimSettingsForm::choosePlantDevice);
  auto* plant_row = new QHBoxLayout;
  plant_row->addWidget(plant_, 1);
  plant_row->addWidget(browse);
  form->addRow(QString(), controller_);
  form->addRow(QStringLiteral("Plant (as-built unit):"), plant_row);
  setScenario(QStringLiteral("operator"));
}

void SimSettingsForm::setPlantDevice(const QString& path) {
  plant_->setText(path);
}

QString SimSettingsForm::plantDevice() const {
  return plant_->text().trimmed();
}

void SimSettingsForm::choosePlantDevice() {
  const QString path = QFileDialog::getOpenFileName(this, QStringLiteral("Plant: as-built unit"),
                                                    QFileInfo(plantDevice()).absolutePath(),
                                                    QStringLiteral("Device descriptions (*.json)"));
  if (!path.isEmpty()) plant_->setText(path);
}

void SimSettingsForm::setScenario(const QString& name) {
  const int i = scenario_->findData(name);
  if (i >= 0) scenario_->setCurrentIndex(i);
}

void SimSettingsForm::setRate(double hz) {
  const int i = rate_->findData(int(std::lround(hz)));
  if (i >= 0) rate_->setCurrentIndex(i);
}

void SimSettingsForm::setSeed(int seed) {
  seed_->setValue(seed);
}

QString SimSettingsForm::fill(ConnectionSettings& out) const {
  // Built as a fresh map (GCC 12 warns falsely about overlapping copies when assigning short
  // literals into map values).
  std::map<std::string, std::string> options{
      {"scenario", scenario_->currentData().toString().toStdString()},
      {"scenario_controller", std::string(1, controller_->isChecked() ? '1' : '0')}};
  out.backend = backendName().toStdString();
  out.config.rate_hz = rate_->currentData().toDouble();
  out.config.seed = static_cast<std::uint64_t>(seed_->value());
  if (!plantDevice().isEmpty()) options["plant_device"] = plantDevice().toStdString();
  out.config.options = std::move(options);
  if (!(out.config.rate_hz >= core::kMinEngineRate && out.config.rate_hz <= core::kMaxEngineRate))
    return QStringLiteral("rate out of range");
  return {};
}

DevicePanel::DevicePanel(EngineController& controller, QWidget* parent)
    : QWidget(parent), controller_(controller) {
  // Connection.
  auto* conn_box = new QGroupBox(QStringLiteral("Connection"));
  auto* conn = new QVBoxLayout(conn_box);
  auto* backend_row = new QFormLayout;
  backend_box_ = new QComboBox;
  backend_box_->setObjectName(QStringLiteral("deviceBackend"));
  backend_row->addRow(QStringLiteral("Backend:"), backend_box_);
  conn->addLayout(backend_row);
  form_stack_ = new QStackedWidget;
  conn->addWidget(form_stack_);
  auto* conn_buttons = new QHBoxLayout;
  connect_button_ = new QPushButton(QStringLiteral("Connect"));
  connect_button_->setObjectName(QStringLiteral("deviceConnect"));
  disconnect_button_ = new QPushButton(QStringLiteral("Disconnect"));
  disconnect_button_->setObjectName(QStringLiteral("deviceDisconnect"));
  conn_buttons->addWidget(connect_button_);
  conn_buttons->addWidget(disconnect_button_);
  conn->addLayout(conn_buttons);

  // Force.
  auto* force_box = new QGroupBox(QStringLiteral("Force output"));
  auto* force = new QGridLayout(force_box);
  enable_button_ = new QPushButton(QStringLiteral("Enable force"));
  enable_button_->setObjectName(QStringLiteral("deviceEnableForce"));
  enable_button_->setToolTip(
      QStringLiteral("Gravity compensation and the virtual environment act on the motors"));
  disable_button_ = new QPushButton(QStringLiteral("Disable force"));
  disable_button_->setObjectName(QStringLiteral("deviceDisableForce"));
  reset_button_ = new QPushButton(QStringLiteral("Reset fault"));
  reset_button_->setObjectName(QStringLiteral("deviceResetFault"));
  reset_button_->setToolTip(
      QStringLiteral("Clear a fault (refused while its cause persists); force stays off"));
  force->addWidget(enable_button_, 0, 0);
  force->addWidget(disable_button_, 0, 1);
  force->addWidget(reset_button_, 1, 0, 1, 2);

  // State.
  auto* state_box = new QGroupBox(QStringLiteral("State"));
  auto* state = new QVBoxLayout(state_box);
  state_label_ = new QLabel;
  state_label_->setObjectName(QStringLiteral("deviceState"));
  QFont big = state_label_->font();
  big.setPointSizeF(big.pointSizeF() * 1.6);
  big.setBold(true);
  state_label_->setFont(big);
  force_label_ = new QLabel;
  force_label_->setObjectName(QStringLiteral("deviceForce"));
  fault_label_ = new QLabel;
  fault_label_->setObjectName(QStringLiteral("deviceFault"));
  fault_label_->setWordWrap(true);
  fault_label_->setTextFormat(Qt::RichText);
  message_label_ = new QLabel;
  message_label_->setObjectName(QStringLiteral("deviceMessage"));
  message_label_->setWordWrap(true);
  state->addWidget(state_label_);
  state->addWidget(force_label_);
  state->addWidget(fault_label_);
  state->addWidget(message_label_);
  state->addStretch(1);

  // Calibration of the loaded description.
  auto* cal_box = new QGroupBox(QStringLiteral("Calibration"));
  auto* cal = new QVBoxLayout(cal_box);
  calibration_label_ = new QLabel;
  calibration_label_->setObjectName(QStringLiteral("deviceCalibration"));
  calibration_label_->setWordWrap(true);
  calibration_label_->setTextFormat(Qt::RichText);
  cal->addWidget(calibration_label_);

  replay_controls_ = new ReplayControls(controller_);

  auto* left = new QVBoxLayout;
  left->addWidget(conn_box);
  left->addWidget(replay_controls_);
  left->addWidget(force_box);
  left->addWidget(cal_box);
  left->addWidget(state_box, 1);

  // Joints.
  auto* joint_box = new QGroupBox(QStringLiteral("Joints (measured angle, motor torque)"));
  auto* jl = new QVBoxLayout(joint_box);
  joints_ = new QTableWidget(core::kAllJoints, 4);
  joints_->setObjectName(QStringLiteral("deviceJoints"));
  joints_->setHorizontalHeaderLabels(
      {QStringLiteral("Angle [\u00b0]"), QStringLiteral("Torque [N\u00b7m]"),
       QStringLiteral("To nearer limit [\u00b0]"), QStringLiteral("Limit proximity")});
  QStringList rows;
  for (int j = 0; j < core::kAllJoints; ++j)
    rows << (j == 6 ? QStringLiteral("J7 gripper") : QStringLiteral("J%1").arg(j + 1));
  joints_->setVerticalHeaderLabels(rows);
  joints_->horizontalHeader()->setSectionResizeMode(QHeaderView::Stretch);
  joints_->verticalHeader()->setSectionResizeMode(QHeaderView::Stretch);
  joints_->setSelectionMode(QAbstractItemView::NoSelection);
  joints_->setFocusPolicy(Qt::NoFocus);
  for (int j = 0; j < core::kAllJoints; ++j) {
    joints_->setItem(j, 0, cell(QStringLiteral("\u2014")));
    joints_->setItem(j, 1, cell(QStringLiteral("\u2014")));
    joints_->setItem(j, 2, cell(QStringLiteral("\u2014")));
    auto* bar = new QProgressBar;
    bar->setRange(0, 100);
    bar->setValue(0);
    bar->setFormat(QStringLiteral("%p%"));
    bar->setToolTip(QStringLiteral("0 % at mid-range, 100 % at the nearer joint limit"));
    bars_[std::size_t(j)] = bar;
    joints_->setCellWidget(j, 3, bar);
  }
  jl->addWidget(joints_);

  // Timing.
  auto* timing_box = new QGroupBox(QStringLiteral("Loop timing"));
  auto* tl = new QVBoxLayout(timing_box);
  timing_ = new LoopTimingView;
  tl->addWidget(timing_);

  // CANopen drives.
  drives_box_ = new QGroupBox(QStringLiteral("CANopen drives"));
  drives_box_->setObjectName(QStringLiteral("canDrivesBox"));
  auto* dl = new QVBoxLayout(drives_box_);
  drive_model_ = new CanDriveTableModel(this);
  drives_view_ = new QTableView;
  drives_view_->setObjectName(QStringLiteral("canDrives"));
  drives_view_->setModel(drive_model_);
  drives_view_->verticalHeader()->hide();
  drives_view_->setSelectionMode(QAbstractItemView::NoSelection);
  drives_view_->setFocusPolicy(Qt::NoFocus);
  drives_view_->horizontalHeader()->setSectionResizeMode(QHeaderView::ResizeToContents);
  drives_view_->horizontalHeader()->setSectionResizeMode(CanDriveTableModel::ColEmcy,
                                                         QHeaderView::Stretch);
  drives_view_->verticalHeader()->setSectionResizeMode(QHeaderView::Stretch);
  drives_summary_ = new QLabel;
  drives_summary_->setObjectName(QStringLiteral("canDrivesSummary"));
  drives_summary_->setTextFormat(Qt::RichText);
  drives_summary_->setWordWrap(true);
  dl->addWidget(drives_view_, 1);
  dl->addWidget(drives_summary_);

  auto* right = new QVBoxLayout;
  right->addWidget(joint_box, 3);
  right->addWidget(drives_box_, 3);
  right->addWidget(timing_box, 1);

  auto* layout = new QHBoxLayout(this);
  layout->addLayout(left, 2);
  layout->addLayout(right, 3);

  sim_form_ = new SimSettingsForm;
  addBackendForm(sim_form_);
  can_form_ = new CanopenSettingsForm(controller_.session().model());
  addBackendForm(can_form_);
  replay_form_ = new ReplaySettingsForm;
  addBackendForm(replay_form_);
  link_ = &canopenLink(controller_);
  connect(&controller_.session(), &DeviceSession::modelChanged, this, [this] {
    can_form_->setModel(controller_.session().model());
    refreshCalibration();
  });
  refreshCalibration();
  connect(link_, &CanopenLink::statusUpdated, this, &DevicePanel::refreshDrives);
  connect(link_, &CanopenLink::activeChanged, this, &DevicePanel::refreshDrives);
  connect(backend_box_, &QComboBox::currentIndexChanged, this, &DevicePanel::refreshDrives);

  connect(backend_box_, &QComboBox::currentIndexChanged, form_stack_,
          &QStackedWidget::setCurrentIndex);
  connect(connect_button_, &QPushButton::clicked, this, [this] { connectSelected(); });
  connect(disconnect_button_, &QPushButton::clicked, this, &DevicePanel::disconnectDevice);
  connect(enable_button_, &QPushButton::clicked, this, [this] { setForce(true); });
  connect(disable_button_, &QPushButton::clicked, this, [this] { setForce(false); });
  connect(reset_button_, &QPushButton::clicked, this, [this] { resetFault(); });
  connect(&controller_, &EngineController::statusChanged, this, &DevicePanel::refreshStatus);
  connect(&controller_, &EngineController::engineChanged, this, &DevicePanel::refreshStatus);
  connect(&controller_, &EngineController::telemetryUpdated, this, [this] {
    if (isVisible()) refreshReadouts();
  });
  connect(&controller_, &EngineController::commandFinished, this,
          [this](const QString& type, bool ok, const QString& text) {
            showMessage(type + QStringLiteral(": ") + text, !ok);
          });
  refreshStatus();
  refreshDrives();
}

bool DevicePanel::selectBackend(const QString& name) {
  const int i = backend_box_->findData(name);
  if (i < 0) return false;
  backend_box_->setCurrentIndex(i);
  return true;
}

void DevicePanel::refreshDrives() {
  const bool active = link_->active();
  drives_box_->setVisible(active || currentForm() == can_form_);
  if (!link_->hasStatus()) {
    drive_model_->clear();
    drives_summary_->setText(
        QStringLiteral("Not connected: the table fills once the CANopen "
                       "master runs."));
    return;
  }
  const device::CanopenStatus& s = link_->status();
  drive_model_->setStatus(s, link_->busNames(), active);
  QStringList buses;
  for (int b = 0; b < s.bus_count; ++b) {
    const device::BusStatusView& v = s.buses[std::size_t(b)];
    const QString name = b < int(link_->busNames().size())
                             ? QString::fromStdString(link_->busNames()[std::size_t(b)])
                             : QStringLiteral("bus %1").arg(b);
    const QString state = !active || !v.connected
                              ? QStringLiteral("<span style='color:#c0171d'>not connected</span>")
                          : v.bus_off ? QStringLiteral("<span style='color:#c0171d'>bus-off</span>")
                                      : QStringLiteral("ok");
    buses << QStringLiteral(
                 "<b>%1</b> (%2): %3, load %4 % (worst %5 %), tx %6 / rx %7, "
                 "errors %8, tx dropped %9")
                 .arg(name.toHtmlEscaped(),
                      QString::fromLatin1(v.interface_name.data()).toHtmlEscaped(), state)
                 .arg(100.0 * v.load_unstuffed, 0, 'f', 1)
                 .arg(100.0 * v.load_worst, 0, 'f', 1)
                 .arg(v.counters.tx_frames)
                 .arg(v.counters.rx_frames)
                 .arg(v.counters.rx_errors + v.counters.io_errors + v.counters.malformed)
                 .arg(v.counters.tx_dropped);
  }
  QString head;
  if (s.fault) {
    head = QStringLiteral("<span style='color:#c0171d'><b>Master fault: %1</b> %2</span><br>")
               .arg(QString::fromUtf8(s.fault_reason).toHtmlEscaped(),
                    QString::fromUtf8(s.fault_detail.data()).toHtmlEscaped());
  } else if (s.enabling) {
    head = QStringLiteral("<b>Enabling the drives…</b><br>");
  }
  drives_summary_->setText(head + buses.join(QStringLiteral("<br>")));
}

void DevicePanel::addBackendForm(BackendSettingsForm* form) {
  forms_.push_back(form);
  form_stack_->addWidget(form);
  backend_box_->addItem(form->title(), form->backendName());
}

BackendSettingsForm* DevicePanel::currentForm() const {
  const int i = backend_box_->currentIndex();
  return i >= 0 && i < int(forms_.size()) ? forms_[std::size_t(i)] : nullptr;
}

void DevicePanel::showMessage(const QString& text, bool error) {
  message_label_->setText(text);
  message_label_->setStyleSheet(error ? QStringLiteral("color: #c0171d;") : QString());
  emit message(text);
}

QString DevicePanel::connectSelected() {
  BackendSettingsForm* form = currentForm();
  if (form == nullptr) return QStringLiteral("no backend chosen");
  ConnectionSettings settings;
  QString error = form->fill(settings);
  if (error.isEmpty()) error = controller_.connectDevice(settings);
  if (!error.isEmpty()) {
    showMessage(error, true);
    return error;
  }
  showMessage(QStringLiteral("Connected to %1 at %2 Hz")
                  .arg(form->title())
                  .arg(controller_.status().rate_hz, 0, 'f', 0),
              false);
  return {};
}

void DevicePanel::disconnectDevice() {
  controller_.disconnectDevice();
  showMessage(QStringLiteral("Disconnected"), false);
}

QString DevicePanel::setForce(bool on) {
  const QString error = controller_.enableForce(on);
  if (!error.isEmpty()) showMessage(error, true);
  return error;
}

QString DevicePanel::resetFault() {
  const QString error = controller_.resetFault();
  if (!error.isEmpty()) showMessage(error, true);
  return error;
}

void DevicePanel::refreshStatus() {
  const ControllerStatus& s = controller_.status();
  const bool connected = controller_.engine() != nullptr;
  backend_box_->setEnabled(!connected);
  form_stack_->setEnabled(!connected);
  connect_button_->setEnabled(!connected);
  disconnect_button_->setEnabled(connected);
  // A device that cannot apply force (a replay) says why on the button.
  const char* no_force =
      controller_.backend() != nullptr ? controller_.backend()->forceRefusal() : nullptr;
  enable_button_->setEnabled(connected && s.state == core::DeviceState::Enabled &&
                             !s.force_enabled && no_force == nullptr);
  enable_button_->setToolTip(
      no_force != nullptr
          ? QString::fromUtf8(no_force)
          : QStringLiteral("Gravity compensation and the virtual environment act on the motors"));
  disable_button_->setEnabled(connected && s.force_enabled);
  reset_button_->setEnabled(connected && s.state == core::DeviceState::Fault);

  state_label_->setText(stateText(s.state).toUpper());
  state_label_->setStyleSheet(
      QStringLiteral("color: %1;").arg(QString::fromLatin1(stateColour(s.state))));
  force_label_->setText(connected ? (s.force_enabled ? QStringLiteral("Force output: ON")
                                                     : QStringLiteral("Force output: off"))
                                  : QStringLiteral("Not connected"));
  force_label_->setStyleSheet(s.force_enabled ? QStringLiteral("color: #b35900; font-weight: bold;")
                                              : QString());
  if (s.has_last_fault) {
    const bool active = s.state == core::DeviceState::Fault;
    fault_label_->setText(
        QStringLiteral("<span style='color:%1; font-weight:bold;'>%2 fault: %3</span><br>%4")
            .arg(active ? QStringLiteral("#c0171d") : QStringLiteral("#7a4a00"),
                 active ? QStringLiteral("Active") : QStringLiteral("Last"),
                 QString::fromLatin1(core::toString(s.last_fault.code)),
                 s.last_fault_text.toHtmlEscaped()));
  } else {
    fault_label_->setText(QStringLiteral("No fault"));
  }
  timing_->display(s, connected, controller_.settings().mode == EngineMode::RealTime);
}

void DevicePanel::refreshReadouts() {
  if (!controller_.hasLatest()) return;
  const core::TelemetrySample& t = controller_.latest();
  const core::DeviceModel& model = controller_.session().model();
  for (int j = 0; j < core::kAllJoints; ++j) {
    const JointReadout r = jointReadout(model, t, j);
    joints_->item(j, 0)->setText(QString::number(r.angle_deg, 'f', 2));
    joints_->item(j, 1)->setText(QString::number(r.torque, 'f', 4));
    joints_->item(j, 2)->setText(
        QString::number(r.margin_deg, 'f', 1) +
        (r.nearer_upper ? QStringLiteral(" (upper)") : QStringLiteral(" (lower)")));
    QProgressBar* bar = bars_[std::size_t(j)];
    bar->setValue(int(std::lround(100.0 * r.proximity)));
    // Restyle only when the band changes (style sheets are costly to apply).
    const int band = r.proximity > 0.9 ? 2 : r.proximity > 0.7 ? 1 : 0;
    if (bar->property("band").toInt() != band + 1) {
      bar->setProperty("band", band + 1);
      static const char* const colours[] = {"#3a8d3f", "#d08000", "#c0171d"};
      bar->setStyleSheet(QStringLiteral("QProgressBar::chunk { background: %1; }")
                             .arg(QString::fromLatin1(colours[band])));
    }
  }
}

void DevicePanel::refreshCalibration() {
  const CalibrationStatus c = calibrationStatus(controller_.session().model());
  QString html = QStringLiteral("<b style=\"color:%1\">%2</b>")
                     .arg(c.calibrated ? QStringLiteral("#1b7a2e") : QStringLiteral("#5a5a5a"),
                          c.summary.toHtmlEscaped());
  for (const QString& d : c.details) {
    const bool failed =
        c.has_check && !c.check_passed && d.startsWith(QStringLiteral("last check"));
    html +=
        failed
            ? QStringLiteral("<br><span style=\"color:#c0171d\">%1</span>").arg(d.toHtmlEscaped())
            : QStringLiteral("<br>%1").arg(d.toHtmlEscaped());
  }
  calibration_label_->setText(html);
}

}  // namespace hapticon::ui
