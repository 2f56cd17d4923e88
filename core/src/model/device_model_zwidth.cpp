// SPDX-License-Identifier: MIT
// The description's "zwidth" section (docs/device-description.md): the unit's measured Z-width
// boundaries, read with the description's errors (file, JSON pointer, expectation) and written
// back such that reading them gives the same values.
#include "hapticon/core/haptics/zwidth_boundary.hpp"
#include "hapticon/core/model/device_model.hpp"
#include "model/device_model_detail.hpp"

namespace hapticon::core::detail {

namespace {

ZWidthCurve readCurve(const Reader& reader, const Json& value, const std::string& at) {
  const ObjectReader c(reader, value, at, {"rate_hz", "source", "hand", "points"});
  c.rejectUnknown();
  ZWidthCurve curve;
  curve.rate_hz = c.number("rate_hz", range(100.0, 4000.0, "Hz"));
  curve.source = c.string("source", true);
  curve.hand = c.string("hand", true);
  if (!c.has("points"))
    reader.fail(c.pointer("points"), "missing field; expected an array of points");
  const Json& pts = c.raw("points");
  if (!pts.is_array() || pts.empty() || pts.size() > kMaxZWidthPoints) {
    reader.failExpected(c.pointer("points"),
                        "an array of 1 to " + std::to_string(kMaxZWidthPoints) +
                            " points {\"damping\", \"max_stiffness\"}",
                        describe(pts));
  }
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const ObjectReader p(reader, pts[i], c.pointer("points") + "/" + std::to_string(i),
                         {"damping", "max_stiffness"});
    p.rejectUnknown();
    ZWidthPoint point;
    point.damping = p.number("damping", nonNegative("N·s/m", kZWidthMaxDamping));
    point.max_stiffness = p.number("max_stiffness", nonNegative("N/m", kZWidthMaxStiffness));
    curve.points.push_back(point);
  }
  return curve;
}

}  // namespace

void readZWidth(const Reader& reader, const ObjectReader& top, DeviceModel& m) {
  if (!top.has("zwidth")) return;
  if (top.raw("zwidth").is_null()) return;
  const ObjectReader z = top.object("zwidth", {"margin", "boundaries", "provenance"});
  ZWidthBoundary b;
  if (z.has("margin")) b.margin = z.number("margin", positive("", 1.0));
  if (!z.has("boundaries"))
    reader.fail(z.pointer("boundaries"), "missing field; expected an array of boundaries");
  const Json& list = z.raw("boundaries");
  if (!list.is_array() || list.empty() || list.size() > kMaxZWidthCurves) {
    reader.failExpected(z.pointer("boundaries"),
                        "an array of 1 to " + std::to_string(kMaxZWidthCurves) +
                            " boundaries {\"rate_hz\", \"source\", \"hand\", \"points\"}",
                        describe(list));
  }
  for (std::size_t i = 0; i < list.size(); ++i)
    b.curves.push_back(
        readCurve(reader, list[i], z.pointer("boundaries") + "/" + std::to_string(i)));
  if (z.has("provenance")) {
    const Json& p = z.raw("provenance");
    if (!p.is_object() && !p.is_null())
      reader.failExpected(z.pointer("provenance"), "an object (the bench's settings) or null",
                          describe(p));
    if (p.is_object()) b.provenance_json = p.dump();
  }
  // Order, names and uniqueness across the curves.
  const std::string error = validate(b);
  if (!error.empty()) {
    const std::size_t colon = error.find(": ");
    reader.fail("/zwidth" + error.substr(0, colon), error.substr(colon + 2));
  }
  m.zwidth = std::move(b);
}

Json zwidthToJson(const ZWidthBoundary& b) {
  Json out;
  out["margin"] = b.margin;
  Json list = Json::array();
  for (const ZWidthCurve& c : b.curves) {
    Json pts = Json::array();
    for (const ZWidthPoint& p : c.points)
      pts.push_back({{"damping", p.damping}, {"max_stiffness", p.max_stiffness}});
    list.push_back(
        {{"rate_hz", c.rate_hz}, {"source", c.source}, {"hand", c.hand}, {"points", pts}});
  }
  out["boundaries"] = list;
  if (!b.provenance_json.empty()) {
    try {
      out["provenance"] = Json::parse(b.provenance_json);
    } catch (const nlohmann::json::exception& e) {
      throw DeviceModelError(
          "", "/zwidth/provenance",
          std::string("expected the bench's settings as JSON text: ") + e.what());
    }
  }
  return out;
}

}  // namespace hapticon::core::detail
