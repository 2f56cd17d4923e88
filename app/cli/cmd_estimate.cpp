// SPDX-License-Identifier: MIT
// hapticon-cli estimate | benchmark | autotune | truth-tune | soak: the estimators of
// hapticon::core offline.
//   estimate   runs one estimator over a recording (the `simulate` CSV format) and scores it;
//   benchmark  simulates a scenario once and runs every estimator on the same samples;
//   autotune   chooses an estimator's parameters from measurements alone;
//   truth-tune finds the best parameters with ground truth (the reference autotune is judged by);
//   soak       runs one estimator for many steps on adversarial input (the divergence guard).
// Each prints one JSON document on stdout (SI units); bad input is a CliError (exit 2).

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

std::string knownEstimators() {
  std::string known;
  for (const std::string& n : core::estimatorNames())
    known += (known.empty() ? "" : ", ") + n;
  return known;
}

Samples loadSamples(const std::string& path) {
  core::Recording rec;
  try {
    rec = core::Recording::read(path, core::recordingInputColumns());
  } catch (const core::RecordingCsvError& e) {
    throw CliError(std::string("--input: ") + e.what());
  }
  Samples s;
  try {
    // The rate the replay backend runs the same file at (one code path).
    s.rate_hz = core::recordingRate(rec);
    // Every value used finite, as the replay backend checks the same file: a NaN from an
    // encoder is refused with its line and column, never estimated over.
    std::vector<std::string> used = core::recordingInputColumns();
    if (rec.hasTruth()) {
      for (std::string& c : core::truthCsvColumns())
        used.push_back(std::move(c));
    }
    core::requireFinite(rec, used);
  } catch (const core::RecordingCsvError& e) {
    throw CliError(std::string("--input: ") + e.what());
  }
  const std::size_t n = rec.rows();
  s.in.resize(n);
  const std::vector<double>& t = rec.values("t");
  for (std::size_t k = 0; k < n; ++k) {
    s.in[k].t = t[k];
    s.in[k].q_meas = rec.joints7(k, "qm");
    s.in[k].tau_m = rec.joints7(k, "tau");
  }
  if (rec.hasTruth()) {
    s.has_truth = true;
    s.truth.q.resize(n);
    s.truth.qd.resize(n);
    s.truth.qdd.resize(n);
    for (std::size_t k = 0; k < n; ++k) {
      s.truth.q[k] = rec.joints7(k, "q");
      s.truth.qd[k] = rec.joints7(k, "qd");
      s.truth.qdd[k] = rec.joints7(k, "qdd");
    }
  }
  return s;
}

std::unique_ptr<core::Estimator> makeEstimatorOrFail(const std::string& name,
                                                     const core::DeviceModel& m, double rate) {
  try {
    return core::makeEstimator(name, m, rate);
  } catch (const std::invalid_argument& e) {
    throw CliError(std::string("--estimator: ") + e.what());
  }
}

