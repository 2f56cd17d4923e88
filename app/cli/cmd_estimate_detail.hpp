// SPDX-License-Identifier: MIT
#pragma once
// What the estimation commands (cmd_estimate.cpp: estimate, estimator-benchmark, autotune;
// cmd_estimate_tune.cpp: truth-tune, estimator-soak) share: the recording they read and the
// estimator names they offer. Private to the CLI.

#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cli_app.hpp"
#include "hapticon/core/estimation/estimator.hpp"
#include "hapticon/core/estimation/estimator_evaluation.hpp"

namespace hapticon::cli {

// The warm-up left out of every score [s].
inline constexpr double kWarmupS = 1.0;

// A recording as the estimators take it, with its truth when it has one.
struct Samples {
  std::vector<core::EstimatorInput> in;
  bool has_truth = false;
  core::EvaluationTruth truth;
  double rate_hz = 0.0;
};

// The known estimator names, comma-separated (for messages).
std::string knownEstimators();
// Reads a recording (CliError naming the file on any problem).
Samples loadSamples(const std::string& path);

// The estimator `name`, or a CliError naming --estimator.
std::unique_ptr<core::Estimator> makeEstimatorOrFail(const std::string& name,
                                                     const core::DeviceModel& m, double rate);
// Start values of a search: the preset's entry for `estimator`, then the --set assignments.
std::map<std::string, double> startValues(const core::DeviceModel& m, double rate,
                                          const std::string& estimator, const std::string& preset,
                                          const std::vector<std::string>& sets);
// Comma-separated parameter keys of `e`, each checked (a CliError naming `option`).
std::vector<std::string> keysOrFail(const std::string& text, const core::Estimator& e,
                                    const char* option);
// Scores of the estimator `name` with `values` applied over the whole recording (needs truth).
nlohmann::json scoresWith(const core::DeviceModel& m, const Samples& s, const std::string& name,
                          const std::map<std::string, double>& values);

void registerTruthTune(CLI::App& app, CliContext& ctx);  // truth-tune
void registerSoak(CLI::App& app, CliContext& ctx);       // the estimators' soak

}  // namespace hapticon::cli
