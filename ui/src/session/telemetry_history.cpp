// SPDX-License-Identifier: MIT
#include "hapticon/ui/session/telemetry_history.hpp"

#include <algorithm>
#include <limits>

namespace hapticon::ui {

namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
// MeasuredQ..TrueQdd, Torque, HandlePosition, TrueTauExt, HandleTwist, HandleAccel, TorqueInput,
// PassivityEnergy, PassivityPower
constexpr int kBaseCount = 7 * 5 + 3 + 6 + 6 + 6 + 7 + 2 + 2;
constexpr int kEstimatorCount = 7 * 3 + 6 + 1 + 6;  // EstimateQ..Qdd, TauExt, Nis, Innovation

// Offset of a base quantity's first component in base_, or -1 for a per-estimator one.
int baseOffset(Quantity q) {
  switch (q) {
    case Quantity::MeasuredQ:
      return 0;
    case Quantity::TrueQ:
      return 7;
    case Quantity::TrueQd:
      return 14;
    case Quantity::TrueQdd:
      return 21;
    case Quantity::Torque:
      return 28;
    case Quantity::HandlePosition:
      return 35;
    case Quantity::TrueTauExt:
      return 38;
    case Quantity::HandleTwist:
      return 44;
    case Quantity::HandleAccel:
      return 50;
    case Quantity::TorqueInput:
      return 56;
    case Quantity::PassivityEnergy:
      return 63;
    case Quantity::PassivityPower:
      return 65;
    default:
      return -1;
  }
}

int estimatorOffset(Quantity q) {
  switch (q) {
    case Quantity::EstimateQ:
      return 0;
    case Quantity::EstimateQd:
      return 7;
    case Quantity::EstimateQdd:
      return 14;
    case Quantity::EstimateTauExt:
      return 21;
    case Quantity::Nis:
      return 27;
    case Quantity::Innovation:
      return 28;
    default:
      return -1;
  }
}

template <int N>
void put(std::vector<std::vector<float>>& bufs, int offset, std::size_t k,
         const Eigen::Matrix<double, N, 1>& v, bool available) {
  for (int i = 0; i < N; ++i) {
    bufs[static_cast<std::size_t>(offset + i)][k] = available ? static_cast<float>(v(i)) : kNaN;
  }
}

// The passivity observer's total energy [J] and the controller's power [W] per rendering path
// (0 the environment, 1 the command path); NaN while the path is not observed.
void putPassivity(std::vector<std::vector<float>>& bufs, std::size_t k,
                  const core::TelemetrySample& s) {
  const core::PassivityTelemetry* paths[2] = {&s.passivity_environment, &s.passivity_external};
  for (int i = 0; i < 2; ++i) {
    const core::PassivityTelemetry& p = *paths[i];
    bufs[static_cast<std::size_t>(63 + i)][k] =
        p.observing ? static_cast<float>(p.energy_total) : kNaN;
    bufs[static_cast<std::size_t>(65 + i)][k] = p.observing ? static_cast<float>(p.power) : kNaN;
  }
}

void putEstimate(std::vector<std::vector<float>>& bufs, std::size_t k,
                 const core::EstimateTelemetry& e) {
  const bool ok = e.active && e.valid;
  put<7>(bufs, 0, k, e.q, ok);
  put<7>(bufs, 7, k, e.qd, ok);
  put<7>(bufs, 14, k, e.qdd, ok);
  put<6>(bufs, 21, k, e.tau_ext, ok && e.has_tau_ext);
  bufs[27][k] = ok && e.has_innovation ? static_cast<float>(e.nis) : kNaN;
  put<6>(bufs, 28, k, e.innovation_norm, ok && e.has_innovation);
}

}  // namespace

int componentCount(Quantity q) {
  switch (q) {
    case Quantity::HandlePosition:
      return 3;
    case Quantity::TrueTauExt:
    case Quantity::EstimateTauExt:
    case Quantity::Innovation:
    case Quantity::HandleTwist:
    case Quantity::HandleAccel:
      return 6;
    case Quantity::Nis:
      return 1;
    case Quantity::PassivityEnergy:
    case Quantity::PassivityPower:
      return 2;
    default:
      return 7;
  }
}

