// SPDX-License-Identifier: MIT
#pragma once
// Helpers shared by the engine's sources (engine.cpp: lifecycle and worker thread,
// engine_cycle.cpp: the real-time cycle, engine_mailbox.cpp: commands and acks,
// engine_estimators.cpp: the estimator slots).
//
// Threads: monotonicNow() is called on the worker (and in stepped mode on the caller);
// parameterValues() and refused() on a control thread only.

#include <time.h>

#include <cstddef>
#include <string>
#include <vector>

#include "hapticon/core/engine/engine.hpp"

namespace hapticon::core::detail {

inline constexpr std::size_t kAckLogSize = 256;  // acks kept on the control side

// CLOCK_MONOTONIC [s].
inline double monotonicNow() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// The estimator's current parameter values, in the order of its schema (allocates).
std::vector<double> parameterValues(const Estimator& e);

// A ticket refused before posting, with the reason.
CommandTicket refused(std::string why);

}  // namespace hapticon::core::detail