namespace {

// "key=value" (or "estimator.key=value" when `qualified`).
struct Assignment {
  std::string estimator, key;
  double value = 0.0;
};

Assignment parseAssignment(const std::string& text, bool qualified) {
  const std::size_t eq = text.find('=');
  const char* form = qualified ? "ESTIMATOR.KEY=VALUE" : "KEY=VALUE";
  if (eq == std::string::npos || eq == 0) {
    throw CliError("--set: '" + text + "' (expected " + form + ")");
  }
  Assignment a;
  a.key = text.substr(0, eq);
  if (qualified) {
    const std::size_t dot = a.key.find('.');
    if (dot == std::string::npos || dot == 0 || dot + 1 == a.key.size()) {
      throw CliError("--set: '" + text + "' (expected " + form + ")");
    }
    a.estimator = a.key.substr(0, dot);
    a.key = a.key.substr(dot + 1);
  }
  a.value = parseNumberList(text.substr(eq + 1), 1, "--set " + a.key)[0];
  return a;
}

void applyOrFail(core::Estimator& e, const std::string& key, double value) {
  try {
    e.setParameter(key, value);
  } catch (const std::invalid_argument& ex) {
    throw CliError(std::string("--set: ") + ex.what());
  }
}

nlohmann::json parametersJson(const core::Estimator& e) {
  nlohmann::json j = nlohmann::json::object();
  for (const core::ParameterInfo& p : e.parameters())
    j[p.key] = e.parameter(p.key);
  return j;
}

nlohmann::json signalJson(const core::SignalSummary& s) {
  nlohmann::json j;
  nlohmann::json rmse = nlohmann::json::array(), mx = nlohmann::json::array(),
                 lag = nlohmann::json::array();
  for (const core::SignalScore& sc : s.per_joint) {
    rmse.push_back(sc.rmse);
    mx.push_back(sc.max_abs);
    lag.push_back(sc.lag_s * 1e3);
  }
  j["rmse"] = s.rmse;
  j["rmse_per_joint"] = rmse;
  j["max"] = s.max_abs;
  j["max_per_joint"] = mx;
  j["lag_ms"] = s.lag_s * 1e3;
  j["lag_ms_per_joint"] = lag;
  return j;
}

nlohmann::json reportJson(const core::EvaluationReport& r) {
  nlohmann::json j;
  if (r.has_truth) {
    j["q"] = signalJson(r.q);
    j["qd"] = signalJson(r.qd);
    j["qdd"] = signalJson(r.qdd);
  }
  if (r.has_nis) {
    j["nis"] = {{"mean", r.nis.mean},
                {"lo", r.nis.lo},
                {"hi", r.nis.hi},
                {"dof", r.nis.dof},
                {"consistent", r.nis.consistent()},
                {"whiteness_outside", r.whiteness_outside}};
  } else {
    j["nis"] = nullptr;
  }
  j["step_ns"] = r.step_ns;
  if (r.self_tune.supported) {
    j["self_tune"] = {{"enabled", r.self_tune.enabled},
                      {"tunes", r.self_tune.tunes},
                      {"late", r.self_tune.late},
                      {"skipped", r.self_tune.skipped},
                      {"last_tune_t", r.self_tune.last_tune_t},
                      {"search_ns_per_step", r.search_ns_per_step}};
  } else {
    j["self_tune"] = nullptr;
  }
  j["scored_samples"] = r.samples;
  j["invalid_samples"] = r.invalid;
  j["restarts"] = r.restarts;
  nlohmann::json why = nlohmann::json::object();
  for (core::RestartReason reason : core::kRestartReasons) {
    const std::size_t n = r.restarts_by_reason[std::size_t(reason)];
    if (reason != core::RestartReason::None && n > 0) why[core::toString(reason)] = n;
  }
  j["restart_reasons"] = why;
  return j;
}

// ---------------------------------------------------------------- estimate

struct EstimateArgs {
  std::string input, out, estimator = "nmkf", preset, pre_tune = "auto";
  std::vector<std::string> sets;
};

std::string fixed(double v, int digits) {
  std::ostringstream o;
  o << std::fixed << std::setprecision(digits) << v;
  return o.str();
}

// Offline the whole recording is at hand: a recording that ends before or soon after the online
// self-tuning's first result (core::kFirstTuneSeconds) would otherwise run (mostly) on its
// starting values, so `auto` runs the first search on the whole recording before the estimate
// when it is shorter than twice that (`on`: always, `off`: never). The report says what happened
// and why.
nlohmann::json preTune(core::Estimator& e, const Samples& s, const std::string& mode) {
  const double duration = double(s.in.size()) / s.rate_hz;
  nlohmann::json j = {{"mode", mode}, {"recording_s", duration}, {"ran", false}};
  const core::SelfTuneStatus st = e.selfTuneStatus();
  // Short: the online result would be in force for less than half the recording (a 3 s one
  // would get it at its last sample).
  const bool short_recording = duration < 2.0 * core::kFirstTuneSeconds;
  auto say = [&](const std::string& text) {
    j["note"] = text;
    return j;
  };
  if (!st.supported) return say("the estimator does not tune itself");
  if (!st.enabled) return say("adapt = 0: the self-tuning is off");
  if (duration < core::kMinTuneSeconds) {
    return say("recording too short for any tune (" + fixed(duration, 2) + " s; a search needs " +
               fixed(core::kMinTuneSeconds, 1) + " s): the estimate ran on the starting values");
  }
  if (mode == "off") {
    return say(short_recording ? "off: the online self-tuning's first result (at " +
                                     fixed(core::kFirstTuneSeconds, 1) +
                                     " s) came late or never in this recording, so the estimate "
                                     "ran mostly on the starting values"
                               : "off");
  }
  if (mode == "auto" && !short_recording) {
    return say("not needed: the online self-tuning's first result is in force at " +
               fixed(core::kFirstTuneSeconds, 1) + " s");
  }
  j["ran"] = core::tuneOn(e, s.in);
  if (!j["ran"].get<bool>())
    return say("the search failed: the estimate ran on the starting values");
  return say("the first self-tuning search ran on the whole recording, then the estimate" +
             std::string(short_recording ? " (online, the first result is in force at " +
                                               fixed(core::kFirstTuneSeconds, 1) +
                                               " s, too late for this recording)"
                                         : ""));
}

void registerEstimate(CLI::App& app, CliContext& ctx) {
  auto a = std::make_shared<EstimateArgs>();
  CLI::App* sub = app.add_subcommand(
      "estimate",
      "Runs an estimator offline over a recording in the `simulate` CSV format (t, qm1..qm7, "
      "tau1..tau7 needed; the ground-truth columns q*, qd*, qdd* are used for scores when "
      "present). Writes OUT.csv with t, q_hat1..6, qd_hat1..6, qdd_hat1..6 and prints "
      "{\"estimator\", \"rate_hz\", \"samples\", \"warmup_s\", \"parameters\", \"scores\": "
      "{\"q\"|\"qd\"|\"qdd\": {\"rmse\", \"rmse_per_joint\", \"max\", \"lag_ms\", ...}, "
      "\"nis\": {\"mean\", \"lo\", \"hi\"}, \"step_ns\", \"restarts\", \"restart_reasons\"}, "
      "\"tuning\": {\"preset\", \"rule\"}, \"preset\", \"pre_tune\", \"adaptation\"}. Scores "
      "skip a 1 s warm-up.");
  sub->add_option("--input", a->input, "Recording CSV (simulate format)")->required();
  sub->add_option("--out", a->out, "Output CSV of the estimates")->required();
  sub->add_option("--estimator", a->estimator, "Estimator: " + knownEstimators());
  sub->add_option("--preset", a->preset,
                  "Built-in preset (device-default, paper), a preset JSON file, or none (default: "
                  "the tuning rule for the scenario named in FILE.csv.meta.json, which simulate "
                  "writes; without it the estimators' defaults)");
  sub->add_option("--set", a->sets, "Parameter KEY=VALUE (repeatable; after --preset)");
  sub->add_option("--pre-tune", a->pre_tune,
                  "Self-tuning filters: run the first search on the whole recording before the "
                  "estimate: auto (when the recording is shorter than 6 s, twice the online "
                  "self-tuning's first result), on, off")
      ->check(CLI::IsMember({"auto", "on", "off"}));
  sub->callback([&ctx, a] {
    ctx.action = [&ctx, a] {
      const Samples s = loadSamples(a->input);
      const core::DeviceModel& m = ctx.model();
      auto e = makeEstimatorOrFail(a->estimator, m, s.rate_hz);
      const std::string scenario = recordingScenario(a->input);
      const StartingTuning tuning = startingTuning(
          a->preset, scenario,
          scenario.empty() ? "no " + recordingMetaPath(a->input) : recordingMetaPath(a->input));
      applyStartingTuning(*e, tuning, m, s.rate_hz);
      for (const std::string& t : a->sets) {
        const Assignment as = parseAssignment(t, false);
        applyOrFail(*e, as.key, as.value);
      }
      const nlohmann::json pre_tune = preTune(*e, s, a->pre_tune);
      std::vector<core::EstimatorOutput> out;
      const core::EvaluationReport r = core::evaluateEstimator(
          *e, s.in, s.has_truth ? &s.truth : nullptr, s.rate_hz, kWarmupS, &out);
      std::vector<std::string> cols{"t"};
      for (const char* p : {"q_hat", "qd_hat", "qdd_hat"}) {
        for (const std::string& c : core::jointColumnNames(p, 6))
          cols.push_back(c);
      }
      writeCsvOrFail([&] {
        core::CsvWriter w(a->out, cols);
        for (std::size_t k = 0; k < out.size(); ++k) {
          w.add(s.in[k].t);
          w.add(out[k].q.head<6>());
          w.add(out[k].qd.head<6>());
          w.add(out[k].qdd.head<6>());
          w.endRow();
        }
        w.close();
      });
      nlohmann::json doc;
      doc["estimator"] = a->estimator;
      doc["input"] = a->input;
      doc["output"] = a->out;
      doc["rate_hz"] = s.rate_hz;
      doc["samples"] = s.in.size();
      doc["warmup_s"] = kWarmupS;
      doc["has_truth"] = s.has_truth;
      doc["scenario"] = scenario.empty() ? nlohmann::json(nullptr) : nlohmann::json(scenario);
      doc["tuning"] = tuningJson(tuning);
      doc["preset"] = core::tuningLabel(tuning.preset);
      doc["pre_tune"] = pre_tune;
      doc["adaptation"] = adaptationJson(*e);
      doc["parameters"] = parametersJson(*e);
      doc["scores"] = reportJson(r);
      ctx.print(doc);
    };
  });
}

// ---------------------------------------------------------------- benchmark

struct BenchmarkArgs {
  std::string scenario = "operator", estimators, preset;
  double duration = 10.0, rate = 1000.0;
  std::uint64_t seed = 1;
  bool markdown = false;
  std::vector<std::string> sets;
};

std::vector<std::string> splitNames(const std::string& text) {
  std::vector<std::string> names;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (!item.empty()) names.push_back(item);
  }
  return names;
}

