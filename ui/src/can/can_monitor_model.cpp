// SPDX-License-Identifier: MIT
#include "hapticon/ui/can/can_monitor_model.hpp"

#include <QBrush>
#include <QColor>
#include <algorithm>
#include <exception>
#include <utility>

namespace hapticon::ui {

namespace canopen = device::canopen;

CanServiceGroup serviceGroup(canopen::Service s) {
  switch (s) {
    case canopen::Service::Nmt:
      return CanServiceGroup::Nmt;
    case canopen::Service::Sync:
      return CanServiceGroup::Sync;
    case canopen::Service::Emcy:
      return CanServiceGroup::Emcy;
    case canopen::Service::Tpdo:
      return CanServiceGroup::Tpdo;
    case canopen::Service::Rpdo:
      return CanServiceGroup::Rpdo;
    case canopen::Service::SdoRequest:
    case canopen::Service::SdoResponse:
      return CanServiceGroup::Sdo;
    case canopen::Service::Heartbeat:
      return CanServiceGroup::Heartbeat;
    case canopen::Service::Error:
      return CanServiceGroup::Error;
    case canopen::Service::Other:
      break;
  }
  return CanServiceGroup::Other;
}

const char* toString(CanServiceGroup g) {
  switch (g) {
    case CanServiceGroup::Nmt:
      return "NMT";
    case CanServiceGroup::Sync:
      return "SYNC";
    case CanServiceGroup::Emcy:
      return "EMCY";
    case CanServiceGroup::Tpdo:
      return "TPDO";
    case CanServiceGroup::Rpdo:
      return "RPDO";
    case CanServiceGroup::Sdo:
      return "SDO";
    case CanServiceGroup::Heartbeat:
      return "heartbeat";
    case CanServiceGroup::Error:
      return "error";
    case CanServiceGroup::Other:
      break;
  }
  return "other";
}

bool CanFrameFilter::matches(const device::TimedFrame& tf) const {
  const canopen::FrameClass c = canopen::classifyFrame(tf.frame);
  if ((groups & (1u << unsigned(serviceGroup(c.service)))) == 0) return false;
  if (node < 0) return true;
  if (node == 0) return c.service == canopen::Service::Nmt || c.service == canopen::Service::Sync;
  if (c.service == canopen::Service::Nmt) {
    // An NMT command concerns the node it names, or every node (0).
    return tf.frame.len >= 2 && (tf.frame.data[1] == 0 || tf.frame.data[1] == node);
  }
  return c.node == node;
}

void CanFrameFilter::setGroup(CanServiceGroup g, bool on) {
  const std::uint32_t bit = 1u << unsigned(g);
  groups = on ? (groups | bit) : (groups & ~bit);
}

bool CanFrameFilter::hasGroup(CanServiceGroup g) const {
  return (groups & (1u << unsigned(g))) != 0;
}

void CanRateMeter::add(const device::TimedFrame& f) {
  const auto group =
      static_cast<std::uint8_t>(serviceGroup(canopen::classifyFrame(f.frame).service));
  if (f.bus >= counts_.size()) counts_.resize(std::size_t(f.bus) + 1, {});
  if (entries_.empty()) oldest_seen_ = f.t;
  newest_ = entries_.empty() ? f.t : std::max(newest_, f.t);
  entries_.push_back({f.t, f.bus, group});
  ++counts_[f.bus][group];
  while (!entries_.empty() && entries_.front().t <= newest_ - window_) {
    const Entry& e = entries_.front();
    --counts_[e.bus][e.group];
    oldest_seen_ = e.t;
    entries_.pop_front();
  }
}

void CanRateMeter::clear() {
  entries_.clear();
  counts_.clear();
  newest_ = oldest_seen_ = 0.0;
}

double CanRateMeter::span() const {
  if (entries_.size() < 2) return 0.0;
  return std::min(window_, newest_ - std::min(oldest_seen_, entries_.front().t));
}

double CanRateMeter::rate(int bus, CanServiceGroup g) const {
  const double s = span();
  if (s <= 0.0 || bus < 0 || bus >= int(counts_.size())) return 0.0;
  return double(counts_[std::size_t(bus)][std::size_t(g)]) / s;
}

double CanRateMeter::busRate(int bus) const {
  double sum = 0.0;
  for (int g = 0; g < kCanServiceGroups; ++g)
    sum += rate(bus, CanServiceGroup(g));
  return sum;
}

CanMonitorModel::CanMonitorModel(std::size_t capacity, QObject* parent)
    : QAbstractTableModel(parent), capacity_(std::max<std::size_t>(capacity, 1)) {
  ring_.resize(capacity_);
}

void CanMonitorModel::append(const std::vector<device::TimedFrame>& frames) {
  if (frames.empty()) return;
  for (const device::TimedFrame& f : frames)
    rates_.add(f);
  if (paused_) {
    for (const device::TimedFrame& f : frames) {
      if (pending_.size() >= capacity_) {
        pending_.pop_front();
        ++pending_dropped_;
      }
      pending_.push_back(f);
    }
    return;
  }
  store(frames.data(), frames.size());
}

void CanMonitorModel::store(const device::TimedFrame* frames, std::size_t n) {
  if (n == 0) return;
  if (!have_t0_) {
    t0_ = frames[0].t;
    have_t0_ = true;
  }
  if (n > capacity_) {  // the oldest of the batch would be evicted at once
    frames += n - capacity_;
    first_seq_ = end_seq_ + (n - capacity_);
    end_seq_ = first_seq_;
    n = capacity_;
  }
  // Evict first (rows of evicted frames leave the table), then write the new frames.
  const std::uint64_t new_end = end_seq_ + n;
  const std::uint64_t new_first =
      new_end > capacity_ ? std::max(first_seq_, new_end - capacity_) : first_seq_;
  std::size_t gone = 0;
  while (gone < rows_.size() && rows_[gone] < new_first)
    ++gone;
  if (gone > 0) {
    beginRemoveRows({}, 0, int(gone) - 1);
    rows_.erase(rows_.begin(), rows_.begin() + std::ptrdiff_t(gone));
    endRemoveRows();
  }
  first_seq_ = std::max(first_seq_, new_first);
  std::vector<std::uint64_t> added;
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint64_t seq = end_seq_ + i;
    ring_[seq % capacity_] = frames[i];
    if (filter_.matches(frames[i])) added.push_back(seq);
  }
  end_seq_ = new_end;
  if (!added.empty()) {
    beginInsertRows({}, int(rows_.size()), int(rows_.size() + added.size()) - 1);
    rows_.insert(rows_.end(), added.begin(), added.end());
    endInsertRows();
  }
  emit framesAdded();
}

