// SPDX-License-Identifier: MIT
#pragma once
// WorkspacePanel: the "Workspace" tab. Settings of the workspace Monte Carlo, Run / Cancel /
// progress, the three 2D projections (x-y, y-z, z-x) coloured by the chosen quantity with the
// required workspace outlined and the coverage figure, and a 3D point cloud (Qt Data
// Visualization) only where OpenGL works (openGlAvailable()), coloured by the same quantity in
// eight classes with a legend; otherwise a notice (kNo3dNotice) stands in its place. CSV and PNG
// export (the PNG paints the 3D graph's own rendering over its slot). Scaffolding:
// AnalysisPanelFrame. When first shown without a result it
// runs the quick default analysis (and is marked busy for --screenshot meanwhile).
// Logic lives in WorkspaceViewModel.
//
// Threads: GUI thread only.

#include <QWidget>
#include <array>

#include "hapticon/ui/analysis/workspace_view_model.hpp"

class QComboBox;
class QDoubleSpinBox;
class QLabel;
class QSpinBox;
class QTimer;

namespace hapticon::ui {

class AnalysisPanelFrame;
class AnalysisRunBar;
class DeviceSession;
class Graph3dSlot;
class GridMapView;

class WorkspacePanel : public QWidget {
  Q_OBJECT

 public:
  static constexpr const char* kId = "workspace";
  explicit WorkspacePanel(DeviceSession& session, QWidget* parent = nullptr);

  WorkspaceViewModel& viewModel() { return vm_; }
  // Copies the settings widgets into the view model and starts a run. False while busy.
  bool startRun();
  AnalysisRunBar* runBar() const;
  GridMapView* projectionView(int i) const { return views_[std::size_t(i)]; }
  // The widget in the 3D slot: the Data Visualization container, or the notice label.
  QWidget* view3d() const { return view3d_; }
  bool has3d() const { return has3d_; }
  // Points in the 3D view's series (0 without the 3D view).
  int shown3dPoints() const;
  QLabel* coverageLabel() const { return coverage_; }
  // The views the PNG export grabs; the colour legend of the 3D classes (null without 3D).
  QWidget* viewsArea() const;
  QLabel* legend3d() const { return legend3d_; }
  QSpinBox* samplesBox() const { return samples_; }
  QComboBox* pointBox() const { return point_box_; }
  QComboBox* colourBox() const { return colour_box_; }
  // Grabs the views (projections and the 3D slot) to a PNG. Empty string or the error.
  QString exportPng(const QString& path);

 protected:
  void showEvent(QShowEvent* event) override;

 private:
  void buildSettings();
  void refreshViews();
  void refresh3d();
  void renderSnapshot();  // the 3D graph's picture for grabs (see Graph3dSlot)
  CloudPoint point() const;
  ColourQuantity quantity() const;

  DeviceSession& session_;
  WorkspaceViewModel vm_;
  AnalysisPanelFrame* frame_ = nullptr;
  QSpinBox* samples_ = nullptr;
  QSpinBox* seed_ = nullptr;
  QSpinBox* threads_ = nullptr;
  QDoubleSpinBox* cond_ = nullptr;
  QDoubleSpinBox* voxel_ = nullptr;
  QComboBox* point_box_ = nullptr;
  QComboBox* colour_box_ = nullptr;
  QLabel* summary_ = nullptr;
  QLabel* coverage_ = nullptr;
  std::array<GridMapView*, 3> views_{};
  QWidget* view3d_ = nullptr;
  QLabel* legend3d_ = nullptr;  // colour classes of the 3D cloud (with the 3D view only)
  Graph3dSlot* slot3d_ = nullptr;
  QTimer* snapshot_timer_ = nullptr;
  bool has3d_ = false;
  bool auto_started_ = false;
  bool stale_ = false;
  QObject* graph_ = nullptr;  // the Q3DScatter when has3d_ (owned by its window container)
};

}  // namespace hapticon::ui
