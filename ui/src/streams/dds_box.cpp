// SPDX-License-Identifier: MIT
#include "hapticon/ui/streams/dds_box.hpp"

#include <QCheckBox>
#include <QDoubleSpinBox>
#include <QGridLayout>
#include <QHBoxLayout>
#include <QLabel>
#include <QSignalBlocker>
#include <QSpinBox>
#include <QStringList>
#include <QVBoxLayout>

#include "hapticon/ui/shell/style.hpp"
#include "hapticon/ui/streams/dds_controller.hpp"
#include "streams/streams_detail.hpp"

namespace hapticon::ui {

namespace {

using status_html::bold;
using status_html::count;
using status_html::row;
using status_html::table;

QString ageText(double seconds) {
  if (seconds < 10.0) return QStringLiteral("%1 ms ago").arg(seconds * 1e3, 0, 'f', 0);
  return QStringLiteral("%1 s ago").arg(seconds, 0, 'f', 0);
}

QString rateText(double hz) {
  return hz > 0.0 ? QStringLiteral("%1 Hz").arg(hz, 0, 'f', 0) : QStringLiteral("every cycle");
}

}  // namespace

DdsBox::DdsBox(DdsController& dds, QWidget* parent)
    : QGroupBox(QStringLiteral("DDS (ROS 2)"), parent), dds_(dds) {
  auto* layout = new QVBoxLayout(this);
  note_ = new QLabel(this);
  note_->setWordWrap(true);
  if (!DdsController::built()) {
    note_->setText(QString::fromLatin1(DdsController::kNotBuilt));
    note_->setEnabled(false);
    layout->addWidget(note_);
    return;
  }

  auto* form = new QHBoxLayout;
  publish_ = new QCheckBox(QStringLiteral("Publish state"), this);
  publish_->setToolTip(
      QStringLiteral("The device's state on five ROS 2 topics while a device "
                     "is connected, from a thread of its own"));
  form->addWidget(publish_);
  rate_ = new QDoubleSpinBox(this);
  rate_->setRange(0.0, 4000.0);
  rate_->setDecimals(0);
  rate_->setSuffix(QStringLiteral(" Hz"));
  rate_->setSpecialValueText(QStringLiteral("every cycle"));
  rate_->setValue(DdsController::kDefaultRateHz);
  rate_->setMinimumWidth(120);
  rate_->setToolTip(
      QStringLiteral("At most this rate (0: every cycle). At 4 kHz the DDS "
                     "publisher costs far more than a UDP stream "
                     "(docs/dds.md, \"Figures\")"));
  form->addWidget(new QLabel(QStringLiteral("at"), this));
  form->addWidget(rate_);
  form->addSpacing(16);
  commands_ = new QCheckBox(QStringLiteral("Take wrench commands"), this);
  commands_->setToolTip(
      QStringLiteral("rt/hapticon/wrench_command (WrenchStamped) through the "
                     "console's arbiter into the engine"));
  form->addWidget(commands_);
  form->addSpacing(16);
  domain_ = new QSpinBox(this);
  domain_->setRange(0, 232);
  domain_->setValue(dds.domain());
  domain_->setToolTip(QStringLiteral("The DDS domain (ROS_DOMAIN_ID); changes while both are off"));
  form->addWidget(new QLabel(QStringLiteral("Domain"), this));
  form->addWidget(domain_);
  form->addStretch(1);
  layout->addLayout(form);

  note_->setText(
      QStringLiteral("Loopback only (127.0.0.1, multicast off): nothing leaves this machine. "
                     "Publishes %1; reads rt/hapticon/wrench_command. A ROS 2 node needs the "
                     "same configuration and domain (docs/dds.md).")
          .arg(DdsController::topicsText()));
  layout->addWidget(note_);

  message_ = new QLabel(this);
  message_->setWordWrap(true);
  message_->setStyleSheet(QStringLiteral("color: %1;").arg(palette::kError.name()));
  message_->hide();
  layout->addWidget(message_);

  auto* grid = new QGridLayout;
  publisher_ = new QLabel(this);
  receiver_ = new QLabel(this);
  drops_ = new QLabel(this);
  for (QLabel* l : {publisher_, receiver_, drops_}) {
    l->setTextFormat(Qt::RichText);
    l->setAlignment(Qt::AlignLeft | Qt::AlignTop);
    l->setTextInteractionFlags(Qt::TextSelectableByMouse);
  }
  grid->addWidget(publisher_, 0, 0);
  grid->addWidget(receiver_, 0, 1);
  grid->addWidget(drops_, 0, 2);
  for (int c = 0; c < 3; ++c)
    grid->setColumnStretch(c, 1);
  grid->setHorizontalSpacing(18);
  layout->addLayout(grid);

  connect(publish_, &QCheckBox::toggled, this, [this](bool on) { setPublishing(on); });
  connect(commands_, &QCheckBox::toggled, this, [this](bool on) { setCommands(on); });
  // A new rate while publishing restarts the publisher (its counters from 0): on the arrows, or
  // once a typed value is committed (no restart per keystroke).
  rate_->setKeyboardTracking(false);
  connect(rate_, &QDoubleSpinBox::valueChanged, this, [this](double hz) {
    if (dds_.publishing() && hz != dds_.rateHz()) setPublishing(true);
  });
  connect(domain_, &QSpinBox::valueChanged, this, [this](int d) {
    showError(dds_.setDomain(d));
    if (dds_.domain() != d) {
      const QSignalBlocker block(domain_);
      domain_->setValue(dds_.domain());
    }
  });
  connect(&dds_, &DdsController::ddsChanged, this, &DdsBox::refresh);
  refresh();
}

void DdsBox::showError(const QString& error) {
  if (message_ == nullptr) return;
  message_->setText(error);
  message_->setVisible(!error.isEmpty());
}

QString DdsBox::setPublishing(bool on) {
  const QString error =
      dds_.setPublishing(on, rate_ != nullptr ? rate_->value() : DdsController::kDefaultRateHz);
  showError(error);
  refresh();
  return error;
}

QString DdsBox::setCommands(bool on) {
  const QString error = dds_.setCommands(on);
  showError(error);
  refresh();
  return error;
}

void DdsBox::refresh() {
  if (publish_ == nullptr) return;  // not built
  {
    const QSignalBlocker b1(publish_);
    const QSignalBlocker b2(commands_);
    publish_->setChecked(dds_.publishing());
    commands_->setChecked(dds_.takingCommands());
  }
  domain_->setEnabled(!dds_.publishing() && !dds_.takingCommands());

  // The publisher.
  const DdsPublishView& p = dds_.publisher();
  QString rows;
  QString state;
  if (!dds_.problem().isEmpty()) {
    state = QStringLiteral("not publishing: ") + dds_.problem().toHtmlEscaped();
  } else if (dds_.publisherActive()) {
    state = bold(QStringLiteral("publishing at ") + rateText(p.rate_hz));
  } else if (dds_.publishing()) {
    state = QStringLiteral("starts when a device connects");
  } else {
    state = QStringLiteral("off");
  }
  rows += row(QStringLiteral("State"), state);
  rows += row(QStringLiteral("Published"),
              bold(count(p.published)) + QStringLiteral(" samples (5 topics each)"));
  rows += row(QStringLiteral("Readers"),
              dds_.publisherActive() ? bold(QString::number(p.readers)) + QStringLiteral(" matched")
                                     : QStringLiteral("—"));
  rows += row(QStringLiteral("Skipped, dropped"),
              QStringLiteral("%1 by the rate, %2 superseded by newer ones, %3 stale, %4 lagging")
                  .arg(p.skipped)
                  .arg(p.superseded)
                  .arg(p.stale)
                  .arg(p.dropped));
  rows += row(QStringLiteral("Failed"), count(p.failed));
  if (!p.last_error.empty())
    rows += row(QStringLiteral("Last error"), QString::fromStdString(p.last_error).toHtmlEscaped());
  publisher_->setText(table(rows));

  // The command receiver.
  const stream::CommandReceiverStatus& r = dds_.receiver();
  const stream::CommandCounts& c = r.counts;
  const stream::CommandClient& k = r.client;
  rows = row(QStringLiteral("Commands"),
             dds_.takingCommands()
                 ? bold(QStringLiteral("taken (%1 writer%2 matched)")
                            .arg(dds_.writers())
                            .arg(dds_.writers() == 1 ? QString() : QStringLiteral("s")))
                 : QStringLiteral("off"));
  if (k.present) {
    rows += row(QStringLiteral("Writer"), bold(QString::fromStdString(k.address)) +
                                              QStringLiteral(", sender %1").arg(k.sender));
    rows += row(QStringLiteral("Rate"), bold(QStringLiteral("%1 Hz").arg(k.rate_hz, 0, 'f', 0)));
    rows += row(QStringLiteral("Last command"), bold(ageText(k.age)));
  } else {
    rows += row(QStringLiteral("Writer"), QStringLiteral("none yet"));
  }
  rows += row(QStringLiteral("Accepted"),
              bold(count(c.accepted)) + QStringLiteral(" of %1 samples").arg(c.datagrams));
  receiver_->setText(table(rows));

  // Two kinds per line: the group stays as short as the publisher's column.
  const auto pair = [](const QString& a, std::uint64_t na, const QString& b, std::uint64_t nb) {
    return QStringLiteral(
               "<tr><td>%1</td><td>&nbsp;&nbsp;</td><td>%2</td><td>&nbsp;&nbsp;&nbsp;&nbsp;"
               "</td><td>%3</td><td>&nbsp;&nbsp;</td><td>%4</td></tr>")
        .arg(a.toHtmlEscaped())
        .arg(na)
        .arg(b.toHtmlEscaped())
        .arg(nb);
  };
  rows = row(QStringLiteral("Dropped"), bold(count(c.droppedTotal())));
  rows += pair(QStringLiteral("malformed"), c.malformedTotal(), QStringLiteral("duplicate"),
               c.duplicate);
  rows += pair(QStringLiteral("out of order"), c.out_of_order, QStringLiteral("stale"), c.stale);
  rows += row(QStringLiteral("other writer"), count(c.other_sender));
  if (r.last_error.error != stream::DecodeError::None) {
    rows += row(QStringLiteral("last malformed"),
                QString::fromUtf8(r.last_error.detail).toHtmlEscaped());
  }
  drops_->setText(table(rows));
}

}  // namespace hapticon::ui
