// SPDX-License-Identifier: MIT
// hapticon-cli teleop-bench: the teleoperation bench (core/teleop/teleop_bench.hpp) for a table of
// round trips, with the passivity layer on and off, printed as JSON (docs/teleoperation.md).
// --check makes the exit status 1 when the goals fail (the report is still printed):
// at 50 ms RTT with the layer on, no oscillation above 0.5 mm peak to peak from 1 s after contact,
// the master port's observer never below -1 mJ, the steady force in the hand within 20 % of the
// remote one, the drift at most 5 mm after the run; at 200 ms stable too; with the layer off, the
// 50 ms run unstable. --quick runs only those three.

#include <algorithm>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "cli_app.hpp"
#include "hapticon/core/simulation/plant_simulator.hpp"
#include "hapticon/core/teleop/teleop_bench.hpp"
#include "option_checks.hpp"

namespace hapticon::cli {
namespace {

namespace tp = core::teleop;

constexpr double kGoalOscillation = 0.5e-3;  // [m]
constexpr double kGoalObserver = -1e-3;      // [J]
constexpr double kGoalForceError = 0.2;
constexpr double kGoalDrift = 5e-3;  // [m]

struct TeleopOptions {
  std::vector<double> rtt_ms{0.0, 10.0, 50.0, 200.0, 500.0};
  double jitter_ms = 10.0;
  double loss = 0.1;
  double duplicate = 0.0;
  double reorder = 0.0;
  std::string layer = "both";  // on, off, both
  std::uint64_t seed = 1;
  int cycles = 6;
  std::string architecture = "pf";
  double motion_scale = 1.0;
  double force_scale = 1.0;
  double wall_stiffness = 10000.0;
  bool two_port = false;
  bool no_drift_compensation = false;
  bool quick = false;
  bool check = false;
};

struct Run {
  double rtt_ms;
  bool layer;
};

void checkFinite(const char* option, double v, double lo, double hi, const char* unit) {
  if (std::isfinite(v) && v >= lo && v <= hi) return;
  throw CliError(std::string(option) + ": expected a number from " + std::to_string(lo) + " to " +
                 std::to_string(hi) + unit + ", got " + std::to_string(v));
}

void validateOptions(const TeleopOptions& o) {
  if (o.rtt_ms.empty() || o.rtt_ms.size() > 20)
    throw CliError("--rtt: expected 1 to 20 round trips [ms]");
  for (double r : o.rtt_ms)
    checkFinite("--rtt", r, 0.0, 2e3 * tp::kMaxLinkDelay, " [ms]");
  checkFinite("--jitter", o.jitter_ms, 0.0, 1e3 * tp::kMaxLinkDelay, " [ms]");
  checkFinite("--loss", o.loss, 0.0, 0.9, "");
  checkFinite("--duplicate", o.duplicate, 0.0, 1.0, "");
  checkFinite("--reorder", o.reorder, 0.0, 1.0, "");
  checkFinite("--motion-scale", o.motion_scale, 0.1, 10.0, "");
  checkFinite("--force-scale", o.force_scale, 0.1, 10.0, "");
  checkFinite("--wall-stiffness", o.wall_stiffness, 100.0, 1e5, " [N/m]");
  if (o.cycles < 1 || o.cycles > 100) throw CliError("--cycles: expected 1 to 100");
  if (o.layer != "on" && o.layer != "off" && o.layer != "both")
    throw CliError("--layer: expected on, off or both, got '" + o.layer + "'");
  if (o.architecture != "pf" && o.architecture != "pp")
    throw CliError("--architecture: expected pf (position-force) or pp (position-position), got '" +
                   o.architecture + "'");
}

tp::LinkParams linkFor(const TeleopOptions& o, double rtt_ms) {
  tp::LinkParams l;
  l.delay = 0.5e-3 * rtt_ms;
  l.jitter = std::min(1e-3 * o.jitter_ms, l.delay);  // a jittered delay is never negative
  l.loss = o.loss;
  l.duplicate = o.duplicate;
  l.reorder = o.reorder;
  return l;
}

tp::BenchOptions benchOptions(CliContext& ctx, const TeleopOptions& o, const Run& run) {
  tp::BenchOptions b;
  const core::DeviceModel& model = ctx.model();
  const core::Vec7 q = core::makeScenario("static", 1)->initialState(model).q;
  b.master.mass = tp::reflectedMass(model, q);
  b.master.limits = model.commands;
  b.master.force_scale = o.force_scale;
  b.robot.motion_scale = o.motion_scale;
  b.robot.architecture =
      o.architecture == "pp" ? tp::Architecture::PositionPosition : tp::Architecture::PositionForce;
  b.robot.drift_compensation = !o.no_drift_compensation;
  b.environment.wall_stiffness = o.wall_stiffness;
  b.forward = linkFor(o, run.rtt_ms);
  b.backward = linkFor(o, run.rtt_ms);
  b.script.cycles = o.cycles;
  b.layer = run.layer;
  b.two_port = o.two_port;
  b.seed = o.seed;
  return b;
}

nlohmann::json resultJson(const Run& run, const tp::BenchOptions& b, const tp::BenchResult& r) {
  nlohmann::json j;
  j["rtt_ms"] = run.rtt_ms;
  j["layer"] = run.layer;
  j["jitter_ms"] = 1e3 * b.forward.jitter;
  j["loss"] = b.forward.loss;
  j["stable"] = r.stable;
  j["wall_oscillation_pp_mm"] = 1e3 * r.wall_oscillation_pp;
  j["wall_oscillation_late_pp_mm"] = 1e3 * r.wall_oscillation_late_pp;
  j["soft_oscillation_pp_mm"] = 1e3 * r.soft_oscillation_pp;
  j["observer_min_mj"] = 1e3 * r.observer_min;
  j["observer_end_mj"] = 1e3 * r.observer_end;
  j["hand_force_n"] = r.hand_force;
  j["remote_force_n"] = r.remote_force;
  j["force_error"] = r.force_error;
  j["drift_end_mm"] = 1e3 * r.drift_end;
  j["drift_max_mm"] = 1e3 * r.drift_max;
  j["transparency"] = {{"contact_force_rms_error_n", r.contact_force_rms_error},
                       {"free_tracking_rms_mm", 1e3 * r.free_tracking_rms},
                       {"peak_hand_force_n", r.peak_hand_force},
                       {"peak_remote_force_n", r.peak_remote_force},
                       {"peak_handle_speed_m_s", r.peak_handle_speed}};
  j["dissipated_mj"] = {{"master", 1e3 * r.dissipated_master}, {"robot", 1e3 * r.dissipated_robot}};
  j["active"] = {{"master_cycles", r.master_active_cycles}, {"robot_steps", r.robot_active_steps}};
  j["link"] = {{"forward_sent", r.forward_sent},         {"forward_lost", r.forward_lost},
               {"backward_sent", r.backward_sent},       {"backward_lost", r.backward_lost},
               {"command_timeouts", r.command_timeouts}, {"robot_holds", r.robot_holds}};
  j["wall_holds"] = r.wall_holds;
  j["duration_s"] = r.duration;
  return j;
}

const tp::BenchResult* find(const std::vector<std::pair<Run, tp::BenchResult>>& results,
                            double rtt_ms, bool layer) {
  for (const auto& [run, r] : results) {
    if (run.rtt_ms == rtt_ms && run.layer == layer) return &r;
  }
  return nullptr;
}

// The goals of the issue, where the runs include them.
nlohmann::json goalsJson(const std::vector<std::pair<Run, tp::BenchResult>>& results,
                         bool* all_met) {
  nlohmann::json g = nlohmann::json::object();
  *all_met = true;
  const auto add = [&](const char* key, bool met) {
    g[key] = met;
    *all_met = *all_met && met;
  };
  if (const tp::BenchResult* r = find(results, 50.0, true)) {
    add("rtt50_stable", r->wall_holds > 0 && r->wall_oscillation_pp <= kGoalOscillation);
    add("rtt50_observer", r->observer_min >= kGoalObserver);
    add("rtt50_force", r->force_error <= kGoalForceError);
    add("rtt50_drift", r->drift_end <= kGoalDrift);
  }
  if (const tp::BenchResult* r = find(results, 200.0, true))
    add("rtt200_stable", r->wall_holds > 0 && r->wall_oscillation_pp <= kGoalOscillation);
  if (const tp::BenchResult* r = find(results, 50.0, false))
    add("rtt50_off_unstable",
        r->wall_oscillation_pp > kGoalOscillation || r->observer_min < kGoalObserver);
  if (g.empty()) *all_met = false;
  return g;
}

void teleopBench(CliContext& ctx, TeleopOptions o) {
  if (o.quick) o.rtt_ms = {50.0, 200.0};
  validateOptions(o);
  std::vector<Run> runs;
  for (double rtt : o.rtt_ms) {
    if (o.layer != "off") runs.push_back({rtt, true});
    if (o.layer != "on" && (!o.quick || rtt == 50.0)) runs.push_back({rtt, false});
  }
  std::vector<std::pair<Run, tp::BenchResult>> results;
  nlohmann::json rows = nlohmann::json::array();
  for (const Run& run : runs) {
    const tp::BenchOptions b = benchOptions(ctx, o, run);
    tp::BenchResult r;
    try {
      r = tp::runTeleopBench(b);
    } catch (const std::invalid_argument& e) {
      throw CliError(std::string("teleop-bench: ") + e.what());
    }
    rows.push_back(resultJson(run, b, r));
    results.emplace_back(run, r);
  }
  const tp::BenchOptions first = benchOptions(ctx, o, runs.front());
  nlohmann::json doc;
  doc["seed"] = o.seed;
  doc["cycles"] = o.cycles;
  doc["architecture"] = o.architecture;
  doc["two_port"] = o.two_port;
  doc["motion_scale"] = o.motion_scale;
  doc["force_scale"] = o.force_scale;
  doc["master_mass_kg"] = toJson(first.master.mass);
  doc["wall_stiffness_n_m"] = o.wall_stiffness;
  doc["runs"] = rows;
  bool met = false;
  doc["goals"] = goalsJson(results, &met);
  doc["goals_met"] = met;
  ctx.print(doc);
  if (o.check && !met)
    throw CliResultFailure("teleop-bench: the goals are not all met (see goals)");
}

}  // namespace

// cmd_link_relay.cpp.
void registerLinkRelayCommands(CLI::App& app, CliContext& ctx);

void registerTeleopCommands(CLI::App& app, CliContext& ctx) {
  registerLinkRelayCommands(app, ctx);
  auto o = std::make_shared<TeleopOptions>();
  CLI::App* sub = app.add_subcommand(
      "teleop-bench",
      "The teleoperation bench: a simulated master (the reference device's reflected mass, an "
      "operator's hand, the engine's command path), a delayed lossy link each way and the remote "
      "robot against a stiff wall and a soft object, for round trips with the passivity layer on "
      "and off (docs/teleoperation.md); deterministic for --seed");
  sub->add_option("--rtt", o->rtt_ms, "Round trips [ms], comma-separated (0 to 1000)")
      ->delimiter(',')
      ->check(finiteIn(0.0, 2e3 * tp::kMaxLinkDelay));
  sub->add_option("--jitter", o->jitter_ms, "± jitter of each one-way delay [ms] (at most it)")
      ->check(finiteIn(0.0, 1e3 * tp::kMaxLinkDelay));
  sub->add_option("--loss", o->loss, "Loss probability per packet, each way [0, 0.9]")
      ->check(finiteIn(0.0, 0.9));
  sub->add_option("--duplicate", o->duplicate, "Duplication probability per packet, each way")
      ->check(finiteIn(0.0, 1.0));
  sub->add_option("--reorder", o->reorder, "Reordering probability per packet, each way")
      ->check(finiteIn(0.0, 1.0));
  sub->add_option("--layer", o->layer, "The passivity layer: on, off or both (default)");
  sub->add_option("--seed", o->seed, "Seed of the links' draws")->check(seedValue());
  sub->add_option("--cycles", o->cycles, "10 s cycles of the operator's script (default 6)")
      ->check(integerIn(1, 100));
  sub->add_option("--architecture", o->architecture,
                  "pf: position-force (default), pp: position-position");
  sub->add_option("--motion-scale", o->motion_scale, "Robot motion per handle motion [0.1, 10]")
      ->check(finiteIn(0.1, 10.0));
  sub->add_option("--force-scale", o->force_scale, "Hand force per robot force [0.1, 10]")
      ->check(finiteIn(0.1, 10.0));
  sub->add_option("--wall-stiffness", o->wall_stiffness, "The remote wall [N/m] (10000)")
      ->check(finiteIn(100.0, 1e5));
  sub->add_flag("--two-port", o->two_port,
                "The master's half budgets the robot's input energy (else one-port)");
  sub->add_flag("--no-drift-compensation", o->no_drift_compensation,
                "Switch the robot's drift compensator off");
  sub->add_flag("--quick", o->quick, "Only 50 ms (on and off) and 200 ms (on): the goals' runs");
  sub->add_flag("--check", o->check, "Exit status 1 when the goals are not all met");
  sub->callback([&ctx, o] { ctx.action = [&ctx, o] { teleopBench(ctx, *o); }; });
}

}  // namespace hapticon::cli
