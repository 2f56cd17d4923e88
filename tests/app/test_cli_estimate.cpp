// SPDX-License-Identifier: MIT
// hapticon-cli estimate / benchmark / autotune / truth-tune, in-process through runCli().
// Recordings are written here from an analytic trajectory (closed-form derivatives as the truth),
// so the scores printed can be checked against numbers computed in the test.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cli_app.hpp"
#include "cli_run.hpp"
#include "hapticon/core/estimation/estimator.hpp"
#include "hapticon/core/recording/recording_csv.hpp"

namespace hapticon::cli {
namespace {

using nlohmann::json;

// runCli() in this process (tests/support/cli_run.hpp).
using Result = test::CliResult;
const auto run = test::runCliInProcess;

std::string tempPath(const std::string& name) {
  return (std::filesystem::path(HAPTICON_TEST_BINARY_DIR) / ("cli_est_" + name)).string();
}

// q_j = 0.1 + 0.2 sin(2 pi f_j t) on all joints, 3 s at 1 kHz, with or without truth columns.
std::string writeRecording(const std::string& name, bool truth, double noise_shift = 0.0,
                           int samples = 3000) {
  const std::string path = tempPath(name);
  std::vector<std::string> cols =
      truth ? core::simulationCsvColumns() : core::recordingInputColumns();
  core::CsvWriter w(path, cols);
  for (int k = 0; k < samples; ++k) {
    core::SimulationRow row;
    row.t = k * 1e-3;
    for (int j = 0; j < 7; ++j) {
      const double om = 2 * core::kPi * (0.8 + 0.2 * j);
      row.q(j) = 0.1 + 0.2 * std::sin(om * row.t);
      row.qd(j) = 0.2 * om * std::cos(om * row.t);
      row.qdd(j) = -0.2 * om * om * std::sin(om * row.t);
      row.qm(j) = row.q(j) + noise_shift * ((k * 7919 + j * 104729) % 17 - 8) / 8.0;
    }
    if (truth) {
      w.writeRow(row);
    } else {
      w.add(row.t);
      w.add(row.qm);
      w.add(row.tau);
      w.endRow();
    }
  }
  w.close();
  return path;
}

TEST(CliEstimate, WritesEstimatesAndScoresAgainstTruth) {
  const std::string in = writeRecording("truth.csv", true);
  const std::string out = tempPath("truth_out.csv");
  const Result r = run({"estimate", "--input", in, "--estimator", "ti-kf", "--out", out});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.err, "");
  const json doc = json::parse(r.out);
  EXPECT_EQ(doc["estimator"], "ti-kf");
  EXPECT_NEAR(doc["rate_hz"].get<double>(), 1000.0, 1e-6);
  EXPECT_EQ(doc["samples"], 3000);
  ASSERT_TRUE(doc["scores"].contains("qd"));
  EXPECT_EQ(doc["scores"]["qd"]["rmse_per_joint"].size(), 6u);
  EXPECT_TRUE(doc["scores"]["nis"].is_object());
  EXPECT_TRUE(doc["parameters"].contains("sigma_q"));

