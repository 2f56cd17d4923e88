// SPDX-License-Identifier: MIT
// hapticon-cli self-tune-report: the self-tuning estimators against their fixed defaults and
// their truth-tuned optimum on simulated scenarios (core/estimation/self_tune_evaluation.hpp),
// the figures of docs/estimation-results.md ("Self-tuning").

#include <iomanip>
#include <sstream>
#include <string>
#include <vector>

#include "cli_app.hpp"
#include "hapticon/core/estimation/self_tune_evaluation.hpp"
#include "hapticon/core/simulation/plant_simulator.hpp"
#include "hapticon/core/simulation/simulation.hpp"
#include "option_checks.hpp"

namespace hapticon::cli {
namespace {

struct SelfTuneReportArgs {
  std::string scenarios = "operator", estimators = "nmkf,ekf,ti-kf,kf-pll";
  double duration = 20.0, rate = 1000.0, warmup = 5.0;
  std::uint64_t seed = 1;
  std::string criterion = "prediction";
  bool markdown = false;
};

std::vector<std::string> splitList(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

nlohmann::json scoresJson(const core::SelfTuneScores& s) {
  return {{"q", s.q}, {"qd", s.qd}, {"qdd", s.qdd}};
}

std::string num(double v, int prec) {
  std::ostringstream s;
  s << std::setprecision(prec) << v;
  return s.str();
}

}  // namespace

void registerSelfTuneCommands(CLI::App& app, CliContext& ctx) {
  auto a = std::make_shared<SelfTuneReportArgs>();
  CLI::App* sub = app.add_subcommand(
      "self-tune-report",
      "Simulates each scenario once and runs each estimator three ways on the same samples: "
      "self-tuning (the default), fixed at the description's defaults (adapt=0), and fixed at "
      "its truth-tuned optimum (truth-tune on the q̈ RMSE from the warm-up on). Prints "
      "{\"rate_hz\", \"duration_s\", \"seed\", \"warmup_s\", \"scenarios\": {S: {E: "
      "{\"adaptive\"|\"fixed_default\"|\"optimum\": {\"q\", \"qd\", \"qdd\"} (RMSE from the "
      "warm-up on), \"ratio\" (adaptive/optimum q̈), \"warmup_needed_s\" (earliest start within "
      "15 % to the end; -1 never), \"tunes\", \"late\", \"skipped\", \"step_ns\", "
      "\"search_ns_per_step\", \"invalid\", \"restarts\", \"optimum_invalid\", \"optimum_restarts\", \"optimum_parameters\"}}}}; --markdown a table.");
  sub->add_option("--scenarios", a->scenarios, "Comma-separated scenarios");
  sub->add_option("--estimators", a->estimators, "Comma-separated estimators");
  sub->add_option("--duration", a->duration, "Simulated time [s]")->check(positiveUpTo(1e6));
  sub->add_option("--rate", a->rate, "Sample rate [Hz]")->check(positiveUpTo(100000.0));
  sub->add_option("--seed", a->seed, "Scenario and encoder seed")->check(seedValue());
  sub->add_option("--warmup", a->warmup, "Scores count from here on [s]")
      ->check(finiteIn(0.0, 1e6));
  sub->add_option("--criterion", a->criterion,
                  "Self-tuning search: prediction (adapt=1, the default) or likelihood (adapt=2)");
  sub->add_flag("--markdown", a->markdown, "Print a Markdown table instead of JSON");
  sub->callback([&ctx, a] {
    ctx.action = [&ctx, a] {
      if (!(a->warmup >= 0.0) || !(a->duration >= 2.0 * a->warmup + 1.0)) {
        throw CliError("--duration: " + std::to_string(a->duration) +
                       " s (expected at least twice the warm-up of " +
                       std::to_string(a->warmup) + " s, plus 1 s)");
      }
      if (a->criterion != "prediction" && a->criterion != "likelihood") {
        throw CliError("--criterion: '" + a->criterion + "' (expected prediction or likelihood)");
      }
      const core::DeviceModel& m = ctx.model();
      nlohmann::json doc;
      doc["criterion"] = a->criterion;
      doc["rate_hz"] = a->rate;
      doc["duration_s"] = a->duration;
      doc["seed"] = a->seed;
      doc["warmup_s"] = a->warmup;
      std::ostringstream md;
      md << "Self-tuning (" << a->criterion << ") at " << a->rate << " Hz, " << a->duration << " s, seed " << a->seed
         << "; q̈ RMSE [rad/s²] from " << a->warmup << " s on.\n\n"
         << "| scenario | estimator | self-tuning | fixed defaults | truth optimum | ratio | "
            "warm-up to 15 % [s] | tunes (late) | restarts | optimum restarts | step [ns] | "
            "search [ns/step] |\n"
         << "|---|---|---|---|---|---|---|---|---|---|---|---|\n";
      nlohmann::json scen = nlohmann::json::object();
      for (const std::string& sname : splitList(a->scenarios)) {
        core::SimulationSettings settings;
        settings.scenario = sname;
        settings.duration_s = a->duration;
        settings.rate_hz = a->rate;
        settings.seed = a->seed;
        core::SimulatedSamples sim;
        try {
          sim = core::simulateSamples(m, settings);
        } catch (const std::invalid_argument& e) {
          throw CliError(std::string("--scenarios: ") + e.what());
        }
        if (sim.result.status != core::KinStatus::Ok) {
          throw std::runtime_error("scenario " + sname + ": simulation stopped at t = " +
                                   std::to_string(sim.result.failure_time) + " s");
        }
        const std::vector<core::EstimatorInput>& in = sim.in;
        const core::EvaluationTruth& truth = sim.truth;
        nlohmann::json per = nlohmann::json::object();
        for (const std::string& ename : splitList(a->estimators)) {
          core::SelfTuneEvaluationOptions o;
          o.estimator = ename;
          o.warmup_s = a->warmup;
          o.adapt = a->criterion == "likelihood" ? 2.0 : 1.0;
          core::SelfTuneEvaluation r;
          try {
            r = core::evaluateSelfTune(m, a->rate, in, truth, o);
          } catch (const std::invalid_argument& e) {
            throw CliError(std::string("--estimators: ") + e.what());
          }
          nlohmann::json j;
          j["adaptive"] = scoresJson(r.adaptive);
          j["fixed_default"] = scoresJson(r.fixed_default);
          j["optimum"] = scoresJson(r.optimum);
          j["optimum_parameters"] = r.optimum_parameters;
          j["ratio"] = r.ratio;
          j["warmup_needed_s"] = r.warmup_needed_s;
          j["tunes"] = r.status.tunes;
          j["late"] = r.status.late;
          j["skipped"] = r.status.skipped;
          j["step_ns"] = r.step_ns;
          j["search_ns_per_step"] = r.search_ns_per_step;
          j["invalid"] = r.invalid;
          j["restarts"] = r.restarts;
          j["optimum_invalid"] = r.optimum_invalid;
          j["optimum_restarts"] = r.optimum_restarts;
          per[ename] = j;
          md << "| " << sname << " | " << ename << " | " << num(r.adaptive.qdd, 4) << " | "
             << num(r.fixed_default.qdd, 4) << " | " << num(r.optimum.qdd, 4) << " | "
             << num(r.ratio, 3) << " | " << num(r.warmup_needed_s, 3) << " | " << r.status.tunes
             << " (" << r.status.late << ") | " << r.restarts << " | " << r.optimum_restarts << " | "
             << num(r.step_ns, 4) << " | "
             << num(r.search_ns_per_step, 4) << " |\n";
        }
        scen[sname] = per;
      }
      doc["scenarios"] = scen;
      if (a->markdown) {
        ctx.out << md.str();
      } else {
        ctx.print(doc);
      }
    };
  });
}

}  // namespace hapticon::cli
