// SPDX-License-Identifier: MIT
#pragma once
// How well an estimator's self-tuning does on a recording with ground truth
// (docs/estimation-results.md, "Self-tuning"): the self-tuning filter against the same filter at
// the description's fixed defaults and at its truth-tuned optimum (truthTune(), the best fixed
// tuning with hindsight), all scored from the same warm-up on; and the warm-up the self-tuning
// needs, the earliest time from which its acceleration RMSE stays within a tolerance of the
// optimum's over the rest of the recording.
//
// Threads: runs on the calling thread; allocates (offline only).

#include <map>
#include <span>
#include <string>

#include "hapticon/core/estimation/estimator.hpp"
#include "hapticon/core/estimation/estimator_evaluation.hpp"
#include "hapticon/core/model/device_model.hpp"

namespace hapticon::core {

struct SelfTuneEvaluationOptions {
  std::string estimator = "nmkf";
  double warmup_s = 5.0;     // scores count from here on
  double tolerance = 0.15;   // "within 15 %" of the optimum
  double warmup_step_s = 0.5;  // resolution of the warm-up search
  int truth_grid_points = 7;   // truthTune budget
  int truth_refine = 20;
  double adapt = 1.0;  // the self-tuning filter's `adapt` (1 prediction error, 2 likelihood)
};

struct SelfTuneScores {
  double q = 0.0, qd = 0.0, qdd = 0.0;  // RMSE, mean over joints 1-6, from warmup_s on (SI)
};

struct SelfTuneEvaluation {
  std::string estimator;
  SelfTuneScores adaptive, fixed_default, optimum;
  std::map<std::string, double> optimum_parameters;  // the truth-tuned keys
  double ratio = 0.0;     // adaptive.qdd / optimum.qdd
  double warmup_needed_s = -1.0;  // earliest start within tolerance to the end; -1: never
  SelfTuneStatus status;  // the self-tuning filter's, after the run
  double step_ns = 0.0;   // its mean step cost without the searches [ns]
  double search_ns_per_step = 0.0;  // its searches' CPU time per sample [ns]
  std::size_t invalid = 0;  // its invalid outputs from warmup_s on
  std::size_t restarts = 0;  // its divergence-guard restarts over the whole run
  // The optimum's invalid outputs from warmup_s on (at most 1 % when it is a candidate,
  // TruthTunePoint::feasible) and its restarts over the whole run.
  std::size_t optimum_invalid = 0, optimum_restarts = 0;
};

// Throws std::invalid_argument on an unknown estimator, a truth of another length or a
// recording shorter than twice the warm-up.
SelfTuneEvaluation evaluateSelfTune(const DeviceModel& model, double rate_hz,
                                    std::span<const EstimatorInput> samples,
                                    const EvaluationTruth& truth,
                                    const SelfTuneEvaluationOptions& options);

}  // namespace hapticon::core
