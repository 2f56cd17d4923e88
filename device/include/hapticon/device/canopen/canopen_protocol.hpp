// SPDX-License-Identifier: MIT
#pragma once
// The CANopen (CiA 301) and CiA 402 subset Hapticon speaks (docs: docs/canopen.md):
// identifiers, texts for EMCY error codes and SDO abort codes, CiA 402 state decoding, a frame
// decoder that gives a human meaning for the CAN monitor, and the candump log format.
//
// Threads: everything here is a pure function or constant, callable from any thread. The
// decode*/describe* functions that return `const char*` return string literals; decodeFrame()
// writes into a caller's fixed buffer and never allocates (usable on the real-time path).

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "hapticon/device/can/can_channel.hpp"

namespace hapticon::device::canopen {

// Function codes (COB-ID = function + node id; NMT and SYNC are broadcasts).
inline constexpr std::uint32_t kNmt = 0x000;
inline constexpr std::uint32_t kSync = 0x080;
inline constexpr std::uint32_t kEmcy = 0x080;
inline constexpr std::uint32_t kTpdo1 = 0x180;
inline constexpr std::uint32_t kRpdo1 = 0x200;
inline constexpr std::uint32_t kSdoTx = 0x580;  // server -> client (response)
inline constexpr std::uint32_t kSdoRx = 0x600;  // client -> server (request)
inline constexpr std::uint32_t kHeartbeat = 0x700;
inline constexpr std::uint32_t tpdoCobId(int n, int node) {
  return kTpdo1 + 0x100u * static_cast<std::uint32_t>(n - 1) + static_cast<std::uint32_t>(node);
}
inline constexpr std::uint32_t rpdoCobId(int n, int node) {
  return kRpdo1 + 0x100u * static_cast<std::uint32_t>(n - 1) + static_cast<std::uint32_t>(node);
}

// NMT commands (byte 0 of an NMT frame).
enum class NmtCommand : std::uint8_t {
  Start = 0x01,
  Stop = 0x02,
  PreOperational = 0x80,
  ResetNode = 0x81,
  ResetCommunication = 0x82,
};
// NMT states (heartbeat byte 0).
enum class NmtState : std::uint8_t {
  BootUp = 0x00,
  Stopped = 0x04,
  Operational = 0x05,
  PreOperational = 0x7F,
  Unknown = 0xFF,  // nothing heard yet
};
const char* toString(NmtState s);
const char* toString(NmtCommand c);

// SDO abort codes used by the master and the emulator.
inline constexpr std::uint32_t kAbortToggle = 0x05030000;
inline constexpr std::uint32_t kAbortTimeout = 0x05040000;
inline constexpr std::uint32_t kAbortCommand = 0x05040001;
inline constexpr std::uint32_t kAbortWriteOnly = 0x06010001;
inline constexpr std::uint32_t kAbortReadOnly = 0x06010002;
inline constexpr std::uint32_t kAbortNoObject = 0x06020000;
inline constexpr std::uint32_t kAbortNotMappable = 0x06040041;
inline constexpr std::uint32_t kAbortPdoLength = 0x06040042;
inline constexpr std::uint32_t kAbortLength = 0x06070010;
inline constexpr std::uint32_t kAbortNoSub = 0x06090011;
inline constexpr std::uint32_t kAbortRange = 0x06090030;
inline constexpr std::uint32_t kAbortGeneral = 0x08000000;
inline constexpr std::uint32_t kAbortState = 0x08000022;
// Text of an SDO abort code (CiA 301), "unknown abort code" otherwise.
const char* sdoAbortText(std::uint32_t code);

// EMCY error codes.
inline constexpr std::uint16_t kEmcyNoError = 0x0000;
inline constexpr std::uint16_t kEmcyCanOverrun = 0x8110;
inline constexpr std::uint16_t kEmcyErrorPassive = 0x8120;
inline constexpr std::uint16_t kEmcyHeartbeat = 0x8130;
inline constexpr std::uint16_t kEmcyBusOffRecovered = 0x8140;
inline constexpr std::uint16_t kEmcyPdoLength = 0x8210;
inline constexpr std::uint16_t kEmcyPdoLengthExceeded = 0x8220;
inline constexpr std::uint16_t kEmcyRpdoTimeout = 0x8250;
// Text of an EMCY error code, by exact code, then by class (0x2xxx current, 0x3xxx voltage,
// 0x4xxx temperature, 0x5xxx hardware, 0xFFxx vendor).
const char* emcyText(std::uint16_t code);

// CiA 402 drive states (statusword 0x6041).
enum class DriveState : std::uint8_t {
  NotReadyToSwitchOn,
  SwitchOnDisabled,
  ReadyToSwitchOn,
  SwitchedOn,
  OperationEnabled,
  QuickStopActive,
  FaultReactionActive,
  Fault,
  Unknown,
};
DriveState decodeStatusword(std::uint16_t sw);
// The statusword a drive in state s reports (the canonical bits of canopen.md's table, plus
// bit 9 "remote").
std::uint16_t statuswordFor(DriveState s);
const char* toString(DriveState s);

// Controlword 0x6040 commands.
inline constexpr std::uint16_t kCwDisableVoltage = 0x0000;
inline constexpr std::uint16_t kCwQuickStop = 0x0002;
inline constexpr std::uint16_t kCwShutdown = 0x0006;
inline constexpr std::uint16_t kCwSwitchOn = 0x0007;
inline constexpr std::uint16_t kCwEnableOperation = 0x000F;
inline constexpr std::uint16_t kCwFaultReset = 0x0080;
// The command a controlword encodes (per CiA 402's transition table), e.g. "enable operation".
const char* controlwordText(std::uint16_t cw);

// Object indices.
inline constexpr std::uint16_t kObjDeviceType = 0x1000;
inline constexpr std::uint16_t kObjErrorRegister = 0x1001;
inline constexpr std::uint16_t kObjCycle = 0x1006;
inline constexpr std::uint16_t kObjConsumerHb = 0x1016;
inline constexpr std::uint16_t kObjProducerHb = 0x1017;
inline constexpr std::uint16_t kObjSyncOverflow = 0x1019;
inline constexpr std::uint16_t kObjRpdoComm = 0x1400;
inline constexpr std::uint16_t kObjRpdoMap = 0x1600;
inline constexpr std::uint16_t kObjTpdoComm = 0x1800;
inline constexpr std::uint16_t kObjTpdoMap = 0x1A00;
inline constexpr std::uint16_t kObjControlword = 0x6040;
inline constexpr std::uint16_t kObjStatusword = 0x6041;
inline constexpr std::uint16_t kObjModes = 0x6060;
inline constexpr std::uint16_t kObjModesDisplay = 0x6061;
inline constexpr std::uint16_t kObjPositionActual = 0x6064;
inline constexpr std::uint16_t kObjVelocityActual = 0x606C;
inline constexpr std::uint16_t kObjTargetTorque = 0x6071;
inline constexpr std::uint16_t kObjMaxTorque = 0x6072;
inline constexpr std::uint16_t kObjRatedTorque = 0x6076;
inline constexpr std::uint16_t kObjTorqueActual = 0x6077;
inline constexpr std::uint16_t kObjPositionEncoderResolution = 0x608F;
inline constexpr std::uint16_t kObjCycleTime = 0x60C2;
inline constexpr std::uint8_t kModeCst = 10;
inline constexpr std::uint32_t kCobIdInvalid = 0x80000000u;
// A PDO mapping entry index<<16 | sub<<8 | bits.
inline constexpr std::uint32_t mappingEntry(std::uint16_t index, std::uint8_t sub,
                                            std::uint8_t bits) {
  return (static_cast<std::uint32_t>(index) << 16) | (static_cast<std::uint32_t>(sub) << 8) | bits;
}

// SDO command bytes.
inline constexpr std::uint8_t kSdoUploadRequest = 0x40;
inline constexpr std::uint8_t kSdoDownloadReply = 0x60;
inline constexpr std::uint8_t kSdoAbort = 0x80;
std::uint8_t sdoDownloadCommand(int bytes);     // 1..4 -> 0x2F/0x2B/0x27/0x23
std::uint8_t sdoUploadReplyCommand(int bytes);  // 1..4 -> 0x4F/0x4B/0x47/0x43
// Bytes of an expedited transfer given its command byte (size indicated), 0 if not expedited.
int sdoExpeditedSize(std::uint8_t command);

// Little-endian helpers (no bounds checks: the caller checks len).
inline std::uint16_t le16(const std::uint8_t* p) {
  return static_cast<std::uint16_t>(p[0] | (p[1] << 8));
}
inline std::uint32_t le32(const std::uint8_t* p) {
  return static_cast<std::uint32_t>(p[0]) | (static_cast<std::uint32_t>(p[1]) << 8) |
         (static_cast<std::uint32_t>(p[2]) << 16) | (static_cast<std::uint32_t>(p[3]) << 24);
}
inline void put16(std::uint8_t* p, std::uint16_t v) {
  p[0] = static_cast<std::uint8_t>(v);
  p[1] = static_cast<std::uint8_t>(v >> 8);
}
inline void put32(std::uint8_t* p, std::uint32_t v) {
  for (int i = 0; i < 4; ++i)
    p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}

// Service class of a frame, for the monitor's filter.
enum class Service : std::uint8_t {
  Nmt,
  Sync,
  Emcy,
  Tpdo,
  Rpdo,
  SdoRequest,
  SdoResponse,
  Heartbeat,
  Error,  // SocketCAN error frame
  Other,
};
const char* toString(Service s);
struct FrameClass {
  Service service = Service::Other;
  int node = 0;        // 1..127, 0 for broadcasts
  int pdo_number = 0;  // 1..4 for PDOs
};
FrameClass classifyFrame(const CanFrame& f);

// Human meaning of a frame, e.g. "SDO write node 3 0x6060:00 = 10 (4 bytes)", "EMCY node 2
// 0x4310 temperature: drive excess temperature, register 0x08", "heartbeat node 5
// operational". Knows the standard PDO layout (TPDO1: position actual INT32 + statusword;
// RPDO1: target torque INT16 + controlword) when no layout is given. Never allocates; the text is
// cut to the buffer. Returns the number of characters written (without the NUL).
std::size_t decodeFrame(const CanFrame& f, char* out, std::size_t size);
std::string decodeFrame(const CanFrame& f);  // convenience (allocates)

// candump log format: "(1700000000.123456) can0 123#DEADBEEF", FD frames "can0 123##1DEADBEEF"
// (the flags nibble after ##), remote frames "123#R", error frames with CAN_ERR_FLAG in the
// 8-digit id. formatCandump writes one line without a newline.
std::string formatCandump(const TimedFrame& f, const std::string& interface_name);
struct CandumpRecord {
  TimedFrame frame;
  std::string interface_name;
};
// Parses one line; throws CanError naming the line number, the column and what was expected.
CandumpRecord parseCandumpLine(const std::string& line, std::size_t line_number = 1);
// Writes / reads a whole log. interface_names[bus] names each bus (bus index when missing:
// "can<bus>"). Reading maps interface names to bus indices in order of first appearance, unless
// they are in interface_names.
std::string exportCandump(const std::vector<TimedFrame>& frames,
                          const std::vector<std::string>& interface_names);
std::vector<TimedFrame> importCandump(const std::string& text,
                                      std::vector<std::string>& interface_names);

}  // namespace hapticon::device::canopen
