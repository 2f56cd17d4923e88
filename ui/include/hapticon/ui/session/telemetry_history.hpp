// SPDX-License-Identifier: MIT
#pragma once
// TelemetryHistory: the console's memory of the engine's telemetry, the last N samples at the
// engine's rate (N fixed at construction or reset(); EngineController sizes it to 60 s, at most
// kMaxHistorySamples), one ring buffer per signal, all sharing one time base. It is the single
// source the plots and panels read (the live plots, the device readouts, and the estimation
// tuning panel: measured q, every estimator's q̂ / q̂̇ / q̂̈ and the ground truth).
//
// Samples are addressed by a sequence number that only grows (seq of the k-th sample appended
// since the last reset() is k), so a consumer remembers the last seq it read and asks for the
// newer ones; samples older than firstSequence() have been overwritten.
// Values are stored as float in SI units (rad, rad/s, rad/s², N·m, m); a value that is not
// available in a sample (no ground truth, an invalid estimate or handle pose, an unused
// comparison slot) is stored as NaN. Comparison-slot buffers are allocated the first time that
// slot is active.
//
// Plain C++ (no Qt). Threads: GUI thread only (EngineController appends in its timer).

#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "hapticon/core/engine/telemetry.hpp"

namespace hapticon::ui {

inline constexpr std::size_t kMaxHistorySamples = std::size_t(1) << 17;  // 32.8 s at 4 kHz

enum class Quantity : std::uint8_t {
  MeasuredQ,       // q_meas [rad], 7
  TrueQ,           // ground truth q [rad], 7
  TrueQd,          // [rad/s], 7
  TrueQdd,         // [rad/s²], 7
  EstimateQ,       // estimator q̂ [rad], 7 (slot: -1 primary, 0.. comparison)
  EstimateQd,      // [rad/s], 7
  EstimateQdd,     // [rad/s²], 7
  Torque,          // motor torque [N·m], 7: written, on a replay the recorded one (tau_motor)
  HandlePosition,  // from the primary estimate, base frame [m], 3 (x, y, z)
  TrueTauExt,      // [N·m], 6
  EstimateTauExt,  // [N·m], 6 (per slot; NaN unless the estimator estimates it)
  Nis,             // normalised innovation squared, 1 (per slot; NaN without innovation)
  Innovation,      // innovation / its std, nu_j / sqrt(S_jj), 6 (per slot; NaN without one)
  HandleTwist,     // from the primary estimate, base frame: v [m/s] (0-2), omega [rad/s] (3-5)
  HandleAccel,     // a [m/s²] (0-2), alpha [rad/s²] (3-5), base frame
  TorqueInput,     // the estimators' motor-torque input [N·m], 7 (TelemetrySample::tau_input)
  // Time-domain passivity per rendering path, 2 (0 the control law's environment, 1 the command
  // path); NaN while the path is not observed:
  PassivityEnergy,  // the observer's total energy [J] (>= 0: passive)
  PassivityPower,   // the controller's dissipated power [W]
};

// Number of components of a quantity (7 joints, 3 coordinates, 6 joints or twist entries, 2
// rendering paths, or 1).
int componentCount(Quantity q);
// True for the per-estimator quantities (EstimateQ .. Innovation, but not the base ones).
bool perEstimator(Quantity q);
// SI unit of a quantity ("rad", "rad/s", "rad/s²", "N·m", "m", "").
const char* siUnit(Quantity q);

struct SignalId {
  Quantity quantity = Quantity::MeasuredQ;
  int index = 0;  // 0-based joint or coordinate
  int slot = -1;  // per-estimator quantities: -1 primary, 0..kMaxComparisonEstimators-1
  bool operator==(const SignalId&) const = default;
};
// Column-style name: "qm3", "q3", "qd3", "qdd3", "est_q3" (primary) / "cmp2_q3" (slot 2),
// "tau3", "handle_x", "handle_vx" / "handle_wx", "handle_ax" / "handle_alphax", "text3",
// "est_text3", "est_nis", "est_innov3", "tau_in3", "pc_energy_env" / "pc_energy_ext",
// "pc_power_env" / "pc_power_ext".
std::string signalName(SignalId id);

class TelemetryHistory {
 public:
  // Capacity in samples, 1..kMaxHistorySamples (clamped).
  explicit TelemetryHistory(std::size_t capacity = 1000);