bool perEstimator(Quantity q) {
  return estimatorOffset(q) >= 0;
}

const char* siUnit(Quantity q) {
  switch (q) {
    case Quantity::MeasuredQ:
    case Quantity::TrueQ:
    case Quantity::EstimateQ:
      return "rad";
    case Quantity::TrueQd:
    case Quantity::EstimateQd:
      return "rad/s";
    case Quantity::TrueQdd:
    case Quantity::EstimateQdd:
      return "rad/s\u00b2";
    case Quantity::Torque:
    case Quantity::TorqueInput:
    case Quantity::TrueTauExt:
    case Quantity::EstimateTauExt:
      return "N\u00b7m";
    case Quantity::HandlePosition:
      return "m";
    case Quantity::Nis:
    case Quantity::Innovation:
      return "";
    case Quantity::HandleTwist:
      return "m/s, rad/s";
    case Quantity::HandleAccel:
      return "m/s\u00b2, rad/s\u00b2";
    case Quantity::PassivityEnergy:
      return "J";
    case Quantity::PassivityPower:
      return "W";
  }
  return "";
}

std::string signalName(SignalId id) {
  const std::string n = std::to_string(id.index + 1);
  std::string prefix = id.slot < 0 ? "est_" : "cmp" + std::to_string(id.slot) + "_";
  switch (id.quantity) {
    case Quantity::MeasuredQ:
      return "qm" + n;
    case Quantity::TrueQ:
      return "q" + n;
    case Quantity::TrueQd:
      return "qd" + n;
    case Quantity::TrueQdd:
      return "qdd" + n;
    case Quantity::Torque:
      return "tau" + n;
    case Quantity::TorqueInput:
      return "tau_in" + n;
    case Quantity::HandlePosition:
      return std::string("handle_") + "xyz"[std::clamp(id.index, 0, 2)];
    case Quantity::TrueTauExt:
      return "text" + n;
    case Quantity::EstimateQ:
      return prefix + "q" + n;
    case Quantity::EstimateQd:
      return prefix + "qd" + n;
    case Quantity::EstimateQdd:
      return prefix + "qdd" + n;
    case Quantity::EstimateTauExt:
      return prefix + "text" + n;
    case Quantity::Nis:
      return prefix + "nis";
    case Quantity::Innovation:
      return prefix + "innov" + n;
    case Quantity::HandleTwist:
    case Quantity::HandleAccel: {
      const int i = std::clamp(id.index, 0, 5);
      const char* linear = id.quantity == Quantity::HandleTwist ? "handle_v" : "handle_a";
      const char* angular = id.quantity == Quantity::HandleTwist ? "handle_w" : "handle_alpha";
      return std::string(i < 3 ? linear : angular) + "xyz"[i % 3];
    }
    case Quantity::PassivityEnergy:
      return id.index == 0 ? "pc_energy_env" : "pc_energy_ext";
    case Quantity::PassivityPower:
      return id.index == 0 ? "pc_power_env" : "pc_power_ext";
  }
  return "?";
}

TelemetryHistory::TelemetryHistory(std::size_t capacity) {
  reset(capacity);
}

void TelemetryHistory::reset(std::size_t capacity) {
  capacity_ = std::clamp<std::size_t>(capacity, 1, kMaxHistorySamples);
  end_ = 0;
  ++generation_;
  t_.assign(capacity_, 0.0);
  state_.assign(capacity_, 0);
  force_.assign(capacity_, 0);
  base_.assign(kBaseCount, std::vector<float>(capacity_, kNaN));
  estimator_.assign(core::kMaxComparisonEstimators + 1, {});
  estimator_[0].assign(kEstimatorCount, std::vector<float>(capacity_, kNaN));
  slot_seen_.assign(core::kMaxComparisonEstimators + 1, false);
}

void TelemetryHistory::ensureSlot(int slot) {
  auto& bufs = estimator_[static_cast<std::size_t>(slot + 1)];
  if (bufs.empty()) bufs.assign(kEstimatorCount, std::vector<float>(capacity_, kNaN));
}

