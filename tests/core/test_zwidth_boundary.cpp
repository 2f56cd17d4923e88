// SPDX-License-Identifier: MIT
// The measured Z-width boundary: log-log interpolation between measured points against hand
// computation, the conservative rule outside them, the default without a measurement, and the
// description's "zwidth" section (round trip, errors naming the field).

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "hapticon/core/haptics/zwidth_boundary.hpp"
#include "hapticon/core/model/device_model.hpp"

namespace hapticon::core {
namespace {

using Json = nlohmann::json;

ZWidthCurve curve() {
  ZWidthCurve c;
  c.rate_hz = 1000.0;
  c.source = "nmkf";
  c.hand = "released";
  c.points = {{1.0, 2000.0}, {4.0, 8000.0}, {16.0, 4000.0}};
  return c;
}

ZWidthLimit measuredLimit() {
  ZWidthBoundary b;
  b.margin = 0.5;
  b.curves = {curve()};
  return zwidthLimit(b, 1000.0, "nmkf", 1.0, 2.0);
}

TEST(ZWidthBoundary, InterpolatesLogStiffnessAgainstLogDampingBetweenPoints) {
  const ZWidthCurve c = curve();
  EXPECT_DOUBLE_EQ(boundaryStiffness(c, 1.0), 2000.0);
  EXPECT_DOUBLE_EQ(boundaryStiffness(c, 4.0), 8000.0);
  // B = 2 is halfway in log between 1 and 4: K = sqrt(2000 * 8000) = 4000.
  EXPECT_NEAR(boundaryStiffness(c, 2.0), 4000.0, 1e-9);
  // B = 8 halfway in log between 4 and 16: sqrt(8000 * 4000).
  EXPECT_NEAR(boundaryStiffness(c, 8.0), std::sqrt(8000.0 * 4000.0), 1e-9);
  // A segment from B = 0 is linear in B.
  ZWidthCurve z = c;
  z.points.insert(z.points.begin(), ZWidthPoint{0.0, 1000.0});
  EXPECT_NEAR(boundaryStiffness(z, 0.25), 1250.0, 1e-9);
}

TEST(ZWidthBoundary, AllowedStiffnessHasTheMarginInsideAndIsConservativeOutside) {
  const ZWidthLimit l = measuredLimit();
  ASSERT_TRUE(l.measured);
  EXPECT_NEAR(allowedStiffness(l, 2.0), 0.5 * 4000.0, 1e-9);
  // Below the first measured damping: the smaller of margin * K(first) = 1000 and the default
  // (b_dev - B) / (1.5 T) = (2 - 0.5) / 1.5e-3 = 1000: and at B = 0, 2 / 1.5e-3 = 1333 > 1000.
  EXPECT_NEAR(allowedStiffness(l, 0.5), 1000.0, 1e-9);
  EXPECT_NEAR(allowedStiffness(l, 0.0), 1000.0, 1e-9);
  EXPECT_NEAR(allowedStiffness(l, 0.9), (2.0 - 0.9) / 1.5e-3, 1e-9);
  // Above the last: the default is 0 once B >= b_dev.
  EXPECT_EQ(allowedStiffness(l, 20.0), 0.0);
  EXPECT_EQ(allowedStiffness(l, -1.0), 0.0);
  EXPECT_EQ(allowedStiffness(l, NAN), 0.0);
  EXPECT_EQ(allowedDamping(l), 16.0);
  EXPECT_NE(l.description.find("measured: nmkf"), std::string::npos);
}

TEST(ZWidthBoundary, WithoutAMeasurementTheDefaultCountsOnlyTheDevicesOwnDamping) {
  const ZWidthBoundary none;
  const ZWidthLimit l = zwidthLimit(none, 4000.0, "nmkf", 1.0, 3.0);
  EXPECT_FALSE(l.measured);
  // (3 - 1) / (1.5 * 0.25e-3)
  EXPECT_NEAR(allowedStiffness(l, 1.0), 2.0 / 3.75e-4, 1e-6);
  EXPECT_EQ(allowedStiffness(l, 3.0), 0.0);
  EXPECT_EQ(allowedDamping(l), 3.0);
  EXPECT_NE(l.description.find("default"), std::string::npos);
  // Another source or rate of a measured boundary is not measured.
  ZWidthBoundary b;
  b.curves = {curve()};
  EXPECT_FALSE(zwidthLimit(b, 1000.0, "window", 1.0, 3.0).measured);
  EXPECT_FALSE(zwidthLimit(b, 2000.0, "nmkf", 1.0, 3.0).measured);
  EXPECT_TRUE(zwidthLimit(b, 1000.2, "nmkf", 1.0, 3.0).measured);
}

TEST(ZWidthBoundary, ValidationNamesTheField) {
  ZWidthBoundary b;
  b.curves = {curve()};
  EXPECT_EQ(validate(b), "");
  b.margin = 0.0;
  EXPECT_EQ(validate(b).rfind("/margin: expected", 0), 0u);
  b.margin = 0.5;
  b.curves[0].points[2].damping = 4.0;
  EXPECT_EQ(validate(b).rfind("/boundaries/0/points/2/damping: expected a damping larger", 0), 0u)
      << validate(b);
  b.curves = {curve(), curve()};
  EXPECT_NE(validate(b).find("one boundary per (rate_hz, source, hand)"), std::string::npos);
  b.curves = {curve()};
  b.curves[0].source = "NMKF space";
  EXPECT_EQ(validate(b).rfind("/boundaries/0/source: expected", 0), 0u);
}

Json referenceJson() {
  std::ifstream in(std::string(HAPTICON_TEST_RESOURCE_DIR) + "/devices/reference.json");
  std::stringstream s;
  s << in.rdbuf();
  return Json::parse(s.str());
}

std::string errorOf(const Json& zwidth) {
  Json doc = referenceJson();
  doc["zwidth"] = zwidth;
  try {
    parseDeviceModel(doc.dump(), "unit.json");
  } catch (const DeviceModelError& e) {
    return e.what();
  }
  return "no error";
}

Json section() {
  return Json{{"margin", 0.6},
              {"provenance", {{"bench", "hapticon-cli zwidth"}, {"seed", 7}}},
              {"boundaries",
               {{{"rate_hz", 1000},
                 {"source", "nmkf"},
                 {"hand", "released"},
                 {"points",
                  {{{"damping", 0}, {"max_stiffness", 3000}},
                   {{"damping", 2.5}, {"max_stiffness", 5200.5}}}}}}}};
}

TEST(DeviceModelZWidth, AbsentInTheReferenceAndReadWrittenAndReadBackTheSame) {
  const DeviceModel ref = parseDeviceModel(referenceJson().dump(), "reference.json");
  EXPECT_TRUE(ref.zwidth.empty());
  EXPECT_EQ(deviceModelToJson(ref).find("\"zwidth\""), std::string::npos);

  Json doc = referenceJson();
  doc["zwidth"] = section();
  const DeviceModel m = parseDeviceModel(doc.dump(), "unit.json");
  ASSERT_EQ(m.zwidth.curves.size(), 1u);
  EXPECT_EQ(m.zwidth.margin, 0.6);
  const ZWidthCurve& c = m.zwidth.curves[0];
  EXPECT_EQ(c.source, "nmkf");
  EXPECT_EQ(c.hand, "released");
  ASSERT_EQ(c.points.size(), 2u);
  EXPECT_EQ(c.points[1].damping, 2.5);
  EXPECT_EQ(c.points[1].max_stiffness, 5200.5);
  EXPECT_EQ(Json::parse(m.zwidth.provenance_json)["seed"], 7);

  const DeviceModel back = parseDeviceModel(deviceModelToJson(m), "round-trip");
  ASSERT_EQ(back.zwidth.curves.size(), 1u);
  EXPECT_EQ(back.zwidth.margin, m.zwidth.margin);
  EXPECT_EQ(back.zwidth.curves[0].points[1].max_stiffness, 5200.5);
  EXPECT_EQ(back.zwidth.provenance_json, m.zwidth.provenance_json);
}

TEST(DeviceModelZWidth, ErrorsNameTheFileTheFieldAndTheExpectation) {
  Json z = section();
  z["margin"] = 1.5;
  EXPECT_EQ(errorOf(z),
            "unit.json: /zwidth/margin: expected a positive number no larger than 1, got 1.5");
  z = section();
  z["boundaries"][0]["points"][1]["damping"] = 0;
  EXPECT_EQ(errorOf(z),
            "unit.json: /zwidth/boundaries/0/points/1/damping: expected a damping larger than the "
            "point before's (0), got 0");
  z = section();
  z["boundaries"][0]["points"][0]["max_stiffness"] = -1;
  EXPECT_NE(errorOf(z).find("/zwidth/boundaries/0/points/0/max_stiffness: expected a non-negative"),
            std::string::npos)
      << errorOf(z);
  z = section();
  z["boundaries"][0]["rate"] = 1000;
  EXPECT_NE(errorOf(z).find("/zwidth/boundaries/0/rate: unknown"), std::string::npos) << errorOf(z);
  z = section();
  z["boundaries"] = Json::array();
  EXPECT_NE(errorOf(z).find("/zwidth/boundaries: expected an array of 1 to 128"), std::string::npos)
      << errorOf(z);
  z = section();
  z["boundaries"][0]["points"][0]["damping"] = "x";
  EXPECT_NE(errorOf(z).find("/zwidth/boundaries/0/points/0/damping: expected"), std::string::npos);
  EXPECT_EQ(errorOf(nullptr), "no error");
}

}  // namespace
}  // namespace hapticon::core
