// SPDX-License-Identifier: MIT
#pragma once
// HistoryPlotFeed: series of TelemetryHistory signals decimated to their plot's pixel width,
// over a rolling window ending at the newest sample. Shared by the Live plots and the Tuning
// panels' models. Each series folds samples into a core::StreamingMinMax (min and max per pixel
// column) as they arrive, so a frame costs the new samples plus at most two points per column
// whatever the engine rate. A change of window, columns or series, a history reset, or samples
// lost from the history rebuilds the columns from the history (one pass over the window).
//
// Threads: GUI thread only (plain object).

#include <cstdint>
#include <string>
#include <vector>

#include "hapticon/core/util/decimator.hpp"
#include "hapticon/ui/session/telemetry_history.hpp"

namespace hapticon::ui {

struct PlotSeries {
  std::string label;  // legend text
  SignalId signal;
  double scale = 1.0;  // SI -> displayed unit
  int joint = -1;      // 0-based joint or coordinate (colour choice)
  bool truth = false;  // a ground-truth series (drawn dashed)
  int tag = -1;        // the owner's use (the Tuning panel: estimator slot)
  core::StreamingMinMax decimator;
  std::vector<core::DecimatedPoint> points;  // displayed unit, oldest first
};

class HistoryPlotFeed {
 public:
  // `plots` plots, each with no series and 800 columns; window 10 s.
  explicit HistoryPlotFeed(int plots);

  int plotCount() const { return static_cast<int>(plots_.size()); }
  // Window length [s] (> 0; the owner clamps it).
  void setWindow(double seconds);
  double window() const { return window_; }
  // Pixel columns of a plot, clamped to 1..10000.
  void setColumns(int plot, int columns);
  // The columns for a plot area `width_px` wide: the width rounded up to a multiple of 32 px
  // (the area moves by a few pixels whenever the y labels change width, and each change of
  // columns rebuilds the decimators from the whole window); 0 while the plot is not laid out.
  static int columnsForWidth(int width_px);
  int columns(int plot) const { return plots_[static_cast<std::size_t>(plot)].columns; }
  // While paused update() changes nothing; on resume it catches up.
  void setPaused(bool paused) { paused_ = paused; }
  bool paused() const { return paused_; }

  // Replaces a plot's series (their decimators are configured here).
  void setSeries(int plot, std::vector<PlotSeries> series);
  const std::vector<PlotSeries>& series(int plot) const {
    return plots_[static_cast<std::size_t>(plot)].series;
  }

  // Takes in the history's new samples and recomputes the points. Returns true when the
  // points changed.
  bool update(const TelemetryHistory& history);

  double windowStart() const { return t1_ - window_; }
  double windowEnd() const { return t1_; }
  // Range of the plot's points in the displayed unit; false when it has none.
  bool valueRange(int plot, double& lo, double& hi) const;
  // The range an autoscale should show: per series, the points inside the fences
  // [q_lo - k s, q_hi + k s] around the series' bulk (q_lo, q_hi: its kRobustTail and
  // 1 - kRobustTail quantiles, s = q_hi - q_lo, k = kRobustFence), joined over the series.
  // A short excursion far outside the bulk (a filter's start-up transient after a (re)start,
  // a single spike) is left out, so it cannot fix the scale for the whole window; motion that
  // fills more than kRobustTail of the window, or stays within k s of the bulk, is kept whole.
  // A series of fewer than kRobustMinPoints points counts whole. False when there are no points.
  bool robustRange(int plot, double& lo, double& hi) const;
  static constexpr double kRobustTail = 0.02;
  static constexpr double kRobustFence = 0.5;
  static constexpr std::size_t kRobustMinPoints = 50;
  std::size_t pointCount(int plot) const;
  std::uint64_t rebuilds() const { return rebuilds_; }

 private:
  struct Plot {
    int columns = 800;
    std::vector<PlotSeries> series;
  };
  void configure(Plot& plot);
  void refill(const TelemetryHistory& history);

  std::vector<Plot> plots_;
  double window_ = 10.0;
  bool paused_ = false;
  bool dirty_ = true;  // decimators must be rebuilt from the history
  std::uint64_t generation_ = 0;
  std::uint64_t consumed_ = 0;  // history sequence fed so far
  double t1_ = 0.0;
  std::uint64_t rebuilds_ = 0;
  mutable std::vector<double> scratch_;  // robustRange()'s quantiles
};

}  // namespace hapticon::ui
