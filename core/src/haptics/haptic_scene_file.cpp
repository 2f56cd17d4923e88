// SPDX-License-Identifier: MIT
// The haptic scene's JSON file (docs/haptics.md, "Scene file") and its dotted-key parameters
// (`run --scene-param wall.stiffness=1500`).
#include <cmath>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "hapticon/core/haptics/haptic_scene.hpp"
#include "hapticon/core/util/input_file.hpp"
#include "hapticon/core/util/json_input.hpp"

namespace hapticon::core {

namespace {

using Json = nlohmann::json;

constexpr const char* kFormat = "hapticon-haptic-scene";
constexpr int kVersion = 1;
// A scene file is a few hundred bytes; anything this large is the wrong file.
constexpr std::uintmax_t kMaxSceneFileBytes = 1u << 20;

std::string describe(const Json& j) {
  std::string s = j.dump();
  if (s.size() > 40) s = s.substr(0, 37) + "...";
  return s;
}

class Reader {
 public:
  explicit Reader(std::string origin) : origin_(std::move(origin)) {}

  [[noreturn]] void fail(const std::string& pointer, const std::string& message) const {
    throw SceneError(origin_ + ": " + pointer, message);
  }

  void keys(const Json& obj, const std::string& pointer, const std::set<std::string>& known) const {
    if (!obj.is_object())
      fail(pointer.empty() ? "/" : pointer, "expected an object, got " + describe(obj));
    for (const auto& [k, v] : obj.items()) {
      if (known.count(k) == 0) {
        std::string list;
        for (const std::string& n : known)
          list += (list.empty() ? "" : ", ") + n;
        fail(pointer + "/" + k, "unknown key (expected one of: " + list + ")");
      }
    }
  }

  double number(const Json& obj, const std::string& pointer, const std::string& key,
                double fallback) const {
    if (!obj.contains(key)) return fallback;
    const Json& v = obj.at(key);
    if (!v.is_number()) fail(pointer + "/" + key, "expected a number, got " + describe(v));
    const double d = v.get<double>();
    if (!std::isfinite(d)) fail(pointer + "/" + key, "expected a finite number");
    return d;
  }

  bool boolean(const Json& obj, const std::string& pointer, const std::string& key,
               bool fallback) const {
    if (!obj.contains(key)) return fallback;
    const Json& v = obj.at(key);
    if (!v.is_boolean()) fail(pointer + "/" + key, "expected true or false, got " + describe(v));
    return v.get<bool>();
  }

  Vec3 vec3(const Json& obj, const std::string& pointer, const std::string& key,
            const Vec3& fallback) const {
    if (!obj.contains(key)) return fallback;
    const Json& v = obj.at(key);
    if (!v.is_array() || v.size() != 3) {
      fail(pointer + "/" + key, "expected an array of 3 numbers [m], got " + describe(v));
    }
    Vec3 out;
    for (int i = 0; i < 3; ++i) {
      const Json& e = v.at(static_cast<std::size_t>(i));
      if (!e.is_number() || !std::isfinite(e.get<double>())) {
        fail(pointer + "/" + key + "/" + std::to_string(i),
             "expected a finite number, got " + describe(e));
      }
      out(i) = e.get<double>();
    }
    return out;
  }

