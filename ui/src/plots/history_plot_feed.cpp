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

std::size_t HistoryPlotFeed::pointCount(int plot) const {
  std::size_t n = 0;
  for (const PlotSeries& s : series(plot))
    n += s.points.size();
  return n;
}

}  // namespace hapticon::ui
