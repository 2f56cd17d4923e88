// SPDX-License-Identifier: MIT
#include "hapticon/ui/haptics/energy_strip.hpp"

#include <QPainter>
#include <QPainterPath>
#include <algorithm>
#include <cmath>

#include "hapticon/ui/shell/style.hpp"

namespace hapticon::ui {

namespace {

double newestFinite(const std::vector<double>& v) {
  for (auto it = v.rbegin(); it != v.rend(); ++it)
    if (std::isfinite(*it)) return *it;
  return std::nan("");
}

// A symmetric-enough range that always holds 0 and the data, with a little headroom.
void valueRange(const std::vector<double>& v, double& lo, double& hi) {
  lo = 0.0;
  hi = 0.0;
  for (double x : v) {
    if (!std::isfinite(x)) continue;
    lo = std::min(lo, x);
    hi = std::max(hi, x);
  }
  const double span = std::max(hi - lo, 1e-3);
  hi += 0.1 * span;
  lo -= 0.1 * span;
}

}  // namespace

EnergyStrip::EnergyStrip(QWidget* parent) : QWidget(parent) {
  setSizePolicy(QSizePolicy::Expanding, QSizePolicy::Preferred);
  setAttribute(Qt::WA_OpaquePaintEvent);
}

void EnergyStrip::setData(EnergyStripData data) {
  data_ = std::move(data);
  update();
}

double EnergyStrip::latestEnergy() const {
  return newestFinite(data_.energy_mj);
}
double EnergyStrip::latestPower() const {
  return newestFinite(data_.power_mw);
}

void EnergyStrip::paintEvent(QPaintEvent*) {
  QPainter p(this);
  p.fillRect(rect(), palette().color(QPalette::Base));
  p.setRenderHint(QPainter::Antialiasing);
  const QFontMetrics fm(font());
  const double left = fm.horizontalAdvance(QStringLiteral("\u22120.000")) + 10;
  const double axis = fm.height() + 6;
  const double h = (height() - axis - 4) / 2.0;
  const double right = fm.horizontalAdvance(QStringLiteral("now")) / 2.0 + 4;
  const QRectF top(left, 2, width() - left - right, h - 2);
  const QRectF bottom(left, h + 2, width() - left - right, h - 2);
  drawPanel(p, top, data_.energy_mj, QStringLiteral("Observer energy"), QStringLiteral("mJ"),
            palette::kUpperArm);
  drawPanel(p, bottom, data_.power_mw, QStringLiteral("Dissipated power"), QStringLiteral("mW"),
            palette::kForearm);
  // The time axis under both panels: seconds before now.
  p.setPen(palette::kAxis);
  const int ticks = std::max(1, int(std::floor(data_.window_s)));
  for (int s = 0; s <= ticks; ++s) {
    const double x = bottom.right() - bottom.width() * double(s) / data_.window_s;
    if (x < bottom.left() - 0.5) break;
    const QString label = s == 0 ? QStringLiteral("now") : QStringLiteral("\u2212%1 s").arg(s);
    p.drawText(QPointF(x - fm.horizontalAdvance(label) / 2.0, bottom.bottom() + fm.ascent() + 3),
               label);
  }
}

void EnergyStrip::drawPanel(QPainter& p, const QRectF& r, const std::vector<double>& v,
                            const QString& title, const QString& unit, const QColor& colour) const {
  const QFontMetrics fm(font());
  double lo = 0.0, hi = 0.0;
  valueRange(v, lo, hi);
  const auto y = [&](double x) { return r.bottom() - (x - lo) / (hi - lo) * r.height(); };
  const auto xt = [&](double t) { return r.right() + t / data_.window_s * r.width(); };
  p.setPen(QPen(palette::kGrid, 1));
  p.setBrush(Qt::NoBrush);
  for (int s = 1; s < data_.window_s; ++s)
    p.drawLine(QPointF(xt(-s), r.top()), QPointF(xt(-s), r.bottom()));
  p.setPen(QPen(palette::kAxis, 0.8, Qt::DashLine));
  p.drawLine(QPointF(r.left(), y(0.0)), QPointF(r.right(), y(0.0)));
  p.setPen(QPen(palette::kAxis, 1));
  p.drawRect(r);
  // Nothing observed yet: no scale to read (a range around zero would print as "-0.000").
  const double latest = newestFinite(v);
  for (double tick : {lo, hi}) {
    if (!std::isfinite(latest)) break;
    const QString s = QString::number(tick, 'f', hi - lo < 0.1 ? 3 : (hi - lo < 10 ? 2 : 0));
    p.drawText(QPointF(r.left() - fm.horizontalAdvance(s) - 4,
                       tick == hi ? r.top() + fm.ascent() : r.bottom() - 2),
               s);
  }
  QPainterPath path;
  bool pen_down = false;
  for (std::size_t i = 0; i < v.size() && i < data_.t.size(); ++i) {
    if (!std::isfinite(v[i]) || data_.t[i] < -data_.window_s) {
      pen_down = false;
      continue;
    }
    const QPointF pt(xt(data_.t[i]), y(v[i]));
    if (pen_down) {
      path.lineTo(pt);
    } else {
      path.moveTo(pt);
      pen_down = true;
    }
  }
  p.save();
  p.setClipRect(r);
  p.setPen(QPen(colour, 1.5));
  p.drawPath(path);
  p.restore();
  const QString head = std::isfinite(latest)
                           ? QStringLiteral("%1: %2 %3").arg(title).arg(latest, 0, 'f', 3).arg(unit)
                           : QStringLiteral("%1 [%2]: not observed").arg(title, unit);
  p.setPen(palette::kAxis);
  p.drawText(QPointF(r.left() + 6, r.top() + fm.ascent() + 2), head);
}

}  // namespace hapticon::ui