void CanMonitorModel::setPaused(bool paused) {
  if (paused == paused_) return;
  paused_ = paused;
  if (!paused_ && !pending_.empty()) {
    const std::vector<device::TimedFrame> waiting(pending_.begin(), pending_.end());
    pending_.clear();
    store(waiting.data(), waiting.size());
  }
}

void CanMonitorModel::setFilter(const CanFrameFilter& filter) {
  filter_ = filter;
  rebuildRows();
}

void CanMonitorModel::rebuildRows() {
  beginResetModel();
  rows_.clear();
  for (std::uint64_t s = first_seq_; s < end_seq_; ++s)
    if (filter_.matches(slot(s))) rows_.push_back(s);
  endResetModel();
}

void CanMonitorModel::clear() {
  beginResetModel();
  rows_.clear();
  first_seq_ = end_seq_ = 0;
  pending_.clear();
  pending_dropped_ = 0;
  have_t0_ = false;
  t0_ = 0.0;
  rates_.clear();
  endResetModel();
}

void CanMonitorModel::setBusNames(std::vector<std::string> names) {
  bus_names_ = std::move(names);
  if (!rows_.empty()) emit dataChanged(index(0, ColBus), index(int(rows_.size()) - 1, ColBus));
}

std::vector<device::TimedFrame> CanMonitorModel::shownFrames() const {
  std::vector<device::TimedFrame> out;
  out.reserve(rows_.size());
  for (std::uint64_t s : rows_)
    out.push_back(slot(s));
  return out;
}

std::string CanMonitorModel::exportCandump() const {
  return canopen::exportCandump(shownFrames(), bus_names_);
}

