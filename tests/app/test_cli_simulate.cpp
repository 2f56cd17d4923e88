// SPDX-License-Identifier: MIT
// hapticon-cli simulate, driven in-process through runCli(): the file's header and row count,
// the JSON summary checked against the file itself, and the exit status of bad input.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "cli_app.hpp"
#include "cli_run.hpp"
#include "hapticon/core/model/device_model.hpp"
#include "hapticon/core/recording/recording_csv.hpp"

namespace hapticon::cli {
namespace {

// runCli() in this process (tests/support/cli_run.hpp).
using Result = test::CliResult;
const auto run = test::runCliInProcess;

std::string tempCsv(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("hapticon_cli_sim_" + name + ".csv")).string();
}

const char* kHeader =
    "t,qm1,qm2,qm3,qm4,qm5,qm6,qm7,tau1,tau2,tau3,tau4,tau5,tau6,tau7,q1,q2,q3,q4,q5,q6,q7,qd1,"
    "qd2,qd3,qd4,qd5,qd6,qd7,qdd1,qdd2,qdd3,qdd4,qdd5,qdd6,qdd7,text1,text2,text3,text4,text5,"
    "text6";

TEST(CliSimulate, WritesTheSpecifiedHeaderAndOneRowPerControlStep) {
  const std::string path = tempCsv("paper");
  const Result r = run({"simulate", "--scenario", "paper", "--duration", "0.25", "--seed", "3",
                        "--rate", "2000", "--out", path});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.err, "");
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["scenario"], "paper");
  EXPECT_EQ(j["seed"], 3);
  EXPECT_EQ(j["rate_hz"], 2000.0);
  EXPECT_EQ(j["duration_s"], 0.25);
  EXPECT_EQ(j["rows"], 500);  // duration * rate, first row at t = 0
  EXPECT_EQ(j["file"], path);
  EXPECT_GT(j["wall_time_s"].get<double>(), 0.0);
  EXPECT_NEAR(j["speed_up"].get<double>(), 0.25 / j["wall_time_s"].get<double>(), 1e-9);
  ASSERT_EQ(j["joint_ranges"].size(), 7u);

  std::ifstream in(path);
  std::string header;
  std::getline(in, header);
  EXPECT_EQ(header, kHeader);
  const core::Recording rec = core::Recording::read(path, core::simulationCsvColumns());
  ASSERT_EQ(rec.rows(), 500u);
  const std::vector<double>& t = rec.values("t");
  for (std::size_t k = 0; k < t.size(); ++k)
    ASSERT_DOUBLE_EQ(t[k], static_cast<double>(k) / 2000.0);
  // The summary's ranges are those of the file's truth columns.
  for (int i = 0; i < 7; ++i) {
    const std::vector<double>& q = rec.values("q" + std::to_string(i + 1));
    const auto [lo, hi] = std::minmax_element(q.begin(), q.end());
    EXPECT_EQ(j["joint_ranges"][std::size_t(i)]["joint"], i + 1);
    EXPECT_EQ(j["joint_ranges"][std::size_t(i)]["min"].get<double>(), *lo);
    EXPECT_EQ(j["joint_ranges"][std::size_t(i)]["max"].get<double>(), *hi);
    EXPECT_TRUE(j["joint_ranges"][std::size_t(i)]["within_limits"].get<bool>());
  }
  // sigma = 0.1 rad measurement noise in `paper`.
  double s2 = 0.0;
  for (std::size_t k = 0; k < rec.rows(); ++k) {
    s2 += (rec.joints7(k, "qm") - rec.joints7(k, "q")).squaredNorm();
  }
  EXPECT_NEAR(std::sqrt(s2 / (7.0 * double(rec.rows()))), 0.1, 0.01);
  std::filesystem::remove(path);
}

TEST(CliSimulate, SameSeedSameFile) {
  auto bytes = [](const std::string& p) {
    std::ifstream in(p, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  const std::string a = tempCsv("a"), b = tempCsv("b");
  for (const std::string& p : {a, b}) {
    ASSERT_EQ(
        run({"simulate", "--scenario", "operator", "--duration", "0.1", "--seed", "8", "--out", p})
            .code,
        0);
  }
  EXPECT_EQ(bytes(a), bytes(b));
  const Result r = run({"simulate", "--scenario", "static", "--duration", "0.1", "--out", a});
  ASSERT_EQ(r.code, 0);
  EXPECT_EQ(nlohmann::json::parse(r.out)["rows"], 100);  // default rate 1 kHz
  std::filesystem::remove(a);
  std::filesystem::remove(b);
}

// Default sub-steps: RK4 at 10 kHz whatever the control rate; --substeps overrides.
TEST(CliSimulate, SubStepsDefaultToTenKilohertz) {
  const std::string path = tempCsv("substeps");
  for (const auto& [rate, expected] :
       {std::pair<const char*, int>{"1000", 10}, {"4000", 3}, {"500", 20}, {"3000", 4}}) {
    const Result r = run(
        {"simulate", "--scenario", "static", "--duration", "0.02", "--rate", rate, "--out", path});
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_EQ(nlohmann::json::parse(r.out)["substeps"], expected) << rate;
  }
  const Result r = run({"simulate", "--scenario", "static", "--duration", "0.02", "--rate", "4000",
                        "--substeps", "7", "--out", path});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out)["substeps"], 7);
  std::filesystem::remove(path);
}

