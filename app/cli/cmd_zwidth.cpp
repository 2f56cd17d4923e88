// SPDX-License-Identifier: MIT
// hapticon-cli zwidth: the Z-width bench (core/haptics/zwidth.hpp, docs/haptics.md "Z-width"):
// the largest stable wall stiffness at each virtual damping, per velocity source, rate and hand
// condition, on the simulated plant or on a 1-DoF linear plant (with its exact boundary).
// stdout: JSON; --csv FILE: one row per boundary point; stderr: a progress bar. SIGINT stops the
// sweep cleanly: the searches finished so far are reported, the rest marked not done.

#include <atomic>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "cli_app.hpp"
#include "hapticon/core/haptics/zwidth.hpp"
#include "hapticon/core/haptics/zwidth_theory.hpp"
#include "option_checks.hpp"

namespace hapticon::cli {
namespace {

std::atomic<bool> g_zwidth_cancel{false};
void onZWidthSignal(int) {
  g_zwidth_cancel.store(true);
}

// Installs the SIGINT handler for the sweep's lifetime and restores the previous one.
class SigintScope {
 public:
  SigintScope() {
    g_zwidth_cancel.store(false);
    previous_ = std::signal(SIGINT, onZWidthSignal);
  }
  ~SigintScope() { std::signal(SIGINT, previous_ == SIG_ERR ? SIG_DFL : previous_); }
  SigintScope(const SigintScope&) = delete;
  SigintScope& operator=(const SigintScope&) = delete;

 private:
  void (*previous_)(int) = SIG_DFL;
};

struct ZWidthArgs {
  core::ZWidthSettings s;
  std::string plant = "device", sources, rates, hands, csv, backend = "sim";
  bool progress = true, confirm_hands_off = false;
};

std::vector<std::string> splitComma(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ','))
    if (!item.empty()) out.push_back(item);
  return out;
}

void applyLists(ZWidthArgs& a) {
  core::ZWidthSettings& s = a.s;
  if (a.plant == "1dof") {
    s.plant = core::ZWidthPlant::OneDof;
    s.sources = {"backward"};
    s.hands = {core::HandCondition::Released};
  } else if (a.plant != "device") {
    throw CliError("--plant: '" + a.plant + "' (expected device or 1dof)");
  }
  if (!a.sources.empty()) s.sources = splitComma(a.sources);
  for (const std::string& spec : s.sources) {
    try {
      (void)core::parseVelocitySource(spec);
    } catch (const std::invalid_argument& e) {
      throw CliError(std::string("--sources: ") + e.what());
    }
  }
  if (!a.rates.empty()) {
    const std::vector<std::string> items = splitComma(a.rates);
    s.rates_hz = parseNumberList(a.rates, items.empty() ? 1 : items.size(), "--rates");
  }
  if (!a.hands.empty()) {
    s.hands.clear();
    for (const std::string& h : splitComma(a.hands)) {
      if (h == "released") {
        s.hands.push_back(core::HandCondition::Released);
      } else if (h == "grasping") {
        s.hands.push_back(core::HandCondition::Grasping);
      } else {
        throw CliError("--hands: '" + h + "' (expected released and/or grasping)");
      }
    }
  }
  if (const char* why = core::validate(s)) throw CliError(std::string("zwidth: ") + why);
}