void TelemetryHistory::append(const core::TelemetrySample& s) {
  const std::size_t k = slotOf(end_);
  t_[k] = s.t;
  state_[k] = static_cast<std::uint8_t>(s.state);
  force_[k] = s.force_enabled ? 1 : 0;
  put<7>(base_, 0, k, s.q_meas, true);
  put<7>(base_, 7, k, s.true_q, s.has_truth);
  put<7>(base_, 14, k, s.true_qd, s.has_truth);
  put<7>(base_, 21, k, s.true_qdd, s.has_truth);
  put<7>(base_, 28, k, s.tau_motor, true);
  put<3>(base_, 35, k, s.handle_position, s.handle_valid);
  put<6>(base_, 38, k, s.true_tau_ext, s.has_truth);
  put<6>(base_, 44, k, s.handle_twist, s.handle_valid);
  put<6>(base_, 50, k, s.handle_accel, s.handle_valid);
  put<7>(base_, 56, k, s.tau_input, true);
  putPassivity(base_, k, s);
  putEstimate(estimator_[0], k, s.primary);
  if (s.primary.active) slot_seen_[0] = true;
  for (int c = 0; c < core::kMaxComparisonEstimators; ++c) {
    const core::EstimateTelemetry& e = s.comparison[static_cast<std::size_t>(c)];
    auto& bufs = estimator_[static_cast<std::size_t>(c + 1)];
    if (e.active) {
      ensureSlot(c);
      slot_seen_[static_cast<std::size_t>(c + 1)] = true;
    }
    if (!bufs.empty()) putEstimate(bufs, k, e);
  }
  ++end_;
}

const std::vector<float>* TelemetryHistory::buffer(SignalId id) const {
  if (id.index < 0 || id.index >= componentCount(id.quantity)) return nullptr;
  const int b = baseOffset(id.quantity);
  if (b >= 0) return &base_[static_cast<std::size_t>(b + id.index)];
  if (id.slot < -1 || id.slot >= core::kMaxComparisonEstimators) return nullptr;
  const auto& bufs = estimator_[static_cast<std::size_t>(id.slot + 1)];
  if (bufs.empty()) return nullptr;
  return &bufs[static_cast<std::size_t>(estimatorOffset(id.quantity) + id.index)];
}

std::vector<float>* TelemetryHistory::buffer(SignalId id) {
  return const_cast<std::vector<float>*>(std::as_const(*this).buffer(id));
}

bool TelemetryHistory::has(SignalId id) const {
  return buffer(id) != nullptr;
}

bool TelemetryHistory::slotSeen(int slot) const {
  if (slot < -1 || slot >= core::kMaxComparisonEstimators) return false;
  return slot_seen_[static_cast<std::size_t>(slot + 1)];
}

float TelemetryHistory::value(SignalId id, std::uint64_t seq) const {
  const std::vector<float>* buf = buffer(id);
  if (buf == nullptr || seq < first() || seq >= end_) return kNaN;
  return (*buf)[slotOf(seq)];
}

std::pair<std::uint64_t, std::uint64_t> TelemetryHistory::range(double t0, double t1) const {
  // Lower bound of t0 and upper bound of t1 over the (non-decreasing) held times.
  auto lower = [&](double t, bool strict) {
    std::uint64_t lo = first();
    std::uint64_t hi = end_;
    while (lo < hi) {
      const std::uint64_t mid = lo + (hi - lo) / 2;
      const double tm = time(mid);
      if (strict ? tm <= t : tm < t) {
        lo = mid + 1;
      } else {
        hi = mid;
      }
    }
    return lo;
  };
  const std::uint64_t a = lower(t0, false);
  const std::uint64_t b = lower(t1, true);
  return {a, std::max(a, b)};
}

void TelemetryHistory::copy(SignalId id, double t0, double t1, std::vector<double>& times,
                            std::vector<double>& values) const {
  const auto [a, b] = range(t0, t1);
  forEach(id, a, b, [&](double t, float v) {
    times.push_back(t);
    values.push_back(static_cast<double>(v));
  });
}

}  // namespace hapticon::ui
