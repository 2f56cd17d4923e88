// SPDX-License-Identifier: MIT
#pragma once
// ReplayControls: the Device panel's transport for a connected replay: play / pause, a seek
// slider in seconds of recording time, the speed (0.1 to 10×), loop, and where the replay is
// ("playing", "paused", "end of recording"). It acts on the controller's backend when that is a
// device::ReplayDevice, through the backend's atomic controls (never a lock on the real-time
// path); a seek restarts the estimators there. Hidden for other backends.
//
// Threads: GUI thread only (the backend's controls are atomics read by the engine's worker).

#include <QGroupBox>
#include <QString>

#include "hapticon/ui/session/engine_controller.hpp"

class QCheckBox;
class QDoubleSpinBox;
class QLabel;
class QPushButton;
class QSlider;
class QTimer;

namespace hapticon::device {
class ReplayDevice;
}

namespace hapticon::ui {

class ReplayControls : public QGroupBox {
  Q_OBJECT

 public:
  explicit ReplayControls(EngineController& controller, QWidget* parent = nullptr);

  // The connected replay, or nullptr.
  device::ReplayDevice* replay() const;
  // The buttons' actions (also for tests and scripts).
  void setPaused(bool paused);
  void seek(double t);  // [s] of recording time
  void setSpeed(double speed);
  void setLoop(bool on);
  // "playing", "paused", "end of recording" (empty when no replay is connected).
  QString stateText() const;
  // Re-reads the replay's position and state (a timer does it at 10 Hz while visible).
  void refresh();

 private:
  void engineChanged();

  EngineController& controller_;
  QPushButton* play_ = nullptr;
  QSlider* slider_ = nullptr;
  QLabel* position_ = nullptr;
  QDoubleSpinBox* speed_ = nullptr;
  QCheckBox* loop_ = nullptr;
  QLabel* state_ = nullptr;
  QTimer* timer_ = nullptr;
};

}  // namespace hapticon::ui
