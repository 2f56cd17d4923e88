// SPDX-License-Identifier: MIT
#include "hapticon/ui/tuning/tuning_self_tune_box.hpp"

#include <QCheckBox>
#include <QGridLayout>
#include <QLabel>
#include <QPushButton>
#include <string>
#include <utility>

#include "hapticon/ui/session/engine_controller.hpp"
#include "hapticon/ui/tuning/tuning_session.hpp"

namespace hapticon::ui {

TuningSelfTuneBox::TuningSelfTuneBox(TuningSession& session, std::function<int()> tuned_slot,
                                     QWidget* parent)
    : QGroupBox(QStringLiteral("Self-tuning"), parent),
      session_(session),
      tuned_slot_(std::move(tuned_slot)) {
  auto* grid = new QGridLayout(this);
  adapt_ = new QCheckBox(QStringLiteral("Self-tuning"));
  adapt_->setObjectName(QStringLiteral("tuningSelfTune"));
  adapt_->setToolTip(QStringLiteral(
      "The estimator's `adapt` parameter: on, it searches its adaptive noise intensities on "
      "every 2 s window of measurements and applies the result 1 s later; off, the values stay "
      "where they are (an undoable tuning change)"));
  release_all_ = new QPushButton(QStringLiteral("Release all"));
  release_all_->setObjectName(QStringLiteral("tuningReleaseAll"));
  release_all_->setToolTip(
      QStringLiteral("Give every pinned adaptive parameter of the tuned estimator back to the "
                     "self-tuning"));
  with_force_ = new QCheckBox(QStringLiteral("Adapt during force output"));
  with_force_->setObjectName(QStringLiteral("tuningAdaptWithForce"));
  with_force_->setToolTip(QStringLiteral(
      "The engine's setting for every estimator. Off (default): while force output is on, the "
      "self-tuning holds its values, since the control law's damping uses the estimates"));
  status_ = new QLabel;
  status_->setObjectName(QStringLiteral("tuningSelfTuneStatus"));
  status_->setWordWrap(true);
  grid->addWidget(adapt_, 0, 0);
  grid->addWidget(with_force_, 0, 1);
  grid->addWidget(release_all_, 0, 2, Qt::AlignRight);
  grid->addWidget(status_, 1, 0, 1, 3);
  grid->setColumnStretch(1, 1);

  connect(adapt_, &QCheckBox::toggled, this, [this](bool on) {
    if (updating_) return;
    const QString error = session_.setParameter(tuned_slot_(), "adapt", on ? 1.0 : 0.0);
    if (!error.isEmpty()) emit message(error, true);
    refresh();
  });
  connect(with_force_, &QCheckBox::toggled, this, [this](bool on) {
    if (updating_) return;
    const QString error = session_.setAdaptWithForce(on);
    if (!error.isEmpty()) emit message(error, true);
    refresh();
  });
  connect(release_all_, &QPushButton::clicked, this, [this] {
    const QString error = session_.releaseParameter(tuned_slot_(), std::string());
    if (!error.isEmpty()) emit message(error, true);
    refresh();
  });
  connect(&session_, &TuningSession::selfTuneUpdated, this, &TuningSelfTuneBox::refresh);
  connect(&session_, &TuningSession::slotsChanged, this, &TuningSelfTuneBox::refresh);
  connect(&session_, &TuningSession::valuesChanged, this, [this](int) { refresh(); });
  refresh();
}

void TuningSelfTuneBox::refresh() {
  updating_ = true;
  const int slot = tuned_slot_();
  const TuningSession::Slot* s = session_.slot(slot);
  const core::ParameterInfo* adapt = s != nullptr ? session_.info(slot, "adapt") : nullptr;
  const core::SelfTuneTelemetry& t = session_.primarySelfTune();
  adapt_->setEnabled(adapt != nullptr);
  adapt_->setChecked(adapt != nullptr && session_.value(slot, "adapt") != 0.0);
  bool any_pinned = false;
  if (s != nullptr) {
    for (const core::ParameterInfo& p : s->schema)
      any_pinned = any_pinned || (p.adaptive && session_.pinned(slot, p.key));
  }
  release_all_->setEnabled(any_pinned);
  with_force_->setEnabled(session_.connected());
  with_force_->setChecked(t.adapt_with_force);

  QString text;
  if (s == nullptr) {
    text = QStringLiteral("self-tuning: no estimator running");
  } else if (adapt == nullptr) {
    text = QStringLiteral("self-tuning: not available for %1 (fixed tuning)")
               .arg(QString::fromStdString(s->estimator));
  } else if (slot >= 0) {
    text = QStringLiteral("self-tuning: %1; the live values and counts are shown for the primary")
               .arg(session_.value(slot, "adapt") != 0.0 ? QStringLiteral("on")
                                                          : QStringLiteral("off"));
  } else if (!t.supported) {
    text = QStringLiteral("self-tuning: waiting for telemetry");
  } else {
    text = QStringLiteral("self-tuning: %1 tune%2")
               .arg(t.tunes)
               .arg(t.tunes == 1 ? QString() : QStringLiteral("s"));
    if (t.last_tune_t >= 0.0)
      text += QStringLiteral(", last at t = %1 s").arg(t.last_tune_t, 0, 'f', 1);
    if (t.late > 0) text += QStringLiteral(", %1 late").arg(t.late);
    if (t.skipped > 0) text += QStringLiteral(", %1 windows skipped").arg(t.skipped);
    if (!t.enabled) {
      text += QStringLiteral(", off (values frozen)");
    } else if (t.held) {
      text += QStringLiteral(", held (force output on)");
    } else {
      text += QStringLiteral(", adapting");
    }
  }
  status_->setText(text);
  const QString style = s != nullptr && adapt != nullptr && slot < 0 && t.held
                            ? QStringLiteral("color: #8a4b00;")
                            : QString();
  if (status_->styleSheet() != style) status_->setStyleSheet(style);
  updating_ = false;
}

QString TuningSelfTuneBox::statusText() const {
  return status_->text();
}

}  // namespace hapticon::ui
