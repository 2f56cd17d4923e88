// SPDX-License-Identifier: MIT
#pragma once
// TuningPresetBox: the Tuning tab's "Presets" group (docs/console.md, "Tuning"): the built-in
// presets ("device-default", "paper", for the connected device and rate) and the JSON files
// loaded (load / save; the default folder is QStandardPaths::AppDataLocation/presets). Applying
// one sets its values on every running estimator it names, as one undo step of the session.
//
// Threads: GUI thread only.

#include <QGroupBox>
#include <vector>

#include "hapticon/core/estimation/estimator_presets.hpp"

class QComboBox;

namespace hapticon::ui {

class EngineController;
class TuningSession;

class TuningPresetBox : public QGroupBox {
  Q_OBJECT

 public:
  TuningPresetBox(EngineController& controller, TuningSession& session, QWidget* parent = nullptr);

  // Applies a preset (built-in or loaded) to every running estimator it names, as one undo
  // step. Returns an empty string or the error (also sent as a message).
  QString applyPreset(const core::EstimatorPreset& preset);
  QString loadPresetFile(const QString& path);
  QString savePresetFile(const QString& path, const QString& name);
  static QString defaultPresetDirectory();

  // The built-ins again for the current device and rate, the loaded files kept.
  void refreshList();
  // Enables the preset chooser (its buttons stay as they are).
  void setChoiceEnabled(bool on);

 signals:
  // A message for the tab's status line.
  void message(const QString& text, bool error);

 private:
  // Sends `error` as an error message and returns it.
  QString fail(const QString& error);

  EngineController& controller_;
  TuningSession& session_;
  QComboBox* preset_box_ = nullptr;
  std::vector<core::EstimatorPreset> presets_;
};

}  // namespace hapticon::ui
