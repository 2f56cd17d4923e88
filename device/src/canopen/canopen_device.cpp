// SPDX-License-Identifier: MIT
#include "hapticon/device/canopen/canopen_device.hpp"

#include <poll.h>
#include <time.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

namespace hapticon::device {

using namespace canopen;
using core::IoResult;
using core::IoStatus;

namespace {

double threadCpu() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

double monotonic() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// A set-up failure: a category (a literal, the IoResult reason) and the full text.
class SetupError : public std::runtime_error {
 public:
  SetupError(const char* category, const std::string& text)
      : std::runtime_error(text), category_(category) {}
  const char* category() const { return category_; }

 private:
  const char* category_;
};

constexpr const char* kReasonMissing = "canopen: TPDO missing (a drive did not answer the SYNC)";
constexpr const char* kReasonLength = "canopen: TPDO of the wrong length";
constexpr const char* kReasonHeartbeat = "canopen: heartbeat lost";
constexpr const char* kReasonEmcy = "canopen: EMCY from a drive";
constexpr const char* kReasonBusOff = "canopen: bus-off";
constexpr const char* kReasonLeftEnabled = "canopen: a drive left Operation enabled";
constexpr const char* kReasonNotOperational = "canopen: a node left NMT operational";
constexpr const char* kReasonLost = "canopen: connection to the bus lost";
constexpr const char* kReasonEnableTimeout = "canopen: a drive did not reach Operation enabled";
constexpr const char* kReasonQuickStop = "canopen: quick stop";

}  // namespace

struct CanopenDevice::Node {
  DriveMapping drive;
  int bus = 0;
  NmtState nmt = NmtState::Unknown;
  DriveState state = DriveState::Unknown;
  std::uint16_t statusword = 0;
  std::uint16_t controlword = kCwShutdown;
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

CanopenDevice::CanopenDevice(const core::DeviceModel& model, CanopenMapping mapping,
                             CanopenOptions options)
    : model_(&model),
      mapping_(std::move(mapping)),
      options_(std::move(options)),
      period_(0.0),
      wait_budget_(0.0),
      frames_(std::make_unique<FrameRing>()),
      status_value_(std::make_unique<LatestValue<CanopenStatus>>()),
      cpu_hist_(kHistBins, 0),
      wait_hist_(kHistBins, 0) {
  if (!(std::isfinite(options_.rate_hz) && options_.rate_hz > 0.0)) {
    throw std::invalid_argument("canopen: rate " + std::to_string(options_.rate_hz) +
                                " Hz is not a positive number");
  }
  if (mapping_.buses.empty() || mapping_.buses.size() > static_cast<std::size_t>(kMaxCanBuses)) {
    throw std::invalid_argument("canopen: the mapping has " +
                                std::to_string(mapping_.buses.size()) + " buses (expected 1 to " +
                                std::to_string(kMaxCanBuses) + ")");
  }
  if (!options_.endpoints.empty() && options_.endpoints.size() != mapping_.buses.size()) {
    throw std::invalid_argument("canopen: " + std::to_string(options_.endpoints.size()) +
                                " CAN endpoints given, the mapping has " +
                                std::to_string(mapping_.buses.size()) +
                                " buses (expected one each)");
  }
  if (options_.load_limit > 0.0) mapping_.load_limit = options_.load_limit;
  period_ = 1.0 / options_.rate_hz;
  wait_budget_ = options_.tpdo_wait_s >= 0.0 ? options_.tpdo_wait_s
                                             : (options_.lockstep ? 0.3 : 0.6 * period_);
  loads_ = computeBusLoad(mapping_, options_.rate_hz);
  by_joint_.assign(core::kAllJoints, nullptr);
  for (std::size_t b = 0; b < mapping_.buses.size(); ++b) {
    auto bus = std::make_unique<Bus>();
    bus->index = b;
    bus->spec =
        options_.endpoints.empty() ? mapping_.buses[b].interface_name : options_.endpoints[b];
    bus->fd = mapping_.buses[b].fd();
    bus->node_of.fill(-1);
    for (const DriveMapping& d : mapping_.buses[b].drives) {
      Node n;
      n.drive = d;
      n.bus = static_cast<int>(b);
      for (const PdoSpec& s : mapping_.tpdos) {
        if (s.sync) n.expected |= static_cast<std::uint8_t>(1u << (s.number - 1));
        if (std::find(s.objects.begin(), s.objects.end(), PdoObject::TorqueActual) !=
            s.objects.end())
          n.has_torque_actual = true;
      }
      bus->node_of[static_cast<std::size_t>(d.node_id)] =
          static_cast<std::int16_t>(bus->nodes.size());
      bus->nodes.push_back(n);
    }
    buses_.push_back(std::move(bus));
  }
  for (auto& b : buses_) {
    for (Node& n : b->nodes)
      by_joint_[static_cast<std::size_t>(n.drive.joint)] = &n;
  }
  if (!options_.open) {
    options_.open = [this](std::size_t b, const std::string& spec) {
      ChannelOptions co;
      co.fd_frames = mapping_.buses[b].fd();
      return CanChannel::open(spec, co);
    };
  }
}

CanopenDevice::~CanopenDevice() {
  if (configured_) shutdown();
}

double CanopenDevice::now() const {
  // Lock-step: the first SYNC is t = 0 (as the simulated device's first sample).
  if (options_.lockstep) return cycle_ > 0 ? static_cast<double>(cycle_ - 1) * period_ : 0.0;
  return monotonic() - t0_;
}

void CanopenDevice::setDetail(const std::string& text) {
  std::lock_guard lock(detail_mutex_);
  detail_ = text;
}

std::string CanopenDevice::lastErrorDetail() const {
  std::lock_guard lock(detail_mutex_);
  return detail_;
}

std::vector<CanCountersSnapshot> CanopenDevice::counters() const {
  std::vector<CanCountersSnapshot> out;
  for (const auto& b : buses_)
    out.push_back(b->channel ? b->channel->snapshot() : CanCountersSnapshot{});
  return out;
}

void CanopenDevice::logFrame(const Bus& bus, const CanFrame& f, double t, bool tx) {
  TimedFrame tf;
  tf.t = t;
  tf.bus = static_cast<std::uint8_t>(bus.index);
  tf.tx = tx;
  tf.frame = f;
  frames_->tryPush(tf);
}

bool CanopenDevice::sendFrame(Bus& bus, const CanFrame& f) {
  if (!bus.channel) return false;
  const bool ok = bus.channel->send(f);
  logFrame(bus, f, monotonic(), true);
  return ok;
}

void CanopenDevice::handleFrame(Bus& bus, const CanFrame& f, double t) {
  logFrame(bus, f, t, false);
  if (f.error()) {
    if ((f.id & 0x040) != 0) bus.bus_off = true;   // CAN_ERR_BUSOFF
    if ((f.id & 0x100) != 0) bus.bus_off = false;  // CAN_ERR_RESTARTED
    return;
  }
  const FrameClass c = classifyFrame(f);
  if (c.node <= 0 || c.node > 127) return;
  const std::int16_t idx = bus.node_of[static_cast<std::size_t>(c.node)];
  if (idx < 0) return;
  Node& n = bus.nodes[static_cast<std::size_t>(idx)];
  switch (c.service) {
    case Service::Heartbeat: {
      if (f.len < 1) return;
      const auto s = static_cast<NmtState>(f.data[0] & 0x7F);
      if (s == NmtState::BootUp) n.boot_seen = true;
      n.nmt = s == NmtState::BootUp ? NmtState::PreOperational : s;
      if (s == NmtState::BootUp && configured_) n.nmt = NmtState::BootUp;
      n.last_heartbeat = now();
      n.heartbeat_seen = true;
      return;
    }
    case Service::Emcy: {
      if (f.len < 2) return;
      n.emcy_code = le16(f.data.data());
      n.emcy_register = f.len > 2 ? f.data[2] : 0;
      ++n.emcy_count;
      if (n.emcy_code != kEmcyNoError) n.emcy_pending = true;
      return;
    }
    case Service::Tpdo: {
      const PdoSpec* spec = nullptr;
      for (const PdoSpec& s : mapping_.tpdos) {
        if (s.number == c.pdo_number) spec = &s;
      }
      if (spec == nullptr) return;
      if (f.len != spec->bytes()) {
        n.length_error = true;
        return;
      }
      std::size_t off = 0;
      for (PdoObject o : spec->objects) {
        const std::uint8_t* p = &f.data[off];
        switch (o) {
          case PdoObject::PositionActual:
            n.position = static_cast<std::int32_t>(le32(p));
            break;
          case PdoObject::VelocityActual:
            n.velocity = static_cast<std::int32_t>(le32(p));
            break;
          case PdoObject::Statusword:
            n.statusword = le16(p);
            n.state = decodeStatusword(n.statusword);
            break;
          case PdoObject::TorqueActual:
            n.torque_actual = static_cast<std::int16_t>(le16(p));
            break;
          default:
            break;
        }
        off += static_cast<std::size_t>(objectBits(o) / 8);
      }
      if (spec->sync) n.received |= static_cast<std::uint8_t>(1u << (spec->number - 1));
      n.silent_cycles = 0;  // a silent node that speaks again is waited for from this cycle
      return;
    }
    case Service::SdoResponse:
      if (n.sdo_waiting) {
        n.sdo_reply = f;
        n.sdo_done = true;
      }
      return;
    default:
      return;
  }
}

void CanopenDevice::drain(Bus& bus) {
  if (!bus.channel) return;
  for (int k = 0; k < 4096; ++k) {
    CanFrame f;
    double t = 0.0;
    const CanChannel::Rx rx = bus.channel->receive(f, t);
    if (rx == CanChannel::Rx::Frame) {
      handleFrame(bus, f, t);
    } else if (rx == CanChannel::Rx::Malformed) {
      continue;
    } else {
      return;
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Set-up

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
    for (auto& b : buses_) {
      sendFrame(*b, makeFrame(kNmt, {static_cast<std::uint8_t>(NmtCommand::Start), 0}));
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
  stat_cycles_ = late_cycles_ = 0;
  configured_ = true;
  publish();
  return IoResult::success();
}

IoResult CanopenDevice::activate() {
  if (!configured_) return {IoStatus::NotReady, "canopen: activate before configure"};
  target_enabled_ = true;
  enabling_ = true;
  enable_deadline_ = cycle_ + static_cast<std::uint64_t>(options_.enable_timeout_cycles);
  if (fault_reason_ != nullptr && persistingCause() == nullptr) fault_reason_ = nullptr;
  return IoResult::success();
}

IoResult CanopenDevice::deactivate() {
  if (!configured_) return IoResult::success();
  target_enabled_ = false;
  enabling_ = false;
  for (auto& b : buses_) {
    for (Node& n : b->nodes) {
      n.target = 0;
      n.torque_cmd = 0.0;
      n.controlword = kCwSwitchOn;
      sendRpdos(*b, n, true);
    }
  }
  return IoResult::success();
}

IoResult CanopenDevice::shutdown() {
  if (!configured_) return IoResult::success();
  target_enabled_ = false;
  for (auto& b : buses_) {
    if (!b->channel || b->channel->closed()) continue;
    for (Node& n : b->nodes) {
      n.target = 0;
      n.controlword = kCwShutdown;
      sendRpdos(*b, n, true);
    }
    sendFrame(*b, makeFrame(kNmt, {static_cast<std::uint8_t>(NmtCommand::PreOperational), 0}));
  }
  for (auto& b : buses_)
    b->channel.reset();
  configured_ = false;
  publish();
  return IoResult::success();
}

const char* CanopenDevice::persistingCause() const {
  const double t = t_;
  for (const auto& b : buses_) {
    if (!b->channel || b->channel->closed()) return kReasonLost;
    if (b->bus_off) return kReasonBusOff;
    for (const Node& n : b->nodes) {
      if (t - n.last_heartbeat > 1e-3 * mapping_.heartbeat_timeout_ms) return kReasonHeartbeat;
      if (n.received != n.expected) return kReasonMissing;
      if (n.nmt != NmtState::Operational) return kReasonNotOperational;
    }
  }
  return nullptr;
}

IoResult CanopenDevice::recover() {
  if (!configured_) return {IoStatus::NotReady, "canopen: recover before configure"};
  if (const char* cause = persistingCause()) return {IoStatus::Failed, cause};
  fault_reason_ = nullptr;
  fault_detail_[0] = '\0';
  quick_stop_.store(false);
  for (auto& b : buses_) {
    for (Node& n : b->nodes) {
      n.emcy_pending = false;
      n.length_error = false;
    }
  }
  target_enabled_ = true;
  enabling_ = true;
  enable_deadline_ = cycle_ + static_cast<std::uint64_t>(options_.enable_timeout_cycles);
  publish();
  return IoResult::success();
}

void CanopenDevice::latch(const char* reason, int node_index) {
  if (fault_reason_ != nullptr) return;
  fault_reason_ = reason;
  fault_cycle_ = cycle_;
  const Node* n = node_index >= 0 ? by_joint_[static_cast<std::size_t>(node_index)] : nullptr;
  if (n != nullptr) {
    const Bus& b = *buses_[static_cast<std::size_t>(n->bus)];
    if (reason == kReasonEmcy) {
      std::snprintf(fault_detail_.data(), fault_detail_.size(),
                    "%s: node %d (joint %d) on %s: EMCY 0x%04X %s, error register 0x%02X", reason,
                    n->drive.node_id, n->drive.joint + 1, b.spec.c_str(),
                    static_cast<unsigned>(n->emcy_code), emcyText(n->emcy_code),
                    static_cast<unsigned>(n->emcy_register));
    } else if (reason == kReasonLeftEnabled) {
      std::snprintf(fault_detail_.data(), fault_detail_.size(),
                    "%s: node %d (joint %d) on %s is now %s (statusword 0x%04X)", reason,
                    n->drive.node_id, n->drive.joint + 1, b.spec.c_str(), toString(n->state),
                    static_cast<unsigned>(n->statusword));
    } else if (reason == kReasonHeartbeat) {
      std::snprintf(fault_detail_.data(), fault_detail_.size(),
                    "%s: node %d (joint %d) on %s: no heartbeat for %.0f ms (timeout %d ms)",
                    reason, n->drive.node_id, n->drive.joint + 1, b.spec.c_str(),
                    1e3 * (t_ - n->last_heartbeat), mapping_.heartbeat_timeout_ms);
    } else if (reason == kReasonNotOperational) {
      std::snprintf(fault_detail_.data(), fault_detail_.size(),
                    "%s: node %d (joint %d) on %s is %s", reason, n->drive.node_id,
                    n->drive.joint + 1, b.spec.c_str(), toString(n->nmt));
    } else {
      std::snprintf(fault_detail_.data(), fault_detail_.size(), "%s: node %d (joint %d) on %s",
                    reason, n->drive.node_id, n->drive.joint + 1, b.spec.c_str());
    }
  } else {
    std::snprintf(fault_detail_.data(), fault_detail_.size(), "%s", reason);
  }
  publish();
}

std::uint16_t CanopenDevice::sequence(Node& n) {
  if (quick_stop_.load(std::memory_order_acquire)) return kCwQuickStop;
  if (!target_enabled_) {
    switch (n.state) {
      case DriveState::SwitchOnDisabled:
        return kCwShutdown;
      default:
        return kCwSwitchOn;
    }
  }
  if (!enabling_) return n.controlword;  // hold (also while a fault is latched)
  switch (n.state) {
    case DriveState::Fault:
      // Rising edge of bit 7: alternate 0x80 and 0x06 until the drive leaves fault.
      return (n.last_sent_cw & kCwFaultReset) != 0 ? kCwShutdown : kCwFaultReset;
    case DriveState::FaultReactionActive:
    case DriveState::NotReadyToSwitchOn:
    case DriveState::Unknown:
      return kCwDisableVoltage;
    case DriveState::QuickStopActive:
      return kCwDisableVoltage;
    case DriveState::SwitchOnDisabled:
      return kCwShutdown;
    case DriveState::ReadyToSwitchOn:
      return kCwSwitchOn;
    case DriveState::SwitchedOn:
    case DriveState::OperationEnabled:
      return kCwEnableOperation;
  }
  return kCwDisableVoltage;
}

void CanopenDevice::sendRpdos(Bus& bus, Node& n, bool force_event) {
  for (const PdoSpec& s : mapping_.rpdos) {
    CanFrame f;
    f.id = rpdoCobId(s.number, n.drive.node_id);
    std::size_t off = 0;
    for (PdoObject o : s.objects) {
      if (o == PdoObject::TargetTorque) {
        put16(&f.data[off], static_cast<std::uint16_t>(n.target));
      } else if (o == PdoObject::Controlword) {
        put16(&f.data[off], n.controlword);
      }
      off += static_cast<std::size_t>(objectBits(o) / 8);
    }
    f.len = static_cast<std::uint8_t>(off);
    if (bus.fd) f.flags |= CanFrame::kFd | CanFrame::kBrs;
    if (!s.sync) {
      auto& last = n.last_event[static_cast<std::size_t>(s.number - 1)];
      const bool same =
          n.event_sent[static_cast<std::size_t>(s.number - 1)] &&
          std::equal(f.data.begin(), f.data.begin() + static_cast<long>(off), last.begin());
      // Event RPDOs: on change, and refreshed every 100 cycles.
      if (same && !force_event && cycle_ % 100 != 0) continue;
      std::copy(f.data.begin(), f.data.begin() + static_cast<long>(std::min<std::size_t>(off, 8)),
                last.begin());
      n.event_sent[static_cast<std::size_t>(s.number - 1)] = true;
    }
    sendFrame(bus, f);
  }
  n.last_sent_cw = n.controlword;
}

IoResult CanopenDevice::read(core::DeviceSample& sample) {
  if (!configured_) return {IoStatus::NotReady, "canopen: read before configure"};
  const double cpu0 = threadCpu();
  ++cycle_;
  for (auto& b : buses_) {
    drain(*b);
    for (Node& n : b->nodes) {
      n.received = 0;
      n.length_error = false;
    }
  }
  for (auto& b : buses_) {
    if (b->channel && !b->channel->closed() && !b->bus_off) sendFrame(*b, makeFrame(kSync, {}));
  }
  // Wait for this SYNC's TPDOs (bounded): nodes silent for several cycles are not waited for.
  const double wait0 = monotonic();
  const double deadline = wait0 + wait_budget_;
  bool late = false;
  for (;;) {
    std::array<pollfd, kMaxCanBuses> fds{};
    nfds_t count = 0;
    std::array<Bus*, kMaxCanBuses> which{};
    for (auto& b : buses_) {
      if (!b->channel || b->channel->closed() || b->bus_off) continue;
      bool complete = true;
      for (const Node& n : b->nodes) {
        if (n.silent_cycles < 2 && (n.received & n.expected) != n.expected && !n.length_error)
          complete = false;
      }
      if (complete) continue;
      fds[count] = pollfd{b->channel->fd(), POLLIN, 0};
      which[count] = b.get();
      ++count;
    }
    if (count == 0) break;
    const double left = deadline - monotonic();
    if (left <= 0.0) {
      late = true;
      break;
    }
    timespec ts{};
    ts.tv_sec = static_cast<time_t>(left);
    ts.tv_nsec = static_cast<long>((left - static_cast<double>(ts.tv_sec)) * 1e9);
    const int r = ::ppoll(fds.data(), count, &ts, nullptr);
    if (r <= 0) {
      if (r == 0) {
        late = true;
        break;
      }
      continue;
    }
    for (nfds_t i = 0; i < count; ++i) {
      if (fds[i].revents != 0) {
        if ((fds[i].revents & (POLLHUP | POLLERR)) != 0 && (fds[i].revents & POLLIN) == 0) {
          which[i]->channel->waitReadable(0.0);
        }
        drain(*which[i]);
      }
    }
  }
  {
    // Protocol CPU time includes the frames handled during the wait (thread CPU time).
    const double waited = monotonic() - wait0;
    cycle_cpu_ = threadCpu() - cpu0;
    const auto bin =
        static_cast<std::size_t>(std::min(1e6 * waited, static_cast<double>(kHistBins - 1)));
    ++wait_hist_[bin];
    wait_max_ = std::max(wait_max_, waited);
    if (late) ++late_cycles_;
  }
  t_ = now();
  sample.t = t_;
  sample.has_truth = false;
  bool all_positions = true;
  const char* cause = nullptr;
  int cause_joint = -1;
  auto note = [&](const char* reason, int joint) {
    if (cause == nullptr) {
      cause = reason;
      cause_joint = joint;
    }
  };
  for (auto& b : buses_) {
    if (!b->channel || b->channel->closed()) note(kReasonLost, -1);
    if (b->bus_off) note(kReasonBusOff, -1);
    for (Node& n : b->nodes) {
      const auto j = static_cast<std::size_t>(n.drive.joint);
      const bool got = (n.received & n.expected) == n.expected;
      if (got) {
        n.silent_cycles = 0;
        sample.q(n.drive.joint) = n.drive.toRadians(n.position);
        sample.valid[j] = true;
      } else {
        ++n.silent_cycles;
        ++n.missed;
        sample.valid[j] = false;
        all_positions = false;
        note(n.length_error ? kReasonLength : kReasonMissing, n.drive.joint);
      }
      if (n.emcy_pending) note(kReasonEmcy, n.drive.joint);
      if (t_ - n.last_heartbeat > 1e-3 * mapping_.heartbeat_timeout_ms)
        note(kReasonHeartbeat, n.drive.joint);
      if (n.nmt != NmtState::Operational) note(kReasonNotOperational, n.drive.joint);
      if (n.state == DriveState::OperationEnabled) {
        n.was_enabled = true;
      } else if (target_enabled_ && !enabling_ && n.was_enabled) {
        note(kReasonLeftEnabled, n.drive.joint);
      }
    }
  }
  if (quick_stop_.load(std::memory_order_acquire)) note(kReasonQuickStop, -1);
  if (enabling_) {
    bool all_enabled = true;
    for (auto& b : buses_) {
      for (const Node& n : b->nodes)
        all_enabled = all_enabled && n.state == DriveState::OperationEnabled;
    }
    if (all_enabled) {
      enabling_ = false;
      publish();
    } else if (cycle_ > enable_deadline_) {
      note(kReasonEnableTimeout, -1);
      enabling_ = false;
    }
  }
  if (cause != nullptr) latch(cause, cause_joint);
  positions_missing_ = !all_positions;
  if (cycle_ % 10 == 0) publish();
  if (!all_positions) return {IoStatus::NoData, cause != nullptr ? cause : kReasonMissing};
  if (cause == kReasonLost || cause == kReasonBusOff) return {IoStatus::Failed, cause};
  return IoResult::success();
}

IoResult CanopenDevice::write(const core::Vec7& tau) {
  if (!configured_) return {IoStatus::NotReady, "canopen: write before configure"};
  const double cpu0 = threadCpu();
  struct CpuTally {
    CanopenDevice& d;
    double start;
    ~CpuTally() {
      const double c = d.cycle_cpu_ + (threadCpu() - start);
      const auto bin =
          static_cast<std::size_t>(std::min(1e6 * c, static_cast<double>(kHistBins - 1)));
      ++d.cpu_hist_[bin];
      d.cpu_max_ = std::max(d.cpu_max_, c);
      ++d.stat_cycles_;
      d.cycle_cpu_ = 0.0;
    }
  } tally{*this, cpu0};
  const bool torque_allowed = fault_reason_ == nullptr && target_enabled_ && !enabling_;
  for (auto& b : buses_) {
    for (Node& n : b->nodes) {
      const double t =
          torque_allowed && std::isfinite(tau(n.drive.joint)) ? tau(n.drive.joint) : 0.0;
      n.target = n.drive.toPermille(t);
      n.torque_cmd = n.drive.fromPermille(n.target);
      n.controlword = sequence(n);
      if (!b->channel || b->channel->closed() || b->bus_off) continue;
      sendRpdos(*b, n, false);
    }
  }
  if (fault_reason_ != nullptr) return {IoStatus::Failed, fault_reason_};
  if (!tau.allFinite()) return {IoStatus::InvalidArgument, "canopen: torque not finite"};
  return IoResult::success();
}

void CanopenDevice::publish() {
  CanopenStatus& s = status_;
  s.cycle = cycle_;
  s.t = t_;
  s.configured = configured_;
  s.enabled = target_enabled_;
  s.enabling = enabling_;
  s.fault = fault_reason_ != nullptr;
  s.fault_reason = fault_reason_ != nullptr ? fault_reason_ : "";
  s.fault_detail = fault_detail_;
  if (fault_reason_ == nullptr) s.fault_detail[0] = '\0';
  s.fault_cycle = fault_cycle_;
  s.drive_count = 0;
  for (const auto& b : buses_) {
    for (const Node& n : b->nodes) {
      DriveStatusView& d = s.drives[static_cast<std::size_t>(n.drive.joint)];
      d.joint = n.drive.joint;
      d.node_id = n.drive.node_id;
      d.bus = n.bus;
      d.nmt = n.nmt;
      d.state = n.state;
      d.statusword = n.statusword;
      d.controlword = n.last_sent_cw;
      d.last_emcy_code = n.emcy_code;
      d.last_emcy_register = n.emcy_register;
      d.last_emcy_text = n.emcy_count > 0 ? emcyText(n.emcy_code) : "";
      d.emcy_count = n.emcy_count;
      d.heartbeat_age_s = t_ - n.last_heartbeat;
      d.torque_cmd_nm = n.torque_cmd;
      d.torque_nm = n.has_torque_actual ? n.drive.fromPermille(n.torque_actual) : n.torque_cmd;
      d.position_inc = n.position;
      d.position_rad = n.drive.toRadians(n.position);
      d.missed_tpdos = n.missed;
      ++s.drive_count;
    }
  }
  s.bus_count = static_cast<int>(buses_.size());
  for (std::size_t i = 0; i < buses_.size(); ++i) {
    const Bus& b = *buses_[i];
    BusStatusView& v = s.buses[i];
    const std::size_t n = std::min(b.spec.size(), v.interface_name.size() - 1);
    std::memcpy(v.interface_name.data(), b.spec.data(), n);
    v.interface_name[n] = '\0';
    v.counters = b.channel ? b.channel->snapshot() : CanCountersSnapshot{};
    v.load_unstuffed = loads_[i].load_unstuffed;
    v.load_worst = loads_[i].load_worst;
    v.bus_off = b.bus_off;
    v.connected = b.channel && !b.channel->closed();
  }
  status_value_->publish(s);
}

bool CanopenDevice::pollStatus(CanopenStatus& out) {
  return status_value_->take(out);
}

ProtocolStats CanopenDevice::protocolStats() const {
  ProtocolStats st;
  st.cycles = stat_cycles_;
  st.late_cycles = late_cycles_;
  auto pct = [&](const std::vector<std::uint32_t>& h, double q) {
    const auto target =
        static_cast<std::uint64_t>(std::ceil(q * static_cast<double>(stat_cycles_)));
    std::uint64_t acc = 0;
    for (std::size_t i = 0; i < h.size(); ++i) {
      acc += h[i];
      if (acc >= target && acc > 0) return static_cast<double>(i) + 1.0;
    }
    return 0.0;
  };
  st.cpu_p50_us = pct(cpu_hist_, 0.5);
  st.cpu_p99_us = pct(cpu_hist_, 0.99);
  st.cpu_max_us = 1e6 * cpu_max_;
  st.wait_p50_us = pct(wait_hist_, 0.5);
  st.wait_p99_us = pct(wait_hist_, 0.99);
  st.wait_max_us = 1e6 * wait_max_;
  return st;
}

// ---------------------------------------------------------------------------------------------
// Registry

CanopenMapping loadCanMappingFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw core::DeviceModelError(path, "", "cannot open the CAN mapping file");
  std::stringstream ss;
  ss << in.rdbuf();
  nlohmann::json doc;
  try {
    doc = nlohmann::json::parse(ss.str());
  } catch (const nlohmann::json::exception& e) {
    throw core::DeviceModelError(path, "", std::string("malformed JSON: ") + e.what());
  }
  if (doc.is_object() && doc.contains("format_version")) {
    const core::DeviceModel m = core::parseDeviceModel(ss.str(), path);
    return canMappingOf(m);
  }
  if (doc.is_object() && doc.contains("can")) return parseCanMapping(doc["can"].dump(), path);
  return parseCanMapping(ss.str(), path);
}

void registerCanopenBackend() {
  core::registerDeviceBackend("canopen", [](const core::DeviceModel& model,
                                            const core::DeviceBackendConfig& config) {
    CanopenOptions o;
    o.rate_hz = config.rate_hz;
    std::string mapping_file;
    std::string mapping_json;
    for (const auto& [key, value] : config.options) {
      if (key == "can") {
        std::size_t start = 0;
        while (start <= value.size()) {
          std::size_t end = value.find(',', start);
          if (end == std::string::npos) end = value.size();
          if (end > start) o.endpoints.push_back(value.substr(start, end - start));
          start = end + 1;
        }
      } else if (key == "mapping") {
        mapping_file = value;
      } else if (key == "mapping_json") {
        mapping_json = value;
      } else if (key == "lockstep") {
        if (value != "0" && value != "1") {
          throw std::invalid_argument("canopen: option lockstep='" + value + "' (expected 0 or 1)");
        }
        o.lockstep = value == "1";
      } else if (key == "tpdo_wait_ms" || key == "load_limit_percent") {
        double v = 0.0;
        try {
          std::size_t used = 0;
          v = std::stod(value, &used);
          if (used != value.size() || !(v > 0.0)) throw std::invalid_argument("range");
        } catch (const std::exception&) {
          throw std::invalid_argument("canopen: option " + key + "='" + value +
                                      "' is not a positive number");
        }
        if (key == "tpdo_wait_ms") {
          o.tpdo_wait_s = 1e-3 * v;
        } else {
          o.load_limit = v / 100.0;
        }
      } else {
        throw std::invalid_argument("canopen: unknown option '" + key +
                                    "' (known: can, mapping, mapping_json, lockstep, "
                                    "tpdo_wait_ms, load_limit_percent)");
      }
    }
    if (!mapping_file.empty() && !mapping_json.empty()) {
      throw std::invalid_argument("canopen: give either option mapping or mapping_json, not both");
    }
    CanopenMapping mapping;
    try {
      if (!mapping_json.empty()) {
        mapping = parseCanMapping(mapping_json, "option mapping_json");
      } else {
        mapping = mapping_file.empty() ? canMappingOf(model) : loadCanMappingFile(mapping_file);
      }
    } catch (const core::DeviceModelError& e) {
      throw std::invalid_argument(std::string("canopen: ") + e.what());
    }
    if (o.load_limit > 0.0) mapping.load_limit = o.load_limit;
    const std::string load = checkBusLoad(mapping, o.rate_hz);
    if (!load.empty()) throw std::invalid_argument("canopen: " + load);
    return std::make_unique<CanopenDevice>(model, std::move(mapping), std::move(o));
  });
}

}  // namespace hapticon::device
