// SPDX-License-Identifier: MIT
#include "hapticon/ui/tuning/tuning_panel.hpp"

#include <QAction>
#include <QCheckBox>
#include <QComboBox>
#include <QElapsedTimer>
#include <QGridLayout>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QLabel>
#include <QMenu>
#include <QMenuBar>
#include <QScrollArea>
#include <QShowEvent>
#include <QSplitter>
#include <QTimer>
#include <QVBoxLayout>
#include <algorithm>

#include "hapticon/ui/session/engine_controller.hpp"
#include "hapticon/ui/shell/main_window.hpp"
#include "hapticon/ui/tuning/tuning_autotune_box.hpp"
#include "hapticon/ui/tuning/tuning_parameter_box.hpp"
#include "hapticon/ui/tuning/tuning_plots.hpp"
#include "hapticon/ui/tuning/tuning_preset_box.hpp"
#include "hapticon/ui/tuning/tuning_score_table.hpp"
#include "hapticon/ui/tuning/tuning_self_tune_box.hpp"
#include "tuning/tuning_detail.hpp"

namespace hapticon::ui {

TuningPanel::TuningPanel(EngineController& controller, QWidget* parent)
    : QWidget(parent), controller_(controller), session_(controller) {
  auto* left = new QWidget;
  auto* left_layout = new QVBoxLayout(left);
  left_layout->setContentsMargins(0, 0, 4, 0);
  left_layout->addWidget(buildEstimatorBox());
  parameters_ = new TuningParameterBox(session_);
  self_tune_ = new TuningSelfTuneBox(session_, [this] { return parameters_->tunedSlot(); });
  // The filter's state first (self-tuning, restarts), so that it shows without scrolling at the
  // console's minimum size; then the values, the presets and the auto-tune.
  left_layout->addWidget(self_tune_);
  restarts_label_ = new QLabel(QStringLiteral("restarts: 0"));
  restarts_label_->setObjectName(QStringLiteral("tuningRestarts"));
  restarts_label_->setToolTip(
      QStringLiteral("Divergence guard: how often the tuned estimator restarted from the "
                     "measurement since it was built, and why the last time (docs/estimators.md)"));
  left_layout->addWidget(restarts_label_);
  left_layout->addWidget(parameters_);
  presets_ = new TuningPresetBox(controller_, session_);
  left_layout->addWidget(presets_);
  autotune_ = new TuningAutotuneBox(controller_, session_);
  left_layout->addWidget(autotune_);
  status_label_ = new QLabel;
  status_label_->setObjectName(QStringLiteral("tuningStatus"));
  status_label_->setWordWrap(true);
  status_label_->setTextInteractionFlags(Qt::TextSelectableByMouse);
  left_layout->addWidget(status_label_);
  left_layout->addStretch(1);
  auto* scroll = new QScrollArea;
  scroll->setWidget(left);
  scroll->setWidgetResizable(true);
  scroll->setFrameShape(QFrame::NoFrame);
  scroll->setMinimumWidth(360);

  // The controls left, the plots and scores right, with a divider the operator can move; the
  // controls start at the width of their rows and the plots take what the window adds.
  auto* split = new QSplitter(Qt::Horizontal);
  split->setObjectName(QStringLiteral("tuningSplitter"));
  split->addWidget(scroll);
  plots_ = new TuningPlots(controller_, session_);
  split->addWidget(plots_);
  split->setStretchFactor(0, 0);
  split->setStretchFactor(1, 1);
  split->setChildrenCollapsible(false);
  split->setSizes({580, 1020});
  auto* layout = new QHBoxLayout(this);
  layout->setContentsMargins(6, 6, 6, 6);
  layout->addWidget(split);

  connect(parameters_, &TuningParameterBox::message, this, &TuningPanel::showMessage);
  connect(presets_, &TuningPresetBox::message, this, &TuningPanel::showMessage);
  connect(self_tune_, &TuningSelfTuneBox::message, this, &TuningPanel::showMessage);
  connect(autotune_, &TuningAutotuneBox::message, this, &TuningPanel::showMessage);
  connect(autotune_, &TuningAutotuneBox::startRequested, this,
          [this](double seconds) { startAutotune(seconds); });
  connect(plots_, &TuningPlots::jointChanged, this, [this] { refreshScores(); });
  connect(&session_, &TuningSession::slotsChanged, this, &TuningPanel::rebuildEstimatorChoice);
  connect(&session_, &TuningSession::message, this, &TuningPanel::showMessage);
  connect(&controller_, &EngineController::telemetryUpdated, this, [this] { refresh(); });
  connect(&controller_, &EngineController::engineChanged, this, [this] {
    cancelAutotune();
    presets_->refreshList();
    refresh(true);
  });
  score_timer_ = new QTimer(this);
  score_timer_->setInterval(250);
  connect(score_timer_, &QTimer::timeout, this, [this] {
    if (isVisible()) refreshScores();
  });
  score_timer_->start();

  presets_->refreshList();
  rebuildEstimatorChoice();
}

QWidget* TuningPanel::buildEstimatorBox() {
  auto* box = new QGroupBox(QStringLiteral("Estimators"));
  auto* grid = new QGridLayout(box);
  grid->addWidget(new QLabel(QStringLiteral("Primary:")), 0, 0);
  primary_box_ = new QComboBox;
  primary_box_->setObjectName(QStringLiteral("tuningPrimary"));
  primary_box_->setToolTip(
      QStringLiteral("The estimator whose output feeds the control law (restarts it)"));
  for (const std::string& n : core::estimatorNames())
    primary_box_->addItem(QString::fromStdString(n));
  grid->addWidget(primary_box_, 0, 1);
  grid->addWidget(new QLabel(QStringLiteral("Compare:")), 1, 0, Qt::AlignTop);
  compare_box_ = new QWidget;
  auto* checks = new QGridLayout(compare_box_);
  checks->setContentsMargins(0, 0, 0, 0);
  int i = 0;
  for (const std::string& n : core::estimatorNames()) {
    auto* c = new QCheckBox(QString::fromStdString(n));
    c->setObjectName(QStringLiteral("tuningCompare_%1").arg(QString::fromStdString(n)));
    c->setToolTip(QStringLiteral("Run %1 beside the primary on the same samples (a comparison "
                                 "slot; its output is plotted and scored, not used)")
                      .arg(QString::fromStdString(n)));
    checks->addWidget(c, i / 4, i % 4);
    compare_checks_.push_back(c);
    connect(c, &QCheckBox::toggled, this, [this, n](bool on) {
      if (updating_) return;
      const QString error = session_.setComparison(n, on);
      if (!error.isEmpty()) showMessage(error, true);
    });
    ++i;
  }
  grid->addWidget(compare_box_, 1, 1);
  grid->setColumnStretch(1, 1);
  connect(primary_box_, &QComboBox::activated, this, [this](int) {
    if (updating_) return;
    const std::string name = primary_box_->currentText().toStdString();
    const TuningSession::Slot* p = session_.slot(-1);
    if (p != nullptr && p->estimator == name) return;
    const QString error = session_.setPrimaryEstimator(name);
    if (!error.isEmpty()) showMessage(error, true);
  });
  return box;
}

void TuningPanel::rebuildEstimatorChoice() {
  updating_ = true;
  const bool on = session_.connected();
  const TuningSession::Slot* primary = session_.slot(-1);
  if (primary != nullptr) {
    primary_box_->setCurrentText(QString::fromStdString(primary->estimator));
  }
  for (QCheckBox* c : compare_checks_)
    c->setChecked(session_.comparisonSlotOf(c->text().toStdString()) >= 0);
  parameters_->rebuildSlots(on);
  primary_box_->setEnabled(on);
  compare_box_->setEnabled(on);
  presets_->setChoiceEnabled(on);
  autotune_->setStartEnabled(on);
  updating_ = false;
  if (!on) {
    showMessage(QStringLiteral("Connect a device (Device tab, or --connect sim) to tune its "
                               "estimators."),
                false);
  } else if (status_label_->text().startsWith(QStringLiteral("Connect a device"))) {
    showMessage(QString(), false);
  }
  parameters_->rebuildRows();
  self_tune_->refresh();
  plots_->rebuildSeries();
  refresh(true);
}

// ------------------------------------------------------------------ the pieces' API

int TuningPanel::tunedSlot() const {
  return parameters_->tunedSlot();
}

void TuningPanel::setTunedSlot(int slot) {
  parameters_->setTunedSlot(slot);
  self_tune_->refresh();
}

QToolButton* TuningPanel::pinButton(const std::string& key) const {
  return parameters_->pinButton(key);
}

QString TuningPanel::selfTuneStatusText() const {
  return self_tune_->statusText();
}

QSlider* TuningPanel::slider(const std::string& key) const {
  return parameters_->slider(key);
}

QLineEdit* TuningPanel::entry(const std::string& key) const {
  return parameters_->entry(key);
}

QString TuningPanel::commitEntry(const std::string& key) {
  return parameters_->commitEntry(key);
}

QString TuningPanel::applyPreset(const core::EstimatorPreset& preset) {
  return presets_->applyPreset(preset);
}

QString TuningPanel::loadPresetFile(const QString& path) {
  return presets_->loadPresetFile(path);
}

QString TuningPanel::savePresetFile(const QString& path, const QString& name) {
  return presets_->savePresetFile(path, name);
}

QString TuningPanel::defaultPresetDirectory() {
  return TuningPresetBox::defaultPresetDirectory();
}

QString TuningPanel::startAutotune(double seconds) {
  return autotune_->start(parameters_->tunedSlot(), seconds);
}

void TuningPanel::cancelAutotune() {
  autotune_->cancel();
}

bool TuningPanel::autotuneRunning() const {
  return autotune_->running();
}

void TuningPanel::setAutotuneBudget(int grid_points, int max_refine_evaluations) {
  autotune_->setBudget(grid_points, max_refine_evaluations);
}

QString TuningPanel::lastAutotuneError() const {
  return autotune_->lastError();
}

void TuningPanel::setJoint(int joint) {
  plots_->setJoint(joint);
}

int TuningPanel::joint() const {
  return plots_->joint();
}

void TuningPanel::setWindow(double seconds) {
  plots_->setWindow(seconds);
}

double TuningPanel::window() const {
  return plots_->feed().window();
}

const HistoryPlotFeed& TuningPanel::feed() const {
  return plots_->feed();
}

QTableWidget* TuningPanel::scoreTable() const {
  return plots_->scoreTable();
}

// ------------------------------------------------------------------ refreshing

void TuningPanel::showEvent(QShowEvent* event) {
  QWidget::showEvent(event);
  refresh(true);
  refreshScores();
}

void TuningPanel::refresh(bool force) {
  if (!force && !isVisible()) return;
  restarts_label_->setText(restartsText());
  plots_->refresh(force);
}

QString TuningPanel::restartsText(const core::EstimateTelemetry& estimate) {
  if (estimate.restarts == 0) return QStringLiteral("restarts: 0");
  return QStringLiteral("restarts: %1 (last: %2)")
      .arg(estimate.restarts)
      .arg(QString::fromLatin1(core::toString(estimate.last_restart)));
}

QString TuningPanel::restartsText() const {
  if (!controller_.hasLatest()) return QStringLiteral("restarts: 0");
  const int slot = parameters_->tunedSlot();
  const core::TelemetrySample& s = controller_.latest();
  if (slot < 0) return restartsText(s.primary);
  if (slot >= core::kMaxComparisonEstimators) return QStringLiteral("restarts: 0");
  return restartsText(s.comparison[static_cast<std::size_t>(slot)]);
}

void TuningPanel::refreshScores() {
  if (plots_->feed().paused()) return;
  QElapsedTimer cost;
  cost.start();
  plots_->scoreTable()->showScores(controller_.history(), session_, plots_->joint(),
                                   plots_->feed().window(), detail::engineRate(controller_));
  // Scoring long windows of many estimators at 4 kHz costs tens of ms: keep it under about a
  // tenth of the GUI thread by stretching the refresh period (250 ms at least, 2 s at most).
  score_timer_->setInterval(std::clamp(int(10 * cost.elapsed()), 250, 2000));
}

void TuningPanel::showMessage(const QString& text, bool error) {
  status_label_->setText(text);
  status_label_->setStyleSheet(error ? QStringLiteral("color: #c62828; font-weight: bold;")
                                     : QString());
}

QString TuningPanel::statusText() const {
  return status_label_->text();
}

TuningPanel* addTuningPanel(MainWindow& window, EngineController& controller) {
  auto* panel = new TuningPanel(controller);
  window.addPanel(QString::fromLatin1(TuningPanel::kId), QStringLiteral("Tuning"), panel);
  auto* edit = new QMenu(QStringLiteral("&Edit"), &window);
  edit->setObjectName(QStringLiteral("menuEdit"));
  QAction* undo = panel->undoStack().createUndoAction(edit, QStringLiteral("&Undo tuning"));
  undo->setObjectName(QStringLiteral("actionUndo"));
  undo->setShortcut(QKeySequence::Undo);
  QAction* redo = panel->undoStack().createRedoAction(edit, QStringLiteral("&Redo tuning"));
  redo->setObjectName(QStringLiteral("actionRedo"));
  redo->setShortcut(QKeySequence::Redo);
  edit->addAction(undo);
  edit->addAction(redo);
  QAction* before = nullptr;
  for (QAction* a : window.menuBar()->actions()) {
    if (a->text() == QStringLiteral("&View")) before = a;
  }
  window.menuBar()->insertMenu(before, edit);
  return panel;
}

}  // namespace hapticon::ui
