// SPDX-License-Identifier: MIT
#include "hapticon/ui/calibration/calibration_plots.hpp"

#include <QChart>
#include <QHBoxLayout>
#include <QLegend>
#include <QLineSeries>
#include <QPen>
#include <QScatterSeries>
#include <QValueAxis>
#include <algorithm>
#include <cmath>

#include "hapticon/ui/session/engine_controller.hpp"

namespace hapticon::ui {

namespace {

constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;
constexpr double kWindow = 30.0;  // [s]

const std::array<QColor, 7> kJointColours = {QColor(0x1f, 0x77, 0xb4), QColor(0xff, 0x7f, 0x0e),
                                             QColor(0x2c, 0xa0, 0x2c), QColor(0xd6, 0x27, 0x28),
                                             QColor(0x94, 0x67, 0xbd), QColor(0x8c, 0x56, 0x4b),
                                             QColor(0x17, 0xbe, 0xcf)};

QChart* makeChart(const QString& title, const QString& unit, QValueAxis*& x, QValueAxis*& y) {
  auto* chart = new QChart;
  chart->setAnimationOptions(QChart::NoAnimation);
  chart->setTitle(title);
  chart->legend()->setAlignment(Qt::AlignRight);
  chart->setMargins(QMargins(2, 2, 2, 2));
  x = new QValueAxis;
  x->setTitleText(QStringLiteral("t [s]"));
  x->setLabelFormat(QStringLiteral("%.0f"));
  x->setTickCount(7);  // every 5 s of the 30 s window
  y = new QValueAxis;
  y->setTitleText(unit);
  chart->addAxis(x, Qt::AlignBottom);
  chart->addAxis(y, Qt::AlignLeft);
  return chart;
}

}  // namespace

CalibrationLivePlots::CalibrationLivePlots(EngineController& controller, QWidget* parent)
    : QWidget(parent), controller_(controller), feed_(2) {
  feed_.setWindow(kWindow);
  auto* layout = new QHBoxLayout(this);
  layout->setContentsMargins(0, 0, 0, 0);
  const std::array<QString, 2> titles = {QStringLiteral("Joint angles"),
                                         QStringLiteral("Motor torques")};
  const std::array<QString, 2> units = {QStringLiteral("[°]"), QStringLiteral("[N·m]")};
  for (int p = 0; p < 2; ++p) {
    charts_[std::size_t(p)] = makeChart(titles[std::size_t(p)], units[std::size_t(p)],
                                        x_[std::size_t(p)], y_[std::size_t(p)]);
    std::vector<PlotSeries> list;
    for (int j = 0; j < 7; ++j) {
      PlotSeries ps;
      ps.label = QStringLiteral("q%1").arg(j + 1).toStdString();
      ps.signal = {p == 0 ? Quantity::MeasuredQ : Quantity::Torque, j, -1};
      ps.scale = p == 0 ? kRadToDeg : 1.0;
      ps.joint = j;
      list.push_back(std::move(ps));
      auto* line = new QLineSeries;
      line->setName(QStringLiteral("q%1").arg(j + 1));
      QPen pen(kJointColours[std::size_t(j)]);
      pen.setWidthF(1.3);
      line->setPen(pen);
      charts_[std::size_t(p)]->addSeries(line);
      line->attachAxis(x_[std::size_t(p)]);
      line->attachAxis(y_[std::size_t(p)]);
      series_[std::size_t(p)].push_back(line);
    }
    feed_.setSeries(p, std::move(list));
    auto* view = new QChartView(charts_[std::size_t(p)]);
    view->setRenderHint(QPainter::Antialiasing);
    view->setMinimumHeight(230);
    layout->addWidget(view);
    connect(charts_[std::size_t(p)], &QChart::plotAreaChanged, this, [this] { syncColumns(); });
  }
  connect(&controller_, &EngineController::telemetryUpdated, this, [this] { refresh(); });
}

void CalibrationLivePlots::syncColumns() {
  bool changed = false;
  for (int p = 0; p < 2; ++p) {
    const int w = int(charts_[std::size_t(p)]->plotArea().width());
    const int columns = HistoryPlotFeed::columnsForWidth(w);
    if (columns > 0 && columns != feed_.columns(p)) {
      feed_.setColumns(p, columns);
      changed = true;
    }
  }
  if (changed)
    QMetaObject::invokeMethod(
        this, [this] { refresh(true); }, Qt::QueuedConnection);
}

void CalibrationLivePlots::refresh(bool force) {
  if (!force && !isVisible()) return;
  if (!feed_.update(controller_.history()) && !force) return;
  QList<QPointF> points;
  for (int p = 0; p < 2; ++p) {
    const auto& ms = feed_.series(p);
    auto& qs = series_[std::size_t(p)];
    for (std::size_t i = 0; i < ms.size() && i < qs.size(); ++i) {
      points.resize(qsizetype(ms[i].points.size()));
      for (std::size_t k = 0; k < ms[i].points.size(); ++k)
        points[qsizetype(k)] = QPointF(ms[i].points[k].t, ms[i].points[k].v);
      qs[i]->replace(points);
    }
    const double t0 = std::max(feed_.windowStart(), 0.0);
    x_[std::size_t(p)]->setRange(t0, t0 + feed_.window());
    double lo = 0.0;
    double hi = 0.0;
    if (feed_.valueRange(p, lo, hi)) {
      const double span = std::max(hi - lo, p == 0 ? 1.0 : 0.01);
      const double mid = 0.5 * (lo + hi);
      y_[std::size_t(p)]->setRange(mid - 0.55 * span, mid + 0.55 * span);
    }
  }
}

CalibrationResidualPlot::CalibrationResidualPlot(QWidget* parent) : QChartView(parent) {
  auto* chart = new QChart;
  chart->setAnimationOptions(QChart::NoAnimation);
  chart->setTitle(QStringLiteral("Gravity residual per pose (6 joints)"));
  chart->legend()->setAlignment(Qt::AlignBottom);
  chart->setMargins(QMargins(2, 2, 2, 2));
  x_ = new QValueAxis;
  x_->setTitleText(QStringLiteral("pose"));
  x_->setLabelFormat(QStringLiteral("%.0f"));
  y_ = new QValueAxis;
  y_->setTitleText(QStringLiteral("[mN·m]"));
  chart->addAxis(x_, Qt::AlignBottom);
  chart->addAxis(y_, Qt::AlignLeft);
  fit_ = new QScatterSeries;
  fit_->setName(QStringLiteral("fit"));
  fit_->setMarkerSize(6.0);
  fit_->setColor(QColor(0x1f, 0x5f, 0xa8));
  held_ = new QScatterSeries;
  held_->setName(QStringLiteral("held out"));
  held_->setMarkerSize(8.0);
  held_->setMarkerShape(QScatterSeries::MarkerShapeRectangle);
  held_->setColor(QColor(0xe6, 0x7e, 0x22));
  for (QScatterSeries* s : {fit_, held_}) {
    s->setBorderColor(s->color());
    chart->addSeries(s);
    s->attachAxis(x_);
    s->attachAxis(y_);
  }
  setChart(chart);
  setRenderHint(QPainter::Antialiasing);
  setMinimumHeight(160);
  x_->setRange(0, 20);
  x_->setTickCount(5);
  y_->setRange(-1, 1);
}

void CalibrationResidualPlot::setResult(const core::GravityResult& g) {
  QList<QPointF> fit;
  QList<QPointF> held;
  double lo = 0.0;
  double hi = 0.0;
  int last = 0;
  if (g.done) {
    for (const auto& r : g.residuals) {
      // Poses numbered from 1; the two approaches of a pose side by side.
      const double x = r.pose + 1 + (r.approach > 0 ? 0.15 : -0.15);
      for (int j = 0; j < 6; ++j) {
        const double v = r.residual(j) * 1e3;
        (r.held_out ? held : fit).push_back(QPointF(x, v));
        lo = std::min(lo, v);
        hi = std::max(hi, v);
      }
      last = std::max(last, r.pose);
    }
  }
  fit_->replace(fit);
  held_->replace(held);
  // Whole numbers on the ticks: a range of a multiple of 5 poses, a tick every 5.
  const int span = std::max(5, (last + 2 + 4) / 5 * 5);
  x_->setRange(0, span);
  x_->setTickCount(span / 5 + 1);
  const double m = std::max({std::abs(lo), std::abs(hi), 0.1}) * 1.1;
  y_->setRange(-m, m);
}

int CalibrationResidualPlot::pointCount() const {
  return int(fit_->count() + held_->count());
}

}  // namespace hapticon::ui
