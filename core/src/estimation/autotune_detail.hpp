// SPDX-License-Identifier: MIT
#pragma once
// The search shared by autotune() (autotune.cpp) and truthTune() (truth_tune.cpp): the searched
// parameters in log10 of their values, and a grid followed by Nelder-Mead over that box
// (autotune_search.cpp).
//
// Threads: the caller's (see hapticon/core/estimation/autotune.hpp); `cancel` may be set from
// any thread.

#include <atomic>
#include <functional>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "hapticon/core/estimation/estimator.hpp"

namespace hapticon::core::detail {

constexpr double kNegInf = -std::numeric_limits<double>::infinity();
constexpr double kInf = std::numeric_limits<double>::infinity();

inline bool cancelled(const std::atomic<bool>* cancel) {
  return cancel != nullptr && cancel->load(std::memory_order_relaxed);
}

// Bounds and start of the searched keys, in log10 of the value.
struct LogSpace {
  std::vector<std::string> keys;
  std::vector<double> lo, hi, x0;
  std::vector<double> vmin, vmax;  // the range itself (10^hi may round above it)
};

// The bounds and start of `keys` of `est`; throws std::invalid_argument (prefixed by `who`) for
// an unknown key or one that is not positive.
LogSpace logSpace(const Estimator& est, const std::vector<std::string>& keys, const char* who);

// Sets the keys of `s` to 10^x, clipped to their ranges.
void applyLog(Estimator& est, const LogSpace& s, const std::vector<double>& x);

// Minimises f over the box [lo, hi] (log10 of the parameters): a grid of `grid` points per
// coordinate over x0 +- decades (clipped), then Nelder-Mead from the best grid point with
// initial steps of half a grid spacing. f returns +inf for a failed run; `stop()` ends the
// search early. Returns the best point; f_best its value.
std::vector<double> minimise(const std::function<double(const std::vector<double>&)>& f,
                             const std::function<bool()>& stop, const LogSpace& s, int grid,
                             double decades, int refine, double& f_best);

// The current values of keys `k` of `est`.
std::map<std::string, double> valuesOf(const Estimator& est, const std::vector<std::string>& k);

}  // namespace hapticon::core::detail
