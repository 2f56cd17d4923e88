#pragma once
// WorkspacePanel: the "Workspace" tab. Settings of the workspace Monte Carlo, Run / Cancel /
// progress, the three 2D projections (x-y, y-z, z-x) coloured by the chosen quantity with the
// required workspace outlined and the coverage figure, and a 3D point cloud (Qt Data
// Visualization) only where OpenGL works (openGlAvailable()); otherwise a notice
// (kNo3dNotice) stands in its place. CSV and PNG export. When first shown without a result it
// runs the quick default analysis (and is marked busy for --screenshot meanwhile).
// Logic lives in WorkspaceViewModel.
//
// Threads: GUI thread only.

#include <QWidget>
#include <array>

#include "hapticon/ui/workspace_view_model.hpp"

class QComboBox;
class QDoubleSpinBox;
class QLabel;
class QSpinBox;

namespace hapticon::ui {

class AnalysisRunBar;
class DeviceSession;
class GridMapView;

class WorkspacePanel : public QWidget {
  Q_OBJECT

 public:
  static constexpr const char* kId = "workspace";
  explicit WorkspacePanel(DeviceSession& session, QWidget* parent = nullptr);

  WorkspaceViewModel& viewModel() { return vm_; }
  // Copies the settings widgets into the view model and starts a run. False while busy.
  bool startRun();
  AnalysisRunBar* runBar() const { return run_bar_; }
  GridMapView* projectionView(int i) const { return views_[std::size_t(i)]; }
  // The widget in the 3D slot: the Data Visualization container, or the notice label.
  QWidget* view3d() const { return view3d_; }
  bool has3d() const { return has3d_; }
  // Points in the 3D view's series (0 without the 3D view).
  int shown3dPoints() const;
  QLabel* coverageLabel() const { return coverage_; }
  QSpinBox* samplesBox() const { return samples_; }
  QComboBox* pointBox() const { return point_box_; }
  QComboBox* colourBox() const { return colour_box_; }
  // Grabs the views (projections and the 3D slot) to a PNG. Empty string or the error.
  QString exportPng(const QString& path);

 protected:
  void showEvent(QShowEvent* event) override;

 private:
  QWidget* buildSettings();
  void refreshViews();
  void refresh3d();
  CloudPoint point() const;
  ColourQuantity quantity() const;

  DeviceSession& session_;
  WorkspaceViewModel vm_;
  AnalysisRunBar* run_bar_ = nullptr;
  QSpinBox* samples_ = nullptr;
  QSpinBox* seed_ = nullptr;
  QSpinBox* threads_ = nullptr;
  QDoubleSpinBox* cond_ = nullptr;
  QDoubleSpinBox* voxel_ = nullptr;
  QComboBox* point_box_ = nullptr;
  QComboBox* colour_box_ = nullptr;
  QLabel* summary_ = nullptr;
  QLabel* coverage_ = nullptr;
  QWidget* views_area_ = nullptr;
  std::array<GridMapView*, 3> views_{};
  QWidget* view3d_ = nullptr;
  bool has3d_ = false;
  bool auto_started_ = false;
  bool stale_ = false;
  QObject* graph_ = nullptr;  // the Q3DScatter when has3d_ (owned by its window container)
};

}  // namespace hapticon::ui
