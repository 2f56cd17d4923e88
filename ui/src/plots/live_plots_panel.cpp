// SPDX-License-Identifier: MIT
#include "hapticon/ui/plots/live_plots_panel.hpp"

#include <QChart>
#include <QChartView>
#include <QCheckBox>
#include <QComboBox>
#include <QHBoxLayout>
#include <QLabel>
#include <QLegend>
#include <QLegendMarker>
#include <QLineSeries>
#include <QPen>
#include <QPushButton>
#include <QShowEvent>
#include <QSplitter>
#include <QVBoxLayout>
#include <QValueAxis>
#include <algorithm>
#include <cmath>

#include "hapticon/ui/session/engine_controller.hpp"
#include "hapticon/ui/plots/plot_controls.hpp"

namespace hapticon::ui {

namespace {

const std::array<QColor, 7> kJointColours{QColor(0x1f, 0x77, 0xb4), QColor(0xff, 0x7f, 0x0e),
                                          QColor(0x2c, 0xa0, 0x2c), QColor(0xd6, 0x27, 0x28),
                                          QColor(0x94, 0x67, 0xbd), QColor(0x8c, 0x56, 0x4b),
                                          QColor(0xe3, 0x77, 0xc2)};
const std::array<QColor, 3> kAxisColours{QColor(0xd6, 0x27, 0x28), QColor(0x2c, 0xa0, 0x2c),
                                         QColor(0x1f, 0x77, 0xb4)};
const std::array<double, 6> kWindows{2.0, 5.0, 10.0, 15.0, 20.0, 30.0};
// Smallest y span shown per plot (a flat signal gets this much room) [displayed unit].
const std::array<double, 3> kMinSpan{2.0, 2.0, 0.02};

const char* plotTitle(int plot) {
  switch (plot) {
    case LivePlotsModel::Positions:
      return "Joint angles: measured (solid) and true (dashed)";
    case LivePlotsModel::Handle:
      return "Handle position (base frame, from the primary estimate)";
    default:
      return "Motor torques written by the engine";
  }
}

// A round step (1, 2 or 5 x 10^k) giving about `ticks` intervals over span.
double niceStep(double span, int ticks) {
  const double raw = span / ticks;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  const double f = raw / mag;
  const double nice = f <= 1.0 ? 1.0 : f <= 2.0 ? 2.0 : f <= 5.0 ? 5.0 : 10.0;
  return nice * mag;
}

}  // namespace

LivePlotsPanel::LivePlotsPanel(EngineController& controller, QWidget* parent)
    : QWidget(parent), controller_(controller) {
  auto* controls = new QHBoxLayout;
  const PlotControls pc =
      addPlotControls(controls, QStringLiteral("plot"), true, kWindows,
                      QStringLiteral("Freeze the plots (the engine and recording go on)"));
  joint_box_ = pc.joint;
  window_box_ = pc.window;
  pause_button_ = pc.pause;
  autoscale_box_ = new QCheckBox(QStringLiteral("Autoscale"));
  autoscale_box_->setObjectName(QStringLiteral("plotAutoscale"));
  autoscale_box_->setChecked(true);
  autoscale_box_->setToolTip(
      QStringLiteral("Fit the vertical axes to the data; off: keep the current ranges"));
  controls->addWidget(autoscale_box_);
  controls->addStretch(1);
  info_label_ = new QLabel;
  info_label_->setObjectName(QStringLiteral("plotInfo"));
  controls->addWidget(info_label_);

  auto* splitter = new QSplitter(Qt::Vertical);
  for (int p = 0; p < LivePlotsModel::kPlotCount; ++p) {
    auto* chart = new QChart;
    chart->setAnimationOptions(QChart::NoAnimation);
    chart->setTitle(QString::fromUtf8(plotTitle(p)));
    QFont title_font = chart->titleFont();
    title_font.setBold(true);
    chart->setTitleFont(title_font);
    chart->setMargins(QMargins(4, 2, 4, 2));
    chart->legend()->setAlignment(Qt::AlignRight);
    chart->legend()->setShowToolTips(true);
    auto* x = new QValueAxis;
    // The three plots share the time axis; only the bottom one titles it (the height goes to
    // the plots, which must hold 7 legend entries at the window's minimum size).
    if (p == LivePlotsModel::kPlotCount - 1) x->setTitleText(QStringLiteral("device time [s]"));
    x->setLabelFormat(QStringLiteral("%.1f"));
    x->setTickCount(7);
    auto* y = new QValueAxis;
    y->setTitleText(QString::fromUtf8(LivePlotsModel::yTitle(p)));
    y->setLabelFormat(p == LivePlotsModel::Torques ? QStringLiteral("%.3f")
                                                   : QStringLiteral("%.1f"));
    y->setRange(-1.0, 1.0);
    chart->addAxis(x, Qt::AlignBottom);
    chart->addAxis(y, Qt::AlignLeft);
    auto* view = new QChartView(chart);
    view->setObjectName(QStringLiteral("plotView%1").arg(p));
    view->setRenderHint(QPainter::Antialiasing, false);
    view->setMinimumHeight(140);
    splitter->addWidget(view);
    charts_[static_cast<std::size_t>(p)] = chart;
    views_[static_cast<std::size_t>(p)] = view;
    x_axes_[static_cast<std::size_t>(p)] = x;
    y_axes_[static_cast<std::size_t>(p)] = y;
    connect(chart, &QChart::plotAreaChanged, this, [this] { syncColumns(); });
  }
  // Joint angles and torques list 7 joints in their legends; the handle has 3 coordinates.
  splitter->setStretchFactor(0, 3);
  splitter->setStretchFactor(1, 2);
  splitter->setStretchFactor(2, 3);

  auto* layout = new QVBoxLayout(this);
  layout->setContentsMargins(6, 6, 6, 6);
  layout->addLayout(controls);
  layout->addWidget(splitter, 1);

  connect(joint_box_, &QComboBox::currentIndexChanged, this,
          [this](int) { setJoint(joint_box_->currentData().toInt()); });
  connect(window_box_, &QComboBox::currentIndexChanged, this,
          [this](int) { setWindow(window_box_->currentData().toDouble()); });
  connect(pause_button_, &QPushButton::toggled, this, &LivePlotsPanel::setPaused);
  connect(autoscale_box_, &QCheckBox::toggled, this, &LivePlotsPanel::setAutoscale);
  connect(&controller_, &EngineController::telemetryUpdated, this, [this] { refresh(); });
  connect(&controller_, &EngineController::engineChanged, this, [this] { refresh(true); });

  window_box_->setCurrentIndex(int(kWindows.size()) - 1);
  model_.setWindow(kWindows.back());
  rebuildCharts();
}

void LivePlotsPanel::setJoint(int joint) {
  const int index = joint_box_->findData(joint < 0 || joint >= core::kAllJoints ? -1 : joint);
  if (joint_box_->currentIndex() != index) joint_box_->setCurrentIndex(index);
  if (model_.joint() == joint_box_->currentData().toInt()) return;
  model_.setJoint(joint_box_->currentData().toInt());
  rebuildCharts();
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
  for (QValueAxis* x : x_axes_)
    x->setLabelFormat(model_.window() <= 10.0 ? QStringLiteral("%.1f") : QStringLiteral("%.0f"));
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
  if (on) {
    for (int p = 0; p < LivePlotsModel::kPlotCount; ++p)
      applyAxes(p);
  }
}

void LivePlotsPanel::rebuildCharts() {
  for (int p = 0; p < LivePlotsModel::kPlotCount; ++p) {
    QChart* chart = charts_[static_cast<std::size_t>(p)];
    chart->removeAllSeries();
    auto& list = series_[static_cast<std::size_t>(p)];
    list.clear();
    const bool single = model_.joint() >= 0;
    for (const LivePlotsModel::Series& s : model_.series(p)) {
      auto* line = new QLineSeries;
      line->setName(QString::fromStdString(s.label));
      line->setUseOpenGL(false);
      QColor colour = p == LivePlotsModel::Handle ? kAxisColours[std::size_t(s.joint)]
                                                  : kJointColours[std::size_t(s.joint)];
      QPen pen(colour);
      pen.setWidthF(1.5);
      if (s.truth) {
        pen.setStyle(Qt::DashLine);
        pen.setWidthF(1.2);
        if (single) pen.setColor(QColor(0x20, 0x20, 0x20));
      }
      line->setPen(pen);
      chart->addSeries(line);
      line->attachAxis(x_axes_[static_cast<std::size_t>(p)]);
      line->attachAxis(y_axes_[static_cast<std::size_t>(p)]);
      list.push_back(line);
      if (s.truth && !single) {
        for (QLegendMarker* m : chart->legend()->markers(line))
          m->setVisible(false);
      }
    }
  }
  syncColumns();
}

void LivePlotsPanel::syncColumns() {
  for (int p = 0; p < LivePlotsModel::kPlotCount; ++p) {
    const int w = int(charts_[static_cast<std::size_t>(p)]->plotArea().width());
    if (const int c = HistoryPlotFeed::columnsForWidth(w)) model_.setColumns(p, c);
  }
}

void LivePlotsPanel::showEvent(QShowEvent* event) {
  QWidget::showEvent(event);
  refresh(true);
}

void LivePlotsPanel::applyAxes(int plot) {
  // Until a window of data exists (device time starts at 0), show the first window.
  const double t0 = std::max(model_.windowStart(), 0.0);
  x_axes_[static_cast<std::size_t>(plot)]->setRange(t0, t0 + model_.window());
  if (!autoscale_) return;
  double lo = 0.0;
  double hi = 0.0;
  if (!model_.valueRange(plot, lo, hi)) return;
  const double min_span = kMinSpan[static_cast<std::size_t>(plot)];
  if (hi - lo < min_span) {
    const double mid = 0.5 * (lo + hi);
    lo = mid - 0.5 * min_span;
    hi = mid + 0.5 * min_span;
  }
  QValueAxis* y = y_axes_[static_cast<std::size_t>(plot)];
  // Hysteresis: keep the current range while it holds the data and is not much too large.
  const double cur_lo = y->min();
  const double cur_hi = y->max();
  if (cur_lo <= lo && cur_hi >= hi && (cur_hi - cur_lo) <= 2.5 * (hi - lo)) return;
  const double pad = 0.08 * (hi - lo);
  const double step = niceStep(hi - lo + 2.0 * pad, 5);
  const double nlo = std::floor((lo - pad) / step) * step;
  const double nhi = std::ceil((hi + pad) / step) * step;
  y->setRange(nlo, nhi);
  y->setTickCount(int(std::lround((nhi - nlo) / step)) + 1);
}

void LivePlotsPanel::refresh(bool force) {
  if (!force && !isVisible()) return;
  if (!model_.update(controller_.history())) {
    if (!force) return;
  }
  std::size_t points = 0;
  for (int p = 0; p < LivePlotsModel::kPlotCount; ++p) {
    const auto& ms = model_.series(p);
    auto& qs = series_[static_cast<std::size_t>(p)];
    for (std::size_t i = 0; i < ms.size() && i < qs.size(); ++i) {
      scratch_.resize(qsizetype(ms[i].points.size()));
      for (std::size_t k = 0; k < ms[i].points.size(); ++k) {
        scratch_[qsizetype(k)] = QPointF(ms[i].points[k].t, ms[i].points[k].v);
      }
      qs[i]->replace(scratch_);
      points += ms[i].points.size();
    }
    applyAxes(p);
  }
  ++frames_;
  if (model_.paused()) return;
  const double rate = controller_.settings().config.rate_hz;
  info_label_->setText(QStringLiteral("window %1 s \u00b7 %2 Hz data \u00b7 %3 points drawn "
                                      "(min/max per pixel column)")
                           .arg(model_.window())
                           .arg(rate, 0, 'f', 0)
                           .arg(points));
}

}  // namespace hapticon::ui
