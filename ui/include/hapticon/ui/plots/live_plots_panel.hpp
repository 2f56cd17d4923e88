// SPDX-License-Identifier: MIT
#pragma once
// LivePlotsPanel: Qt Charts views of LivePlotsModel (joint angles measured and true, handle
// position, motor torques) over a rolling window, redrawn when the EngineController announces
// new telemetry and only while the panel is visible. Each series gets its decimated points in
// one QLineSeries::replace(); animations and OpenGL are off (the offscreen platform has none).
//
// Threads: GUI thread only.

#include <QList>
#include <QWidget>
#include <array>
#include <vector>

#include "hapticon/ui/plots/live_plots_model.hpp"

class QCheckBox;
class QChart;
class QChartView;
class QComboBox;
class QLabel;
class QLineSeries;
class QPushButton;
class QValueAxis;

namespace hapticon::ui {

class EngineController;

class LivePlotsPanel : public QWidget {
  Q_OBJECT

 public:
  static constexpr const char* kId = "plots";

  explicit LivePlotsPanel(EngineController& controller, QWidget* parent = nullptr);

  LivePlotsModel& model() { return model_; }
  const LivePlotsModel& model() const { return model_; }
  // The Qt series of a plot (same order as model().series(plot)).
  const std::vector<QLineSeries*>& chartSeries(int plot) const {
    return series_[static_cast<std::size_t>(plot)];
  }
  QValueAxis* xAxis(int plot) const { return x_axes_[static_cast<std::size_t>(plot)]; }
  QValueAxis* yAxis(int plot) const { return y_axes_[static_cast<std::size_t>(plot)]; }
  // Frames drawn (updates that replaced the series' points).
  std::uint64_t frames() const { return frames_; }

  // Selects a joint (-1 all), the window [s], pause and autoscale, as the controls do.
  void setJoint(int joint);
  void setWindow(double seconds);
  void setPaused(bool paused);
  void setAutoscale(bool on);

  // Pulls the history into the model and redraws (the controller's telemetryUpdated() calls
  // it; skipped while hidden unless `force`).
  void refresh(bool force = false);

 protected:
  void showEvent(QShowEvent* event) override;

 private:
  void rebuildCharts();
  void syncColumns();
  void applyAxes(int plot);

  EngineController& controller_;
  LivePlotsModel model_;
  std::array<QChart*, LivePlotsModel::kPlotCount> charts_{};
  std::array<QChartView*, LivePlotsModel::kPlotCount> views_{};
  std::array<QValueAxis*, LivePlotsModel::kPlotCount> x_axes_{};
  std::array<QValueAxis*, LivePlotsModel::kPlotCount> y_axes_{};
  std::array<std::vector<QLineSeries*>, LivePlotsModel::kPlotCount> series_;
  QComboBox* joint_box_ = nullptr;
  QComboBox* window_box_ = nullptr;
  QPushButton* pause_button_ = nullptr;
  QCheckBox* autoscale_box_ = nullptr;
  QLabel* info_label_ = nullptr;
  bool autoscale_ = true;
  std::uint64_t frames_ = 0;
  QList<QPointF> scratch_;
};

}  // namespace hapticon::ui