QString CanMonitorModel::importCandump(const std::string& text) {
  std::vector<std::string> names;
  std::vector<device::TimedFrame> frames;
  try {
    frames = canopen::importCandump(text, names);
  } catch (const std::exception& e) {
    return QString::fromUtf8(e.what());
  }
  if (frames.empty()) return QStringLiteral("the candump log holds no frames");
  clear();
  bus_names_ = std::move(names);
  for (const device::TimedFrame& f : frames)
    rates_.add(f);
  store(frames.data(), frames.size());
  return {};
}

const device::TimedFrame& CanMonitorModel::frameAt(int row) const {
  return slot(rows_[std::size_t(row)]);
}

int CanMonitorModel::rowCount(const QModelIndex& parent) const {
  return parent.isValid() ? 0 : int(rows_.size());
}

int CanMonitorModel::columnCount(const QModelIndex& parent) const {
  return parent.isValid() ? 0 : ColumnCount;
}

QString CanMonitorModel::busName(int bus) const {
  return bus < int(bus_names_.size()) ? QString::fromStdString(bus_names_[std::size_t(bus)])
                                      : QStringLiteral("can%1").arg(bus);
}

QVariant CanMonitorModel::data(const QModelIndex& index, int role) const {
  if (!index.isValid() || index.row() < 0 || index.row() >= int(rows_.size())) return {};
  const device::TimedFrame& tf = frameAt(index.row());
  const device::CanFrame& f = tf.frame;
  if (role == Qt::TextAlignmentRole) {
    return index.column() == ColTime ? int(Qt::AlignRight | Qt::AlignVCenter)
                                     : int(Qt::AlignLeft | Qt::AlignVCenter);
  }
  if (role == Qt::ForegroundRole) {
    const canopen::Service s = canopen::classifyFrame(f).service;
    if (s == canopen::Service::Emcy || s == canopen::Service::Error)
      return QBrush(QColor(0xc0, 0x17, 0x1d));
    return {};
  }
  if (role != Qt::DisplayRole && role != Qt::ToolTipRole) return {};
  switch (index.column()) {
    case ColTime:
      return QString::number(tf.t - t0_, 'f', 6);
    case ColBus:
      return busName(tf.bus);
    case ColDir:
      return tf.tx ? QStringLiteral("tx") : QStringLiteral("rx");
    case ColId:
      if (f.error()) return QStringLiteral("ERR %1").arg(f.id, 8, 16, QLatin1Char('0')).toUpper();
      return f.extended() ? QStringLiteral("%1").arg(f.id, 8, 16, QLatin1Char('0')).toUpper()
                          : QStringLiteral("%1").arg(f.id, 3, 16, QLatin1Char('0')).toUpper();
    case ColService:
      return QString::fromLatin1(toString(serviceGroup(canopen::classifyFrame(f).service)));
    case ColMeaning: {
      char buf[160];
      const std::size_t n = canopen::decodeFrame(f, buf, sizeof(buf));
      return QString::fromUtf8(buf, qsizetype(n));
    }
    case ColData: {
      QString text;
      const std::size_t len = std::min<std::size_t>(f.len, f.data.size());
      text.reserve(int(len * 3));
      for (std::size_t i = 0; i < len; ++i) {
        if (i > 0) text += QLatin1Char(' ');
        text += QStringLiteral("%1").arg(f.data[i], 2, 16, QLatin1Char('0')).toUpper();
      }
      if ((f.flags & device::CanFrame::kRtr) != 0) text = QStringLiteral("remote request");
      if (f.fd()) text = QStringLiteral("[FD] ") + text;
      return text;
    }
    default:
      return {};
  }
}

QVariant CanMonitorModel::headerData(int section, Qt::Orientation orientation, int role) const {
  if (orientation != Qt::Horizontal || role != Qt::DisplayRole) return {};
  switch (section) {
    case ColTime:
      return QStringLiteral("Time [s]");
    case ColBus:
      return QStringLiteral("Bus");
    case ColDir:
      return QStringLiteral("Dir");
    case ColId:
      return QStringLiteral("ID (hex)");
    case ColService:
      return QStringLiteral("Service");
    case ColMeaning:
      return QStringLiteral("Meaning");
    case ColData:
      return QStringLiteral("Data (hex)");
    default:
      return {};
  }
}

}  // namespace hapticon::ui
