// SPDX-License-Identifier: MIT
// hapticon-cli run, in-process through runCli(): the JSON report's shape and counts, option
// parsing (the subcommand's --device backend beside the global --device description file, in
// both orders), errors, and --record. Free-run or a few real-time cycles only: no timing is
// asserted.

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cli_app.hpp"
#include "cli_run.hpp"
#include "hapticon/core/model/device_model.hpp"

namespace hapticon::cli {
namespace {

using nlohmann::json;

// runCli() in this process (tests/support/cli_run.hpp).
using Result = test::CliResult;
const auto run = test::runCliInProcess;

void expectPercentiles(const json& j) {
  ASSERT_TRUE(j.is_object());
  for (const char* k : {"p50", "p99", "max"}) {
    ASSERT_TRUE(j.contains(k)) << k;
    EXPECT_TRUE(j[k].is_number());
    EXPECT_GE(j[k].get<double>(), 0.0);
  }
  EXPECT_LE(j["p50"].get<double>(), j["p99"].get<double>());
  EXPECT_LE(j["p99"].get<double>(), j["max"].get<double>());
}

TEST(CliRun, FreeRunReportHasTheDocumentedShape) {
  const Result r = run({"run", "--device", "sim", "--free-run", "--rate", "2000", "--duration",
                        "0.25", "--scenario", "static", "--seed", "4"});
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = json::parse(r.out);
  EXPECT_EQ(j["cycles"], 500);
  EXPECT_EQ(j["rate_hz"], 2000.0);
  EXPECT_EQ(j["missed_deadlines"], 0);
  expectPercentiles(j["period_jitter_us"]);
  expectPercentiles(j["compute_us"]);
  ASSERT_TRUE(j["realtime"].is_object());
  EXPECT_TRUE(j["realtime"]["scheduler"].is_string());
  EXPECT_TRUE(j["realtime"]["memory_locked"].is_boolean());
  EXPECT_EQ(j["realtime"]["free_run"], true);
  EXPECT_TRUE(j["faults"].is_array());
  // The static scenario's own controller holds the device: no fault, still enabled.
  EXPECT_EQ(j["faults"], json::array()) << j["faults"].dump();
  EXPECT_EQ(j["final_state"], "enabled");
  EXPECT_EQ(j["force_enabled"], false);
  EXPECT_NEAR(j["sim_time_s"].get<double>(), 499.0 / 2000.0, 1e-12);
  EXPECT_EQ(j["device"], "sim");
  EXPECT_EQ(j["scenario"], "static");
  EXPECT_EQ(j["seed"], 4);
  EXPECT_TRUE(j["estimator"].is_string());
  EXPECT_TRUE(j["compare"].empty());
}

// A free run is deterministic: the built executable reports the same run as runCli() in this
// process (cycles, faults, final state, simulated time), so a test binary and a hapticon-cli built
// from different sources cannot silently disagree.
TEST(CliRun, FreeRunInProcessAndExecutableAgree) {
  const std::vector<std::string> args{"run",        "--device", "sim",        "--free-run",
                                      "--rate",     "2000",     "--duration", "0.25",
                                      "--scenario", "static",   "--seed",     "4"};
  const Result in_process = run(args);
  ASSERT_EQ(in_process.code, 0) << in_process.err;
  const Result executable = test::runCliExecutable(args);
  ASSERT_EQ(executable.code, 0) << executable.out << executable.err;
  const json a = json::parse(in_process.out);
  const json b = json::parse(executable.out);
  for (const char* key : {"cycles", "faults", "final_state", "sim_time_s", "force_enabled"})
    EXPECT_EQ(a[key], b[key]) << key;
}

TEST(CliRun, ForceComparisonEstimatorsAndRecording) {
  const std::string path = (std::filesystem::path(HAPTICON_TEST_BINARY_DIR) /
                            ("cli_run_" + std::to_string(::getpid()) + ".csv"))
                               .string();
  const Result r =
      run({"run", "--device", "sim", "--free-run", "--duration", "0.2", "--enable-force",
           "--estimator", "nmkf", "--compare", "ti-kf,fd-lpf", "--record", path});
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = json::parse(r.out);
  EXPECT_EQ(j["cycles"], 200);
  EXPECT_EQ(j["force_enabled"], true);
  EXPECT_EQ(j["estimator"], "nmkf");
  EXPECT_EQ(j["compare"], json::array({"ti-kf", "fd-lpf"}));
  EXPECT_EQ(j["faults"].size(), 0u) << j["faults"].dump();
  EXPECT_EQ(j["record"]["rows"], 200);
  EXPECT_EQ(j["record"]["dropped"], 0);
  std::ifstream in(path);
  std::string header, line;
  std::getline(in, header);
  EXPECT_EQ(header.rfind("t,qm1,", 0), 0u);
  EXPECT_NE(header.find(",text6,period_us,compute_us,"), std::string::npos);
  int rows = 0;
  while (std::getline(in, line))
    ++rows;
  EXPECT_EQ(rows, 200);
  std::filesystem::remove(path);
}

TEST(CliRun, RealTimeRunReportsItsScheduler) {
  const Result r = run({"run", "--device", "sim", "--rate", "1000", "--duration", "0.02"});
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = json::parse(r.out);
  EXPECT_EQ(j["cycles"], 20);
  EXPECT_EQ(j["realtime"]["free_run"], false);
  EXPECT_EQ(j["realtime"]["scheduler"].get<std::string>().rfind("SCHED_", 0), 0u);
}

// The subcommand's --device is the backend, the global one (before `run`) the description file:
// both orders parse, each option reaching its own owner.
TEST(CliRun, BackendOptionAndGlobalDeviceFileDoNotCollide) {
  const std::string ref = core::referenceDevicePath();
  Result r = run({"--device", ref, "run", "--device", "sim", "--free-run", "--duration", "0.01"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(json::parse(r.out)["device"], "sim");
  r = run({"run", "--free-run", "--duration", "0.01", "--device", "sim"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(json::parse(r.out)["cycles"], 10);
  // A bad description file before `run` is the description's error, not the backend's.
  r = run({"--device", "/nonexistent/device.json", "run", "--device", "sim", "--free-run",
           "--duration", "0.01"});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("/nonexistent/device.json"), std::string::npos) << r.err;
  EXPECT_TRUE(r.out.empty());
  // An unknown backend names the known ones.
  r = run({"run", "--device", "canbus", "--free-run", "--duration", "0.01"});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("unknown device backend 'canbus'"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("sim"), std::string::npos);
}

TEST(CliRun, BadInputIsExitTwoWithOneLine) {
  struct Case {
    std::vector<std::string> args;
    std::string expect;
  };
  for (const Case& c : std::vector<Case>{
           {{"run", "--rate", "5000", "--duration", "1"},
            "--rate: expected a finite number in [100, 4000], got 5000"},
           {{"run", "--rate", "50", "--duration", "1"}, "in [100, 4000], got 50"},
           {{"run", "--duration", "0", "--free-run"}, "--duration"},
           {{"run", "--duration", "0.01", "--estimator", "magic"}, "--estimator"},
           {{"run", "--duration", "0.01", "--compare", "nmkf,,ti-kf"}, "--compare: empty"},
           {{"run", "--duration", "0.01", "--scenario", "mars", "--free-run"}, "mars"},
           {{"run", "--duration", "0.01", "--record", "/nonexistent-dir/x.csv", "--free-run"},
            "--record"},
           {{"run", "--duration", "0.01", "--preset", "bogus", "--free-run"},
            "neither a built-in preset"},
       }) {
    const Result r = run(c.args);
    EXPECT_EQ(r.code, 2) << c.args[1] << ": " << r.err;
    EXPECT_NE(r.err.find(c.expect), std::string::npos) << r.err;
    EXPECT_TRUE(r.out.empty());
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  }
}

// The paper scenario's sigma = 0.1 rad noise is not in the device description. Run with the
// description's encoder-level tuning (--preset none), the estimates follow the noise and the
// supervisor trips on the velocity in the first cycles; by default the run takes the paper's
// tuning and stays enabled, with its estimates at the paper's noise level.
TEST(CliRun, PaperScenarioRunsWithThePapersTuning) {
  const std::vector<std::string> base{"run",        "--device", "sim",        "--free-run",
                                      "--scenario", "paper",    "--duration", "1"};
  std::vector<std::string> args = base;
  Result r = run(args);
  ASSERT_EQ(r.code, 0) << r.err;
  json j = json::parse(r.out);
  EXPECT_EQ(j["preset"], "paper");
  EXPECT_EQ(j["tuning"]["rule"], "tuning rule for scenario 'paper'");
  EXPECT_EQ(j["adaptation"]["mode"], "prediction");
  EXPECT_EQ(j["final_state"], "enabled") << j["faults"].dump();
  EXPECT_TRUE(j["faults"].empty()) << j["faults"].dump();

  args.insert(args.end(), {"--preset", "none"});
  r = run(args);
  ASSERT_EQ(r.code, 0) << r.err;
  j = json::parse(r.out);
  EXPECT_EQ(j["preset"], "none: defaults");
  EXPECT_EQ(j["tuning"]["rule"], "--preset none");
  EXPECT_EQ(j["final_state"], "fault");
  ASSERT_FALSE(j["faults"].empty());
  EXPECT_EQ(j["faults"][0]["code"], "velocity") << j["faults"].dump();
}

}  // namespace
}  // namespace hapticon::cli

namespace hapticon::cli {
namespace {

// The primary's self-tuning at the end of the run: adapting without force output, held with it
// unless --adapt-with-force (docs/estimators.md, "Self-tuning").
TEST(CliRun, ReportsThePrimarysSelfTuning) {
  const std::vector<std::string> base{"run",        "--device", "sim",         "--free-run",
                                      "--duration", "3.2",      "--scenario",  "operator",
                                      "--seed",     "3",        "--estimator", "ti-kf"};
  const Result free = run(base);
  ASSERT_EQ(free.code, 0) << free.err;
  const json a = json::parse(free.out)["self_tune"];
  EXPECT_EQ(a["supported"], true);
  EXPECT_EQ(a["enabled"], true);
  EXPECT_EQ(a["held"], false);
  EXPECT_EQ(a["async"], false);  // free run: synchronous, as hapticon-cli estimate
  EXPECT_GE(a["tunes"].get<int>(), 1);
  EXPECT_EQ(a["late"], 0);
  EXPECT_GT(a["last_tune_t"].get<double>(), 2.9);
  EXPECT_EQ(a["adapt_with_force"], false);
  for (const char* k : {"sigma_q", "jerk_noise", "bias_rw"})
    EXPECT_TRUE(a["values"][k].is_number()) << k;
  EXPECT_EQ(a["pinned"], json::array());

  std::vector<std::string> force = base;
  force.push_back("--enable-force");
  const Result held = run(force);
  ASSERT_EQ(held.code, 0) << held.err;
  const json b = json::parse(held.out)["self_tune"];
  EXPECT_EQ(b["held"], true);
  EXPECT_EQ(b["tunes"], 0);
  EXPECT_EQ(b["last_tune_t"], nullptr);

  force.push_back("--adapt-with-force");
  const Result allowed = run(force);
  ASSERT_EQ(allowed.code, 0) << allowed.err;
  const json c = json::parse(allowed.out)["self_tune"];
  EXPECT_EQ(c["adapt_with_force"], true);
  EXPECT_EQ(c["held"], false);
  EXPECT_GE(c["tunes"].get<int>(), 1);

  const Result fixed =
      run({"run", "--device", "sim", "--free-run", "--duration", "0.1", "--estimator", "fd-lpf"});
  ASSERT_EQ(fixed.code, 0) << fixed.err;
  EXPECT_EQ(json::parse(fixed.out)["self_tune"]["supported"], false);
}

}  // namespace
}  // namespace hapticon::cli
