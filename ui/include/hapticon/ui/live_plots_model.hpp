#pragma once
// LivePlotsModel: what the Live plots panel draws, computed without Qt. Three plots over a
// rolling time window (kMinWindow..kMaxWindow s, ending at the newest sample):
//   - Positions: measured and true joint angles [°] of one joint or all seven;
//   - Handle: the handle point x, y, z [mm] (base frame, from the primary estimate);
//   - Torques: the motor torques written [N·m] of the chosen joint or all.
// Each series is decimated to its plot's pixel width with core::StreamingMinMax (min and max
// per pixel column), fed incrementally from the TelemetryHistory, so a frame costs the new
// samples plus at most two points per column whatever the engine rate. A change of window,
// width or joint, a history reset, or samples lost from the history rebuilds the columns from
// the history (one pass over the window).
//
// Threads: GUI thread only (plain object).

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "hapticon/core/decimator.hpp"
#include "hapticon/ui/telemetry_history.hpp"

namespace hapticon::ui {

class LivePlotsModel {
 public:
  enum Plot { Positions = 0, Handle = 1, Torques = 2 };
  static constexpr int kPlotCount = 3;
  static constexpr double kMinWindow = 2.0;   // [s]
  static constexpr double kMaxWindow = 30.0;  // [s]

  struct Series {
    std::string label;  // "J3 measured", "J3 true", "x", "J3"
    SignalId signal;
    double scale = 1.0;  // SI -> displayed unit
    int joint = -1;      // 0-based joint (positions, torques), coordinate (handle)
    bool truth = false;  // a ground-truth series
    core::StreamingMinMax decimator;
    std::vector<core::DecimatedPoint> points;  // displayed unit, oldest first
  };

  LivePlotsModel();

  // Window length [s], clamped to [kMinWindow, kMaxWindow].
  void setWindow(double seconds);
  double window() const { return window_; }
  // -1: all joints; 0..6 one joint.
  void setJoint(int joint);
  int joint() const { return joint_; }
  // Pixel columns of a plot (>= 1; clamped to 1..10000).
  void setColumns(int plot, int columns);
  int columns(int plot) const { return columns_[static_cast<std::size_t>(plot)]; }
  // While paused update() changes nothing; on resume it catches up.
  void setPaused(bool paused) { paused_ = paused; }
  bool paused() const { return paused_; }

  // Takes in the history's new samples and recomputes the points. Returns true when the
  // points changed.
  bool update(const TelemetryHistory& history);

  const std::vector<Series>& series(int plot) const {
    return series_[static_cast<std::size_t>(plot)];
  }
  // Window shown by the last update() [s, device time].
  double windowStart() const { return t1_ - window_; }
  double windowEnd() const { return t1_; }
  // Range of the plot's points in the displayed unit; false when it has none.
  bool valueRange(int plot, double& lo, double& hi) const;
  // Total points of a plot (all series).
  std::size_t pointCount(int plot) const;
  std::uint64_t rebuilds() const { return rebuilds_; }

  static const char* yTitle(int plot);  // "joint angle [°]", ...

 private:
  void buildSeries();
  void configureDecimators();
  void refill(const TelemetryHistory& history);

  double window_ = 10.0;
  int joint_ = -1;
  bool paused_ = false;
  std::array<int, kPlotCount> columns_{800, 800, 800};
  std::array<std::vector<Series>, kPlotCount> series_;
  bool dirty_ = true;  // decimators must be rebuilt from the history
  std::uint64_t generation_ = 0;
  std::uint64_t consumed_ = 0;  // history sequence fed so far
  double t1_ = 0.0;
  std::uint64_t rebuilds_ = 0;
};

}  // namespace hapticon::ui
