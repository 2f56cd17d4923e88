// SPDX-License-Identifier: MIT
#pragma once
// LivePlotsModel: what the Live plots panel draws, computed without Qt, over a rolling time
// window (kMinWindow..kMaxWindow s, ending at the newest sample). Three views:
//   - Estimates: per joint J1..J7 the primary estimator's q̂ [°], q̂̇ [°/s] and q̂̈ [°/s²], over the
//     ground truth when the device is simulated, and optionally one comparison estimator. Plot
//     index row * 7 + joint (rows: angle, rate, acceleration); with one joint chosen only that
//     joint's three plots have series, in drawing order: the truth, the comparison, the primary.
//     Legends name the estimator ("J3 truth", "J3 ekf", "J3 nmkf" for one joint; "truth", "ekf",
//     "nmkf" in the grid of all joints, whose chart titles name the joint and the quantity): "q̂"
//     with its combining accent came out as a plain "q" in Qt Charts' legends.
//   - Handle (base frame, from the primary estimate): position x, y, z [mm], velocity [mm/s],
//     acceleration [m/s²], angular velocity [°/s].
//   - Measured: measured joint angles [°] (and the true ones for one joint when simulated) and
//     the motor torques written [N·m].
// Each view has its own HistoryPlotFeed (min and max per pixel column, fed incrementally from the
// TelemetryHistory); update() feeds only the current view's.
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
  enum class View { Estimates = 0, Handle = 1, Measured = 2 };
  static constexpr int kViewCount = 3;
  // Estimates: rows of the grid.
  enum EstimateRow { Angle = 0, Rate = 1, Acceleration = 2 };
  static constexpr int kEstimateRows = 3;
  static constexpr int kJoints = 7;
  enum HandlePlot {
    HandlePosition = 0,
    HandleVelocity = 1,
    HandleAcceleration = 2,
    HandleAngularVelocity = 3
  };
  enum MeasuredPlot { MeasuredAngles = 0, MeasuredTorques = 1 };
  static constexpr double kMinWindow = 2.0;   // [s]
  static constexpr double kMaxWindow = 30.0;  // [s]
  // PlotSeries::tag of the estimates' series: the slot (-1 primary, 0.. comparison), or kNoSlot.
  static constexpr int kNoSlot = -2;

  using Series = PlotSeries;

  LivePlotsModel();

  static int plotCount(View view);
  static int estimatePlot(int row, int joint) { return row * kJoints + joint; }

  void setView(View view);
  View view() const { return view_; }
  // Window length [s], clamped to [kMinWindow, kMaxWindow].
  void setWindow(double seconds);
  double window() const { return feeds_[0].window(); }
  // -1: all joints; 0..6 one joint.
  void setJoint(int joint);
  int joint() const { return joint_; }
  // The comparison estimator shown beside the primary: a slot 0..kMaxComparisonEstimators-1 and
  // its name (legends), or -1 for none.
  void setComparison(int slot, const std::string& name);
  int comparisonSlot() const { return comparison_slot_; }
  const std::string& comparisonName() const { return comparison_name_; }
  // The primary estimator's name for the legends ("J3 nmkf"; empty: "J3 estimate").
  void setPrimaryName(const std::string& name);
  const std::string& primaryName() const { return primary_name_; }
  // Whether the ground truth is plotted (a simulated device).
  void setTruth(bool on);
  bool truth() const { return truth_; }
  // Pixel columns of a plot of a view (clamped to 1..10000).
  void setColumns(View view, int plot, int columns);
  int columns(View view, int plot) const { return feed(view).columns(plot); }
  // While paused update() changes nothing; on resume it catches up.
  void setPaused(bool paused);
  bool paused() const { return paused_; }

  // Takes in the history's new samples for the current view and recomputes its points. Returns
  // true when the points changed.
  bool update(const TelemetryHistory& history);

  const std::vector<Series>& series(View view, int plot) const { return feed(view).series(plot); }
  const std::vector<Series>& series(int plot) const { return series(view_, plot); }
  // The plots of the current view that are shown (estimates: all 21, or the chosen joint's 3).
  bool plotShown(View view, int plot) const;
  std::vector<int> shownPlots() const;
  // Window shown by the last update() [s, device time].
  double windowStart() const { return feed(view_).windowStart(); }
  double windowEnd() const { return feed(view_).windowEnd(); }
  // Range of a current-view plot's points in the displayed unit; false when it has none.
  bool valueRange(int plot, double& lo, double& hi) const;
  // HistoryPlotFeed::robustRange of a current-view plot.
  bool robustRange(int plot, double& lo, double& hi) const;
  // Points of a current-view plot (all series), and of every shown plot.
  std::size_t pointCount(int plot) const;
  std::size_t shownPointCount() const;
  std::uint64_t rebuilds() const;

  // The chart title naming the quantity ("J3 angle", "Handle velocity (base frame)").
  static std::string title(View view, int plot);
  // The unit only ("[°]", "[°/s]", "[°/s²]", "[mm]", "[mm/s]", "[m/s²]", "[N·m]"): the title
  // names the quantity.
  static const char* yTitle(View view, int plot);
  // Smallest vertical span an autoscale shows (a flat signal gets this much room) [unit].
  static double minSpan(View view, int plot);

 private:
  const HistoryPlotFeed& feed(View v) const { return feeds_[static_cast<std::size_t>(v)]; }
  HistoryPlotFeed& feed(View v) { return feeds_[static_cast<std::size_t>(v)]; }
  void buildSeries();

  View view_ = View::Estimates;
  int joint_ = -1;
  int comparison_slot_ = -1;
  std::string comparison_name_;
  std::string primary_name_;
  bool truth_ = false;
  bool paused_ = false;
  std::array<HistoryPlotFeed, kViewCount> feeds_{HistoryPlotFeed(kEstimateRows * kJoints),
                                                 HistoryPlotFeed(4), HistoryPlotFeed(2)};
};

}  // namespace hapticon::ui
