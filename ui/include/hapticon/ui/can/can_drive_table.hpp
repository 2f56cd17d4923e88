// SPDX-License-Identifier: MIT
#pragma once
// CanDriveTableModel: the Device panel's per-drive table of a CANopen connection, one row per
// joint: bus and node, NMT state, CiA 402 state, last EMCY (code and text, count), heartbeat
// age [ms], torque [N·m] (torque actual 0x6077 when mapped, else the torque commanded) and
// position [°], from the master's status snapshots (CanopenLink).
//
// Threads: GUI thread only.

#include <QAbstractTableModel>
#include <string>
#include <vector>

#include "hapticon/device/canopen/canopen_device.hpp"

namespace hapticon::ui {

class CanDriveTableModel : public QAbstractTableModel {
  Q_OBJECT

 public:
  enum Column {
    ColJoint,
    ColNode,
    ColNmt,
    ColCia402,
    ColEmcy,
    ColHeartbeat,
    ColTorque,
    ColPosition,
    ColMissed,
    ColumnCount
  };
  using QAbstractTableModel::QAbstractTableModel;

  // A new snapshot (bus names index BusMapping order); connected false greys the states.
  void setStatus(const device::CanopenStatus& status, const std::vector<std::string>& bus_names,
                 bool connected);
  void clear();
  const device::CanopenStatus& status() const { return status_; }
  // The text a cell shows (tests).
  QString text(int row, int column) const;

  int rowCount(const QModelIndex& parent = QModelIndex()) const override;
  int columnCount(const QModelIndex& parent = QModelIndex()) const override;
  QVariant data(const QModelIndex& index, int role = Qt::DisplayRole) const override;
  QVariant headerData(int section, Qt::Orientation orientation,
                      int role = Qt::DisplayRole) const override;

 private:
  device::CanopenStatus status_{};
  std::vector<std::string> bus_names_;
  bool connected_ = false;
  int rows_ = 0;
};

}  // namespace hapticon::ui
