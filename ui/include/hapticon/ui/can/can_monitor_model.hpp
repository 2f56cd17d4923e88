// SPDX-License-Identifier: MIT
#pragma once
// The CAN monitor's data: a bounded store of frames (the newest `capacity` kept, older ones
// evicted), the rows that pass the filter (a subset of the store, so the table never grows
// beyond the capacity), pause (frames arriving while paused wait in a bounded queue and are
// shown on resume), per-bus and per-service frame rates over the newest second of frame time,
// and candump log export / import (device::canopen's format functions). The decoded meaning of a
// row comes from device::canopen::decodeFrame, computed when the view asks for it.
//
// Threads: GUI thread only (frames come from CanopenLink::framesArrived).

#include <QAbstractTableModel>
#include <QString>
#include <array>
#include <cstdint>
#include <deque>
#include <string>
#include <vector>

#include "hapticon/device/can/can_channel.hpp"
#include "hapticon/device/canopen/canopen_protocol.hpp"

namespace hapticon::ui {

// The monitor's service groups (SDO requests and responses are one group).
enum class CanServiceGroup : std::uint8_t {
  Nmt,
  Sync,
  Emcy,
  Tpdo,
  Rpdo,
  Sdo,
  Heartbeat,
  Error,
  Other
};
inline constexpr int kCanServiceGroups = 9;
CanServiceGroup serviceGroup(device::canopen::Service s);
const char* toString(CanServiceGroup g);  // "NMT", "SYNC", ..., "heartbeat", "error", "other"

struct CanFrameFilter {
  static constexpr std::uint32_t kAllGroups = (1u << kCanServiceGroups) - 1u;
  // -1: any node; 0: the broadcasts NMT and SYNC; 1..127: that node's frames and the NMT
  // commands naming it or every node.
  int node = -1;
  std::uint32_t groups = kAllGroups;  // bit (1 << CanServiceGroup)
  bool matches(const device::TimedFrame& f) const;
  void setGroup(CanServiceGroup g, bool on);
  bool hasGroup(CanServiceGroup g) const;
};

// Frame rates [frames/s] per bus and service group over the newest `window` seconds of frame
// time (over the span seen when it is shorter). Incremental: O(1) per frame.
class CanRateMeter {
 public:
  explicit CanRateMeter(double window_s = 1.0) : window_(window_s) {}
  void add(const device::TimedFrame& f);
  void clear();
  int busCount() const { return int(counts_.size()); }
  double rate(int bus, CanServiceGroup g) const;
  double busRate(int bus) const;  // every group
  double span() const;            // seconds of frame time the rates are over

 private:
  struct Entry {
    double t;
    std::uint8_t bus;
    std::uint8_t group;
  };
  double window_;
  std::deque<Entry> entries_;
  std::vector<std::array<std::uint32_t, kCanServiceGroups>> counts_;
  double newest_ = 0.0;
  double oldest_seen_ = 0.0;
};

class CanMonitorModel : public QAbstractTableModel {
  Q_OBJECT

 public:
  enum Column { ColTime, ColBus, ColDir, ColId, ColService, ColMeaning, ColData, ColumnCount };
  static constexpr std::size_t kDefaultCapacity = 50000;

  explicit CanMonitorModel(std::size_t capacity = kDefaultCapacity, QObject* parent = nullptr);

  // Live frames (oldest first). While paused they wait (at most `capacity`, older ones dropped).
  void append(const std::vector<device::TimedFrame>& frames);
  void setPaused(bool paused);
  bool paused() const { return paused_; }
  std::size_t pendingCount() const { return pending_.size(); }
  std::uint64_t pendingDropped() const { return pending_dropped_; }

  void setFilter(const CanFrameFilter& filter);
  const CanFrameFilter& filter() const { return filter_; }
  // Forgets every frame (and the rates); the time origin restarts at the next frame.
  void clear();
  // Names of the buses (index = TimedFrame::bus), used in the Bus column and the export.
  void setBusNames(std::vector<std::string> names);
  const std::vector<std::string>& busNames() const { return bus_names_; }

  // The frames shown (passing the filter), oldest first, and their candump log.
  std::vector<device::TimedFrame> shownFrames() const;
  std::string exportCandump() const;
  // Replaces the content by a candump log (offline view; bus names from the log). On a
  // malformed log returns the error naming the line and column and changes nothing.
  QString importCandump(const std::string& text);

  std::size_t capacity() const { return capacity_; }
  std::size_t keptCount() const { return std::size_t(end_seq_ - first_seq_); }
  std::uint64_t evicted() const { return first_seq_; }
  const device::TimedFrame& frameAt(int row) const;
  double timeOrigin() const { return t0_; }
  const CanRateMeter& rates() const { return rates_; }

  int rowCount(const QModelIndex& parent = QModelIndex()) const override;
  int columnCount(const QModelIndex& parent = QModelIndex()) const override;
  QVariant data(const QModelIndex& index, int role = Qt::DisplayRole) const override;
  QVariant headerData(int section, Qt::Orientation orientation,
                      int role = Qt::DisplayRole) const override;

 signals:
  void framesAdded();

 private:
  void store(const device::TimedFrame* frames, std::size_t n);
  const device::TimedFrame& slot(std::uint64_t seq) const { return ring_[seq % capacity_]; }
  void rebuildRows();
  QString busName(int bus) const;

  std::size_t capacity_;
  std::vector<device::TimedFrame> ring_;
  std::uint64_t first_seq_ = 0;  // oldest kept
  std::uint64_t end_seq_ = 0;    // one past the newest
  std::deque<std::uint64_t> rows_;
  CanFrameFilter filter_;
  bool paused_ = false;
  std::deque<device::TimedFrame> pending_;
  std::uint64_t pending_dropped_ = 0;
  std::vector<std::string> bus_names_;
  bool have_t0_ = false;
  double t0_ = 0.0;
  CanRateMeter rates_;
};

}  // namespace hapticon::ui
