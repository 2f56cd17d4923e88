// SPDX-License-Identifier: MIT
// DriveEmulator's CiA 402 state machine: the transitions a controlword makes.

#include "canopen/drive_emulator_detail.hpp"
#include "hapticon/device/canopen/drive_emulator.hpp"

namespace hapticon::device {

using namespace canopen;
using namespace detail;

void DriveEmulator::applyControlword(Node& n, std::uint16_t cw) {
  const bool rising_reset = (cw & 0x80) != 0 && (n.last_cw & 0x80) == 0;
  n.last_cw = cw;
  n.controlword = cw;
  switch (n.state) {
    case DriveState::Fault:
      if (rising_reset) {
        n.state = DriveState::SwitchOnDisabled;
        n.error_register = 0;
      }
      return;
    case DriveState::FaultReactionActive:
    case DriveState::NotReadyToSwitchOn:
    case DriveState::Unknown:
      return;
    default:
      break;
  }
  if ((cw & 0x80) != 0) return;
  const bool disable_voltage = (cw & 0x02) == 0;
  const bool quick_stop = !disable_voltage && (cw & 0x04) == 0;
  const std::uint16_t low = cw & 0x0F;
  switch (n.state) {
    case DriveState::SwitchOnDisabled:
      if (!disable_voltage && !quick_stop && (low & 0x07) == 0x06)
        n.state = DriveState::ReadyToSwitchOn;
      break;
    case DriveState::ReadyToSwitchOn:
      if (disable_voltage || quick_stop) {
        n.state = DriveState::SwitchOnDisabled;
      } else if (low == 0x07 || low == 0x0F) {
        n.state = DriveState::SwitchedOn;
      }
      break;
    case DriveState::SwitchedOn:
      if (disable_voltage || quick_stop) {
        n.state = DriveState::SwitchOnDisabled;
      } else if (low == 0x06) {
        n.state = DriveState::ReadyToSwitchOn;
      } else if (low == 0x0F) {
        n.state = DriveState::OperationEnabled;
      }
      break;
    case DriveState::OperationEnabled:
      if (disable_voltage) {
        n.state = DriveState::SwitchOnDisabled;
      } else if (quick_stop) {
        n.state = DriveState::QuickStopActive;
      } else if (low == 0x06) {
        n.state = DriveState::ReadyToSwitchOn;
      } else if (low == 0x07) {
        n.state = DriveState::SwitchedOn;
      }
      break;
    case DriveState::QuickStopActive:
      if (disable_voltage) {
        n.state = DriveState::SwitchOnDisabled;
      } else if (!quick_stop && low == 0x0F) {
        n.state = DriveState::OperationEnabled;
      }
      break;
    default:
      break;
  }
}

}  // namespace hapticon::device
