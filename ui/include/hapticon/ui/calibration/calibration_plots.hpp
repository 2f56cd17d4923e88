// SPDX-License-Identifier: MIT
#pragma once
// The Calibration tab's plots:
//   CalibrationLivePlots     the joint angles [°] and motor torques [N·m] of the run, from the
//                            console's TelemetryHistory through a HistoryPlotFeed (decimated to
//                            the plot's pixel columns, as the Live plots and the Tuning panel do);
//   CalibrationResidualPlot  the gravity fit's residual holding torque per pose [mN·m], one point
//                            per joint, the fitted poses and the held-out ones in two colours.
//
// Threads: GUI thread only.

#include <QChartView>
#include <QWidget>
#include <array>
#include <vector>

#include "hapticon/core/calibration/calibration.hpp"
#include "hapticon/ui/plots/history_plot_feed.hpp"

class QChart;
class QLineSeries;
class QScatterSeries;
class QValueAxis;

namespace hapticon::ui {

class EngineController;

class CalibrationLivePlots : public QWidget {
  Q_OBJECT

 public:
  explicit CalibrationLivePlots(EngineController& controller, QWidget* parent = nullptr);
  // Takes in the new telemetry and redraws (force: even when hidden or unchanged).
  void refresh(bool force = false);
  const HistoryPlotFeed& feed() const { return feed_; }

 private:
  void syncColumns();
  EngineController& controller_;
  HistoryPlotFeed feed_;
  std::array<QChart*, 2> charts_{};
  std::array<QValueAxis*, 2> x_{};
  std::array<QValueAxis*, 2> y_{};
  std::array<std::vector<QLineSeries*>, 2> series_;
};

class CalibrationResidualPlot : public QChartView {
  Q_OBJECT

 public:
  explicit CalibrationResidualPlot(QWidget* parent = nullptr);
  // Shows the residuals of `g` (clears the plot when the gravity step was not done).
  void setResult(const core::GravityResult& g);
  int pointCount() const;

 private:
  QScatterSeries* fit_ = nullptr;
  QScatterSeries* held_ = nullptr;
  QValueAxis* x_ = nullptr;
  QValueAxis* y_ = nullptr;
};

}  // namespace hapticon::ui
