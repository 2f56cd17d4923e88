// SPDX-License-Identifier: MIT
// truth-tune and estimator-soak: the estimation commands that search or soak against the truth.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "cli_app.hpp"
#include "cmd_estimate_detail.hpp"
#include "hapticon/core/estimation/autotune.hpp"
#include "hapticon/core/estimation/estimator.hpp"
#include "hapticon/core/estimation/estimator_evaluation.hpp"
#include "hapticon/core/estimation/estimator_presets.hpp"
#include "hapticon/core/estimation/estimator_soak.hpp"
#include "hapticon/core/estimation/offline_tune.hpp"
#include "hapticon/core/recording/recording_csv.hpp"
#include "hapticon/core/simulation/plant_simulator.hpp"
#include "hapticon/core/simulation/simulation.hpp"
#include "option_checks.hpp"

namespace hapticon::cli {
namespace {

// ---------------------------------------------------------------- truth-tune

struct TruthTuneArgs {
  std::string input, estimator = "nmkf", preset, signal = "qdd", keys;
  std::vector<std::string> sets;
  int grid_points = 9, refine = 40;
  double decades = 2.0;
  bool trace = false;
};

nlohmann::json pointJson(const core::TruthTunePoint& p) {
  return {{"parameters", p.parameters},
          {"rmse", {{"q", p.rmse_q}, {"qd", p.rmse_qd}, {"qdd", p.rmse_qdd}}},
          {"invalid", p.invalid},
          {"scored", p.scored}};
}

}  // namespace

void registerTruthTune(CLI::App& app, CliContext& ctx) {
  auto a = std::make_shared<TruthTuneArgs>();
  CLI::App* sub = app.add_subcommand(
      "truth-tune",
      "The reference for autotune: searches an estimator's parameters for the lowest RMSE "
      "against the recording's ground truth (columns q*, qd*, qdd* required), over the whole "
      "recording after the 1 s warm-up: a log grid (--grid-points per parameter over +-"
      "--decades around the start), then Nelder-Mead (--refine runs), among the tunings whose "
      "estimates are valid for at least 99 % of the scored samples. Prints {\"estimator\", "
      "\"signal\", \"best\": {\"parameters\", \"rmse\": {\"q\", \"qd\", \"qdd\"}, \"invalid\", "
      "\"scored\"}, \"start\", "
      "\"scores\" (full scores at the best), \"evaluations\"} and with --trace every point.");
  sub->add_option("--input", a->input, "Recording CSV with ground truth")->required();
  sub->add_option("--estimator", a->estimator, "Estimator: " + knownEstimators());
  sub->add_option("--signal", a->signal, "RMSE to minimise: q, qd or qdd (default qdd)");
  sub->add_option("--keys", a->keys, "Parameters to search, comma-separated (default as autotune)");
  sub->add_option("--preset", a->preset, "Start from a built-in preset or preset file");
  sub->add_option("--set", a->sets, "Start value KEY=VALUE (repeatable; after --preset)");
  sub->add_option("--grid-points", a->grid_points, "Grid points per parameter (default 9)")
      ->check(integerIn(1, 50));
  sub->add_option("--decades", a->decades, "Grid half-span in decades (default 2)")
      ->check(finiteIn(0.0, 20.0));
  sub->add_option("--refine", a->refine, "Nelder-Mead runs after the grid (default 40)")
      ->check(integerIn(0, 100000));
  sub->add_flag("--trace", a->trace, "Also print every evaluated point");
  sub->callback([&ctx, a] {
    ctx.action = [&ctx, a] {
      const Samples s = loadSamples(a->input);
      if (!s.has_truth) {
        throw CliError("--input: " + a->input +
                       " has no ground-truth columns q1..q7, qd1..qd7, qdd1..qdd7 (expected a "
                       "`simulate` recording)");
      }
      if (a->grid_points < 1 || a->grid_points > 50) {
        throw CliError("--grid-points: " + std::to_string(a->grid_points) + " (expected 1 to 50)");
      }
      if (!(a->decades >= 0.0) || a->refine < 0) {
        throw CliError("--decades/--refine: expected non-negative values");
      }
      const core::DeviceModel& m = ctx.model();
      auto e = makeEstimatorOrFail(a->estimator, m, s.rate_hz);
      core::TruthTuneOptions opt;
      opt.estimator = a->estimator;
      opt.signal = a->signal;
      opt.start = startValues(m, s.rate_hz, a->estimator, a->preset, a->sets);
      if (!a->keys.empty()) opt.keys = keysOrFail(a->keys, *e, "--keys");
      opt.grid_points = a->grid_points;
      opt.grid_decades = a->decades;
      opt.max_refine_evaluations = a->refine;
      opt.warmup_s = kWarmupS;
      core::TruthTuneResult r;
      try {
        r = core::truthTune(m, s.rate_hz, s.in, s.truth, opt);
      } catch (const std::invalid_argument& ex) {
        throw CliError(std::string(ex.what()).find("signal") != std::string::npos
                           ? std::string("--signal: ") + ex.what()
                           : std::string(ex.what()));
      }
      nlohmann::json doc;
      doc["estimator"] = r.estimator;
      doc["signal"] = r.signal;
      doc["best"] = pointJson(r.best);
      doc["start"] = pointJson(r.start);
      std::map<std::string, double> chosen = opt.start;
      for (const auto& [k, v] : r.best.parameters)
        chosen[k] = v;
      doc["scores"] = scoresWith(m, s, a->estimator, chosen);
      doc["evaluations"] = r.evaluations;
      doc["rate_hz"] = s.rate_hz;
      doc["warmup_s"] = kWarmupS;
      if (a->trace) {
        nlohmann::json t = nlohmann::json::array();
        for (const core::TruthTunePoint& p : r.trace)
          t.push_back(pointJson(p));
        doc["trace"] = t;
      }
      ctx.print(doc);
    };
  });
}

namespace {

// ---------------------------------------------------------------- soak

struct SoakArgs {
  std::string estimator = "nmkf", preset;
  std::uint64_t steps = 1000000, seed = 1;
  double rate = 1000.0;
};

}  // namespace

void registerSoak(CLI::App& app, CliContext& ctx) {
  auto a = std::make_shared<SoakArgs>();
  CLI::App* sub = app.add_subcommand(
      "soak",
      "Runs one estimator for --steps steps on seeded bounded random and adversarial input "
      "(encoder jumps, stuck readings, NaN samples, torques at and beyond the limits, bursts of "
      "repeated samples with irregular time stamps, sudden large steps in q, readings far "
      "outside the joint range). Prints {\"estimator\", \"steps\", \"seed\", \"rate_hz\", "
      "\"preset\", \"non_finite_outputs\" (must be 0), \"invalid_outputs\", \"nan_inputs\", "
      "\"restarts\", \"restarts_by_reason\", \"restart_mismatches\", \"counter_consistent\", "
      "\"covariance\": {\"checks\", \"min_eigenvalue\", \"min_correlation_eigenvalue\", "
      "\"max_asymmetry\"} or null, \"ns_per_step\" (thread CPU time), \"wall_s\"}.");
  sub->add_option("--estimator", a->estimator, "Estimator: " + knownEstimators());
  sub->add_option("--steps", a->steps, "Steps to run (default 1e6)")
      ->check(unsignedIn(1, std::uint64_t(1) << 40));
  sub->add_option("--seed", a->seed, "Seed of the input generator")->check(seedValue());
  sub->add_option("--rate", a->rate, "Sample rate [Hz]")->check(positiveUpTo(100000.0));
  sub->add_option("--preset", a->preset, "Built-in preset, preset file or none (default none)");
  sub->callback([&ctx, a] {
    ctx.action = [&ctx, a] {
      if (a->steps < 1) throw CliError("--steps: expected at least 1 step");
      const core::DeviceModel& m = ctx.model();
      auto e = makeEstimatorOrFail(a->estimator, m, a->rate);
      const StartingTuning tuning = startingTuning(a->preset.empty() ? "none" : a->preset, "", "");
      applyStartingTuning(*e, tuning, m, a->rate);
      core::SoakOptions opt;
      opt.steps = a->steps;
      opt.seed = a->seed;
      opt.rate_hz = a->rate;
      // As in the engine: the step hands its self-tuning windows over, and a second thread runs
      // the searches on the adversarial data while the soak goes on.
      e->setAsyncTuning(true);
      std::atomic<bool> done{false};
      std::thread tuner([&] {
        while (!done.load()) {
          if (!e->runPendingTune()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
        }
      });
      const auto wall0 = std::chrono::steady_clock::now();
      core::SoakResult r;
      try {
        r = core::runSoak(*e, m, opt);
      } catch (...) {
        done = true;
        tuner.join();
        throw;
      }
      done = true;
      tuner.join();
      const double wall =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
      nlohmann::json doc;
      doc["estimator"] = a->estimator;
      doc["steps"] = r.steps;
      doc["seed"] = a->seed;
      doc["rate_hz"] = a->rate;
      doc["preset"] = core::tuningLabel(tuning.preset);
      const core::SelfTuneStatus st = e->selfTuneStatus();
      doc["self_tune"] = st.supported ? nlohmann::json{{"tunes", st.tunes},
                                                       {"late", st.late},
                                                       {"skipped", st.skipped},
                                                       {"search_cpu_s", st.search_cpu_s}}
                                      : nlohmann::json(nullptr);
      doc["non_finite_outputs"] = r.non_finite_outputs;
      doc["invalid_outputs"] = r.invalid_outputs;
      doc["nan_inputs"] = r.nan_inputs;
      doc["restarts"] = r.restarts;
      nlohmann::json why = nlohmann::json::object();
      for (core::RestartReason reason : core::kRestartReasons) {
        if (reason != core::RestartReason::None) {
          why[core::toString(reason)] = r.restarts_by_reason[std::size_t(reason)];
        }
      }
      doc["restarts_by_reason"] = why;
      doc["restart_mismatches"] = r.restart_mismatches;
      doc["counter_consistent"] = r.counter_consistent;
      if (r.has_covariance) {
        doc["covariance"] = {{"checks", r.covariance_checks},
                             {"min_eigenvalue", r.min_eigenvalue},
                             {"min_correlation_eigenvalue", r.min_correlation_eigenvalue},
                             {"max_asymmetry", r.max_asymmetry}};
      } else {
        doc["covariance"] = nullptr;
      }
      doc["ns_per_step"] = r.cpu_ns_per_step;
      doc["wall_s"] = wall;
      ctx.print(doc);
    };
  });
}

}  // namespace hapticon::cli
