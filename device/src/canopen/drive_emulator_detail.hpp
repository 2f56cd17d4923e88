// SPDX-License-Identifier: MIT
#pragma once
// Private to DriveEmulator's sources (drive_emulator*.cpp): a PDO's configuration and the
// per-node and per-bus state of the emulated drives.
//
// Threads: as DriveEmulator (drive_emulator.hpp): Node and Bus are touched under the emulator's
// mutex only.

#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "canopen/clock_detail.hpp"
#include "hapticon/device/can/can_channel.hpp"
#include "hapticon/device/canopen/can_mapping.hpp"
#include "hapticon/device/canopen/canopen_protocol.hpp"
#include "hapticon/device/canopen/drive_emulator.hpp"

namespace hapticon::device {

namespace detail {

struct PdoConfig {
  std::uint32_t cob_id = canopen::kCobIdInvalid;
  std::uint8_t type = 255;
  std::uint8_t count = 0;
  std::array<std::uint32_t, 8> entries{};
  bool valid() const { return (cob_id & canopen::kCobIdInvalid) == 0; }
};

}  // namespace detail

struct DriveEmulator::Node {
  DriveMapping drive;
  canopen::NmtState nmt = canopen::NmtState::BootUp;
  canopen::DriveState state = canopen::DriveState::SwitchOnDisabled;
  std::uint16_t controlword = 0;
  std::uint16_t last_cw = 0;
  std::int8_t mode = 0;
  std::int16_t target = 0;          // 0x6071 [per-mille]
  std::int16_t latched = 0;         // applied to the plant over the current step
  std::uint16_t max_torque = 3000;  // 0x6072 [per-mille]
  std::uint32_t cycle_us = 0;       // 0x1006
  std::uint16_t heartbeat_ms = 0;   // 0x1017
  std::uint8_t error_register = 0;
  std::uint8_t cycle_value = 1;
  std::int8_t cycle_index = -3;
  std::array<detail::PdoConfig, 4> tpdo;
  std::array<detail::PdoConfig, 4> rpdo;
  bool pending_rpdo = false;
  std::array<std::array<std::uint8_t, 64>, 4> pending_data{};
  std::array<std::uint8_t, 4> pending_len{};
  std::array<bool, 4> pending_has{};
  std::array<std::array<std::uint8_t, 64>, 4> last_event_tpdo{};
  std::array<int, 4> last_event_len{};
  double last_heartbeat = 0.0;  // [s] emulator time
  bool heartbeat_stopped = false;
  int drop_tpdos = 0;
  int corrupt_tpdos = 0;
  std::int32_t position = 0;  // at the current round
  std::int32_t velocity = 0;
};

struct DriveEmulator::Bus {
  std::size_t index = 0;
  std::unique_ptr<CanChannel> channel;
  std::vector<Node> nodes;
  std::uint64_t syncs = 0;
  bool bus_off = false;
  bool powered = false;       // attached once (EmulatorOptions::persist)
  bool lost_handled = false;  // the current channel's close was handled
};

}  // namespace hapticon::device
