// SPDX-License-Identifier: MIT
#include "hapticon/ui/calibration/calibration_panel.hpp"

#include <QCheckBox>
#include <QFile>
#include <QFileDialog>
#include <QFont>
#include <QFormLayout>
#include <QGridLayout>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QLabel>
#include <QProgressBar>
#include <QPushButton>
#include <QScrollArea>
#include <QSpinBox>
#include <QSplitter>
#include <QTableWidget>
#include <QVBoxLayout>
#include <cmath>
#include <exception>
#include <string>

#include "hapticon/ui/calibration/calibration_plots.hpp"
#include "hapticon/ui/calibration/calibration_report.hpp"
#include "hapticon/ui/calibration/calibration_runner.hpp"
#include "hapticon/ui/session/device_session.hpp"
#include "hapticon/ui/session/engine_controller.hpp"
#include "hapticon/ui/shell/main_window.hpp"

namespace hapticon::ui {

namespace {

const char* kRed = "color: #c0171d; font-weight: bold;";
const char* kGreen = "color: #1b7a2e; font-weight: bold;";

QTableWidgetItem* cell(const QString& text, Qt::Alignment align = Qt::AlignRight) {
  auto* item = new QTableWidgetItem(text);
  item->setTextAlignment(align | Qt::AlignVCenter);
  item->setFlags(Qt::ItemIsEnabled | Qt::ItemIsSelectable);
  return item;
}

}  // namespace

CalibrationPanel::CalibrationPanel(DeviceSession& session, EngineController& controller,
                                   QWidget* parent)
    : QWidget(parent), session_(session), controller_(controller) {
  runner_ = new CalibrationRunner(controller_, this);

  // Left: the steps, the confirmation, Start / Cancel and the progress.
  auto* steps_box = new QGroupBox(QStringLiteral("Steps"));
  auto* steps = new QGridLayout(steps_box);
  steps->setColumnStretch(0, 1);
  const std::array<const char*, 4> names = {"calibrationHoming", "calibrationGravity",
                                            "calibrationFriction", "calibrationCheck"};
  for (int k = 0; k < 4; ++k) {
    auto* box = new QCheckBox;
    box->setObjectName(QString::fromLatin1(names[std::size_t(k)]));
    box->setChecked(k < 3);
    auto* time = new QLabel;
    time->setAlignment(Qt::AlignRight | Qt::AlignVCenter);
    auto* text = new QLabel;
    text->setWordWrap(true);
    text->setStyleSheet(QStringLiteral("color: #555; margin-left: 18px;"));
    step_boxes_[std::size_t(k)] = box;
    step_times_[std::size_t(k)] = time;
    step_texts_[std::size_t(k)] = text;
    steps->addWidget(box, 2 * k, 0);
    steps->addWidget(time, 2 * k, 1);
    steps->addWidget(text, 2 * k + 1, 0, 1, 2);
    connect(box, &QCheckBox::toggled, this, [this] {
      refreshPlan();
      refreshControls();
    });
  }
  poses_ = new QSpinBox;
  poses_->setObjectName(QStringLiteral("calibrationPoses"));
  poses_->setRange(20, 60);
  poses_->setValue(20);
  seed_ = new QSpinBox;
  seed_->setObjectName(QStringLiteral("calibrationSeed"));
  seed_->setRange(1, 1000000);
  seed_->setToolTip(QStringLiteral("Seed of the poses' plan"));
  auto* form = new QFormLayout;
  form->addRow(QStringLiteral("Gravity poses:"), poses_);
  form->addRow(QStringLiteral("Seed:"), seed_);
  steps->addLayout(form, 8, 0, 1, 2);
  total_label_ = new QLabel;
  total_label_->setObjectName(QStringLiteral("calibrationTotal"));
  steps->addWidget(total_label_, 9, 0, 1, 2);
  connect(poses_, &QSpinBox::valueChanged, this, [this] { refreshPlan(); });
  connect(seed_, &QSpinBox::valueChanged, this, [this] { refreshPlan(); });

  auto* run_box = new QGroupBox(QStringLiteral("Run"));
  auto* run = new QVBoxLayout(run_box);
  scenario_warning_ = new QLabel;
  scenario_warning_->setWordWrap(true);
  scenario_warning_->setStyleSheet(QString::fromLatin1(kRed));
  scenario_warning_->hide();
  hands_off_ = new QCheckBox(QStringLiteral("Hands off the device"));
  hands_off_->setObjectName(QStringLiteral("calibrationHandsOff"));
  hands_off_->setStyleSheet(QStringLiteral("QCheckBox { font-weight: bold; }"));
  auto* hands_off_text = new QLabel(
      QStringLiteral("The device moves by itself, into its stops and over the workspace. Nobody "
                     "holds it, and the e-stop (F12) is at hand."));
  hands_off_text->setWordWrap(true);
  hands_off_text->setStyleSheet(QStringLiteral("color: #555; margin-left: 18px;"));
  start_button_ = new QPushButton(QStringLiteral("Start"));
  start_button_->setObjectName(QStringLiteral("calibrationStart"));
  cancel_button_ = new QPushButton(QStringLiteral("Cancel"));
  cancel_button_->setObjectName(QStringLiteral("calibrationCancel"));
  auto* buttons = new QHBoxLayout;
  buttons->addWidget(start_button_);
  buttons->addWidget(cancel_button_);
  progress_ = new QProgressBar;
  progress_->setObjectName(QStringLiteral("calibrationProgress"));
  progress_->setRange(0, 1000);
  progress_->setValue(0);
  progress_->setTextVisible(false);
  phase_label_ = new QLabel;
  phase_label_->setObjectName(QStringLiteral("calibrationPhase"));
  message_label_ = new QLabel;
  message_label_->setObjectName(QStringLiteral("calibrationMessage"));
  message_label_->setWordWrap(true);
  run->addWidget(scenario_warning_);
  run->addWidget(hands_off_);
  run->addWidget(hands_off_text);
  run->addLayout(buttons);
  run->addWidget(progress_);
  run->addWidget(phase_label_);
  run->addWidget(message_label_);
  connect(hands_off_, &QCheckBox::toggled, this, [this] { refreshControls(); });
  connect(start_button_, &QPushButton::clicked, this, [this] { start(); });
  connect(cancel_button_, &QPushButton::clicked, this, &CalibrationPanel::cancel);

  auto* left_widget = new QWidget;
  auto* left = new QVBoxLayout(left_widget);
  left->setContentsMargins(0, 0, 0, 0);
  left->addWidget(steps_box);
  left->addWidget(run_box);
  left->addStretch(1);
  auto* left_scroll = new QScrollArea;
  left_scroll->setWidget(left_widget);
  left_scroll->setWidgetResizable(true);
  left_scroll->setFrameShape(QFrame::NoFrame);
  left_scroll->setHorizontalScrollBarPolicy(Qt::ScrollBarAlwaysOff);
  left_scroll->setMinimumWidth(340);
  left_scroll->setMaximumWidth(400);

  // Right: the live plots over the result.
  live_plots_ = new CalibrationLivePlots(controller_);
  auto* result_box = new QGroupBox(QStringLiteral("Result"));
  auto* result = new QVBoxLayout(result_box);
  table_ = new QTableWidget(0, 5);
  table_->setObjectName(QStringLiteral("calibrationTable"));
  table_->setHorizontalHeaderLabels({QStringLiteral("Parameter"), QStringLiteral("Nominal"),
                                     QStringLiteral("Identified"), QStringLiteral("±σ"),
                                     QStringLiteral("Unit")});
  table_->verticalHeader()->hide();
  table_->horizontalHeader()->setSectionResizeMode(0, QHeaderView::Stretch);
  for (int c = 1; c < 5; ++c)
    table_->horizontalHeader()->setSectionResizeMode(c, QHeaderView::ResizeToContents);
  table_->setSelectionBehavior(QAbstractItemView::SelectRows);
  table_->setWordWrap(false);
  table_->verticalHeader()->setSectionResizeMode(QHeaderView::Fixed);
  table_->verticalHeader()->setDefaultSectionSize(table_->fontMetrics().height() + 6);
  table_->setMinimumWidth(420);
  residual_plot_ = new CalibrationResidualPlot;
  auto* result_split = new QSplitter(Qt::Horizontal);
  result_split->addWidget(table_);
  result_split->addWidget(residual_plot_);
  result_split->setStretchFactor(0, 3);
  result_split->setStretchFactor(1, 2);
  result_split->setSizes({560, 340});
  check_label_ = new QLabel;
  check_label_->setObjectName(QStringLiteral("calibrationCheckResult"));
  check_label_->setWordWrap(true);
  failures_label_ = new QLabel;
  failures_label_->setObjectName(QStringLiteral("calibrationFailures"));
  failures_label_->setWordWrap(true);
  failures_label_->setStyleSheet(QString::fromLatin1(kRed));
  apply_button_ = new QPushButton(QStringLiteral("Apply"));
  apply_button_->setObjectName(QStringLiteral("calibrationApply"));
  apply_button_->setToolTip(QStringLiteral("Reconnect the engine with the calibrated description"));
  revert_button_ = new QPushButton(QStringLiteral("Revert to the previous description"));
  revert_button_->setObjectName(QStringLiteral("calibrationRevert"));
  save_button_ = new QPushButton(QStringLiteral("Save as…"));
  save_button_->setObjectName(QStringLiteral("calibrationSave"));
  discard_button_ = new QPushButton(QStringLiteral("Discard"));
  discard_button_->setObjectName(QStringLiteral("calibrationDiscard"));
  auto* result_buttons = new QHBoxLayout;
  result_buttons->addWidget(apply_button_);
  result_buttons->addWidget(revert_button_);
  result_buttons->addWidget(save_button_);
  result_buttons->addWidget(discard_button_);
  result_buttons->addStretch(1);
  result->addWidget(result_split, 1);
  result->addWidget(check_label_);
  result->addWidget(failures_label_);
  result->addLayout(result_buttons);
  connect(apply_button_, &QPushButton::clicked, this, [this] { apply(); });
  connect(revert_button_, &QPushButton::clicked, this, [this] { revert(); });
  connect(save_button_, &QPushButton::clicked, this, &CalibrationPanel::chooseSaveFile);
  connect(discard_button_, &QPushButton::clicked, this, &CalibrationPanel::discard);

  auto* right = new QSplitter(Qt::Vertical);
  right->addWidget(live_plots_);
  right->addWidget(result_box);
  right->setStretchFactor(0, 1);
  right->setStretchFactor(1, 1);

  auto* layout = new QHBoxLayout(this);
  layout->addWidget(left_scroll);
  layout->addWidget(right, 1);

  connect(runner_, &CalibrationRunner::stateChanged, this, &CalibrationPanel::onRunnerState);
  connect(runner_, &CalibrationRunner::progressChanged, this, &CalibrationPanel::refreshProgress);
  connect(&controller_, &EngineController::engineChanged, this, [this] {
    refreshPlan();
    refreshControls();
  });
  connect(&controller_, &EngineController::statusChanged, this, &CalibrationPanel::refreshControls);
  refreshPlan();
  showResult();
  refreshControls();
}

core::CalibrationSettings CalibrationPanel::settings() const {
  core::CalibrationSettings s;
  s.steps = core::CalibrationSteps{step_boxes_[0]->isChecked(), step_boxes_[1]->isChecked(),
                                   step_boxes_[2]->isChecked(), step_boxes_[3]->isChecked()};
  s.gravity_poses = poses_->value();
  s.seed = static_cast<std::uint64_t>(seed_->value());
  return s;
}

void CalibrationPanel::refreshPlan() {
  const core::Engine* engine = controller_.engine();
  const core::DeviceModel& model = engine ? engine->model() : session_.model();
  const double rate = engine ? engine->options().rate_hz : 1000.0;
  const core::CalibrationSettings s = settings();
  const std::vector<CalibrationStepInfo> info = calibrationSteps(model, s, rate);
  for (std::size_t k = 0; k < info.size(); ++k) {
    step_boxes_[k]->setText(info[k].title);
    step_boxes_[k]->setToolTip(info[k].description);
    step_times_[k]->setText(info[k].planned_s >= 0.0 ? formatDuration(info[k].planned_s)
                                                     : QStringLiteral("no plan"));
    step_times_[k]->setToolTip(info[k].planned_s >= 0.0 ? QStringLiteral("planned device time")
                                                        : info[k].error);
    step_texts_[k]->setText(info[k].description);
  }
  QString error;
  const bool any = s.steps.homing || s.steps.gravity || s.steps.friction || s.steps.check;
  const double total = any ? plannedCalibrationTime(model, s, rate, &error) : -1.0;
  total_label_->setText(total >= 0.0
                            ? QStringLiteral("Planned device time: %1 (settling may take longer)")
                                  .arg(formatDuration(total))
                            : (any ? QStringLiteral("No plan: ") + error
                                   : QStringLiteral("Choose at least one step")));
}

void CalibrationPanel::refreshControls() {
  const bool connected = controller_.engine() != nullptr;
  const bool busy = runner_->busy();
  const core::CalibrationSettings s = settings();
  const bool mixed = s.steps.check && (s.steps.homing || s.steps.gravity || s.steps.friction);
  const bool any = s.steps.homing || s.steps.gravity || s.steps.friction || s.steps.check;
  // A calibration that cannot be valid does not start (a simulated hand moving the handle).
  const char* refusal = calibrationRefusal(controller_);
  start_button_->setEnabled(connected && !busy && hands_off_->isChecked() && any && !mixed &&
                            refusal == nullptr);
  start_button_->setToolTip(!connected                 ? QStringLiteral("Connect the device first")
                            : refusal != nullptr       ? QString::fromUtf8(refusal)
                            : !hands_off_->isChecked() ? QStringLiteral("Confirm hands off first")
                            : mixed ? QStringLiteral("Run the check alone, after Apply")
                                    : QString());
  cancel_button_->setEnabled(busy && runner_->state() != CalibrationRunner::State::Identifying);
  for (QCheckBox* b : step_boxes_)
    b->setEnabled(!busy);
  poses_->setEnabled(!busy);
  seed_->setEnabled(!busy);
  // Why Start is off, beside it: the device's own reason.
  const QString warning = refusal != nullptr
                              ? QStringLiteral("Start is off: ") + QString::fromUtf8(refusal) + "."
                              : QString();
  scenario_warning_->setText(warning);
  scenario_warning_->setVisible(!warning.isEmpty());
  const bool finished = runner_->state() == CalibrationRunner::State::Finished;
  const bool identified = finished && !runner_->checkOnly();
  const bool ok = identified && runner_->result().ok();
  apply_button_->setEnabled(ok && connected && !applied_);
  save_button_->setEnabled(identified);
  save_button_->setToolTip(identified && !ok ? QStringLiteral("The result failed its checks")
                                             : QString());
  revert_button_->setEnabled(previous_.has_value() && !busy);
  discard_button_->setEnabled(!busy && runner_->state() != CalibrationRunner::State::Idle);
}

void CalibrationPanel::refreshProgress() {
  progress_->setValue(int(std::lround(1000.0 * runner_->progress())));
  const QString phase = runner_->phase();
  phase_label_->setText(phase.isEmpty() ? QString()
                                        : QStringLiteral("Phase: %1 (%2 %)")
                                              .arg(phase)
                                              .arg(std::lround(100.0 * runner_->progress())));
}

void CalibrationPanel::onRunnerState() {
  using State = CalibrationRunner::State;
  switch (runner_->state()) {
    case State::Preparing:
      showMessage(QStringLiteral("Preparing: safety margin widened, force on"), false);
      break;
    case State::Running:
      showMessage(QStringLiteral("Running: the device moves by itself"), false);
      break;
    case State::Restoring:
      showMessage(QStringLiteral("Force off, safety limits back"), false);
      break;
    case State::Identifying:
      showMessage(QStringLiteral("Identifying…"), false);
      break;
    case State::Finished:
      hands_off_->setChecked(false);  // confirm again before the next run
      applied_ = false;
      if (runner_->checkOnly()) recordCheck();
      showMessage(runner_->result().ok() ? QStringLiteral("Done: review the result")
                                         : QStringLiteral("Done, but the result failed its "
                                                          "quality checks"),
                  !runner_->result().ok());
      break;
    case State::Aborted:
      hands_off_->setChecked(false);
      showMessage(QStringLiteral("Aborted: ") + runner_->reason(), true);
      break;
    case State::Idle:
      showMessage(QString(), false);
      break;
  }
  refreshProgress();
  showResult();
  refreshControls();
}

void CalibrationPanel::showResult() {
  const bool finished = runner_->state() == CalibrationRunner::State::Finished;
  const core::CalibrationResult empty;
  const core::CalibrationResult& r = finished ? runner_->result() : empty;
  const std::vector<CalibrationRow> rows = calibrationRows(runner_->nominal(), r);
  table_->setRowCount(0);
  QString group;
  for (const CalibrationRow& row : rows) {
    if (row.group != group) {
      group = row.group;
      const int g = table_->rowCount();
      table_->insertRow(g);
      auto* head = cell(group, Qt::AlignLeft);
      QFont f = head->font();
      f.setBold(true);
      head->setFont(f);
      table_->setItem(g, 0, head);
      table_->setSpan(g, 0, 1, 5);
    }
    const int i = table_->rowCount();
    table_->insertRow(i);
    table_->setItem(i, 0, cell(row.parameter, Qt::AlignLeft));
    table_->setItem(i, 1, cell(row.nominal));
    auto* id = cell(row.identified);
    id->setData(Qt::UserRole, row.identified_value);
    table_->setItem(i, 2, id);
    table_->setItem(i, 3, cell(row.sigma));
    table_->setItem(i, 4, cell(row.unit, Qt::AlignLeft));
  }
  residual_plot_->setResult(r.gravity);
  residual_plot_->setVisible(!finished || r.gravity.done || !r.check.done);
  const QStringList check = checkLines(r.check);
  check_label_->setText(check.join(QStringLiteral("\n")));
  check_label_->setStyleSheet(check.isEmpty()  ? QString()
                              : r.check.passed ? QString::fromLatin1(kGreen)
                                               : QString::fromLatin1(kRed));
  QStringList failures;
  for (const std::string& f : r.failures)
    failures << QString::fromStdString(f);
  failures_label_->setText(
      failures.isEmpty() ? QString()
                         : QStringLiteral("Quality checks failed (nothing may be saved):\n• ") +
                               failures.join(QStringLiteral("\n• ")));
  failures_label_->setVisible(!failures.isEmpty());
  if (finished && r.ok() && !runner_->checkOnly()) {
    check_label_->setText(
        (check.isEmpty() ? QString() : check.join(QStringLiteral("\n")) + QStringLiteral("\n")) +
        QStringLiteral("All quality checks passed (device time %1).")
            .arg(formatDuration(r.duration_s)));
    if (check.isEmpty()) check_label_->setStyleSheet(QString::fromLatin1(kGreen));
  }
}

void CalibrationPanel::recordCheck() {
  // The verdict goes into the description's calibration section (the Device panel shows it).
  const core::DeviceModel& current = session_.model();
  if (current.calibration.json.empty()) return;
  core::DeviceModel m = current;
  m.calibration.json = withCheckRecorded(current.calibration.json, runner_->result().check);
  session_.setModel(std::move(m));
}

QString CalibrationPanel::start() {
  if (!hands_off_->isChecked()) {
    showMessage(QStringLiteral("Confirm hands off first"), true);
    return message();
  }
  const QString error = runner_->start(settings());
  if (!error.isEmpty()) showMessage(error, true);
  return error;
}

void CalibrationPanel::cancel() {
  runner_->cancel();
}

QString CalibrationPanel::apply() {
  const bool ok = runner_->state() == CalibrationRunner::State::Finished && !runner_->checkOnly() &&
                  runner_->result().ok();
  if (!ok) {
    showMessage(QStringLiteral("Apply: no calibration result that passed its checks"), true);
    return message();
  }
  if (controller_.engine() == nullptr) {
    showMessage(QStringLiteral("Apply: not connected"), true);
    return message();
  }
  core::DeviceModel before = session_.model();
  const ConnectionSettings settings = controller_.settings();
  session_.setModel(runner_->result().calibrated);
  const QString error = controller_.connectDevice(settings);
  if (!error.isEmpty()) {
    session_.setModel(std::move(before));
    showMessage(QStringLiteral("Apply: ") + error, true);
    return message();
  }
  previous_ = std::move(before);
  applied_ = true;
  showMessage(QStringLiteral("Applied: the engine runs the calibrated description (Revert puts "
                             "the previous one back)"),
              false);
  refreshControls();
  return {};
}

QString CalibrationPanel::revert() {
  if (!previous_) return QStringLiteral("nothing to revert");
  if (runner_->busy()) return QStringLiteral("a calibration is running");
  core::DeviceModel calibrated = session_.model();
  session_.setModel(*previous_);
  if (controller_.engine() != nullptr) {
    const QString error = controller_.connectDevice(controller_.settings());
    if (!error.isEmpty()) {
      session_.setModel(std::move(calibrated));
      showMessage(QStringLiteral("Revert: ") + error, true);
      return message();
    }
  }
  previous_.reset();
  applied_ = false;
  showMessage(QStringLiteral("Reverted to the previous description"), false);
  refreshControls();
  return {};
}

QString CalibrationPanel::saveResultAs(const QString& path) {
  const bool identified =
      runner_->state() == CalibrationRunner::State::Finished && !runner_->checkOnly();
  if (!identified) {
    showMessage(QStringLiteral("Save: no calibration result"), true);
    return message();
  }
  const core::CalibrationResult& r = runner_->result();
  if (!r.ok()) {
    showMessage(QStringLiteral("Save refused: the result failed its quality checks (%1)")
                    .arg(QString::fromStdString(r.failures.front())),
                true);
    return message();
  }
  std::string text;
  try {
    text = core::deviceModelToJson(r.calibrated);
    core::parseDeviceModel(text, path.toStdString());  // what any reader will get: it must load
  } catch (const std::exception& e) {
    showMessage(QStringLiteral("Save: ") + QString::fromUtf8(e.what()), true);
    return message();
  }
  QFile f(path);
  if (!f.open(QIODevice::WriteOnly | QIODevice::Truncate) ||
      f.write(text.data(), qint64(text.size())) != qint64(text.size())) {
    showMessage(QStringLiteral("Save: cannot write '%1': %2").arg(path, f.errorString()), true);
    return message();
  }
  f.close();
  showMessage(QStringLiteral("Saved %1").arg(path), false);
  return {};
}

void CalibrationPanel::chooseSaveFile() {
  if (runner_->state() != CalibrationRunner::State::Finished || !runner_->result().ok()) {
    saveResultAs(QString());  // says why
    return;
  }
  const QString path = QFileDialog::getSaveFileName(
      this, QStringLiteral("Save the calibrated description"), QStringLiteral("calibrated.json"),
      QStringLiteral("Device descriptions (*.json)"));
  if (!path.isEmpty()) saveResultAs(path);
}

void CalibrationPanel::discard() {
  runner_->discard();
}

QString CalibrationPanel::message() const {
  return message_label_->text();
}

QString CalibrationPanel::failuresText() const {
  return failures_label_->text();
}

void CalibrationPanel::showMessage(const QString& text, bool error) {
  message_label_->setText(text);
  message_label_->setStyleSheet(error ? QString::fromLatin1(kRed) : QString());
}

CalibrationPanel* addCalibrationPanel(MainWindow& window, DeviceSession& session,
                                      EngineController& controller) {
  auto* panel = new CalibrationPanel(session, controller);
  window.addPanel(QString::fromLatin1(CalibrationPanel::kId), QStringLiteral("Calibration"), panel);
  return panel;
}

}  // namespace hapticon::ui
