// SPDX-License-Identifier: MIT
#include "hapticon/ui/analysis/analysis_plots.hpp"

#include <QImage>
#include <QPainter>
#include <QPainterPath>
#include <algorithm>
#include <array>
#include <cmath>

#include "hapticon/ui/shell/style.hpp"

namespace hapticon::ui {

namespace {

QString tickText(double v, double step) {
  const int decimals = step >= 1.0 ? 0 : std::min(6, int(std::ceil(-std::log10(step) - 1e-9)));
  if (std::abs(v) < step * 1e-6) v = 0.0;
  QString s = QString::number(v, 'f', decimals);
  if (v < 0) s.replace(0, 1, QChar(0x2212));
  return s;
}

void drawCentredText(QPainter& p, const QRect& r, const QString& text) {
  p.setPen(palette::kAxis);
  p.drawText(r, Qt::AlignCenter | Qt::TextWordWrap, text);
}

const std::array<QColor, 5> kSeriesColours{QColor(0x1f, 0x5f, 0xbf), QColor(0xe0, 0x7b, 0x10),
                                           QColor(0x2e, 0x8b, 0x57), QColor(0xc6, 0x28, 0x28),
                                           QColor(0x7b, 0x3f, 0xa8)};

}  // namespace

QColor colourRamp(double t) {
  // Viridis at eight stops, linearly interpolated.
  static const std::array<std::array<double, 3>, 8> kStops{{{0.267, 0.005, 0.329},
                                                            {0.275, 0.194, 0.497},
                                                            {0.213, 0.359, 0.552},
                                                            {0.153, 0.498, 0.558},
                                                            {0.122, 0.633, 0.530},
                                                            {0.288, 0.758, 0.428},
                                                            {0.626, 0.854, 0.223},
                                                            {0.993, 0.906, 0.144}}};
  if (!std::isfinite(t)) t = 0.0;
  t = std::clamp(t, 0.0, 1.0) * double(kStops.size() - 1);
  const std::size_t i = std::min<std::size_t>(std::size_t(t), kStops.size() - 2);
  const double f = t - double(i);
  auto mix = [&](int c) { return kStops[i][c] * (1.0 - f) + kStops[i + 1][c] * f; };
  return QColor::fromRgbF(float(mix(0)), float(mix(1)), float(mix(2)));
}

double niceStep(double span, int ticks) {
  if (!(span > 0.0) || ticks < 1) return 1.0;
  const double raw = span / ticks;
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  const double m = raw / p;
  return (m < 1.5 ? 1.0 : m < 3.5 ? 2.0 : m < 7.5 ? 5.0 : 10.0) * p;
}

// ---------------------------------------------------------------------------------------------

GridMapView::GridMapView(QWidget* parent) : QWidget(parent) {
  setAutoFillBackground(true);
  setBackgroundRole(QPalette::Base);
}

void GridMapView::setTitle(const QString& title) {
  title_ = title;
  update();
}

void GridMapView::setImage(GridImage image) {
  image_ = std::move(image);
  update();
}

void GridMapView::setOutlines(std::vector<Polyline> outlines) {
  outlines_ = std::move(outlines);
  update();
}

void GridMapView::setEmptyText(const QString& text) {
  empty_text_ = text;
  update();
}

void GridMapView::paintEvent(QPaintEvent*) {
  QPainter p(this);
  p.setRenderHint(QPainter::Antialiasing, true);
  const QFontMetrics fm(font());
  const int line = fm.height();
  QRect area = rect().adjusted(6, 4, -6, -4);
  p.setPen(palette::kAxis);
  QFont bold = font();
  bold.setBold(true);
  p.setFont(bold);
  // Wrapped onto a second line when the view is narrow rather than cut at both ends.
  const QRect title_rect = p.fontMetrics().boundingRect(
      QRect(area.left(), area.top(), area.width(), 2 * line), Qt::AlignHCenter | Qt::TextWordWrap,
      title_);
  p.drawText(QRect(area.left(), area.top(), area.width(), title_rect.height()),
             Qt::AlignHCenter | Qt::TextWordWrap, title_);
  p.setFont(font());
  area.setTop(area.top() + title_rect.height() + 4);
  if (image_.empty()) {
    drawCentredText(p, area, empty_text_);
    return;
  }
  // Data extent: the grid and the outlines.
  double u0 = image_.u0, u1 = image_.u0 + image_.nu * image_.cell;
  double v0 = image_.v0, v1 = image_.v0 + image_.nv * image_.cell;
  for (const Polyline& l : outlines_) {
    for (const auto& [u, v] : l.points) {
      u0 = std::min(u0, u);
      u1 = std::max(u1, u);
      v0 = std::min(v0, v);
      v1 = std::max(v1, v);
    }
  }
  const double pad = 0.03 * std::max(u1 - u0, v1 - v0);
  u0 -= pad;
  u1 += pad;
  v0 -= pad;
  v1 += pad;
  // Layout: v tick labels on the left, colour bar on the right, u ticks and title below.
  const int left = fm.horizontalAdvance(QStringLiteral("\u2212000")) + line + 8;
  const int bar_w = 14;
  const int bar_labels = fm.horizontalAdvance(QStringLiteral("00.000")) + 6;
  const int right = bar_w + bar_labels + line + 16;
  const int bottom = 2 * line + 8;
  QRect plot(area.left() + left, area.top(), area.width() - left - right,
             area.height() - bottom - 4);
  if (plot.width() < 40 || plot.height() < 40) return;
  // Equal scales on both axes (mm on both).
  const double scale = std::min(plot.width() / (u1 - u0), plot.height() / (v1 - v0));
  const int pw = int((u1 - u0) * scale), ph = int((v1 - v0) * scale);
  plot =
      QRect(plot.left() + (plot.width() - pw) / 2, plot.top() + (plot.height() - ph) / 2, pw, ph);
  auto toPx = [&](double u, double v) {
    return QPointF(plot.left() + (u - u0) * scale, plot.bottom() - (v - v0) * scale);
  };
  p.fillRect(plot, QColor(0xfa, 0xfb, 0xfc));
  // Grid and ticks: at most as many as their labels need side by side ("−150" and a gap).
  const int tick_room = fm.horizontalAdvance(QStringLiteral("\u2212000")) + 10;
  const double step = niceStep(std::max(u1 - u0, v1 - v0), std::clamp(pw / tick_room, 2, 6));
  p.setPen(QPen(palette::kGrid, 1));
  for (double u = std::ceil(u0 / step) * step; u <= u1; u += step) {
    p.drawLine(toPx(u, v0), toPx(u, v1));
  }
  for (double v = std::ceil(v0 / step) * step; v <= v1; v += step) {
    p.drawLine(toPx(u0, v), toPx(u1, v));
  }
  // Cells.
  QImage img(image_.nu, image_.nv, QImage::Format_ARGB32);
  img.fill(Qt::transparent);
  const double span = image_.hi - image_.lo;
  for (int iv = 0; iv < image_.nv; ++iv) {
    for (int iu = 0; iu < image_.nu; ++iu) {
      const double val = image_.at(iu, iv);
      if (!std::isfinite(val)) continue;
      img.setPixelColor(iu, image_.nv - 1 - iv,
                        colourRamp(span > 0 ? (val - image_.lo) / span : 0.5));
    }
  }
  const QPointF a = toPx(image_.u0, image_.v0 + image_.nv * image_.cell);
  const QPointF b = toPx(image_.u0 + image_.nu * image_.cell, image_.v0);
  p.setRenderHint(QPainter::SmoothPixmapTransform, false);
  p.drawImage(QRectF(a, b), img);
  // Outlines.
  for (const Polyline& l : outlines_) {
    if (l.points.size() < 2) continue;
    QPainterPath path(toPx(l.points[0].first, l.points[0].second));
    for (std::size_t i = 1; i < l.points.size(); ++i) {
      path.lineTo(toPx(l.points[i].first, l.points[i].second));
    }
    if (l.closed) path.closeSubpath();
    p.setPen(QPen(palette::kError, 2, Qt::DashLine));
    p.setBrush(Qt::NoBrush);
    p.drawPath(path);
  }
  // Frame, tick labels, axis titles.
  p.setPen(QPen(palette::kAxis, 1));
  p.drawRect(plot);
  for (double u = std::ceil(u0 / step) * step; u <= u1; u += step) {
    const QPointF t = toPx(u, v0);
    p.drawLine(t, t + QPointF(0, 4));
    p.drawText(QRectF(t.x() - 30, t.y() + 4, 60, line), Qt::AlignHCenter, tickText(u, step));
  }
  for (double v = std::ceil(v0 / step) * step; v <= v1; v += step) {
    const QPointF t = toPx(u0, v);
    p.drawLine(t, t - QPointF(4, 0));
    p.drawText(QRectF(t.x() - left + line, t.y() - line / 2.0, left - line - 6, line),
               Qt::AlignRight | Qt::AlignVCenter, tickText(v, step));
  }
  p.drawText(QRect(plot.left(), plot.bottom() + line + 6, plot.width(), line), Qt::AlignHCenter,
             image_.u_title);
  p.save();
  p.translate(area.left() + line / 2.0 + 2, plot.center().y());
  p.rotate(-90);
  // Rotated titles may run past the plot's height, up to the view's edges.
  const double v_room =
      2.0 * std::min(plot.center().y() - area.top(), rect().bottom() - 2 - plot.center().y());
  p.drawText(QRectF(-v_room / 2.0, -line / 2.0, v_room, line), Qt::AlignCenter,
             fm.elidedText(image_.v_title, Qt::ElideRight, int(v_room)));
  p.restore();
  // Colour bar.
  const QRect bar(plot.right() + 12, plot.top() + line / 2, bar_w, plot.height() - line);
  for (int y = 0; y < bar.height(); ++y) {
    p.setPen(colourRamp(1.0 - double(y) / std::max(1, bar.height() - 1)));
    p.drawLine(bar.left(), bar.top() + y, bar.right(), bar.top() + y);
  }
  p.setPen(palette::kAxis);
  p.drawRect(bar);
  const double bstep = niceStep(span > 0 ? span : 1.0, 4);
  for (double v = std::ceil(image_.lo / bstep) * bstep; v <= image_.hi + 1e-12; v += bstep) {
    const double y = bar.bottom() - (span > 0 ? (v - image_.lo) / span : 0.5) * bar.height();
    p.drawLine(QPointF(bar.right(), y), QPointF(bar.right() + 3, y));
    p.drawText(QRectF(bar.right() + 5, y - line / 2.0, bar_labels, line),
               Qt::AlignLeft | Qt::AlignVCenter, tickText(v, bstep));
  }
  p.save();
  p.translate(bar.right() + bar_labels + line / 2.0 + 6, bar.center().y());
  p.rotate(90);
  const double bar_room =
      2.0 * std::min(bar.center().y() - area.top(), rect().bottom() - 2 - bar.center().y());
  p.drawText(QRectF(-bar_room / 2.0, -line / 2.0, bar_room, line), Qt::AlignCenter,
             fm.elidedText(image_.value_title, Qt::ElideRight, int(bar_room)));
  p.restore();
  // Outline legend.
  if (!outlines_.empty() && !outlines_.front().label.isEmpty()) {
    const QString text = outlines_.front().label;
    const int w = fm.horizontalAdvance(text) + 34;
    const QRect box(plot.right() - w - 4, plot.top() + 4, w, line + 4);
    p.fillRect(box, QColor(255, 255, 255, 220));
    p.setPen(QPen(palette::kError, 2, Qt::DashLine));
    p.drawLine(box.left() + 4, box.center().y(), box.left() + 24, box.center().y());
    p.setPen(palette::kAxis);
    p.drawText(box.adjusted(28, 0, 0, 0), Qt::AlignVCenter | Qt::AlignLeft, text);
  }
}

// ---------------------------------------------------------------------------------------------

HistogramView::HistogramView(QWidget* parent) : QWidget(parent) {
  setAutoFillBackground(true);
  setBackgroundRole(QPalette::Base);
}

void HistogramView::setPlot(HistogramPlot plot) {
  plot_ = std::move(plot);
  update();
}

void HistogramView::setEmptyText(const QString& text) {
  empty_text_ = text;
  update();
}

void HistogramView::paintEvent(QPaintEvent*) {
  QPainter p(this);
  p.setRenderHint(QPainter::Antialiasing, true);
  const QFontMetrics fm(font());
  const int line = fm.height();
  QRect area = rect().adjusted(6, 4, -8, -4);
  QFont bold = font();
  bold.setBold(true);
  p.setFont(bold);
  p.setPen(palette::kAxis);
  p.drawText(QRect(area.left(), area.top(), area.width(), line), Qt::AlignHCenter, plot_.title);
  p.setFont(font());
  area.setTop(area.top() + line + 4);
  if (plot_.series.empty()) {
    drawCentredText(p, area, empty_text_);
    return;
  }
  double x0 = 1e300, x1 = -1e300, ymax = 0.0;
  for (const HistogramSeries& s : plot_.series) {
    x0 = std::min(x0, s.lo);
    x1 = std::max(x1, s.hi);
    for (double v : s.percent)
      ymax = std::max(ymax, v);
  }
  if (!(x1 > x0)) x1 = x0 + 1.0;
  if (!(ymax > 0.0)) ymax = 1.0;
  const double ystep = niceStep(ymax, 4);
  ymax = std::ceil(ymax / ystep) * ystep;
  const int left = fm.horizontalAdvance(QStringLiteral("00.0")) + line + 10;
  const int bottom = 2 * line + 8;
  const QRect plot(area.left() + left, area.top() + 2, area.width() - left,
                   area.height() - bottom - 2);
  if (plot.width() < 40 || plot.height() < 30) return;
  auto toPx = [&](double x, double y) {
    return QPointF(plot.left() + (x - x0) / (x1 - x0) * plot.width(),
                   plot.bottom() - y / ymax * plot.height());
  };
  const double xstep = niceStep(x1 - x0, 6);
  p.setPen(QPen(palette::kGrid, 1));
  for (double y = 0; y <= ymax + 1e-12; y += ystep)
    p.drawLine(toPx(x0, y), toPx(x1, y));
  for (std::size_t k = 0; k < plot_.series.size(); ++k) {
    const HistogramSeries& s = plot_.series[k];
    if (s.percent.empty()) continue;
    const double w = (s.hi - s.lo) / double(s.percent.size());
    QPainterPath path(toPx(s.lo, 0));
    for (std::size_t i = 0; i < s.percent.size(); ++i) {
      path.lineTo(toPx(s.lo + w * double(i), s.percent[i]));
      path.lineTo(toPx(s.lo + w * double(i + 1), s.percent[i]));
    }
    path.lineTo(toPx(s.hi, 0));
    QColor fillc = kSeriesColours[k % kSeriesColours.size()];
    fillc.setAlpha(40);
    p.setBrush(fillc);
    p.setPen(QPen(kSeriesColours[k % kSeriesColours.size()], 1.6));
    p.drawPath(path);
  }
  p.setBrush(Qt::NoBrush);
  p.setPen(QPen(palette::kAxis, 1));
  p.drawRect(plot);
  for (double x = std::ceil(x0 / xstep) * xstep; x <= x1 + 1e-12; x += xstep) {
    const QPointF t = toPx(x, 0);
    p.drawLine(t, t + QPointF(0, 4));
    p.drawText(QRectF(t.x() - 30, t.y() + 4, 60, line), Qt::AlignHCenter, tickText(x, xstep));
  }
  for (double y = 0; y <= ymax + 1e-12; y += ystep) {
    const QPointF t = toPx(x0, y);
    p.drawLine(t, t - QPointF(4, 0));
    p.drawText(QRectF(area.left() + line, t.y() - line / 2.0, left - line - 6, line),
               Qt::AlignRight | Qt::AlignVCenter, tickText(y, ystep));
  }
  p.drawText(QRect(plot.left(), plot.bottom() + line + 6, plot.width(), line), Qt::AlignHCenter,
             plot_.x_title);
  p.save();
  p.translate(area.left() + line / 2.0, plot.center().y());
  p.rotate(-90);
  p.drawText(QRectF(-plot.height() / 2.0, -line / 2.0, plot.height(), line), Qt::AlignCenter,
             QStringLiteral("% of samples"));
  p.restore();
  // Legend (top right).
  int w = 0;
  for (const HistogramSeries& s : plot_.series)
    w = std::max(w, fm.horizontalAdvance(s.name));
  w += 30;
  QRect box(plot.right() - w - 6, plot.top() + 6, w, int(plot_.series.size()) * line + 6);
  p.fillRect(box, QColor(255, 255, 255, 220));
  for (std::size_t k = 0; k < plot_.series.size(); ++k) {
    const int y = box.top() + 3 + int(k) * line + line / 2;
    p.setPen(QPen(kSeriesColours[k % kSeriesColours.size()], 3));
    p.drawLine(box.left() + 4, y, box.left() + 20, y);
    p.setPen(palette::kAxis);
    p.drawText(QRect(box.left() + 26, y - line / 2, w - 26, line), Qt::AlignVCenter,
               plot_.series[k].name);
  }
}

}  // namespace hapticon::ui
