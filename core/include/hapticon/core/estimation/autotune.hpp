// SPDX-License-Identifier: MIT
#pragma once
// Auto-tune of an estimator's parameters without ground truth (docs/estimators.md, "Auto-tune"),
// over recorded samples (t, q_meas, tau_m).
//
// Default criterion, AutotuneCriterion::PredictionError: the multi-step-ahead prediction error
// of the measurements. From the estimate at sample k, the measurement h seconds later is
// predicted with constant acceleration, q̂ + h q̂̇ + h²/2 q̂̈, and compared with the measurement
// that the estimator has not seen yet; the cost is the mean over the horizons of
// log(mean square prediction error over joints 1-6), i.e. the negative log-likelihood of the
// h-step predictions with an unknown variance per horizon. It weighs position, velocity and
// acceleration errors together, needs no innovation (so every estimator can be tuned), and does
// not assume the measurement error is white: the one-step innovation likelihood does, and on a
// quantised encoder with a smooth accuracy error it picks a filter far too fast
// (docs/estimation-results.md). For Kalman filters the gain depends only on the ratios of the
// noise intensities, so the ratios (e.g. nmkf: tau_ext_rw and torque_noise at fixed sigma_q) are
// chosen by the prediction error, then all noise intensities are multiplied by one factor c,
// the maximum-likelihood scale c² = mean NIS / 6: the same estimates, with a consistent NIS.
//
// AutotuneCriterion::InnovationLikelihood maximises the one-step innovation log-likelihood
//   log L = sum_k -1/2 (log det S_k + nu_k^T S_k^-1 nu_k)   (constant m/2 log 2 pi omitted)
// (the former method; right for white Gaussian measurement noise).
//
// Both search a logarithmic grid, then refine by Nelder-Mead in log10 of the parameters,
// started at the best grid point.
//
// truthTune() is the reference the auto-tune is judged against: the same search, minimising the
// RMSE against ground truth (the "best hand-found tuning", reproducibly).
//
// Threads: autotune() and truthTune() run on the caller's thread (the console runs them on a
// worker); they call `progress` on that thread and poll `cancel` (may be set from any thread)
// between filter runs and every 1000 samples.

#include <array>
#include <atomic>
#include <functional>
#include <map>
#include <span>
#include <string>
#include <vector>

#include "hapticon/core/estimation/estimator.hpp"
#include "hapticon/core/estimation/estimator_evaluation.hpp"
#include "hapticon/core/model/device_model.hpp"

