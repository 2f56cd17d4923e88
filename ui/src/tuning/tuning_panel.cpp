// SPDX-License-Identifier: MIT
#include "hapticon/ui/tuning/tuning_panel.hpp"

#include <QAction>
#include <QChart>
#include <QChartView>
#include <QCheckBox>
#include <QComboBox>
#include <QDir>
#include <QDoubleSpinBox>
#include <QElapsedTimer>
#include <QFileDialog>
#include <QFileInfo>
#include <QGridLayout>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QLabel>
#include <QLegend>
#include <QLineEdit>
#include <QLineSeries>
#include <QMenu>
#include <QMenuBar>
#include <QPen>
#include <QProgressBar>
#include <QPushButton>
#include <QScrollArea>
#include <QShowEvent>
#include <QSlider>
#include <QSplitter>
#include <QStandardPaths>
#include <QTableWidget>
#include <QTimer>
#include <QVBoxLayout>
#include <QValueAxis>
#include <QtConcurrent/QtConcurrentRun>
#include <algorithm>
#include <cmath>

#include "hapticon/core/engine/engine.hpp"
#include "hapticon/ui/session/device_session.hpp"
#include "hapticon/ui/session/engine_controller.hpp"
#include "hapticon/ui/shell/main_window.hpp"
#include "hapticon/ui/plots/plot_controls.hpp"
#include "hapticon/ui/tuning/tuning_model.hpp"

