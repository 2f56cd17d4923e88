// SPDX-License-Identifier: MIT
// DriveEmulator's per-node object dictionary and its expedited SDO server, with the PDO
// remapping rules of CiA 301.

#include <cmath>

#include "canopen/drive_emulator_detail.hpp"
#include "hapticon/device/canopen/drive_emulator.hpp"

namespace hapticon::device {

using namespace canopen;
using namespace detail;

namespace {

bool mappable(std::uint16_t index, bool tpdo) {
  if (tpdo) {
    return index == kObjStatusword || index == kObjPositionActual || index == kObjTorqueActual ||
           index == kObjVelocityActual || index == kObjModesDisplay;
  }
  return index == kObjControlword || index == kObjTargetTorque || index == kObjModes;
}

int objectSizeBits(std::uint16_t index) {
  switch (index) {
    case kObjPositionActual:
    case kObjVelocityActual:
      return 32;
    case kObjModes:
    case kObjModesDisplay:
      return 8;
    default:
      return 16;
  }
}

}  // namespace

std::uint32_t DriveEmulator::readObject(const Node& n, std::uint16_t index, std::uint8_t sub,
                                        int& size, std::uint32_t& abort) const {
  abort = 0;
  auto ok = [&](std::uint32_t v, int s) {
    size = s;
    return v;
  };
  auto fail = [&](std::uint32_t code) {
    abort = code;
    size = 0;
    return 0u;
  };
  if (index >= kObjRpdoComm && index <= kObjRpdoComm + 3) {
    const PdoConfig& c = n.rpdo[index - kObjRpdoComm];
    if (sub == 0) return ok(2, 1);
    if (sub == 1) return ok(c.cob_id, 4);
    if (sub == 2) return ok(c.type, 1);
    return fail(kAbortNoSub);
  }
  if (index >= kObjTpdoComm && index <= kObjTpdoComm + 3) {
    const PdoConfig& c = n.tpdo[index - kObjTpdoComm];
    if (sub == 0) return ok(5, 1);
    if (sub == 1) return ok(c.cob_id, 4);
    if (sub == 2) return ok(c.type, 1);
    if (sub == 3 || sub == 5) return ok(0, 2);
    return fail(kAbortNoSub);
  }
  const bool rmap = index >= kObjRpdoMap && index <= kObjRpdoMap + 3;
  const bool tmap = index >= kObjTpdoMap && index <= kObjTpdoMap + 3;
  if (rmap || tmap) {
    const PdoConfig& c = rmap ? n.rpdo[index - kObjRpdoMap] : n.tpdo[index - kObjTpdoMap];
    if (sub == 0) return ok(c.count, 1);
    if (sub <= 8) return ok(c.entries[sub - 1u], 4);
    return fail(kAbortNoSub);
  }
  if (index == kObjPositionEncoderResolution) {
    if (sub == 0) return ok(2, 1);
    if (sub == 1) return ok(static_cast<std::uint32_t>(n.drive.increments_per_revolution), 4);
    if (sub == 2) return ok(1, 4);
    return fail(kAbortNoSub);
  }
  if (index == kObjCycleTime) {
    if (sub == 0) return ok(2, 1);
    if (sub == 1) return ok(n.cycle_value, 1);
    if (sub == 2) return ok(static_cast<std::uint8_t>(n.cycle_index), 1);
    return fail(kAbortNoSub);
  }
  if (sub != 0) {
    switch (index) {
      case kObjDeviceType:
      case kObjErrorRegister:
      case kObjCycle:
      case kObjProducerHb:
      case kObjControlword:
      case kObjStatusword:
      case kObjModes:
      case kObjModesDisplay:
      case kObjPositionActual:
      case kObjVelocityActual:
      case kObjTargetTorque:
      case kObjMaxTorque:
      case kObjRatedTorque:
      case kObjTorqueActual:
        return fail(kAbortNoSub);
      default:
        return fail(kAbortNoObject);
    }
  }
  switch (index) {
    case kObjDeviceType:
      return ok(0x00020192, 4);  // CiA 402, servo drive
    case kObjErrorRegister:
      return ok(n.error_register, 1);
    case kObjCycle:
      return ok(n.cycle_us, 4);
    case kObjProducerHb:
      return ok(n.heartbeat_ms, 2);
    case kObjControlword:
      return ok(n.controlword, 2);
    case kObjStatusword:
      return ok(statuswordFor(n.state), 2);
    case kObjModes:
    case kObjModesDisplay:
      return ok(static_cast<std::uint8_t>(n.mode), 1);
    case kObjPositionActual:
      return ok(static_cast<std::uint32_t>(n.position), 4);
    case kObjVelocityActual:
      return ok(static_cast<std::uint32_t>(n.velocity), 4);
    case kObjTargetTorque:
      return ok(static_cast<std::uint16_t>(n.target), 2);
    case kObjMaxTorque:
      return ok(n.max_torque, 2);
    case kObjRatedTorque:
      return ok(static_cast<std::uint32_t>(std::llround(n.drive.rated_torque * 1000.0)), 4);
    case kObjTorqueActual:
      return ok(static_cast<std::uint16_t>(n.state == DriveState::OperationEnabled ? n.latched : 0),
                2);
    default:
      return fail(kAbortNoObject);
  }
}

std::uint32_t DriveEmulator::writeObject(Node& n, std::uint16_t index, std::uint8_t sub,
                                         std::uint32_t value, int size) {
  int cur_size = 0;
  std::uint32_t abort = 0;
  readObject(n, index, sub, cur_size, abort);
  if (abort != 0) return abort;
  if (size != cur_size) return kAbortLength;
  const bool rcomm = index >= kObjRpdoComm && index <= kObjRpdoComm + 3;
  const bool tcomm = index >= kObjTpdoComm && index <= kObjTpdoComm + 3;
  if (rcomm || tcomm) {
    PdoConfig& c = rcomm ? n.rpdo[index - kObjRpdoComm] : n.tpdo[index - kObjTpdoComm];
    const int number = (rcomm ? index - kObjRpdoComm : index - kObjTpdoComm) + 1;
    if (sub == 0) return kAbortReadOnly;
    if (sub == 1) {
      const std::uint32_t expected =
          rcomm ? rpdoCobId(number, n.drive.node_id) : tpdoCobId(number, n.drive.node_id);
      if ((value & 0x7FF) != expected || (value & 0x7FFFF800u & ~kCobIdInvalid) != 0)
        return kAbortRange;
      // A valid PDO may only change to invalid (CiA 301: change the id only while invalid).
      if (c.valid() && (value & kCobIdInvalid) == 0 && value != c.cob_id) return kAbortRange;
      c.cob_id = value;
      n.last_event_len[static_cast<std::size_t>(number - 1)] = -1;
      return 0;
    }
    if (sub == 2) {
      if (value > 240 && value < 254) return kAbortRange;
      c.type = static_cast<std::uint8_t>(value);
      return 0;
    }
    return 0;
  }
  const bool rmap = index >= kObjRpdoMap && index <= kObjRpdoMap + 3;
  const bool tmap = index >= kObjTpdoMap && index <= kObjTpdoMap + 3;
  if (rmap || tmap) {
    PdoConfig& c = rmap ? n.rpdo[index - kObjRpdoMap] : n.tpdo[index - kObjTpdoMap];
    if (c.valid()) return kAbortState;  // mapping only while the PDO is invalid
    if (sub == 0) {
      if (value > 8) return kAbortRange;
      int bits = 0;
      for (std::uint32_t i = 0; i < value; ++i) {
        const std::uint32_t e = c.entries[i];
        const auto idx = static_cast<std::uint16_t>(e >> 16);
        if (!mappable(idx, tmap)) return kAbortNotMappable;
        if (static_cast<int>(e & 0xFF) != objectSizeBits(idx) || ((e >> 8) & 0xFF) != 0)
          return kAbortNotMappable;
        bits += static_cast<int>(e & 0xFF);
      }
      if (bits > 64) return kAbortPdoLength;
      c.count = static_cast<std::uint8_t>(value);
      return 0;
    }
    if (c.count != 0) return kAbortState;  // entries only while sub0 = 0
    const auto idx = static_cast<std::uint16_t>(value >> 16);
    if (!mappable(idx, tmap)) return kAbortNotMappable;
    c.entries[sub - 1u] = value;
    return 0;
  }
  switch (index) {
    case kObjCycle:
      n.cycle_us = value;
      return 0;
    case kObjProducerHb:
      n.heartbeat_ms = static_cast<std::uint16_t>(value);
      return 0;
    case kObjControlword:
      applyControlword(n, static_cast<std::uint16_t>(value));
      return 0;
    case kObjModes:
      if (value != kModeCst) return kAbortRange;  // this drive emulates CST only
      n.mode = static_cast<std::int8_t>(value);
      return 0;
    case kObjTargetTorque:
      n.target = static_cast<std::int16_t>(value);
      return 0;
    case kObjMaxTorque:
      n.max_torque = static_cast<std::uint16_t>(value);
      return 0;
    case kObjCycleTime:
      if (sub == 1) n.cycle_value = static_cast<std::uint8_t>(value);
      if (sub == 2) n.cycle_index = static_cast<std::int8_t>(value);
      return 0;
    default:
      return kAbortReadOnly;
  }
}

void DriveEmulator::handleSdo(Bus& bus, Node& n, const CanFrame& f) {
  if (n.nmt == NmtState::Stopped) return;
  if (f.len != 8) return;
  sdo_requests_.fetch_add(1);
  const std::uint8_t cmd = f.data[0];
  const std::uint16_t index = le16(&f.data[1]);
  const std::uint8_t sub = f.data[3];
  CanFrame reply;
  reply.id = kSdoTx + static_cast<std::uint32_t>(n.drive.node_id);
  reply.len = 8;
  reply.data[1] = f.data[1];
  reply.data[2] = f.data[2];
  reply.data[3] = sub;
  auto abort = [&](std::uint32_t code) {
    reply.data[0] = kSdoAbort;
    put32(&reply.data[4], code);
    transmit(bus, reply);
  };
  const unsigned ccs = cmd >> 5;
  if (ccs == 2) {
    int size = 0;
    std::uint32_t code = 0;
    const std::uint32_t v = readObject(n, index, sub, size, code);
    if (code != 0) return abort(code);
    reply.data[0] = sdoUploadReplyCommand(size);
    put32(&reply.data[4], v);
    transmit(bus, reply);
    return;
  }
  if (ccs == 1) {
    const int size = sdoExpeditedSize(cmd);
    if (size == 0) return abort(kAbortCommand);  // segmented transfers are not supported
    const std::uint32_t mask = size == 4 ? 0xFFFFFFFFu : ((1u << (8 * size)) - 1u);
    const std::uint32_t code = writeObject(n, index, sub, le32(&f.data[4]) & mask, size);
    if (code != 0) return abort(code);
    reply.data[0] = kSdoDownloadReply;
    transmit(bus, reply);
    return;
  }
  abort(kAbortCommand);
}

}  // namespace hapticon::device
