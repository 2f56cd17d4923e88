// SPDX-License-Identifier: MIT
#include "hapticon/ui/streams/streams_panel.hpp"

#include <QCheckBox>
#include <QComboBox>
#include <QDoubleSpinBox>
#include <QFormLayout>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QLabel>
#include <QLineEdit>
#include <QPushButton>
#include <QScrollArea>
#include <QSpinBox>
#include <QTableWidget>
#include <QVBoxLayout>
#include <cerrno>

#include "hapticon/ui/shell/main_window.hpp"
#include "hapticon/ui/shell/style.hpp"
#include "hapticon/ui/streams/command_port_box.hpp"
#include "hapticon/ui/streams/commands_controller.hpp"
#include "hapticon/ui/streams/dds_box.hpp"
#include "hapticon/ui/streams/dds_controller.hpp"
#include "hapticon/ui/streams/streams_controller.hpp"

namespace hapticon::ui {

namespace {

enum Column { kEndpoint, kFormat, kRate, kSent, kFailed, kSkipped, kDropped, kError, kColumns };

QString formatTitle(stream::StreamFormat f) {
  return f == stream::StreamFormat::Json ? QStringLiteral("JSON") : QStringLiteral("binary");
}

QString warningStyle() {
  return QStringLiteral(
      "QLabel { background: #fff4e0; color: #8a4b00; border: 1px solid #e0a040; "
      "border-radius: 3px; padding: 6px; }");
}

}  // namespace

StreamsPanel::StreamsPanel(StreamsController& streams, CommandsController& commands,
                           DdsController* dds, QWidget* parent)
    : QWidget(parent), streams_(streams) {
  // The tab's content scrolls when the window is too short for the three groups and the table.
  auto* outer = new QVBoxLayout(this);
  outer->setContentsMargins(0, 0, 0, 0);
  auto* scroll = new QScrollArea(this);
  scroll->setWidgetResizable(true);
  scroll->setFrameShape(QFrame::NoFrame);
  auto* content = new QWidget(scroll);
  scroll->setWidget(content);
  outer->addWidget(scroll);
  auto* layout = new QVBoxLayout(content);

  // One rule for every endpoint of the tab: the streams and the command port.
  allow_remote_ = new QCheckBox(
      QStringLiteral("Allow remote addresses (outside 127.0.0.0/8) for the streams and the "
                     "command port: the state leaves this machine and forces may come from "
                     "another, unencrypted and unauthenticated"),
      this);
  layout->addWidget(allow_remote_);

  auto* top = new QHBoxLayout;
  auto* form_box = new QGroupBox(QStringLiteral("New stream"), this);
  auto* form = new QFormLayout(form_box);
  form->setFieldGrowthPolicy(QFormLayout::FieldsStayAtSizeHint);
  format_ = new QComboBox(form_box);
  format_->addItem(QStringLiteral("JSON (one object per datagram; PlotJuggler)"),
                   QStringLiteral("json"));
  format_->addItem(QStringLiteral("binary (408-byte packet for control clients)"),
                   QStringLiteral("bin"));
  form->addRow(QStringLiteral("Format"), format_);
  host_ = new QLineEdit(QStringLiteral("127.0.0.1"), form_box);
  host_->setToolTip(QStringLiteral("An IPv4 address or localhost"));
  host_->setMinimumWidth(220);
  form->addRow(QStringLiteral("Host"), host_);
  port_ = new QSpinBox(form_box);
  port_->setRange(1, 65535);
  port_->setValue(9870);
  port_->setMinimumWidth(110);
  form->addRow(QStringLiteral("Port"), port_);
  rate_ = new QDoubleSpinBox(form_box);
  rate_->setRange(0.0, 4000.0);
  rate_->setDecimals(0);
  rate_->setSuffix(QStringLiteral(" Hz"));
  rate_->setSpecialValueText(QStringLiteral("every cycle"));
  rate_->setValue(0.0);
  rate_->setMinimumWidth(140);
  form->addRow(QStringLiteral("Rate"), rate_);
  auto* buttons = new QHBoxLayout;
  add_ = new QPushButton(QStringLiteral("Add stream"), form_box);
  buttons->addWidget(add_);
  buttons->addStretch(1);
  form->addRow(QString(), buttons);
  message_ = new QLabel(form_box);
  message_->setWordWrap(true);
  message_->setStyleSheet(QStringLiteral("color: %1;").arg(palette::kError.name()));
  message_->hide();
  form->addRow(QString(), message_);
  top->addWidget(form_box);
  command_port_ = new CommandPortBox(commands, allow_remote_, this);
  top->addWidget(command_port_, 1);
  layout->addLayout(top);
  if (dds != nullptr) {
    dds_box_ = new DdsBox(*dds, this);
    layout->addWidget(dds_box_);
  }

  warning_ = new QLabel(this);
  warning_->setWordWrap(true);
  warning_->setStyleSheet(warningStyle());
  warning_->hide();
  layout->addWidget(warning_);

  table_ = new QTableWidget(0, kColumns, this);
  table_->setHorizontalHeaderLabels({QStringLiteral("Endpoint"), QStringLiteral("Format"),
                                     QStringLiteral("Rate"), QStringLiteral("Sent"),
                                     QStringLiteral("Failed"), QStringLiteral("Skipped"),
                                     QStringLiteral("Dropped"), QStringLiteral("Last error")});
  table_->setSelectionBehavior(QAbstractItemView::SelectRows);
  table_->setSelectionMode(QAbstractItemView::SingleSelection);
  table_->setEditTriggers(QAbstractItemView::NoEditTriggers);
  table_->verticalHeader()->hide();
  table_->horizontalHeader()->setSectionResizeMode(QHeaderView::ResizeToContents);
  table_->horizontalHeader()->setStretchLastSection(true);
  table_->setFont(monospaceFont());
  table_->setMinimumHeight(150);
  layout->addWidget(table_, 1);

  auto* bottom = new QHBoxLayout;
  remove_ = new QPushButton(QStringLiteral("Remove selected"), this);
  bottom->addWidget(remove_);
  status_ = new QLabel(this);
  status_->setWordWrap(true);
  bottom->addWidget(status_, 1);
  layout->addLayout(bottom);

  auto* help = new QLabel(
      QStringLiteral("One datagram per control cycle (or at the rate), sent by a thread of its "
                     "own: the real-time loop never touches a socket. Listen with "
                     "<code>hapticon-cli stream-echo --listen json:127.0.0.1:9870</code> or "
                     "PlotJuggler's UDP server (JSON). Formats: docs/streams.md."),
      this);
  help->setWordWrap(true);
  help->setTextFormat(Qt::RichText);
  layout->addWidget(help);

  connect(add_, &QPushButton::clicked, this, [this] { add(); });
  connect(remove_, &QPushButton::clicked, this, [this] {
    const int row = table_->currentRow();
    if (row >= 0) streams_.removeStream(row);
  });
  connect(host_, &QLineEdit::textChanged, this, &StreamsPanel::refreshWarning);
  connect(allow_remote_, &QCheckBox::toggled, this, &StreamsPanel::refreshWarning);
  connect(command_port_, &CommandPortBox::warningsChanged, this, &StreamsPanel::refreshWarning);
  connect(&streams_, &StreamsController::streamsChanged, this, [this] {
    refreshTable();
    refreshWarning();
  });
  refreshTable();
  refreshWarning();
}

QString StreamsPanel::spec() const {
  return format_->currentData().toString() + QLatin1Char(':') + host_->text().trimmed() +
         QLatin1Char(':') + QString::number(port_->value());
}

void StreamsPanel::setForm(const QString& format, const QString& host, int port, double rate_hz,
                           bool allow_remote) {
  format_->setCurrentIndex(format_->findData(format));
  host_->setText(host);
  port_->setValue(port);
  rate_->setValue(rate_hz);
  allow_remote_->setChecked(allow_remote);
}

QString StreamsPanel::add() {
  const QString error = streams_.addStream(spec(), rate_->value(), allow_remote_->isChecked());
  message_->setText(error);
  message_->setVisible(!error.isEmpty());
  return error;
}

QString StreamsPanel::addSpec(const QString& spec) {
  return streams_.addStream(spec, 0.0, false);
}

void StreamsPanel::refreshWarning() {
  QStringList lines;
  // The host typed in the form.
  const QString host = host_->text().trimmed();
  try {
    const stream::Endpoint e = stream::parseEndpoint(
        (QStringLiteral("json:") + host + QStringLiteral(":1")).toStdString(), true);
    if (!e.loopback) {
      lines << (allow_remote_->isChecked()
                    ? QStringLiteral("%1 is not a loopback address: a stream to it sends the "
                                     "device's state off this machine, unencrypted.")
                          .arg(host)
                    : QStringLiteral("%1 is not a loopback address: tick \"Allow remote\" to "
                                     "send the device's state off this machine.")
                          .arg(host));
    }
  } catch (const stream::EndpointError&) {
    // Not an address yet; Add says why.
  }
  QStringList remote;
  for (const StreamRow& r : streams_.rows()) {
    if (!r.endpoint.loopback) remote << QString::fromStdString(r.endpoint.toString());
  }
  if (!remote.isEmpty()) {
    lines.prepend(QStringLiteral("Streaming to a remote address (%1): the device's state leaves "
                                 "this machine, unencrypted and readable on the network.")
                      .arg(remote.join(QStringLiteral(", "))));
  }
  lines << command_port_->warnings();
  warning_->setText(QStringLiteral("⚠ ") + lines.join(QStringLiteral("\n⚠ ")));
  warning_->setVisible(!lines.isEmpty());
}

void StreamsPanel::refreshTable() {
  const std::vector<StreamRow>& rows = streams_.rows();
  const int selected = table_->currentRow();
  table_->setRowCount(static_cast<int>(rows.size()));
  for (int i = 0; i < static_cast<int>(rows.size()); ++i) {
    const StreamRow& r = rows[static_cast<std::size_t>(i)];
    const stream::StreamStatus& c = r.counters;
    const auto set = [&](int col, const QString& text, bool right) {
      auto* item = table_->item(i, col);
      if (item == nullptr) {
        item = new QTableWidgetItem;
        table_->setItem(i, col, item);
      }
      item->setText(text);
      item->setTextAlignment(right ? (Qt::AlignRight | Qt::AlignVCenter)
                                   : (Qt::AlignLeft | Qt::AlignVCenter));
      item->setForeground(col == kEndpoint && !r.endpoint.loopback ? QBrush(palette::kError)
                                                                   : QBrush());
    };
    QString endpoint = QString::fromStdString(r.endpoint.toString());
    if (!r.endpoint.loopback) endpoint += QStringLiteral("  (remote)");
    set(kEndpoint, endpoint, false);
    set(kFormat, formatTitle(r.endpoint.format), false);
    set(kRate,
        r.rate_hz > 0.0 ? QStringLiteral("%1 Hz").arg(r.rate_hz, 0, 'f', 0)
                        : QStringLiteral("every cycle"),
        true);
    set(kSent, QString::number(c.sent), true);
    set(kFailed, QString::number(c.failed), true);
    set(kSkipped, QString::number(c.skipped), true);
    set(kDropped, QString::number(c.dropped), true);
    QString error = QString::fromStdString(c.last_error);
    if (c.last_errno == ECONNREFUSED) error += QStringLiteral(": nothing listens on that port");
    set(kError, error, false);
  }
  if (selected >= 0 && selected < table_->rowCount()) table_->selectRow(selected);
  remove_->setEnabled(!rows.empty());

  QString status;
  if (!streams_.problem().isEmpty()) {
    status = QStringLiteral("Not sending: ") + streams_.problem();
  } else if (streams_.active() && !rows.empty()) {
    status =
        QStringLiteral("Sending on the streams' own thread (%1).").arg(streams_.schedulerText());
  } else if (rows.empty()) {
    status = QStringLiteral("No stream. Add one above; it sends while a device is connected.");
  } else {
    status = QStringLiteral(
        "No device connected: the streams start when one connects (counters "
        "of the last connection shown).");
  }
  status_->setText(status);
}

void addStreamsPanel(MainWindow& window, EngineController& controller) {
  window.addPanel(QString::fromLatin1(StreamsPanel::kId), QStringLiteral("Streams"),
                  new StreamsPanel(streamsController(controller), commandsController(controller),
                                   &ddsController(controller)));
}

}  // namespace hapticon::ui
