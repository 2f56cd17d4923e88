// SPDX-License-Identifier: MIT
#pragma once
// AccuracyPanel: the "Accuracy" tab. Settings of the encoder-accuracy Monte Carlo, Run / Cancel /
// progress, the platform's error maps in the three planes with a colour bar [mm] (figure 4), the
// error histograms per axis and of the norm (figure 5), and the paper's Table 1 beside ours.
// CSV (samples, maps) and PNG export. Runs the quick default analysis when first shown without a
// result (busy for --screenshot meanwhile). Logic lives in AccuracyViewModel;
// scaffolding in AnalysisPanelFrame.
//
// Threads: GUI thread only.

#include <QWidget>
#include <array>

#include "hapticon/ui/analysis/accuracy_view_model.hpp"

class QComboBox;
class QDoubleSpinBox;
class QLabel;
class QSpinBox;
class QTableWidget;

namespace hapticon::ui {

class AnalysisPanelFrame;
class AnalysisRunBar;
class DeviceSession;
class GridMapView;
class HistogramView;

class AccuracyPanel : public QWidget {
  Q_OBJECT

 public:
  static constexpr const char* kId = "accuracy";
  explicit AccuracyPanel(DeviceSession& session, QWidget* parent = nullptr);

  AccuracyViewModel& viewModel() { return vm_; }
  bool startRun();
  AnalysisRunBar* runBar() const;
  QTableWidget* table() const { return table_; }
  GridMapView* mapView(int k) const { return maps_[std::size_t(k)]; }
  HistogramView* histogramView() const { return histogram_; }
  QString exportPng(const QString& path);

 protected:
  void showEvent(QShowEvent* event) override;

 private:
  void buildSettings();
  void refresh();

  DeviceSession& session_;
  AccuracyViewModel vm_;
  AnalysisPanelFrame* frame_ = nullptr;
  QSpinBox* samples_ = nullptr;
  QSpinBox* seed_ = nullptr;
  QSpinBox* threads_ = nullptr;
  QDoubleSpinBox* cond_ = nullptr;
  QDoubleSpinBox* arcsec_ = nullptr;
  QComboBox* mode_ = nullptr;
  QLabel* summary_ = nullptr;
  std::array<GridMapView*, 3> maps_{};
  HistogramView* histogram_ = nullptr;
  HistogramView* orientation_ = nullptr;
  QTableWidget* table_ = nullptr;
  bool auto_started_ = false;
};

}  // namespace hapticon::ui