  // Forgets everything and sets a new capacity (clamped to 1..kMaxHistorySamples).
  void reset(std::size_t capacity);
  void clear() { reset(capacity_); }

  void append(const core::TelemetrySample& s);
  // Incremented by every reset()/clear(), so consumers notice the history started over.
  std::uint64_t generation() const { return generation_; }

  std::size_t capacity() const { return capacity_; }
  std::size_t size() const { return static_cast<std::size_t>(end_ - first()); }
  bool empty() const { return end_ == first(); }
  // Sequence numbers: samples [firstSequence(), endSequence()) are held.
  std::uint64_t firstSequence() const { return first(); }
  std::uint64_t endSequence() const { return end_; }
  // Samples lost because the ring was full when they were appended (overwritten before anyone
  // read them is not known here; this counts every overwrite).
  std::uint64_t overwritten() const { return first(); }

  // Accessors for a held sequence number (firstSequence() <= seq < endSequence()).
  double time(std::uint64_t seq) const { return t_[slotOf(seq)]; }
  float value(SignalId id, std::uint64_t seq) const;
  core::DeviceState state(std::uint64_t seq) const {
    return static_cast<core::DeviceState>(state_[slotOf(seq)]);
  }
  bool forceEnabled(std::uint64_t seq) const { return force_[slotOf(seq)] != 0; }
  double newestTime() const { return empty() ? 0.0 : time(end_ - 1); }
  double oldestTime() const { return empty() ? 0.0 : time(first()); }

  // Whether the buffers of a signal exist (always for the base quantities and the primary
  // estimate; a comparison slot once it has been active).
  bool has(SignalId id) const;
  // True once any sample of the slot (-1 primary) was active.
  bool slotSeen(int slot) const;

  // The held samples with t0 <= t <= t1, as a sequence range [first, second) (binary search).
  std::pair<std::uint64_t, std::uint64_t> range(double t0, double t1) const;
  // Calls f(double t, float v) for every held sample with from <= seq < to (clamped to what is
  // held), oldest first.
  template <typename F>
  void forEach(SignalId id, std::uint64_t from, std::uint64_t to, F&& f) const {
    const std::vector<float>* buf = buffer(id);
    if (buf == nullptr) return;
    if (from < first()) from = first();
    if (to > end_) to = end_;
    for (std::uint64_t s = from; s < to; ++s) {
      const std::size_t k = slotOf(s);
      f(t_[k], (*buf)[k]);
    }
  }
  // The samples of one signal with t0 <= t <= t1, appended to times and values (SI units).
  void copy(SignalId id, double t0, double t1, std::vector<double>& times,
            std::vector<double>& values) const;

 private:
  std::uint64_t first() const { return end_ > capacity_ ? end_ - capacity_ : 0; }
  std::size_t slotOf(std::uint64_t seq) const { return static_cast<std::size_t>(seq % capacity_); }
  const std::vector<float>* buffer(SignalId id) const;
  std::vector<float>* buffer(SignalId id);
  void ensureSlot(int slot);  // allocates a comparison slot's buffers (NaN-filled)

  std::size_t capacity_ = 1;
  std::uint64_t end_ = 0;
  std::uint64_t generation_ = 0;
  std::vector<double> t_;
  std::vector<std::uint8_t> state_;
  std::vector<std::uint8_t> force_;
  // Base quantities (MeasuredQ .. Torque, HandlePosition, TrueTauExt, HandleTwist, HandleAccel),
  // by component.
  std::vector<std::vector<float>> base_;
  // Per-estimator quantities, [slot + 1][component block]: empty until the slot is seen.
  std::vector<std::vector<std::vector<float>>> estimator_;
  std::vector<bool> slot_seen_;
};

}  // namespace hapticon::ui
