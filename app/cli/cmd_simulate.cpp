// SPDX-License-Identifier: MIT
// hapticon-cli simulate: runs a named plant-simulator scenario offline and writes one CSV row per
// control step (core/include/hapticon/core/recording/recording_csv.hpp describes the columns; the
// scenarios are documented in docs/scenarios.md). stdout: a JSON summary.
//
// Rows: t_k = k/rate for k = 0 .. N-1 with N = round(duration·rate): the first row is t = 0,
// the last is one period before the end, so there are exactly duration·rate rows.

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "cli_app.hpp"
#include "hapticon/core/simulation/plant_simulator.hpp"
#include "hapticon/core/recording/recording_csv.hpp"
#include "hapticon/core/simulation/simulation.hpp"
#include "option_checks.hpp"

namespace hapticon::cli {

namespace {

struct SimulateOptions {
  std::string scenario = "paper";
  double duration = 10.0;
  std::uint64_t seed = 1;
  double rate = 1000.0;
  int substeps = 0;
  bool substeps_given = false;  // else core::substepsForRate(rate): RK4 at 10 kHz
  std::string plant_device;     // the as-built unit the plant and encoders follow (empty: --device)
  std::string out;
};

// Formats and writes rows on a second thread: the simulation thread hands over blocks of rows
// (double buffering), so number formatting and file I/O overlap the integration. A write error
// on the writer thread is rethrown on the simulation thread at its next hand-over or at finish().
class BackgroundRowWriter {
 public:
  static constexpr std::size_t kBlockRows = 2048;

  explicit BackgroundRowWriter(core::CsvWriter& writer) : writer_(writer) {
    filling_.reserve(kBlockRows);
    pending_.reserve(kBlockRows);
    thread_ = std::thread([this] { run(); });
  }
  ~BackgroundRowWriter() {
    if (thread_.joinable()) {
      {
        std::lock_guard lock(mutex_);
        done_ = true;
      }
      cv_.notify_all();
      thread_.join();
    }
  }
  BackgroundRowWriter(const BackgroundRowWriter&) = delete;
  BackgroundRowWriter& operator=(const BackgroundRowWriter&) = delete;

  void push(const core::SimulationRow& row) {
    filling_.push_back(row);
    if (filling_.size() == kBlockRows) handOver();
  }

  // Writes the remaining rows, stops the thread; throws the writer's error if there was one.
  void finish() {
    handOver();
    {
      std::lock_guard lock(mutex_);
      done_ = true;
    }
    cv_.notify_all();
    thread_.join();
    if (error_) std::rethrow_exception(error_);
  }

 private:
  void handOver() {
    std::unique_lock lock(mutex_);
    cv_.wait(lock, [this] { return !has_pending_ || error_; });
    if (error_) std::rethrow_exception(error_);
    std::swap(filling_, pending_);
    has_pending_ = true;
    lock.unlock();
    cv_.notify_all();
    filling_.clear();
  }

  void run() {
    std::vector<core::SimulationRow> block;
    block.reserve(kBlockRows);
    for (;;) {
      {
        std::unique_lock lock(mutex_);
        cv_.wait(lock, [this] { return has_pending_ || done_; });
        if (!has_pending_) return;  // done and nothing left
        std::swap(block, pending_);
        has_pending_ = false;
      }
      cv_.notify_all();
      try {
        for (const core::SimulationRow& row : block)
          writer_.writeRow(row);
      } catch (...) {
        std::lock_guard lock(mutex_);
        error_ = std::current_exception();
        cv_.notify_all();
        return;
      }
      block.clear();
    }
  }