std::string markdownTable(const nlohmann::json& doc) {
  std::ostringstream os;
  os << "Scenario `" << doc["scenario"].get<std::string>() << "`, "
     << doc["duration_s"].get<double>() << " s at " << doc["rate_hz"].get<double>() << " Hz, seed "
     << doc["seed"].get<std::uint64_t>()
     << "; tuning: " << doc["tuning"]["preset"].get<std::string>() << " ("
     << doc["tuning"]["rule"].get<std::string>()
     << "); RMSE mean over joints 1-6 after a 1 s warm-up; lag mean over joints.\n\n";
  os << "| estimator | q RMSE [rad] | q̇ RMSE [rad/s] | q̈ RMSE [rad/s²] | q̈ max [rad/s²] | "
        "q̇ lag [ms] | q̈ lag [ms] | NIS mean [95 % bounds] | restarts | step [ns] |\n";
  os << "|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& [name, e] : doc["estimators"].items()) {
    auto num = [](double v, int prec) {
      std::ostringstream s;
      s << std::setprecision(prec) << v;
      return s.str();
    };
    os << "| " << name << " | " << num(e["q"]["rmse"].get<double>(), 3) << " | "
       << num(e["qd"]["rmse"].get<double>(), 3) << " | " << num(e["qdd"]["rmse"].get<double>(), 3)
       << " | " << num(e["qdd"]["max"].get<double>(), 3) << " | "
       << num(e["qd"]["lag_ms"].get<double>(), 3) << " | "
       << num(e["qdd"]["lag_ms"].get<double>(), 3) << " | ";
    if (e["nis"].is_null()) {
      os << "- | ";
    } else {
      os << num(e["nis"]["mean"].get<double>(), 4) << " [" << num(e["nis"]["lo"].get<double>(), 4)
         << ", " << num(e["nis"]["hi"].get<double>(), 4) << "] | ";
    }
    os << e["restarts"].get<std::size_t>() << " | " << num(e["step_ns"].get<double>(), 4) << " |\n";
  }
  return os.str();
}