  // Recompute the velocity RMSE of joint 1 from OUT.csv and the closed form.
  const core::Recording est = core::Recording::read(out, {"t", "q_hat1", "qd_hat1", "qdd_hat6"});
  ASSERT_EQ(est.rows(), 3000u);
  EXPECT_EQ(est.columns().size(), 19u);
  double sum = 0;
  int n = 0;
  for (std::size_t k = 1000; k < est.rows(); ++k) {
    const double t = est.value(k, est.column("t"));
    const double om = 2 * core::kPi * 0.8;
    sum += std::pow(est.value(k, est.column("qd_hat1")) - 0.2 * om * std::cos(om * t), 2);
    ++n;
  }
  EXPECT_NEAR(doc["scores"]["qd"]["rmse_per_joint"][0].get<double>(), std::sqrt(sum / n), 1e-9);
  EXPECT_LT(doc["scores"]["qd"]["rmse"].get<double>(), 0.05);
  EXPECT_LT(std::abs(doc["scores"]["qd"]["lag_ms"].get<double>()), 2.0);
}

TEST(CliEstimate, WithoutTruthReportsNisOnlyAndAppliesSetAndPreset) {
  const std::string in = writeRecording("meas.csv", false, 1e-5);
  const std::string out = tempPath("meas_out.csv");
  const Result r =
      run({"estimate", "--input", in, "--out", out, "--preset", "paper", "--set", "sigma_q=0.001"});
  ASSERT_EQ(r.code, 0) << r.err;
  const json doc = json::parse(r.out);
  EXPECT_EQ(doc["estimator"], "nmkf");
  EXPECT_FALSE(doc["scores"].contains("q"));
  EXPECT_TRUE(doc["scores"]["nis"]["mean"].is_number());
  EXPECT_DOUBLE_EQ(doc["parameters"]["sigma_q"].get<double>(), 0.001);   // --set after --preset
  EXPECT_DOUBLE_EQ(doc["parameters"]["tau_ext_rw"].get<double>(), 1.1);  // from "paper"
  EXPECT_EQ(doc["preset"], "paper");
  EXPECT_EQ(doc["tuning"]["rule"], "--preset paper");
  EXPECT_EQ(doc["adaptation"]["adapt"], 1.0);
  EXPECT_NE(doc["adaptation"]["pinned"].dump().find("sigma_q"), std::string::npos);  // --set
  EXPECT_EQ(doc["scores"]["restarts"], 0);
}

// A recording shorter than the online self-tuning needs: offline, the first search runs on the
// whole of it before the estimate, which then beats the same filter on its starting values
// (scored against the closed-form truth); without the pre-tune the report says why not.
TEST(CliEstimate, AShortRecordingIsTunedOnItsWholeLengthFirst) {
  const std::string in = writeRecording("short.csv", true, 2e-4, 2500);
  const std::string out = tempPath("short_out.csv");
  const Result tuned = run({"estimate", "--input", in, "--out", out});
  ASSERT_EQ(tuned.code, 0) << tuned.err;
  const json t = json::parse(tuned.out);
  EXPECT_TRUE(t["pre_tune"]["ran"].get<bool>()) << t["pre_tune"].dump();
  EXPECT_EQ(t["pre_tune"]["mode"], "auto");
  EXPECT_NEAR(t["pre_tune"]["recording_s"].get<double>(), 2.5, 1e-9);
  EXPECT_EQ(t["scores"]["self_tune"]["tunes"], 1);
  const Result plain = run({"estimate", "--input", in, "--out", out, "--pre-tune", "off"});
  ASSERT_EQ(plain.code, 0) << plain.err;
  const json p = json::parse(plain.out);
  EXPECT_FALSE(p["pre_tune"]["ran"].get<bool>());
  EXPECT_NE(p["pre_tune"]["note"].get<std::string>().find("starting values"), std::string::npos);
  EXPECT_EQ(p["scores"]["self_tune"]["tunes"], 0);
  EXPECT_LT(t["scores"]["qdd"]["rmse"].get<double>(), p["scores"]["qdd"]["rmse"].get<double>());
  EXPECT_NE(t["parameters"].dump(), p["parameters"].dump());

  // Too short for any search: said so, and the estimate still runs.
  const std::string tiny = writeRecording("tiny.csv", true, 2e-4, 600);
  const Result r = run({"estimate", "--input", tiny, "--out", out});
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = json::parse(r.out);
  EXPECT_FALSE(j["pre_tune"]["ran"].get<bool>());
  EXPECT_NE(j["pre_tune"]["note"].get<std::string>().find("too short for any tune"),
            std::string::npos);
  // A filter without self-tuning says that instead.
  const Result fd = run({"estimate", "--input", in, "--out", out, "--estimator", "levant"});
  ASSERT_EQ(fd.code, 0) << fd.err;
  EXPECT_NE(json::parse(fd.out)["pre_tune"]["note"].get<std::string>().find("does not tune"),
            std::string::npos);
}

TEST(CliEstimate, BadInputIsExitTwoWithOneLine) {
  const std::string in = writeRecording("bad.csv", false);
  auto expectError = [](const Result& r, const std::string& needle) {
    EXPECT_EQ(r.code, 2);
    EXPECT_EQ(r.out, "");
    EXPECT_NE(r.err.find(needle), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  };
  expectError(run({"estimate", "--input", in, "--estimator", "nope", "--out", tempPath("x.csv")}),
              "known: nmkf");
  expectError(run({"estimate", "--input", in, "--set", "sigma_q", "--out", tempPath("x.csv")}),
              "KEY=VALUE");
  expectError(run({"estimate", "--input", in, "--set", "sigma_q=-1", "--out", tempPath("x.csv")}),
              "sigma_q");
  expectError(run({"estimate", "--input", in, "--set", "bogus=1", "--out", tempPath("x.csv")}),
              "bogus");
  expectError(run({"estimate", "--input", tempPath("missing.csv"), "--out", tempPath("x.csv")}),
              "--input");
  expectError(run({"estimate", "--input", in, "--preset", "nopreset", "--out", tempPath("x.csv")}),
              "device-default");
  expectError(run({"benchmark", "--scenario", "nowhere", "--duration", "2"}), "nowhere");
  expectError(run({"benchmark", "--duration", "0.5"}), "--duration");
  expectError(
      run({"autotune", "--input", in, "--estimator", "window", "--criterion", "likelihood"}),
      "window");
  expectError(run({"autotune", "--input", in, "--criterion", "ml"}), "--criterion");
  expectError(run({"autotune", "--input", in, "--horizons", "0.0001"}), "horizon");
  expectError(run({"autotune", "--input", in, "--keys", "bogus"}), "--keys");
  expectError(run({"autotune", "--input", in, "--set", "bogus=1"}), "bogus");
  expectError(run({"truth-tune", "--input", in}), "ground-truth");
  const std::string with_truth = writeRecording("tt_err.csv", true);
  expectError(run({"truth-tune", "--input", with_truth, "--signal", "jerk"}), "--signal");
  expectError(run({"truth-tune", "--input", with_truth, "--grid-points", "0"}), "--grid-points");
  // A NaN from an encoder on data line 11 (file line 12): refused where it is, as replay does.
  const std::string nan_file = tempPath("nan.csv");
  {
    std::ifstream src(in);
    std::ofstream dst(nan_file);
    std::string line;
    for (int i = 0; std::getline(src, line) && i < 30; ++i) {
      if (i == 11) {
        const std::size_t a = line.find(',');
        const std::size_t b = line.find(',', a + 1);
        const std::size_t c = line.find(',', b + 1);
        line = line.substr(0, b) + ",nan" + line.substr(c);  // qm2
      }
      dst << line << "\n";
    }
  }
  expectError(run({"estimate", "--input", nan_file, "--out", tempPath("x.csv")}),
              "line 12, column 3 (qm2): expected a finite number, got nan");
}

TEST(CliBenchmark, RunsEveryEstimatorOnOneSimulation) {
  const Result r = run({"benchmark", "--scenario", "paper", "--duration", "1.5", "--seed", "3",
                        "--estimators", "nmkf,window", "--set", "window.window_s=0.01"});
  ASSERT_EQ(r.code, 0) << r.err;
  const json doc = json::parse(r.out);
  EXPECT_EQ(doc["scenario"], "paper");
  EXPECT_EQ(doc["seed"], 3);
  EXPECT_EQ(doc["estimators"].size(), 2u);
  for (const char* name : {"nmkf", "window"}) {
    const json& e = doc["estimators"][name];
    for (const char* sig : {"q", "qd", "qdd"}) {
      EXPECT_EQ(e[sig]["rmse_per_joint"].size(), 6u) << name << sig;
      double mean = 0;
      for (const json& v : e[sig]["rmse_per_joint"])
        mean += v.get<double>() / 6.0;
      EXPECT_NEAR(e[sig]["rmse"].get<double>(), mean, 1e-12 * (1 + mean));
      EXPECT_TRUE(e[sig]["lag_ms"].is_number());
      EXPECT_GE(e[sig]["max"].get<double>(), e[sig]["rmse"].get<double>() / 6.0);
    }
    EXPECT_GT(e["step_ns"].get<double>(), 0.0);
  }
  EXPECT_TRUE(doc["estimators"]["nmkf"]["nis"]["lo"].is_number());
  EXPECT_TRUE(doc["estimators"]["window"]["nis"].is_null());
  EXPECT_DOUBLE_EQ(doc["estimators"]["window"]["parameters"]["window_s"].get<double>(), 0.01);

  // No --preset: the tuning rule's paper preset, named in the report; no restart.
  EXPECT_EQ(doc["preset"], "paper");
  EXPECT_EQ(doc["tuning"]["rule"], "tuning rule for scenario 'paper'");
  EXPECT_DOUBLE_EQ(doc["estimators"]["nmkf"]["parameters"]["sigma_q"].get<double>(), 0.1);
  EXPECT_EQ(doc["estimators"]["nmkf"]["restarts"], 0);
  EXPECT_TRUE(doc["estimators"]["nmkf"]["restart_reasons"].empty());
  // Self-tuning on, with the preset's keys pinned (an explicit value wins).
  EXPECT_EQ(doc["estimators"]["nmkf"]["adaptation"]["mode"], "prediction");
  EXPECT_NE(doc["estimators"]["nmkf"]["adaptation"]["pinned"].dump().find("sigma_q"),
            std::string::npos);
  EXPECT_TRUE(doc["estimators"]["window"]["adaptation"].is_null());

  const Result md = run({"benchmark", "--scenario", "paper", "--duration", "1.5", "--estimators",
                         "window", "--markdown"});
  ASSERT_EQ(md.code, 0) << md.err;
  EXPECT_NE(md.out.find("| window |"), std::string::npos) << md.out;
  EXPECT_NE(md.out.find("tuning: paper (tuning rule for scenario 'paper')"), std::string::npos)
      << md.out;
  EXPECT_NE(md.out.find("| restarts | step [ns] |"), std::string::npos) << md.out;

  const Result none = run({"benchmark", "--scenario", "operator", "--duration", "1.5",
                           "--estimators", "ti-kf", "--preset", "none"});
  ASSERT_EQ(none.code, 0) << none.err;
  EXPECT_EQ(json::parse(none.out)["preset"], "none: defaults");
}

// `simulate` writes FILE.csv.meta.json with the scenario; `estimate` takes the tuning rule's
// preset from it, and says so; without the sidecar it keeps the defaults and says that.
TEST(CliEstimate, TakesTheTuningRuleFromTheRecordingsScenario) {
  const std::string csv = tempPath("rule_paper.csv");
  const Result sim = run({"simulate", "--scenario", "paper", "--duration", "1.2", "--out", csv});
  ASSERT_EQ(sim.code, 0) << sim.err;
  EXPECT_EQ(json::parse(sim.out)["meta_file"], csv + ".meta.json");
  const std::string out = tempPath("rule_paper_out.csv");
  Result r = run({"estimate", "--input", csv, "--out", out});
  ASSERT_EQ(r.code, 0) << r.err;
  json doc = json::parse(r.out);
  EXPECT_EQ(doc["scenario"], "paper");
  EXPECT_EQ(doc["preset"], "paper");
  EXPECT_EQ(doc["tuning"]["rule"], "tuning rule for scenario 'paper' (" + csv + ".meta.json)");
  EXPECT_DOUBLE_EQ(doc["parameters"]["sigma_q"].get<double>(), 0.1);

  std::filesystem::remove(csv + ".meta.json");
  r = run({"estimate", "--input", csv, "--out", out});
  ASSERT_EQ(r.code, 0) << r.err;
  doc = json::parse(r.out);
  EXPECT_TRUE(doc["scenario"].is_null());
  EXPECT_EQ(doc["preset"], "none: defaults");
  EXPECT_EQ(doc["tuning"]["rule"],
            "default rule: no scenario known (no " + csv + ".meta.json), the estimators' defaults");

  {
    std::ofstream bad(csv + ".meta.json");
    bad << "{\"format\": \"hapticon-recording-meta\", \"version\": 1, \"scenario\": 3}";
  }
  r = run({"estimate", "--input", csv, "--out", out});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find(csv + ".meta.json: /scenario: expected a string"), std::string::npos)
      << r.err;
}

TEST(CliSoak, ReportsNoNonFiniteOutputAndTheRestartsByReason) {
  const Result r = run({"soak", "--estimator", "ti-kf", "--steps", "20000", "--seed", "2"});
  ASSERT_EQ(r.code, 0) << r.err;
  const json doc = json::parse(r.out);
  EXPECT_EQ(doc["steps"], 20000);
  EXPECT_EQ(doc["non_finite_outputs"], 0);
  EXPECT_EQ(doc["restart_mismatches"], 0);
  EXPECT_TRUE(doc["counter_consistent"].get<bool>());
  std::uint64_t sum = 0;
  for (const auto& [reason, n] : doc["restarts_by_reason"].items())
    sum += n.get<std::uint64_t>();
  EXPECT_EQ(sum, doc["restarts"].get<std::uint64_t>());
  EXPECT_GT(doc["covariance"]["min_correlation_eigenvalue"].get<double>(), 0.0);
  const Result w = run({"soak", "--estimator", "window", "--steps", "1000"});
  ASSERT_EQ(w.code, 0) << w.err;
  EXPECT_TRUE(json::parse(w.out)["covariance"].is_null());
  const Result bad = run({"soak", "--estimator", "bogus"});
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.err.find("unknown estimator 'bogus'"), std::string::npos) << bad.err;
}

