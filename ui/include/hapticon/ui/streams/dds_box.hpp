// SPDX-License-Identifier: MIT
#pragma once
// DdsBox: the Streams tab's "DDS (ROS 2)" group (docs/dds.md, "DDS in the console";
// docs/console.md, "Streams"). "Publish state" with its rate (0: every cycle; 1000 Hz by
// default), "Take wrench commands", the domain id, a line saying the configuration (loopback
// only: 127.0.0.1, multicast off) and the topics, and, refreshed at 5 Hz from the DdsController:
// the publisher's samples published, readers matched, skipped, dropped and failed; the command
// receiver's writer, its rate and the age of its last command, what was accepted and every drop
// by kind.
//
// Without DDS in the build the group holds a disabled note (DdsController::kNotBuilt) and
// nothing else.
//
// Threads: GUI thread only.

#include <QGroupBox>

class QCheckBox;
class QDoubleSpinBox;
class QLabel;
class QSpinBox;

namespace hapticon::ui {

class DdsController;

class DdsBox : public QGroupBox {
  Q_OBJECT

 public:
  explicit DdsBox(DdsController& dds, QWidget* parent = nullptr);

  // The operator's clicks (also the console's --dds): "" or the error shown.
  QString setPublishing(bool on);
  QString setCommands(bool on);

  QCheckBox* publish() const { return publish_; }  // nullptr without DDS
  QCheckBox* commands() const { return commands_; }
  QDoubleSpinBox* rate() const { return rate_; }
  QSpinBox* domain() const { return domain_; }
  QLabel* note() const { return note_; }  // the configuration, or the not-built note
  QLabel* message() const { return message_; }
  QLabel* publisher() const { return publisher_; }
  QLabel* receiver() const { return receiver_; }
  QLabel* drops() const { return drops_; }

 private:
  void refresh();
  void showError(const QString& error);

  DdsController& dds_;
  QCheckBox* publish_ = nullptr;
  QCheckBox* commands_ = nullptr;
  QDoubleSpinBox* rate_ = nullptr;
  QSpinBox* domain_ = nullptr;
  QLabel* note_ = nullptr;
  QLabel* message_ = nullptr;
  QLabel* publisher_ = nullptr;
  QLabel* receiver_ = nullptr;
  QLabel* drops_ = nullptr;
};

}  // namespace hapticon::ui