void registerBenchmark(CLI::App& app, CliContext& ctx) {
  auto a = std::make_shared<BenchmarkArgs>();
  CLI::App* sub = app.add_subcommand(
      "benchmark",
      "Simulates a scenario once and runs every estimator (or --estimators a,b) on the same "
      "samples. Prints {\"scenario\", \"seed\", \"duration_s\", \"rate_hz\", \"estimators\": "
      "{NAME: {\"q\"|\"qd\"|\"qdd\": {\"rmse\" (mean over joints 1-6, SI), \"rmse_per_joint\": "
      "[6], \"max\", \"lag_ms\"}, \"nis\": {\"mean\", \"lo\", \"hi\"} or null, \"step_ns\" (all "
      "joints), \"restarts\", \"restart_reasons\", \"adaptation\", \"parameters\"}}, \"tuning\": "
      "{\"preset\", \"rule\"}, \"preset\"}; scores after a 1 s warm-up. --markdown prints a "
      "table instead.");
  std::string scenarios;
  for (const std::string& n : core::scenarioNames())
    scenarios += (scenarios.empty() ? "" : ", ") + n;
  sub->add_option("--scenario", a->scenario, "Scenario (" + scenarios + ")");
  sub->add_option("--duration", a->duration, "Simulated time [s]")->check(positiveUpTo(1e6));
  sub->add_option("--seed", a->seed, "Scenario and encoder seed")->check(seedValue());
  sub->add_option("--rate", a->rate, "Control and sample rate [Hz]")->check(positiveUpTo(100000.0));
  sub->add_option("--estimators", a->estimators, "Comma-separated estimator names (default all)");
  sub->add_option("--preset", a->preset,
                  "Built-in preset, preset file or none, applied to each (default: the tuning "
                  "rule for --scenario: paper for paper, else the defaults)");
  sub->add_option("--set", a->sets, "ESTIMATOR.KEY=VALUE (repeatable; after --preset)");
  sub->add_flag("--markdown", a->markdown, "Print a Markdown table instead of JSON");
  sub->callback([&ctx, a] {
    ctx.action = [&ctx, a] {
      if (!(a->duration > kWarmupS)) {
        throw CliError("--duration: " + std::to_string(a->duration) +
                       " s (expected more than the 1 s warm-up)");
      }
      const core::DeviceModel& m = ctx.model();
      std::vector<std::string> names =
          a->estimators.empty() ? core::estimatorNames() : splitNames(a->estimators);
      std::vector<std::unique_ptr<core::Estimator>> ests;
      for (const std::string& n : names)
        ests.push_back(makeEstimatorOrFail(n, m, a->rate));
      const StartingTuning tuning = startingTuning(a->preset, a->scenario, "");
      for (auto& e : ests)
        applyStartingTuning(*e, tuning, m, a->rate);
      for (const std::string& t : a->sets) {
        const Assignment as = parseAssignment(t, true);
        bool found = false;
        for (auto& e : ests) {
          if (e->name() == as.estimator) {
            applyOrFail(*e, as.key, as.value);
            found = true;
          }
        }
        if (!found) throw CliError("--set: estimator '" + as.estimator + "' is not benchmarked");
      }

      core::SimulationSettings settings;
      settings.scenario = a->scenario;
      settings.duration_s = a->duration;
      settings.rate_hz = a->rate;
      settings.seed = a->seed;
      Samples s;
      s.rate_hz = a->rate;
      s.has_truth = true;
      core::SimulationResult sim;
      try {
        core::SimulatedSamples ss = core::simulateSamples(m, settings);
        s.in = std::move(ss.in);
        s.truth = std::move(ss.truth);
        sim = ss.result;
      } catch (const std::invalid_argument& e) {
        throw CliError(e.what());
      }
      if (sim.status != core::KinStatus::Ok) {
        throw std::runtime_error("simulation stopped at t = " + std::to_string(sim.failure_time) +
                                 " s: " + std::string(core::toString(sim.status)));
      }
      nlohmann::json doc;
      doc["scenario"] = a->scenario;
      doc["seed"] = a->seed;
      doc["duration_s"] = a->duration;
      doc["rate_hz"] = a->rate;
      doc["warmup_s"] = kWarmupS;
      doc["tuning"] = tuningJson(tuning);
      doc["preset"] = core::tuningLabel(tuning.preset);
      nlohmann::json table = nlohmann::json::object();
      for (auto& e : ests) {
        const core::EvaluationReport r =
            core::evaluateEstimator(*e, s.in, &s.truth, s.rate_hz, kWarmupS);
        nlohmann::json j = reportJson(r);
        j["adaptation"] = adaptationJson(*e);
        j["parameters"] = parametersJson(*e);
        table[std::string(e->name())] = j;
      }
      doc["estimators"] = table;
      if (a->markdown) {
        ctx.out << markdownTable(doc);
      } else {
        ctx.print(doc);
      }
    };
  });
}

