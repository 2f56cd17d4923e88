// SPDX-License-Identifier: MIT
#pragma once
// The self-tuning offline, with the whole recording at hand (docs/estimators.md, "Self-tuning").
// Online, a filter's first search needs a full window and its result comes a delay later, so a
// short recording would run on the starting values; offline the first search can run on the
// whole recording before the estimate.

#include <span>

#include "hapticon/core/estimation/estimator.hpp"

namespace hapticon::core {

// A search needs at least kMinTuneSeconds of samples (its filter's warm-up plus the longest
// horizon it scores, twice); online the first result is in force kFirstTuneSeconds after the
// start (the first window plus the delay).
inline constexpr double kMinTuneSeconds = 1.0;
inline constexpr double kFirstTuneSeconds = 3.0;

// Runs the first self-tuning search (the wide one) on `samples` now, on this thread, and applies
// its result as the adaptation would (pinned keys kept, nothing newly pinned); the online
// windows that follow search narrowly. Returns false, changing nothing, for an estimator without
// self-tuning, with `adapt` = 0, or with fewer samples than kMinTuneSeconds at its rate. Not
// real-time: allocates.
bool tuneOn(Estimator& e, std::span<const EstimatorInput> samples);

}  // namespace hapticon::core
