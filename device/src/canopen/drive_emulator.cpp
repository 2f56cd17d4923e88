// SPDX-License-Identifier: MIT
// DriveEmulator: construction, the channels, the poll loop, NMT and heartbeats, and the
// observation API. The object dictionary and SDO server are in drive_emulator_sdo.cpp, the
// CiA 402 state machine in drive_emulator_cia402.cpp, SYNC, the PDOs and the plant in
// drive_emulator_pdo.cpp, the fault injection in drive_emulator_faults.cpp.

#include "hapticon/device/canopen/drive_emulator.hpp"

#include <poll.h>
#include <time.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "canopen/drive_emulator_detail.hpp"
#include "hapticon/device/sim/sim_device.hpp"

namespace hapticon::device {

using namespace canopen;
using namespace detail;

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
  so.plant_model = options_.plant_model;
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
  b.lost_handled = false;
  if (options_.persist && b.powered) {
    // Still powered: the new master finds the drives as the last one left them.
    b.bus_off = false;
    return;
  }
  b.powered = true;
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
      options_.lockstep ? static_cast<double>(bus.syncs) / options_.rate_hz : monotonic();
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
  // ppoll: a sub-millisecond timeout sleeps that long instead of rounding to a busy poll.
  const double wait = std::max(0.0, timeout_s);
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(wait);
  ts.tv_nsec = static_cast<long>((wait - static_cast<double>(ts.tv_sec)) * 1e9);
  const int r = ::ppoll(fds.data(), fds.size(), &ts, nullptr);
  std::lock_guard lock(mutex_);
  for (auto& b : buses_) {
    if (b->channel && b->channel->closed() && !b->lost_handled) masterLost(*b);
  }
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
    const double now = monotonic();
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

void DriveEmulator::masterLost(Bus& bus) {
  bus.lost_handled = true;
  if (!options_.persist) return;  // the next connection is a power-on anyway
  for (Node& n : bus.nodes) {
    n.target = 0;
    n.latched = 0;
    n.pending_has.fill(false);
    if (n.state == DriveState::OperationEnabled || n.state == DriveState::QuickStopActive) {
      n.state = DriveState::Fault;
      n.error_register |= 0x10;  // communication error
    }
    n.nmt = NmtState::PreOperational;
  }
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

void DriveEmulator::sendHeartbeat(Bus& bus, Node& n) {
  if (n.heartbeat_stopped) return;
  transmit(bus, makeFrame(kHeartbeat + static_cast<std::uint32_t>(n.drive.node_id),
                          {static_cast<std::uint8_t>(n.nmt)}));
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
