// SPDX-License-Identifier: MIT
#include "hapticon/ui/haptics/zwidth_plot.hpp"

#include <QPainter>
#include <QPainterPath>
#include <algorithm>
#include <array>
#include <cmath>

#include "hapticon/ui/shell/style.hpp"

namespace hapticon::ui {

namespace {

const QColor kTheory{0x20, 0x20, 0x20};
const QColor kDefault{0x8a, 0x4b, 0x00};

// Powers of ten enclosing [lo, hi] (positive values only), at least `decades` wide.
void decadeRange(double lo, double hi, double& out_lo, double& out_hi, int decades) {
  double a = std::floor(std::log10(lo) + 1e-9);
  double b = std::ceil(std::log10(hi) - 1e-9);
  while (b - a < decades) {
    b += 1.0;
    if (b - a < decades) a -= 1.0;
  }
  out_lo = std::pow(10.0, a);
  out_hi = std::pow(10.0, b);
}

// 0.01 .. 10000 written out, other decades as 10 with a superscript exponent.
QString superscriptLabel(double v) {
  const int e = int(std::lround(std::log10(v)));
  if (e >= 0 && e <= 4) return QString::number(std::pow(10.0, e), 'f', 0);
  if (e < 0 && e >= -2) return QString::number(v, 'f', -e);
  static const std::array<QChar, 10> sup{QChar(0x2070), QChar(0x00b9), QChar(0x00b2), QChar(0x00b3),
                                         QChar(0x2074), QChar(0x2075), QChar(0x2076), QChar(0x2077),
                                         QChar(0x2078), QChar(0x2079)};
  QString s = QStringLiteral("10");
  if (e < 0) s += QChar(0x207b);
  for (QChar c : QString::number(std::abs(e)))
    s += sup[std::size_t(c.digitValue())];
  return s;
}

QPen curvePen(const ZWidthPlotCurve& c, int measured_index) {
  switch (c.kind) {
    case ZWidthCurveKind::Theory:
      return QPen(kTheory, 1.6, Qt::DashLine);
    case ZWidthCurveKind::Default:
      return QPen(kDefault, 2.0, Qt::DotLine);
    case ZWidthCurveKind::Measured:
      break;
  }
  return QPen(zwidthCurveColour(measured_index), 2.0);
}

}  // namespace

QColor zwidthCurveColour(int index) {
  static const std::array<QColor, 8> colours{QColor(0x1f, 0x5f, 0xbf), QColor(0xe0, 0x7b, 0x10),
                                             QColor(0x2e, 0x8b, 0x57), QColor(0x7b, 0x3f, 0xa8),
                                             QColor(0x00, 0x8b, 0x8b), QColor(0xb8, 0x86, 0x0b),
                                             QColor(0xd0, 0x40, 0x90), QColor(0x55, 0x6b, 0x2f)};
  return colours[std::size_t(index) % colours.size()];
}

ZWidthPlot::ZWidthPlot(QWidget* parent) : QWidget(parent) {
  QFont small = font();  // the legend and the ticks, a point smaller than the tab's text
  small.setPointSizeF(std::max(7.0, small.pointSizeF() - 1.0));
  setFont(small);
  setSizePolicy(QSizePolicy::Expanding, QSizePolicy::Expanding);
  setAttribute(Qt::WA_OpaquePaintEvent);
}

void ZWidthPlot::setData(ZWidthPlotData data) {
  data_ = std::move(data);
  fitAxes();
  update();
}

void ZWidthPlot::fitAxes() {
  double b_min = 1e300, b_max = 0.0, k_min = 1e300, k_max = 0.0;
  const auto take = [&](double b, double k) {
    if (b > 0.0 && std::isfinite(b)) b_min = std::min(b_min, b), b_max = std::max(b_max, b);
    if (k > 0.0 && std::isfinite(k)) k_min = std::min(k_min, k), k_max = std::max(k_max, k);
  };
  for (const ZWidthPlotCurve& c : data_.curves) {
    // The default curve's steep end (K -> 0 at B = b) would stretch the axis to no purpose.
    for (const core::ZWidthPoint& pt : c.points) {
      if (c.kind == ZWidthCurveKind::Default && pt.max_stiffness < 1e-2 * c.points[0].max_stiffness)
        continue;
      take(pt.damping, pt.max_stiffness);
    }
  }
  for (const ZWidthPlotElement& e : data_.elements)
    take(e.damping, e.stiffness);
  if (b_max <= 0.0) b_min = 0.1, b_max = 100.0;
  if (k_max <= 0.0) k_min = 100.0, k_max = 1e4;
  decadeRange(b_min, b_max, b_lo_, b_hi_, 3);
  // Below 1 N/m a wall is not felt: the axis stops there (lower values are drawn on it).
  decadeRange(std::max(k_min, 1.0), std::max(k_max, 10.0), k_lo_, k_hi_, 2);
}

QPointF ZWidthPlot::toPixel(double damping, double stiffness) const {
  const auto frac = [](double v, double lo, double hi) {
    if (!(v > lo)) return 0.0;  // B = 0, K = 0 and below the axis: on the axis
    return std::min(1.0, std::log10(v / lo) / std::log10(hi / lo));
  };
  return {area_.left() + frac(damping, b_lo_, b_hi_) * area_.width(),
          area_.bottom() - frac(stiffness, k_lo_, k_hi_) * area_.height()};
}

void ZWidthPlot::paintEvent(QPaintEvent*) {
  QPainter p(this);
  p.fillRect(rect(), palette().color(QPalette::Base));
  p.setRenderHint(QPainter::Antialiasing);
  const QFontMetrics fm(font());
  const double left = fm.horizontalAdvance(QStringLiteral("100000")) + fm.height() + 10;
  const double bottom = 2.2 * fm.height() + 10 + legendHeight(width() - 12.0);
  area_ =
      QRectF(left, 8, std::max(10.0, width() - left - 12), std::max(10.0, height() - bottom - 8));
  drawAxes(p);
  p.save();
  p.setClipRect(area_.adjusted(-4, -4, 4, 4));
  drawCurves(p);
  drawElements(p);
  p.restore();
  drawLegend(p);
}

void ZWidthPlot::drawAxes(QPainter& p) const {
  const QFontMetrics fm(font());
  p.setPen(QPen(palette::kGrid, 1));
  const auto decades = [](double lo, double hi) {
    std::vector<double> v;
    for (double d = lo; d <= hi * 1.0001; d *= 10.0)
      v.push_back(d);
    return v;
  };
  for (double b : decades(b_lo_, b_hi_)) {
    for (int m = 2; m < 10 && b * m < b_hi_; ++m) {
      const double x = toPixel(b * m, k_lo_).x();
      p.setPen(QPen(palette::kGrid, 0.6));
      p.drawLine(QPointF(x, area_.top()), QPointF(x, area_.bottom()));
    }
  }
  p.setPen(palette::kAxis);
  for (double b : decades(b_lo_, b_hi_)) {
    const double x = toPixel(b, k_lo_).x();
    p.setPen(QPen(palette::kGrid.darker(115), 1));
    p.drawLine(QPointF(x, area_.top()), QPointF(x, area_.bottom()));
    p.setPen(palette::kAxis);
    const QString s = superscriptLabel(b);
    p.drawText(QPointF(x - fm.horizontalAdvance(s) / 2.0, area_.bottom() + fm.ascent() + 3), s);
  }
  for (double k : decades(k_lo_, k_hi_)) {
    const double y = toPixel(b_lo_, k).y();
    p.setPen(QPen(palette::kGrid.darker(115), 1));
    p.drawLine(QPointF(area_.left(), y), QPointF(area_.right(), y));
    p.setPen(palette::kAxis);
    const QString s = superscriptLabel(k);
    p.drawText(QPointF(area_.left() - fm.horizontalAdvance(s) - 4, y + fm.ascent() / 2.0 - 1), s);
  }
  p.setPen(QPen(palette::kAxis, 1));
  p.setBrush(Qt::NoBrush);
  p.drawRect(area_);
  const QString bx = QStringLiteral("virtual damping B [N\u00b7s/m]");
  p.drawText(QPointF(area_.center().x() - fm.horizontalAdvance(bx) / 2.0,
                     area_.bottom() + 2 * fm.height() + 3),
             bx);
  const QString ky = QStringLiteral("stiffness K [N/m]");
  p.save();
  p.translate(fm.ascent() + 1, area_.center().y() + fm.horizontalAdvance(ky) / 2.0);
  p.rotate(-90);
  p.drawText(QPointF(0, 0), ky);
  p.restore();
}

void ZWidthPlot::drawCurves(QPainter& p) const {
  int measured = 0;
  for (const ZWidthPlotCurve& c : data_.curves) {
    const QPen pen = curvePen(c, measured);
    if (c.kind == ZWidthCurveKind::Measured) ++measured;
    if (c.points.empty()) continue;
    QPainterPath path(toPixel(c.points[0].damping, c.points[0].max_stiffness));
    for (std::size_t i = 1; i < c.points.size(); ++i)
      path.lineTo(toPixel(c.points[i].damping, c.points[i].max_stiffness));
    p.setPen(pen);
    p.setBrush(Qt::NoBrush);
    p.drawPath(path);
    if (c.kind == ZWidthCurveKind::Measured) {
      p.setBrush(pen.color());
      for (const core::ZWidthPoint& pt : c.points)
        p.drawEllipse(toPixel(pt.damping, pt.max_stiffness), 2.5, 2.5);
    }
  }
}

void ZWidthPlot::drawElements(QPainter& p) const {
  const QFontMetrics fm(font());
  for (const ZWidthPlotElement& e : data_.elements) {
    const QPointF c = toPixel(e.damping, e.stiffness);
    if (e.inside) {
      p.setPen(QPen(palette::kOk.darker(130), 1.2));
      p.setBrush(palette::kOk);
      p.drawEllipse(c, 5.5, 5.5);
    } else {
      p.setPen(QPen(palette::kError, 2.0));
      p.setBrush(Qt::NoBrush);
      p.drawEllipse(c, 6.5, 6.5);
      p.drawLine(c + QPointF(-4, -4), c + QPointF(4, 4));
      p.drawLine(c + QPointF(-4, 4), c + QPointF(4, -4));
    }
    p.setPen(palette::kAxis);
    const QString name = QString::fromStdString(e.name);
    double x = c.x() + 9;
    if (x + fm.horizontalAdvance(name) > area_.right()) x = c.x() - 9 - fm.horizontalAdvance(name);
    p.drawText(QPointF(x, c.y() - 6), name);
  }
}

std::vector<ZWidthPlot::LegendEntry> ZWidthPlot::legend() const {
  std::vector<LegendEntry> entries;
  int measured = 0;
  for (const ZWidthPlotCurve& c : data_.curves) {
    entries.push_back({curvePen(c, measured), 0, QString::fromStdString(c.label)});
    if (c.kind == ZWidthCurveKind::Measured) ++measured;
  }
  bool any_in = false, any_out = false;
  for (const ZWidthPlotElement& e : data_.elements)
    (e.inside ? any_in : any_out) = true;
  if (any_in)
    entries.push_back({QPen(palette::kOk), 1, QStringLiteral("element within the limit")});
  if (any_out)
    entries.push_back({QPen(palette::kError), 2, QStringLiteral("element beyond the limit")});
  return entries;
}

// Entries flow left to right in rows under the axis title; returns the rows' total height.
double ZWidthPlot::legendHeight(double avail) const {
  return layoutLegend(avail, nullptr);
}

double ZWidthPlot::layoutLegend(double avail, std::vector<QPointF>* at) const {
  const QFontMetrics fm(font());
  const double row = fm.height() + 1, swatch = 24, gap = 12;
  double x = 0.0, y = 0.0;
  bool first = true;
  for (const LegendEntry& e : legend()) {
    const double w = swatch + 4 + fm.horizontalAdvance(e.text);
    if (!first && x + w > avail) {
      x = 0.0;
      y += row;
    }
    if (at != nullptr) at->push_back({x, y});
    x += w + gap;
    first = false;
  }
  return first ? 0.0 : y + row;
}

void ZWidthPlot::drawLegend(QPainter& p) const {
  const std::vector<LegendEntry> entries = legend();
  std::vector<QPointF> at;
  const double left = 6.0;
  const double h = layoutLegend(width() - 2 * left, &at);
  const QFontMetrics fm(font());
  const double top = height() - h - 2, row = fm.height() + 1, swatch = 24;
  for (std::size_t i = 0; i < entries.size(); ++i) {
    const LegendEntry& e = entries[i];
    const double y = top + at[i].y() + row / 2.0;
    const QPointF a(left + at[i].x(), y), b(left + at[i].x() + swatch, y);
    if (e.marker == 0) {
      p.setPen(e.pen);
      p.drawLine(a, b);
    } else if (e.marker == 1) {
      p.setPen(QPen(palette::kOk.darker(130), 1.2));
      p.setBrush(palette::kOk);
      p.drawEllipse((a + b) / 2.0, 4.5, 4.5);
    } else {
      p.setPen(QPen(palette::kError, 2.0));
      p.setBrush(Qt::NoBrush);
      p.drawEllipse((a + b) / 2.0, 5, 5);
    }
    p.setPen(palette::kAxis);
    p.drawText(QPointF(b.x() + 4, y + fm.ascent() / 2.0 - 1), e.text);
  }
}

}  // namespace hapticon::ui