nlohmann::json settingsJson(const ZWidthArgs& a) {
  const core::ZWidthSettings& s = a.s;
  nlohmann::json j;
  j["plant"] = a.plant;
  if (s.plant == core::ZWidthPlant::OneDof) {
    j["one_dof"] = {{"mass_kg", s.one_dof.mass},
                    {"damping_ns_per_m", s.one_dof.damping},
                    {"delay_cycles", s.one_dof.delay_cycles}};
  }
  j["sources"] = s.sources;
  j["rates_hz"] = s.rates_hz;
  nlohmann::json hands = nlohmann::json::array();
  for (core::HandCondition h : s.hands)
    hands.push_back(core::toString(h));
  j["hands"] = hands;
  j["stiffness_range_n_per_m"] = {s.k_min, s.k_max};
  j["damping_range_ns_per_m"] = {s.b_min, s.b_max};
  j["damping_points"] = s.damping_points;
  j["bisection_steps"] = s.bisection_steps;
  j["damping_search_stiffness_n_per_m"] = s.damping_search_stiffness;
  j["duration_s"] = s.duration_s;
  j["start_depth_m"] = s.start_depth;
  j["preload_n"] = s.preload_n;
  j["oscillation_counts"] = s.oscillation_counts;
  j["decay_ratio"] = s.decay_ratio;
  j["hand"] = {{"mass_kg", s.hand.mass},
               {"stiffness_n_per_m", s.hand.stiffness},
               {"damping_ns_per_m", s.hand.damping},
               {"push_speed_m_per_s", s.hand.push_speed},
               {"hold_force_n", s.hand.hold_force},
               {"start_gap_m", s.hand.start_gap}};
  j["substep_hz"] = s.substep_hz;
  j["seed"] = s.seed;
  return j;
}

// The 1-DoF plant's exact boundary (eigenvalues) and Hulin's approximation at B, rate.
struct Theory {
  double exact = 0.0, hulin = 0.0;
};
Theory theoryAt(const core::ZWidthSettings& s, double rate, double b) {
  core::OneDofPlant p = s.one_dof;
  p.period = 1.0 / rate;
  return {core::exactMaxStiffness(p, b, s.k_min * 1e-3, s.k_max * 10.0),
          core::hulinMaxStiffness(p, b)};
}

nlohmann::json resultJson(const ZWidthArgs& a, const core::ZWidthResult& r) {
  nlohmann::json doc;
  doc["settings"] = settingsJson(a);
  nlohmann::json curves = nlohmann::json::array();
  for (const core::ZWidthSweepCurve& c : r.curves) {
    nlohmann::json j;
    j["source"] = c.source;
    j["rate_hz"] = c.rate_hz;
    j["hand"] = core::toString(c.hand);
    nlohmann::json points = nlohmann::json::array();
    for (const core::ZWidthBoundaryPoint& p : c.boundary) {
      nlohmann::json pj = {{"damping", p.damping},
                           {"max_stiffness", p.max_stiffness},
                           {"unstable_above", p.unstable_above},
                           {"done", p.done}};
      if (a.s.plant == core::ZWidthPlant::OneDof) {
        const Theory t = theoryAt(a.s, c.rate_hz, p.damping);
        pj["exact_stiffness"] = t.exact;
        pj["hulin_stiffness"] = t.hulin;
      }
      points.push_back(pj);
    }
    j["boundary"] = points;
    j["area_decades2"] = c.area;
    if (a.s.damping_search_stiffness > 0.0) {
      j["max_damping"] = {{"stiffness", a.s.damping_search_stiffness},
                          {"damping", c.max_damping},
                          {"done", c.max_damping_done}};
    }
    nlohmann::json tuned = nlohmann::json::object();
    for (const auto& [key, value] : c.tuned)
      tuned[key] = value;
    if (!c.tuned.empty()) j["self_tuned_parameters"] = tuned;
    j["complete"] = c.complete;
    curves.push_back(j);
  }
  doc["curves"] = curves;
  doc["cancelled"] = r.cancelled;
  doc["wall_tests"] = r.wall_tests;
  doc["wall_clock_s"] = r.wall_clock_s;
  doc["threads"] = r.threads;
  return doc;
}

