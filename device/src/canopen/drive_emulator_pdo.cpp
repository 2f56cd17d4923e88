// SPDX-License-Identifier: MIT
// DriveEmulator's SYNC and PDOs and the coupling to the plant: a SYNC steps the plant, applies
// the synchronous RPDOs and sends the TPDOs.

#include <algorithm>
#include <chrono>
#include <thread>

#include "canopen/drive_emulator_detail.hpp"
#include "hapticon/device/canopen/drive_emulator.hpp"
#include "hapticon/device/sim/sim_device.hpp"

namespace hapticon::device {

using namespace canopen;
using namespace detail;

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
  // sample.q is the encoders' reading of the unit simulated (the true angle plus the unit's zero
  // offset and accuracy error), so the counts carry the unit's offsets, as a real drive's do.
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
      applyRpdo(n, i + 1, n.pending_data[k].data());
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
  applyRpdo(n, number, f.data.data());
}

void DriveEmulator::applyRpdo(Node& n, int number, const std::uint8_t* data) {
  const PdoConfig& cfg = n.rpdo[static_cast<std::size_t>(number - 1)];
  std::size_t off = 0;
  for (int e = 0; e < cfg.count; ++e) {
    const std::uint32_t entry = cfg.entries[static_cast<std::size_t>(e)];
    const auto index = static_cast<std::uint16_t>(entry >> 16);
    const int bytes = static_cast<int>(entry & 0xFF) / 8;
    std::uint32_t v = 0;
    for (int b = 0; b < bytes; ++b)
      v |= static_cast<std::uint32_t>(data[off + static_cast<std::size_t>(b)]) << (8 * b);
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

}  // namespace hapticon::device
