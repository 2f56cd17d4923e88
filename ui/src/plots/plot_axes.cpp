// SPDX-License-Identifier: MIT
// Axis helpers of the live charts (hapticon/ui/plots/plot_axes.hpp).

#include "hapticon/ui/plots/plot_axes.hpp"

#include <QValueAxis>
#include <cmath>

namespace hapticon::ui {

double plotStep(double span, int ticks) {
  const double raw = span / ticks;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  const double f = raw / mag;
  const double nice = f <= 1.0 ? 1.0 : f <= 2.0 ? 2.0 : f <= 5.0 ? 5.0 : 10.0;
  return nice * mag;
}

void fitValueAxis(QValueAxis* y, double lo, double hi, double min_span, int ticks) {
  if (hi - lo < min_span) {
    const double mid = 0.5 * (lo + hi);
    lo = mid - 0.5 * min_span;
    hi = mid + 0.5 * min_span;
  }
  if (y->min() <= lo && y->max() >= hi && (y->max() - y->min()) <= 2.5 * (hi - lo)) return;
  const double pad = 0.08 * (hi - lo);
  const double step = plotStep(hi - lo + 2.0 * pad, ticks);
  const double nlo = std::floor((lo - pad) / step) * step;
  const double nhi = std::ceil((hi + pad) / step) * step;
  y->setRange(nlo, nhi);
  y->setTickCount(int(std::lround((nhi - nlo) / step)) + 1);
  const QString format = step >= 1.0    ? QStringLiteral("%.0f")
                         : step >= 0.1  ? QStringLiteral("%.1f")
                         : step >= 0.01 ? QStringLiteral("%.2f")
                                        : QStringLiteral("%.3f");
  if (y->labelFormat() != format) y->setLabelFormat(format);
}

}  // namespace hapticon::ui