void writeCsv(const ZWidthArgs& a, const core::ZWidthResult& r) {
  std::ofstream f(a.csv);
  if (!f) throw CliError("--csv: cannot open '" + a.csv + "' for writing");
  f.precision(10);
  const bool theory = a.s.plant == core::ZWidthPlant::OneDof;
  f << "source,rate_hz,hand,damping,max_stiffness,unstable_above,done,area_decades2";
  if (theory) f << ",exact_stiffness,hulin_stiffness";
  f << "\n";
  for (const core::ZWidthSweepCurve& c : r.curves) {
    for (const core::ZWidthBoundaryPoint& p : c.boundary) {
      f << c.source << ',' << c.rate_hz << ',' << core::toString(c.hand) << ',' << p.damping << ','
        << p.max_stiffness << ',' << p.unstable_above << ',' << (p.done ? 1 : 0) << ',' << c.area;
      if (theory) {
        const Theory t = theoryAt(a.s, c.rate_hz, p.damping);
        f << ',' << t.exact << ',' << t.hulin;
      }
      f << "\n";
    }
  }
  if (!f) throw CliError("--csv: writing '" + a.csv + "' failed");
}

// A bar on stderr, redrawn at each whole percent.
core::ZWidthProgress progressBar(std::ostream& err) {
  auto last = std::make_shared<int>(-1);
  return [&err, last](std::size_t done, std::size_t total) {
    const int pct = total > 0 ? int(100 * done / total) : 100;
    if (pct == *last) return;
    *last = pct;
    const int filled = pct / 4;
    err << "\rzwidth [" << std::string(std::size_t(filled), '#')
        << std::string(std::size_t(25 - filled), '.') << "] " << pct << " % (" << done << "/"
        << total << " wall tests)" << (done == total ? "\n" : "") << std::flush;
  };
}

void addOptions(CLI::App* sub, ZWidthArgs& a) {
  core::ZWidthSettings& s = a.s;
  sub->add_option("--plant", a.plant, "device (the simulated 7-DoF plant, default) or 1dof");
  sub->add_option("--mass", s.one_dof.mass, "1dof: mass m [kg]")->check(finiteIn(1e-4, 100.0));
  sub->add_option("--damping", s.one_dof.damping, "1dof: physical damping b [N·s/m]")
      ->check(finiteIn(0.0, 1e4));
  sub->add_option("--delay-cycles", s.one_dof.delay_cycles, "1dof: whole cycles of delay d")
      ->check(integerIn(0, 16));
  sub->add_option("--sources", a.sources,
                  "Velocity sources, comma-separated (default window,fd-lpf:100,levant,ti-kf,"
                  "nmkf,ekf): window[:W_S], fd-lpf:CUTOFF_HZ, levant, ti-kf, ekf, nmkf "
                  "(self-tuned; :fixed or :tuned after a Kalman filter), backward (1dof)");
  sub->add_option("--rates", a.rates,
                  "Control rates [Hz], comma-separated (default 1000,2000,4000)");
  sub->add_option("--hands", a.hands, "released and/or grasping (default both; 1dof: released)");
  sub->add_option("--k-min", s.k_min, "Smallest wall stiffness searched [N/m]")
      ->check(positiveUpTo(1e7));
  sub->add_option("--k-max", s.k_max, "Largest wall stiffness searched [N/m]")
      ->check(positiveUpTo(1e7));
  sub->add_option("--b-min", s.b_min, "Smallest virtual damping of the grid [N·s/m]")
      ->check(positiveUpTo(1e4));
  sub->add_option("--b-max", s.b_max, "Largest virtual damping of the grid [N·s/m]")
      ->check(positiveUpTo(1e4));
  sub->add_option("--damping-points", s.damping_points, "Points of the log grid of B")
      ->check(integerIn(2, 64));
  sub->add_option("--bisection-steps", s.bisection_steps, "Halvings of the K bracket (log)")
      ->check(integerIn(1, 40));
  sub->add_option("--max-damping-at", s.damping_search_stiffness,
                  "Also find the largest stable B at this K [N/m] (0: off)")
      ->check(finiteIn(0.0, 1e7));
  sub->add_option("--duration", s.duration_s, "One wall test [s] (the last 2 s are judged)")
      ->check(finiteIn(2.0, 60.0));
  sub->add_option("--start-depth", s.start_depth, "Released: start this deep in the wall [m]")
      ->check(finiteIn(0.0, 0.02));
  sub->add_option("--preload", s.preload_n, "Released: force along -normal [N]")
      ->check(finiteIn(0.0, 10.0));
  sub->add_option("--oscillation-counts", s.oscillation_counts,
                  "The criterion's threshold [encoder counts at the handle]")
      ->check(positiveUpTo(1000.0));
  sub->add_option("--hand-mass", s.hand.mass, "Grasping hand: mass [kg]")->check(positiveUpTo(5.0));
  sub->add_option("--hand-stiffness", s.hand.stiffness, "Grasping hand: stiffness [N/m]")
      ->check(positiveUpTo(1e5));
  sub->add_option("--hand-damping", s.hand.damping, "Grasping hand: damping [N·s/m]")
      ->check(finiteIn(0.0, 1e3));
  sub->add_option("--push-speed", s.hand.push_speed, "Grasping hand: push-in speed [m/s]")
      ->check(positiveUpTo(1.0));
  sub->add_option("--hold-force", s.hand.hold_force, "Grasping hand: holding force [N]")
      ->check(positiveUpTo(10.0));
  sub->add_option("--substep-hz", s.substep_hz, "The 7-DoF plant's RK4 sub-step rate [Hz]")
      ->check(positiveUpTo(1e6));
  sub->add_option("--seed", s.seed, "Encoder seed (the unit's accuracy error)")->check(seedValue());
  sub->add_option("--threads", s.threads, "Worker threads (0: the cores)")
      ->check(integerIn(0, 256));
  sub->add_option("--csv", a.csv, "Also write the boundaries as CSV");
  sub->add_option("--backend", a.backend, "sim (default) or canopen (a real device)");
  sub->add_flag("--confirm-hands-off", a.confirm_hands_off,
                "Required with a real device: nobody holds the handle");
  sub->add_flag("!--no-progress", a.progress, "No progress bar on stderr");
}

}  // namespace