TEST(CliAutotune, PrintsChosenParameters) {
  const std::string in = writeRecording("tune.csv", false, 2e-4);
  const Result r = run({"autotune", "--input", in, "--seconds", "2", "--estimator", "ti-kf"});
  ASSERT_EQ(r.code, 0) << r.err;
  const json doc = json::parse(r.out);
  EXPECT_EQ(doc["estimator"], "ti-kf");
  EXPECT_EQ(doc["criterion"], "prediction");
  EXPECT_TRUE(doc["parameters"]["sigma_q"].is_number());
  EXPECT_TRUE(doc["parameters"]["jerk_noise"].is_number());
  EXPECT_NEAR(doc["seconds"].get<double>(), 2.0, 1e-9);
  EXPECT_LE(doc["cost"].get<double>(), doc["initial_cost"].get<double>());
  // Rescaled to the maximum-likelihood scale: mean NIS = its dof.
  EXPECT_NEAR(doc["nis_mean"].get<double>(), 6.0, 0.1);
  EXPECT_EQ(doc["prediction_rms"].size(), 2u);
  EXPECT_FALSE(doc.contains("scores"));  // no truth in this recording

  const Result ml = run({"autotune", "--input", in, "--seconds", "2", "--estimator", "ti-kf",
                         "--criterion", "likelihood"});
  ASSERT_EQ(ml.code, 0) << ml.err;
  const json mdoc = json::parse(ml.out);
  EXPECT_GE(mdoc["log_likelihood"].get<double>(), mdoc["initial_log_likelihood"].get<double>());
}

