// SPDX-License-Identifier: MIT
#pragma once
// The sidecar of a recording: FILE.csv.meta.json, written by `hapticon-cli simulate` beside its
// CSV, naming what produced it:
//   {"format": "hapticon-recording-meta", "version": 1, "scenario": "paper", ...}
// `estimate`, `run --device replay` and the console's replay read its scenario to start the
// estimators from the one tuning rule (core::tuningForScenario), as a simulation of that scenario
// would. A recording without a sidecar (a real device's) has no scenario.
//
// Threads: any; file I/O, not for the real-time loop.

#include <stdexcept>
#include <string>

namespace hapticon::core {

// Error reading a sidecar; what() names the sidecar's path and, for a field, its JSON pointer
// and what was expected, e.g. "run.csv.meta.json: /scenario: expected a string".
class RecordingMetaError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// csv_path + ".meta.json".
std::string recordingMetaPath(const std::string& csv_path);
// The scenario the sidecar of `csv_path` names; empty when there is no sidecar. Throws
// RecordingMetaError for a sidecar that is not a regular file of at most 1 MiB, is not JSON, is
// not a hapticon-recording-meta object of version 1, names no known scenario, has a field of the
// wrong type (seed: a non-negative integer; rate_hz, duration_s: positive numbers) or an unknown
// field.
std::string recordingScenario(const std::string& csv_path);
// The same checks on a sidecar's text; `path` names it in errors.
std::string parseRecordingScenario(const std::string& text, const std::string& path);

}  // namespace hapticon::core
