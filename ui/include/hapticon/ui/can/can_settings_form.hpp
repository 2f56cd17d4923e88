// SPDX-License-Identifier: MIT
#pragma once
// CanopenSettingsForm: the Device panel's CANopen backend ("canopen"). Starts from the
// description's CAN mapping (or a two-bus default when it has none) and lets the operator set
// the buses (name, endpoint: a detected SocketCAN interface or a typed unix:PATH served by
// hapticon-devsim, bit rate, CAN FD data bit rate), the bus and node ID of every joint, the loop
// rate, the PDO layout and the load limit. The bus load (device::computeBusLoad) is shown live
// as the settings change; a bus over the limit is shown red with its figure and Connect is
// refused with the same figure. fill() hands the backend the endpoints ("can"), the mapping as
// JSON ("mapping_json") and lock-step.
//
// Threads: GUI thread only.

#include <QStringList>
#include <vector>

#include "hapticon/core/model/device_model.hpp"
#include "hapticon/device/canopen/can_mapping.hpp"
#include "hapticon/ui/device/device_panel.hpp"

class QCheckBox;
class QComboBox;
class QLabel;
class QPushButton;
class QSpinBox;
class QTableWidget;

namespace hapticon::ui {

class CanopenSettingsForm : public BackendSettingsForm {
  Q_OBJECT

 public:
  // PDO layouts offered (index of the layout box).
  enum PdoLayout {
    LayoutDescription,   // as the description has it
    LayoutStandard,      // TPDO1 position + statusword, RPDO1 target torque + controlword
    LayoutMinimal,       // TPDO1 position, RPDO1 target torque; statusword/controlword on change
    LayoutTorqueActual,  // TPDO1 position + statusword + torque actual, RPDO1 standard
  };
  static constexpr int kMaxBuses = 4;

  explicit CanopenSettingsForm(const core::DeviceModel& model, QWidget* parent = nullptr);
  QString backendName() const override { return QStringLiteral("canopen"); }
  QString title() const override { return QStringLiteral("CANopen"); }
  QString fill(ConnectionSettings& out) const override;

  // Takes the mapping of a (new) description.
  void setModel(const core::DeviceModel& model);

  // The mapping the widgets describe (not validated) and its load at the chosen rate.
  device::CanopenMapping mapping() const;
  double rateHz() const;
  std::vector<device::BusLoad> busLoads() const;
  QStringList endpoints() const;
  QString loadText() const;  // the load label's plain text

  // Setters (the command line, tests).
  void setBusCount(int n);
  int busCount() const;
  void setEndpoints(const QStringList& endpoints);  // one per bus, in order
  void setBitrate(int bus, int nominal, int data_rate);  // data_rate 0: classic CAN
  void setJoint(int joint, int bus, int node_id);   // joint 0-based
  void setRate(double hz);
  void setPdoLayout(PdoLayout layout);
  void setLoadLimitPercent(int percent);
  void setLockstep(bool on);
  void setMaxMissed(int count);  // -1: the backend's default (2 ms of SYNCs)
  // Re-reads the SocketCAN interfaces (device::listCanInterfaces).
  void rescanInterfaces();

 signals:
  void settingsChanged();

 private:
  void rebuildBusRows(int n);
  void refreshJointBusChoices();
  void refreshLoad();
  QComboBox* endpointBox(int bus) const;
  QComboBox* bitrateBox(int bus) const;
  QComboBox* dataBitrateBox(int bus) const;
  QComboBox* jointBusBox(int joint) const;
  QSpinBox* jointNodeSpin(int joint) const;

  device::CanopenMapping base_;  // the description's (scaling, timeouts, PDO layout)
  bool from_description_ = false;
  QStringList detected_;
  QLabel* source_ = nullptr;
  QLabel* detected_label_ = nullptr;
  QPushButton* rescan_ = nullptr;
  QSpinBox* bus_count_ = nullptr;
  QTableWidget* buses_ = nullptr;
  QTableWidget* joints_ = nullptr;
  QComboBox* rate_ = nullptr;
  QComboBox* layout_ = nullptr;
  QSpinBox* limit_ = nullptr;
  QCheckBox* lockstep_ = nullptr;
  QSpinBox* max_missed_ = nullptr;  // -1: the backend's default
  QLabel* load_ = nullptr;
  bool building_ = false;
};

}  // namespace hapticon::ui
