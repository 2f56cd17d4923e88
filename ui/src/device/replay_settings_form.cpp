// SPDX-License-Identifier: MIT
#include "hapticon/ui/device/replay_settings_form.hpp"

#include <QCheckBox>
#include <QDoubleSpinBox>
#include <QFileDialog>
#include <QFileInfo>
#include <QFormLayout>
#include <QHBoxLayout>
#include <QLineEdit>
#include <QPushButton>
#include <map>
#include <string>

#include "hapticon/device/replay/replay_device.hpp"

namespace hapticon::ui {

ReplaySettingsForm::ReplaySettingsForm(QWidget* parent) : BackendSettingsForm(parent) {
  auto* form = new QFormLayout(this);
  form->setContentsMargins(0, 0, 0, 0);
  input_ = new QLineEdit;
  input_->setObjectName(QStringLiteral("replayInput"));
  input_->setPlaceholderText(QStringLiteral("recording.csv"));
  input_->setClearButtonEnabled(true);
  input_->setToolTip(QStringLiteral(
      "A recording: hapticon-cli simulate's CSV or a file recorded here or with run --record "
      "(t, qm1..qm7, tau1..tau7; the truth columns are shown when present). It plays at its own "
      "rate."));
  auto* browse = new QPushButton(QStringLiteral("…"));
  browse->setObjectName(QStringLiteral("replayBrowse"));
  browse->setToolTip(QStringLiteral("Choose the recording"));
  connect(browse, &QPushButton::clicked, this, &ReplaySettingsForm::chooseInput);
  auto* row = new QHBoxLayout;
  row->addWidget(input_, 1);
  row->addWidget(browse);
  speed_ = new QDoubleSpinBox;
  speed_->setObjectName(QStringLiteral("replaySpeed"));
  speed_->setRange(device::kReplayMinSpeed, device::kReplayMaxSpeed);
  speed_->setDecimals(1);
  speed_->setSingleStep(0.5);
  speed_->setValue(1.0);
  speed_->setSuffix(QStringLiteral(" \u00d7"));
  loop_ = new QCheckBox(QStringLiteral("Loop (start over at the end)"));
  loop_->setObjectName(QStringLiteral("replayLoop"));
  form->addRow(QStringLiteral("Recording:"), row);
  form->addRow(QStringLiteral("Speed:"), speed_);
  form->addRow(QString(), loop_);
}

void ReplaySettingsForm::chooseInput() {
  const QString path = QFileDialog::getOpenFileName(
      this, QStringLiteral("Replay: recording"), QFileInfo(input()).absolutePath(),
      QStringLiteral("Recordings (*.csv);;All files (*)"));
  if (!path.isEmpty()) input_->setText(path);
}

void ReplaySettingsForm::setInput(const QString& path) {
  input_->setText(path);
}

QString ReplaySettingsForm::input() const {
  return input_->text().trimmed();
}

void ReplaySettingsForm::setSpeed(double speed) {
  speed_->setValue(speed);
}

void ReplaySettingsForm::setLoop(bool on) {
  loop_->setChecked(on);
}

QString ReplaySettingsForm::fill(ConnectionSettings& out) const {
  if (input().isEmpty()) return QStringLiteral("replay: choose a recording first");
  std::map<std::string, std::string> options{
      {"input", input().toStdString()},
      {"speed", QString::number(speed_->value(), 'g', 6).toStdString()},
      {"loop", std::string(1, loop_->isChecked() ? '1' : '0')}};
  out.backend = backendName().toStdString();
  out.config.options = std::move(options);
  return {};
}

}  // namespace hapticon::ui
