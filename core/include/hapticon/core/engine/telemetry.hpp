// SPDX-License-Identifier: MIT
#pragma once
// Telemetry: one plain TelemetrySample per engine cycle, broadcast to every subscriber through
// its own lock-free SPSC ring (one ring per consumer: the UI, the recorder, a stream...), so a
// slow consumer loses its own samples (counted in dropped()) and never slows the engine or the
// other consumers.
//
// Threads: the engine's worker thread is the only producer (TelemetryHub::publish). Each
// TelemetrySubscription is consumed by one thread (pop/drain); subscribe and unsubscribe run on
// control threads, at any time, also while the engine runs. A subscription may outlive the
// engine (the hub is shared).

#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>

#include "hapticon/core/engine/device_lifecycle.hpp"
#include "hapticon/core/engine/external_wrench.hpp"
#include "hapticon/core/engine/safety.hpp"
#include "hapticon/core/estimation/estimator.hpp"
#include "hapticon/core/haptics/passivity.hpp"
#include "hapticon/core/util/spsc_ring.hpp"
#include "hapticon/core/model/types.hpp"

namespace hapticon::core {

inline constexpr int kMaxComparisonEstimators = 8;  // comparison slots beside the primary
// The console may hold one each for its history, the UDP streams, a recording, the haptic scene,
// DDS and the CLI's monitors; an empty slot costs the worker one atomic load per cycle.
inline constexpr int kMaxTelemetrySubscribers = 8;
inline constexpr std::size_t kTelemetryRingCapacity = 2048;  // per subscriber (0.5 s at 4 kHz)
// Parameter values of the primary estimator carried in every sample (the first ones of its
// schema; the reference estimators have at most 16).
inline constexpr std::size_t kSelfTuneTelemetryValues = 24;

// The primary estimator's self-tuning in a cycle (Estimator::selfTuneStatus, docs/estimators.md,
// "Self-tuning"), with the values of its parameters in force: the receiver maps index i to the
// key of schema entry i (Engine::estimatorParameters(-1) for the sample's estimator_epoch).
// Float values keep the sample small; they are for display, never for setting a parameter.
struct SelfTuneTelemetry {
  bool supported = false;         // the estimator can tune itself
  bool enabled = false;           // its `adapt` is 1
  bool held = false;              // the values are held (force output on, see adapt_with_force)
  bool async = false;             // the searches run on the engine's tuning thread
  bool adapt_with_force = false;  // the engine lets it adapt while force output is on
  std::uint8_t value_count = 0;   // entries of `values` in use: min(schema size, capacity)
  std::uint32_t pinned_mask = 0;  // bit i: schema entry i pinned by an explicit value
  std::uint32_t tunes = 0;        // results applied
  std::uint32_t late = 0;         // of which applied after their due sample
  std::uint32_t skipped = 0;      // windows dropped while a search was still pending
  double last_tune_t = -1.0;      // device time of the last result applied [s] (-1: none)
  std::array<float, kSelfTuneTelemetryValues> values{};  // in the schema's units
};
static_assert(kSelfTuneTelemetryValues <= 32, "pinned_mask has 32 bits");


// One estimator's output in a cycle.
struct EstimateTelemetry {
  bool active = false;      // a comparison slot holds an estimator
  bool valid = false;       // EstimatorOutput::valid
  Vec7 q = Vec7::Zero();    // [rad]
  Vec7 qd = Vec7::Zero();   // [rad/s]
  Vec7 qdd = Vec7::Zero();  // [rad/s²]
  bool has_tau_ext = false;
  Vec6 tau_ext = Vec6::Zero();  // [N·m]
  double nis = 0.0;             // normalised innovation squared, when the estimator has one
  // Innovation of joints 1-6 normalised by its own standard deviation, nu_j / sqrt(S_jj)
  // (dimensionless; white and of unit variance for a well-tuned filter), when it has one.
  bool has_innovation = false;
  Vec6 innovation_norm = Vec6::Zero();
  // Divergence guard (EstimatorOutput): restarts since the estimator was built, the last one's
  // reason, and whether this cycle's step restarted.
  std::uint32_t restarts = 0;
  RestartReason last_restart = RestartReason::None;
  bool restarted = false;
};

struct TelemetrySample {
  double t = 0.0;           // device time [s]
  std::uint64_t cycle = 0;  // engine cycle index since start (0-based)

  // Measurement.
  Vec7 q_meas = Vec7::Zero();       // [rad]
  bool measurement_usable = false;  // fed to the estimators this cycle
  std::uint8_t read_status = 0;     // IoStatus of the read
  // Missed samples (a read that is NoData or flags a joint invalid, within the tolerated count):
  // the cycle ran on the primary estimate predicted to its time and wrote the last fresh torque
  // scaled toward zero. late_used: a late sample (an earlier cycle's, in after its wait) was fed
  // to the estimators at its own time in this cycle.
  bool predicted = false;
  bool late_used = false;
  std::uint32_t missed_run = 0;    // consecutive cycles without a fresh sample, this one included
  std::uint64_t missed_total = 0;  // cycles without a fresh sample since connect
  std::uint32_t longest_gap = 0;   // longest missed_run since connect [cycles] (x period: [s])

  // Estimates: the primary (feeds the control law) and the comparison slots; names in
  // Engine::estimatorTable(), valid for samples with the same estimator_epoch. In a predicted
  // cycle the primary's q and qd are the prediction the control law and the checks used.
  EstimateTelemetry primary;
  std::array<EstimateTelemetry, kMaxComparisonEstimators> comparison;
  std::uint64_t estimator_epoch = 0;
  SelfTuneTelemetry self_tune;  // the primary's