// ---------------------------------------------------------------- autotune

struct AutotuneArgs {
  std::string input, estimator = "nmkf", preset, criterion = "prediction", horizons, keys;
  std::vector<std::string> sets;
  double seconds = 10.0;
  bool no_rescale = false, no_per_joint = false;
};

}  // namespace

// Start values: the preset's entry for `estimator`, then the --set assignments (checked on a
// scratch estimator so that a bad key or value names --set).
std::map<std::string, double> startValues(const core::DeviceModel& m, double rate,
                                          const std::string& estimator, const std::string& preset,
                                          const std::vector<std::string>& sets) {
  std::map<std::string, double> start;
  auto e = makeEstimatorOrFail(estimator, m, rate);
  if (!preset.empty()) {
    const core::EstimatorPreset p = presetOrFail(preset, m, rate);
    const auto it = p.values.find(estimator);
    if (it != p.values.end()) {
      applyPresetOrFail(*e, p);
      start = it->second;
    }
  }
  for (const std::string& t : sets) {
    const Assignment as = parseAssignment(t, false);
    applyOrFail(*e, as.key, as.value);
    start[as.key] = as.value;
  }
  return start;
}

std::vector<std::string> keysOrFail(const std::string& text, const core::Estimator& e,
                                    const char* option) {
  std::vector<std::string> keys = splitNames(text);
  for (const std::string& k : keys) {
    bool known = false;
    std::string list;
    for (const core::ParameterInfo& p : e.parameters()) {
      known = known || p.key == k;
      list += (list.empty() ? "" : ", ") + p.key;
    }
    if (!known) {
      throw CliError(std::string(option) + ": '" + k + "' is not a parameter of " +
                     std::string(e.name()) + " (known: " + list + ")");
    }
  }
  return keys;
}