// Rows are formatted and written on a second thread: a write error there (a full device, after
// more than the writer's 4 MB buffer) still ends the command with status 2 naming --out.
TEST(CliSimulate, WriteErrorOnTheWriterThreadIsReported) {
  // /dev/full is part of every Linux system (Debian: makedev); its absence is a broken test host.
  ASSERT_TRUE(std::filesystem::exists("/dev/full")) << "this test needs /dev/full";
  const Result r =
      run({"simulate", "--scenario", "static", "--duration", "12", "--out", "/dev/full"});
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_EQ(r.out, "");
  EXPECT_NE(r.err.find("--out: /dev/full"), std::string::npos) << r.err;
}

void expectBadInput(const std::vector<std::string>& args, const std::string& fragment) {
  const Result r = run(args);
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_EQ(r.out, "");
  EXPECT_NE(r.err.find(fragment), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
}

TEST(CliSimulate, BadInputExitsWithStatus2) {
  const std::string path = tempCsv("bad");
  std::filesystem::remove(path);
  expectBadInput({"simulate", "--scenario", "nope", "--duration", "1", "--out", path},
                 "unknown scenario 'nope' (expected one of: paper, operator, static, smooth, "
                 "impacts, release, noisy, push)");
  expectBadInput({"simulate", "--duration", "1", "--rate", "0", "--out", path}, "--rate");
  expectBadInput({"simulate", "--duration", "1", "--rate", "-100", "--out", path}, "--rate");
  expectBadInput({"simulate", "--duration", "0", "--out", path}, "--duration");
  expectBadInput({"simulate", "--duration", "1", "--substeps", "0", "--out", path}, "--substeps");
  expectBadInput({"simulate", "--duration", "abc", "--out", path}, "--duration");
  expectBadInput({"simulate", "--duration", "1"}, "--out");
  // Nothing was written for the refused commands.
  EXPECT_FALSE(std::filesystem::exists(path));
  expectBadInput({"simulate", "--duration", "0.01", "--out", "/nonexistent-dir/x.csv"},
                 "--out: /nonexistent-dir/x.csv: cannot open for writing");
}

// --plant-device: the plant and its encoders are the as-built unit's, so its encoder zero offsets
// show up in the measured columns (qm - q = the unit's offsets within the encoders' accuracy);
// without it the readings carry no offsets (the reference has none).
TEST(CliSimulate, PlantDeviceOffsetsShowInTheMeasuredColumnsOnly) {
  constexpr double kArcsec = 3.14159265358979323846 / (180.0 * 3600.0);
  const std::string unit_path = tempCsv("unit") + ".json";
  const Result made = run({"as-built", "--seed", "4", "--out", unit_path});
  ASSERT_EQ(made.code, 0) << made.err;
  const core::DeviceModel unit = core::loadDeviceModel(unit_path);
  const core::DeviceModel nominal = core::loadDeviceModel(core::referenceDevicePath());
  ASSERT_TRUE(nominal.encoders.zero_offset.isZero(0.0));
  // Accuracy bound plus half an LSB.
  const double bound = nominal.encoders.accuracy_arcsec * kArcsec +
                       3.14159265358979323846 / std::ldexp(1.0, nominal.encoders.bits_per_turn);
  // Every offset is large enough to tell apart from the encoders' own error.
  ASSERT_GT(unit.encoders.zero_offset.cwiseAbs().minCoeff(), 3.0 * bound) << "pick another seed";

  const std::string with = tempCsv("with_unit"), without = tempCsv("without_unit");
  const Result a = run({"simulate", "--scenario", "static", "--duration", "0.2", "--seed", "2",
                        "--plant-device", unit_path, "--out", with});
  ASSERT_EQ(a.code, 0) << a.err;
  EXPECT_EQ(nlohmann::json::parse(a.out)["plant_device"], unit_path);
  const Result b = run(
      {"simulate", "--scenario", "static", "--duration", "0.2", "--seed", "2", "--out", without});
  ASSERT_EQ(b.code, 0) << b.err;
  EXPECT_FALSE(nlohmann::json::parse(b.out).contains("plant_device"));

  const core::Recording rw = core::Recording::read(with, core::simulationCsvColumns());
  const core::Recording ro = core::Recording::read(without, core::simulationCsvColumns());
  ASSERT_EQ(rw.rows(), 200u);
  ASSERT_EQ(ro.rows(), 200u);
  double worst_with = 0.0, worst_without = 0.0;
  for (std::size_t k = 0; k < rw.rows(); ++k) {
    const core::Vec7 seen = rw.joints7(k, "qm") - rw.joints7(k, "q");
    worst_with = std::max(worst_with, (seen - unit.encoders.zero_offset).cwiseAbs().maxCoeff());
    worst_without =
        std::max(worst_without, (ro.joints7(k, "qm") - ro.joints7(k, "q")).cwiseAbs().maxCoeff());
  }
  EXPECT_LE(worst_with, bound) << "qm - q - unit offset up to " << worst_with / kArcsec
                               << " arcsec";
  EXPECT_LE(worst_without, bound) << "qm - q up to " << worst_without / kArcsec << " arcsec";

  const std::string out = tempCsv("bad_unit");
  expectBadInput(
      {"simulate", "--duration", "0.01", "--plant-device", unit_path + ".missing", "--out", out},
      "--plant-device: ");
  std::filesystem::remove(unit_path);
  std::filesystem::remove(with);
  std::filesystem::remove(without);
}

}  // namespace
}  // namespace hapticon::cli
