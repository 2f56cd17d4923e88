// SPDX-License-Identifier: MIT
#pragma once
// HapticsPanel ("Haptics" tab, id "haptics"): the haptic test scene (docs/haptics.md). A wall, a
// solid sphere and a spring, each with an on/off check box and its parameters (positions in mm
// from the handle's position when the scene was switched on; stiffness in N/m, damping in
// N·s/m), the force clamp, and "Place at handle". A live read-out shows the scene's force, the
// penetrations, who holds the command slot, the commands' latency and the passivity budget in
// use; a note says when force output is off (nothing is felt until "Enable force"). Under the
// form, the energy strip (EnergyStrip: the passivity observer's energy and the controller's
// dissipated power); on the right under the read-out, the Z-width view (ZWidthBox).
//
// Threads: GUI thread only; the HapticsController does the work.

#include <QWidget>

#include "hapticon/core/haptics/haptic_scene.hpp"

class QCheckBox;
class QComboBox;
class QDoubleSpinBox;
class QLabel;
class QPushButton;

namespace hapticon::ui {

class EnergyStrip;
class EngineController;
class HapticsController;
class MainWindow;
class ZWidthBox;

class HapticsPanel : public QWidget {
  Q_OBJECT

 public:
  static constexpr const char* kId = "haptics";

  HapticsPanel(EngineController& controller, HapticsController& haptics, QWidget* parent = nullptr);

  // The scene the form shows (positions relative, SI).
  core::HapticScene formScene() const;
  // Applies the form to the controller: "" or the refusal shown (the form then shows the scene
  // in force again).
  QString apply();

  QCheckBox* wallEnabled() const { return wall_on_; }
  QDoubleSpinBox* wallOffset() const { return wall_offset_; }
  QDoubleSpinBox* wallStiffness() const { return wall_k_; }
  QDoubleSpinBox* wallDamping() const { return wall_b_; }
  QCheckBox* sphereEnabled() const { return sphere_on_; }
  QCheckBox* springEnabled() const { return spring_on_; }
  QLabel* forceNote() const { return note_; }
  QLabel* ownerLabel() const { return owner_; }
  QLabel* forceLabel() const { return force_; }
  QLabel* message() const { return message_; }
  ZWidthBox* zwidth() const { return zwidth_; }
  EnergyStrip* energyStrip() const { return energy_; }

 private:
  void loadForm(const core::HapticScene& s);
  void refreshRanges();
  void refreshReadout();
  void refreshEnergy();

  EngineController& controller_;
  HapticsController& haptics_;
  bool loading_ = false;
  QCheckBox* wall_on_ = nullptr;
  QComboBox* wall_normal_ = nullptr;
  QDoubleSpinBox* wall_offset_ = nullptr;
  QDoubleSpinBox* wall_k_ = nullptr;
  QDoubleSpinBox* wall_b_ = nullptr;
  QCheckBox* sphere_on_ = nullptr;
  QDoubleSpinBox* sphere_c_[3] = {};
  QDoubleSpinBox* sphere_r_ = nullptr;
  QDoubleSpinBox* sphere_k_ = nullptr;
  QDoubleSpinBox* sphere_b_ = nullptr;
  QCheckBox* spring_on_ = nullptr;
  QDoubleSpinBox* spring_a_[3] = {};
  QDoubleSpinBox* spring_k_ = nullptr;
  QDoubleSpinBox* spring_b_ = nullptr;
  QDoubleSpinBox* max_force_ = nullptr;
  QPushButton* place_ = nullptr;
  QLabel* message_ = nullptr;
  QLabel* note_ = nullptr;
  QLabel* owner_ = nullptr;
  QLabel* force_ = nullptr;
  QLabel* wall_pen_ = nullptr;
  QLabel* sphere_pen_ = nullptr;
  QLabel* spring_len_ = nullptr;
  QLabel* handle_ = nullptr;
  QLabel* posted_ = nullptr;
  QLabel* latency_ = nullptr;
  QLabel* budget_ = nullptr;
  ZWidthBox* zwidth_ = nullptr;
  EnergyStrip* energy_ = nullptr;
};

// Registers the Haptics tab on `window` for `controller`.
void addHapticsPanel(MainWindow& window, EngineController& controller);

}  // namespace hapticon::ui
