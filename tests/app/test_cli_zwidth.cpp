// SPDX-License-Identifier: MIT
// hapticon-cli zwidth: the 1-DoF bench's bisected boundary against the eigenvalue boundary
// computed here (core::exactMaxStiffness on the same plant), its CSV, a small device sweep's
// report, the refusal to drive a real device without --confirm-hands-off, and bad options.

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "cli_run.hpp"
#include "hapticon/core/haptics/zwidth_theory.hpp"

namespace hapticon::cli {
namespace {

using nlohmann::json;
const auto run = test::runCliInProcess;

std::string tempPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() /
          ("hapticon_zwidth_" + std::to_string(::getpid()) + "_" + name))
      .string();
}

TEST(CliZWidth, OneDofBoundaryIsTheEigenvalueBoundaryWithinFivePercent) {
  const std::string csv = tempPath("1dof.csv");
  const test::CliResult r = run({"zwidth", "--plant",
                                 "1dof",   "--mass",
                                 "0.4",    "--damping",
                                 "0.3",    "--delay-cycles",
                                 "1",      "--rates",
                                 "1000",   "--b-min",
                                 "0.5",    "--b-max",
                                 "5",      "--damping-points",
                                 "3",      "--k-min",
                                 "10",     "--k-max",
                                 "1e6",    "--bisection-steps",
                                 "14",     "--duration",
                                 "4",      "--threads",
                                 "2",      "--no-progress",
                                 "--csv",  csv});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.err, "");
  const json doc = json::parse(r.out);
  ASSERT_EQ(doc["curves"].size(), 1u);
  const json& c = doc["curves"][0];
  EXPECT_EQ(c["source"], "backward");
  EXPECT_EQ(c["hand"], "released");
  EXPECT_TRUE(c["complete"].get<bool>());
  const core::OneDofPlant p{0.4, 0.3, 1e-3, 1};
  for (const json& pt : c["boundary"]) {
    const double b = pt["damping"].get<double>();
    const double exact = core::exactMaxStiffness(p, b);
    EXPECT_NEAR(pt["max_stiffness"].get<double>() / exact, 1.0, 0.05) << "B " << b;
    EXPECT_NEAR(pt["exact_stiffness"].get<double>() / exact, 1.0, 1e-4);
    EXPECT_NEAR(pt["hulin_stiffness"].get<double>(), (0.3 + b) / (0.5e-3 + 1e-3), 1e-9);
  }
  std::ifstream f(csv);
  std::string line;
  std::getline(f, line);
  EXPECT_EQ(line,
            "source,rate_hz,hand,damping,max_stiffness,unstable_above,done,area_decades2,"
            "exact_stiffness,hulin_stiffness");
  int rows = 0;
  while (std::getline(f, line))
    ++rows;
  EXPECT_EQ(rows, 3);
  std::filesystem::remove(csv);
}

TEST(CliZWidth, ADeviceSweepReportsEveryCurveAndTheProgress) {
  const test::CliResult r =
      run({"zwidth", "--sources", "window,fd-lpf:100", "--rates", "1000", "--hands", "released",
           "--damping-points", "2", "--bisection-steps", "1", "--duration", "2", "--threads", "2"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("100 % (12/12 wall tests)"), std::string::npos) << r.err;
  const json doc = json::parse(r.out);
  ASSERT_EQ(doc["curves"].size(), 2u);
  EXPECT_EQ(doc["curves"][1]["source"], "fd-lpf:100");
  EXPECT_EQ(doc["wall_tests"], 12);
  EXPECT_FALSE(doc["cancelled"].get<bool>());
  EXPECT_EQ(doc["settings"]["rates_hz"], json::array({1000.0}));
  for (const json& c : doc["curves"]) {
    ASSERT_EQ(c["boundary"].size(), 2u);
    for (const json& pt : c["boundary"]) {
      const double k = pt["max_stiffness"].get<double>();
      EXPECT_TRUE(k == 0.0 || (k >= 50.0 && k <= 100000.0)) << k;
    }
  }
}

TEST(CliZWidth, ARealDeviceNeedsConfirmHandsOff) {
  const test::CliResult r = run({"zwidth", "--backend", "canopen"});
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(r.out, "");
  EXPECT_NE(r.err.find("--confirm-hands-off"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1);
}

TEST(CliZWidth, BadOptionsExitTwoWithOneLine) {
  const std::vector<std::vector<std::string>> cases{
      {"zwidth", "--plant", "2dof"},
      {"zwidth", "--sources", "fd-lpf"},
      {"zwidth", "--sources", "backward"},
      {"zwidth", "--rates", "1000,abc"},
      {"zwidth", "--rates", "50"},
      {"zwidth", "--hands", "gripping"},
      {"zwidth", "--k-min", "100", "--k-max", "10"},
      {"zwidth", "--plant", "1dof", "--mass", "-1"},
      {"zwidth", "--duration", "1"},
      {"zwidth", "--backend", "udp"},
  };
  for (const auto& args : cases) {
    const test::CliResult r = run(args);
    std::string cmd;
    for (const std::string& a : args)
      cmd += a + ' ';
    EXPECT_EQ(r.code, 2) << cmd << r.err;
    EXPECT_EQ(r.out, "") << cmd;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << cmd << r.err;
  }
}

}  // namespace
}  // namespace hapticon::cli
