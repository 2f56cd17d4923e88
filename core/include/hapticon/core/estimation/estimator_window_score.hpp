// SPDX-License-Identifier: MIT
#pragma once
// Scores of one estimator over a window of recent samples (the console's live score panel):
// RMSE, max |error| and lag against ground truth per signal (q, q̇, q̈) when truth is known, and
// NIS against its chi-square bounds and innovation whiteness always (where the estimator has an
// innovation). The figures are those of estimator_scoring.hpp, applied to a window that may hold
// gaps: a sample whose estimate or truth is not finite (NaN: no estimate yet, no truth) splits
// the window, and only the newest gap-free stretch is scored (the filter was reset or replaced
// at the gap, so what came before is another filter's).
//
// Threads: pure function; any thread. Allocates (GUI side, not the real-time path).

#include <array>
#include <cstddef>
#include <vector>

#include "hapticon/core/estimation/estimator_scoring.hpp"

namespace hapticon::core {

// One joint's samples over the window, oldest first; every vector the same length (truth
// vectors empty when no truth is known).
struct JointWindow {
  std::vector<double> q, qd, qdd;                 // estimate [rad], [rad/s], [rad/s²]
  std::vector<double> true_q, true_qd, true_qdd;  // ground truth, same units
};

struct EstimatorWindow {
  double dt = 1e-3;                 // sample period [s] (> 0)
  std::vector<JointWindow> joints;  // the scored joints (one or more)
  // Per sample NIS (dof `nis_dof`), NaN where the estimator had none.
  std::vector<double> nis;
  int nis_dof = 6;
  // Normalised innovation nu_j / sqrt(S_jj) of each innovation component (joints 1-6), per
  // sample, NaN where none.
  std::vector<std::vector<double>> innovation;
};

struct WindowScoreOptions {
  double max_lag_s = 0.05;       // lag search range [s]
  int whiteness_lags = 20;       // autocorrelation lags 1..whiteness_lags
  std::size_t min_samples = 50;  // fewer gap-free samples: that figure is not computed
  double confidence = 0.95;      // NIS bounds
};

struct WindowScore {
  // Truth: per signal (0 q, 1 qd, 2 qdd) the mean over the scored joints of the RMSE and the
  // lag, and the max over them of max |error|; `samples` is the scored stretch of the first
  // joint.
  bool has_truth = false;
  std::array<SignalScore, 3> signal{};
  // Consistency.
  bool has_nis = false;
  NisStats nis;
  bool has_whiteness = false;
  double whiteness_outside = 0.0;  // mean over components of the share of lags outside the band
  double whiteness_max_rho = 0.0;  // largest |rho_j| over components and lags
  double whiteness_bound = 0.0;    // the band 1.96/sqrt(N) of the stretch scored
  std::size_t innovation_samples = 0;
};

// Index of the first sample of the newest stretch in which every series of `series` is finite
// (series.front().size() if the newest sample is not).
std::size_t newestFiniteStart(const std::vector<const std::vector<double>*>& series);

// Scores a window. Throws std::invalid_argument for dt <= 0 or series of different lengths.
WindowScore scoreEstimatorWindow(const EstimatorWindow& window,
                                 const WindowScoreOptions& options = {});

}  // namespace hapticon::core