TEST(CliAutotune, ScoresTheChoiceWhenTheRecordingHasTruth) {
  const std::string in = writeRecording("tune_truth.csv", true, 2e-4);
  const Result r = run({"autotune", "--input", in, "--seconds", "2", "--estimator", "ti-kf",
                        "--horizons", "0.003", "--no-rescale"});
  ASSERT_EQ(r.code, 0) << r.err;
  const json doc = json::parse(r.out);
  EXPECT_DOUBLE_EQ(doc["scale"].get<double>(), 1.0);
  EXPECT_EQ(doc["prediction_rms"].size(), 1u);
  ASSERT_TRUE(doc["scores"]["qdd"]["rmse"].is_number());
  // The reported score is that of `estimate` with the chosen values.
  const Result e =
      run({"estimate", "--input", in, "--estimator", "ti-kf", "--set",
           "jerk_noise=" + std::to_string(doc["parameters"]["jerk_noise"].get<double>()), "--out",
           tempPath("tune_truth_out.csv")});
  ASSERT_EQ(e.code, 0) << e.err;
  EXPECT_NEAR(json::parse(e.out)["scores"]["qdd"]["rmse"].get<double>(),
              doc["scores"]["qdd"]["rmse"].get<double>(),
              1e-4 * doc["scores"]["qdd"]["rmse"].get<double>());
}

