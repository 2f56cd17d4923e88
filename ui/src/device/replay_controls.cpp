// SPDX-License-Identifier: MIT
#include "hapticon/ui/device/replay_controls.hpp"

#include <QCheckBox>
#include <QDoubleSpinBox>
#include <QGridLayout>
#include <QHBoxLayout>
#include <QLabel>
#include <QPushButton>
#include <QSignalBlocker>
#include <QSlider>
#include <QTimer>
#include <cmath>

#include "hapticon/device/replay/replay_device.hpp"

namespace hapticon::ui {

ReplayControls::ReplayControls(EngineController& controller, QWidget* parent)
    : QGroupBox(QStringLiteral("Replay"), parent), controller_(controller) {
  setObjectName(QStringLiteral("replayControls"));
  auto* grid = new QGridLayout(this);
  play_ = new QPushButton(QStringLiteral("Pause"));
  play_->setObjectName(QStringLiteral("replayPlay"));
  play_->setToolTip(
      QStringLiteral("Pause or play the recording (paused: the engine waits, no "
                     "fault)"));
  slider_ = new QSlider(Qt::Horizontal);
  slider_->setObjectName(QStringLiteral("replaySeek"));
  slider_->setToolTip(QStringLiteral("Seek in the recording [s]; the estimators restart there"));
  position_ = new QLabel;
  position_->setObjectName(QStringLiteral("replayPosition"));
  position_->setWordWrap(true);
  speed_ = new QDoubleSpinBox;
  speed_->setObjectName(QStringLiteral("replayControlSpeed"));
  speed_->setRange(device::kReplayMinSpeed, device::kReplayMaxSpeed);
  speed_->setDecimals(1);
  speed_->setSingleStep(0.5);
  speed_->setSuffix(QStringLiteral(" \u00d7"));
  speed_->setToolTip(QStringLiteral("Wall-clock pace: 0.1 to 10 times the recording's timing"));
  loop_ = new QCheckBox(QStringLiteral("Loop"));
  loop_->setObjectName(QStringLiteral("replayControlLoop"));
  state_ = new QLabel;
  state_->setObjectName(QStringLiteral("replayState"));
  QFont bold = state_->font();
  bold.setBold(true);
  state_->setFont(bold);
  grid->addWidget(play_, 0, 0);
  grid->addWidget(slider_, 0, 1, 1, 3);
  grid->addWidget(position_, 1, 1, 1, 3);
  grid->addWidget(new QLabel(QStringLiteral("Speed:")), 2, 0);
  grid->addWidget(speed_, 2, 1);
  grid->addWidget(loop_, 2, 2);
  grid->addWidget(state_, 1, 0);
  grid->setColumnStretch(3, 1);

  connect(play_, &QPushButton::clicked, this, [this] {
    if (device::ReplayDevice* r = replay()) setPaused(!r->paused());
  });
  // Seek when the handle is let go (or on a click / key step), not on every pixel of a drag.
  connect(slider_, &QSlider::sliderReleased, this, [this] {
    if (device::ReplayDevice* r = replay()) seek(r->startTime() + 1e-3 * slider_->value());
  });
  connect(slider_, &QSlider::actionTriggered, this, [this](int action) {
    if (action == QAbstractSlider::SliderMove) return;  // a drag: seek on release
    QTimer::singleShot(0, this, [this] {
      if (device::ReplayDevice* r = replay()) seek(r->startTime() + 1e-3 * slider_->value());
    });
  });
  connect(speed_, &QDoubleSpinBox::valueChanged, this, [this](double v) { setSpeed(v); });
  connect(loop_, &QCheckBox::toggled, this, [this](bool on) { setLoop(on); });

  timer_ = new QTimer(this);
  timer_->setInterval(100);
  connect(timer_, &QTimer::timeout, this, [this] {
    if (isVisible()) refresh();  // only while the Device tab shows it
  });
  connect(&controller_, &EngineController::engineChanged, this, &ReplayControls::engineChanged);
  engineChanged();
}

device::ReplayDevice* ReplayControls::replay() const {
  return dynamic_cast<device::ReplayDevice*>(controller_.backend());
}

void ReplayControls::engineChanged() {
  device::ReplayDevice* r = replay();
  setVisible(r != nullptr);
  if (r == nullptr) {
    timer_->stop();
    return;
  }
  {
    const QSignalBlocker b1(slider_), b2(speed_), b3(loop_);
    slider_->setRange(0, int(std::lround(1e3 * (r->endTime() - r->startTime()))));
    slider_->setSingleStep(100);
    slider_->setPageStep(1000);
    speed_->setValue(r->speed());
    loop_->setChecked(r->loop());
  }
  timer_->start();
  refresh();
}

void ReplayControls::setPaused(bool paused) {
  if (device::ReplayDevice* r = replay()) r->setPaused(paused);
  refresh();
}

void ReplayControls::seek(double t) {
  if (device::ReplayDevice* r = replay()) r->seek(t);
  refresh();
}

void ReplayControls::setSpeed(double speed) {
  if (device::ReplayDevice* r = replay()) r->setSpeed(speed);
  const QSignalBlocker b(speed_);
  if (device::ReplayDevice* r = replay()) speed_->setValue(r->speed());
}

void ReplayControls::setLoop(bool on) {
  if (device::ReplayDevice* r = replay()) r->setLoop(on);
  const QSignalBlocker b(loop_);
  loop_->setChecked(on);
  refresh();
}

QString ReplayControls::stateText() const {
  const device::ReplayDevice* r = replay();
  if (r == nullptr) return {};
  if (r->paused()) return QStringLiteral("paused");
  if (r->finished()) return QStringLiteral("end of recording");
  return QStringLiteral("playing");
}

void ReplayControls::refresh() {
  const device::ReplayDevice* r = replay();
  if (r == nullptr) return;
  const QString s = stateText();
  state_->setText(s);
  state_->setStyleSheet(s == QStringLiteral("playing") ? QStringLiteral("color: #1b7a2e;")
                                                       : QStringLiteral("color: #b35900;"));
  play_->setText(r->paused() ? QStringLiteral("Play") : QStringLiteral("Pause"));
  if (!slider_->isSliderDown()) {
    const QSignalBlocker b(slider_);
    slider_->setValue(int(std::lround(1e3 * (r->position() - r->startTime()))));
  }
  position_->setText(
      QStringLiteral("t = %1 s of %2 – %3 s (%4 rows at %5 Hz%6%7)")
          .arg(r->position(), 0, 'f', 3)
          .arg(r->startTime(), 0, 'f', 3)
          .arg(r->endTime(), 0, 'f', 3)
          .arg(r->rows())
          .arg(r->rateHz(), 0, 'f', 0)
          .arg(r->hasTruth() ? QStringLiteral(", with truth") : QString())
          .arg(r->loops() > 0 ? QStringLiteral(", looped %1×").arg(r->loops()) : QString()));
}

}  // namespace hapticon::ui
