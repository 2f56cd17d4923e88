// SPDX-License-Identifier: MIT
#pragma once
// TuningPlots: the right-hand side of the Tuning tab (docs/console.md, "Tuning"): the joint /
// window / pause row, plots of q̂, q̂̇, q̂̈ of one joint for every running estimator over the truth
// (dashed, in simulation), decimated to the pixel width by HistoryPlotFeed over a rolling window,
// and below them the live score table (TuningScoreTable, filled by the panel).
//
// Threads: GUI thread only.

#include <QWidget>
#include <array>
#include <vector>

#include "hapticon/ui/plots/history_plot_feed.hpp"

class QChart;
class QComboBox;
class QLineSeries;
class QPushButton;
class QValueAxis;

namespace hapticon::ui {

class EngineController;
class TuningScoreTable;
class TuningSession;

class TuningPlots : public QWidget {
  Q_OBJECT

 public:
  static constexpr int kPlotCount = 3;  // q̂, q̂̇, q̂̈

  TuningPlots(EngineController& controller, TuningSession& session, QWidget* parent = nullptr);

  // The plotted joint (0-based, 0..6); jointChanged follows a change, after the redraw.
  void setJoint(int joint);
  int joint() const { return joint_; }
  void setWindow(double seconds);
  // One series per active slot of the session (and the truth on a simulated device).
  void rebuildSeries();
  // Redraws the plots from the history when it has new samples, or always when `force`.
  void refresh(bool force);

  const HistoryPlotFeed& feed() const { return feed_; }
  TuningScoreTable* scoreTable() const { return score_table_; }

 signals:
  void jointChanged(int joint);

 private:
  void syncColumns();
  void applyAxes(int plot);

  EngineController& controller_;
  TuningSession& session_;
  HistoryPlotFeed feed_{kPlotCount};
  int joint_ = 0;

  QComboBox* joint_box_ = nullptr;
  QComboBox* window_box_ = nullptr;
  QPushButton* pause_button_ = nullptr;
  std::array<QChart*, kPlotCount> charts_{};
  std::array<QValueAxis*, kPlotCount> x_axes_{};
  std::array<QValueAxis*, kPlotCount> y_axes_{};
  std::array<std::vector<QLineSeries*>, kPlotCount> series_;
  TuningScoreTable* score_table_ = nullptr;
};

}  // namespace hapticon::ui