void registerZWidthCommands(CLI::App& app, CliContext& ctx) {
  auto a = std::make_shared<ZWidthArgs>();
  CLI::App* sub = app.add_subcommand(
      "zwidth",
      "The Z-width bench: for each velocity source, rate and hand condition, the largest wall "
      "stiffness K that renders stably at each virtual damping B of a log grid (bisection on "
      "automated wall tests; docs/haptics.md). Prints {\"settings\", \"curves\": [{\"source\", "
      "\"rate_hz\", \"hand\", \"boundary\": [{\"damping\", \"max_stiffness\", \"unstable_above\", "
      "\"done\"}], \"area_decades2\", \"complete\"}], \"cancelled\", \"wall_tests\", "
      "\"wall_clock_s\", \"threads\"}; 1dof adds each point's exact and Hulin boundary.");
  addOptions(sub, *a);
  sub->callback([&ctx, a] {
    ctx.action = [&ctx, a] {
      if (a->backend != "sim") {
        if (a->backend != "canopen") {
          throw CliError("--backend: '" + a->backend + "' (expected sim or canopen)");
        }
        if (!a->confirm_hands_off) {
          throw CliError(
              "zwidth: --backend canopen drives a real device into walls until they oscillate; "
              "pass --confirm-hands-off once nobody holds the handle");
        }
        throw CliError(
            "zwidth: --backend canopen: the bench on a real device is not available in this "
            "build (docs/haptics.md, \"On a real device\")");
      }
      applyLists(*a);
      const core::DeviceModel& m = ctx.model();
      core::ZWidthResult r;
      {
        const SigintScope sigint;
        try {
          r = core::runZWidth(m, a->s, a->progress ? progressBar(ctx.err) : core::ZWidthProgress{},
                              &g_zwidth_cancel);
        } catch (const std::invalid_argument& e) {
          throw CliError(std::string("zwidth: ") + e.what());
        }
      }
      if (r.cancelled && a->progress) ctx.err << "\nzwidth: cancelled; partial results\n";
      if (!a->csv.empty()) writeCsv(*a, r);
      ctx.print(resultJson(*a, r));
    };
  });
}

}  // namespace hapticon::cli
