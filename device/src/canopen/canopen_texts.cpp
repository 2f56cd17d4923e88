// SPDX-License-Identifier: MIT
// Texts of the CANopen subset (canopen_protocol.hpp): NMT states and commands, SDO abort codes,
// EMCY error codes, CiA 402 states and controlword commands, service classes. All literals.

#include <cstdint>

#include "hapticon/device/canopen/canopen_protocol.hpp"

namespace hapticon::device::canopen {

const char* toString(NmtState s) {
  switch (s) {
    case NmtState::BootUp:
      return "boot-up";
    case NmtState::Stopped:
      return "stopped";
    case NmtState::Operational:
      return "operational";
    case NmtState::PreOperational:
      return "pre-operational";
    case NmtState::Unknown:
      return "unknown";
  }
  return "invalid";
}

const char* toString(NmtCommand c) {
  switch (c) {
    case NmtCommand::Start:
      return "start";
    case NmtCommand::Stop:
      return "stop";
    case NmtCommand::PreOperational:
      return "enter pre-operational";
    case NmtCommand::ResetNode:
      return "reset node";
    case NmtCommand::ResetCommunication:
      return "reset communication";
  }
  return "unknown command";
}

const char* sdoAbortText(std::uint32_t code) {
  switch (code) {
    case 0x05030000:
      return "toggle bit not alternated";
    case 0x05040000:
      return "SDO protocol timed out";
    case 0x05040001:
      return "client/server command specifier not valid or unknown";
    case 0x05040005:
      return "out of memory";
    case 0x06010000:
      return "unsupported access to an object";
    case 0x06010001:
      return "attempt to read a write-only object";
    case 0x06010002:
      return "attempt to write a read-only object";
    case 0x06020000:
      return "object does not exist in the object dictionary";
    case 0x06040041:
      return "object cannot be mapped to the PDO";
    case 0x06040042:
      return "number and length of mapped objects would exceed the PDO length";
    case 0x06040043:
      return "general parameter incompatibility";
    case 0x06060000:
      return "access failed due to a hardware error";
    case 0x06070010:
      return "data type does not match, length of service parameter does not match";
    case 0x06070012:
      return "data type does not match, length of service parameter too high";
    case 0x06070013:
      return "data type does not match, length of service parameter too low";
    case 0x06090011:
      return "sub-index does not exist";
    case 0x06090030:
      return "invalid value for parameter (value range exceeded)";
    case 0x06090031:
      return "value of parameter written too high";
    case 0x06090032:
      return "value of parameter written too low";
    case 0x08000000:
      return "general error";
    case 0x08000020:
      return "data cannot be transferred or stored to the application";
    case 0x08000021:
      return "data cannot be transferred because of local control";
    case 0x08000022:
      return "data cannot be transferred or stored in the present device state";
    default:
      return "unknown abort code";
  }
}

const char* emcyText(std::uint16_t code) {
  switch (code) {
    case 0x0000:
      return "error reset or no error";
    case 0x1000:
      return "generic error";
    case 0x2310:
      return "current: continuous over-current";
    case 0x2320:
      return "current: short circuit or earth leakage";
    case 0x3210:
      return "voltage: DC link over-voltage";
    case 0x3220:
      return "voltage: DC link under-voltage";
    case 0x4210:
      return "temperature: device excess temperature";
    case 0x4310:
      return "temperature: drive excess temperature";
    case 0x5000:
      return "device hardware";
    case 0x8110:
      return "CAN overrun (objects lost)";
    case 0x8120:
      return "CAN in error passive mode";
    case 0x8130:
      return "life guard error or heartbeat error";
    case 0x8140:
      return "recovered from bus-off";
    case 0x8210:
      return "PDO not processed due to length error";
    case 0x8220:
      return "PDO length exceeded";
    case 0x8250:
      return "RPDO timeout";
    default:
      break;
  }
  if ((code & 0xFF00) == 0xFF00) return "vendor-specific error";
  switch (code >> 12) {
    case 0x1:
      return "generic error";
    case 0x2:
      return "current";
    case 0x3:
      return "voltage";
    case 0x4:
      return "temperature";
    case 0x5:
      return "device hardware";
    case 0x6:
      return "device software";
    case 0x7:
      return "additional modules";
    case 0x8:
      return "monitoring (communication or control)";
    case 0x9:
      return "external error";
    case 0xF:
      return "additional functions";
    default:
      return "unknown error code";
  }
}

const char* toString(DriveState s) {
  switch (s) {
    case DriveState::NotReadyToSwitchOn:
      return "not ready to switch on";
    case DriveState::SwitchOnDisabled:
      return "switch on disabled";
    case DriveState::ReadyToSwitchOn:
      return "ready to switch on";
    case DriveState::SwitchedOn:
      return "switched on";
    case DriveState::OperationEnabled:
      return "operation enabled";
    case DriveState::QuickStopActive:
      return "quick stop active";
    case DriveState::FaultReactionActive:
      return "fault reaction active";
    case DriveState::Fault:
      return "fault";
    case DriveState::Unknown:
      return "unknown";
  }
  return "invalid";
}

const char* controlwordText(std::uint16_t cw) {
  if ((cw & 0x80) != 0) return "fault reset";
  if ((cw & 0x02) == 0) return "disable voltage";
  if ((cw & 0x04) == 0) return "quick stop";
  if ((cw & 0x0F) == 0x06) return "shutdown";
  if ((cw & 0x0F) == 0x07) return "switch on / disable operation";
  if ((cw & 0x0F) == 0x0F) return "enable operation";
  return "reserved";
}

const char* toString(Service s) {
  switch (s) {
    case Service::Nmt:
      return "nmt";
    case Service::Sync:
      return "sync";
    case Service::Emcy:
      return "emcy";
    case Service::Tpdo:
      return "tpdo";
    case Service::Rpdo:
      return "rpdo";
    case Service::SdoRequest:
      return "sdo-request";
    case Service::SdoResponse:
      return "sdo-response";
    case Service::Heartbeat:
      return "heartbeat";
    case Service::Error:
      return "error";
    case Service::Other:
      return "other";
  }
  return "other";
}

}  // namespace hapticon::device::canopen