  core::CsvWriter& writer_;
  std::vector<core::SimulationRow> filling_;  // simulation thread
  std::vector<core::SimulationRow> pending_;  // under mutex_
  bool has_pending_ = false;
  bool done_ = false;
  std::exception_ptr error_;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::thread thread_;
};

std::string knownScenarios() {
  std::string s;
  for (const std::string& n : core::scenarioNames())
    s += (s.empty() ? "" : ", ") + n;
  return s;
}

void runSimulate(CliContext& ctx, const SimulateOptions& o) {
  core::SimulationSettings settings;
  settings.scenario = o.scenario;
  settings.duration_s = o.duration;
  settings.rate_hz = o.rate;
  // Default: RK4 at 10 kHz (at most the 1000 sub-steps a step may have, below 10 Hz).
  settings.substeps = o.substeps_given ? o.substeps : std::min(1000, core::substepsForRate(o.rate));
  settings.seed = o.seed;
  try {
    core::checkSimulationSettings(settings);
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    const std::string option = what.rfind("unknown scenario", 0) == 0 ? "--scenario: " : "--";
    throw CliError(option + what);
  }
  const core::DeviceModel& model = ctx.model();
  std::optional<core::DeviceModel> unit;
  if (!o.plant_device.empty()) {
    try {
      unit = core::loadDeviceModel(o.plant_device);
    } catch (const core::DeviceModelError& e) {
      throw CliError("--plant-device: " + std::string(e.what()));
    }
  }
  const core::DeviceModel& plant = unit ? *unit : model;

  const auto started = std::chrono::steady_clock::now();
  core::SimulationResult result;
  writeCsvOrFail([&] {
    core::CsvWriter writer(o.out, core::simulationCsvColumns(), std::size_t(4) << 20);
    BackgroundRowWriter rows(writer);
    result = core::runSimulation(model, plant, settings,
                                 [&rows](const core::SimulationRow& row) { rows.push(row); });
    rows.finish();
    writer.close();
  });
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  if (result.status != core::KinStatus::Ok) {
    throw std::runtime_error("simulation stopped at t = " + std::to_string(result.failure_time) +
                             " s: " + std::string(core::toString(result.status)) + "; " + o.out +
                             " holds the " + std::to_string(result.rows) + " valid rows before it");
  }

  nlohmann::json ranges = nlohmann::json::array();
  bool within = true;
  for (int i = 0; i < core::kAllJoints; ++i) {
    const bool in =
        result.q_min(i) >= model.limits.lower(i) && result.q_max(i) <= model.limits.upper(i);
    within = within && in;
    ranges.push_back({{"joint", i + 1},
                      {"min", result.q_min(i)},
                      {"max", result.q_max(i)},
                      {"lower_limit", model.limits.lower(i)},
                      {"upper_limit", model.limits.upper(i)},
                      {"within_limits", in}});
  }
  const double simulated = static_cast<double>(result.rows) / o.rate;
  nlohmann::json doc = {{"scenario", o.scenario},
                        {"seed", o.seed},
                        {"duration_s", o.duration},
                        {"rate_hz", o.rate},
                        {"substeps", settings.substeps},
                        {"rows", result.rows},
                        {"columns", core::simulationCsvColumns().size()},
                        {"file", o.out},
                        {"wall_time_s", wall},
                        {"speed_up", wall > 0.0 ? simulated / wall : 0.0},
                        {"within_limits", within},
                        {"joint_ranges", ranges}};
  if (!o.plant_device.empty()) doc["plant_device"] = o.plant_device;
  // The recording's scenario for `estimate`'s tuning rule (the CSV has no room for it).
  writeRecordingMeta(o.out, {{"scenario", o.scenario},
                             {"seed", o.seed},
                             {"rate_hz", o.rate},
                             {"duration_s", o.duration}});
  doc["meta_file"] = recordingMetaPath(o.out);
  ctx.print(doc);
}

}  // namespace

void registerSimulateCommands(CLI::App& app, CliContext& ctx) {
  auto opts = std::make_shared<SimulateOptions>();
  CLI::App* cmd = app.add_subcommand(
      "simulate",
      "Run a plant-simulator scenario offline and write a CSV recording (one row per control "
      "step: t,qm1..qm7,tau1..tau7,q1..q7,qd1..qd7,qdd1..qdd7,text1..text6)");
  cmd->add_option("--scenario", opts->scenario, "Scenario: " + knownScenarios());
  cmd->add_option("--duration", opts->duration, "Simulated time [s]; rows = duration*rate")
      ->required()
      ->check(positiveUpTo(1e6));
  cmd->add_option("--seed", opts->seed, "Seed of the scenario and the encoders")
      ->check(seedValue());
  cmd->add_option("--rate", opts->rate, "Control rate [Hz]")->check(positiveUpTo(100000.0));
  CLI::Option* substeps = cmd->add_option("--substeps", opts->substeps,
                                          "RK4 sub-steps per control step (default: RK4 at 10 kHz, "
                                          "ceil(10000/rate): 10 at 1 kHz, 3 "
                                          "at 4 kHz)")
                              ->check(integerIn(1, 1000));
  cmd->add_option("--plant-device", opts->plant_device,
                  "The unit the plant and its encoders follow (an as-built description: offsets, "
                  "masses, gravity, springs, friction); the scenario's controller knows only "
                  "--device, whose encoder offsets come off the readings (qm)");
  cmd->add_option("--out", opts->out, "CSV file to write")->required();
  cmd->footer(
      "Rows at t = k/rate, k = 0..N-1, N = round(duration*rate). Each row: the encoder reading "
      "at t, the motor torques commanded from it (held until the next row), and the ground "
      "truth at t (qdd from the forward dynamics at that state, time and torque; text = J_h^T w "
      "on joints 1-6). Output: JSON summary on stdout (wall_time_s covers simulation and file "
      "writing; speed_up = simulated time / wall time). Exit status: 0 success; 2 bad input "
      "(unknown scenario, bad duration/rate/substeps, unwritable --out); 1 the plant reached an "
      "invalid configuration (the file keeps the rows before it).");
  cmd->callback([&ctx, opts, substeps] {
    opts->substeps_given = substeps->count() > 0;
    ctx.action = [&ctx, opts] { runSimulate(ctx, *opts); };
  });
}

}  // namespace hapticon::cli
