// SPDX-License-Identifier: MIT
#pragma once
// LivePlotsModel: what the Live plots panel draws, computed without Qt. Three plots over a
// rolling time window (kMinWindow..kMaxWindow s, ending at the newest sample):
//   - Positions: measured and true joint angles [°] of one joint or all seven;
//   - Handle: the handle point x, y, z [mm] (base frame, from the primary estimate);
//   - Torques: the motor torques written [N·m] of the chosen joint or all.
// Each series is decimated to its plot's pixel width by a HistoryPlotFeed (min and max per
// pixel column, fed incrementally from the TelemetryHistory).
//
// Threads: GUI thread only (plain object).

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "hapticon/ui/plots/history_plot_feed.hpp"
#include "hapticon/ui/session/telemetry_history.hpp"

namespace hapticon::ui {

class LivePlotsModel {
 public:
  enum Plot { Positions = 0, Handle = 1, Torques = 2 };
  static constexpr int kPlotCount = 3;
  static constexpr double kMinWindow = 2.0;   // [s]
  static constexpr double kMaxWindow = 30.0;  // [s]

  // label "J3 measured", "J3 true", "x", "J3"; joint: 0-based joint (positions, torques) or
  // coordinate (handle).
  using Series = PlotSeries;

  LivePlotsModel();

  // Window length [s], clamped to [kMinWindow, kMaxWindow].
  void setWindow(double seconds);
  double window() const { return feed_.window(); }
  // -1: all joints; 0..6 one joint.
  void setJoint(int joint);
  int joint() const { return joint_; }
  // Pixel columns of a plot (>= 1; clamped to 1..10000).
  void setColumns(int plot, int columns);
  int columns(int plot) const { return feed_.columns(plot); }
  // While paused update() changes nothing; on resume it catches up.
  void setPaused(bool paused) { feed_.setPaused(paused); }
  bool paused() const { return feed_.paused(); }

  // Takes in the history's new samples and recomputes the points. Returns true when the
  // points changed.
  bool update(const TelemetryHistory& history);

  const std::vector<Series>& series(int plot) const { return feed_.series(plot); }
  // Window shown by the last update() [s, device time].
  double windowStart() const { return feed_.windowStart(); }
  double windowEnd() const { return feed_.windowEnd(); }
  // Range of the plot's points in the displayed unit; false when it has none.
  bool valueRange(int plot, double& lo, double& hi) const;
  // Total points of a plot (all series).
  std::size_t pointCount(int plot) const;
  std::uint64_t rebuilds() const { return feed_.rebuilds(); }

  // The unit only, which fits the plot's height at the window's minimum size (the chart title
  // names the quantity): "[°]", "[mm]", "[N·m]".
  static const char* yTitle(int plot);

 private:
  void buildSeries();

  int joint_ = -1;
  HistoryPlotFeed feed_{kPlotCount};
};

}  // namespace hapticon::ui