// Scores of `e` with `values` applied over the whole recording (needs truth).
nlohmann::json scoresWith(const core::DeviceModel& m, const Samples& s, const std::string& name,
                          const std::map<std::string, double>& values) {
  auto e = makeEstimatorOrFail(name, m, s.rate_hz);
  if (core::hasParameter(*e, "adapt")) e->setParameter("adapt", 0.0);  // the values as chosen
  for (const auto& [k, v] : values)
    e->setParameter(k, v);
  const core::EvaluationReport r = core::evaluateEstimator(*e, s.in, &s.truth, s.rate_hz, kWarmupS);
  return reportJson(r);
}

namespace {

void registerAutotune(CLI::App& app, CliContext& ctx) {
  auto a = std::make_shared<AutotuneArgs>();
  CLI::App* sub = app.add_subcommand(
      "autotune",
      "Chooses an estimator's parameters from the last --seconds of a recording's measurements "
      "(t, qm*, tau*; no ground truth used). Criterion `prediction` (default): the multi-step "
      "prediction error of the measurements (horizons --horizons), then, for the Kalman "
      "filters, the noise intensities rescaled together to a consistent NIS; `likelihood`: the "
      "one-step innovation likelihood. A log grid, then Nelder-Mead. Prints {\"estimator\", "
      "\"criterion\", \"parameters\" (chosen), \"initial\", \"cost\", \"initial_cost\", "
      "\"log_likelihood\", \"initial_log_likelihood\", \"scale\", \"nis_mean\", "
      "\"prediction_rms\", \"evaluations\", \"samples\", \"seconds\"} and, when the recording "
      "has ground truth, \"scores\" of the chosen and the initial values over the whole "
      "recording (truth used for the report only).");
  sub->add_option("--input", a->input, "Recording CSV (simulate format)")->required();
  sub->add_option("--seconds", a->seconds, "Use the last N seconds of the recording [s]")
      ->check(positiveUpTo(1e6));
  sub->add_option("--estimator", a->estimator, "Estimator: " + knownEstimators());
  sub->add_option("--preset", a->preset, "Start from a built-in preset or preset file");
  sub->add_option("--set", a->sets, "Start value KEY=VALUE (repeatable; after --preset)");
  sub->add_option("--criterion", a->criterion, "prediction (default) or likelihood");
  sub->add_option("--horizons", a->horizons,
                  "Prediction horizons [s], comma-separated (default 0.002,0.005)");
  sub->add_option("--keys", a->keys, "Parameters to tune, comma-separated (default per estimator)");
  sub->add_flag("--no-rescale", a->no_rescale,
                "prediction: keep the noise scale (no NIS rescale of the Kalman filters)");
  sub->add_flag("--no-per-joint", a->no_per_joint,
                "prediction, nmkf: keep one tau_ext_rw for all joints (no tau_ext_rw_j1..6)");
  sub->callback([&ctx, a] {
    ctx.action = [&ctx, a] {
      if (!(a->seconds > 0.0)) throw CliError("--seconds: expected a positive number of seconds");
      const Samples s = loadSamples(a->input);
      const core::DeviceModel& m = ctx.model();
      auto e = makeEstimatorOrFail(a->estimator, m, s.rate_hz);
      core::AutotuneOptions opt;
      opt.estimator = a->estimator;
      try {
        opt.criterion = core::autotuneCriterionFromString(a->criterion);
      } catch (const std::invalid_argument& ex) {
        throw CliError(std::string("--criterion: ") + ex.what());
      }
      opt.start = startValues(m, s.rate_hz, a->estimator, a->preset, a->sets);
      if (!a->horizons.empty()) {
        opt.horizons_s = parseNumberList(a->horizons, 1, 16, "--horizons");
      }
      if (!a->keys.empty()) opt.keys = keysOrFail(a->keys, *e, "--keys");
      opt.rescale = !a->no_rescale;
      opt.per_joint = !a->no_per_joint;
      const std::size_t want = std::size_t(std::lround(a->seconds * s.rate_hz));
      const std::size_t take = std::min(want, s.in.size());
      const std::span<const core::EstimatorInput> tail(s.in.data() + (s.in.size() - take), take);
      core::AutotuneResult r;
      try {
        r = core::autotune(m, s.rate_hz, tail, opt);
      } catch (const std::invalid_argument& ex) {
        throw CliError(ex.what());
      }
      nlohmann::json doc;
      doc["estimator"] = r.estimator;
      doc["criterion"] = core::toString(r.criterion);
      doc["parameters"] = r.parameters;
      doc["initial"] = r.initial;
      doc["cost"] = r.cost;
      doc["initial_cost"] = r.initial_cost;
      doc["log_likelihood"] = r.log_likelihood;
      doc["initial_log_likelihood"] = r.initial_log_likelihood;
      doc["scale"] = r.scale;
      doc["nis_mean"] = r.nis_mean;
      doc["prediction_rms"] = r.prediction_rms;
      if (r.criterion == core::AutotuneCriterion::PredictionError) {
        doc["horizons_s"] = opt.horizons_s;
      }
      doc["evaluations"] = r.evaluations;
      doc["samples"] = r.samples;
      doc["seconds"] = double(take) / s.rate_hz;
      doc["rate_hz"] = s.rate_hz;
      if (s.has_truth) {
        std::map<std::string, double> chosen = opt.start, initial = opt.start;
        for (const auto& [k, v] : r.parameters)
          chosen[k] = v;
        doc["scores"] = scoresWith(m, s, a->estimator, chosen);
        doc["initial_scores"] = scoresWith(m, s, a->estimator, initial);
      }
      ctx.print(doc);
    };
  });
}

}  // namespace

void registerEstimateCommands(CLI::App& app, CliContext& ctx) {
  registerEstimate(app, ctx);
  registerBenchmark(app, ctx);
  registerAutotune(app, ctx);
  registerTruthTune(app, ctx);
  registerSoak(app, ctx);
}

}  // namespace hapticon::cli
