// SPDX-License-Identifier: MIT
#pragma once
// Soak run of an estimator: many steps on bounded random and adversarial input (encoder jumps,
// stuck readings, NaN samples, torques at and beyond the limits, bursts of repeated samples
// with irregular time stamps, sudden large steps in q, readings far outside the joint range),
// counting non-finite outputs, the divergence guard's restarts by reason, and the state
// covariance's smallest eigenvalues (docs/estimation-results.md, "Soak"). Used by the soak
// tests and `hapticon-cli soak`.
//
// Threads: runs on the calling thread. runSoak allocates nothing (the tests check it); the
// estimator is built by the caller.

#include <array>
#include <cstdint>
#include <iterator>

#include "hapticon/core/estimation/estimator.hpp"
#include "hapticon/core/model/device_model.hpp"

namespace hapticon::core {

struct SoakOptions {
  std::uint64_t steps = 200000;
  std::uint64_t seed = 1;
  double rate_hz = 1000.0;                // the estimator's rate (time stamps' mean step)
  std::uint64_t covariance_every = 1000;  // steps between covarianceSummary() samples
};

struct SoakResult {
  std::uint64_t steps = 0;
  std::uint64_t non_finite_outputs = 0;  // steps with a non-finite q, qd, qdd or tau_ext
  std::uint64_t invalid_outputs = 0;     // steps with valid == false
  std::uint64_t nan_inputs = 0;          // steps fed a non-finite position or torque
  std::uint64_t restarts = 0;            // steps with restarted == true
  std::array<std::uint64_t, std::size(kRestartReasons)> restarts_by_reason{};  // by RestartReason
  std::uint64_t restart_mismatches = 0;  // restarted steps whose q is not q_meas or rates not 0
  bool counter_consistent = true;        // EstimatorOutput::restarts equals the count seen
  // Covariance, sampled every covariance_every steps and after every restart (when the
  // estimator has one): minima of CovarianceSummary over the run.
  bool has_covariance = false;
  std::uint64_t covariance_checks = 0;
  double min_eigenvalue = 0.0;
  double min_correlation_eigenvalue = 0.0;
  double max_asymmetry = 0.0;
  double cpu_ns_per_step = 0.0;  // thread CPU time per step, covariance samples included
};

// Runs `estimator` (reset at the generator's first pose) for options.steps steps of the seeded
// adversarial input for `model` (joint limits, torque limits). Results depend on (estimator,
// model, options) only.
SoakResult runSoak(Estimator& estimator, const DeviceModel& model, const SoakOptions& options);

}  // namespace hapticon::core
