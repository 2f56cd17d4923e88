// SPDX-License-Identifier: MIT
// CanopenDevice: construction, the frames in and out, and activate / deactivate / shutdown.
// configure() is in canopen_device_setup.cpp, read() / write() in canopen_device_cycle.cpp,
// recover() and the latched fault in canopen_device_faults.cpp, the view API in
// canopen_device_status.cpp.

#include "hapticon/device/canopen/canopen_device.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "canopen/canopen_device_detail.hpp"

namespace hapticon::device {

using namespace canopen;
using namespace detail;
using core::IoResult;
using core::IoStatus;

int resolveMaxMissed(int max_missed, double rate_hz) {
  if (max_missed >= 0) return max_missed;
  // floor(span x rate), with a hair of slack so 2 ms x 1 kHz is 2 and not 1.999...
  return static_cast<int>(std::floor(kDefaultMissSpan * rate_hz + 1e-9));
}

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
  max_missed_ = resolveMaxMissed(options_.max_missed, options_.rate_hz);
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

}  // namespace hapticon::device
