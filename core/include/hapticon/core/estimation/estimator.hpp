// SPDX-License-Identifier: MIT
#pragma once
// Velocity/acceleration estimators (docs/estimation.md): one interface, a string-keyed factory.
//
// Threads: an Estimator instance belongs to one thread (the engine's worker, or an offline run).
// step() is real-time safe: no allocation, no lock, no I/O. setParameter() may be called between
// steps by the owning thread (the engine applies mailbox changes between cycles); the schema
// (parameters()) is immutable after construction and may be read from any thread.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "hapticon/core/model/device_model.hpp"
#include "hapticon/core/model/types.hpp"

namespace hapticon::core {

// One tunable parameter: documented with its unit and default, and its sensible range for a
// logarithmic slider.
struct ParameterInfo {
  std::string key;          // e.g. "sigma_q"
  std::string unit;         // e.g. "rad", "N·m/s^0.5"
  std::string description;  // one line
  double default_value = 0.0;
  double min_value = 0.0;
  double max_value = 0.0;
  bool log_scale = true;
  bool resets_state = false;  // changing it restarts the filter (e.g. a window length)
  // The self-tuning may change it (when `adapt` is 1 and the key is not pinned).
  bool adaptive = false;
};

// One sample in: time [s], measured joint positions [rad] (7: joint 7 is the gripper), commanded
// motor torques [N·m] (7).
struct EstimatorInput {
  double t = 0.0;
  Vec7 q_meas = Vec7::Zero();
  Vec7 tau_m = Vec7::Zero();
};

// Why the divergence guard last restarted an estimator (docs/estimators.md, "Divergence guard").
enum class RestartReason : std::uint8_t {
  None = 0,        // never restarted
  NonFinite,       // a non-finite state, covariance or output
  Velocity,        // |qd_hat| beyond the guard's speed bound
  Acceleration,    // |qdd_hat| beyond the torque / smallest-inertia bound
  ExternalTorque,  // |tau_ext_hat| beyond the guard's multiple of the torque limit
  Position,        // |q_hat - q_meas| beyond the joint's range of travel
  Covariance,      // the state covariance is not symmetric positive definite
  Innovation,      // NIS far beyond its bounds for many consecutive samples
};
// Lower-case name ("none", "non-finite", "velocity", ...): a string literal.
const char* toString(RestartReason reason);
// Every reason, in the enum's order (None first).
inline constexpr RestartReason kRestartReasons[] = {
    RestartReason::None,         RestartReason::NonFinite,      RestartReason::Velocity,
    RestartReason::Acceleration, RestartReason::ExternalTorque, RestartReason::Position,
    RestartReason::Covariance,   RestartReason::Innovation};

// Estimates out, for all 7 joints (the gripper by a per-joint filter).
struct EstimatorOutput {
  Vec7 q = Vec7::Zero();        // [rad]
  Vec7 qd = Vec7::Zero();       // [rad/s]
  Vec7 qdd = Vec7::Zero();      // [rad/s²]
  Vec6 tau_ext = Vec6::Zero();  // estimated external torque [N·m], where the estimator has one
  bool has_tau_ext = false;
  // Innovation y - Z x^- [rad] and its covariance S = Z P^- Z^T + V [rad²] (joints 1-6), where
  // the estimator has one; NIS = innovation^T S^-1 innovation.
  Vec6 innovation = Vec6::Zero();
  Mat6 innovation_cov = Mat6::Identity();
  bool has_innovation = false;
  double nis = 0.0;
  bool valid = false;  // false until the estimator has enough samples, or after a model error
  // Divergence guard: restarts from the measurement since construction (reset() does not count
  // and does not clear it), the reason of the last one, and whether this step restarted (then
  // valid is false and q = q_meas, qd = qdd = tau_ext = 0).
  std::uint32_t restarts = 0;
  RestartReason last_restart = RestartReason::None;
  bool restarted = false;
};

// What a Kalman-type estimator's state covariance looks like (diagnostics: tests, the soak
// command). The smallest eigenvalue of P itself and of its correlation matrix (P scaled to a
// unit diagonal: scale-free, so filters with states of very different units compare); for an
// estimator made of several small filters, the minimum over them. States a filter has dropped
// (zero prior and zero noise, e.g. ti-kf's bias) are left out.
struct CovarianceSummary {
  bool applicable = false;  // the estimator has a state covariance
  double min_eigenvalue = 0.0;
  double min_correlation_eigenvalue = 0.0;
  double max_asymmetry = 0.0;  // max |P_ij - P_ji| / sqrt(P_ii P_jj)
};

// Self-tuning state of an estimator (docs/estimators.md, "Self-tuning").
struct SelfTuneStatus {
  bool supported = false;     // the estimator can tune itself (it has the `adapt` parameter)
  bool enabled = false;       // `adapt` is 1
  bool held = false;          // holdAdaptation(true): the values are kept as they are
  bool async = false;         // setAsyncTuning(true)
  std::uint32_t tunes = 0;    // results applied since construction
  std::uint32_t late = 0;     // of which applied after the sample they were due at
  std::uint32_t skipped = 0;  // windows dropped because the last search was still running
  double last_tune_t = -1.0;  // sample time [s] at which the last result was applied (-1: none)
  double search_cpu_s = 0.0;  // thread CPU time spent in the searches [s] (all threads)
};

class Estimator {
 public:
  virtual ~Estimator() = default;
  Estimator(const Estimator&) = delete;
  Estimator& operator=(const Estimator&) = delete;