  // Commands.
  Vec7 tau = Vec7::Zero();          // torque written this cycle [N·m] (zero unless enabled)
  Vec7 tau_gravity = Vec7::Zero();  // gravity-compensation part of the demand [N·m]
  // The motor torque held over [t, t + 1/rate) [N·m]: tau, or on a replay the recorded torque
  // (DeviceSample::recorded). The recorder writes it as its tau columns.
  Vec7 tau_motor = Vec7::Zero();
  // The estimators' motor-torque input this cycle [N·m] (DeviceSample::tau, else the last tau).
  Vec7 tau_input = Vec7::Zero();
  Vec6 env_wrench = Vec6::Zero();  // virtual-environment wrench at the handle (f [N]; n [N·m])
  // The external wrench command (external_wrench.hpp): demanded, applied (rendered on top of
  // env_wrench), its sender, age and counters.
  ExternalWrenchTelemetry external;
  // Time-domain passivity of each rendering path this cycle (haptics/passivity.hpp): the energy
  // that flowed from the handle into it (>= 0: passive), the controller's damping, force and
  // dissipated power. The environment is the control law's wall and spring (its correction is
  // in env_wrench); the external path is the command path (its correction is added to
  // external.applied when rendered).
  PassivityTelemetry passivity_environment;
  PassivityTelemetry passivity_external;
  bool wall_contact = false;
  std::uint8_t saturated_mask = 0;  // bit i: joint i clamped to its torque limit

  // Handle, from the primary estimate (base frame): position [m], rotation R = Rz Ry Rx, twist
  // (v [m/s]; omega [rad/s]) = J_h q_dot, acceleration (a [m/s²]; alpha [rad/s²]) =
  // J_h q_ddot + J_h_dot q_dot, J_h_dot q_dot exact (handleKinematics).
  bool handle_valid = false;
  Vec3 handle_position = Vec3::Zero();
  Mat3 handle_rotation = Mat3::Identity();
  Vec6 handle_twist = Vec6::Zero();
  Vec6 handle_accel = Vec6::Zero();

  // Ground truth (simulated device only): state at t, forward-dynamics acceleration at the
  // written torque, external torque on joints 1-6 and the external wrench at the handle.
  bool has_truth = false;
  Vec7 true_q = Vec7::Zero();
  Vec7 true_qd = Vec7::Zero();
  Vec7 true_qdd = Vec7::Zero();
  Vec6 true_tau_ext = Vec6::Zero();
  Vec6 true_wrench = Vec6::Zero();

  // Timing of this cycle [s]: time since the previous cycle's wake-up (nominal in free-run),
  // compute time from wake-up to publication, lateness of the wake-up.
  double period = 0.0;
  double compute = 0.0;
  double wake_latency = 0.0;
  bool deadline_missed = false;
  // CLOCK_MONOTONIC at the start of this cycle, just before the device read [s]: the host's time
  // of the encoder sample, for latency measured by a consumer on the same machine (streams).
  double t_mono = 0.0;

  // Flags.
  DeviceState state = DeviceState::Disconnected;
  FaultCode fault = FaultCode::None;  // active fault (None unless state == Fault)
  bool force_enabled = false;
  bool program_active = false;  // a TorqueProgram (e.g. the calibration) drives the device
};

using TelemetryRing = SpscRing<TelemetrySample, kTelemetryRingCapacity>;

class TelemetryHub;

// A consumer's end. pop()/drain() from one thread; the destructor unsubscribes.
class TelemetrySubscription {
 public:
  ~TelemetrySubscription();
  TelemetrySubscription(const TelemetrySubscription&) = delete;
  TelemetrySubscription& operator=(const TelemetrySubscription&) = delete;

  bool pop(TelemetrySample& out) { return ring_->tryPop(out); }
  // Calls f(const TelemetrySample&) for up to max queued samples, oldest first; returns the count.
  template <typename F>
  std::size_t drain(F&& f, std::size_t max = kTelemetryRingCapacity) {
    std::size_t n = 0;
    while (n < max && ring_->tryPop(scratch_)) {
      f(static_cast<const TelemetrySample&>(scratch_));
      ++n;
    }
    return n;
  }
  std::size_t queued() const { return ring_->size(); }
  std::uint64_t dropped() const { return ring_->dropped(); }   // lost because this consumer lagged
  std::uint64_t delivered() const { return ring_->pushed(); }  // accepted into this ring

 private:
  friend class TelemetryHub;
  TelemetrySubscription(std::shared_ptr<TelemetryHub> hub, int slot);

  std::shared_ptr<TelemetryHub> hub_;
  int slot_;
  std::unique_ptr<TelemetryRing> ring_;
  TelemetrySample scratch_;
};

// The broadcast point. Created by the engine; shared with its subscriptions.
class TelemetryHub : public std::enable_shared_from_this<TelemetryHub> {
 public:
  // Control thread: a new subscription, or nullptr when all kMaxTelemetrySubscribers are taken.
  std::unique_ptr<TelemetrySubscription> subscribe();
  // Worker thread: copies s into every subscriber's ring. Real-time safe.
  void publish(const TelemetrySample& s) noexcept;
  int subscribers() const;

 private:
  friend class TelemetrySubscription;
  void unsubscribe(int slot);

  std::mutex control_mutex_;  // control threads only; publish() never takes it
  std::array<std::atomic<TelemetryRing*>, kMaxTelemetrySubscribers> rings_{};
  std::atomic<std::uint64_t> publish_seq_{0};  // odd while publish() runs
};

}  // namespace hapticon::core
