// SPDX-License-Identifier: MIT
#include "hapticon/ui/can/can_drive_table.hpp"

#include <QBrush>
#include <QColor>

#include "hapticon/core/model/device_model.hpp"

namespace hapticon::ui {

namespace canopen = device::canopen;

void CanDriveTableModel::setStatus(const device::CanopenStatus& status,
                                   const std::vector<std::string>& bus_names, bool connected) {
  const int rows = status.drive_count > 0 ? core::kAllJoints : 0;
  if (rows != rows_) {
    beginResetModel();
    status_ = status;
    bus_names_ = bus_names;
    connected_ = connected;
    rows_ = rows;
    endResetModel();
    return;
  }
  status_ = status;
  bus_names_ = bus_names;
  connected_ = connected;
  if (rows_ > 0) emit dataChanged(index(0, 0), index(rows_ - 1, ColumnCount - 1));
}

void CanDriveTableModel::clear() {
  beginResetModel();
  status_ = device::CanopenStatus{};
  rows_ = 0;
  endResetModel();
}

int CanDriveTableModel::rowCount(const QModelIndex& parent) const {
  return parent.isValid() ? 0 : rows_;
}

int CanDriveTableModel::columnCount(const QModelIndex& parent) const {
  return parent.isValid() ? 0 : ColumnCount;
}

QString CanDriveTableModel::text(int row, int column) const {
  if (row < 0 || row >= rows_) return {};
  const device::DriveStatusView& d = status_.drives[std::size_t(row)];
  if (d.joint < 0) {
    return column == ColJoint ? QStringLiteral("J%1").arg(row + 1) : QStringLiteral("unmapped");
  }
  switch (column) {
    case ColJoint:
      return row == 6 ? QStringLiteral("J7 gripper") : QStringLiteral("J%1").arg(row + 1);
    case ColNode: {
      const QString bus = d.bus < int(bus_names_.size())
                              ? QString::fromStdString(bus_names_[std::size_t(d.bus)])
                              : QStringLiteral("bus %1").arg(d.bus);
      return QStringLiteral("%1 / %2").arg(bus).arg(d.node_id);
    }
    case ColNmt:
      return QString::fromLatin1(canopen::toString(d.nmt));
    case ColCia402:
      return QString::fromLatin1(canopen::toString(d.state));
    case ColEmcy:
      if (d.emcy_count == 0) return QStringLiteral("none");
      return QStringLiteral("0x%1 %2%3")
          .arg(d.last_emcy_code, 4, 16, QLatin1Char('0'))
          .arg(QString::fromUtf8(d.last_emcy_text))
          .arg(d.emcy_count > 1 ? QStringLiteral(" (\u00d7%1)").arg(d.emcy_count) : QString());
    case ColHeartbeat:
      if (d.nmt == canopen::NmtState::Unknown) return QStringLiteral("\u2014");
      return QString::number(1000.0 * d.heartbeat_age_s, 'f', 0);
    case ColTorque:
      return QString::number(d.torque_nm, 'f', 4);
    case ColPosition:
      return QString::number(core::radToDeg(d.position_rad), 'f', 2);
    case ColMissed:
      if (d.missed_tpdos == 0) return QStringLiteral("0");
      return QStringLiteral("%1 (gap %2, %3 ms)")
          .arg(d.missed_tpdos)
          .arg(d.longest_gap)
          .arg(1000.0 * d.longest_gap_s, 0, 'f', 1);
    default:
      return {};
  }
}

QVariant CanDriveTableModel::data(const QModelIndex& index, int role) const {
  if (!index.isValid() || index.row() >= rows_) return {};
  const device::DriveStatusView& d = status_.drives[std::size_t(index.row())];
  if (role == Qt::DisplayRole) return text(index.row(), index.column());
  if (role == Qt::TextAlignmentRole) {
    return index.column() >= ColHeartbeat ? int(Qt::AlignRight | Qt::AlignVCenter)
                                          : int(Qt::AlignLeft | Qt::AlignVCenter);
  }
  if (role == Qt::ToolTipRole) {
    if (index.column() == ColCia402)
      return QStringLiteral("statusword 0x%1, controlword 0x%2 (%3)")
          .arg(d.statusword, 4, 16, QLatin1Char('0'))
          .arg(d.controlword, 4, 16, QLatin1Char('0'))
          .arg(QString::fromLatin1(canopen::controlwordText(d.controlword)));
    if (index.column() == ColEmcy && d.emcy_count > 0)
      return QStringLiteral("error register 0x%1, %2 EMCY received")
          .arg(d.last_emcy_register, 2, 16, QLatin1Char('0'))
          .arg(d.emcy_count);
    if (index.column() == ColTorque)
      return QStringLiteral("commanded %1 N\u00b7m").arg(d.torque_cmd_nm, 0, 'f', 4);
    if (index.column() == ColPosition)
      return QStringLiteral("%1 increments, %2 TPDOs missed")
          .arg(d.position_inc)
          .arg(d.missed_tpdos);
    if (index.column() == ColMissed)
      return QStringLiteral(
                 "%1 SYNCs missed (late samples, the engine ran on its prediction), %2 of them "
                 "answered late and used; longest gap %3 in a row (%4 ms); now %5 in a row; "
                 "tolerated %6")
          .arg(d.missed_tpdos)
          .arg(d.late_tpdos)
          .arg(d.longest_gap)
          .arg(1000.0 * d.longest_gap_s, 0, 'f', 1)
          .arg(d.missed_run)
          .arg(status_.max_missed);
    return {};
  }
  if (role == Qt::ForegroundRole) {
    if (!connected_) return QBrush(QColor(0x9a, 0xa0, 0xa8));
    const QColor green(0x1b, 0x7a, 0x2e), red(0xc0, 0x17, 0x1d), amber(0xb3, 0x59, 0x00);
    switch (index.column()) {
      case ColNmt:
        return QBrush(d.nmt == canopen::NmtState::Operational ? green : amber);
      case ColCia402:
        if (d.state == canopen::DriveState::OperationEnabled) return QBrush(green);
        if (d.state == canopen::DriveState::Fault ||
            d.state == canopen::DriveState::FaultReactionActive)
          return QBrush(red);
        return QBrush(amber);
      case ColEmcy:
        return d.emcy_count > 0 ? QBrush(red) : QVariant();
      case ColMissed:
        return d.missed_run > 0 ? QBrush(amber) : QVariant();
      default:
        return {};
    }
  }
  return {};
}

QVariant CanDriveTableModel::headerData(int section, Qt::Orientation orientation, int role) const {
  if (orientation != Qt::Horizontal || role != Qt::DisplayRole) return {};
  switch (section) {
    case ColJoint:
      return QStringLiteral("Joint");
    case ColNode:
      return QStringLiteral("Bus / node");
    case ColNmt:
      return QStringLiteral("NMT");
    case ColCia402:
      return QStringLiteral("CiA 402 state");
    case ColEmcy:
      return QStringLiteral("Last EMCY");
    case ColHeartbeat:
      return QStringLiteral("Heartbeat age [ms]");
    case ColTorque:
      return QStringLiteral("Torque [N\u00b7m]");
    case ColPosition:
      return QStringLiteral("Position [\u00b0]");
    case ColMissed:
      return QStringLiteral("Missed SYNCs");
    default:
      return {};
  }
}

}  // namespace hapticon::ui
