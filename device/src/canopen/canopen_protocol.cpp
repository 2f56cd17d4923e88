// SPDX-License-Identifier: MIT
// The CANopen subset's encodings: CiA 402 statuswords, SDO command bytes and the service class
// of a frame. The texts are in canopen_texts.cpp, the frame decoder in canopen_frame_decoder.cpp,
// the candump format in canopen_candump.cpp.

#include "hapticon/device/canopen/canopen_protocol.hpp"

namespace hapticon::device::canopen {

DriveState decodeStatusword(std::uint16_t sw) {
  if ((sw & 0x4F) == 0x00) return DriveState::NotReadyToSwitchOn;
  if ((sw & 0x4F) == 0x40) return DriveState::SwitchOnDisabled;
  if ((sw & 0x6F) == 0x21) return DriveState::ReadyToSwitchOn;
  if ((sw & 0x6F) == 0x23) return DriveState::SwitchedOn;
  if ((sw & 0x6F) == 0x27) return DriveState::OperationEnabled;
  if ((sw & 0x6F) == 0x07) return DriveState::QuickStopActive;
  if ((sw & 0x4F) == 0x0F) return DriveState::FaultReactionActive;
  if ((sw & 0x4F) == 0x08) return DriveState::Fault;
  return DriveState::Unknown;
}

std::uint16_t statuswordFor(DriveState s) {
  constexpr std::uint16_t kRemote = 0x0200;
  switch (s) {
    case DriveState::NotReadyToSwitchOn:
      return kRemote | 0x00;
    case DriveState::SwitchOnDisabled:
      return kRemote | 0x40;
    case DriveState::ReadyToSwitchOn:
      return kRemote | 0x21;
    case DriveState::SwitchedOn:
      return kRemote | 0x23;
    case DriveState::OperationEnabled:
      return kRemote | 0x27;
    case DriveState::QuickStopActive:
      return kRemote | 0x07;
    case DriveState::FaultReactionActive:
      return kRemote | 0x0F;
    case DriveState::Fault:
      return kRemote | 0x08;
    case DriveState::Unknown:
      return 0xFFFF;
  }
  return 0xFFFF;
}

std::uint8_t sdoDownloadCommand(int bytes) {
  switch (bytes) {
    case 1:
      return 0x2F;
    case 2:
      return 0x2B;
    case 3:
      return 0x27;
    default:
      return 0x23;
  }
}

std::uint8_t sdoUploadReplyCommand(int bytes) {
  return static_cast<std::uint8_t>(sdoDownloadCommand(bytes) + 0x20);
}

int sdoExpeditedSize(std::uint8_t command) {
  // Expedited (e = bit 1) with size indicated (s = bit 0): n = bits 2-3 unused bytes.
  if ((command & 0x03) != 0x03) return 0;
  return 4 - ((command >> 2) & 0x03);
}

FrameClass classifyFrame(const CanFrame& f) {
  FrameClass c;
  if (f.error()) {
    c.service = Service::Error;
    return c;
  }
  if (f.extended()) return c;
  const std::uint32_t id = f.id & 0x7FF;
  const std::uint32_t fn = id & 0x780;
  const int node = static_cast<int>(id & 0x7F);
  if (id == kNmt) {
    c.service = Service::Nmt;
    return c;
  }
  if (id == kSync) {
    c.service = Service::Sync;
    return c;
  }
  if (node == 0) return c;
  c.node = node;
  switch (fn) {
    case 0x080:
      c.service = Service::Emcy;
      break;
    case 0x180:
    case 0x280:
    case 0x380:
    case 0x480:
      c.service = Service::Tpdo;
      c.pdo_number = static_cast<int>((fn - 0x180) / 0x100) + 1;
      break;
    case 0x200:
    case 0x300:
    case 0x400:
    case 0x500:
      c.service = Service::Rpdo;
      c.pdo_number = static_cast<int>((fn - 0x200) / 0x100) + 1;
      break;
    case 0x580:
      c.service = Service::SdoResponse;
      break;
    case 0x600:
      c.service = Service::SdoRequest;
      break;
    case 0x700:
      c.service = Service::Heartbeat;
      break;
    default:
      c.node = 0;
      break;
  }
  return c;
}

}  // namespace hapticon::device::canopen
