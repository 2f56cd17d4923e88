// SPDX-License-Identifier: MIT
#pragma once
// ReplaySettingsForm: the Device panel's form for the "replay" backend: the recording to play (a
// path field and a file dialog; the `simulate` CSV format or a recorder file), its starting
// speed (0.1 to 10×) and whether it loops. The rate is the recording's own. While connected, the
// panel's ReplayControls play, pause, seek and change the speed and the loop.
//
// Threads: GUI thread only.

#include <QString>

#include "hapticon/ui/device/device_panel.hpp"

class QCheckBox;
class QDoubleSpinBox;
class QLineEdit;

namespace hapticon::ui {

class ReplaySettingsForm : public BackendSettingsForm {
  Q_OBJECT

 public:
  explicit ReplaySettingsForm(QWidget* parent = nullptr);
  QString backendName() const override { return QStringLiteral("replay"); }
  QString title() const override { return QStringLiteral("Replay (recording)"); }
  QString fill(ConnectionSettings& out) const override;

  void setInput(const QString& path);
  QString input() const;
  void setSpeed(double speed);
  void setLoop(bool on);

 private:
  void chooseInput();
  QLineEdit* input_ = nullptr;
  QDoubleSpinBox* speed_ = nullptr;
  QCheckBox* loop_ = nullptr;
};

}  // namespace hapticon::ui
