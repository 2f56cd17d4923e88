// SPDX-License-Identifier: MIT
#include "hapticon/ui/streams/command_port_box.hpp"

#include <QCheckBox>
#include <QComboBox>
#include <QGridLayout>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QLabel>
#include <QLineEdit>
#include <QPushButton>
#include <QSpinBox>
#include <QTableWidget>
#include <QVBoxLayout>
#include <string_view>

#include "hapticon/ui/shell/style.hpp"
#include "hapticon/ui/streams/commands_controller.hpp"
#include "streams/streams_detail.hpp"

namespace hapticon::ui {

namespace {

constexpr int kWrenchColumns = 7;  // fx fy fz nx ny nz gripper

using status_html::bold;
using status_html::count;
using status_html::row;
using status_html::table;

QString latin1(std::string_view s) {
  return QString::fromLatin1(s.data(), static_cast<qsizetype>(s.size()));
}

// "3 (truncated 2, not_json 1)" or "0".
QString malformedText(const stream::CommandCounts& c) {
  QStringList parts;
  for (std::size_t i = 1; i < c.malformed.size(); ++i) {
    if (c.malformed[i] == 0) continue;
    parts << QStringLiteral("%1 %2")
                 .arg(latin1(stream::toString(static_cast<stream::DecodeError>(i))))
                 .arg(c.malformed[i]);
  }
  QString text = count(c.malformedTotal());
  if (!parts.isEmpty())
    text += QStringLiteral(" (") + parts.join(QStringLiteral(", ")) + QLatin1Char(')');
  return text;
}

QString ageText(double seconds) {
  if (seconds < 10.0) return QStringLiteral("%1 ms ago").arg(seconds * 1e3, 0, 'f', 0);
  return QStringLiteral("%1 s ago").arg(seconds, 0, 'f', 0);
}

QString noteStyle(bool alarm) {
  return alarm ? QStringLiteral("QLabel { color: %1; font-weight: bold; }")
                     .arg(palette::kError.name())
               : QStringLiteral("QLabel { color: #8a4b00; }");
}

}  // namespace

CommandPortBox::CommandPortBox(CommandsController& commands, QCheckBox* allow_remote,
                               QWidget* parent)
    : QGroupBox(QStringLiteral("Commands in"), parent),
      commands_(commands),
      allow_remote_(allow_remote) {
  auto* layout = new QVBoxLayout(this);

  auto* form = new QHBoxLayout;
  format_ = new QComboBox(this);
  format_->addItem(QStringLiteral("JSON"), QStringLiteral("json"));
  format_->addItem(QStringLiteral("binary (80 bytes)"), QStringLiteral("bin"));
  form->addWidget(new QLabel(QStringLiteral("Format"), this));
  form->addWidget(format_);
  host_ = new QLineEdit(QStringLiteral("127.0.0.1"), this);
  host_->setToolTip(QStringLiteral("The address to listen on: an IPv4 address or localhost"));
  host_->setMinimumWidth(120);
  host_->setMaximumWidth(260);
  form->addWidget(new QLabel(QStringLiteral("Host"), this));
  form->addWidget(host_, 1);
  port_ = new QSpinBox(this);
  port_->setRange(1, 65535);
  port_->setValue(kDefaultPort);
  port_->setMinimumWidth(90);
  form->addWidget(new QLabel(QStringLiteral("Port"), this));
  form->addWidget(port_);
  listen_ = new QPushButton(QStringLiteral("Listen"), this);
  stop_ = new QPushButton(QStringLiteral("Stop"), this);
  form->addWidget(listen_);
  form->addWidget(stop_);
  form->addStretch(1);
  layout->addLayout(form);

  message_ = new QLabel(this);
  message_->setWordWrap(true);
  message_->setStyleSheet(QStringLiteral("color: %1;").arg(palette::kError.name()));
  message_->hide();
  layout->addWidget(message_);
  state_ = new QLabel(this);
  state_->setWordWrap(true);
  layout->addWidget(state_);

  auto* grid = new QGridLayout;
  client_ = new QLabel(this);
  drops_ = new QLabel(this);
  engine_ = new QLabel(this);
  for (QLabel* l : {client_, drops_, engine_}) {
    l->setTextFormat(Qt::RichText);
    l->setAlignment(Qt::AlignLeft | Qt::AlignTop);
    l->setTextInteractionFlags(Qt::TextSelectableByMouse);
  }
  grid->addWidget(client_, 0, 0);
  grid->addWidget(drops_, 0, 1);
  grid->addWidget(engine_, 0, 2);
  grid->setColumnStretch(0, 1);
  grid->setColumnStretch(1, 1);
  grid->setColumnStretch(2, 1);
  grid->setHorizontalSpacing(18);
  layout->addLayout(grid);

  wrench_ = new QTableWidget(2, kWrenchColumns, this);
  wrench_->setHorizontalHeaderLabels({QStringLiteral("fx [N]"), QStringLiteral("fy [N]"),
                                      QStringLiteral("fz [N]"), QStringLiteral("nx [N·m]"),
                                      QStringLiteral("ny [N·m]"), QStringLiteral("nz [N·m]"),
                                      QStringLiteral("gripper [N]")});
  wrench_->setVerticalHeaderLabels({QStringLiteral("Demanded"), QStringLiteral("Applied")});
  wrench_->setEditTriggers(QAbstractItemView::NoEditTriggers);
  wrench_->setSelectionMode(QAbstractItemView::NoSelection);
  wrench_->setFocusPolicy(Qt::NoFocus);
  wrench_->setFont(monospaceFont());
  wrench_->horizontalHeader()->setSectionResizeMode(QHeaderView::Stretch);
  wrench_->setVerticalScrollBarPolicy(Qt::ScrollBarAlwaysOff);
  wrench_->setHorizontalScrollBarPolicy(Qt::ScrollBarAlwaysOff);
  for (int r = 0; r < 2; ++r) {
    for (int c = 0; c < kWrenchColumns; ++c) {
      auto* item = new QTableWidgetItem(QStringLiteral("—"));
      item->setTextAlignment(Qt::AlignRight | Qt::AlignVCenter);
      wrench_->setItem(r, c, item);
    }
  }
  wrench_->resizeRowsToContents();
  wrench_->setFixedHeight(wrench_->horizontalHeader()->sizeHint().height() + wrench_->rowHeight(0) +
                          wrench_->rowHeight(1) + 2 * wrench_->frameWidth() + 2);
  layout->addWidget(wrench_);

  note_ = new QLabel(this);
  note_->setWordWrap(true);
  layout->addWidget(note_);

  connect(listen_, &QPushButton::clicked, this, [this] { listen(); });
  connect(stop_, &QPushButton::clicked, this, [this] { stop(); });
  connect(host_, &QLineEdit::textChanged, this, &CommandPortBox::warningsChanged);
  if (allow_remote_ != nullptr)
    connect(allow_remote_, &QCheckBox::toggled, this, &CommandPortBox::warningsChanged);
  connect(&commands_, &CommandsController::commandsChanged, this, &CommandPortBox::refresh);
  refresh();
}

QString CommandPortBox::spec() const {
  return format_->currentData().toString() + QLatin1Char(':') + host_->text().trimmed() +
         QLatin1Char(':') + QString::number(port_->value());
}

void CommandPortBox::setEndpoint(const QString& format, const QString& host, int port) {
  format_->setCurrentIndex(format_->findData(format));
  host_->setText(host);
  port_->setValue(port);
}

QString CommandPortBox::listen() {
  const bool allow = allow_remote_ != nullptr && allow_remote_->isChecked();
  const QString error = commands_.listen(spec(), allow);
  message_->setText(error);
  message_->setVisible(!error.isEmpty());
  emit warningsChanged();
  return error;
}

void CommandPortBox::stop() {
  commands_.stop();
  message_->hide();
  emit warningsChanged();
}

QString CommandPortBox::listenSpec(const QString& spec) {
  const QString error = commands_.listen(spec, false);
  if (error.isEmpty() && commands_.endpoint()) {
    const stream::Endpoint& e = *commands_.endpoint();
    setEndpoint(latin1(stream::toString(e.format)), QString::fromStdString(e.host), e.port);
  }
  emit warningsChanged();
  return error;
}

QStringList CommandPortBox::warnings() const {
  QStringList lines;
  if (commands_.remote()) {
    lines << QStringLiteral(
                 "The command port listens on %1, not a loopback address: any machine "
                 "that reaches it can push forces into the operator's hand, "
                 "unauthenticated.")
                 .arg(QString::fromStdString(commands_.endpoint()->toString()));
  }
  const QString host = host_->text().trimmed();
  try {
    const stream::Endpoint e = stream::parseEndpoint(
        (QStringLiteral("json:") + host + QStringLiteral(":1")).toStdString(), true);
    const bool same = commands_.remote() && commands_.endpoint()->address == e.address;
    if (!e.loopback && !same) {
      const bool allow = allow_remote_ != nullptr && allow_remote_->isChecked();
      lines << (allow ? QStringLiteral("%1 is not a loopback address: a command port on it "
                                       "accepts forces from another machine, unauthenticated.")
                            .arg(host)
                      : QStringLiteral("%1 is not a loopback address: tick \"Allow remote\" to "
                                       "accept commands from another machine.")
                            .arg(host));
    }
  } catch (const stream::EndpointError&) {
    // Not an address yet; Listen says why.
  }
  return lines;
}

void CommandPortBox::refresh() {
  const stream::CommandReceiverStatus& r = commands_.receiver();
  const stream::CommandCounts& c = r.counts;
  const bool listening = commands_.listening();
  listen_->setText(listening ? QStringLiteral("Listen again") : QStringLiteral("Listen"));
  stop_->setEnabled(listening);

  if (listening) {
    QString text = QStringLiteral(
                       "Listening on %1 on a thread of its own; commands go through "
                       "the console's arbiter to the engine.")
                       .arg(QString::fromStdString(commands_.endpoint()->toString()));
    if (commands_.remote()) text += QStringLiteral(" (remote)");
    state_->setText(text);
  } else if (commands_.endpoint()) {
    state_->setText(QStringLiteral("Stopped (counters of %1 shown). Press Listen to open it "
                                   "again.")
                        .arg(QString::fromStdString(commands_.endpoint()->toString())));
  } else {
    state_->setText(
        QStringLiteral("Not listening. Press Listen to open the command port; "
                       "clients: hapticon-cli send-wrench, examples/sphere_client."));
  }

  // The client.
  const stream::CommandClient& k = r.client;
  QString rows;
  if (k.present) {
    rows += row(QStringLiteral("Client"), bold(QString::fromStdString(k.address)) +
                                              QStringLiteral(", sender %1").arg(k.sender));
    rows += row(QStringLiteral("Rate"), bold(QStringLiteral("%1 Hz").arg(k.rate_hz, 0, 'f', 0)));
    rows += row(QStringLiteral("Last command"),
                bold(ageText(k.age)) + QStringLiteral(", seq %1").arg(k.last_seq));
  } else {
    rows += row(QStringLiteral("Client"), QStringLiteral("none yet"));
  }
  rows += row(QStringLiteral("Accepted"),
              bold(count(c.accepted)) + QStringLiteral(" of %1 datagrams").arg(c.datagrams));
  rows += row(QStringLiteral("Clients so far"), count(c.senders));
  client_->setText(table(rows));

  // The drops.
  rows = row(QStringLiteral("Dropped"), bold(count(c.droppedTotal())));
  rows += row(QStringLiteral("malformed"), malformedText(c));
  rows += row(QStringLiteral("duplicate"), count(c.duplicate));
  rows += row(QStringLiteral("out of order"), count(c.out_of_order));
  rows += row(QStringLiteral("stale"), count(c.stale));
  rows += row(QStringLiteral("from the future"), count(c.future));
  rows += row(QStringLiteral("other sender"), count(c.other_sender));
  if (r.last_error.error != stream::DecodeError::None) {
    rows +=
        row(QStringLiteral("last malformed"),
            QStringLiteral("%1 (%2)").arg(latin1(stream::toString(r.last_error.error)),
                                          QString::fromUtf8(r.last_error.detail).toHtmlEscaped()));
  }
  drops_->setText(table(rows));

  // The arbiter and the engine.
  rows.clear();
  QString owner = QStringLiteral("none");
  QStringList others;
  for (const stream::CommandSourceStatus& s : commands_.sources()) {
    const QString line = QStringLiteral("%1 (posted %2, refused %3)")
                             .arg(QString::fromStdString(s.name).toHtmlEscaped())
                             .arg(s.posted)
                             .arg(s.refused);
    if (s.owner) {
      owner = QStringLiteral("<b>") + line + QStringLiteral("</b>");
    } else if (s.id != commands_.source()) {
      others << line;
    }
  }
  rows += row(QStringLiteral("Slot owner"), owner);
  if (!others.isEmpty())
    rows += row(QStringLiteral("Other sources"), others.join(QStringLiteral("<br>")));
  const std::optional<core::ExternalWrenchTelemetry>& e = commands_.engineSide();
  if (e) {
    QStringList flags;
    if (e->active) flags << (e->fading ? QStringLiteral("fading") : QStringLiteral("holding"));
    if (e->capped) flags << QStringLiteral("capped");
    if (e->rate_limited) flags << QStringLiteral("rate-limited");
    rows += row(QStringLiteral("Engine"),
                bold(flags.isEmpty() ? QStringLiteral("idle") : flags.join(QStringLiteral(", "))));
    rows += row(QStringLiteral("Taken"),
                QStringLiteral("%1, dropped by seq %2").arg(e->accepted).arg(e->stale));
    rows += row(QStringLiteral("Timeouts"), count(e->timeouts));
  } else {
    rows += row(QStringLiteral("Engine"), QStringLiteral("no device connected"));
  }
  engine_->setText(table(rows));

  for (int col = 0; col < kWrenchColumns; ++col) {
    QString demanded = QStringLiteral("—"), applied = QStringLiteral("—");
    if (e) {
      const double d = col < 6 ? e->demanded(col) : e->gripper_demanded;
      const double a = col < 6 ? e->applied(col) : e->gripper_applied;
      const int digits = (col >= 3 && col < 6) ? 4 : 3;
      if (e->active || e->accepted > 0) demanded = QString::number(d, 'f', digits);
      applied = QString::number(a, 'f', digits);
    }
    wrench_->item(0, col)->setText(demanded);
    wrench_->item(1, col)->setText(applied);
  }

  // What reaches the hand.
  QString note;
  bool alarm = false;
  if (!commands_.connected()) {
    note = QStringLiteral(
        "No device connected: commands are received and counted, and go nowhere "
        "until a device connects.");
  } else if (!commands_.forceEnabled()) {
    note = QStringLiteral(
        "Force output is off: commands are received and counted, but nothing is "
        "rendered. Enable force on the Device tab.");
    alarm = c.accepted > 0;
  }
  note_->setText(note);
  note_->setStyleSheet(noteStyle(alarm));
  note_->setVisible(!note.isEmpty());
  emit warningsChanged();
}

}  // namespace hapticon::ui
