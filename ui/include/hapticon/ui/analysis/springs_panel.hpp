// SPDX-License-Identifier: MIT
#pragma once
// SpringsPanel: the "Springs" tab. Set position q1..q3 [deg] and the fit's settings, Run / Cancel
// / progress, the gravity torque the motors carry over the workspace with and without the fitted
// springs (per-joint histograms), the fitted stiffness, rest angle and preload with max / RMS and
// the torque saved, and "Write springs into device description…", which writes a copy of the
// loaded description with the fitted springs enabled and loads it into the DeviceSession.
// Runs the quick default fit when first shown without a result (busy for --screenshot).
// Logic lives in SpringsViewModel.
//
// Threads: GUI thread only.

#include <QWidget>
#include <array>

#include "hapticon/ui/analysis/springs_view_model.hpp"

class QDoubleSpinBox;
class QLabel;
class QPushButton;
class QSpinBox;
class QTableWidget;

namespace hapticon::ui {

class AnalysisPanelFrame;
class AnalysisRunBar;
class DeviceSession;
class HistogramView;

class SpringsPanel : public QWidget {
  Q_OBJECT

 public:
  static constexpr const char* kId = "springs";
  explicit SpringsPanel(DeviceSession& session, QWidget* parent = nullptr);

  SpringsViewModel& viewModel() { return vm_; }
  bool startRun();
  AnalysisRunBar* runBar() const;
  QTableWidget* table() const { return table_; }
  QPushButton* writeButton() const { return write_; }
  HistogramView* histogramView(int joint) const { return hists_[std::size_t(joint)]; }
  QDoubleSpinBox* setPositionBox(int joint) const { return set_[std::size_t(joint)]; }
  // Writes the fitted springs into `path` and loads it into the session (what the button does
  // after its file dialog). Returns an empty string or the error.
  QString writeAndReload(const QString& path);
  QString exportPng(const QString& path);

 protected:
  void showEvent(QShowEvent* event) override;

 private:
  void buildSettings();
  void refresh();
  void chooseAndWrite();

  DeviceSession& session_;
  SpringsViewModel vm_;
  AnalysisPanelFrame* frame_ = nullptr;
  std::array<QDoubleSpinBox*, 3> set_{};
  QSpinBox* samples_ = nullptr;
  QSpinBox* seed_ = nullptr;
  QSpinBox* threads_ = nullptr;
  QPushButton* write_ = nullptr;
  QLabel* summary_ = nullptr;
  QLabel* written_ = nullptr;
  QTableWidget* table_ = nullptr;
  std::array<HistogramView*, 3> hists_{};
  bool auto_started_ = false;
};

}  // namespace hapticon::ui
