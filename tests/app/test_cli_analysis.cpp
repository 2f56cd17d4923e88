// SPDX-License-Identifier: MIT
// hapticon-cli workspace / accuracy / springs: JSON shape, echoed settings, CSV output checked
// against the kinematics, and exit status 2 on bad input.

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "cli_app.hpp"
#include "cli_run.hpp"
#include "hapticon/core/model/dynamics.hpp"
#include "hapticon/core/model/kinematics.hpp"

namespace hapticon::cli {
namespace {

using nlohmann::json;

// runCli() in this process (tests/support/cli_run.hpp).
using Result = test::CliResult;
const auto run = test::runCliInProcess;

json ok(const std::vector<std::string>& args) {
  const Result r = run(args);
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.err, "");
  if (r.code != 0) return json::object();
  return json::parse(r.out);
}

void expectBadInput(const std::vector<std::string>& args, const std::string& mention) {
  const Result r = run(args);
  std::string cmd;
  for (const std::string& a : args)
    cmd += a + ' ';
  EXPECT_EQ(r.code, 2) << cmd;
  EXPECT_EQ(r.out, "") << cmd;
  EXPECT_NE(r.err.find(mention), std::string::npos) << cmd << "\nstderr: " << r.err;
  EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << "one line on stderr: " << r.err;
}

std::string tempPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("hapticon_cli_analysis_" + name)).string();
}

std::vector<std::vector<double>> readCsv(const std::string& path, std::string& header) {
  std::ifstream f(path);
  std::getline(f, header);
  std::vector<std::vector<double>> rows;
  std::string line;
  while (std::getline(f, line)) {
    std::vector<double> row;
    std::stringstream ss(line);
    std::string item;
    while (std::getline(ss, item, ','))
      row.push_back(std::stod(item));
    rows.push_back(row);
  }
  return rows;
}

TEST(CliWorkspace, JsonShapeEchoAndCsvAgreeWithForwardKinematics) {
  const std::string csv = tempPath("ws.csv");
  const json j = ok({"workspace", "--samples", "20000", "--seed", "3", "--threads", "2",
                     "--voxel-mm", "10", "--keep", "500", "--reach-points", "20000", "--out", csv});
  EXPECT_EQ(j["seed"], 3);
  EXPECT_EQ(j["samples"], 20000);
  EXPECT_LE(j["valid"].get<std::uint64_t>(), 20000U);
  EXPECT_EQ(j["settings"]["voxel_mm"], 10.0);
  EXPECT_EQ(j["settings"]["mode"], "joint");
  EXPECT_EQ(j["settings"]["threads"], 2);
  for (const char* cloud : {"platform", "handle"}) {
    ASSERT_EQ(j[cloud]["bbox_mm"].size(), 2U);
    ASSERT_EQ(j[cloud]["bbox_mm"][0].size(), 3U);
    for (int a = 0; a < 3; ++a) {
      EXPECT_LT(j[cloud]["bbox_mm"][0][a].get<double>(), j[cloud]["bbox_mm"][1][a].get<double>());
    }
    EXPECT_GT(j[cloud]["volume_cm3"].get<double>(), 0.0);
    // The hit-or-miss estimate's error, from its counts, and its convergence check.
    const double n = j[cloud]["points"].get<double>(), k = j[cloud]["hits"].get<double>();
    EXPECT_EQ(n, 20000.0);
    EXPECT_NEAR(j[cloud]["volume_cm3"].get<double>(), j[cloud]["box_cm3"].get<double>() * k / n,
                1e-9 * j[cloud]["box_cm3"].get<double>());
    EXPECT_NEAR(j[cloud]["volume_std_error_cm3"].get<double>(),
                j[cloud]["box_cm3"].get<double>() * std::sqrt(k / n * (1 - k / n) / n), 1e-6);
    EXPECT_TRUE(j[cloud]["volume_check_cm3"]["consistent"].is_boolean());
    const double f = j["coverage"][cloud]["fraction"].get<double>();
    EXPECT_GE(f, 0.0);
    EXPECT_LE(f, 1.0);
    EXPECT_GT(j["coverage"][cloud]["std_error"].get<double>(), 0.0);
  }
  EXPECT_EQ(j["coverage"]["region"]["radius_mm"], 280.0);
  EXPECT_EQ(j["coverage"]["region"]["height_mm"], 130.0);
  EXPECT_GT(j["throughput_per_s"].get<double>(), 0.0);
  EXPECT_GT(j["loop_cpu_seconds"].get<double>(), 0.0);
  EXPECT_NEAR(j["throughput_per_cpu_s"].get<double>(),
              j["samples"].get<double>() / j["loop_cpu_seconds"].get<double>(), 1e-6);

  std::string header;
  const auto rows = readCsv(csv, header);
  EXPECT_EQ(header, "q1,q2,q3,q4,q5,q6,px,py,pz,hx,hy,hz,cond");
  ASSERT_EQ(rows.size(), j["kept"].get<std::size_t>());
  ASSERT_GT(rows.size(), 100U);
  const core::DeviceModel m = core::referenceDevice();
  const json& bb = j["handle"]["bbox_mm"];
  for (const auto& row : rows) {
    ASSERT_EQ(row.size(), 13U);
    core::Vec6 q;
    for (int i = 0; i < 6; ++i)
      q[i] = row[std::size_t(i)];
    core::HandlePose pose;
    ASSERT_EQ(core::handleForward(m, q, pose), core::KinStatus::Ok);
    for (int a = 0; a < 3; ++a) {
      ASSERT_NEAR(row[6 + std::size_t(a)], pose.platform[a], 1e-8);
      ASSERT_NEAR(row[9 + std::size_t(a)], pose.position[a], 1e-8);
      ASSERT_GE(row[9 + std::size_t(a)] * 1e3, bb[0][a].get<double>() - 1e-6);
      ASSERT_LE(row[9 + std::size_t(a)] * 1e3, bb[1][a].get<double>() + 1e-6);
    }
  }
  std::filesystem::remove(csv);

  // The same seed with another thread count gives the same figures.
  const json j1 = ok({"workspace", "--samples", "20000", "--seed", "3", "--threads", "1",
                      "--voxel-mm", "10", "--reach-points", "20000"});
  EXPECT_EQ(j1["platform"]["volume_cm3"], j["platform"]["volume_cm3"]);
  EXPECT_EQ(j1["coverage"]["handle"]["fraction"], j["coverage"]["handle"]["fraction"]);
}

