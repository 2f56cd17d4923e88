// SPDX-License-Identifier: MIT
#include "hapticon/device/canopen/drive_emulator.hpp"

#include <poll.h>
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <stdexcept>

#include "hapticon/device/sim/sim_device.hpp"

namespace hapticon::device {

using namespace canopen;

namespace {

double wallSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

struct MappedEntry {
  std::uint16_t index = 0;
  std::uint8_t sub = 0;
  std::uint8_t bits = 0;
};

struct PdoConfig {
  std::uint32_t cob_id = kCobIdInvalid;
  std::uint8_t type = 255;
  std::uint8_t count = 0;
  std::array<std::uint32_t, 8> entries{};
  bool valid() const { return (cob_id & kCobIdInvalid) == 0; }
};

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

struct DriveEmulator::Node {
  DriveMapping drive;
  NmtState nmt = NmtState::BootUp;
  DriveState state = DriveState::SwitchOnDisabled;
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
  std::array<PdoConfig, 4> tpdo;
  std::array<PdoConfig, 4> rpdo;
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
};

DriveEmulator::DriveEmulator(const core::DeviceModel& model, CanopenMapping mapping,
                             EmulatorOptions options)
    : model_(&model),
      mapping_(std::move(mapping)),
      options_(std::move(options)),
      rng_(options_.seed) {
  if (!(options_.drop_fraction >= 0.0 && options_.drop_fraction <= 1.0)) {
    throw std::invalid_argument("drive emulator: drop fraction must be in [0, 1], got " +
                                std::to_string(options_.drop_fraction));
  }
  if (!(options_.delay_s >= 0.0 && options_.delay_s < 10.0)) {
    throw std::invalid_argument("drive emulator: delay must be in [0, 10) s");
  }
  SimDeviceOptions so;
  so.scenario = options_.scenario;
  so.seed = options_.seed;
  so.rate_hz = options_.rate_hz;
  if (options_.plant_substeps > 0) {
    core::PlantOptions po = core::makeScenario(options_.scenario, options_.seed)->plantOptions();
    po.substeps = options_.plant_substeps;
    so.plant = po;
  }
  so.scenario_controller = options_.scenario_controller;
  sim_ = std::make_unique<SimDevice>(model, so);
  q_meas_.assign(core::kAllJoints, 0.0);
  for (std::size_t b = 0; b < mapping_.buses.size(); ++b) {
    auto bus = std::make_unique<Bus>();
    bus->index = b;
    for (const DriveMapping& d : mapping_.buses[b].drives) {
      Node n;
      n.drive = d;
      bus->nodes.push_back(n);
    }
    buses_.push_back(std::move(bus));
  }
}

DriveEmulator::~DriveEmulator() {
  stop();
}

void DriveEmulator::attach(std::size_t bus, std::unique_ptr<CanChannel> channel) {
  std::lock_guard lock(mutex_);
  if (bus >= buses_.size()) {
    throw std::invalid_argument("drive emulator: bus " + std::to_string(bus) +
                                " does not exist (the mapping has " +
                                std::to_string(buses_.size()) + ")");
  }
  Bus& b = *buses_[bus];
  b.channel = std::move(channel);
  b.syncs = 0;
  b.bus_off = false;
  bool all_fresh = true;
  for (const auto& other : buses_)
    all_fresh = all_fresh && other->syncs == 0;
  if (all_fresh) {
    sim_->configure();
    sim_->activate();
    plant_round_ = 0;
    plant_started_ = false;
  }
  for (Node& n : b.nodes) {
    const DriveMapping d = n.drive;
    n = Node();
    n.drive = d;
    resetNode(b, n, false);
  }
}

bool DriveEmulator::transmit(Bus& bus, const CanFrame& f) {
  if (!bus.channel || bus.bus_off) return false;
  if (options_.drop_fraction > 0.0) {
    std::uniform_real_distribution<double> u(0.0, 1.0);
    if (u(rng_) < options_.drop_fraction) return false;
  }
  CanFrame out = f;
  if (mapping_.buses[bus.index].fd() && f.len > 0 && !f.error()) {
    const FrameClass c = classifyFrame(f);
    if (c.service == Service::Tpdo) out.flags |= CanFrame::kFd | CanFrame::kBrs;
  }
  return bus.channel->send(out);
}

void DriveEmulator::resetNode(Bus& bus, Node& n, bool communication_only) {
  for (int i = 0; i < 4; ++i) {
    n.tpdo[static_cast<std::size_t>(i)] = PdoConfig{};
    n.rpdo[static_cast<std::size_t>(i)] = PdoConfig{};
  }
  // The drive's defaults differ from what the master wants, so a missing remap shows.
  auto& t1 = n.tpdo[0];
  t1.cob_id = tpdoCobId(1, n.drive.node_id);
  t1.type = 255;
  t1.count = 1;
  t1.entries[0] = mappingEntry(kObjStatusword, 0, 16);
  auto& r1 = n.rpdo[0];
  r1.cob_id = rpdoCobId(1, n.drive.node_id);
  r1.type = 255;
  r1.count = 1;
  r1.entries[0] = mappingEntry(kObjControlword, 0, 16);
  n.heartbeat_ms = 0;
  n.cycle_us = 0;
  n.pending_has.fill(false);
  n.last_event_len.fill(-1);
  if (!communication_only) {
    n.state = DriveState::SwitchOnDisabled;
    n.controlword = 0;
    n.last_cw = 0;
    n.mode = 0;
    n.target = 0;
    n.latched = 0;
    n.error_register = 0;
  }
  n.nmt = NmtState::PreOperational;
  n.last_heartbeat =
      options_.lockstep ? static_cast<double>(bus.syncs) / options_.rate_hz : wallSeconds();
  CanFrame boot = makeFrame(kHeartbeat + static_cast<std::uint32_t>(n.drive.node_id), {0x00});
  transmit(bus, boot);
}

DriveEmulator::Node* DriveEmulator::findNode(int joint) {
  for (auto& b : buses_) {
    for (Node& n : b->nodes) {
      if (n.drive.joint == joint) return &n;
    }
  }
  return nullptr;
}

void DriveEmulator::start() {
  if (thread_.joinable()) return;
  stop_.store(false);
  thread_ = std::thread([this] {
    while (!stop_.load(std::memory_order_relaxed)) {
      if (!poll(0.005)) break;
    }
  });
}

void DriveEmulator::stop() {
  stop_.store(true);
  if (thread_.joinable()) thread_.join();
}

void DriveEmulator::disconnectAll() {
  std::lock_guard lock(mutex_);
  for (auto& b : buses_)
    b->channel.reset();
}

bool DriveEmulator::poll(double timeout_s) {
  std::vector<pollfd> fds;
  std::vector<std::size_t> which;
  {
    std::lock_guard lock(mutex_);
    for (auto& b : buses_) {
      if (b->channel && !b->channel->closed()) {
        fds.push_back({b->channel->fd(), POLLIN, 0});
        which.push_back(b->index);
      }
    }
  }
  if (fds.empty()) return false;
  const int ms = static_cast<int>(std::lround(timeout_s * 1000.0));
  const int r = ::poll(fds.data(), fds.size(), ms);
  std::lock_guard lock(mutex_);
  if (r > 0) {
    for (std::size_t i = 0; i < fds.size(); ++i) {
      if (fds[i].revents == 0) continue;
      Bus& bus = *buses_[which[i]];
      if (!bus.channel) continue;
      for (int k = 0; k < 256; ++k) {
        CanFrame f;
        double t = 0.0;
        const CanChannel::Rx rx = bus.channel->receive(f, t);
        if (rx == CanChannel::Rx::Frame) {
          handleFrame(bus, f);
        } else if (rx == CanChannel::Rx::Malformed) {
          continue;
        } else {
          break;
        }
      }
    }
  }
  if (!options_.lockstep) {
    const double now = wallSeconds();
    for (auto& b : buses_) {
      for (Node& n : b->nodes) {
        if (n.heartbeat_ms > 0 && now - n.last_heartbeat >= 1e-3 * n.heartbeat_ms) {
          n.last_heartbeat = now;
          sendHeartbeat(*b, n);
        }
      }
    }
  }
  for (auto& b : buses_) {
    if (b->channel && !b->channel->closed()) return true;
  }
  return false;
}

void DriveEmulator::handleFrame(Bus& bus, const CanFrame& f) {
  if (bus.bus_off || f.error() || f.extended()) return;
  const FrameClass c = classifyFrame(f);
  switch (c.service) {
    case Service::Nmt:
      handleNmt(bus, f);
      return;
    case Service::Sync:
      handleSync(bus);
      return;
    case Service::SdoRequest:
    case Service::Rpdo:
      for (Node& n : bus.nodes) {
        if (n.drive.node_id != c.node) continue;
        if (c.service == Service::SdoRequest) {
          handleSdo(bus, n, f);
        } else {
          handleRpdo(bus, n, c.pdo_number, f);
        }
      }
      return;
    default:
      return;
  }
}

void DriveEmulator::handleNmt(Bus& bus, const CanFrame& f) {
  if (f.len < 2) return;
  const auto cmd = static_cast<NmtCommand>(f.data[0]);
  const int target = f.data[1];
  for (Node& n : bus.nodes) {
    if (target != 0 && target != n.drive.node_id) continue;
    switch (cmd) {
      case NmtCommand::Start:
        n.nmt = NmtState::Operational;
        break;
      case NmtCommand::Stop:
        n.nmt = NmtState::Stopped;
        break;
      case NmtCommand::PreOperational:
        n.nmt = NmtState::PreOperational;
        break;
      case NmtCommand::ResetNode:
        resetNode(bus, n, false);
        break;
      case NmtCommand::ResetCommunication:
        resetNode(bus, n, true);
        break;
    }
  }
}

void DriveEmulator::stepPlant() {
  core::Vec7 tau = core::Vec7::Zero();
  for (auto& b : buses_) {
    for (Node& n : b->nodes) {
      const bool active = n.state == DriveState::OperationEnabled && n.mode == kModeCst;
      const std::int16_t pm = active ? n.latched : 0;
      tau(n.drive.joint) = n.drive.fromPermille(pm);
    }
  }
  sim_->write(tau);
  core::DeviceSample sample;
  sim_->read(sample);
  for (auto& b : buses_) {
    for (Node& n : b->nodes) {
      n.position = n.drive.toIncrements(sample.q(n.drive.joint));
      n.velocity = 0;
    }
  }
  for (int j = 0; j < core::kAllJoints; ++j)
    q_meas_[static_cast<std::size_t>(j)] = sample.q(j);
}

void DriveEmulator::handleSync(Bus& bus) {
  ++bus.syncs;
  if (options_.delay_s > 0.0) {
    std::this_thread::sleep_for(std::chrono::duration<double>(options_.delay_s));
  }
  if (bus.syncs > plant_round_) {
    plant_round_ = bus.syncs;
    stepPlant();
  }
  for (Node& n : bus.nodes) {
    if (n.nmt != NmtState::Operational) continue;
    // Synchronous RPDOs received since the last SYNC take effect now.
    for (int i = 0; i < 4; ++i) {
      const auto k = static_cast<std::size_t>(i);
      if (!n.pending_has[k]) continue;
      n.pending_has[k] = false;
      const PdoConfig& cfg = n.rpdo[k];
      std::size_t off = 0;
      for (int e = 0; e < cfg.count; ++e) {
        const std::uint32_t entry = cfg.entries[static_cast<std::size_t>(e)];
        const auto index = static_cast<std::uint16_t>(entry >> 16);
        const int bytes = static_cast<int>(entry & 0xFF) / 8;
        std::uint32_t v = 0;
        for (int b = 0; b < bytes; ++b)
          v |= static_cast<std::uint32_t>(n.pending_data[k][off + static_cast<std::size_t>(b)])
               << (8 * b);
        off += static_cast<std::size_t>(bytes);
        if (index == kObjControlword) {
          applyControlword(n, static_cast<std::uint16_t>(v));
        } else if (index == kObjTargetTorque) {
          n.target = static_cast<std::int16_t>(v);
        } else if (index == kObjModes) {
          n.mode = static_cast<std::int8_t>(v);
        }
      }
    }
    if (n.state == DriveState::FaultReactionActive) n.state = DriveState::Fault;
    const std::int16_t limit = static_cast<std::int16_t>(std::min<int>(n.max_torque, 32767));
    n.latched = std::clamp<std::int16_t>(n.target, static_cast<std::int16_t>(-limit), limit);
    for (int i = 0; i < 4; ++i) {
      const PdoConfig& cfg = n.tpdo[static_cast<std::size_t>(i)];
      if (!cfg.valid()) continue;
      if (cfg.type >= 1 && cfg.type <= 240) {
        if (bus.syncs % cfg.type == 0) sendTpdo(bus, n, i + 1, true);
      } else {
        sendTpdo(bus, n, i + 1, false);  // event-driven: sent when the content changes
      }
    }
  }
  if (options_.lockstep) {
    const double now = static_cast<double>(bus.syncs) / options_.rate_hz;
    for (Node& n : bus.nodes) {
      if (n.heartbeat_ms > 0 && now - n.last_heartbeat >= 1e-3 * n.heartbeat_ms - 1e-9) {
        n.last_heartbeat = now;
        sendHeartbeat(bus, n);
      }
    }
  }
}

void DriveEmulator::sendHeartbeat(Bus& bus, Node& n) {
  if (n.heartbeat_stopped) return;
  transmit(bus, makeFrame(kHeartbeat + static_cast<std::uint32_t>(n.drive.node_id),
                          {static_cast<std::uint8_t>(n.nmt)}));
}

void DriveEmulator::sendTpdo(Bus& bus, Node& n, int number, bool sync) {
  const auto k = static_cast<std::size_t>(number - 1);
  const PdoConfig& cfg = n.tpdo[k];
  CanFrame f;
  f.id = cfg.cob_id & 0x7FF;
  std::size_t off = 0;
  for (int e = 0; e < cfg.count; ++e) {
    const std::uint32_t entry = cfg.entries[static_cast<std::size_t>(e)];
    const auto index = static_cast<std::uint16_t>(entry >> 16);
    const int bytes = static_cast<int>(entry & 0xFF) / 8;
    std::uint32_t v = 0;
    switch (index) {
      case kObjStatusword:
        v = statuswordFor(n.state);
        break;
      case kObjPositionActual:
        v = static_cast<std::uint32_t>(n.position);
        break;
      case kObjVelocityActual:
        v = static_cast<std::uint32_t>(n.velocity);
        break;
      case kObjTorqueActual: {
        const bool active = n.state == DriveState::OperationEnabled && n.mode == kModeCst;
        v = static_cast<std::uint16_t>(active ? n.latched : 0);
        break;
      }
      case kObjModesDisplay:
        v = static_cast<std::uint8_t>(n.mode);
        break;
      default:
        break;
    }
    for (int b = 0; b < bytes && off < f.data.size(); ++b)
      f.data[off++] = static_cast<std::uint8_t>(v >> (8 * b));
  }
  f.len = static_cast<std::uint8_t>(off);
  if (!sync) {
    const int len = static_cast<int>(f.len);
    if (n.last_event_len[k] == len &&
        std::equal(f.data.begin(), f.data.begin() + len, n.last_event_tpdo[k].begin())) {
      return;
    }
    n.last_event_len[k] = len;
    std::copy(f.data.begin(), f.data.begin() + len, n.last_event_tpdo[k].begin());
  } else {
    if (n.drop_tpdos > 0) {
      --n.drop_tpdos;
      return;
    }
    if (n.corrupt_tpdos > 0 && f.len > 0) {
      --n.corrupt_tpdos;
      --f.len;
    }
  }
  transmit(bus, f);
}

void DriveEmulator::applyControlword(Node& n, std::uint16_t cw) {
  const bool rising_reset = (cw & 0x80) != 0 && (n.last_cw & 0x80) == 0;
  n.last_cw = cw;
  n.controlword = cw;
  switch (n.state) {
    case DriveState::Fault:
      if (rising_reset) {
        n.state = DriveState::SwitchOnDisabled;
        n.error_register = 0;
      }
      return;
    case DriveState::FaultReactionActive:
    case DriveState::NotReadyToSwitchOn:
    case DriveState::Unknown:
      return;
    default:
      break;
  }
  if ((cw & 0x80) != 0) return;
  const bool disable_voltage = (cw & 0x02) == 0;
  const bool quick_stop = !disable_voltage && (cw & 0x04) == 0;
  const std::uint16_t low = cw & 0x0F;
  switch (n.state) {
    case DriveState::SwitchOnDisabled:
      if (!disable_voltage && !quick_stop && (low & 0x07) == 0x06)
        n.state = DriveState::ReadyToSwitchOn;
      break;
    case DriveState::ReadyToSwitchOn:
      if (disable_voltage || quick_stop) {
        n.state = DriveState::SwitchOnDisabled;
      } else if (low == 0x07 || low == 0x0F) {
        n.state = DriveState::SwitchedOn;
      }
      break;
    case DriveState::SwitchedOn:
      if (disable_voltage || quick_stop) {
        n.state = DriveState::SwitchOnDisabled;
      } else if (low == 0x06) {
        n.state = DriveState::ReadyToSwitchOn;
      } else if (low == 0x0F) {
        n.state = DriveState::OperationEnabled;
      }
      break;
    case DriveState::OperationEnabled:
      if (disable_voltage) {
        n.state = DriveState::SwitchOnDisabled;
      } else if (quick_stop) {
        n.state = DriveState::QuickStopActive;
      } else if (low == 0x06) {
        n.state = DriveState::ReadyToSwitchOn;
      } else if (low == 0x07) {
        n.state = DriveState::SwitchedOn;
      }
      break;
    case DriveState::QuickStopActive:
      if (disable_voltage) {
        n.state = DriveState::SwitchOnDisabled;
      } else if (!quick_stop && low == 0x0F) {
        n.state = DriveState::OperationEnabled;
      }
      break;
    default:
      break;
  }
}

void DriveEmulator::handleRpdo(Bus& bus, Node& n, int number, const CanFrame& f) {
  (void)bus;
  if (n.nmt != NmtState::Operational || number < 1 || number > 4) return;
  const auto k = static_cast<std::size_t>(number - 1);
  const PdoConfig& cfg = n.rpdo[k];
  if (!cfg.valid() || (cfg.cob_id & 0x7FF) != f.id) return;
  int expected = 0;
  for (int e = 0; e < cfg.count; ++e)
    expected += static_cast<int>(cfg.entries[static_cast<std::size_t>(e)] & 0xFF) / 8;
  if (f.len < expected) {
    CanFrame emcy = makeFrame(kEmcy + static_cast<std::uint32_t>(n.drive.node_id),
                              {0x10, 0x82, 0x11, 0, 0, 0, 0, 0});  // 0x8210 PDO length
    transmit(bus, emcy);
    return;
  }
  std::copy(f.data.begin(), f.data.begin() + f.len, n.pending_data[k].begin());
  n.pending_len[k] = f.len;
  if (cfg.type <= 240) {
    n.pending_has[k] = true;  // synchronous: applied at the next SYNC
    return;
  }
  // Event-driven RPDO: applied at once.
  std::size_t off = 0;
  for (int e = 0; e < cfg.count; ++e) {
    const std::uint32_t entry = cfg.entries[static_cast<std::size_t>(e)];
    const auto index = static_cast<std::uint16_t>(entry >> 16);
    const int bytes = static_cast<int>(entry & 0xFF) / 8;
    std::uint32_t v = 0;
    for (int b = 0; b < bytes; ++b)
      v |= static_cast<std::uint32_t>(f.data[off + static_cast<std::size_t>(b)]) << (8 * b);
    off += static_cast<std::size_t>(bytes);
    if (index == kObjControlword) {
      applyControlword(n, static_cast<std::uint16_t>(v));
    } else if (index == kObjTargetTorque) {
      n.target = static_cast<std::int16_t>(v);
    } else if (index == kObjModes) {
      n.mode = static_cast<std::int8_t>(v);
    }
  }
}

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

void DriveEmulator::setHeartbeatStopped(int joint, bool stopped) {
  std::lock_guard lock(mutex_);
  if (Node* n = findNode(joint)) n->heartbeat_stopped = stopped;
}

void DriveEmulator::raiseEmcy(int joint, std::uint16_t code, bool enter_fault) {
  std::lock_guard lock(mutex_);
  for (auto& b : buses_) {
    for (Node& n : b->nodes) {
      if (n.drive.joint != joint) continue;
      n.error_register |= 0x01;
      if ((code >> 12) == 0x4) n.error_register |= 0x08;
      if (enter_fault) n.state = DriveState::FaultReactionActive;
      CanFrame f = makeFrame(kEmcy + static_cast<std::uint32_t>(n.drive.node_id),
                             {static_cast<std::uint8_t>(code), static_cast<std::uint8_t>(code >> 8),
                              n.error_register, 0, 0, 0, 0, 0});
      transmit(*b, f);
    }
  }
}

void DriveEmulator::setBusOff(int bus, bool off) {
  std::lock_guard lock(mutex_);
  if (bus < 0 || static_cast<std::size_t>(bus) >= buses_.size()) return;
  Bus& b = *buses_[static_cast<std::size_t>(bus)];
  if (!b.channel) return;
  if (off && !b.bus_off) {
    CanFrame err;
    err.flags = CanFrame::kError;
    err.id = 0x040;  // CAN_ERR_BUSOFF
    err.len = 8;
    b.channel->send(err);
    b.bus_off = true;
    // Its drives lose the RPDOs: they stop applying torque (RPDO timeout reaction).
    for (Node& n : b.nodes) {
      n.target = 0;
      n.latched = 0;
      n.pending_has.fill(false);
    }
  } else if (!off && b.bus_off) {
    b.bus_off = false;
    CanFrame err;
    err.flags = CanFrame::kError;
    err.id = 0x100;  // CAN_ERR_RESTARTED
    err.len = 8;
    b.channel->send(err);
  }
}

void DriveEmulator::leaveOperationEnabled(int joint) {
  std::lock_guard lock(mutex_);
  if (Node* n = findNode(joint)) n->state = DriveState::SwitchOnDisabled;
}

void DriveEmulator::dropTpdos(int joint, int count) {
  std::lock_guard lock(mutex_);
  if (Node* n = findNode(joint)) n->drop_tpdos = count;
}

void DriveEmulator::corruptTpdoLength(int joint, int count) {
  std::lock_guard lock(mutex_);
  if (Node* n = findNode(joint)) n->corrupt_tpdos = count;
}

void DriveEmulator::setDropFraction(double fraction) {
  std::lock_guard lock(mutex_);
  options_.drop_fraction = std::clamp(fraction, 0.0, 1.0);
}

void DriveEmulator::setDelay(double seconds) {
  std::lock_guard lock(mutex_);
  options_.delay_s = std::clamp(seconds, 0.0, 10.0);
}

std::vector<EmulatedDriveStatus> DriveEmulator::status() const {
  std::lock_guard lock(mutex_);
  std::vector<EmulatedDriveStatus> out;
  for (const auto& b : buses_) {
    for (const Node& n : b->nodes) {
      EmulatedDriveStatus s;
      s.joint = n.drive.joint;
      s.node_id = n.drive.node_id;
      s.nmt = n.nmt;
      s.state = n.state;
      s.mode = static_cast<std::uint8_t>(n.mode);
      s.target_permille = n.latched;
      const bool active = n.state == DriveState::OperationEnabled && n.mode == kModeCst;
      s.applied_torque = n.drive.fromPermille(active ? n.latched : 0);
      s.syncs = b->syncs;
      s.heartbeat_stopped = n.heartbeat_stopped;
      out.push_back(s);
    }
  }
  std::sort(out.begin(), out.end(), [](const auto& a, const auto& c) { return a.joint < c.joint; });
  return out;
}

std::uint64_t DriveEmulator::syncCount() const {
  std::lock_guard lock(mutex_);
  return plant_round_;
}

}  // namespace hapticon::device