namespace hapticon::core {

enum class AutotuneCriterion {
  PredictionError,       // multi-step-ahead prediction error of the measurements (default)
  InnovationLikelihood,  // one-step innovation maximum likelihood
};

// "prediction" / "likelihood".
const char* toString(AutotuneCriterion c);
// Parses "prediction" or "likelihood"; throws std::invalid_argument naming the text.
AutotuneCriterion autotuneCriterionFromString(const std::string& text);

struct AutotuneOptions {
  std::string estimator = "nmkf";
  // Parameters to tune; empty: defaultAutotuneKeys(estimator, criterion).
  std::vector<std::string> keys;
  // Values applied before tuning (e.g. a preset); tuning starts from them (else the defaults).
  std::map<std::string, double> start;
  int grid_points = 7;        // per parameter, log-spaced
  double grid_decades = 2.0;  // grid spans start * 10^[-d, +d] (clipped to the parameter range)
  int max_refine_evaluations = 60;  // Nelder-Mead budget
  double warmup_s = 0.5;            // the first warmup_s seconds are not counted
  // Called after each filter run with the fraction done in [0, 1].
  std::function<void(double fraction)> progress;
  const std::atomic<bool>* cancel = nullptr;
  // Criterion (see the top of this file).
  AutotuneCriterion criterion = AutotuneCriterion::PredictionError;
  // PredictionError: prediction horizons [s] (each at least one sample).
  std::vector<double> horizons_s{0.002, 0.005};
  // PredictionError: instead of predicting y(t + h) from the estimates at t, compare h² q̈(t)
  // with the central second difference y(t + h) - 2 y(t) + y(t - h) of the measurements (a
  // lagless acceleration from the window's data, for each horizon h).
  bool central_acceleration = false;
  // PredictionError, estimators with an innovation: after the search, multiply the noise
  // intensities (autotuneScaleKeys) by the maximum-likelihood scale (mean NIS / 6 -> 1).
  bool rescale = true;
  // PredictionError, nmkf: after the search, one multiplier of tau_ext_rw per joint
  // (tau_ext_rw_j1..6), each chosen by its own joint's prediction error over a 9-point log grid
  // of +-1 decade (one filter run per point, all joints at once), kept if the total cost drops.
  bool per_joint = true;
};

struct AutotuneResult {
  std::string estimator;
  // Chosen values: the tuned keys and, when rescaled, the keys scaled with them.
  std::map<std::string, double> parameters;
  std::map<std::string, double> initial;  // start values of the same keys
  double log_likelihood = 0.0;            // innovation log-likelihood at the chosen values
  double initial_log_likelihood = 0.0;    // at the start values (0 without an innovation)
  int evaluations = 0;                    // filter runs
  std::size_t samples = 0;                // samples counted per run (after the warm-up)
  bool cancelled = false;  // true: stopped early; parameters are the best found so far
  AutotuneCriterion criterion = AutotuneCriterion::PredictionError;
  double cost = 0.0;          // criterion minimised, at the chosen values (likelihood: -log L)
  double initial_cost = 0.0;  // at the start values
  // PredictionError: RMS prediction error per horizon [rad] at the chosen values.
  std::vector<double> prediction_rms;
  double scale = 1.0;     // factor applied to the scale keys (1: none)
  double nis_mean = 0.0;  // mean NIS at the chosen values (0 without an innovation)
};

// The keys tuned when AutotuneOptions::keys is empty. PredictionError: nmkf tau_ext_rw,
// torque_noise; ti-kf jerk_noise; kf-pll accel_noise, omega_n; fd-lpf cutoff_hz, cutoff_acc_hz;
// window window_s; levant lipschitz; levant-tanh lipschitz, eps. InnovationLikelihood: nmkf
// sigma_q, tau_ext_rw; ti-kf sigma_q, jerk_noise; kf-pll sigma_q, accel_noise. Throws
// std::invalid_argument for an estimator the criterion cannot tune.
std::vector<std::string> defaultAutotuneKeys(const std::string& estimator,
                                             AutotuneCriterion criterion);
// The noise intensities a rescale multiplies together (their ratios fix the Kalman gain):
// nmkf sigma_q, tau_ext_rw, torque_noise, gripper_jerk; ti-kf sigma_q, jerk_noise, bias_rw;
// kf-pll sigma_q, accel_noise; empty for the others.
std::vector<std::string> autotuneScaleKeys(const std::string& estimator);

// The innovation log-likelihood of `estimator` (reset to the first sample's positions) over
// `samples`, skipping the first `warmup` samples. Returns -inf if the estimator reports no
// innovation or a non-positive-definite S, or if more than 1 % of its outputs after the warm-up
// are invalid (the prediction error's rule): a divergence-guard restart reports a zero
// innovation, so a tuning the guard restarts often would hide its largest innovations.
double innovationLogLikelihood(Estimator& estimator, std::span<const EstimatorInput> samples,
                               std::size_t warmup, const std::atomic<bool>* cancel = nullptr);

struct PredictionErrorStats {
  std::vector<double> rms;  // per horizon, RMS over joints 1-6 and samples [rad]
  double cost = 0.0;        // mean over horizons of log(rms²); +inf if the estimator failed
  std::size_t invalid = 0;  // estimates with valid == false after the warm-up
  // Where the estimator has an innovation (else has_innovation false):
  // Per joint 1-6: mean over horizons of log(mean square prediction error of that joint).
  std::array<double, 6> joint_cost{};
  bool has_innovation = false;
  double log_likelihood = 0.0;  // as innovationLogLikelihood
  double nis_mean = 0.0;
};

// One run of `estimator` (reset to the first sample's positions) over `samples`: the h-step
// prediction errors for each horizon in `horizons` [samples, >= 1] of the estimates from sample
// `warmup` on, and the innovation statistics over the same samples. The cost is +inf when more
// than 1 % of the estimates are invalid or any is not finite.
PredictionErrorStats predictionErrors(Estimator& estimator, std::span<const EstimatorInput> samples,
                                      std::size_t warmup, std::span<const std::size_t> horizons,
                                      const std::atomic<bool>* cancel = nullptr,
                                      bool central_acceleration = false);

// Tunes options.estimator for `model` at rate_hz [Hz] on `samples` (the last N seconds of
// measurements; at least 2 warm-ups long). Throws std::invalid_argument on an unknown estimator
// or key, an estimator the criterion cannot tune, a horizon shorter than one sample or longer
// than the data, or too few samples.
AutotuneResult autotune(const DeviceModel& model, double rate_hz,
                        std::span<const EstimatorInput> samples, const AutotuneOptions& options);

// ---------------------------------------------------------------- tuning with ground truth

struct TruthTuneOptions {
  std::string estimator = "nmkf";
  // Parameters searched; empty: defaultAutotuneKeys(estimator, PredictionError).
  std::vector<std::string> keys;
  std::map<std::string, double> start;  // applied first; the grid is centred on them
  std::string signal = "qdd";           // RMSE minimised: "q", "qd" or "qdd"
  int grid_points = 9;                  // per parameter, log-spaced
  double grid_decades = 2.0;
  int max_refine_evaluations = 40;  // Nelder-Mead budget on the truth RMSE
  double warmup_s = 1.0;            // as the scores of estimate/benchmark
  std::function<void(double fraction)> progress;
  const std::atomic<bool>* cancel = nullptr;
};

struct TruthTunePoint {
  std::map<std::string, double> parameters;
  double rmse_q = 0.0, rmse_qd = 0.0, rmse_qdd = 0.0;  // mean of per-joint RMSE, joints 1-6
  // Invalid outputs from the warm-up on (divergence-guard restarts, model errors). A tuning with
  // more than 1 % of them is not a candidate (the auto-tune's rule): a restart outputs q̂̈ = 0,
  // and under heavy noise a filter the guard restarts every other sample scores better than any
  // consistent one (docs/estimation-results.md, section 7).
  std::size_t invalid = 0, scored = 0;
  bool feasible() const { return invalid * 100 <= scored; }
};

struct TruthTuneResult {
  std::string estimator, signal;
  TruthTunePoint best;                // lowest RMSE of `signal`
  TruthTunePoint start;               // at the start values
  std::vector<TruthTunePoint> trace;  // every point evaluated, in order
  int evaluations = 0;
  bool cancelled = false;
};

// Searches options.keys for the lowest RMSE of options.signal against `truth` (one entry per
// sample) over `samples`, scored from warmup_s on as evaluateEstimator does, among the tunings
// whose outputs are valid for at least 99 % of those samples (TruthTunePoint::feasible; when no
// point evaluated is, `best` is the start and not feasible). Throws
// std::invalid_argument on an unknown estimator, key or signal, or a truth of another length.
TruthTuneResult truthTune(const DeviceModel& model, double rate_hz,
                          std::span<const EstimatorInput> samples, const EvaluationTruth& truth,
                          const TruthTuneOptions& options);

}  // namespace hapticon::core
