// SPDX-License-Identifier: MIT
// hapticon-cli calibrate, calibration-check, as-built and calibration-error on simulated
// as-built units: the calibrated description is written only when it passes its own checks, it
// loads with the identified values, and it is closer to the unit's truth than the nominal.

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "cli_run.hpp"
#include "hapticon/core/model/device_model.hpp"

namespace hapticon {
namespace {

using nlohmann::json;
using test::runCliInProcess;

std::string temp(const std::string& name) {
  return (std::filesystem::path(HAPTICON_TEST_BINARY_DIR) /
          ("cli_calibrate_" + std::to_string(::getpid()) + "_" + name))
      .string();
}

std::string writeUnit(std::uint64_t seed) {
  const std::string path = temp("unit" + std::to_string(seed) + ".json");
  const auto r = runCliInProcess({"as-built", "--seed", std::to_string(seed), "--out", path});
  EXPECT_EQ(r.code, 0) << r.err;
  return path;
}

TEST(CliCalibrate, CalibratesAnAsBuiltUnitAndWritesADescriptionThatLoads) {
  const std::string unit_path = writeUnit(2);
  const core::DeviceModel unit = core::loadDeviceModel(unit_path);
  const std::string out = temp("cal2.json");
  const auto r = runCliInProcess({"calibrate", "--plant-device", unit_path, "--seed", "3",
                                  "--out", out});
  ASSERT_EQ(r.code, 0) << r.err << r.out;
  const json doc = json::parse(r.out);
  EXPECT_TRUE(doc["written"].get<bool>());
  EXPECT_TRUE(doc["failures"].empty());
  EXPECT_LE(doc["duration_s"].get<double>(), 90.0);
  EXPECT_EQ(doc["steps"], "homing,gravity,friction,check");
  ASSERT_EQ(doc["encoder_offset_deg"].size(), 7u);
  EXPECT_TRUE(doc["check"]["passed"].get<bool>());
  EXPECT_GT(doc["gravity"]["condition_number"].get<double>(), 1.0);
  EXPECT_EQ(doc["gravity"]["residual_rms_nm"].size(), 6u);

  // Any reader of the file gets the calibrated model: its offsets are the unit's within the
  // encoders' accuracy (the reading at a stop carries the encoder's own error there).
  const core::DeviceModel cal = core::loadDeviceModel(out);
  EXPECT_FALSE(cal.calibration.json.empty());
  const double accuracy = core::degToRad((150.0 + 20.0) / 3600.0);
  for (int j = 0; j < 7; ++j) {
    EXPECT_NEAR(cal.encoders.zero_offset(j), unit.encoders.zero_offset(j), accuracy) << j + 1;
    EXPECT_NEAR(doc["encoder_offset_deg"][static_cast<std::size_t>(j)].get<double>(),
                core::radToDeg(cal.encoders.zero_offset(j)), 1e-9);
  }
  // The static load of the calibrated description against the unit's truth, over random poses,
  // computed independently of the identification (calibration-error), as a ratio to the nominal.
  const auto e = runCliInProcess({"--device", out, "calibration-error", "--truth", unit_path,
                                  "--nominal", core::referenceDevicePath()});
  ASSERT_EQ(e.code, 0) << e.err;
  const json err = json::parse(e.out);
  EXPECT_LT(err["static_residual_ratio"].get<double>(), 0.05);
  EXPECT_LT(err["handle_drift_mm_s"].get<double>(),
            0.05 * err["nominal_handle_drift_mm_s"].get<double>());
  std::filesystem::remove(out);
  std::filesystem::remove(unit_path);
}

TEST(CliCalibrate, CheckPassesOnTheCalibrationAndNoticesAMovedZeroOrAWrongGravityModel) {
  const std::string unit_path = writeUnit(4);
  const std::string out = temp("cal4.json");
  ASSERT_EQ(runCliInProcess({"calibrate", "--plant-device", unit_path, "--steps",
                             "homing,gravity", "--out", out})
                .code,
            0);
  auto check = [&](const std::string& model) {
    return runCliInProcess({"--device", model, "calibration-check", "--plant-device", unit_path});
  };
  const auto ok = check(out);
  EXPECT_EQ(ok.code, 0) << ok.out << ok.err;
  EXPECT_TRUE(json::parse(ok.out)["passed"].get<bool>());
  EXPECT_LE(json::parse(ok.out)["duration_s"].get<double>(), 15.0);

  // An encoder zero that moved by 0.1 degree.
  json moved = json::parse(std::ifstream(out));
  moved["encoders"]["zero_offset_deg"][1] = moved["encoders"]["zero_offset_deg"][1].get<double>() - 0.1;
  const std::string moved_path = temp("moved.json");
  std::ofstream(moved_path) << moved.dump(2);
  const auto bad_zero = check(moved_path);
  EXPECT_EQ(bad_zero.code, 1);
  const json bz = json::parse(bad_zero.out);
  EXPECT_FALSE(bz["passed"].get<bool>());
  EXPECT_NE(bz["failures"].dump().find("joint 2's lower stop"), std::string::npos) << bz.dump();

  // A gravity model 10 % off (every mass 10 % heavier).
  json heavy = json::parse(std::ifstream(out));
  for (const char* k : {"upper_arm_mass", "forearm_mass", "platform_mass"})
    heavy["inertia"][k] = heavy["inertia"][k].get<double>() * 1.1;
  for (const char* b : {"link4", "link5", "handle"})
    heavy["inertia"]["wrist_bodies"][b]["mass"] =
        heavy["inertia"]["wrist_bodies"][b]["mass"].get<double>() * 1.1;
  const std::string heavy_path = temp("heavy.json");
  std::ofstream(heavy_path) << heavy.dump(2);
  const auto bad_g = check(heavy_path);
  EXPECT_EQ(bad_g.code, 1);
  EXPECT_NE(json::parse(bad_g.out)["failures"].dump().find("residual holding torque"),
            std::string::npos);
  for (const auto& p : {out, moved_path, heavy_path, unit_path})
    std::filesystem::remove(p);
}

TEST(CliCalibrate, RefusesToWriteAResultThatFailsItsChecksAndSaysWhich) {
  // A unit whose joint 3 stops sit 1 degree further apart than the description's limits.
  const std::string unit_path = writeUnit(6);
  json unit = json::parse(std::ifstream(unit_path));
  unit["joint_limits"]["upper_deg"][2] = unit["joint_limits"]["upper_deg"][2].get<double>() + 1.0;
  std::ofstream(unit_path) << unit.dump(2);
  const std::string out = temp("cal6.json");
  const auto r = runCliInProcess({"calibrate", "--plant-device", unit_path, "--steps", "homing",
                                  "--out", out});
  EXPECT_EQ(r.code, 1);
  EXPECT_FALSE(std::filesystem::exists(out));
  const json doc = json::parse(r.out);
  EXPECT_FALSE(doc["written"].get<bool>());
  EXPECT_NE(doc["failures"].dump().find("joint 3's stops"), std::string::npos) << doc.dump();
  EXPECT_NE(r.err.find("nothing written"), std::string::npos);
  std::filesystem::remove(unit_path);
}

TEST(CliCalibrate, BadInputIsNamed) {
  auto r = runCliInProcess({"calibrate", "--steps", "homing,gravty", "--out", temp("x.json")});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("gravty"), std::string::npos);
  r = runCliInProcess({"calibrate", "--backend", "canopen", "--out", temp("x.json")});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--confirm-hands-off"), std::string::npos);
  r = runCliInProcess({"calibrate", "--plant-device", "/nonexistent/unit.json", "--out",
                       temp("x.json")});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--plant-device"), std::string::npos);
  EXPECT_TRUE(r.out.empty());
}

TEST(CliCalibrate, RefusesAScenarioThatMovesTheHandle) {
  // A simulated hand on the handle: no calibration on it can be valid, so none starts.
  for (const char* steps : {"homing", "check"}) {
    const std::string out = temp("hand.json");
    const auto r =
        runCliInProcess({"calibrate", "--scenario", "operator", "--steps", steps, "--out", out});
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find("moves the handle"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("--scenario operator"), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_TRUE(r.out.empty());
    EXPECT_FALSE(std::filesystem::exists(out));
  }
  const auto c = runCliInProcess({"calibration-check", "--scenario", "push"});
  EXPECT_EQ(c.code, 2) << c.err;
  EXPECT_NE(c.err.find("moves the handle"), std::string::npos) << c.err;
}

}  // namespace
}  // namespace hapticon
