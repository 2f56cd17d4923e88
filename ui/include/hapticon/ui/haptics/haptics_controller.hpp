// SPDX-License-Identifier: MIT
#pragma once
// HapticsController: the console's haptic test scene (docs/haptics.md). It keeps the scene the
// operator set (core::HapticScene; positions relative to the handle's position when the scene
// is switched on, or when "Place at handle" is pressed) and, while a device is connected and any
// element is on, a stream::SceneRunner on its own telemetry subscription posting through the
// console's CommandArbiter (EngineController::commands(), source "scene"). Switching every element
// off stops the runner (a zero command, then the slot is released); a new connection starts a
// new one. Status is refreshed at 10 Hz (changed()).
//
// Threads: GUI thread only. The runner computes and posts on its own thread.

#include <QObject>
#include <QString>
#include <QTimer>
#include <memory>
#include <vector>

#include "hapticon/core/haptics/haptic_scene.hpp"
#include "hapticon/stream/command_arbiter.hpp"
#include "hapticon/stream/scene_runner.hpp"

namespace hapticon::ui {

class EngineController;

class HapticsController : public QObject {
  Q_OBJECT

 public:
  explicit HapticsController(EngineController& controller, QObject* parent = nullptr);
  ~HapticsController() override;

  // Validates against limits() and applies the scene (starting or stopping the runner). Returns
  // "" or why it was refused (the previous scene stays in force).
  QString setScene(const core::HapticScene& scene);
  const core::HapticScene& scene() const { return scene_; }
  // At the connected engine's rate (1 kHz while none is connected).
  const core::SceneLimits& limits() const { return limits_; }
  // A relative scene is placed again at the next sample's handle position.
  void placeAtHandle();

  bool running() const { return runner_ != nullptr; }
  // The runner's last status (counters of the last run are kept after it stops).
  const stream::SceneRunnerStatus& status() const { return status_; }
  // Who holds the command slot now, from the arbiter ("" when nobody).
  QString ownerName() const;
  bool sceneOwnsSlot() const;
  int source() const { return source_; }
  // Why the scene is not running although it is on ("" when none).
  QString problem() const { return problem_; }

  void refresh();  // reads the runner's status now (the timer does it at 10 Hz)

 signals:
  void changed();

 private:
  void onEngineChanged();
  void startRunner();
  void stopRunner();

  EngineController& controller_;
  core::HapticScene scene_;
  core::SceneLimits limits_;
  int source_ = 0;
  std::unique_ptr<stream::SceneRunner> runner_;
  stream::SceneRunnerStatus status_;
  QString problem_;
  QTimer timer_;
};

// The controller's HapticsController (made on first use, a child of the controller).
HapticsController& hapticsController(EngineController& controller);

}  // namespace hapticon::ui
