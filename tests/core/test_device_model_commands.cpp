// SPDX-License-Identifier: MIT
// The description's optional "commands" section (ExternalCommandLimits): defaults when absent,
// every field read in its unit, clear errors, and the round trip.

#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "hapticon/core/model/device_model.hpp"

namespace hapticon::core {
namespace {

using Json = nlohmann::json;

Json referenceJson() {
  std::ifstream in(std::string(HAPTICON_TEST_RESOURCE_DIR) + "/devices/reference.json");
  std::stringstream s;
  s << in.rdbuf();
  return Json::parse(s.str());
}

std::string errorOf(const Json& commands) {
  Json doc = referenceJson();
  doc["commands"] = commands;
  try {
    parseDeviceModel(doc.dump(), "reference.json");
  } catch (const DeviceModelError& e) {
    return e.what();
  }
  return "no error";
}

TEST(DeviceModelCommands, DefaultsWhenAbsentAndEveryFieldInItsUnit) {
  const DeviceModel d = parseDeviceModel(referenceJson().dump(), "reference.json");
  const ExternalCommandLimits def;
  EXPECT_EQ(d.commands.force_cap, def.force_cap);
  EXPECT_EQ(d.commands.timeout, 0.020);
  EXPECT_EQ(d.commands.fade, 0.010);
  EXPECT_EQ(deviceModelToJson(d).find("\"commands\""), std::string::npos);

  Json doc = referenceJson();
  doc["commands"] = Json::parse(R"({"force_cap_n": [5, 6, 7], "torque_cap_nm": [0.1, 0.2, 0.25],
      "gripper_cap_n": 2.5, "gripper_lever_m": 0.045, "force_rate_n_per_s": 500, "torque_rate_nm_per_s": 20,
      "timeout_ms": 50, "fade_ms": 5})");
  const DeviceModel m = parseDeviceModel(doc.dump(), "x.json");
  EXPECT_EQ(m.commands.force_cap, Vec3(5, 6, 7));
  EXPECT_EQ(m.commands.torque_cap, Vec3(0.1, 0.2, 0.25));
  EXPECT_EQ(m.commands.gripper_cap, 2.5);
  EXPECT_EQ(m.commands.gripper_lever, 0.045);
  EXPECT_EQ(m.commands.force_rate, 500.0);
  EXPECT_EQ(m.commands.torque_rate, 20.0);
  EXPECT_DOUBLE_EQ(m.commands.timeout, 0.050);
  EXPECT_DOUBLE_EQ(m.commands.fade, 0.005);
  const DeviceModel b = parseDeviceModel(deviceModelToJson(m), "round-trip");
  EXPECT_EQ(b.commands.force_cap, m.commands.force_cap);
  EXPECT_EQ(b.commands.torque_cap, m.commands.torque_cap);
  EXPECT_EQ(b.commands.gripper_cap, m.commands.gripper_cap);
  EXPECT_EQ(b.commands.gripper_lever, m.commands.gripper_lever);
  EXPECT_EQ(b.commands.force_rate, m.commands.force_rate);
  EXPECT_DOUBLE_EQ(b.commands.timeout, m.commands.timeout);
  EXPECT_DOUBLE_EQ(b.commands.fade, m.commands.fade);
  // A partial section keeps the other defaults.
  doc["commands"] = Json::parse(R"({"timeout_ms": 40})");
  const DeviceModel p = parseDeviceModel(doc.dump(), "x.json");
  EXPECT_DOUBLE_EQ(p.commands.timeout, 0.040);
  EXPECT_EQ(p.commands.force_cap, def.force_cap);
}

TEST(DeviceModelCommands, ErrorsNameTheFieldAndTheExpectation) {
  EXPECT_EQ(errorOf(Json::parse(R"({"force_cap_n": [5, -1, 7]})")),
            "reference.json: /commands/force_cap_n/1: expected a non-negative number [N], got -1");
  EXPECT_NE(errorOf(Json::parse(R"({"fade_ms": 20})"))
                .find("/commands/fade_ms: expected a number "
                      "in [0.25, 10] [ms], got 20"),
            std::string::npos)
      << errorOf(Json::parse(R"({"fade_ms": 20})"));
  EXPECT_NE(errorOf(Json::parse(R"({"timeout": 20})")).find("/commands"), std::string::npos);
  EXPECT_NE(errorOf(Json::parse(R"({"force_rate_n_per_s": 0})")).find("force_rate_n_per_s"),
            std::string::npos);
  EXPECT_NE(errorOf(Json(3)).find("/commands"), std::string::npos);
  // The gripper lever: a length from 1 mm to 0.2 m (millimetres written as metres are caught).
  EXPECT_NE(errorOf(Json::parse(R"({"gripper_lever_m": 30})"))
                .find("/commands/gripper_lever_m: expected a number in [0.001, 0.2] [m], got 30"),
            std::string::npos)
      << errorOf(Json::parse(R"({"gripper_lever_m": 30})"));
  EXPECT_NE(errorOf(Json::parse(R"({"gripper_lever_m": 0})")).find("gripper_lever_m"),
            std::string::npos);
  // The torque cap of the gripper is gone: its cap is a force now.
  EXPECT_NE(errorOf(Json::parse(R"({"gripper_cap_nm": 0.1})")).find("gripper_cap_nm"),
            std::string::npos);
}

}  // namespace
}  // namespace hapticon::core
