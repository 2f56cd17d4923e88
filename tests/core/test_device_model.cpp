// SPDX-License-Identifier: MIT
// Device description files: the shipped reference, the round trip, and one test per class of
// error, each matched by its text (file, JSON pointer of the field, what was expected).

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "hapticon/core/model/device_model.hpp"
#include "matrix_compare.hpp"

namespace hapticon::core {
namespace {

using Json = nlohmann::ordered_json;
using ::testing::HasSubstr;
using ::testing::StartsWith;

const std::string kReferencePath =
    std::string(HAPTICON_TEST_RESOURCE_DIR) + "/devices/reference.json";

std::string readFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

Json referenceJson() {
  return Json::parse(readFile(kReferencePath));
}

// The error text parseDeviceModel gives for `doc`, or "no error".
std::string errorOf(const std::string& text) {
  try {
    parseDeviceModel(text, "reference.json");
  } catch (const DeviceModelError& e) {
    return e.what();
  }
  return "no error";
}
std::string errorOf(const Json& doc) {
  return errorOf(doc.dump(2));
}

// The reference with the value at `pointer` replaced.
Json withValue(const std::string& pointer, const Json& value) {
  Json doc = referenceJson();
  doc[Json::json_pointer(pointer)] = value;
  return doc;
}

// The reference with the field at `pointer` removed.
Json without(const std::string& pointer) {
  Json doc = referenceJson();
  const Json::json_pointer p(pointer);
  doc[p.parent_pointer()].erase(p.back());
  return doc;
}

void expectSameModel(const DeviceModel& a, const DeviceModel& b) {
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.description, b.description);
  EXPECT_EQ(a.delta.base_radius, b.delta.base_radius);
  EXPECT_EQ(a.delta.platform_radius, b.delta.platform_radius);
  EXPECT_EQ(a.delta.upper_arm, b.delta.upper_arm);
  EXPECT_EQ(a.delta.forearm, b.delta.forearm);
  EXPECT_EQ(a.delta.arm_azimuth, b.delta.arm_azimuth);
  EXPECT_EQ(a.wrist.t5, b.wrist.t5);
  EXPECT_EQ(a.wrist.t6, b.wrist.t6);
  EXPECT_EQ(a.wrist.th, b.wrist.th);
  EXPECT_EQ(a.inertia.motor_inertia, b.inertia.motor_inertia);
  EXPECT_EQ(a.inertia.upper_arm_mass, b.inertia.upper_arm_mass);
  EXPECT_EQ(a.inertia.forearm_mass, b.inertia.forearm_mass);
  EXPECT_EQ(a.inertia.platform_mass, b.inertia.platform_mass);
  for (std::size_t i = 0; i < 3; ++i) {
    SCOPED_TRACE("wrist body " + std::to_string(i));
    EXPECT_EQ(a.inertia.wrist[i].mass, b.inertia.wrist[i].mass);
    EXPECT_EQ(a.inertia.wrist[i].com, b.inertia.wrist[i].com);
    EXPECT_EQ(a.inertia.wrist[i].inertia, b.inertia.wrist[i].inertia);
  }
  EXPECT_EQ(a.inertia.gripper_inertia, b.inertia.gripper_inertia);
  EXPECT_EQ(a.gravity.g, b.gravity.g);
  EXPECT_EQ(a.limits.lower, b.limits.lower);
  EXPECT_EQ(a.limits.upper, b.limits.upper);
  EXPECT_EQ(a.encoders.accuracy_arcsec, b.encoders.accuracy_arcsec);
  EXPECT_EQ(a.encoders.bits_per_turn, b.encoders.bits_per_turn);
  EXPECT_EQ(a.encoders.noise_std, b.encoders.noise_std);
  EXPECT_EQ(a.motors.torque_limit, b.motors.torque_limit);
  EXPECT_EQ(a.springs.enabled, b.springs.enabled);
  EXPECT_EQ(a.springs.stiffness, b.springs.stiffness);
  EXPECT_EQ(a.springs.rest_angle, b.springs.rest_angle);
  EXPECT_EQ(a.friction.viscous, b.friction.viscous);
  EXPECT_EQ(a.friction.coulomb, b.friction.coulomb);
  EXPECT_EQ(a.drives.current_loop_bandwidth_hz, b.drives.current_loop_bandwidth_hz);
  EXPECT_EQ(a.drives.compute_delay_cycles, b.drives.compute_delay_cycles);
  EXPECT_EQ(a.can.json, b.can.json);
  EXPECT_EQ(a.has_force_sensor, b.has_force_sensor);
}

// ---------------------------------------------------------------------------------------------
// The reference device.

TEST(DeviceModelReference, MatchesDeviceModelDoc) {
  const DeviceModel m = loadDeviceModel(kReferencePath);
  EXPECT_EQ(m.source, kReferencePath);
  EXPECT_FALSE(m.name.empty());

  EXPECT_EQ(m.delta.base_radius, 0.105);
  EXPECT_EQ(m.delta.platform_radius, 0.0545);
  EXPECT_EQ(m.delta.upper_arm, 0.100);
  EXPECT_EQ(m.delta.forearm, 0.200);
  EXPECT_NEAR(m.delta.arm_azimuth[0], 0.0, 1e-15);
  EXPECT_NEAR(m.delta.arm_azimuth[1], 2.0 * kPi / 3.0, 1e-15);
  EXPECT_NEAR(m.delta.arm_azimuth[2], 4.0 * kPi / 3.0, 1e-15);

  EXPECT_EQ(m.wrist.t5, Vec3(0.0, -0.1, 0.1165));
  EXPECT_EQ(m.wrist.t6, Vec3(-0.1, 0.142, 0.0));
  EXPECT_EQ(m.wrist.th, Vec3(0.1, 0.0, 0.0));

  EXPECT_EQ(m.inertia.motor_inertia, 1e-5);
  EXPECT_EQ(m.inertia.upper_arm_mass, 0.05);
  EXPECT_EQ(m.inertia.forearm_mass, 0.05);
  EXPECT_EQ(m.inertia.platform_mass, 0.1);
  const Vec3 offsets[3] = {m.wrist.t5, m.wrist.t6, m.wrist.th};
  for (std::size_t i = 0; i < 3; ++i) {
    SCOPED_TRACE("wrist body " + std::to_string(i));
    EXPECT_EQ(m.inertia.wrist[i].mass, 0.015);
    EXPECT_TRUE(test::matricesNear(m.inertia.wrist[i].com, offsets[i] / 2.0, 1e-15));
    EXPECT_EQ(m.inertia.wrist[i].inertia, Mat3(Mat3::Identity() * 1e-3));
  }
  EXPECT_GT(m.inertia.gripper_inertia, 0.0);

  EXPECT_EQ(m.gravity.g, Vec3(-9.81, 0.0, 0.0));

  const double deg = kPi / 180.0;
  Vec7 lower, upper;
  lower << -45, -45, -45, -90, -90, -90, 0;
  upper << 90, 90, 90, 90, 90, 90, 30;
  EXPECT_TRUE(test::matricesNear(m.limits.lower, lower * deg, 1e-15));
  EXPECT_TRUE(test::matricesNear(m.limits.upper, upper * deg, 1e-15));

  EXPECT_EQ(m.encoders.accuracy_arcsec, 150.0);
  EXPECT_EQ(m.encoders.bits_per_turn, 19);
  EXPECT_EQ(m.encoders.noise_std, 0.0);

  Vec7 torque;
  torque << 2.0, 2.0, 2.0, 0.3, 0.3, 0.3, 0.15;
  EXPECT_EQ(m.motors.torque_limit, torque);

  EXPECT_FALSE(m.springs.enabled);
  EXPECT_EQ(m.springs.stiffness, (std::array<double, 3>{0.0, 0.0, 0.0}));
  // sigma.7-class friction and drives (docs/device-model.md, "Friction").
  EXPECT_EQ(m.friction.viscous, (Vec7() << 1e-3, 1e-3, 1e-3, 1e-4, 1e-4, 1e-4, 1e-5).finished());
  EXPECT_EQ(m.friction.coulomb,
            (Vec7() << 0.005, 0.005, 0.005, 0.001, 0.001, 0.001, 0.0002).finished());
  EXPECT_EQ(m.drives.current_loop_bandwidth_hz, 2000.0);
  EXPECT_EQ(m.drives.compute_delay_cycles, 0);
  EXPECT_FALSE(m.has_force_sensor);
  EXPECT_TRUE(m.can.json.empty());
}

TEST(DeviceModelReference, DefaultConstructedModelEqualsTheFile) {
  DeviceModel defaults;
  const DeviceModel file = loadDeviceModel(kReferencePath);
  defaults.name = file.name;
  defaults.description = file.description;
  // Except the simulated plant's friction and drives: the defaults are the ideal plant the
  // analytic tests need (docs/device-description.md, "The reference unit's friction and drives").
  EXPECT_EQ(defaults.friction.viscous, Vec7::Zero().eval());
  EXPECT_EQ(defaults.friction.coulomb, Vec7::Zero().eval());
  EXPECT_EQ(defaults.drives.current_loop_bandwidth_hz, 0.0);
  EXPECT_EQ(defaults.drives.compute_delay_cycles, 0);
  EXPECT_EQ(file.drives.current_loop_bandwidth_hz, 2000.0);
  defaults.friction = file.friction;
  defaults.drives = file.drives;
  expectSameModel(defaults, file);
}

TEST(DeviceModelReference, ArmDirectionsAreUnitVectorsAtTheirAzimuths) {
  const DeviceModel m = loadDeviceModel(kReferencePath);
  EXPECT_TRUE(test::matricesNear(m.armDirection(0), Vec3(1.0, 0.0, 0.0), 1e-15));
  EXPECT_TRUE(test::matricesNear(m.armDirection(1), Vec3(-0.5, std::sqrt(3.0) / 2.0, 0.0), 1e-15));
  EXPECT_TRUE(test::matricesNear(m.armDirection(2), Vec3(-0.5, -std::sqrt(3.0) / 2.0, 0.0), 1e-15));
}

TEST(DeviceModelReference, ReferenceDevicePathHonoursTheEnvironment) {
  const auto dir = std::filesystem::temp_directory_path() / "hapticon_test_resources";
  std::filesystem::create_directories(dir / "devices");
  std::filesystem::copy_file(kReferencePath, dir / "devices" / "reference.json",
                             std::filesystem::copy_options::overwrite_existing);
  ASSERT_EQ(::setenv("HAPTICON_RESOURCE_DIR", dir.c_str(), 1), 0);
  EXPECT_EQ(referenceDevicePath(), (dir / "devices" / "reference.json").string());
  EXPECT_EQ(referenceDevice().source, (dir / "devices" / "reference.json").string());
  ASSERT_EQ(::unsetenv("HAPTICON_RESOURCE_DIR"), 0);
  // Without it, the test binary is not installed, so the source tree's copy is used.
  EXPECT_EQ(std::filesystem::weakly_canonical(referenceDevicePath()),
            std::filesystem::weakly_canonical(kReferencePath));
  std::filesystem::remove_all(dir);
}

// ---------------------------------------------------------------------------------------------
// Round trip.

TEST(DeviceModelRoundTrip, ReferenceSurvivesSerialisation) {
  const DeviceModel a = loadDeviceModel(kReferencePath);
  const DeviceModel b = parseDeviceModel(deviceModelToJson(a), "round-trip");
  expectSameModel(a, b);
  EXPECT_EQ(b.source, "round-trip");
}

TEST(DeviceModelRoundTrip, EveryFieldSurvivesExactly) {
  DeviceModel a = loadDeviceModel(kReferencePath);
  a.name = "bench rig \"B\"";
  a.description = "";
  a.delta.arm_azimuth = {0.1, 2.2, 4.3};  // radians that are no round number of degrees
  a.inertia.wrist[1].inertia << 2e-3, 1e-4, 0.0, 1e-4, 3e-3, 2e-5, 0.0, 2e-5, 4e-3;
  a.gravity.g = Vec3(0.0, 0.0, 0.0);
  a.limits.lower(3) = -1.234567891;
  a.limits.upper(6) = 0.3;
  a.encoders.bits_per_turn = 23;
  a.encoders.noise_std = 0.1;
  a.springs.enabled = true;
  a.springs.stiffness = {0.5, 0.6, 0.7};
  a.springs.rest_angle = {0.2, -0.3, 0.4};
  a.friction.viscous(2) = 1e-3;
  a.friction.coulomb(5) = 0.02;
  a.has_force_sensor = true;
  a.can.json = R"({"bitrate":1000000,"nodes":[{"id":1,"joint":1}]})";
  const DeviceModel b = parseDeviceModel(deviceModelToJson(a), "round-trip");
  expectSameModel(a, b);
}

TEST(DeviceModelRoundTrip, CanSectionIsKeptAsRawJsonInItsOwnKeyOrder) {
  const Json can = Json::parse(R"({"zeta": 1, "alpha": {"nodes": [3, 1, 2]}})");
  const DeviceModel m = parseDeviceModel(withValue("/can", can).dump(), "x.json");
  EXPECT_EQ(m.can.json, R"({"zeta":1,"alpha":{"nodes":[3,1,2]}})");
  EXPECT_EQ(parseDeviceModel(deviceModelToJson(m), "y").can.json, m.can.json);
  // An empty object is a mapping (with nothing in it); null and absence mean none.
  EXPECT_EQ(parseDeviceModel(withValue("/can", Json::object()).dump(), "x").can.json, "{}");
  EXPECT_TRUE(parseDeviceModel(without("/can").dump(), "x").can.json.empty());
}

// ---------------------------------------------------------------------------------------------
// Errors, one class at a time.

TEST(DeviceModelErrors, ExampleMessageReadsAsDocumented) {
  EXPECT_EQ(errorOf(withValue("/delta/forearm", -0.2)),
            "reference.json: /delta/forearm: expected a positive number [m], got -0.2");
}

TEST(DeviceModelErrors, ErrorCarriesFileAndField) {
  try {
    parseDeviceModel(withValue("/inertia/platform_mass", 0.0).dump(), "my.json");
    FAIL() << "no error";
  } catch (const DeviceModelError& e) {
    EXPECT_EQ(e.file(), "my.json");
    EXPECT_EQ(e.field(), "/inertia/platform_mass");
  }
}

TEST(DeviceModelErrors, MissingField) {
  EXPECT_EQ(errorOf(without("/delta/forearm")),
            "reference.json: /delta/forearm: missing field; expected a positive number no larger "
            "than 10 [m]");
  EXPECT_THAT(errorOf(without("/inertia/wrist_bodies/handle/mass")),
              HasSubstr("/inertia/wrist_bodies/handle/mass: missing field; expected a positive "
                        "number [kg]"));
  EXPECT_THAT(errorOf(without("/encoders")),
              HasSubstr("reference.json: /encoders: missing field; expected an object"));
  EXPECT_THAT(errorOf(without("/format_version")),
              HasSubstr("/format_version: missing field; expected an integer"));
  EXPECT_THAT(errorOf(without("/springs/enabled")),
              HasSubstr("/springs/enabled: missing field; expected true or false"));
}

TEST(DeviceModelErrors, MistypedField) {
  EXPECT_EQ(errorOf(withValue("/delta/forearm", "0.2")),
            "reference.json: /delta/forearm: expected a positive number [m], got \"0.2\"");
  EXPECT_THAT(errorOf(withValue("/wrist/t5", Json::array({0.0, -0.1}))),
              HasSubstr("/wrist/t5: expected an array of 3 numbers [m], got an array of 2"));
  EXPECT_THAT(errorOf(withValue("/wrist/t6/1", nullptr)),
              HasSubstr("/wrist/t6/1: expected a number in [-10, 10] [m], got null"));
  EXPECT_THAT(errorOf(withValue("/encoders/bits_per_turn", 19.5)),
              HasSubstr("/encoders/bits_per_turn: expected an integer in [8, 32], got 19.5"));
  EXPECT_THAT(errorOf(withValue("/encoders/bits_per_turn", 19.0)),
              HasSubstr("/encoders/bits_per_turn: expected an integer in [8, 32], got 19.0"));
  EXPECT_THAT(errorOf(withValue("/springs/enabled", 0)),
              HasSubstr("/springs/enabled: expected true or false, got 0"));
  EXPECT_THAT(errorOf(withValue("/name", "")),
              HasSubstr("/name: expected a non-empty string, got \"\""));
  EXPECT_THAT(errorOf(withValue("/delta", Json::array())),
              HasSubstr("/delta: expected an object, got an empty array"));
  EXPECT_THAT(errorOf(withValue("/inertia/wrist_bodies/link4/inertia/2", Json::array({0, 0}))),
              HasSubstr("/inertia/wrist_bodies/link4/inertia/2: expected an array of 3 numbers "
                        "[kg·m²], got an array of 2"));
  EXPECT_THAT(errorOf(withValue("/can", "none")),
              HasSubstr("/can: expected an object (the CAN mapping) or null, got \"none\""));
  EXPECT_THAT(errorOf(std::string("[1, 2]")),
              HasSubstr("reference.json: expected a JSON object at the top level, got an array"));
}

TEST(DeviceModelErrors, OutOfRange) {
  EXPECT_THAT(errorOf(withValue("/encoders/bits_per_turn", 40)),
              HasSubstr("reference.json: /encoders/bits_per_turn: expected an integer in [8, 32], "
                        "got 40"));
  EXPECT_THAT(errorOf(withValue("/encoders/bits_per_turn", 7)),
              HasSubstr("expected an integer in [8, 32], got 7"));
  EXPECT_THAT(errorOf(withValue("/joint_limits/upper_deg/4", -90)),
              HasSubstr("/joint_limits/upper_deg/4: expected a number greater than the lower limit "
                        "-90 [deg], got -90"));
  EXPECT_THAT(
      errorOf(withValue("/joint_limits/lower_deg/0", -200)),
      HasSubstr("/joint_limits/lower_deg/0: expected a number in [-180, 180] [deg], got -200"));
  EXPECT_THAT(
      errorOf(withValue("/encoders/accuracy_arcsec", -1)),
      HasSubstr("/encoders/accuracy_arcsec: expected a non-negative number [arcsec], got -1"));
  EXPECT_THAT(errorOf(withValue("/motors/torque_limit/6", 0)),
              HasSubstr("/motors/torque_limit/6: expected a positive number [N·m], got 0"));
  // Millimetres written as metres.
  EXPECT_THAT(errorOf(withValue("/delta/base_radius", 105)),
              HasSubstr("/delta/base_radius: expected a positive number no larger than 10 [m], "
                        "got 105"));
  EXPECT_THAT(errorOf(withValue("/format_version", 2)),
              HasSubstr("/format_version: expected 1 (the only version this build reads), got 2"));
  EXPECT_THAT(errorOf(withValue("/delta/arm_azimuth_deg/2", 360)),
              HasSubstr("/delta/arm_azimuth_deg/2: expected an azimuth at least 1 deg away from "
                        "arm 0's (0 deg), got 360"));
  EXPECT_THAT(errorOf(withValue("/friction/coulomb/3", -0.01)),
              HasSubstr("/friction/coulomb/3: expected a non-negative number [N·m], got -0.01"));
}

TEST(DeviceModelErrors, NonFiniteNumber) {
  // JSON has no infinities; an overflowing literal is rejected by the parser, not turned into one.
  std::string text = referenceJson().dump();
  const std::string from = "\"forearm\":0.2";
  text.replace(text.find(from), from.size(), "\"forearm\":1e999");
  EXPECT_THAT(errorOf(text), HasSubstr("reference.json: malformed JSON: number overflow"));
}

TEST(DeviceModelErrors, NegativeOrZeroMass) {
  EXPECT_EQ(errorOf(withValue("/inertia/wrist_bodies/link5/mass", -0.015)),
            "reference.json: /inertia/wrist_bodies/link5/mass: expected a positive number [kg], "
            "got -0.015");
  EXPECT_THAT(errorOf(withValue("/inertia/upper_arm_mass", 0)),
              HasSubstr("/inertia/upper_arm_mass: expected a positive number [kg], got 0"));
  EXPECT_THAT(
      errorOf(withValue("/inertia/motor_inertia", -1e-5)),
      HasSubstr("/inertia/motor_inertia: expected a non-negative number [kg·m²], got -1e-05"));
}

TEST(DeviceModelErrors, ForearmTooShortToCloseTheDelta) {
  // rho = R + l - r = 0.105 + 0.100 - 0.0545 = 0.1505 m: the spheres meet at home only if L > rho.
  EXPECT_THAT(errorOf(withValue("/delta/forearm", 0.15)),
              HasSubstr("reference.json: /delta/forearm: expected a forearm longer than "
                        "base_radius + upper_arm - platform_radius = 0.1505 [m]"));
  EXPECT_THAT(errorOf(withValue("/delta/forearm", 0.15)), HasSubstr("got 0.15"));
  EXPECT_THAT(errorOf(withValue("/delta/forearm", 0.1505)), HasSubstr("expected a forearm longer"));
  EXPECT_EQ(errorOf(withValue("/delta/forearm", 0.1506)), "no error");
  EXPECT_THAT(errorOf(withValue("/delta/platform_radius", 0.3)),
              HasSubstr("/delta/platform_radius: expected a platform radius smaller than "
                        "base_radius + upper_arm = 0.205 [m], got 0.3"));
}

TEST(DeviceModelErrors, ImpossibleInertia) {
  const std::string ptr = "/inertia/wrist_bodies/link4/inertia";
  EXPECT_THAT(errorOf(withValue(ptr, Json::parse("[[1e-3,0,0],[0,1e-3,0],[0,0,-1e-3]]"))),
              HasSubstr("reference.json: " + ptr +
                        ": expected a positive-definite matrix [kg·m²], got principal moments"));
  EXPECT_THAT(errorOf(withValue(ptr, Json::parse("[[1e-3,0,0],[0,1e-3,0],[0,0,0]]"))),
              HasSubstr("expected a positive-definite matrix"));
  EXPECT_THAT(errorOf(withValue(ptr, Json::parse("[[1e-3,2e-4,0],[0,1e-3,0],[0,0,1e-3]]"))),
              HasSubstr(ptr + ": expected a symmetric matrix [kg·m²], got [0][1] = 0.0002 but "
                              "[1][0] = 0"));
  EXPECT_THAT(errorOf(withValue(ptr, Json::parse("[[1e-3,0,0],[0,1e-3,0],[0,0,3e-3]]"))),
              HasSubstr(ptr + ": expected principal moments obeying the triangle inequality"));
  // A thin rod (moments 0.5, 0.5, ~0) is the limit and still loads; so does a rotated inertia.
  EXPECT_EQ(errorOf(withValue(ptr, Json::parse("[[5e-4,0,0],[0,5e-4,0],[0,0,1e-9]]"))), "no error");
  EXPECT_EQ(errorOf(withValue(ptr, Json::parse("[[2e-3,1e-4,0],[1e-4,2e-3,0],[0,0,3e-3]]"))),
            "no error");
}

TEST(DeviceModelErrors, ZeroGravityIsAllowed) {
  EXPECT_EQ(errorOf(withValue("/gravity", Json::array({0, 0, 0}))), "no error");
  EXPECT_THAT(errorOf(withValue("/gravity/0", "down")),
              HasSubstr("/gravity/0: expected a finite number [m/s²], got \"down\""));
}

TEST(DeviceModelErrors, UnknownFieldAtTopLevel) {
  EXPECT_THAT(errorOf(withValue("/colour", "red")),
              HasSubstr("reference.json: /colour: unknown field; expected one of: format_version, "
                        "name, description, delta"));
}

TEST(DeviceModelErrors, UnknownFieldNested) {
  EXPECT_THAT(errorOf(withValue("/delta/forarm", 0.2)),
              HasSubstr("reference.json: /delta/forarm: unknown field; expected one of: "
                        "base_radius, platform_radius, upper_arm, forearm, arm_azimuth_deg"));
  EXPECT_THAT(errorOf(withValue("/inertia/wrist_bodies/link4/colour", 1)),
              HasSubstr("/inertia/wrist_bodies/link4/colour: unknown field"));
  EXPECT_THAT(errorOf(withValue("/inertia/wrist_bodies/link7", Json::object())),
              HasSubstr("/inertia/wrist_bodies/link7: unknown field; expected one of: link4, "
                        "link5, handle"));
  // Keys are written as JSON pointer tokens.
  EXPECT_THAT(errorOf(withValue("/encoders/bits~1turn", 19)),
              HasSubstr("/encoders/bits~1turn: unknown field"));
}

TEST(DeviceModelErrors, DuplicateField) {
  std::string text = referenceJson().dump();
  const std::string from = "\"forearm\":0.2";
  text.replace(text.find(from), from.size(), "\"forearm\":0.2,\"forearm\":0.3");
  EXPECT_THAT(errorOf(text), HasSubstr("reference.json: /delta/forearm: field \"forearm\" appears "
                                       "twice in the same object"));
  std::string nested = referenceJson().dump();
  const std::string mass = "\"handle\":{\"mass\":0.015";
  nested.replace(nested.find(mass), mass.size(), mass + ",\"mass\":0.02");
  EXPECT_THAT(errorOf(nested), HasSubstr("/inertia/wrist_bodies/handle/mass: field \"mass\""));
}

TEST(DeviceModelErrors, MalformedJson) {
  const std::string text = "{\n  \"format_version\": 1,\n  \"name\" \"x\"\n}\n";
  EXPECT_THAT(errorOf(text), StartsWith("reference.json: line 3, column 12: malformed JSON: "));
  EXPECT_THAT(errorOf(std::string("")),
              HasSubstr("reference.json: line 1, column 1: malformed JSON"));
  EXPECT_THAT(errorOf(readFile(kReferencePath).substr(0, 200)), HasSubstr("malformed JSON"));
}

TEST(DeviceModelErrors, MissingFile) {
  const std::string path = "/nonexistent/hapticon/device.json";
  try {
    loadDeviceModel(path);
    FAIL() << "no error";
  } catch (const DeviceModelError& e) {
    EXPECT_EQ(std::string(e.what()), path + ": cannot open file: no such file");
    EXPECT_EQ(e.file(), path);
    EXPECT_EQ(e.field(), "");
  }
  EXPECT_THROW(loadDeviceModel(std::filesystem::temp_directory_path().string()), DeviceModelError);
}

TEST(DeviceModelErrors, LoadErrorsNameTheFilePath) {
  const auto path = std::filesystem::temp_directory_path() / "hapticon_bad_device.json";
  {
    std::ofstream out(path);
    out << withValue("/inertia/platform_mass", -1).dump(2);
  }
  try {
    loadDeviceModel(path.string());
    FAIL() << "no error";
  } catch (const DeviceModelError& e) {
    EXPECT_EQ(std::string(e.what()), path.string() +
                                         ": /inertia/platform_mass: expected a positive number "
                                         "[kg], got -1");
  }
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace hapticon::core