  // Factory key, e.g. "nmkf".
  virtual std::string_view name() const = 0;
  // Parameter schema (fixed after construction).
  virtual const std::vector<ParameterInfo>& parameters() const = 0;
  // Current value of a parameter; throws std::invalid_argument for an unknown key.
  double parameter(std::string_view key) const;
  // The value of schema entry `index` (NaN for an index out of range). Never throws or allocates.
  virtual double parameterAt(std::size_t index) const noexcept = 0;
  // Index of `key` in parameters(), or -1 when there is none. Never allocates.
  int parameterIndex(std::string_view key) const noexcept;
  // nullptr when `value` may be set on schema entry `index` (an index of parameters(), a finite
  // value within [min_value, max_value]), else why not (a string literal). Never allocates.
  const char* parameterRefusal(std::size_t index, double value) const noexcept;
  // Sets a parameter by key (control side, offline runs): throws std::invalid_argument naming the
  // estimator, the key and the range for an unknown key or a refused value (parameterRefusal),
  // else setParameterAt.
  void setParameter(std::string_view key, double value);
  // Sets schema entry `index` to `value` without resetting the filter state unless the parameter
  // says so. Real-time (the engine's worker applies a parameter command with it, the control side
  // having checked the value with parameterRefusal when it was posted): never throws, never
  // allocates; a refused index or value changes nothing and returns false.
  virtual bool setParameterAt(std::size_t index, double value) noexcept = 0;
  // Restarts the estimate from the given positions at rest.
  virtual void reset(const Vec7& q0) = 0;
  // One sample: real-time safe, no allocation.
  virtual void step(const EstimatorInput& in, EstimatorOutput& out) = 0;
  // The state covariance now (not real-time: eigen-decompositions; allocation-free). Estimators
  // without one report applicable = false.
  virtual CovarianceSummary covarianceSummary() const { return {}; }

  // ---- Self-tuning (docs/estimators.md, "Self-tuning"). The Kalman filters (nmkf, ekf, ti-kf,
  // kf-pll) have a parameter `adapt` (1 by default): every `adapt_window_s` of samples they
  // search their adaptive parameters (ParameterInfo::adaptive) on that window of measurements
  // (the auto-tune's multi-step prediction-error criterion, no ground truth) and apply the
  // result `adapt_delay_s` after the window closed. The others report supported = false and
  // ignore these calls.
  //
  // setParameter() on an adaptive key pins it: the explicit value (an operator's, a preset's)
  // wins over the adaptation until releaseParameter(key); unknown keys throw
  // std::invalid_argument. pinnedAt, releaseParameterAt and releaseAll() are the worker's:
  // they never throw and never allocate (an index out of range is ignored). Call between steps on
  // the owning thread.
  //
  // The defaults below are those of an estimator without self-tuning (nothing pinned, calls
  // ignored), so test doubles and other estimators need not implement them.
  bool pinned(std::string_view key) const;  // throws std::invalid_argument for an unknown key
  virtual bool pinnedAt(std::size_t /*index*/) const noexcept { return false; }
  void releaseParameter(std::string_view key);
  virtual void releaseParameterAt(std::size_t /*index*/) noexcept {}
  void releaseAll() noexcept;
  // Keeps the adapted values as they are without changing `adapt` (the engine while force output
  // is on). Real-time safe.
  virtual void holdAdaptation(bool /*hold*/) {}
  virtual SelfTuneStatus selfTuneStatus() const { return {}; }
  // Where the search runs. Synchronous (the default): on the owning thread, inside the step()
  // that closes a window, so an offline run is deterministic (its CPU time is counted in
  // SelfTuneStatus::search_cpu_s, not as step cost). Asynchronous: step() only hands the window
  // over (no allocation, no lock) and some other thread must call runPendingTune(); the result
  // is still applied at its due sample when it is ready by then (the same estimates as the
  // synchronous run), else as soon as it is (counted in `late`). Call before the first step.
  virtual void setAsyncTuning(bool /*async*/) {}
  // Asynchronous mode, from one other thread (the engine's tuning thread): runs the search
  // posted by step(), if any, and returns whether it ran one. Allocates; not real-time. Safe to
  // call concurrently with step() on the owning thread, never concurrently with itself.
  virtual bool runPendingTune() { return false; }

 protected:
  Estimator() = default;
};

// Names the factory knows, in a stable order ("nmkf" first).
std::vector<std::string> estimatorNames();
// Creates an estimator for `model` at sample rate `rate_hz` [Hz] with default parameters (taken
// from the device description: encoder resolution and accuracy, model uncertainty). Throws
// std::invalid_argument naming the unknown estimator and listing the known ones.
std::unique_ptr<Estimator> makeEstimator(std::string_view name, const DeviceModel& model,
                                         double rate_hz);
// As makeEstimator, with the self-tuning off (`adapt` = 0 where the estimator has it): the
// fixed-tuning filter that searches, truth-tune and comparisons evaluate.
std::unique_ptr<Estimator> makeFixedEstimator(std::string_view name, const DeviceModel& model,
                                              double rate_hz);
// Whether `e` has a parameter `key`.
bool hasParameter(const Estimator& e, std::string_view key);

}  // namespace hapticon::core
