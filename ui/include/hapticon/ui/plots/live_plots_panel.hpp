// SPDX-License-Identifier: MIT
#pragma once
// LivePlotsPanel: the Live plots tab (docs/console.md, "Live plots"): Qt Charts views of
// LivePlotsModel over a rolling window, the time axis in seconds before the newest sample.
//   - View "Joint estimates": a grid of angle / rate / acceleration (rows) by joint (columns),
//     or the three charts of one joint; the primary estimate over the dashed ground truth
//     (simulated device) and an optional comparison estimator.
//   - View "Handle": position, velocity, acceleration and angular velocity, base frame.
//   - View "Measured angles and torques".
// While the panel is visible a 60 Hz frame timer drains the engine's telemetry into the history
// (EngineController::drain) and redraws the shown charts only; hidden charts and views cost
// nothing. The lines are drawn by one PlotTraceItem per chart; the chart's QLineSeries stay
// empty and carry the legend (names and pens). The axes are set only when their range changes.
// Points sit at the centre of their pixel column, the newest at the right edge, so a chart is
// repainted whole only when a new column starts or its range changes, otherwise only its newest
// columns and only when their pixels changed. The vertical autoscale runs at 10 Hz.
//
// Threads: GUI thread only.

#include <QRectF>
#include <QTimer>
#include <QWidget>
#include <array>
#include <cstdint>
#include <vector>

#include "hapticon/ui/plots/live_plots_model.hpp"

class QCheckBox;
class QChart;
class QChartView;
class QComboBox;
class QLabel;
class QLineSeries;
class QPushButton;
class QStackedWidget;
class QValueAxis;

namespace hapticon::ui {

class EngineController;
class PlotTraceItem;

class LivePlotsPanel : public QWidget {
  Q_OBJECT

 public:
  static constexpr const char* kId = "plots";
  static constexpr double kFrameRateHz = 60.0;

  explicit LivePlotsPanel(EngineController& controller, QWidget* parent = nullptr);

  LivePlotsModel& model() { return model_; }
  const LivePlotsModel& model() const { return model_; }
  using View = LivePlotsModel::View;

  // The Qt objects of a plot of a view: legend series (same order as model().series(view,
  // plot), no points), the line item holding the points, the axes and the chart view.
  const std::vector<QLineSeries*>& legendSeries(View view, int plot) const {
    return plot_(view, plot).legend;
  }
  const PlotTraceItem* traces(View view, int plot) const { return plot_(view, plot).traces; }
  QChart* chart(View view, int plot) const { return plot_(view, plot).chart; }
  QChartView* chartView(View view, int plot) const { return plot_(view, plot).view; }
  QValueAxis* xAxis(View view, int plot) const { return plot_(view, plot).x; }
  QValueAxis* yAxis(View view, int plot) const { return plot_(view, plot).y; }
  QComboBox* comparisonBox() const { return compare_box_; }
  QComboBox* viewBox() const { return view_box_; }
  // Frames drawn (refreshes that gave the shown charts new points), and those of them that
  // repainted at least one chart (the others changed no pixel).
  std::uint64_t frames() const { return frames_; }
  std::uint64_t paintedFrames() const;

  // Selects the view, a joint (-1 all), the comparison slot (-1 none; until the operator
  // chooses, the first comparison estimator running), the window [s], pause and autoscale, as
  // the controls do.
  void setView(View view);
  void setJoint(int joint);
  void setComparisonSlot(int slot);
  void setWindow(double seconds);
  void setPaused(bool paused);
  void setAutoscale(bool on);

  // Pulls the history into the model and redraws the shown charts (the frame timer calls it;
  // skipped while hidden unless `force`).
  void refresh(bool force = false);

 protected:
  void showEvent(QShowEvent* event) override;
  void hideEvent(QHideEvent* event) override;

 private:
  struct Plot {
    QChart* chart = nullptr;
    QChartView* view = nullptr;
    QValueAxis* x = nullptr;
    QValueAxis* y = nullptr;
    PlotTraceItem* traces = nullptr;
    std::vector<QLineSeries*> legend;
    double x_span = 0.0;  // the x range set, [-x_span, 0]
    bool x_narrow = false;
    // What the lines were last mapped with: while these stay, only the newest columns change.
    std::int64_t k_end = 0;
    double y_min = 0.0;
    double y_max = 0.0;
    QRectF area;
    std::size_t series_count = 0;
    std::array<int, 20> tail{};  // per line: point count, the newest points' pixel rows
  };
  const Plot& plot_(View view, int plot) const {
    return plots_[static_cast<std::size_t>(view)][static_cast<std::size_t>(plot)];
  }
  Plot& plot_(View view, int plot) {
    return plots_[static_cast<std::size_t>(view)][static_cast<std::size_t>(plot)];
  }
  Plot makePlot(View view, int plot, bool compact);
  void rebuildSeries(View view);
  void rebuildAllSeries();
  void showPlots();
  void syncColumns(View view, int plot);
  void syncEstimators();
  void applyComparison(int slot);
  void applyAxes(int plot, bool rescale);
  void mapPoints(int plot);
  void frameTick();

  EngineController& controller_;
  LivePlotsModel model_;
  std::array<std::vector<Plot>, LivePlotsModel::kViewCount> plots_;
  QStackedWidget* stack_ = nullptr;
  QComboBox* view_box_ = nullptr;
  QComboBox* joint_box_ = nullptr;
  QComboBox* window_box_ = nullptr;
  QComboBox* compare_box_ = nullptr;
  QPushButton* pause_button_ = nullptr;
  QCheckBox* autoscale_box_ = nullptr;
  QLabel* info_label_ = nullptr;
  QTimer frame_timer_;
  bool autoscale_ = true;
  std::uint64_t frames_ = 0;
  std::uint64_t painted_frames_ = 0;
  int updates_this_frame_ = 0;
  std::uint64_t estimator_epoch_ = ~std::uint64_t(0);
  std::string primary_name_;
  int info_countdown_ = 0;
  int rescale_count_ = 0;
  bool compare_chosen_ = false;  // the operator picked a comparison (or none) in the box
};

}  // namespace hapticon::ui
