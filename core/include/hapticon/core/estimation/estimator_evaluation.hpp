// SPDX-License-Identifier: MIT
#pragma once
// Offline evaluation of an estimator over a sequence of samples: runs it, times it, and scores
// it (estimator_scoring.hpp) against ground truth when given, and by NIS always. Used by
// `hapticon-cli estimate` and `benchmark`, and by the docs' figures.
//
// Threads: runs on the calling thread; allocates (offline only).

#include <array>
#include <iterator>
#include <span>
#include <vector>

#include "hapticon/core/estimation/estimator.hpp"
#include "hapticon/core/estimation/estimator_scoring.hpp"

namespace hapticon::core {

// Ground truth per sample (joints 1-7; scores use joints 1-6).
struct EvaluationTruth {
  std::vector<Vec7> q, qd, qdd;  // [rad], [rad/s], [rad/s²]
};

struct SignalSummary {
  std::array<SignalScore, 6> per_joint{};
  double rmse = 0.0;     // mean of the per-joint RMSE over joints 1-6 (signal's SI unit)
  double max_abs = 0.0;  // max over joints 1-6 of max |error|
  double lag_s = 0.0;    // mean over joints 1-6 of the lag [s]
};

struct EvaluationReport {
  bool has_truth = false;
  SignalSummary q, qd, qdd;
  bool has_nis = false;
  NisStats nis;  // dof 6, over the scored samples
  double whiteness_outside =
      0;                    // mean over joints of the share of lags 1..20 outside +-1.96/sqrt N
  double step_ns = 0.0;     // mean thread CPU time of one step (all 7 joints) [ns]
  // Self-tuning after the run, and its searches' CPU time per sample [ns] (not in step_ns).
  SelfTuneStatus self_tune;
  double search_ns_per_step = 0.0;
  std::size_t samples = 0;  // scored samples (after the warm-up)
  std::size_t invalid = 0;  // outputs with valid == false after the warm-up
  // Divergence-guard restarts over the whole run (warm-up included), in all and per reason
  // (indexed by RestartReason).
  std::size_t restarts = 0;
  std::array<std::size_t, std::size(kRestartReasons)> restarts_by_reason{};
};

// Runs `estimator` (reset to the first sample's positions) over `in`; fills `outputs` (one per
// sample) when not null. Scores samples from round(warmup_s · rate_hz) on; lag searched over
// +-max_lag_s.
EvaluationReport evaluateEstimator(Estimator& estimator, std::span<const EstimatorInput> in,
                                   const EvaluationTruth* truth, double rate_hz, double warmup_s,
                                   std::vector<EstimatorOutput>* outputs = nullptr,
                                   double max_lag_s = 0.05);

}  // namespace hapticon::core
