// SPDX-License-Identifier: MIT
#pragma once
// ModelPanel: the "Model" tab. Shows the loaded device description, seven joint sliders (degrees,
// bounded by the joint limits, with spin boxes for typed entry), the handle pose read out live and
// the mechanism in two orthogonal views. Logic lives in ModelViewModel; this class only wires
// widgets to it.
//
// Threads: GUI thread only.

#include <QWidget>
#include <array>

#include "hapticon/ui/model/model_view_model.hpp"

class QDoubleSpinBox;
class QLabel;
class QSlider;

namespace hapticon::ui {

class DeviceSession;
class MechanismView;

class ModelPanel : public QWidget {
  Q_OBJECT

 public:
  // Panel id used by MainWindow::addPanel and --tab.
  static constexpr const char* kId = "model";

  explicit ModelPanel(DeviceSession& session, QWidget* parent = nullptr);

  const ModelViewModel& viewModel() const { return vm_; }
  // Sets joint i in 0..6 [deg] as if the operator moved its slider (value clamped to limits).
  void setJointDegrees(int i, double degrees);
  // All joints back to home.
  void home();

  QSlider* slider(int i) const { return sliders_[i]; }
  QDoubleSpinBox* spinBox(int i) const { return spins_[i]; }
  MechanismView* frontView() const { return front_; }
  MechanismView* sideView() const { return side_; }
  // The status line of the pose read-out ("reachable" or "configuration out of reach: ...").
  QString statusText() const;
  // The handle point read-out, e.g. "+0.000  +42.000  +248.218" [mm].
  QString handleText() const;

 signals:
  // Emitted whenever the joints or the device change.
  void poseChanged();

 private:
  QWidget* buildDeviceBox();
  QWidget* buildJointBox();
  QWidget* buildPoseBox();
  void onModelChanged();
  void refreshDevice();
  void refreshJointRanges();
  void refreshPose();
  void syncJointWidgets(int i);

  static constexpr int kSliderSteps = 10;  // slider ticks per degree

  DeviceSession& session_;
  ModelViewModel vm_;
  std::array<QSlider*, 7> sliders_{};
  std::array<QDoubleSpinBox*, 7> spins_{};
  std::array<QLabel*, 7> lower_labels_{};
  std::array<QLabel*, 7> upper_labels_{};
  QLabel* file_label_ = nullptr;
  QLabel* name_label_ = nullptr;
  QLabel* delta_label_ = nullptr;
  QLabel* mass_label_ = nullptr;
  QLabel* wrist_label_ = nullptr;
  QLabel* limits_label_ = nullptr;
  QLabel* encoder_label_ = nullptr;
  QLabel* motor_label_ = nullptr;
  std::array<std::array<QLabel*, 3>, 3> pose_values_{};  // rows: handle, platform, euler
  QLabel* gripper_value_ = nullptr;
  QLabel* cond_jd_value_ = nullptr;
  QLabel* cond_jx_value_ = nullptr;
  QLabel* status_label_ = nullptr;
  QString status_text_;
  MechanismView* front_ = nullptr;
  MechanismView* side_ = nullptr;
};

}  // namespace hapticon::ui
