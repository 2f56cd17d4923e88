// SPDX-License-Identifier: MIT
// CanopenDevice's cyclic exchange: read() (frames, SYNC, the bounded wait for the TPDOs, the
// fault conditions) and write() (the CiA 402 sequencer and the RPDOs). Real-time path.

#include <poll.h>
#include <time.h>

#include <algorithm>
#include <array>
#include <cmath>

#include "canopen/canopen_device_detail.hpp"
#include "hapticon/device/canopen/canopen_device.hpp"

namespace hapticon::device {

using namespace canopen;
using namespace detail;
using core::IoResult;
using core::IoStatus;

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
  // Frames in before this SYNC answer earlier ones: a drive that missed the last cycle and
  // completes its TPDOs now hands in that cycle's positions late (at that cycle's time).
  sample.has_late = false;
  bool late_complete = false;
  for (auto& b : buses_) {
    drain(*b);
    for (Node& n : b->nodes) {
      const auto j = static_cast<std::size_t>(n.drive.joint);
      if (n.missed_run > 0 && !prev_valid_[j] && !n.length_error &&
          (n.received & n.expected) == n.expected) {
        prev_q_(n.drive.joint) = n.drive.toRadians(n.position);
        prev_valid_[j] = true;
        ++n.late;
        late_complete = true;
      }
      n.received = 0;
      n.length_error = false;
    }
  }
  if (late_complete) {
    bool all = true;
    for (const Node* n : by_joint_) {
      if (n != nullptr) all = all && prev_valid_[static_cast<std::size_t>(n->drive.joint)];
    }
    if (all) {
      sample.has_late = true;
      sample.late_t = prev_t_;
      sample.late_q = prev_q_;
      ++late_samples_;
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
        if (n.silent_cycles <= max_missed_ && (n.received & n.expected) != n.expected &&
            !n.length_error)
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
  // The estimators' torque: the drives' torque actual (0x6077) when every drive's TPDO has it.
  sample.has_tau = true;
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
      if (!n.has_torque_actual) sample.has_tau = false;
      if (got) {
        n.silent_cycles = 0;
        n.missed_run = 0;
        sample.q(n.drive.joint) = n.drive.toRadians(n.position);
        sample.valid[j] = true;
        prev_q_(n.drive.joint) = sample.q(n.drive.joint);
        if (n.has_torque_actual) sample.tau(n.drive.joint) = n.drive.fromPermille(n.torque_actual);
      } else {
        // A late sample within the tolerance; beyond it (or a wrong length) a fault.
        ++n.silent_cycles;
        ++n.missed;
        ++n.missed_run;
        n.longest_gap = std::max(n.longest_gap, n.missed_run);
        sample.valid[j] = false;
        all_positions = false;
        if (n.length_error) {
          note(kReasonLength, n.drive.joint);
        } else if (n.missed_run > max_missed_) {
          note(kReasonMissing, n.drive.joint);
        }
      }
      prev_valid_[j] = got;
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
  prev_t_ = t_;
  if (cycle_ % 10 == 0) publish();
  if (!all_positions) return {IoStatus::NoData, cause != nullptr ? cause : kReasonLate};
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

}  // namespace hapticon::device
