// SPDX-License-Identifier: MIT
#pragma once
// Private to CanopenDevice's sources (canopen_device*.cpp): the per-drive and per-bus state of
// the master, the set-up error and the latched fault reasons.
//
// Threads: as CanopenDevice (canopen_device.hpp): Node and Bus are touched by the thread that
// runs the DeviceIo methods only.

#include <array>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "canopen/clock_detail.hpp"
#include "hapticon/device/can/can_channel.hpp"
#include "hapticon/device/canopen/can_mapping.hpp"
#include "hapticon/device/canopen/canopen_device.hpp"
#include "hapticon/device/canopen/canopen_protocol.hpp"

namespace hapticon::device {

namespace detail {

// A set-up failure: a category (a literal, the IoResult reason) and the full text.
class SetupError : public std::runtime_error {
 public:
  SetupError(const char* category, const std::string& text)
      : std::runtime_error(text), category_(category) {}
  const char* category() const { return category_; }

 private:
  const char* category_;
};

// Latched fault reasons. Arrays, not pointers to literals: latch() tells them apart by address,
// and an inline array has one address in every source.
inline constexpr char kReasonMissing[] =
    "canopen: TPDO missing (a drive did not answer more SYNCs in a row than tolerated)";
// Not latched: a missed SYNC within the tolerance (read() returns NoData with it).
inline constexpr char kReasonLate[] = "canopen: TPDO late (a drive missed the SYNC's wait budget)";
inline constexpr char kReasonLength[] = "canopen: TPDO of the wrong length";
inline constexpr char kReasonHeartbeat[] = "canopen: heartbeat lost";
inline constexpr char kReasonEmcy[] = "canopen: EMCY from a drive";
inline constexpr char kReasonBusOff[] = "canopen: bus-off";
inline constexpr char kReasonLeftEnabled[] = "canopen: a drive left Operation enabled";
inline constexpr char kReasonNotOperational[] = "canopen: a node left NMT operational";
inline constexpr char kReasonLost[] = "canopen: connection to the bus lost";
inline constexpr char kReasonEnableTimeout[] = "canopen: a drive did not reach Operation enabled";
inline constexpr char kReasonQuickStop[] = "canopen: quick stop";

}  // namespace detail

struct CanopenDevice::Node {
  DriveMapping drive;
  int bus = 0;
  canopen::NmtState nmt = canopen::NmtState::Unknown;
  canopen::DriveState state = canopen::DriveState::Unknown;
  std::uint16_t statusword = 0;
  std::uint16_t controlword = canopen::kCwShutdown;
  std::uint16_t last_sent_cw = 0;
  std::int32_t position = 0;
  std::int16_t torque_actual = 0;
  std::int32_t velocity = 0;
  bool has_torque_actual = false;
  std::int16_t target = 0;
  double torque_cmd = 0.0;
  std::uint8_t received = 0;  // bit per sync TPDO received this cycle
  std::uint8_t expected = 0;  // bits of the sync TPDOs
  bool length_error = false;
  int silent_cycles = 0;
  std::uint64_t missed = 0;
  std::uint64_t late = 0;  // missed SYNCs answered before the next one
  int missed_run = 0;      // consecutive missed SYNCs
  int longest_gap = 0;
  double last_heartbeat = 0.0;
  bool heartbeat_seen = false;
  bool was_enabled = false;
  bool boot_seen = false;
  std::uint16_t emcy_code = 0;
  std::uint8_t emcy_register = 0;
  std::uint64_t emcy_count = 0;
  bool emcy_pending = false;
  // SDO client (set-up only).
  bool sdo_waiting = false;
  bool sdo_done = false;
  CanFrame sdo_reply;
  // Event RPDO content last sent.
  std::array<std::array<std::uint8_t, 8>, 4> last_event{};
  std::array<bool, 4> event_sent{};
};

struct CanopenDevice::Bus {
  std::size_t index = 0;
  std::string spec;
  bool fd = false;
  std::unique_ptr<CanChannel> channel;
  std::vector<Node> nodes;
  std::array<std::int16_t, 128> node_of{};  // node id -> index in nodes, -1 none
  bool bus_off = false;
};

}  // namespace hapticon::device
