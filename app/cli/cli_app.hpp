// SPDX-License-Identifier: MIT
#pragma once
// hapticon-cli: the headless front end. Every subcommand prints JSON on stdout (SI units).
// Exit status: 0 on success; 2 on bad input, with one clear line on stderr and nothing on stdout;
// 1 on a runtime failure that is not the user's input.
//
// Each group of subcommands lives in its own cmd_*.cpp and registers itself in runCli().
// A subcommand's CLI11 callback only stores an action in CliContext; runCli() runs it after the
// whole command line has been parsed, so global options such as --device are always set.

#include <CLI/CLI.hpp>
#include <functional>
#include <iosfwd>
#include <memory>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "hapticon/core/estimation/estimator_presets.hpp"
#include "hapticon/core/model/device_model.hpp"

namespace hapticon::cli {

// Bad input: the message names what was wrong, where, and what was expected. Exit status 2.
class CliError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The command ran and printed its report, but the result failed (e.g. a calibration that failed
// its quality checks): exit status 1, the report kept on stdout, the reason on stderr.
class CliResultFailure : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class CliContext {
 public:
  CliContext(std::ostream& out_stream, std::ostream& err_stream)
      : out(out_stream), err(err_stream) {}

  std::ostream& out;
  std::ostream& err;
  std::string device_path;       // --device; empty = the reference device
  std::function<void()> action;  // set by the chosen subcommand's callback

  // The device description, loaded on first use (DeviceModelError on a bad file).
  const core::DeviceModel& model();
  // Prints a JSON document on stdout.
  void print(const nlohmann::json& doc) const;

 private:
  std::unique_ptr<core::DeviceModel> model_;
};

// Parses "a,b,c" into exactly `count` finite numbers; `option` names the flag in errors.
std::vector<double> parseNumberList(const std::string& text, std::size_t count,
                                    const std::string& option);
// The same for min_count to max_count numbers (e.g. 6 or 7 joints).
std::vector<double> parseNumberList(const std::string& text, std::size_t min_count,
                                    std::size_t max_count, const std::string& option);

// A tuning preset by name (a built-in: device-default, paper) or by the path of a preset JSON
// file; CliError ("--preset: ...") for an unknown name, a missing or malformed file.
core::EstimatorPreset presetOrFail(const std::string& spec, const core::DeviceModel& m,
                                   double rate);
// Applies the preset's entry for the estimator (none: unchanged); CliError on a bad value.
void applyPresetOrFail(core::Estimator& e, const core::EstimatorPreset& p);

// The starting tuning of a command: --preset when given ("none": the estimators' defaults),
// else the one rule core::tuningForScenario(scenario) ("" scenario: unknown, the defaults).
// `preset` is "" for the defaults; `rule` says where the choice came from, for the report.
struct StartingTuning {
  std::string preset;
  std::string rule;
};
StartingTuning startingTuning(const std::string& preset_option, const std::string& scenario,
                              const std::string& scenario_origin);
// Applies it (nothing for the defaults); CliError ("--preset: ...") on a bad preset.
void applyStartingTuning(core::Estimator& e, const StartingTuning& tuning,
                         const core::DeviceModel& m, double rate);
// {"preset": name or "none: defaults", "rule": ...}.
nlohmann::json tuningJson(const StartingTuning& tuning);
// The self-tuning state a report used: {"adapt", "mode" (off, prediction, likelihood),
// "pinned": [adaptive keys with explicit values], "adapting": [the others]}; null for an
// estimator without self-tuning.
nlohmann::json adaptationJson(const core::Estimator& e);

// The sidecar `simulate` writes next to a recording, FILE.csv.meta.json: {"format":
// "hapticon-recording-meta", "version": 1, "scenario", "seed", "rate_hz", "duration_s"}.
std::string recordingMetaPath(const std::string& csv_path);
void writeRecordingMeta(const std::string& csv_path, const nlohmann::json& meta);
// The scenario the sidecar names; "" when there is no sidecar. CliError naming the file and the
// field for a malformed one.
std::string recordingScenario(const std::string& csv_path);

// Writes the CSV file of --out; a failure is a CliError (exit status 2) starting "--out: ".
// write(stream): the file at `path` is opened here, with 10 significant digits ("--out: cannot
// open 'PATH' for writing"), and checked once `write` is done ("--out: writing 'PATH' failed").
// write(): it writes `path` through a core::CsvWriter of its own, whose RecordingCsvError becomes
// "--out: " and the error's text.
void writeCsvOrFail(const std::string& path, const std::function<void(std::ostream&)>& write);
void writeCsvOrFail(const std::function<void()>& write);

// JSON helpers for Eigen values: vectors as arrays, matrices as arrays of rows.
template <typename Derived>
nlohmann::json toJson(const Eigen::MatrixBase<Derived>& m) {
  nlohmann::json j = nlohmann::json::array();
  if (m.cols() == 1) {
    for (Eigen::Index i = 0; i < m.rows(); ++i)
      j.push_back(double(m(i, 0)));
    return j;
  }
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    nlohmann::json row = nlohmann::json::array();
    for (Eigen::Index k = 0; k < m.cols(); ++k)
      row.push_back(double(m(i, k)));
    j.push_back(row);
  }
  return j;
}

// Subcommand groups (one cmd_*.cpp each).
void registerKinematicsCommands(CLI::App& app, CliContext& ctx);  // fk, ik, jacobian, dynamics
void registerSimulateCommands(CLI::App& app, CliContext& ctx);    // simulate
void registerEstimateCommands(CLI::App& app, CliContext& ctx);    // estimate, benchmark, autotune
void registerSelfTuneCommands(CLI::App& app, CliContext& ctx);    // self-tune-report
void registerAnalysisCommands(CLI::App& app, CliContext& ctx);    // workspace, accuracy, springs
void registerRunCommands(CLI::App& app, CliContext& ctx);
void registerCalibrateCommands(CLI::App& app, CliContext& ctx);   // run (the real-time engine)
void registerCanCommands(CLI::App& app, CliContext& ctx);         // busload, can-interfaces
void registerStreamCommands(CLI::App& app, CliContext& ctx);      // stream-echo
void registerSendWrenchCommands(CLI::App& app, CliContext& ctx);  // send-wrench
void registerZWidthCommands(CLI::App& app, CliContext& ctx);      // zwidth

// Runs the command line; returns the exit status.
int runCli(int argc, const char* const* argv, std::ostream& out, std::ostream& err);

}  // namespace hapticon::cli
