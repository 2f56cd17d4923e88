// SPDX-License-Identifier: MIT
#pragma once
// Range and finiteness checks of the numeric options, as CLI11 validators: every number the
// command line takes is refused at parse time (exit 2, "--rate: expected a finite number in
// [100, 4000], got nan") unless it is finite and in its range. An unsigned option is written
// without a sign, so "-1" is refused instead of wrapping to 2^64 - 1. `expectation`, when given,
// replaces the generic "a finite number in [lo, hi]" in the message.

#include <CLI/CLI.hpp>
#include <cstdint>
#include <limits>
#include <string>

namespace hapticon::cli {

// The highest SCHED_FIFO priority of a helper thread (streams, scene): below the engine's
// default of 80, so nothing the engine waits for can preempt it.
inline constexpr int kMaxHelperPriority = 79;

// A finite number in [lo, hi].
CLI::Validator finiteIn(double lo, double hi, const std::string& expectation = "");
// A finite number in (0, hi].
CLI::Validator positiveUpTo(double hi);
// An integer in [lo, hi], written as one (no fraction or exponent).
CLI::Validator integerIn(long long lo, long long hi, const std::string& expectation = "");
// A non-negative integer in [lo, hi], written without a sign.
CLI::Validator unsignedIn(std::uint64_t lo, std::uint64_t hi);
// A seed: any non-negative integer that fits 64 bits.
CLI::Validator seedValue();
// A helper thread's SCHED_FIFO priority: 0 (normal scheduling) or 1 to kMaxHelperPriority.
CLI::Validator helperPriority();

}  // namespace hapticon::cli