TEST(CliTruthTune, FindsTheLowestRmseOfItsTrace) {
  const std::string in = writeRecording("truth_tune.csv", true, 2e-4);
  const Result r = run({"truth-tune", "--input", in, "--estimator", "ti-kf", "--grid-points", "5",
                        "--refine", "10", "--trace"});
  ASSERT_EQ(r.code, 0) << r.err;
  const json doc = json::parse(r.out);
  const double best = doc["best"]["rmse"]["qdd"].get<double>();
  double lowest = 1e300;
  for (const json& p : doc["trace"]) {  // among the usable points: at most 1 % invalid
    if (p["invalid"].get<std::size_t>() * 100 <= p["scored"].get<std::size_t>())
      lowest = std::min(lowest, p["rmse"]["qdd"].get<double>());
  }
  EXPECT_DOUBLE_EQ(best, lowest);
  EXPECT_LE(best, doc["start"]["rmse"]["qdd"].get<double>());
  EXPECT_EQ(doc["trace"].size(), doc["evaluations"].get<std::size_t>());
  // The full evaluation of the best point (evaluateEstimator) agrees with the search's RMSE.
  EXPECT_NEAR(doc["scores"]["qdd"]["rmse"].get<double>(), best, 1e-9 * best);
}

}  // namespace
}  // namespace hapticon::cli
