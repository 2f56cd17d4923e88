// SPDX-License-Identifier: MIT
#pragma once
// CanMonitorPanel ("CAN" tab, id "can"): the frames of the connected CANopen master as a live
// list (time since the first frame, bus, direction, ID, service, decoded meaning, data bytes)
// over a bounded CanMonitorModel, with pause / resume, filters by node and by service, frame
// rates per bus and service, per-bus counters, and export / import in candump log format. An
// imported log is shown offline (live frames are not added) until "Back to live".
//
// Threads: GUI thread only; frames come from the controller's CanopenLink.

#include <QString>
#include <QWidget>
#include <array>
#include <cstdint>

#include "hapticon/ui/can/can_monitor_model.hpp"

class QCheckBox;
class QComboBox;
class QLabel;
class QPushButton;
class QTableView;
class QTableWidget;
class QTimer;

namespace hapticon::ui {

class CanopenLink;
class EngineController;
class MainWindow;

class CanMonitorPanel : public QWidget {
  Q_OBJECT

 public:
  static constexpr const char* kId = "can";

  explicit CanMonitorPanel(CanopenLink& link,
                           std::size_t capacity = CanMonitorModel::kDefaultCapacity,
                           QWidget* parent = nullptr);

  CanMonitorModel& model() { return model_; }
  QTableView* view() const { return view_; }

  void setPaused(bool paused);
  // -1 any node, 0 broadcasts, 1..127.
  void setNodeFilter(int node);
  void setGroupFilter(CanServiceGroup group, bool shown);
  // Writes the shown frames as a candump log; returns an empty string or the error.
  QString exportTo(const QString& path);
  // Shows a candump log offline; returns an empty string or the error (file, line, column).
  QString importFrom(const QString& path);
  // Leaves the offline view: clears and shows live frames again.
  void backToLive();
  bool offline() const { return offline_; }
  // Refreshes the rates and counters now (a 2 Hz timer does it while visible).
  void refreshRates();
  QString sourceText() const;

 private:
  void onFrames(const std::vector<device::TimedFrame>& frames);
  void onActiveChanged(bool active);
  void applyFilter();
  void refreshSource();
  void refreshStatusLine();
  void showError(const QString& text);
  void fillNodes();

  CanopenLink& link_;
  CanMonitorModel model_;
  QTableView* view_ = nullptr;
  QPushButton* pause_ = nullptr;
  QPushButton* clear_ = nullptr;
  QPushButton* export_ = nullptr;
  QPushButton* import_ = nullptr;
  QPushButton* live_ = nullptr;
  QCheckBox* follow_ = nullptr;
  QComboBox* node_ = nullptr;
  std::array<QCheckBox*, kCanServiceGroups> groups_{};
  QLabel* source_ = nullptr;
  QLabel* error_ = nullptr;
  QLabel* status_ = nullptr;
  QTableWidget* rates_ = nullptr;
  QLabel* counters_ = nullptr;
  QTimer* rate_timer_ = nullptr;
  bool offline_ = false;
  QString offline_file_;
  std::uint64_t live_ignored_ = 0;
};

// Adds the CAN tab to the window, fed by the controller's CanopenLink.
void addCanMonitor(MainWindow& window, EngineController& controller);
// Connects the CANopen backend from the command line (--connect canopen --can E0,E1
// [--can-lockstep] [--rate HZ]) through the Device panel's CANopen form, so the panel shows the
// settings used. Returns an empty string or the error.
QString connectCanopenFromCommandLine(MainWindow& window, const QStringList& endpoints,
                                      double rate_hz, bool lockstep);

}  // namespace hapticon::ui
