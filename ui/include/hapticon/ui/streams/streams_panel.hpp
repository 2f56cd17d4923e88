// SPDX-License-Identifier: MIT
#pragma once
// StreamsPanel ("Streams" tab, id "streams"): the device's state sent over UDP to other programs
// and the commands received from them (docs/streams.md). A form adds a stream (format, host,
// port, rate), a table shows each stream with its counters (sent, failed, skipped, dropped, last
// error), and the "Commands in" group (CommandPortBox) runs the console's command port. One
// "Allow remote" checkbox governs both (an address outside 127.0.0.0/8), and a warning stays
// visible while a remote stream is in the list, the command port listens on a remote address,
// or a host typed is not loopback. Below them, the "DDS (ROS 2)" group (DdsBox) publishes the
// state on ROS 2 topics and takes ROS 2 wrench commands. The tab scrolls when the window is
// short.
//
// Threads: GUI thread only; the StreamsController does the work.

#include <QWidget>

class QCheckBox;
class QComboBox;
class QDoubleSpinBox;
class QLabel;
class QLineEdit;
class QPushButton;
class QSpinBox;
class QTableWidget;

namespace hapticon::ui {

class CommandPortBox;
class CommandsController;
class DdsBox;
class DdsController;
class EngineController;
class MainWindow;
class StreamsController;

class StreamsPanel : public QWidget {
  Q_OBJECT

 public:
  static constexpr const char* kId = "streams";

  // dds: the DDS group's controller (nullptr: no DDS group).
  StreamsPanel(StreamsController& streams, CommandsController& commands,
               DdsController* dds = nullptr, QWidget* parent = nullptr);

  // The form's values as the operator would enter them; add() presses Add.
  void setForm(const QString& format, const QString& host, int port, double rate_hz,
               bool allow_remote);
  QString add();  // "" or the error shown
  // Adds "FORMAT:HOST:PORT" at every cycle, loopback only (the console's --stream).
  QString addSpec(const QString& spec);
  QTableWidget* table() const { return table_; }
  QLabel* warning() const { return warning_; }
  QLabel* message() const { return message_; }
  CommandPortBox* commandPort() const { return command_port_; }
  DdsBox* dds() const { return dds_box_; }
  QCheckBox* allowRemote() const { return allow_remote_; }

 private:
  void refreshTable();
  void refreshWarning();
  QString spec() const;

  StreamsController& streams_;
  QComboBox* format_ = nullptr;
  QLineEdit* host_ = nullptr;
  QSpinBox* port_ = nullptr;
  QDoubleSpinBox* rate_ = nullptr;
  QCheckBox* allow_remote_ = nullptr;
  QPushButton* add_ = nullptr;
  QPushButton* remove_ = nullptr;
  QLabel* message_ = nullptr;
  QLabel* warning_ = nullptr;
  QLabel* status_ = nullptr;
  QTableWidget* table_ = nullptr;
  CommandPortBox* command_port_ = nullptr;
  DdsBox* dds_box_ = nullptr;
};

// Registers the Streams tab on `window` for `controller`.
void addStreamsPanel(MainWindow& window, EngineController& controller);

}  // namespace hapticon::ui
