// SPDX-License-Identifier: MIT
#pragma once
// Plain plot data the analysis view models hand to their widgets (no Qt widgets here): a colour
// map on a regular grid, polylines drawn over it, and histogram series. Everything is already in
// the unit it is shown in (mm, degrees, N·m); the titles say which.
//
// Threads: plain values, no thread affinity.

#include <QString>
#include <cmath>
#include <limits>
#include <utility>
#include <vector>

namespace hapticon::ui {

// Values on a regular grid: cell (iu, iv) covers [u0 + iu cell, u0 + (iu + 1) cell) x [v0 + iv
// cell, ...); row-major index iv * nu + iu; NaN marks an empty cell.
struct GridImage {
  QString u_title;  // e.g. "x [mm]"
  QString v_title;
  QString value_title;  // legend title, e.g. "cond(J_d)" or "mean |error| [mm]"
  double u0 = 0.0, v0 = 0.0, cell = 1.0;
  int nu = 0, nv = 0;
  std::vector<double> values;
  double lo = 0.0, hi = 1.0;  // colour range (lo <= hi)
  bool empty() const { return nu <= 0 || nv <= 0; }
  double at(int iu, int iv) const {
    return values[std::size_t(iv) * std::size_t(nu) + std::size_t(iu)];
  }
  // Smallest and largest finite value, or (NaN, NaN) when every cell is empty.
  std::pair<double, double> finiteRange() const {
    double a = std::numeric_limits<double>::infinity(), b = -a;
    for (double v : values) {
      if (std::isfinite(v)) {
        a = std::min(a, v);
        b = std::max(b, v);
      }
    }
    if (a > b) return {std::nan(""), std::nan("")};
    return {a, b};
  }
};

// A line in the plot's coordinates (same units as GridImage's u and v).
struct Polyline {
  std::vector<std::pair<double, double>> points;
  bool closed = false;
  QString label;  // legend text, may be empty
};

// One histogram series: counts in `counts.size()` equal bins over [lo, hi), as a percentage of
// the series' total (so series with different totals compare).
struct HistogramSeries {
  QString name;
  double lo = 0.0, hi = 1.0;
  std::vector<double> percent;
  double overflow_percent = 0.0;  // beyond hi
};

struct HistogramPlot {
  QString title;
  QString x_title;  // e.g. "|error| [mm]"
  std::vector<HistogramSeries> series;
};

}  // namespace hapticon::ui
