// SPDX-License-Identifier: MIT
#pragma once
// The CAN mapping of a device description (DeviceModel::can.json, the "can" section): which
// buses exist, which drive (CANopen node) serves which joint, the encoder and torque scaling,
// and the PDO layout; plus the bus-load calculator. Schema (docs/canopen-mapping.md):
//
//   "can": {
//     "load_limit_percent": 80,          // refuse a bus whose worst-case load exceeds this [%]
//     "heartbeat_producer_ms": 10,       // 0x1017 written to every drive [ms]
//     "heartbeat_timeout_ms": 50,        // consumer timeout in the master [ms] (> producer)
//     "sdo_timeout_ms": 100,             // expedited SDO reply timeout [ms]
//     "pdos": {
//       "tpdo": [{"number": 1, "transmission": "sync", "objects": ["position_actual",
//       "statusword"]}], "rpdo": [{"number": 1, "transmission": "sync", "objects":
//       ["target_torque", "controlword"]}]
//     },
//     "buses": [
//       {"interface": "can0", "bitrate": 1000000, "data_bitrate": 0,
//        "drives": [{"joint": 1, "node_id": 1, "increments_per_revolution": 524288,
//                    "zero_offset": 0, "direction": 1, "rated_torque": 1.0}]}
//     ]
//   }
// joint is 1-based (q1..q7, 7 = gripper); every joint appears exactly once. data_bitrate > 0
// makes the bus CAN FD (PDOs sent as FD frames with bit-rate switch). Objects: TPDO
// position_actual (0x6064 INT32), statusword (0x6041), torque_actual (0x6077 INT16),
// velocity_actual (0x606C INT32); RPDO target_torque (0x6071 INT16), controlword (0x6040).
// transmission "sync" (every SYNC) or "event" (TPDO: sent when a mapped value changes; RPDO: sent
// by the master when its content changes).
//
// Threads: pure data and functions; no shared state.

#include <cstdint>
#include <string>
#include <vector>

#include "hapticon/core/model/device_model.hpp"

namespace hapticon::device {

enum class PdoObject : std::uint8_t {
  PositionActual,
  Statusword,
  TorqueActual,
  VelocityActual,
  TargetTorque,
  Controlword,
};
const char* toString(PdoObject o);       // "position_actual", ...
std::uint16_t objectIndex(PdoObject o);  // 0x6064, ...
int objectBits(PdoObject o);             // 32 or 16
bool isTpdoObject(PdoObject o);

struct PdoSpec {
  int number = 1;    // 1..4 (TPDOn / RPDOn)
  bool sync = true;  // false: event-driven
  std::vector<PdoObject> objects;
  int bytes() const;  // payload [bytes]
};

struct DriveMapping {
  int joint = 0;                                    // 0-based joint index (the file's joint - 1)
  int node_id = 1;                                  // 1..127
  std::int64_t increments_per_revolution = 524288;  // position actual 0x6064 per 2*pi rad
  std::int64_t zero_offset = 0;                     // increments at q = 0
  int direction = 1;                                // +1 or -1 (joint sign vs drive sign)
  double rated_torque = 1.0;                        // 0x6076 [N·m]; 0x6071/0x6077 per-mille of it

  // Position [rad] from increments, and back (rounded to the nearest increment, saturated).
  double toRadians(std::int32_t inc) const;
  std::int32_t toIncrements(double q) const;
  // Torque [N·m] to per-mille of rated torque (rounded, saturated to INT16), and back.
  std::int16_t toPermille(double tau) const;
  double fromPermille(std::int16_t pm) const;
};

struct BusMapping {
  std::string interface_name = "can0";  // SocketCAN interface or unix:PATH
  int bitrate = 1000000;                // nominal [bit/s]
  int data_bitrate = 0;                 // CAN FD data phase [bit/s]; 0 = classic CAN
  std::vector<DriveMapping> drives;
  bool fd() const { return data_bitrate > 0; }
};

struct CanopenMapping {
  std::vector<BusMapping> buses;
  std::vector<PdoSpec> tpdos;
  std::vector<PdoSpec> rpdos;
  int heartbeat_producer_ms = 10;
  int heartbeat_timeout_ms = 50;
  int sdo_timeout_ms = 100;
  double load_limit = 0.80;  // worst-case load fraction above which connect is refused

  int driveCount() const;
};

// Parses and validates the "can" section text. Throws core::DeviceModelError naming `origin`,
// the field as a JSON pointer under /can (e.g. "/can/buses/1/drives/0/node_id") and what was
// expected.
CanopenMapping parseCanMapping(const std::string& json_text, const std::string& origin);
// The mapping of a description; throws core::DeviceModelError when it has no "can" section.
CanopenMapping canMappingOf(const core::DeviceModel& model);
// Serialises back to the JSON text of the "can" section (round-trips through parseCanMapping).
std::string canMappingToJson(const CanopenMapping& mapping);

// Frame timing. Classic CAN with 11-bit ids: 47 + 8n bits unstuffed, at most 55 + 10n with
// worst-case bit stuffing (n data bytes). CAN FD (11-bit id, bit-rate switch): 30 nominal bits
// (17 arbitration + 13 from the CRC delimiter to the end of the interframe space) plus 26 + 8n
// data-phase bits for n <= 16 (CRC-17; 30 + 8n with CRC-21 above); worst case adds the dynamic
// stuff bits floor(16/4) = 4 nominal and floor((5 + 8n)/4) data-phase, and the fixed stuff bits
// of the CRC field (6 with CRC-17, 7 with CRC-21).
struct FrameTime {
  double unstuffed_s = 0.0;  // [s]
  double worst_s = 0.0;      // [s]
};
FrameTime classicFrameTime(int bytes, double bitrate);
FrameTime fdFrameTime(int bytes, double nominal_bitrate, double data_bitrate);

struct BusLoad {
  int bus = 0;
  std::string interface_name;
  int drives = 0;
  int frames_per_cycle = 0;             // SYNC + sync TPDOs + sync RPDOs
  double cycle_time_unstuffed_s = 0.0;  // bus time used per cycle [s]
  double cycle_time_worst_s = 0.0;
  double load_unstuffed = 0.0;  // fraction of the bus (1.0 = 100 %)
  double load_worst = 0.0;
  bool fd = false;
  bool over_limit = false;  // load_worst > limit
};
// Load per bus for the loop rate rate_hz [Hz] (SYNC as a classic frame, PDOs as FD frames on FD
// buses). Event-driven PDOs, heartbeats and EMCY are not cyclic and not counted.
std::vector<BusLoad> computeBusLoad(const CanopenMapping& mapping, double rate_hz);
// nullptr-like check: empty when every bus fits, else a message naming the first bus over the
// limit with its figure, e.g. "bus 0 (can0): worst-case load 131.5 % at 1000 Hz exceeds the
// limit 80 % (unstuffed 109.1 %); split the drives over more buses, use CAN FD or lower the rate".
std::string checkBusLoad(const CanopenMapping& mapping, double rate_hz);

}  // namespace hapticon::device
