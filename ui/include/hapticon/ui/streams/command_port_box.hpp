// SPDX-License-Identifier: MIT
#pragma once
// CommandPortBox: the Streams tab's "Commands in" group (docs/streams.md, "Commands in"). The
// endpoint of the console's command port (format, host, port), Listen and Stop, and, refreshed
// at 5 Hz from the CommandsController: the commanding client (address, sender id), its rate, the
// age of its last command, what was accepted and every drop by kind (malformed by reason,
// duplicate, out of order, stale, other sender); the arbiter's sources and which one owns the
// engine's slot; the engine's side (demanded and applied wrench, capped / rate-limited / fading,
// taken, dropped by seq, timeouts); and a note when nothing is rendered (no device, force off).
//
// The "Allow remote" checkbox is the Streams tab's, one for the streams and the command port; the
// box reads it and offers its own warning lines (warnings()) for the tab's warning.
//
// Threads: GUI thread only.

#include <QGroupBox>
#include <QStringList>

class QCheckBox;
class QComboBox;
class QLabel;
class QLineEdit;
class QPushButton;
class QSpinBox;
class QTableWidget;

namespace hapticon::ui {

class CommandsController;

class CommandPortBox : public QGroupBox {
  Q_OBJECT

 public:
  static constexpr int kDefaultPort = 9880;

  CommandPortBox(CommandsController& commands, QCheckBox* allow_remote, QWidget* parent = nullptr);

  // The form as the operator would fill it; listen() presses Listen.
  void setEndpoint(const QString& format, const QString& host, int port);
  QString listen();  // "" or the error shown
  void stop();
  // Listens on "FORMAT:HOST:PORT", loopback only (the console's --command).
  QString listenSpec(const QString& spec);

  // The warning lines for the tab: a non-loopback host typed, or the port listening on one.
  QStringList warnings() const;

  QLabel* state() const { return state_; }
  QLabel* message() const { return message_; }
  QLabel* client() const { return client_; }
  QLabel* drops() const { return drops_; }
  QLabel* engine() const { return engine_; }
  QLabel* note() const { return note_; }
  QTableWidget* wrench() const { return wrench_; }

 signals:
  void warningsChanged();

 private:
  void refresh();
  QString spec() const;

  CommandsController& commands_;
  QCheckBox* allow_remote_;
  QComboBox* format_ = nullptr;
  QLineEdit* host_ = nullptr;
  QSpinBox* port_ = nullptr;
  QPushButton* listen_ = nullptr;
  QPushButton* stop_ = nullptr;
  QLabel* state_ = nullptr;
  QLabel* message_ = nullptr;
  QLabel* client_ = nullptr;
  QLabel* drops_ = nullptr;
  QLabel* engine_ = nullptr;
  QLabel* note_ = nullptr;
  QTableWidget* wrench_ = nullptr;
};

}  // namespace hapticon::ui
