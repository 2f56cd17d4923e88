// SPDX-License-Identifier: MIT
// CanopenDevice's fault supervision: the latched fault and its detail, the causes that persist,
// and recover().

#include <cstdio>

#include "canopen/canopen_device_detail.hpp"
#include "hapticon/device/canopen/canopen_device.hpp"

namespace hapticon::device {

using namespace canopen;
using namespace detail;
using core::IoResult;
using core::IoStatus;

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
    } else if (reason == kReasonMissing) {
      std::snprintf(fault_detail_.data(), fault_detail_.size(),
                    "%s: node %d (joint %d) on %s: no TPDO for %d SYNCs in a row (tolerated %d)",
                    reason, n->drive.node_id, n->drive.joint + 1, b.spec.c_str(), n->missed_run,
                    max_missed_);
    } else {
      std::snprintf(fault_detail_.data(), fault_detail_.size(), "%s: node %d (joint %d) on %s",
                    reason, n->drive.node_id, n->drive.joint + 1, b.spec.c_str());
    }
  } else {
    std::snprintf(fault_detail_.data(), fault_detail_.size(), "%s", reason);
  }
  publish();
}

}  // namespace hapticon::device
