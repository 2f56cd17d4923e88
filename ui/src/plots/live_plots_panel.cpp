// SPDX-License-Identifier: MIT
#include "hapticon/ui/plots/live_plots_panel.hpp"

#include <QChart>
#include <QChartView>
#include <QCheckBox>
#include <QComboBox>
#include <QGraphicsLayout>
#include <QGridLayout>
#include <QHBoxLayout>
#include <QLabel>
#include <QLegend>
#include <QLineSeries>
#include <QPen>
#include <QPushButton>
#include <QShowEvent>
#include <QSplitter>
#include <QStackedWidget>
#include <QVBoxLayout>
#include <QValueAxis>
#include <algorithm>
#include <cmath>

#include "hapticon/ui/plots/plot_axes.hpp"
#include "hapticon/ui/plots/plot_controls.hpp"
#include "hapticon/ui/plots/plot_trace_item.hpp"
#include "hapticon/ui/session/engine_controller.hpp"

namespace hapticon::ui {

namespace {

using View = LivePlotsModel::View;

const std::array<QColor, 7> kJointColours{QColor(0x1f, 0x77, 0xb4), QColor(0xff, 0x7f, 0x0e),
                                          QColor(0x2c, 0xa0, 0x2c), QColor(0xd6, 0x27, 0x28),
                                          QColor(0x94, 0x67, 0xbd), QColor(0x8c, 0x56, 0x4b),
                                          QColor(0xe3, 0x77, 0xc2)};
const std::array<QColor, 3> kAxisColours{QColor(0xd6, 0x27, 0x28), QColor(0x2c, 0xa0, 0x2c),
                                         QColor(0x1f, 0x77, 0xb4)};
const QColor kPrimaryColour(0x1f, 0x5f, 0xd0);
const QColor kComparisonColour(0xe0, 0x6c, 0x00);
const QColor kTruthColour(0x50, 0x50, 0x50);
const std::array<double, 6> kWindows{2.0, 5.0, 10.0, 15.0, 20.0, 30.0};
const QString kTimeTitle = QStringLiteral("t \u2212 now [s]");

QPen seriesPen(View view, const PlotSeries& s) {
  QColor colour;
  if (s.truth) {
    colour = kTruthColour;
  } else if (view == View::Estimates) {
    colour = s.tag >= 0 ? kComparisonColour : kPrimaryColour;
  } else if (view == View::Handle) {
    colour = kAxisColours[std::size_t(std::clamp(s.joint, 0, 2))];
  } else {
    colour = kJointColours[std::size_t(std::clamp(s.joint, 0, 6))];
  }
  QPen pen(colour);
  pen.setCosmetic(true);
  pen.setWidth(1);
  if (s.truth) pen.setDashPattern({5.0, 3.0});
  return pen;
}

}  // namespace

LivePlotsPanel::LivePlotsPanel(EngineController& controller, QWidget* parent)
    : QWidget(parent), controller_(controller) {
  auto* controls = new QHBoxLayout;
  controls->addWidget(new QLabel(QStringLiteral("View:")));
  view_box_ = new QComboBox;
  view_box_->setObjectName(QStringLiteral("plotView"));
  view_box_->addItem(QStringLiteral("Joint estimates"), int(View::Estimates));
  view_box_->addItem(QStringLiteral("Handle"), int(View::Handle));
  view_box_->addItem(QStringLiteral("Measured angles and torques"), int(View::Measured));
  view_box_->setToolTip(QStringLiteral(
      "Joint estimates: the primary estimator's angle, rate and acceleration per joint over the "
      "ground truth (simulation); Handle: the handle's motion in the base frame"));
  controls->addWidget(view_box_);
  controls->addSpacing(12);
  const PlotControls pc =
      addPlotControls(controls, QStringLiteral("plot"), true, kWindows,
                      QStringLiteral("Freeze the plots (the engine and recording go on)"));
  joint_box_ = pc.joint;
  window_box_ = pc.window;
  pause_button_ = pc.pause;
  controls->addSpacing(12);
  controls->addWidget(new QLabel(QStringLiteral("Compare with:")));
  compare_box_ = new QComboBox;
  compare_box_->setObjectName(QStringLiteral("plotCompare"));
  compare_box_->setToolTip(QStringLiteral(
      "A comparison estimator drawn beside the primary (start them in the Tuning tab)"));
  compare_box_->addItem(QStringLiteral("none"), -1);
  compare_box_->setSizeAdjustPolicy(QComboBox::AdjustToContents);
  controls->addWidget(compare_box_);
  controls->addSpacing(12);
  autoscale_box_ = new QCheckBox(QStringLiteral("Autoscale"));
  autoscale_box_->setObjectName(QStringLiteral("plotAutoscale"));
  autoscale_box_->setChecked(true);
  autoscale_box_->setToolTip(
      QStringLiteral("Fit the vertical axes to the data; off: keep the current ranges"));
  controls->addWidget(autoscale_box_);
  controls->addSpacing(12);
  info_label_ = new QLabel;
  info_label_->setObjectName(QStringLiteral("plotInfo"));
  // Its text never widens the window.
  info_label_->setSizePolicy(QSizePolicy::Ignored, QSizePolicy::Preferred);
  controls->addWidget(info_label_, 1);

  for (int v = 0; v < LivePlotsModel::kViewCount; ++v) {
    const auto view = static_cast<View>(v);
    for (int p = 0; p < LivePlotsModel::plotCount(view); ++p)
      plots_[std::size_t(v)].push_back(makePlot(view, p, view == View::Estimates));
  }
  stack_ = new QStackedWidget;
  auto* estimates = new QWidget;
  auto* grid = new QGridLayout(estimates);
  grid->setContentsMargins(0, 0, 0, 0);
  grid->setSpacing(2);
  for (int row = 0; row < LivePlotsModel::kEstimateRows; ++row) {
    for (int j = 0; j < LivePlotsModel::kJoints; ++j)
      grid->addWidget(plot_(View::Estimates, LivePlotsModel::estimatePlot(row, j)).view, row, j);
  }
  stack_->addWidget(estimates);
  auto* handle = new QWidget;
  auto* handle_grid = new QGridLayout(handle);
  handle_grid->setContentsMargins(0, 0, 0, 0);
  handle_grid->setSpacing(2);
  for (int p = 0; p < 4; ++p)
    handle_grid->addWidget(plot_(View::Handle, p).view, p / 2, p % 2);
  stack_->addWidget(handle);
  auto* measured = new QSplitter(Qt::Vertical);
  for (int p = 0; p < 2; ++p)
    measured->addWidget(plot_(View::Measured, p).view);
  stack_->addWidget(measured);

  auto* layout = new QVBoxLayout(this);
  layout->setContentsMargins(6, 6, 6, 6);
  layout->addLayout(controls);
  layout->addWidget(stack_, 1);

  connect(view_box_, &QComboBox::currentIndexChanged, this,
          [this](int) { setView(static_cast<View>(view_box_->currentData().toInt())); });
  connect(joint_box_, &QComboBox::currentIndexChanged, this,
          [this](int) { setJoint(joint_box_->currentData().toInt()); });
  connect(window_box_, &QComboBox::currentIndexChanged, this,
          [this](int) { setWindow(window_box_->currentData().toDouble()); });
  connect(compare_box_, &QComboBox::activated, this, [this](int) { compare_chosen_ = true; });
  connect(compare_box_, &QComboBox::currentIndexChanged, this,
          [this](int) { applyComparison(compare_box_->currentData().toInt()); });
  connect(pause_button_, &QPushButton::toggled, this, &LivePlotsPanel::setPaused);
  connect(autoscale_box_, &QCheckBox::toggled, this, &LivePlotsPanel::setAutoscale);
  connect(&controller_, &EngineController::engineChanged, this, [this] {
    estimator_epoch_ = ~std::uint64_t(0);
    refresh(true);
  });
  frame_timer_.setTimerType(Qt::PreciseTimer);
  frame_timer_.setInterval(int(std::lround(1000.0 / kFrameRateHz)));
  connect(&frame_timer_, &QTimer::timeout, this, &LivePlotsPanel::frameTick);

  window_box_->setCurrentIndex(int(kWindows.size()) - 1);
  model_.setWindow(kWindows.back());
  rebuildAllSeries();
  showPlots();
}

LivePlotsPanel::Plot LivePlotsPanel::makePlot(View view, int plot, bool compact) {
  Plot pl;
  pl.chart = new QChart;
  QChart* chart = pl.chart;
  chart->setAnimationOptions(QChart::NoAnimation);
  chart->setTitle(QString::fromStdString(LivePlotsModel::title(view, plot)));
  QFont title_font = chart->titleFont();
  title_font.setBold(true);
  chart->setTitleFont(title_font);
  chart->setMargins(compact ? QMargins(1, 0, 2, 0) : QMargins(4, 2, 4, 2));
  chart->layout()->setContentsMargins(0, 0, 0, 0);
  chart->setBackgroundRoundness(0);
  chart->legend()->setAlignment(compact ? Qt::AlignTop : Qt::AlignRight);
  chart->legend()->setShowToolTips(true);
  if (compact) {
    QFont f = chart->legend()->font();
    f.setPointSizeF(f.pointSizeF() * 0.9);
    chart->legend()->setFont(f);
  }
  pl.x = new QValueAxis;
  pl.y = new QValueAxis;
  // Rows of a grid share the time axis: only the bottom row labels it.
  const bool bottom = view == View::Estimates
                          ? plot / LivePlotsModel::kJoints == LivePlotsModel::kEstimateRows - 1
                      : view == View::Handle ? plot >= 2
                                             : plot == 1;
  if (bottom) pl.x->setTitleText(kTimeTitle);
  if (view == View::Estimates && !bottom) pl.x->setLabelsVisible(false);
  pl.y->setTitleText(QString::fromUtf8(LivePlotsModel::yTitle(view, plot)));
  pl.y->setRange(-1.0, 1.0);
  pl.y->setLabelFormat(QStringLiteral("%.1f"));
  chart->addAxis(pl.x, Qt::AlignBottom);
  chart->addAxis(pl.y, Qt::AlignLeft);
  pl.traces = new PlotTraceItem(chart);
  pl.traces->setZValue(20.0);
  pl.view = new QChartView(chart);
  pl.view->setObjectName(QStringLiteral("plotChart%1_%2").arg(int(view)).arg(plot));
  pl.view->setRenderHint(QPainter::Antialiasing, false);
  pl.view->setMinimumSize(compact ? QSize(96, 120) : QSize(200, 150));
  PlotTraceItem* item = pl.traces;
  connect(chart, &QChart::plotAreaChanged, this, [this, item, view, plot](const QRectF& area) {
    item->setArea(area);
    syncColumns(view, plot);
    if (view == model_.view() && model_.plotShown(view, plot)) mapPoints(plot);
  });
  return pl;
}

void LivePlotsPanel::rebuildSeries(View view) {
  for (int p = 0; p < LivePlotsModel::plotCount(view); ++p) {
    Plot& pl = plot_(view, p);
    pl.chart->removeAllSeries();
    pl.legend.clear();
    std::vector<std::pair<QPen, bool>> pens;
    for (const PlotSeries& s : model_.series(view, p)) {
      auto* line = new QLineSeries;
      line->setName(QString::fromStdString(s.label));
      line->setUseOpenGL(false);
      const QPen pen = seriesPen(view, s);
      QPen legend_pen = pen;
      legend_pen.setCosmetic(false);
      legend_pen.setWidthF(2.0);
      line->setPen(legend_pen);
      pl.chart->addSeries(line);
      line->attachAxis(pl.x);
      line->attachAxis(pl.y);
      pl.legend.push_back(line);
      pens.emplace_back(pen, s.truth);
    }
    pl.traces->setTraces(pens);
    // The legend is hidden where there is nothing to name.
    pl.chart->legend()->setVisible(!pl.legend.empty());
  }
}

void LivePlotsPanel::rebuildAllSeries() {
  for (int v = 0; v < LivePlotsModel::kViewCount; ++v)
    rebuildSeries(static_cast<View>(v));
}

void LivePlotsPanel::showPlots() {
  for (int v = 0; v < LivePlotsModel::kViewCount; ++v) {
    const auto view = static_cast<View>(v);
    for (int p = 0; p < LivePlotsModel::plotCount(view); ++p)
      plot_(view, p).view->setVisible(model_.plotShown(view, p));
  }
}

void LivePlotsPanel::setView(View view) {
  const int index = view_box_->findData(int(view));
  if (view_box_->currentIndex() != index) view_box_->setCurrentIndex(index);
  joint_box_->setEnabled(view != View::Handle);
  compare_box_->setEnabled(view == View::Estimates);
  if (model_.view() == view) return;
  model_.setView(view);
  stack_->setCurrentIndex(int(view));
  refresh(true);
}

void LivePlotsPanel::setJoint(int joint) {
  const int index = joint_box_->findData(joint < 0 || joint >= core::kAllJoints ? -1 : joint);
  if (joint_box_->currentIndex() != index) joint_box_->setCurrentIndex(index);
  if (model_.joint() == joint_box_->currentData().toInt()) return;
  model_.setJoint(joint_box_->currentData().toInt());
  rebuildSeries(View::Estimates);
  rebuildSeries(View::Measured);
  showPlots();
  refresh(true);
}

void LivePlotsPanel::setComparisonSlot(int slot) {
  compare_chosen_ = true;
  applyComparison(slot);
}

void LivePlotsPanel::applyComparison(int slot) {
  int index = compare_box_->findData(slot);
  if (index < 0) index = 0;
  if (compare_box_->currentIndex() != index) compare_box_->setCurrentIndex(index);
  const int s = compare_box_->itemData(index).toInt();
  const std::string name = s < 0 ? std::string() : compare_box_->itemText(index).toStdString();
  if (model_.comparisonSlot() == s && model_.comparisonName() == name) return;
  model_.setComparison(s, name);
  rebuildSeries(View::Estimates);
  refresh(true);
}

void LivePlotsPanel::setWindow(double seconds) {
  model_.setWindow(seconds);
  int best = 0;
  for (int i = 0; i < int(kWindows.size()); ++i) {
    if (std::abs(kWindows[std::size_t(i)] - model_.window()) <
        std::abs(kWindows[std::size_t(best)] - model_.window()))
      best = i;
  }
  if (kWindows[std::size_t(best)] == model_.window() && window_box_->currentIndex() != best) {
    window_box_->setCurrentIndex(best);
  }
  refresh(true);
}

void LivePlotsPanel::setPaused(bool paused) {
  model_.setPaused(paused);
  if (pause_button_->isChecked() != paused) pause_button_->setChecked(paused);
  pause_button_->setText(paused ? QStringLiteral("Resume") : QStringLiteral("Pause"));
  if (!paused)
    refresh(true);
  else
    info_label_->setText(QStringLiteral("<b>Paused</b> (the engine keeps running)"));
}

void LivePlotsPanel::setAutoscale(bool on) {
  autoscale_ = on;
  if (autoscale_box_->isChecked() != on) autoscale_box_->setChecked(on);
  if (on) refresh(true);
}

std::uint64_t LivePlotsPanel::paintedFrames() const {
  return painted_frames_;
}

void LivePlotsPanel::syncColumns(View view, int plot) {
  const int w = int(plot_(view, plot).chart->plotArea().width());
  const int c = HistoryPlotFeed::columnsForWidth(w);
  if (c == 0 || c == model_.columns(view, plot)) return;
  model_.setColumns(view, plot, c);
  // New columns are refilled from the history at the next update: do it now, not at the next
  // frame (there is none while the engine is stopped). Queued: several charts change together.
  if (view == model_.view())
    QMetaObject::invokeMethod(
        this, [this] { refresh(true); }, Qt::QueuedConnection);
}

void LivePlotsPanel::syncEstimators() {
  const core::Engine* engine = controller_.engine();
  const std::uint64_t epoch =
      engine == nullptr ? 0 : (controller_.hasLatest() ? controller_.latest().estimator_epoch : 0);
  if (epoch == estimator_epoch_) return;
  estimator_epoch_ = epoch;
  core::EstimatorTable table;
  if (engine != nullptr) table = controller_.engine()->estimatorTable();
  primary_name_ = table.primary;
  const bool truth = engine != nullptr && engine->simulatedDevice();
  if (truth != model_.truth() || table.primary != model_.primaryName()) {
    model_.setTruth(truth);
    model_.setPrimaryName(table.primary);
    rebuildSeries(View::Estimates);
    rebuildSeries(View::Measured);
  }
  // The comparison choices: the slots in use, by estimator name; the choice follows its
  // estimator, and falls back to none when that one stopped. Until the operator chooses, the
  // first comparison estimator running is shown.
  const QString chosen =
      model_.comparisonSlot() < 0 ? QString() : QString::fromStdString(model_.comparisonName());
  {
    const QSignalBlocker block(compare_box_);
    compare_box_->clear();
    compare_box_->addItem(QStringLiteral("none"), -1);
    for (int s = 0; s < core::kMaxComparisonEstimators; ++s) {
      const std::string& name = table.comparison[std::size_t(s)];
      if (!name.empty()) compare_box_->addItem(QString::fromStdString(name), s);
    }
  }
  const int keep = chosen.isEmpty() ? (compare_chosen_ ? 0 : std::min(1, compare_box_->count() - 1))
                                    : std::max(0, compare_box_->findText(chosen));
  compare_box_->setCurrentIndex(keep);
  applyComparison(compare_box_->itemData(keep).toInt());
}

void LivePlotsPanel::applyAxes(int plot, bool rescale) {
  const View view = model_.view();
  Plot& pl = plot_(view, plot);
  const double w = model_.window();
  // Three time intervals in a narrow chart (the grid of all joints), six in a wide one.
  const bool narrow = pl.chart->plotArea().width() < 300.0;
  if (pl.x_span != w || pl.x_narrow != narrow) {
    pl.x_span = w;
    pl.x_narrow = narrow;
    pl.x->setRange(-w, 0.0);
    const double step = narrow ? plotStep(w, 3) : plotStep(w, 6);
    pl.x->setTickType(QValueAxis::TicksDynamic);
    pl.x->setTickAnchor(0.0);
    pl.x->setTickInterval(step);
    pl.x->setLabelFormat(step >= 1.0 ? QStringLiteral("%.0f") : QStringLiteral("%.1f"));
  }
  if (!autoscale_ || !rescale) return;
  double lo = 0.0;
  double hi = 0.0;
  // Robust: an estimator's start-up transient after a (re)start does not set the scale.
  if (!model_.robustRange(plot, lo, hi)) return;
  // Hysteresis: keep the current range while it holds the data and is not much too large.
  fitValueAxis(pl.y, lo, hi, LivePlotsModel::minSpan(view, plot), 4);
}

void LivePlotsPanel::mapPoints(int plot) {
  const View view = model_.view();
  Plot& pl = plot_(view, plot);
  PlotTraceItem* item = pl.traces;
  const QRectF area = item->area();
  const auto& ms = model_.series(view, plot);
  auto& traces = item->traces();
  const double w = model_.window();
  const int columns = model_.columns(view, plot);
  const double y0 = pl.y->min();
  const double y1 = pl.y->max();
  if (area.width() <= 0.0 || area.height() <= 0.0 || !(w > 0.0) || !(y1 > y0) || columns < 1)
    return;
  // Each point is drawn at the centre of its grid column (HistoryPlotFeed's columns, window /
  // columns wide, at most a pixel), the newest column at the right edge: between two column
  // boundaries only the newest columns change, and only they are repainted.
  const double width = w / columns;
  const auto k_end = std::int64_t(std::floor(model_.windowEnd() / width));
  const double px = area.width() / columns;
  const double right = area.right() - 0.5 * px;
  const double sy = area.height() / (y1 - y0);
  const double bottom = area.bottom();
  // Far outside the area the raster engine's fixed-point coordinates would overflow.
  const double y_lo = area.top() - 4.0 * area.height();
  const double y_hi = bottom + 4.0 * area.height();
  for (std::size_t i = 0; i < ms.size() && i < traces.size(); ++i) {
    const auto& pts = ms[i].points;
    QPolygonF& out = traces[i].points;
    out.resize(qsizetype(pts.size()));
    QPointF* o = out.data();
    for (const core::DecimatedPoint& p : pts) {
      const double k = double(k_end - core::minMaxColumn(p.t, width));
      *o++ = QPointF(right - k * px, std::clamp(bottom - (p.v - y0) * sy, y_lo, y_hi));
    }
  }
  const bool scrolled = k_end != pl.k_end || y0 != pl.y_min || y1 != pl.y_max || area != pl.area ||
                        ms.size() != pl.series_count;
  pl.k_end = k_end;
  pl.y_min = y0;
  pl.y_max = y1;
  pl.area = area;
  pl.series_count = ms.size();
  // Per line its point count and newest four points' pixel rows: unchanged, nothing on screen
  // changed.
  std::array<int, 4 * 5> tail{};
  for (std::size_t i = 0; i < traces.size() && i < 4; ++i) {
    const QPolygonF& pts = traces[i].points;
    tail[5 * i] = int(pts.size());
    for (qsizetype k = 1; k <= 4 && k <= pts.size(); ++k)
      tail[5 * i + std::size_t(k)] = int(std::lround(pts[pts.size() - k].y()));
  }
  const bool tail_changed = tail != pl.tail;
  pl.tail = tail;
  if (scrolled || tail_changed) ++updates_this_frame_;
  if (scrolled) {
    item->update();
  } else if (tail_changed) {
    // The newest two columns and the segment into them.
    const double strip = 3.0 * px + 3.0;
    item->update(QRectF(area.right() - strip, area.top(), strip, area.height()));
  }
}

void LivePlotsPanel::frameTick() {
  controller_.drain();
  refresh();
}

void LivePlotsPanel::showEvent(QShowEvent* event) {
  QWidget::showEvent(event);
  frame_timer_.start();
  refresh(true);
}

void LivePlotsPanel::hideEvent(QHideEvent* event) {
  QWidget::hideEvent(event);
  frame_timer_.stop();
}

void LivePlotsPanel::refresh(bool force) {
  if (!force && !isVisible()) return;
  syncEstimators();
  if (!model_.update(controller_.history()) && !force) return;
  const std::vector<int> shown = model_.shownPlots();
  // The vertical ranges follow the data ten times a second (each costs quantiles of the
  // window's points), and at once after a change of view, joint, window or pause.
  const bool rescale = force || ++rescale_count_ >= int(kFrameRateHz / 10.0);
  if (rescale) rescale_count_ = 0;
  updates_this_frame_ = 0;
  for (int p : shown) {
    applyAxes(p, rescale);
    mapPoints(p);
  }
  ++frames_;
  if (updates_this_frame_ > 0) ++painted_frames_;
  if (model_.paused()) return;
  // The line below the controls is re-laid out on every change: a few times a second is enough.
  if (!force && --info_countdown_ > 0) return;
  info_countdown_ = int(kFrameRateHz / 4.0);
  const double rate = controller_.settings().config.rate_hz;
  const QString primary =
      primary_name_.empty()
          ? QStringLiteral("not connected")
          : QStringLiteral("primary %1").arg(QString::fromStdString(primary_name_));
  const QString text = QStringLiteral(
                           "%1 \u00b7 %2 Hz data \u00b7 %3 points (min/max per pixel "
                           "column)")
                           .arg(primary)
                           .arg(rate, 0, 'f', 0)
                           .arg(model_.shownPointCount());
  if (info_label_->text() != text) info_label_->setText(text);
}

}  // namespace hapticon::ui
