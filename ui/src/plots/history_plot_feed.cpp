// SPDX-License-Identifier: MIT
#include "hapticon/ui/plots/history_plot_feed.hpp"

#include <algorithm>
#include <cmath>

namespace hapticon::ui {

namespace {
constexpr std::size_t kSpareColumns = 4;  // the window spans columns + 1 grid columns
}  // namespace

HistoryPlotFeed::HistoryPlotFeed(int plots)
    : plots_(static_cast<std::size_t>(std::max(plots, 1))) {}

void HistoryPlotFeed::setWindow(double seconds) {
  if (!(seconds > 0.0) || seconds == window_) return;
  window_ = seconds;
  for (Plot& p : plots_)
    configure(p);
}

int HistoryPlotFeed::columnsForWidth(int width_px) {
  return width_px > 10 ? std::max(32, (width_px + 31) / 32 * 32) : 0;
}

void HistoryPlotFeed::setColumns(int plot, int columns) {
  if (plot < 0 || plot >= plotCount()) return;
  Plot& p = plots_[static_cast<std::size_t>(plot)];
  const int c = std::clamp(columns, 1, 10000);
  if (c == p.columns) return;
  p.columns = c;
  configure(p);
}

void HistoryPlotFeed::setSeries(int plot, std::vector<PlotSeries> series) {
  if (plot < 0 || plot >= plotCount()) return;
  Plot& p = plots_[static_cast<std::size_t>(plot)];
  p.series = std::move(series);
  configure(p);
}

void HistoryPlotFeed::configure(Plot& p) {
  for (PlotSeries& s : p.series) {
    s.decimator.configure(window_ / p.columns, static_cast<std::size_t>(p.columns) + kSpareColumns);
    s.points.clear();
  }
  dirty_ = true;
}

void HistoryPlotFeed::refill(const TelemetryHistory& history) {
  const double t1 = history.newestTime();
  const auto [a, b] = history.range(t1 - window_ - window_ / 100.0, t1);
  for (Plot& p : plots_) {
    for (PlotSeries& s : p.series) {
      s.decimator.clear();
      const double k = s.scale;
      core::StreamingMinMax& d = s.decimator;
      history.forEach(s.signal, a, b,
                      [&d, k](double t, float v) { d.add(t, k * static_cast<double>(v)); });
    }
  }
  consumed_ = b;
  ++rebuilds_;
}

bool HistoryPlotFeed::update(const TelemetryHistory& history) {
  if (paused_) return false;
  if (history.empty()) {
    bool had = false;
    for (Plot& p : plots_) {
      for (PlotSeries& s : p.series) {
        had = had || !s.points.empty();
        s.points.clear();
        s.decimator.clear();
      }
    }
    consumed_ = 0;
    generation_ = history.generation();
    return had;
  }
  const bool lost = consumed_ < history.firstSequence() || consumed_ > history.endSequence();
  if (dirty_ || lost || generation_ != history.generation()) {
    refill(history);
    dirty_ = false;
    generation_ = history.generation();
  } else if (consumed_ == history.endSequence()) {
    return false;
  } else {
    const std::uint64_t end = history.endSequence();
    for (Plot& p : plots_) {
      for (PlotSeries& s : p.series) {
        const double k = s.scale;
        core::StreamingMinMax& d = s.decimator;
        history.forEach(s.signal, consumed_, end,
                        [&d, k](double t, float v) { d.add(t, k * static_cast<double>(v)); });
      }
    }
    consumed_ = end;
  }
  t1_ = history.newestTime();
  const double t0 = t1_ - window_;
  for (Plot& p : plots_) {
    for (PlotSeries& s : p.series) {
      s.points.clear();
      s.decimator.collect(t0, t1_, [&s](const core::DecimatedPoint& q) { s.points.push_back(q); });
    }
  }
  return true;
}

bool HistoryPlotFeed::valueRange(int plot, double& lo, double& hi) const {
  bool any = false;
  for (const PlotSeries& s : series(plot)) {
    for (const core::DecimatedPoint& p : s.points) {
      if (!any) {
        lo = hi = p.v;
        any = true;
      } else {
        lo = std::min(lo, p.v);
        hi = std::max(hi, p.v);
      }
    }
  }
  return any;
}

bool HistoryPlotFeed::robustRange(int plot, double& lo, double& hi) const {
  bool any = false;
  auto join = [&](double a, double b) {
    lo = any ? std::min(lo, a) : a;
    hi = any ? std::max(hi, b) : b;
    any = true;
  };
  for (const PlotSeries& s : series(plot)) {
    if (s.points.empty()) continue;
    scratch_.clear();
    for (const core::DecimatedPoint& p : s.points)
      scratch_.push_back(p.v);
    const std::size_t n = scratch_.size();
    const auto [min_it, max_it] = std::minmax_element(scratch_.begin(), scratch_.end());
    const double min = *min_it;
    const double max = *max_it;
    if (n < kRobustMinPoints) {
      join(min, max);
      continue;
    }
    const auto k_lo = static_cast<std::ptrdiff_t>(std::floor(kRobustTail * double(n - 1)));
    const auto k_hi = static_cast<std::ptrdiff_t>(n - 1) - k_lo;
    std::nth_element(scratch_.begin(), scratch_.begin() + k_lo, scratch_.end());
    const double q_lo = scratch_[std::size_t(k_lo)];
    std::nth_element(scratch_.begin() + k_lo, scratch_.begin() + k_hi, scratch_.end());
    const double q_hi = scratch_[std::size_t(k_hi)];
    const double fence = kRobustFence * (q_hi - q_lo);
    if (min >= q_lo - fence && max <= q_hi + fence) {
      join(min, max);
      continue;
    }
    // The extent of the points inside the fences (q_lo and q_hi themselves always are).
    double in_lo = q_lo;
    double in_hi = q_hi;
    for (double v : scratch_) {
      if (v >= q_lo - fence && v < in_lo) in_lo = v;
      if (v <= q_hi + fence && v > in_hi) in_hi = v;
    }
    join(in_lo, in_hi);
  }
  return any;
}

std::size_t HistoryPlotFeed::pointCount(int plot) const {
  std::size_t n = 0;
  for (const PlotSeries& s : series(plot))
    n += s.points.size();
  return n;
}

}  // namespace hapticon::ui
