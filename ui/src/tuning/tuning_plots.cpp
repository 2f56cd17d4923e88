// SPDX-License-Identifier: MIT
#include "hapticon/ui/tuning/tuning_plots.hpp"

#include <QChart>
#include <QChartView>
#include <QComboBox>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QLegend>
#include <QLineSeries>
#include <QPen>
#include <QPushButton>
#include <QSplitter>
#include <QVBoxLayout>
#include <QValueAxis>
#include <algorithm>
#include <cmath>

#include "hapticon/ui/plots/plot_axes.hpp"
#include "hapticon/ui/plots/plot_controls.hpp"
#include "hapticon/ui/session/engine_controller.hpp"
#include "hapticon/ui/tuning/tuning_score_table.hpp"
#include "hapticon/ui/tuning/tuning_session.hpp"
#include "tuning/tuning_detail.hpp"

namespace hapticon::ui {

namespace {

const std::array<double, 5> kWindows{2.0, 5.0, 10.0, 20.0, 30.0};
const std::array<Quantity, 3> kEstimateQuantity{Quantity::EstimateQ, Quantity::EstimateQd,
                                                Quantity::EstimateQdd};
const std::array<Quantity, 3> kTrueQuantity{Quantity::TrueQ, Quantity::TrueQd, Quantity::TrueQdd};
const std::array<double, 3> kMinSpan{0.5, 5.0, 50.0};  // smallest y span [°, °/s, °/s²]

}  // namespace

TuningPlots::TuningPlots(EngineController& controller, TuningSession& session, QWidget* parent)
    : QWidget(parent), controller_(controller), session_(session) {
  auto* v = new QVBoxLayout(this);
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
  score_table_ = new TuningScoreTable;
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
}

void TuningPlots::setJoint(int joint) {
  const int j = std::clamp(joint, 0, core::kAllJoints - 1);
  const int i = joint_box_->findData(j);
  if (joint_box_->currentIndex() != i) joint_box_->setCurrentIndex(i);
  if (j == joint_) return;
  joint_ = j;
  rebuildSeries();
  refresh(true);
  emit jointChanged(j);
}

void TuningPlots::setWindow(double seconds) {
  feed_.setWindow(std::clamp(seconds, kWindows.front(), kWindows.back()));
  for (QValueAxis* x : x_axes_)
    x->setLabelFormat(feed_.window() <= 10.0 ? QStringLiteral("%.1f") : QStringLiteral("%.0f"));
  refresh(true);
}

void TuningPlots::rebuildSeries() {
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
      truth.scale = detail::kRadToDeg;
      truth.joint = joint_;
      truth.truth = true;
      list.push_back(std::move(truth));
    }
    for (int s : active) {
      PlotSeries ps;
      ps.label = detail::slotLabel(s, session_.slot(s)->estimator).toStdString();
      ps.signal = {kEstimateQuantity[std::size_t(p)], joint_, s};
      ps.scale = detail::kRadToDeg;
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
        QStringLiteral("[%1]").arg(QString::fromUtf8(detail::kSignalUnit[std::size_t(p)])));
    chart->removeAllSeries();
    auto& qs = series_[std::size_t(p)];
    qs.clear();
    for (const PlotSeries& ps : feed_.series(p)) {
      auto* line = new QLineSeries;
      line->setName(QString::fromStdString(ps.label));
      line->setUseOpenGL(false);
      QPen pen(ps.truth ? QColor(0x50, 0x50, 0x50) : detail::kSlotColours[std::size_t(ps.tag + 1)]);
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

void TuningPlots::syncColumns() {
  bool changed = false;
  for (int p = 0; p < kPlotCount; ++p) {
    const int w = int(charts_[std::size_t(p)]->plotArea().width());
    const int columns = HistoryPlotFeed::columnsForWidth(w);
    if (columns > 0 && columns != feed_.columns(p)) {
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

void TuningPlots::applyAxes(int plot) {
  const double t0 = std::max(feed_.windowStart(), 0.0);
  x_axes_[std::size_t(plot)]->setRange(t0, t0 + feed_.window());
  double lo = 0.0;
  double hi = 0.0;
  // Robust: a filter's start-up transient after a (re)start does not set the scale.
  if (!feed_.robustRange(plot, lo, hi)) return;
  fitValueAxis(y_axes_[std::size_t(plot)], lo, hi, kMinSpan[std::size_t(plot)], 5);
}

void TuningPlots::refresh(bool force) {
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

}  // namespace hapticon::ui