 private:
  std::string origin_;
};

Json toJson(const Vec3& v) {
  return Json::array({v.x(), v.y(), v.z()});
}

// "wall.stiffness" -> "/wall/stiffness".
std::string pointerOf(const std::string& dotted) {
  std::string p = "/" + dotted;
  for (char& c : p) {
    if (c == '.') c = '/';
  }
  return p;
}

double parseNumber(const std::string& key, const std::string& text) {
  std::size_t used = 0;
  double v = 0.0;
  try {
    v = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != text.size() || !std::isfinite(v)) {
    throw SceneError(key, "expected a number, got '" + text + "'");
  }
  return v;
}

Vec3 parseVec3(const std::string& key, const std::string& text) {
  // Split at every comma, keeping empty items: "0,0,0," has four, the last one empty.
  std::vector<std::string> parts;
  std::size_t start = 0;
  for (;;) {
    const std::size_t comma = text.find(',', start);
    parts.push_back(
        text.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  if (parts.size() != 3) {
    throw SceneError(key, "expected 3 comma-separated numbers [m], got '" + text + "'");
  }
  Vec3 v;
  for (int i = 0; i < 3; ++i)
    v(i) = parseNumber(key, parts[static_cast<std::size_t>(i)]);
  return v;
}

bool parseBool(const std::string& key, const std::string& text) {
  if (text == "true" || text == "1" || text == "on") return true;
  if (text == "false" || text == "0" || text == "off") return false;
  throw SceneError(key, "expected true or false, got '" + text + "'");
}

}  // namespace

HapticScene parseHapticScene(const std::string& json_text, const std::string& origin,
                             const SceneLimits& limits) {
  Json doc;
  try {
    doc = parseJsonInput(json_text);
  } catch (const JsonInputError& e) {
    throw SceneError(origin + ": " + e.where(), e.message());
  }
  const Reader r(origin);
  r.keys(doc, "", {"format", "version", "relative", "max_force", "wall", "sphere", "spring"});
  if (!doc.contains("format") || doc.at("format") != kFormat) {
    r.fail("/format", std::string("expected \"") + kFormat + "\"");
  }
  if (!doc.contains("version") || !doc.at("version").is_number_integer() ||
      doc.at("version").get<long long>() != kVersion) {
    r.fail("/version", "expected " + std::to_string(kVersion));
  }
  HapticScene s;
  s.relative = r.boolean(doc, "", "relative", s.relative);
  s.max_force = r.number(doc, "", "max_force", s.max_force);
  if (doc.contains("wall")) {
    const Json& w = doc.at("wall");
    r.keys(w, "/wall", {"enabled", "point", "normal", "stiffness", "damping"});
    s.wall.enabled = r.boolean(w, "/wall", "enabled", true);
    s.wall.point = r.vec3(w, "/wall", "point", s.wall.point);
    s.wall.normal = r.vec3(w, "/wall", "normal", s.wall.normal);
    s.wall.stiffness = r.number(w, "/wall", "stiffness", s.wall.stiffness);
    s.wall.damping = r.number(w, "/wall", "damping", s.wall.damping);
  }
  if (doc.contains("sphere")) {
    const Json& w = doc.at("sphere");
    r.keys(w, "/sphere", {"enabled", "centre", "radius", "stiffness", "damping"});
    s.sphere.enabled = r.boolean(w, "/sphere", "enabled", true);
    s.sphere.centre = r.vec3(w, "/sphere", "centre", s.sphere.centre);
    s.sphere.radius = r.number(w, "/sphere", "radius", s.sphere.radius);
    s.sphere.stiffness = r.number(w, "/sphere", "stiffness", s.sphere.stiffness);
    s.sphere.damping = r.number(w, "/sphere", "damping", s.sphere.damping);
  }
  if (doc.contains("spring")) {
    const Json& w = doc.at("spring");
    r.keys(w, "/spring", {"enabled", "anchor", "stiffness", "damping"});
    s.spring.enabled = r.boolean(w, "/spring", "enabled", true);
    s.spring.anchor = r.vec3(w, "/spring", "anchor", s.spring.anchor);
    s.spring.stiffness = r.number(w, "/spring", "stiffness", s.spring.stiffness);
    s.spring.damping = r.number(w, "/spring", "damping", s.spring.damping);
  }
  try {
    validate(s, limits);
  } catch (const SceneError& e) {
    const std::string where = e.parameter() == "passivity" ? "/" : pointerOf(e.parameter());
    r.fail(where, e.message());
  }
  return s;
}

HapticScene loadHapticScene(const std::string& path, const SceneLimits& limits) {
  std::string text;
  try {
    text = readInputFile(path, kMaxSceneFileBytes, "a scene file (JSON)");
  } catch (const InputFileError& e) {
    throw SceneError(e.path(), e.message());
  }
  return parseHapticScene(text, path, limits);
}

std::string hapticSceneToJson(const HapticScene& s) {
  Json doc;
  doc["format"] = kFormat;
  doc["version"] = kVersion;
  doc["relative"] = s.relative;
  doc["max_force"] = s.max_force;
  doc["wall"] = {{"enabled", s.wall.enabled},
                 {"point", toJson(s.wall.point)},
                 {"normal", toJson(s.wall.normal)},
                 {"stiffness", s.wall.stiffness},
                 {"damping", s.wall.damping}};
  doc["sphere"] = {{"enabled", s.sphere.enabled},
                   {"centre", toJson(s.sphere.centre)},
                   {"radius", s.sphere.radius},
                   {"stiffness", s.sphere.stiffness},
                   {"damping", s.sphere.damping}};
  doc["spring"] = {{"enabled", s.spring.enabled},
                   {"anchor", toJson(s.spring.anchor)},
                   {"stiffness", s.spring.stiffness},
                   {"damping", s.spring.damping}};
  return doc.dump(2);
}

void setSceneParameter(HapticScene& s, const std::string& key, const std::string& value) {
  if (key == "max_force") {
    s.max_force = parseNumber(key, value);
  } else if (key == "relative") {
    s.relative = parseBool(key, value);
  } else if (key == "wall.enabled") {
    s.wall.enabled = parseBool(key, value);
  } else if (key == "wall.point") {
    s.wall.point = parseVec3(key, value);
  } else if (key == "wall.normal") {
    s.wall.normal = parseVec3(key, value);
  } else if (key == "wall.stiffness") {
    s.wall.stiffness = parseNumber(key, value);
  } else if (key == "wall.damping") {
    s.wall.damping = parseNumber(key, value);
  } else if (key == "sphere.enabled") {
    s.sphere.enabled = parseBool(key, value);
  } else if (key == "sphere.centre") {
    s.sphere.centre = parseVec3(key, value);
  } else if (key == "sphere.radius") {
    s.sphere.radius = parseNumber(key, value);
  } else if (key == "sphere.stiffness") {
    s.sphere.stiffness = parseNumber(key, value);
  } else if (key == "sphere.damping") {
    s.sphere.damping = parseNumber(key, value);
  } else if (key == "spring.enabled") {
    s.spring.enabled = parseBool(key, value);
  } else if (key == "spring.anchor") {
    s.spring.anchor = parseVec3(key, value);
  } else if (key == "spring.stiffness") {
    s.spring.stiffness = parseNumber(key, value);
  } else if (key == "spring.damping") {
    s.spring.damping = parseNumber(key, value);
  } else {
    throw SceneError(key,
                     "unknown parameter (expected max_force, relative, or wall.{enabled, point, "
                     "normal, stiffness, damping}, sphere.{enabled, centre, radius, stiffness, "
                     "damping}, spring.{enabled, anchor, stiffness, damping})");
  }
}

}  // namespace hapticon::core
