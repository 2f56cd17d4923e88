// SPDX-License-Identifier: MIT
#pragma once
// CanopenLink: the console's single reader of a connected CANopen master's view API
// (device::CanopenDevice::pollStatus and frameLog, both single-consumer lock-free exchanges
// written by the engine's worker). One link per EngineController (canopenLink() finds or makes
// it); the Device panel's drive table and the CAN monitor both listen to it, so neither takes
// the master's rings itself. A 20 Hz timer drains the frame log (up to the ring's capacity per
// tick) and reads the newest status snapshot every 4th tick (5 Hz), while the connected backend
// is "canopen".
//
// Threads: GUI thread only. The master's worker is never waited on: the snapshot is a triple
// buffer and the frame log an SPSC ring (canopen_device.hpp).

#include <QObject>
#include <QTimer>
#include <cstdint>
#include <string>
#include <vector>

#include "hapticon/device/can/can_channel.hpp"
#include "hapticon/device/canopen/canopen_device.hpp"

namespace hapticon::ui {

class EngineController;

class CanopenLink : public QObject {
  Q_OBJECT

 public:
  explicit CanopenLink(EngineController& controller, QObject* parent = nullptr);

  // The connected master, or nullptr (not connected, or another backend).
  device::CanopenDevice* device() const;
  bool active() const { return device() != nullptr; }
  // The newest snapshot (kept after a disconnect; hasStatus() false before the first one).
  const device::CanopenStatus& status() const { return status_; }
  bool hasStatus() const { return has_status_; }
  // Bus names of the mapping of the last connected master (e.g. "can0", "can1"), and their
  // endpoints ("unix:/tmp/hc0", or the interface itself).
  const std::vector<std::string>& busNames() const { return bus_names_; }
  const std::vector<std::string>& endpoints() const { return endpoints_; }
  // Frames the master's log ring could not take because this link lagged (since connect).
  std::uint64_t framesDropped() const;
  std::uint64_t framesReceived() const { return frames_received_; }

  // Drains the frame log and reads the status now (the timer does it at 20 Hz / 5 Hz).
  void poll(bool with_status = true);

 signals:
  // A batch of frames, oldest first (valid during the call only).
  void framesArrived(const std::vector<device::TimedFrame>& frames);
  void statusUpdated();
  // A CANopen master appeared (connect) or went away.
  void activeChanged(bool active);

 private:
  void onEngineChanged();

  EngineController& controller_;
  QTimer timer_;
  int ticks_ = 0;
  bool was_active_ = false;
  device::CanopenStatus status_{};
  bool has_status_ = false;
  std::vector<device::TimedFrame> batch_;
  std::vector<std::string> bus_names_;
  std::vector<std::string> endpoints_;
  std::uint64_t frames_received_ = 0;
  std::uint64_t dropped_at_disconnect_ = 0;
};

// The link of this controller (made on first use, a child of the controller).
CanopenLink& canopenLink(EngineController& controller);

}  // namespace hapticon::ui
