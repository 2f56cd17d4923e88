#pragma once
// Auto-tune of an estimator's noise parameters without ground truth, by innovation maximum
// likelihood (docs/estimators.md, "Auto-tune"): over recorded samples (t, q_meas, tau_m), choose
// the parameters that maximise
//   log L = sum_k -1/2 (log det S_k + nu_k^T S_k^-1 nu_k)   (constant m/2 log 2 pi omitted)
// with nu_k, S_k the filter's innovation and its covariance, first on a logarithmic grid, then by
// Nelder-Mead in log10 of the parameters, started at the best grid point.
//
// Threads: autotune() runs on the caller's thread (the console runs it on a worker); it calls
// `progress` on that thread and polls `cancel` (may be set from any thread) between filter runs
// and every 1000 samples.

#include <atomic>
#include <functional>
#include <map>
#include <span>
#include <string>
#include <vector>

#include "hapticon/core/device_model.hpp"
#include "hapticon/core/estimator.hpp"

namespace hapticon::core {

struct AutotuneOptions {
  std::string estimator = "nmkf";
  // Parameters to tune; empty: the estimator's two that matter (nmkf: sigma_q, tau_ext_rw;
  // ti-kf: sigma_q, jerk_noise; kf-pll: sigma_q, accel_noise).
  std::vector<std::string> keys;
  // Values applied before tuning (e.g. a preset); tuning starts from them (else the defaults).
  std::map<std::string, double> start;
  int grid_points = 7;        // per parameter, log-spaced
  double grid_decades = 2.0;  // grid spans start * 10^[-d, +d] (clipped to the parameter range)
  int max_refine_evaluations = 60;  // Nelder-Mead budget
  double warmup_s = 0.5;            // innovations of the first warmup_s seconds are not counted
  // Called after each filter run with the fraction done in [0, 1].
  std::function<void(double fraction)> progress;
  const std::atomic<bool>* cancel = nullptr;
};

struct AutotuneResult {
  std::string estimator;
  std::map<std::string, double> parameters;  // chosen values (the tuned keys)
  std::map<std::string, double> initial;     // start values of the tuned keys
  double log_likelihood = 0.0;               // at the chosen values
  double initial_log_likelihood = 0.0;       // at the start values
  int evaluations = 0;                       // filter runs
  std::size_t samples = 0;                   // innovations counted per run
  bool cancelled = false;  // true: stopped early; parameters are the best found so far
};

// The innovation log-likelihood of `estimator` (reset to the first sample's positions) over
// `samples`, skipping the first `warmup` samples. Returns -inf if the estimator reports no
// innovation or a non-positive-definite S.
double innovationLogLikelihood(Estimator& estimator, std::span<const EstimatorInput> samples,
                               std::size_t warmup, const std::atomic<bool>* cancel = nullptr);

// Tunes options.estimator for `model` at rate_hz [Hz] on `samples` (the last N seconds of
// measurements; at least 2 warm-ups long). Throws std::invalid_argument on an unknown estimator
// or key, an estimator without innovation, or too few samples.
AutotuneResult autotune(const DeviceModel& model, double rate_hz,
                        std::span<const EstimatorInput> samples, const AutotuneOptions& options);

}  // namespace hapticon::core