namespace hapticon::ui {

namespace {

constexpr double kRadToDeg = 180.0 / core::kPi;
const std::array<double, 5> kWindows{2.0, 5.0, 10.0, 20.0, 30.0};
const std::array<QColor, 9> kSlotColours{
    QColor(0x1f, 0x77, 0xb4), QColor(0xff, 0x7f, 0x0e), QColor(0x2c, 0xa0, 0x2c),
    QColor(0xd6, 0x27, 0x28), QColor(0x94, 0x67, 0xbd), QColor(0x8c, 0x56, 0x4b),
    QColor(0xe3, 0x77, 0xc2), QColor(0x7f, 0x7f, 0x7f), QColor(0xbc, 0xbd, 0x22)};
const std::array<Quantity, 3> kEstimateQuantity{Quantity::EstimateQ, Quantity::EstimateQd,
                                                Quantity::EstimateQdd};
const std::array<Quantity, 3> kTrueQuantity{Quantity::TrueQ, Quantity::TrueQd, Quantity::TrueQdd};
const std::array<const char*, 3> kSignalUnit{"\u00b0", "\u00b0/s", "\u00b0/s\u00b2"};
const std::array<double, 3> kMinSpan{0.5, 5.0, 50.0};  // smallest y span [°, °/s, °/s²]

QString slotLabel(int slot, const std::string& estimator) {
  return slot < 0 ? QStringLiteral("%1 (primary)").arg(QString::fromStdString(estimator))
                  : QString::fromStdString(estimator);
}

double niceStep(double span, int ticks) {
  const double raw = span / ticks;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  const double f = raw / mag;
  const double nice = f <= 1.0 ? 1.0 : f <= 2.0 ? 2.0 : f <= 5.0 ? 5.0 : 10.0;
  return nice * mag;
}

QString number(double v) {
  const double a = std::abs(v);
  if (a != 0.0 && (a < 1e-2 || a >= 1e5)) return QString::number(v, 'e', 2);
  return QString::number(v, 'f', a < 10 ? 3 : a < 1000 ? 1 : 0);
}

}  // namespace

TuningPanel::TuningPanel(EngineController& controller, QWidget* parent)
    : QWidget(parent), controller_(controller), session_(controller) {
  auto* left = new QWidget;
  auto* left_layout = new QVBoxLayout(left);
  left_layout->setContentsMargins(0, 0, 4, 0);
  left_layout->addWidget(buildEstimatorBox());
  left_layout->addWidget(buildParameterBox());
  left_layout->addWidget(buildPresetBox());
  left_layout->addWidget(buildAutotuneBox());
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
  split->addWidget(buildPlots());
  split->setStretchFactor(0, 0);
  split->setStretchFactor(1, 1);
  split->setChildrenCollapsible(false);
  split->setSizes({580, 1020});
  auto* layout = new QHBoxLayout(this);
  layout->setContentsMargins(6, 6, 6, 6);
  layout->addWidget(split);

  connect(&session_, &TuningSession::slotsChanged, this, &TuningPanel::rebuildEstimatorChoice);
  connect(&session_, &TuningSession::valuesChanged, this, [this](int slot) {
    if (slot == tuned_slot_) syncParameterValues();
  });
  connect(&session_, &TuningSession::message, this, &TuningPanel::showMessage);
  connect(&controller_, &EngineController::telemetryUpdated, this, [this] { refresh(); });
  connect(&controller_, &EngineController::engineChanged, this, [this] {
    cancelAutotune();
    refreshPresetList();
    refresh(true);
  });
  score_timer_ = new QTimer(this);
  score_timer_->setInterval(250);
  connect(score_timer_, &QTimer::timeout, this, [this] {
    if (isVisible()) refreshScores();
  });
  score_timer_->start();
  progress_timer_ = new QTimer(this);
  progress_timer_->setInterval(100);
  connect(progress_timer_, &QTimer::timeout, this, [this] {
    if (autotune_fraction_) {
      autotune_progress_->setValue(int(std::lround(1000.0 * autotune_fraction_->load())));
    }
  });
  connect(&autotune_watcher_, &QFutureWatcher<AutotuneOutcome>::finished, this,
          &TuningPanel::onAutotuneFinished);

  refreshPresetList();
  rebuildEstimatorChoice();
}

TuningPanel::~TuningPanel() {
  if (autotune_cancel_flag_) autotune_cancel_flag_->store(true);
  autotune_watcher_.waitForFinished();
}

// ------------------------------------------------------------------ building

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

QWidget* TuningPanel::buildParameterBox() {
  auto* box = new QGroupBox(QStringLiteral("Parameters"));
  auto* v = new QVBoxLayout(box);
  auto* top = new QHBoxLayout;
  top->addWidget(new QLabel(QStringLiteral("Tune:")));
  tune_box_ = new QComboBox;
  tune_box_->setObjectName(QStringLiteral("tuningTuned"));
  tune_box_->setToolTip(QStringLiteral("The running estimator whose parameters are shown"));
  top->addWidget(tune_box_, 1);
  v->addLayout(top);
  param_grid_ = new QGridLayout;
  param_grid_->setHorizontalSpacing(6);
  param_grid_->setColumnStretch(1, 1);
  v->addLayout(param_grid_);
  auto* buttons = new QHBoxLayout;
  undo_button_ = new QPushButton(QStringLiteral("Undo"));
  undo_button_->setObjectName(QStringLiteral("tuningUndo"));
  redo_button_ = new QPushButton(QStringLiteral("Redo"));
  redo_button_->setObjectName(QStringLiteral("tuningRedo"));
  reset_filter_button_ = new QPushButton(QStringLiteral("Reset filter"));
  reset_filter_button_->setObjectName(QStringLiteral("tuningResetFilter"));
  reset_filter_button_->setToolTip(QStringLiteral(
      "Restart the tuned estimator from the current position, keeping its values (parameter "
      "changes alone never reset it)"));
  buttons->addWidget(undo_button_);
  buttons->addWidget(redo_button_);
  buttons->addStretch(1);
  buttons->addWidget(reset_filter_button_);
  v->addLayout(buttons);

  QUndoStack& stack = session_.undoStack();
  undo_button_->setEnabled(false);
  redo_button_->setEnabled(false);
  connect(&stack, &QUndoStack::canUndoChanged, undo_button_, &QWidget::setEnabled);
  connect(&stack, &QUndoStack::canRedoChanged, redo_button_, &QWidget::setEnabled);
  connect(&stack, &QUndoStack::undoTextChanged, this, [this](const QString& t) {
    undo_button_->setToolTip(t.isEmpty() ? QString() : QStringLiteral("Undo ") + t);
  });
  connect(&stack, &QUndoStack::redoTextChanged, this, [this](const QString& t) {
    redo_button_->setToolTip(t.isEmpty() ? QString() : QStringLiteral("Redo ") + t);
  });
  connect(undo_button_, &QPushButton::clicked, &stack, &QUndoStack::undo);
  connect(redo_button_, &QPushButton::clicked, &stack, &QUndoStack::redo);
  connect(reset_filter_button_, &QPushButton::clicked, this, [this] {
    const QString error = session_.resetFilter(tuned_slot_);
    if (!error.isEmpty()) showMessage(error, true);
  });
  connect(tune_box_, &QComboBox::activated, this,
          [this](int) { setTunedSlot(tune_box_->currentData().toInt()); });
  return box;
}

QWidget* TuningPanel::buildPresetBox() {
  auto* box = new QGroupBox(QStringLiteral("Presets"));
  auto* h = new QHBoxLayout(box);
  preset_box_ = new QComboBox;
  preset_box_->setObjectName(QStringLiteral("tuningPresets"));
  preset_box_->setToolTip(QStringLiteral(
      "Built-in presets (device-default: from the device description; paper: the paper's "
      "section 4 values) and the preset files loaded"));
  auto* apply = new QPushButton(QStringLiteral("Apply"));
  apply->setObjectName(QStringLiteral("tuningPresetApply"));
  apply->setToolTip(
      QStringLiteral("Set the preset's values on every running estimator it "
                     "names (one undo step)"));
  auto* load = new QPushButton(QStringLiteral("Load\u2026"));
  load->setObjectName(QStringLiteral("tuningPresetLoad"));
  auto* save = new QPushButton(QStringLiteral("Save\u2026"));
  save->setObjectName(QStringLiteral("tuningPresetSave"));
  save->setToolTip(QStringLiteral("Save the running estimators' values as a preset file"));
  h->addWidget(preset_box_, 1);
  h->addWidget(apply);
  h->addWidget(load);
  h->addWidget(save);
  connect(apply, &QPushButton::clicked, this, [this] {
    const int i = preset_box_->currentIndex();
    if (i >= 0 && i < int(presets_.size())) applyPreset(presets_[std::size_t(i)]);
  });
  connect(load, &QPushButton::clicked, this, [this] {
    const QString dir = defaultPresetDirectory();
    QDir().mkpath(dir);
    const QString path =
        QFileDialog::getOpenFileName(this, QStringLiteral("Load estimator preset"), dir,
                                     QStringLiteral("Estimator presets (*.json);;All files (*)"));
    if (!path.isEmpty()) loadPresetFile(path);
  });
  connect(save, &QPushButton::clicked, this, [this] {
    const QString dir = defaultPresetDirectory();
    QDir().mkpath(dir);
    const QString path = QFileDialog::getSaveFileName(this, QStringLiteral("Save estimator preset"),
                                                      dir + QStringLiteral("/my-tuning.json"),
                                                      QStringLiteral("Estimator presets (*.json)"));
    if (!path.isEmpty()) savePresetFile(path, QFileInfo(path).completeBaseName());
  });
  return box;
}

QWidget* TuningPanel::buildAutotuneBox() {
  auto* box = new QGroupBox(QStringLiteral("Auto-tune (no ground truth needed)"));
  auto* v = new QVBoxLayout(box);
  auto* h = new QHBoxLayout;
  autotune_button_ = new QPushButton(QStringLiteral("Auto-tune from last"));
  autotune_button_->setObjectName(QStringLiteral("tuningAutotune"));
  autotune_button_->setToolTip(QStringLiteral(
      "Choose the tuned estimator's noise parameters from the recorded measured positions and "
      "torques of the last N seconds (core::autotune); the result is one undoable change"));
  autotune_seconds_ = new QDoubleSpinBox;
  autotune_seconds_->setObjectName(QStringLiteral("tuningAutotuneSeconds"));
  autotune_seconds_->setRange(1.5, 30.0);
  autotune_seconds_->setDecimals(1);
  autotune_seconds_->setValue(5.0);
  autotune_seconds_->setSuffix(QStringLiteral(" s"));
  autotune_cancel_ = new QPushButton(QStringLiteral("Cancel"));
  autotune_cancel_->setObjectName(QStringLiteral("tuningAutotuneCancel"));
  autotune_cancel_->setEnabled(false);
  h->addWidget(autotune_button_);
  h->addWidget(autotune_seconds_);
  h->addStretch(1);
  h->addWidget(autotune_cancel_);
  v->addLayout(h);
  autotune_progress_ = new QProgressBar;
  autotune_progress_->setObjectName(QStringLiteral("tuningAutotuneProgress"));
  autotune_progress_->setRange(0, 1000);
  autotune_progress_->setValue(0);
  autotune_progress_->setTextVisible(true);
  autotune_progress_->setFormat(QStringLiteral("%p %"));
  v->addWidget(autotune_progress_);
  autotune_label_ =
      new QLabel(QStringLiteral("Runs the estimator over the recorded samples "
                                "many times; the engine is not disturbed."));
  autotune_label_->setObjectName(QStringLiteral("tuningAutotuneResult"));
  autotune_label_->setWordWrap(true);
  v->addWidget(autotune_label_);
  connect(autotune_button_, &QPushButton::clicked, this,
          [this] { startAutotune(autotune_seconds_->value()); });
  connect(autotune_cancel_, &QPushButton::clicked, this, &TuningPanel::cancelAutotune);
  return box;
}

QWidget* TuningPanel::buildPlots() {
  auto* right = new QWidget;
  auto* v = new QVBoxLayout(right);
  v->setContentsMargins(0, 0, 0, 0);
  auto* controls = new QHBoxLayout;
  const PlotControls pc =
      addPlotControls(controls, QStringLiteral("tuning"), false, kWindows,
                      QStringLiteral("Freeze the plots and scores (the engine goes on)"));
  joint_box_ = pc.joint;
  window_box_ = pc.window;
  pause_button_ = pc.pause;
  controls->addStretch(1);
  v->addLayout(controls);

  auto* splitter = new QSplitter(Qt::Vertical);
  for (int p = 0; p < kPlotCount; ++p) {
    auto* chart = new QChart;
    chart->setAnimationOptions(QChart::NoAnimation);
    QFont title_font = chart->titleFont();
    title_font.setBold(true);
    chart->setTitleFont(title_font);
    chart->setMargins(QMargins(4, 2, 4, 2));
    chart->legend()->setAlignment(Qt::AlignRight);
    auto* x = new QValueAxis;
    x->setTitleText(QStringLiteral("device time [s]"));
    x->setLabelFormat(QStringLiteral("%.1f"));
    x->setTickCount(6);
    auto* y = new QValueAxis;
    y->setLabelFormat(p == 0 ? QStringLiteral("%.2f") : QStringLiteral("%.0f"));
    y->setRange(-1.0, 1.0);
    chart->addAxis(x, Qt::AlignBottom);
    chart->addAxis(y, Qt::AlignLeft);
    auto* view = new QChartView(chart);
    view->setObjectName(QStringLiteral("tuningPlot%1").arg(p));
    view->setRenderHint(QPainter::Antialiasing, false);
    view->setMinimumHeight(150);
    splitter->addWidget(view);
    charts_[std::size_t(p)] = chart;
    x_axes_[std::size_t(p)] = x;
    y_axes_[std::size_t(p)] = y;
    connect(chart, &QChart::plotAreaChanged, this, [this] { syncColumns(); });
  }
  score_table_ = new QTableWidget(0, 8);
  score_table_->setObjectName(QStringLiteral("tuningScores"));
  score_table_->setHorizontalHeaderLabels(
      {QStringLiteral("estimator"), QStringLiteral("RMSE pos.\n[\u00b0]"),
       QStringLiteral("RMSE vel.\n[\u00b0/s]"), QStringLiteral("RMSE acc.\n[\u00b0/s\u00b2]"),
       QStringLiteral("lag vel.\n[ms]"), QStringLiteral("lag acc.\n[ms]"),
       QStringLiteral("NIS mean\n[95 % bounds]"), QStringLiteral("whiteness")});
  score_table_->horizontalHeaderItem(6)->setToolTip(QStringLiteral(
      "Mean normalised innovation squared over the window and its chi-square 95 % bounds "
      "(dof 6 per sample); red when outside: the noise parameters do not match the data"));
  score_table_->horizontalHeaderItem(7)->setToolTip(QStringLiteral(
      "Share of the autocorrelation lags 1..20 of the normalised innovations outside "
      "\u00b11.96/\u221aN (about 5 % when white); red above 20 %: the filter is mistuned"));
  score_table_->verticalHeader()->setVisible(false);
  score_table_->setEditTriggers(QAbstractItemView::NoEditTriggers);
  score_table_->setSelectionMode(QAbstractItemView::NoSelection);
  score_table_->horizontalHeader()->setSectionResizeMode(QHeaderView::ResizeToContents);
  score_table_->horizontalHeader()->setStretchLastSection(true);
  score_table_->setMinimumHeight(110);
  auto* score_box = new QGroupBox(QStringLiteral("Live scores over the plotted window"));
  auto* sv = new QVBoxLayout(score_box);
  sv->setContentsMargins(4, 4, 4, 4);
  sv->addWidget(score_table_);
  splitter->addWidget(score_box);
  splitter->setStretchFactor(0, 2);
  splitter->setStretchFactor(1, 2);
  splitter->setStretchFactor(2, 2);
  splitter->setStretchFactor(3, 1);
  splitter->setSizes({300, 300, 300, 170});
  v->addWidget(splitter, 1);

  connect(joint_box_, &QComboBox::currentIndexChanged, this,
          [this](int) { setJoint(joint_box_->currentData().toInt()); });
  connect(window_box_, &QComboBox::currentIndexChanged, this,
          [this](int) { setWindow(window_box_->currentData().toDouble()); });
  connect(pause_button_, &QPushButton::toggled, this, [this](bool on) {
    feed_.setPaused(on);
    pause_button_->setText(on ? QStringLiteral("Resume") : QStringLiteral("Pause"));
    if (!on) refresh(true);
  });
  window_box_->setCurrentIndex(1);
  feed_.setWindow(kWindows[1]);
  return right;
}

// ------------------------------------------------------------------ estimators and rows

void TuningPanel::rebuildEstimatorChoice() {
  updating_ = true;
  const bool on = session_.connected();
  const TuningSession::Slot* primary = session_.slot(-1);
  if (primary != nullptr) {
    primary_box_->setCurrentText(QString::fromStdString(primary->estimator));
  }
  for (QCheckBox* c : compare_checks_)
    c->setChecked(session_.comparisonSlotOf(c->text().toStdString()) >= 0);
  const std::vector<int> active = session_.activeSlots();
  if (std::find(active.begin(), active.end(), tuned_slot_) == active.end()) tuned_slot_ = -1;
  tune_box_->clear();
  for (int s : active) {
    tune_box_->addItem(slotLabel(s, session_.slot(s)->estimator), s);
  }
  tune_box_->setCurrentIndex(std::max(0, tune_box_->findData(tuned_slot_)));
  for (QWidget* w :
       std::initializer_list<QWidget*>{primary_box_, compare_box_, tune_box_, reset_filter_button_,
                                       preset_box_, autotune_button_}) {
    w->setEnabled(on);
  }
  updating_ = false;
  if (!on) {
    showMessage(QStringLiteral("Connect a device (Device tab, or --connect sim) to tune its "
                               "estimators."),
                false);
  } else if (status_label_->text().startsWith(QStringLiteral("Connect a device"))) {
    showMessage(QString(), false);
  }
  rebuildParameterRows();
  rebuildPlotSeries();
  refresh(true);
}

void TuningPanel::setTunedSlot(int slot) {
  if (session_.slot(slot) == nullptr) return;
  tuned_slot_ = slot;
  const int i = tune_box_->findData(slot);
  if (i >= 0 && tune_box_->currentIndex() != i) tune_box_->setCurrentIndex(i);
  rebuildParameterRows();
}

void TuningPanel::rebuildParameterRows() {
  while (QLayoutItem* item = param_grid_->takeAt(0)) {
    delete item->widget();
    delete item;
  }
  rows_.clear();
  const TuningSession::Slot* s = session_.slot(tuned_slot_);
  if (s == nullptr) {
    param_grid_->addWidget(new QLabel(QStringLiteral("No estimator running.")), 0, 0, 1, 5);
    return;
  }
  auto* h0 = new QLabel(QStringLiteral("<small>parameter</small>"));
  auto* h1 = new QLabel(QStringLiteral("<small>value (logarithmic slider)</small>"));
  auto* h2 = new QLabel(QStringLiteral("<small>typed value</small>"));
  auto* h3 = new QLabel(QStringLiteral("<small>unit \u00b7 default</small>"));
  param_grid_->addWidget(h0, 0, 0);
  param_grid_->addWidget(h1, 0, 1);
  param_grid_->addWidget(h2, 0, 2);
  param_grid_->addWidget(h3, 0, 3, 1, 2);
  int r = 1;
  for (const core::ParameterInfo& p : s->schema) {
    Row row;
    row.info = p;
    const QString key = QString::fromStdString(p.key);
    const QString unit = QString::fromStdString(p.unit);
    QString tip = QString::fromStdString(p.description) +
                  QStringLiteral("\nrange %1 to %2 %3, default %4 %3")
                      .arg(formatParameterValue(p.min_value), formatParameterValue(p.max_value),
                           unit, formatParameterValue(p.default_value));
    if (p.resets_state) tip += QStringLiteral("\nChanging it restarts the filter.");
    auto* name = new QLabel(
        usesLogSlider(p) || isSwitchParameter(p) ? key : key + QStringLiteral(" (linear)"));
    name->setToolTip(tip);
    if (p.resets_state) name->setText(name->text() + QStringLiteral(" \u21bb"));
    param_grid_->addWidget(name, r, 0);
    if (isSwitchParameter(p)) {
      row.check = new QCheckBox(QStringLiteral("on"));
      row.check->setObjectName(QStringLiteral("tuningCheck_%1").arg(key));
      row.check->setToolTip(tip);
      param_grid_->addWidget(row.check, r, 1, 1, 2);
      const std::string k = p.key;
      connect(row.check, &QCheckBox::toggled, this, [this, k](bool on) {
        if (updating_) return;
        const QString error = session_.setParameter(tuned_slot_, k, on ? 1.0 : 0.0);
        if (!error.isEmpty()) showMessage(error, true);
        syncParameterValues();
      });
    } else {
      row.slider = new QSlider(Qt::Horizontal);
      row.slider->setObjectName(QStringLiteral("tuningSlider_%1").arg(key));
      row.slider->setRange(0, kTuningSliderSteps);
      row.slider->setPageStep(kTuningSliderSteps / 20);
      row.slider->setToolTip(tip);
      row.slider->setMinimumWidth(110);
      row.edit = new QLineEdit;
      row.edit->setObjectName(QStringLiteral("tuningEntry_%1").arg(key));
      row.edit->setToolTip(tip + QStringLiteral("\nType a value and press Enter."));
      row.edit->setFixedWidth(88);
      param_grid_->addWidget(row.slider, r, 1);
      param_grid_->addWidget(row.edit, r, 2);
      const std::string k = p.key;
      QSlider* slider = row.slider;
      connect(slider, &QSlider::sliderPressed, this, [this] { drag_ = session_.newDrag(); });
      connect(slider, &QSlider::sliderReleased, this, [this] { drag_ = 0; });
      connect(slider, &QSlider::valueChanged, this, [this, k, slider](int pos) {
        if (updating_) return;
        const core::ParameterInfo* info = session_.info(tuned_slot_, k);
        if (info == nullptr) return;
        const double v = sliderValue(*info, pos);
        const QString error =
            session_.setParameter(tuned_slot_, k, v, slider->isSliderDown() ? drag_ : 0);
        if (!error.isEmpty()) showMessage(error, true);
        // The typed value follows the slider; the slider keeps its position.
        if (const Row* rw = this->row(k))
          rw->edit->setText(formatParameterValue(session_.value(tuned_slot_, k)));
      });
      connect(row.edit, &QLineEdit::editingFinished, this, [this, k] { commitEntry(k); });
    }
    auto* unit_label = new QLabel(QStringLiteral("%1 \u00b7 <span style='color:#666'>%2</span>")
                                      .arg(unit.isEmpty() ? QStringLiteral("\u2014") : unit,
                                           formatParameterValue(p.default_value)));
    unit_label->setToolTip(tip);
    param_grid_->addWidget(unit_label, r, 3);
    row.reset = new QPushButton(QStringLiteral("\u21ba"));
    row.reset->setObjectName(QStringLiteral("tuningDefault_%1").arg(key));
    row.reset->setToolTip(QStringLiteral("Reset %1 to its default, %2 %3")
                              .arg(key, formatParameterValue(p.default_value), unit));
    row.reset->setFixedWidth(28);
    param_grid_->addWidget(row.reset, r, 4);
    const std::string k = p.key;
    const double def = p.default_value;
    connect(row.reset, &QPushButton::clicked, this, [this, k, def] {
      const QString error = session_.setParameter(tuned_slot_, k, def);
      if (!error.isEmpty()) showMessage(error, true);
      syncParameterValues();
    });
    rows_.push_back(row);
    ++r;
  }
  syncParameterValues();
}

void TuningPanel::syncParameterValues() {
  updating_ = true;
  for (Row& r : rows_) {
    const double v = session_.value(tuned_slot_, r.info.key);
    if (r.check != nullptr) r.check->setChecked(v != 0.0);
    if (r.slider != nullptr && !r.slider->isSliderDown()) {
      r.slider->setValue(sliderPosition(r.info, v));
    }
    if (r.edit != nullptr) {
      r.edit->setText(formatParameterValue(v));
      r.edit->setStyleSheet(QString());
    }
    const bool is_default = v == r.info.default_value;
    r.reset->setEnabled(!is_default);
  }
  updating_ = false;
}

const TuningPanel::Row* TuningPanel::row(const std::string& key) const {
  for (const Row& r : rows_) {
    if (r.info.key == key) return &r;
  }
  return nullptr;
}

QSlider* TuningPanel::slider(const std::string& key) const {
  const Row* r = row(key);
  return r != nullptr ? r->slider : nullptr;
}

QLineEdit* TuningPanel::entry(const std::string& key) const {
  const Row* r = row(key);
  return r != nullptr ? r->edit : nullptr;
}

QString TuningPanel::commitEntry(const std::string& key) {
  const Row* r = row(key);
  if (r == nullptr || r->edit == nullptr)
    return QStringLiteral("no entry for '%1'").arg(QString::fromStdString(key));
  if (updating_) return {};
  double v = 0.0;
  QString error;
  if (!parseParameterValue(r->info, r->edit->text(), v, error)) {
    r->edit->setStyleSheet(QStringLiteral("QLineEdit { border: 2px solid #c62828; }"));
    showMessage(error, true);
    return error;
  }
  error = session_.setParameter(tuned_slot_, key, v);
  if (!error.isEmpty()) {
    r->edit->setStyleSheet(QStringLiteral("QLineEdit { border: 2px solid #c62828; }"));
    showMessage(error, true);
    return error;
  }
  syncParameterValues();
  return {};
}

// ------------------------------------------------------------------ presets

QString TuningPanel::defaultPresetDirectory() {
  return QStandardPaths::writableLocation(QStandardPaths::AppDataLocation) +
         QStringLiteral("/presets");
}

void TuningPanel::refreshPresetList() {
  const QString current = preset_box_->currentText();
  std::vector<core::EstimatorPreset> loaded;
  for (std::size_t i = 0; i < presets_.size(); ++i) {
    if (i >= core::estimatorPresetNames().size()) loaded.push_back(presets_[i]);
  }
  const core::Engine* e = controller_.engine();
  const double rate = e != nullptr ? e->options().rate_hz : controller_.settings().config.rate_hz;
  presets_ =
      core::estimatorPresets(e != nullptr ? e->model() : controller_.session().model(), rate);
  for (auto& p : loaded)
    presets_.push_back(std::move(p));
  preset_box_->clear();
  for (const core::EstimatorPreset& p : presets_) {
    preset_box_->addItem(QString::fromStdString(p.name));
    preset_box_->setItemData(preset_box_->count() - 1, QString::fromStdString(p.description),
                             Qt::ToolTipRole);
  }
  const int i = preset_box_->findText(current);
  if (i >= 0) preset_box_->setCurrentIndex(i);
}

QString TuningPanel::applyPreset(const core::EstimatorPreset& preset) {
  std::vector<TuningChange> changes;
  int matched = 0;
  for (int s : session_.activeSlots()) {
    const TuningSession::Slot* sl = session_.slot(s);
    auto it = preset.values.find(sl->estimator);
    if (it == preset.values.end()) continue;
    ++matched;
    for (const auto& [key, value] : it->second) {
      if (session_.info(s, key) == nullptr) {
        QStringList known;
        for (const core::ParameterInfo& p : sl->schema)
          known << QString::fromStdString(p.key);
        const QString error =
            QStringLiteral("preset '%1': estimator '%2' has no parameter '%3' (known: %4)")
                .arg(QString::fromStdString(preset.name), QString::fromStdString(sl->estimator),
                     QString::fromStdString(key), known.join(QStringLiteral(", ")));
        showMessage(error, true);
        return error;
      }
      changes.push_back(TuningChange{s, sl->estimator, key, 0.0, value});
    }
  }
  if (matched == 0) {
    QStringList names;
    for (const auto& [n, v] : preset.values)
      names << QString::fromStdString(n);
    const QString error = QStringLiteral("preset '%1' has values for %2, none of which is running")
                              .arg(QString::fromStdString(preset.name),
                                   names.isEmpty() ? QStringLiteral("no estimator")
                                                   : names.join(QStringLiteral(", ")));
    showMessage(error, true);
    return error;
  }
  const QString error = session_.setValues(
      QStringLiteral("preset %1").arg(QString::fromStdString(preset.name)), std::move(changes));
  if (!error.isEmpty()) {
    showMessage(QStringLiteral("preset '%1': %2").arg(QString::fromStdString(preset.name), error),
                true);
    return error;
  }
  showMessage(QStringLiteral("preset '%1' applied").arg(QString::fromStdString(preset.name)),
              false);
  return {};
}

QString TuningPanel::loadPresetFile(const QString& path) {
  core::EstimatorPreset preset;
  try {
    preset = core::loadPreset(path.toStdString());
  } catch (const std::exception& e) {
    const QString error = QString::fromUtf8(e.what());
    showMessage(error, true);
    return error;
  }
  if (preset.name.empty()) preset.name = QFileInfo(path).completeBaseName().toStdString();
  const QString error = applyPreset(preset);
  if (!error.isEmpty()) return error;
  auto same = std::find_if(presets_.begin() + std::ptrdiff_t(core::estimatorPresetNames().size()),
                           presets_.end(),
                           [&](const core::EstimatorPreset& p) { return p.name == preset.name; });
  if (same != presets_.end()) {
    *same = preset;
  } else {
    presets_.push_back(preset);
    preset_box_->addItem(QString::fromStdString(preset.name));
  }
  preset_box_->setCurrentText(QString::fromStdString(preset.name));
  showMessage(QStringLiteral("preset '%1' loaded from %2 and applied")
                  .arg(QString::fromStdString(preset.name), path),
              false);
  return {};
}

QString TuningPanel::savePresetFile(const QString& path, const QString& name) {
  core::EstimatorPreset preset;
  preset.name = name.toStdString();
  preset.description = "saved from the console's Tuning panel";
  const std::vector<int> active = session_.activeSlots();
  if (active.empty()) {
    const QString error = QStringLiteral("no estimator running: nothing to save");
    showMessage(error, true);
    return error;
  }
  // The primary first: if a comparison runs the same estimator, the primary's values win.
  for (auto it = active.rbegin(); it != active.rend(); ++it) {
    const TuningSession::Slot* sl = session_.slot(*it);
    auto& values = preset.values[sl->estimator];
    for (std::size_t i = 0; i < sl->schema.size(); ++i)
      values[sl->schema[i].key] = sl->values[i];
  }
  try {
    core::savePreset(preset, path.toStdString());
  } catch (const std::exception& e) {
    const QString error = QString::fromUtf8(e.what());
    showMessage(error, true);
    return error;
  }
  showMessage(QStringLiteral("preset '%1' saved to %2").arg(name, path), false);
  return {};
}

// ------------------------------------------------------------------ auto-tune

void TuningPanel::setAutotuneBudget(int grid_points, int max_refine_evaluations) {
  autotune_grid_ = std::max(2, grid_points);
  autotune_refine_ = std::max(0, max_refine_evaluations);
}

bool TuningPanel::autotuneRunning() const {
  return autotune_watcher_.isRunning();
}

QString TuningPanel::startAutotune(double seconds) {
  auto fail = [this](const QString& e) {
    autotune_error_ = e;
    autotune_label_->setText(
        QStringLiteral("<span style='color:#c62828'>%1</span>").arg(e.toHtmlEscaped()));
    showMessage(e, true);
    return e;
  };
  if (autotuneRunning()) return fail(QStringLiteral("an auto-tune is already running"));
  core::Engine* e = controller_.engine();
  if (e == nullptr) return fail(QStringLiteral("auto-tune: not connected"));
  const TuningSession::Slot* sl = session_.slot(tuned_slot_);
  if (sl == nullptr) return fail(QStringLiteral("auto-tune: no estimator chosen"));
  std::vector<core::EstimatorInput> input = autotuneInput(controller_.history(), seconds);
  const double rate = e->options().rate_hz;
  const std::size_t need = std::size_t(std::ceil(1.0 * rate));  // two 0.5 s warm-ups
  if (input.size() < need) {
    return fail(QStringLiteral("auto-tune: %1 samples recorded in the last %2 s, expected at "
                               "least %3 (%4 s at %5 Hz); let the device run longer")
                    .arg(input.size())
                    .arg(seconds)
                    .arg(need)
                    .arg(double(need) / rate)
                    .arg(rate));
  }
  core::AutotuneOptions options;
  options.estimator = sl->estimator;
  for (std::size_t i = 0; i < sl->schema.size(); ++i)
    options.start[sl->schema[i].key] = sl->values[i];
  options.grid_points = autotune_grid_;
  options.max_refine_evaluations = autotune_refine_;
  autotune_cancel_flag_ = std::make_shared<std::atomic<bool>>(false);
  autotune_fraction_ = std::make_shared<std::atomic<double>>(0.0);
  options.cancel = autotune_cancel_flag_.get();
  std::shared_ptr<std::atomic<double>> fraction = autotune_fraction_;
  std::shared_ptr<std::atomic<bool>> cancel = autotune_cancel_flag_;
  options.progress = [fraction](double f) { fraction->store(f); };
  autotune_slot_ = tuned_slot_;
  autotune_estimator_ = sl->estimator;
  autotune_error_.clear();
  const core::DeviceModel model = e->model();
  autotune_watcher_.setFuture(QtConcurrent::run(
      [model, rate, options, cancel, input = std::move(input)]() -> AutotuneOutcome {
        (void)cancel;  // keeps the flag alive while the worker polls it
        AutotuneOutcome out;
        try {
          out.result = core::autotune(model, rate, input, options);
        } catch (const std::exception& ex) {
          out.error = QString::fromUtf8(ex.what());
        }
        return out;
      }));
  autotune_button_->setEnabled(false);
  autotune_cancel_->setEnabled(true);
  autotune_progress_->setValue(0);
  autotune_label_->setText(QStringLiteral("Tuning %1 on %2 s of measurements\u2026")
                               .arg(QString::fromStdString(autotune_estimator_))
                               .arg(seconds));
  progress_timer_->start();
  return {};
}

void TuningPanel::cancelAutotune() {
  if (autotune_cancel_flag_) autotune_cancel_flag_->store(true);
}

void TuningPanel::onAutotuneFinished() {
  progress_timer_->stop();
  autotune_cancel_->setEnabled(false);
  autotune_button_->setEnabled(session_.connected());
  const AutotuneOutcome out = autotune_watcher_.result();
  autotune_progress_->setValue(out.error.isEmpty() ? 1000 : 0);
  if (!out.error.isEmpty()) {
    autotune_error_ = QStringLiteral("auto-tune failed: ") + out.error;
    autotune_label_->setText(QStringLiteral("<span style='color:#c62828'>%1</span>")
                                 .arg(autotune_error_.toHtmlEscaped()));
    showMessage(autotune_error_, true);
    return;
  }
  const core::AutotuneResult& r = out.result;
  if (r.cancelled) {
    autotune_error_ = QStringLiteral("auto-tune cancelled after %1 filter runs; nothing applied")
                          .arg(r.evaluations);
    autotune_label_->setText(autotune_error_);
    showMessage(autotune_error_, false);
    return;
  }
  std::vector<TuningChange> changes;
  QStringList text;
  for (const auto& [key, value] : r.parameters) {
    changes.push_back(TuningChange{autotune_slot_, autotune_estimator_, key, 0.0, value});
    auto init = r.initial.find(key);
    text << QStringLiteral("%1 %2 \u2192 %3")
                .arg(QString::fromStdString(key),
                     init != r.initial.end() ? formatParameterValue(init->second)
                                             : QStringLiteral("?"),
                     formatParameterValue(value));
  }
  const QString error = session_.setValues(
      QStringLiteral("auto-tune %1").arg(QString::fromStdString(autotune_estimator_)),
      std::move(changes));
  if (!error.isEmpty()) {
    autotune_error_ = QStringLiteral("auto-tune result not applied: ") + error;
    autotune_label_->setText(QStringLiteral("<span style='color:#c62828'>%1</span>")
                                 .arg(autotune_error_.toHtmlEscaped()));
    showMessage(autotune_error_, true);
    return;
  }
  autotune_label_->setText(QStringLiteral("Applied to %1 (%2 filter runs, %3 samples): %4. Undo "
                                          "reverts it.")
                               .arg(QString::fromStdString(autotune_estimator_))
                               .arg(r.evaluations)
                               .arg(r.samples)
                               .arg(text.join(QStringLiteral(", "))));
  showMessage(QStringLiteral("auto-tune result applied (one undo step)"), false);
}

// ------------------------------------------------------------------ plots and scores

void TuningPanel::setJoint(int joint) {
  const int j = std::clamp(joint, 0, core::kAllJoints - 1);
  const int i = joint_box_->findData(j);
  if (joint_box_->currentIndex() != i) joint_box_->setCurrentIndex(i);
  if (j == joint_) return;
  joint_ = j;
  rebuildPlotSeries();
  refresh(true);
  refreshScores();
}

void TuningPanel::setWindow(double seconds) {
  feed_.setWindow(std::clamp(seconds, kWindows.front(), kWindows.back()));
  for (QValueAxis* x : x_axes_)
    x->setLabelFormat(feed_.window() <= 10.0 ? QStringLiteral("%.1f") : QStringLiteral("%.0f"));
  refresh(true);
}

void TuningPanel::rebuildPlotSeries() {
  const std::vector<int> active = session_.activeSlots();
  const QString joint = joint_ == 6 ? QStringLiteral("gripper (joint 7)")
                                    : QStringLiteral("joint %1").arg(joint_ + 1);
  const std::array<QString, 3> titles{QStringLiteral("Position estimates, %1").arg(joint),
                                      QStringLiteral("Velocity estimates, %1").arg(joint),
                                      QStringLiteral("Acceleration estimates, %1").arg(joint)};
  for (int p = 0; p < kPlotCount; ++p) {
    // The truth (simulated devices only) first, so the estimates are drawn over it.
    std::vector<PlotSeries> list;
    if (controller_.engine() != nullptr && controller_.engine()->simulatedDevice()) {
      PlotSeries truth;
      truth.label = "truth (simulation)";
      truth.signal = {kTrueQuantity[std::size_t(p)], joint_, -1};
      truth.scale = kRadToDeg;
      truth.joint = joint_;
      truth.truth = true;
      list.push_back(std::move(truth));
    }
    for (int s : active) {
      PlotSeries ps;
      ps.label = slotLabel(s, session_.slot(s)->estimator).toStdString();
      ps.signal = {kEstimateQuantity[std::size_t(p)], joint_, s};
      ps.scale = kRadToDeg;
      ps.joint = joint_;
      ps.tag = s;
      list.push_back(std::move(ps));
    }
    feed_.setSeries(p, std::move(list));

    QChart* chart = charts_[std::size_t(p)];
    chart->setTitle(titles[std::size_t(p)]);
    // The unit only: the chart title names the quantity, and "acceleration [°/s²]" does not
    // fit the plot's height at the window's minimum size.
    y_axes_[std::size_t(p)]->setTitleText(
        QStringLiteral("[%1]").arg(QString::fromUtf8(kSignalUnit[std::size_t(p)])));
    chart->removeAllSeries();
    auto& qs = series_[std::size_t(p)];
    qs.clear();
    for (const PlotSeries& ps : feed_.series(p)) {
      auto* line = new QLineSeries;
      line->setName(QString::fromStdString(ps.label));
      line->setUseOpenGL(false);
      QPen pen(ps.truth ? QColor(0x50, 0x50, 0x50) : kSlotColours[std::size_t(ps.tag + 1)]);
      pen.setWidthF(ps.truth ? 2.0 : 1.3);
      if (ps.truth) pen.setStyle(Qt::DashLine);
      line->setPen(pen);
      chart->addSeries(line);
      line->attachAxis(x_axes_[std::size_t(p)]);
      line->attachAxis(y_axes_[std::size_t(p)]);
      qs.push_back(line);
    }
  }
  syncColumns();
}

void TuningPanel::syncColumns() {
  bool changed = false;
  for (int p = 0; p < kPlotCount; ++p) {
    // Columns in steps of 32 px, as the Live plots do (labels change the plot width a little).
    const int w = int(charts_[std::size_t(p)]->plotArea().width());
    const int columns = std::max(32, (w + 31) / 32 * 32);
    if (w > 10 && columns != feed_.columns(p)) {
      feed_.setColumns(p, columns);
      changed = true;
    }
  }
  // New columns are refilled from the history at the next update: do it now, not at the next
  // telemetry (which never comes while the engine is stopped).
  if (changed)
    QMetaObject::invokeMethod(
        this, [this] { refresh(true); }, Qt::QueuedConnection);
}

void TuningPanel::applyAxes(int plot) {
  const double t0 = std::max(feed_.windowStart(), 0.0);
  x_axes_[std::size_t(plot)]->setRange(t0, t0 + feed_.window());
  double lo = 0.0;
  double hi = 0.0;
  // Robust: a filter's start-up transient after a (re)start does not set the scale.
  if (!feed_.robustRange(plot, lo, hi)) return;
  const double min_span = kMinSpan[std::size_t(plot)];
  if (hi - lo < min_span) {
    const double mid = 0.5 * (lo + hi);
    lo = mid - 0.5 * min_span;
    hi = mid + 0.5 * min_span;
  }
  QValueAxis* y = y_axes_[std::size_t(plot)];
  if (y->min() <= lo && y->max() >= hi && (y->max() - y->min()) <= 2.5 * (hi - lo)) return;
  const double pad = 0.08 * (hi - lo);
  const double step = niceStep(hi - lo + 2.0 * pad, 5);
  const double nlo = std::floor((lo - pad) / step) * step;
  const double nhi = std::ceil((hi + pad) / step) * step;
  y->setRange(nlo, nhi);
  y->setTickCount(int(std::lround((nhi - nlo) / step)) + 1);
  const QString format = step >= 1.0   ? QStringLiteral("%.0f")
                         : step >= 0.1 ? QStringLiteral("%.1f")
                                       : QStringLiteral("%.2f");
  if (y->labelFormat() != format) y->setLabelFormat(format);
}

void TuningPanel::showEvent(QShowEvent* event) {
  QWidget::showEvent(event);
  refresh(true);
  refreshScores();
}

void TuningPanel::refresh(bool force) {
  if (!force && !isVisible()) return;
  if (!feed_.update(controller_.history()) && !force) return;
  QList<QPointF> points;
  for (int p = 0; p < kPlotCount; ++p) {
    const auto& ms = feed_.series(p);
    auto& qs = series_[std::size_t(p)];
    for (std::size_t i = 0; i < ms.size() && i < qs.size(); ++i) {
      points.resize(qsizetype(ms[i].points.size()));
      for (std::size_t k = 0; k < ms[i].points.size(); ++k)
        points[qsizetype(k)] = QPointF(ms[i].points[k].t, ms[i].points[k].v);
      qs[i]->replace(points);
    }
    applyAxes(p);
  }
}

void TuningPanel::refreshScores() {
  if (feed_.paused()) return;
  QElapsedTimer cost;
  cost.start();
  const std::vector<int> active = session_.activeSlots();
  score_table_->setRowCount(int(active.size()));
  const double rate = controller_.engine() != nullptr ? controller_.engine()->options().rate_hz
                                                      : controller_.settings().config.rate_hz;
  const QColor bad(0xff, 0xcd, 0xd2);
  const QColor good(0xc8, 0xe6, 0xc9);
  auto set = [this](int r, int c, const QString& text, const QString& tip = {},
                    const QColor& bg = {}) {
    QTableWidgetItem* item = score_table_->item(r, c);
    if (item == nullptr) {
      item = new QTableWidgetItem;
      score_table_->setItem(r, c, item);
    }
    item->setText(text);
    item->setToolTip(tip);
    item->setBackground(bg.isValid() ? QBrush(bg) : QBrush());
    item->setTextAlignment(c == 0 ? Qt::Alignment(Qt::AlignLeft | Qt::AlignVCenter)
                                  : Qt::Alignment(Qt::AlignRight | Qt::AlignVCenter));
  };
  for (int r = 0; r < int(active.size()); ++r) {
    const int s = active[std::size_t(r)];
    const core::WindowScore sc =
        scoreSlot(controller_.history(), s, {joint_}, feed_.window(), rate);
    set(r, 0, slotLabel(s, session_.slot(s)->estimator));
    score_table_->item(r, 0)->setForeground(kSlotColours[std::size_t(s + 1)]);
    const QString no_truth = QStringLiteral("no ground truth (real device), or too few samples");
    for (int k = 0; k < 3; ++k) {
      if (sc.has_truth) {
        set(r, 1 + k, number(kRadToDeg * sc.signal[std::size_t(k)].rmse),
            QStringLiteral("max |error| %1 %2 over %3 samples")
                .arg(number(kRadToDeg * sc.signal[std::size_t(k)].max_abs),
                     QString::fromUtf8(kSignalUnit[std::size_t(k)]))
                .arg(sc.signal[std::size_t(k)].samples));
      } else {
        set(r, 1 + k, QStringLiteral("\u2014"), no_truth);
      }
    }
    for (int k = 1; k < 3; ++k) {
      set(r, 3 + k,
          sc.has_truth ? QString::number(1e3 * sc.signal[std::size_t(k)].lag_s, 'f', 2)
                       : QStringLiteral("\u2014"),
          sc.has_truth
              ? QStringLiteral("delay of the estimate behind the truth (cross-correlation)")
              : no_truth);
    }
    if (sc.has_nis) {
      const bool ok = sc.nis.consistent();
      set(r, 6,
          QStringLiteral("%1 [%2, %3]")
              .arg(number(sc.nis.mean), number(sc.nis.lo), number(sc.nis.hi)),
          QStringLiteral("%1 samples, dof %2: %3")
              .arg(sc.nis.samples)
              .arg(sc.nis.dof)
              .arg(ok ? QStringLiteral("consistent")
                   : sc.nis.mean > sc.nis.hi
                       ? QStringLiteral("above the bounds: the filter is over-confident "
                                        "(noise parameters too small)")
                       : QStringLiteral("below the bounds: the filter is too cautious (noise "
                                        "parameters too large)")),
          ok ? good : bad);
    } else {
      set(r, 6, QStringLiteral("n/a"), QStringLiteral("this estimator has no innovation"));
    }
    if (sc.has_whiteness) {
      const bool ok = sc.whiteness_outside <= 0.2;
      set(r, 7, QStringLiteral("%1 % outside").arg(100.0 * sc.whiteness_outside, 0, 'f', 0),
          QStringLiteral("largest |\u03c1| %1 against the band %2, %3 samples")
              .arg(number(sc.whiteness_max_rho), number(sc.whiteness_bound))
              .arg(sc.innovation_samples),
          ok ? good : bad);
    } else {
      set(r, 7, QStringLiteral("n/a"), QStringLiteral("this estimator has no innovation"));
    }
  }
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