TEST(CliAccuracy, TableOneShapeAndLinearScaling) {
  const json a =
      ok({"accuracy", "--samples", "3000", "--encoder-arcsec", "150", "--seed", "2", "--detail"});
  EXPECT_EQ(a["seed"], 2);
  EXPECT_EQ(a["samples"], 3000);
  EXPECT_EQ(a["settings"]["encoder_arcsec"], 150.0);
  EXPECT_EQ(a["settings"]["mode"], "uniform");
  for (const char* p : {"platform", "handle"}) {
    for (const char* k : {"max_abs_mm", "mean_abs_mm", "std_abs_mm"})
      ASSERT_EQ(a[p][k].size(), 3U);
    for (int i = 0; i < 3; ++i) {
      EXPECT_GE(a[p]["max_abs_mm"][i].get<double>(), a[p]["mean_abs_mm"][i].get<double>());
      EXPECT_GT(a[p]["mean_abs_mm"][i].get<double>(), 0.0);
    }
    EXPECT_GE(a[p]["norm_mm"]["max"].get<double>(), a[p]["norm_mm"]["mean"].get<double>());
    EXPECT_GT(a[p]["norm_mm"]["std"].get<double>(), 0.0);
  }
  // Three wrist joints off by at most 150" each cannot turn the handle by more than 450".
  EXPECT_LE(a["orientation_arcsec"]["max"].get<double>(), 450.0);
  EXPECT_GT(a["orientation_arcsec"]["mean"].get<double>(), 0.0);
  const json& xy = a["maps"]["platform"]["xy"];
  EXPECT_EQ(xy["mean_norm_mm"].size(), xy["nu"].get<std::size_t>() * xy["nv"].get<std::size_t>());
  EXPECT_EQ(a["histograms"]["platform_norm_mm"]["counts"].size(), 60U);

  // Small errors: the same seed at twice the bound doubles every mean (first order).
  const json b = ok({"accuracy", "--samples", "3000", "--encoder-arcsec", "300", "--seed", "2"});
  for (int i = 0; i < 3; ++i) {
    const double m1 = a["platform"]["mean_abs_mm"][i].get<double>();
    EXPECT_NEAR(b["platform"]["mean_abs_mm"][i].get<double>(), 2.0 * m1, 0.01 * m1);
  }
  const json c = ok({"accuracy", "--samples", "200", "--mode", "corners", "--seed", "2"});
  EXPECT_EQ(c["settings"]["mode"], "corners");
}

TEST(CliSprings, FitEchoAndDeviceFileBalanceGravity) {
  const std::string dev = tempPath("sprung.json");
  const json s = ok({"springs", "--set-position=0.3,0.3,0.3", "--samples", "4000", "--seed", "4",
                     "--write-device", dev});
  EXPECT_EQ(s["seed"], 4);
  EXPECT_EQ(s["samples"], 4000);
  ASSERT_EQ(s["stiffness_nm_per_rad"].size(), 3U);
  ASSERT_EQ(s["rest_angle_rad"].size(), 3U);
  EXPECT_EQ(s["set_position_rad"][0], 0.3);
  EXPECT_LT(s["residual"]["with_springs"]["rms_all_nm"].get<double>(),
            s["residual"]["without_springs"]["rms_all_nm"].get<double>());
  EXPECT_GT(s["torque_saved"]["rms_all_percent"].get<double>(), 0.0);
  const core::DeviceModel sprung = core::loadDeviceModel(dev);
  EXPECT_TRUE(sprung.springs.enabled);
  core::Vec6 q;
  q << 0.3, 0.3, 0.3, 0.0, 0.0, 0.0;
  core::Vec6 g;
  ASSERT_EQ(core::computeGravity(sprung, q, g), core::KinStatus::Ok);
  const core::Vec6 tau = core::springTorques(sprung, q);
  for (int i = 0; i < 3; ++i)
    EXPECT_NEAR(tau[i], g[i], 1e-9);
  std::filesystem::remove(dev);
}

TEST(CliAnalysisErrors, BadInputExitsWithStatusTwo) {
  expectBadInput({"workspace", "--samples", "0"}, "--samples");
  expectBadInput({"workspace", "--mode", "spiral"}, "--mode");
  expectBadInput({"workspace", "--samples", "100", "--voxel-mm", "0"}, "voxel");
  expectBadInput({"workspace", "--samples", "100", "--region-height-mm", "400"}, "height");
  expectBadInput({"workspace", "--samples", "100", "--out", "/nonexistent-dir/x.csv"}, "--out");
  expectBadInput({"accuracy", "--samples", "100", "--encoder-arcsec", "-1"}, "--encoder-arcsec");
  expectBadInput({"accuracy", "--samples", "100", "--mode", "gauss"}, "--mode");
  expectBadInput({"springs", "--set-position=0.1,0.2"}, "--set-position");
  expectBadInput({"springs", "--set-position=0,3,0", "--samples", "100"}, "joint 2");
  expectBadInput({"springs", "--set-position=0,x,0"}, "--set-position");
}

}  // namespace
}  // namespace hapticon::cli
