// SPDX-License-Identifier: MIT
// CanopenDevice's view API: the status snapshot for the console, the protocol-layer cost, the
// counters and the last error detail.

#include <algorithm>
#include <cmath>
#include <cstring>

#include "canopen/canopen_device_detail.hpp"
#include "hapticon/device/canopen/canopen_device.hpp"

namespace hapticon::device {

using namespace canopen;
using namespace detail;
using core::IoResult;
using core::IoStatus;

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
  s.max_missed = max_missed_;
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
      d.late_tpdos = n.late;
      d.missed_run = n.missed_run;
      d.longest_gap = n.longest_gap;
      d.longest_gap_s = n.longest_gap * period_;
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
  st.late_samples = late_samples_;
  st.max_missed = max_missed_;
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

}  // namespace hapticon::device
