// SPDX-License-Identifier: MIT
// DriveEmulator's fault injection (tests and hapticon-devsim flags).

#include <algorithm>

#include "canopen/drive_emulator_detail.hpp"
#include "hapticon/device/canopen/drive_emulator.hpp"

namespace hapticon::device {

using namespace canopen;
using namespace detail;

void DriveEmulator::setHeartbeatStopped(int joint, bool stopped) {
  std::lock_guard lock(mutex_);
  if (Node* n = findNode(joint)) n->heartbeat_stopped = stopped;
}

void DriveEmulator::raiseEmcy(int joint, std::uint16_t code, bool enter_fault) {
  std::lock_guard lock(mutex_);
  for (auto& b : buses_) {
    for (Node& n : b->nodes) {
      if (n.drive.joint != joint) continue;
      n.error_register |= 0x01;
      if ((code >> 12) == 0x4) n.error_register |= 0x08;
      if (enter_fault) n.state = DriveState::FaultReactionActive;
      CanFrame f = makeFrame(kEmcy + static_cast<std::uint32_t>(n.drive.node_id),
                             {static_cast<std::uint8_t>(code), static_cast<std::uint8_t>(code >> 8),
                              n.error_register, 0, 0, 0, 0, 0});
      transmit(*b, f);
    }
  }
}

void DriveEmulator::setBusOff(int bus, bool off) {
  std::lock_guard lock(mutex_);
  if (bus < 0 || static_cast<std::size_t>(bus) >= buses_.size()) return;
  Bus& b = *buses_[static_cast<std::size_t>(bus)];
  if (!b.channel) return;
  if (off && !b.bus_off) {
    CanFrame err;
    err.flags = CanFrame::kError;
    err.id = 0x040;  // CAN_ERR_BUSOFF
    err.len = 8;
    b.channel->send(err);
    b.bus_off = true;
    // Its drives lose the RPDOs: they stop applying torque (RPDO timeout reaction).
    for (Node& n : b.nodes) {
      n.target = 0;
      n.latched = 0;
      n.pending_has.fill(false);
    }
  } else if (!off && b.bus_off) {
    b.bus_off = false;
    CanFrame err;
    err.flags = CanFrame::kError;
    err.id = 0x100;  // CAN_ERR_RESTARTED
    err.len = 8;
    b.channel->send(err);
  }
}

void DriveEmulator::leaveOperationEnabled(int joint) {
  std::lock_guard lock(mutex_);
  if (Node* n = findNode(joint)) n->state = DriveState::SwitchOnDisabled;
}

void DriveEmulator::dropTpdos(int joint, int count) {
  std::lock_guard lock(mutex_);
  if (Node* n = findNode(joint)) n->drop_tpdos = count;
}

void DriveEmulator::corruptTpdoLength(int joint, int count) {
  std::lock_guard lock(mutex_);
  if (Node* n = findNode(joint)) n->corrupt_tpdos = count;
}

void DriveEmulator::setDropFraction(double fraction) {
  std::lock_guard lock(mutex_);
  options_.drop_fraction = std::clamp(fraction, 0.0, 1.0);
}

void DriveEmulator::setDelay(double seconds) {
  std::lock_guard lock(mutex_);
  options_.delay_s = std::clamp(seconds, 0.0, 10.0);
}

}  // namespace hapticon::device
