// SPDX-License-Identifier: MIT
#pragma once
// ZWidthBox: the Haptics tab's "Z-width" group (docs/haptics.md, "The Haptics tab"). The K-B
// plane (ZWidthPlot) with the measured boundaries of one (rate, hand) group, chosen in "Show"
// (from the connected device's description, its `zwidth` section, or from a Measure run), the
// scene's conservative default and the scene's enabled elements checked against the limit the
// scene's rendering uses (its velocity source, the primary estimator, at the loop rate); a line
// under the plot says which limit that is. The 1-DoF theory curve (the exact boundary of a
// sampled wall on a 1-DoF plant, from the closed loop's eigenvalues) is drawn for the loop rate.
//
// Measure runs the Z-width bench (core::runZWidth) on the session's description, off the GUI
// thread through an AnalysisRunner, at the loop rate with the hand released, with a progress bar
// and Cancel; its boundaries become the "measured here" groups. It is enabled only while the
// simulated device is connected with force output off (the note beside it says why not).
//
// Threads: GUI thread only.

#include <QGroupBox>
#include <vector>

#include "hapticon/core/haptics/zwidth.hpp"
#include "hapticon/core/haptics/zwidth_boundary.hpp"
#include "hapticon/ui/haptics/zwidth_view_model.hpp"

class QComboBox;
class QLabel;
class QProgressBar;
class QPushButton;

namespace hapticon::ui {

class AnalysisRunner;
class EngineController;
class HapticsController;
class ZWidthPlot;

class ZWidthBox : public QGroupBox {
  Q_OBJECT

 public:
  ZWidthBox(EngineController& controller, HapticsController& haptics, QWidget* parent = nullptr);

  // Rebuilds the plot from the description, the scene and its limits.
  void refresh();

  ZWidthPlot* plot() const { return plot_; }
  QComboBox* groupSelector() const { return show_; }
  QLabel* limitLabel() const { return limit_; }
  // The rendering's velocity source the elements are checked for ("" when unknown).
  std::string source() const;

  // Starts a Measure run (what the button does): "" or why not.
  QString measure();
  QPushButton* measureButton() const { return measure_; }
  QPushButton* cancelButton() const { return cancel_; }
  QProgressBar* progressBar() const { return progress_; }
  QLabel* measureNote() const { return note_; }
  AnalysisRunner& runner() const { return *runner_; }
  // The bench's settings for Measure (sources, grid, wall test); the rate and the hand are set
  // from the connection at each run. Default: every source, 7 dampings, 7 bisection steps.
  void setMeasureSettings(const core::ZWidthSettings& s) { settings_ = s; }
  const core::ZWidthSettings& measureSettings() const { return settings_; }
  const core::ZWidthBoundary& measured() const { return measured_; }
  bool lastRunCancelled() const { return cancelled_; }

 private:
  struct Entry {
    QString label;
    ZWidthGroup group;
    bool measured_now = false;  // from a Measure run, else from the description
  };
  void rebuildGroups();
  void refreshMeasure();
  QString whyNotMeasure() const;
  void onFinished(bool cancelled);
  const core::ZWidthBoundary& boundaryOf(const Entry& e) const;

  EngineController& controller_;
  HapticsController& haptics_;
  core::ZWidthBoundary measured_;  // the last Measure run's boundaries (empty: none)
  std::vector<Entry> entries_;
  QComboBox* show_ = nullptr;
  QLabel* limit_ = nullptr;
  ZWidthPlot* plot_ = nullptr;
  QPushButton* measure_ = nullptr;
  QPushButton* cancel_ = nullptr;
  QProgressBar* progress_ = nullptr;
  QLabel* note_ = nullptr;
  AnalysisRunner* runner_ = nullptr;
  core::ZWidthSettings settings_;
  core::ZWidthResult last_;  // the last run's result (set by its commit)
  bool cancelled_ = false;
  double theory_rate_ = 0.0;  // the rate theory_ was computed for
  ZWidthPlotCurve theory_;
  bool loading_ = false;
};

}  // namespace hapticon::ui
