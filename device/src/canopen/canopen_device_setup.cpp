// SPDX-License-Identifier: MIT
// CanopenDevice::configure(): NMT reset and boot-up, the SDO client, the drives' set-up and the
// PDO mapping (control thread, blocking; see canopen_device.hpp).

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "canopen/canopen_device_detail.hpp"
#include "hapticon/device/canopen/canopen_device.hpp"

namespace hapticon::device {

using namespace canopen;
using namespace detail;
using core::IoResult;
using core::IoStatus;

bool CanopenDevice::sdoExchange(Bus& bus, Node& n, const CanFrame& request, CanFrame& reply) {
  n.sdo_waiting = true;
  n.sdo_done = false;
  sendFrame(bus, request);
  const double deadline = monotonic() + 1e-3 * mapping_.sdo_timeout_ms;
  while (!n.sdo_done) {
    const double left = deadline - monotonic();
    if (left <= 0.0 || bus.channel->closed()) break;
    bus.channel->waitReadable(left);
    drain(bus);
  }
  n.sdo_waiting = false;
  if (!n.sdo_done) return false;
  reply = n.sdo_reply;
  return true;
}

namespace {
std::string nodeName(const std::string& spec, int node) {
  return "node " + std::to_string(node) + " on " + spec;
}
std::string objName(std::uint16_t index, std::uint8_t sub) {
  char buf[16];
  std::snprintf(buf, sizeof(buf), "0x%04X:%02X", static_cast<unsigned>(index),
                static_cast<unsigned>(sub));
  return buf;
}
std::string abortText(std::uint32_t code) {
  char buf[16];
  std::snprintf(buf, sizeof(buf), "0x%08X", static_cast<unsigned>(code));
  return std::string(buf) + " " + sdoAbortText(code);
}
}  // namespace

std::uint32_t CanopenDevice::sdoRead(Bus& bus, Node& n, std::uint16_t index, std::uint8_t sub) {
  CanFrame req = makeFrame(kSdoRx + static_cast<std::uint32_t>(n.drive.node_id),
                           {kSdoUploadRequest, static_cast<std::uint8_t>(index),
                            static_cast<std::uint8_t>(index >> 8), sub, 0, 0, 0, 0});
  CanFrame reply;
  if (!sdoExchange(bus, n, req, reply)) {
    throw SetupError("canopen: SDO timeout during set-up",
                     nodeName(bus.spec, n.drive.node_id) + ": no SDO reply within " +
                         std::to_string(mapping_.sdo_timeout_ms) + " ms to read " +
                         objName(index, sub) + " (abort 0x05040000 SDO protocol timed out)");
  }
  if (reply.len == 8 && reply.data[0] == kSdoAbort) {
    throw SetupError("canopen: SDO aborted during set-up",
                     nodeName(bus.spec, n.drive.node_id) + ": SDO read " + objName(index, sub) +
                         " aborted: " + abortText(le32(&reply.data[4])));
  }
  if (reply.len != 8 || (reply.data[0] >> 5) != 2 || le16(&reply.data[1]) != index ||
      reply.data[3] != sub || sdoExpeditedSize(reply.data[0]) == 0) {
    throw SetupError("canopen: SDO protocol error during set-up",
                     nodeName(bus.spec, n.drive.node_id) + ": unexpected SDO reply to read " +
                         objName(index, sub) + " (" + decodeFrame(reply) + ")");
  }
  const int size = sdoExpeditedSize(reply.data[0]);
  const std::uint32_t mask = size == 4 ? 0xFFFFFFFFu : ((1u << (8 * size)) - 1u);
  return le32(&reply.data[4]) & mask;
}

void CanopenDevice::sdoWrite(Bus& bus, Node& n, std::uint16_t index, std::uint8_t sub,
                             std::uint32_t value, int size) {
  CanFrame req;
  req.id = kSdoRx + static_cast<std::uint32_t>(n.drive.node_id);
  req.len = 8;
  req.data[0] = sdoDownloadCommand(size);
  put16(&req.data[1], index);
  req.data[3] = sub;
  put32(&req.data[4], value);
  CanFrame reply;
  const std::string what = "write " + objName(index, sub) + " = " + std::to_string(value);
  if (!sdoExchange(bus, n, req, reply)) {
    throw SetupError("canopen: SDO timeout during set-up",
                     nodeName(bus.spec, n.drive.node_id) + ": no SDO reply within " +
                         std::to_string(mapping_.sdo_timeout_ms) + " ms to " + what +
                         " (abort 0x05040000 SDO protocol timed out)");
  }
  if (reply.len == 8 && reply.data[0] == kSdoAbort) {
    throw SetupError("canopen: SDO aborted during set-up",
                     nodeName(bus.spec, n.drive.node_id) + ": SDO " + what +
                         " aborted: " + abortText(le32(&reply.data[4])));
  }
  if (reply.len != 8 || reply.data[0] != kSdoDownloadReply || le16(&reply.data[1]) != index ||
      reply.data[3] != sub) {
    throw SetupError("canopen: SDO protocol error during set-up",
                     nodeName(bus.spec, n.drive.node_id) + ": unexpected SDO reply to " + what +
                         " (" + decodeFrame(reply) + ")");
  }
}

void CanopenDevice::configurePdo(Bus& bus, Node& n, bool tpdo, int number, const PdoSpec* spec) {
  const auto k = static_cast<std::uint16_t>(number - 1);
  const std::uint16_t comm = static_cast<std::uint16_t>((tpdo ? kObjTpdoComm : kObjRpdoComm) + k);
  const std::uint16_t map = static_cast<std::uint16_t>((tpdo ? kObjTpdoMap : kObjRpdoMap) + k);
  const std::uint32_t cob =
      tpdo ? tpdoCobId(number, n.drive.node_id) : rpdoCobId(number, n.drive.node_id);
  // CiA 301 order: COB-ID invalid -> sub0 = 0 -> entries -> sub0 = n -> COB-ID valid.
  sdoWrite(bus, n, comm, 1, cob | kCobIdInvalid, 4);
  if (spec == nullptr) return;
  sdoWrite(bus, n, map, 0, 0, 1);
  std::uint8_t sub = 1;
  for (PdoObject o : spec->objects) {
    sdoWrite(bus, n, map, sub++,
             mappingEntry(objectIndex(o), 0, static_cast<std::uint8_t>(objectBits(o))), 4);
  }
  sdoWrite(bus, n, map, 0, static_cast<std::uint32_t>(spec->objects.size()), 1);
  sdoWrite(bus, n, comm, 2, spec->sync ? 1u : 255u, 1);
  sdoWrite(bus, n, comm, 1, cob, 4);
}

void CanopenDevice::setupNode(Bus& bus, Node& n) {
  const std::string who = nodeName(bus.spec, n.drive.node_id);
  const std::uint32_t type = sdoRead(bus, n, kObjDeviceType, 0);
  if ((type & 0xFFFF) != 402) {
    throw SetupError("canopen: a node is not a CiA 402 drive",
                     who + ": device type 0x1000 = " + std::to_string(type) +
                         ", expected a CiA 402 drive (low 16 bits 402)");
  }
  const std::uint32_t rated = sdoRead(bus, n, kObjRatedTorque, 0);
  const double rated_mnm = n.drive.rated_torque * 1000.0;
  if (std::abs(static_cast<double>(rated) - rated_mnm) > 0.5) {
    throw SetupError("canopen: a drive does not match the CAN mapping",
                     who + ": rated torque 0x6076 is " + std::to_string(rated) +
                         " mN·m but the mapping says " + std::to_string(std::llround(rated_mnm)) +
                         " mN·m (rated_torque of joint " + std::to_string(n.drive.joint + 1) + ")");
  }
  const std::uint32_t inc = sdoRead(bus, n, kObjPositionEncoderResolution, 1);
  const std::uint32_t revs = sdoRead(bus, n, kObjPositionEncoderResolution, 2);
  if (revs == 0 || static_cast<std::int64_t>(inc / revs) != n.drive.increments_per_revolution) {
    throw SetupError("canopen: a drive does not match the CAN mapping",
                     who + ": encoder resolution 0x608F is " + std::to_string(inc) +
                         " increments per " + std::to_string(revs) +
                         " revolution(s), the mapping says " +
                         std::to_string(n.drive.increments_per_revolution) + " per revolution");
  }
  sdoWrite(bus, n, kObjModes, 0, kModeCst, 1);
  const std::uint32_t mode = sdoRead(bus, n, kObjModesDisplay, 0);
  if (mode != kModeCst) {
    throw SetupError("canopen: a drive refused CST mode",
                     who + ": modes of operation display 0x6061 = " + std::to_string(mode) +
                         " after writing 10 (cyclic synchronous torque)");
  }
  const double limit = model_->motors.torque_limit(n.drive.joint);
  const auto max_pm = static_cast<std::uint32_t>(
      std::clamp<long long>(std::llround(1000.0 * limit / n.drive.rated_torque), 1, 32767));
  sdoWrite(bus, n, kObjMaxTorque, 0, max_pm, 2);
  sdoWrite(bus, n, kObjCycle, 0, static_cast<std::uint32_t>(std::llround(period_ * 1e6)), 4);
  // 0x60C2: value x 10^index s, the largest exponent that represents the period in a byte.
  int exp = -3;
  long long value = 0;
  for (exp = -3; exp >= -6; --exp) {
    value = std::llround(period_ / std::pow(10.0, exp));
    if (value <= 255 && std::abs(static_cast<double>(value) * std::pow(10.0, exp) - period_) < 1e-9)
      break;
  }
  if (exp < -6) {
    exp = -6;
    value = std::min<long long>(255, std::llround(period_ * 1e6));
  }
  sdoWrite(bus, n, kObjCycleTime, 1, static_cast<std::uint32_t>(value), 1);
  sdoWrite(bus, n, kObjCycleTime, 2, static_cast<std::uint8_t>(static_cast<std::int8_t>(exp)), 1);
  sdoWrite(bus, n, kObjProducerHb, 0, static_cast<std::uint32_t>(mapping_.heartbeat_producer_ms),
           2);
  for (int number = 1; number <= 4; ++number) {
    const PdoSpec* t = nullptr;
    const PdoSpec* r = nullptr;
    for (const PdoSpec& s : mapping_.tpdos) {
      if (s.number == number) t = &s;
    }
    for (const PdoSpec& s : mapping_.rpdos) {
      if (s.number == number) r = &s;
    }
    configurePdo(bus, n, true, number, t);
    configurePdo(bus, n, false, number, r);
  }
  // CiA 402 to "switched on" (no torque): fault reset first if needed.
  DriveState s = decodeStatusword(static_cast<std::uint16_t>(sdoRead(bus, n, kObjStatusword, 0)));
  if (s == DriveState::Fault || s == DriveState::FaultReactionActive) {
    sdoWrite(bus, n, kObjControlword, 0, kCwDisableVoltage, 2);
    sdoWrite(bus, n, kObjControlword, 0, kCwFaultReset, 2);
  } else if (s != DriveState::SwitchOnDisabled && s != DriveState::ReadyToSwitchOn &&
             s != DriveState::SwitchedOn) {
    // Left enabled or in quick stop by the last master: disable voltage first (no torque).
    sdoWrite(bus, n, kObjControlword, 0, kCwDisableVoltage, 2);
  }
  sdoWrite(bus, n, kObjControlword, 0, kCwShutdown, 2);
  sdoWrite(bus, n, kObjControlword, 0, kCwSwitchOn, 2);
  const std::uint16_t sw = static_cast<std::uint16_t>(sdoRead(bus, n, kObjStatusword, 0));
  s = decodeStatusword(sw);
  if (s != DriveState::SwitchedOn) {
    throw SetupError("canopen: a drive did not switch on",
                     who + ": statusword 0x6041 = " + std::to_string(sw) + " (" + toString(s) +
                         ") after shutdown and switch on, expected switched on");
  }
  n.statusword = sw;
  n.state = s;
  n.controlword = kCwSwitchOn;
  n.last_sent_cw = kCwSwitchOn;
}

IoResult CanopenDevice::configure() {
  if (configured_) shutdown();
  setDetail("");
  const std::string load = checkBusLoad(mapping_, options_.rate_hz);
  if (!load.empty()) {
    setDetail(load);
    return {IoStatus::InvalidArgument, "canopen: bus load over the limit (see the detail)"};
  }
  try {
    for (auto& b : buses_) {
      try {
        b->channel = options_.open(b->index, b->spec);
      } catch (const CanError& e) {
        throw SetupError("canopen: cannot open a CAN interface", e.what());
      }
      b->bus_off = false;
      for (Node& n : b->nodes) {
        const DriveMapping d = n.drive;
        const std::uint8_t expected = n.expected;
        const bool has_tq = n.has_torque_actual;
        n = Node();
        n.drive = d;
        n.bus = static_cast<int>(b->index);
        n.expected = expected;
        n.has_torque_actual = has_tq;
      }
    }
    cycle_ = 0;
    t0_ = monotonic();
    // Reset communication; every node answers with its boot-up.
    for (auto& b : buses_) {
      drain(*b);
      for (Node& n : b->nodes)
        n.boot_seen = false;
      sendFrame(*b,
                makeFrame(kNmt, {static_cast<std::uint8_t>(NmtCommand::ResetCommunication), 0}));
    }
    const double deadline = monotonic() + options_.boot_timeout_s;
    for (auto& b : buses_) {
      for (;;) {
        bool all = true;
        for (const Node& n : b->nodes)
          all = all && n.boot_seen;
        if (all) break;
        const double left = deadline - monotonic();
        if (left <= 0.0 || b->channel->closed()) {
          std::string missing;
          for (const Node& n : b->nodes) {
            if (!n.boot_seen)
              missing += (missing.empty() ? "" : ", ") + std::to_string(n.drive.node_id);
          }
          throw SetupError("canopen: a drive did not boot (no boot-up message)",
                           b->spec + ": no boot-up from node(s) " + missing + " within " +
                               std::to_string(std::lround(options_.boot_timeout_s * 1000)) +
                               " ms of NMT reset communication (check power, wiring, node ids)");
        }
        b->channel->waitReadable(left);
        drain(*b);
      }
    }
    for (auto& b : buses_) {
      for (Node& n : b->nodes)
        setupNode(*b, n);
    }
    for (auto& b : buses_)
      sendFrame(*b, makeFrame(kNmt, {static_cast<std::uint8_t>(NmtCommand::Start), 0}));
    // One SDO round trip per node after the start: a node answers in order, so a heartbeat it
    // sent before it started (pre-operational) is in before the reply and is not taken for a
    // node that left operational at the first cycle.
    for (auto& b : buses_) {
      for (Node& n : b->nodes)
        sdoRead(*b, n, kObjStatusword, 0);
    }
    for (auto& b : buses_) {
      for (Node& n : b->nodes) {
        n.nmt = NmtState::Operational;  // until a heartbeat says otherwise
        n.last_heartbeat = now();
        n.heartbeat_seen = false;
      }
    }
  } catch (const SetupError& e) {
    setDetail(e.what());
    for (auto& b : buses_)
      b->channel.reset();
    return {IoStatus::Failed, e.category()};
  }
  fault_reason_ = nullptr;
  fault_detail_[0] = '\0';
  target_enabled_ = false;
  enabling_ = false;
  quick_stop_.store(false);
  std::fill(cpu_hist_.begin(), cpu_hist_.end(), 0u);
  std::fill(wait_hist_.begin(), wait_hist_.end(), 0u);
  cpu_max_ = wait_max_ = cycle_cpu_ = 0.0;
  stat_cycles_ = late_cycles_ = late_samples_ = 0;
  prev_valid_.fill(false);
  prev_t_ = 0.0;
  configured_ = true;
  publish();
  return IoResult::success();
}

}  // namespace hapticon::device
