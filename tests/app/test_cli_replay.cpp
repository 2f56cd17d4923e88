// SPDX-License-Identifier: MIT
// hapticon-cli run --device replay: a free-run replay of a `simulate` file, recorded with
// --record, holds exactly the estimates `estimate` writes for the same file (one code path:
// the same rate, tuning rule and torque input); the end of the recording ends the run; bad
// recordings and force output are refused with one line.

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cli_run.hpp"
#include "hapticon/core/recording/recording_csv.hpp"

namespace hapticon::cli {
namespace {

using nlohmann::json;
using Result = test::CliResult;
const auto run = test::runCliInProcess;

std::string tempPath(const std::string& name) {
  return (std::filesystem::path(HAPTICON_TEST_BINARY_DIR) / ("cli_replay_" + name)).string();
}

// 1.5 s at 1 kHz: 1500 rows, fewer than a telemetry ring holds, so the recorder of a free run
// cannot lose a sample whatever the scheduling.
std::string simulated(const std::string& name, const std::string& scenario) {
  const std::string path = tempPath(name);
  const Result r =
      run({"simulate", "--scenario", scenario, "--duration", "1.5", "--seed", "5", "--out", path});
  EXPECT_EQ(r.code, 0) << r.err;
  return path;
}

TEST(CliReplay, FreeRunReplayRecordsExactlyTheEstimatesOfEstimate) {
  for (const char* scenario : {"operator", "paper"}) {  // paper: the tuning rule via the sidecar
    const std::string in = simulated(std::string(scenario) + ".csv", scenario);
    const std::string rec = tempPath(std::string(scenario) + "_rec.csv");
    const std::string est = tempPath(std::string(scenario) + "_est.csv");
    const Result a = run({"run", "--device", "replay", "--input", in, "--free-run", "--record", rec,
                          "--estimator", "nmkf"});
    ASSERT_EQ(a.code, 0) << a.err;
    const json j = json::parse(a.out);
    EXPECT_EQ(j["cycles"], 1500);
    EXPECT_EQ(j["rate_hz"], 1000.0);
    EXPECT_EQ(j["faults"], json::array()) << j["faults"].dump();
    EXPECT_EQ(j["device"], "replay");
    EXPECT_EQ(j["replay"]["end_of_recording"], true);
    EXPECT_EQ(j["replay"]["has_truth"], true);
    EXPECT_EQ(j["record"]["rows"], 1500);
    EXPECT_EQ(j["record"]["dropped"], 0);
    // The replay tunes online, as the engine does: the offline estimate without its pre-tune.
    const Result b =
        run({"estimate", "--input", in, "--out", est, "--estimator", "nmkf", "--pre-tune", "off"});
    ASSERT_EQ(b.code, 0) << b.err;
    EXPECT_EQ(json::parse(b.out)["preset"], j["preset"]);

    const core::Recording r = core::Recording::read(rec);
    const core::Recording e = core::Recording::read(est);
    const core::Recording s = core::Recording::read(in);
    ASSERT_EQ(r.rows(), e.rows());
    std::size_t differing = 0;
    for (std::size_t k = 0; k < r.rows(); ++k) {
      differing += r.value(k, r.column("t")) != e.value(k, e.column("t"));
      // The recording's own columns come back unchanged: the angles, the torque, the truth.
      differing += r.joints7(k, "qm") != s.joints7(k, "qm");
      differing += r.joints7(k, "tau") != s.joints7(k, "tau");
      differing += r.joints7(k, "qdd") != s.joints7(k, "qdd");
      for (int i = 1; i <= 6; ++i) {
        const std::string n = std::to_string(i);
        differing += r.value(k, r.column("est_q" + n)) != e.value(k, e.column("q_hat" + n));
        differing += r.value(k, r.column("est_qd" + n)) != e.value(k, e.column("qd_hat" + n));
        differing += r.value(k, r.column("est_qdd" + n)) != e.value(k, e.column("qdd_hat" + n));
      }
    }
    EXPECT_EQ(differing, 0u) << scenario;
    // The recorder's file replays too (its own columns, the same convention).
    const Result c = run({"run", "--device", "replay", "--input", rec, "--free-run"});
    ASSERT_EQ(c.code, 0) << c.err;
    EXPECT_EQ(json::parse(c.out)["cycles"], 1500);
  }
}

TEST(CliReplay, DurationLoopAndSpeedOptions) {
  const std::string in = simulated("loop.csv", "static");
  Result r =
      run({"run", "--device", "replay", "--input", in, "--free-run", "--loop", "--duration", "4"});
  ASSERT_EQ(r.code, 0) << r.err;
  json j = json::parse(r.out);
  EXPECT_EQ(j["cycles"], 4000);
  EXPECT_EQ(j["replay"]["loops"], 2);
  EXPECT_EQ(j["faults"], json::array()) << j["faults"].dump();
  // Without --loop a longer --duration still ends at the end of the recording.
  r = run({"run", "--device", "replay", "--input", in, "--free-run", "--duration", "4"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(json::parse(r.out)["cycles"], 1500);
  // Real time at 10x: 0.2 s of recording (no timing asserted).
  r = run({"run", "--device", "replay", "--input", in, "--speed", "10", "--duration", "0.2",
           "--no-realtime"});
  ASSERT_EQ(r.code, 0) << r.err;
  j = json::parse(r.out);
  EXPECT_EQ(j["cycles"], 200);
  EXPECT_EQ(j["replay"]["speed"], 10.0);
}

TEST(CliReplay, BadInputIsExitTwoWithOneLine) {
  const std::string good = simulated("good.csv", "static");
  const std::string nan_file = tempPath("nan.csv");
  {
    std::ifstream src(good);
    std::ofstream dst(nan_file);
    std::string line;
    for (int i = 0; std::getline(src, line) && i < 20; ++i) {
      if (i == 10)
        line = line.substr(0, line.find(',')) + ",nan" +
               line.substr(line.find(',', line.find(',') + 1));
      dst << line << "\n";
    }
  }
  struct Case {
    std::vector<std::string> args;
    std::string expect;
  };
  for (const Case& c : std::vector<Case>{
           {{"run", "--device", "replay", "--free-run"}, "--input: the replay device needs"},
           {{"run", "--device", "replay", "--input", "/nonexistent/x.csv"}, "cannot open"},
           {{"run", "--device", "replay", "--input", nan_file, "--free-run"},
            "line 11, column 2 (qm1): expected a finite number"},
           {{"run", "--device", "replay", "--input", good, "--speed", "11"}, "speed"},
           {{"run", "--device", "replay", "--input", good, "--loop", "--free-run"},
            "--loop: give --duration"},
           {{"run", "--device", "replay", "--input", good, "--free-run", "--enable-force"},
            "force output is impossible on a recording"},
           {{"run", "--device", "sim", "--input", good, "--free-run"}, "only the replay device"},
       }) {
    const Result r = run(c.args);
    EXPECT_EQ(r.code, 2) << c.args.back() << ": " << r.err;
    EXPECT_NE(r.err.find(c.expect), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  }
}

}  // namespace
}  // namespace hapticon::cli
