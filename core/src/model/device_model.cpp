// SPDX-License-Identifier: MIT
// Loading, validating and writing device description files (docs/device-description.md).
//
// Every field is read through a small Reader that knows the JSON pointer of what it reads, so
// each error names the file, the field and what was expected. Unknown fields are rejected at
// every level, before the known ones are read, so that a misspelt key is reported as such
// rather than as a missing one.

#include "hapticon/core/model/device_model.hpp"

#include <unistd.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cassert>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <iterator>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <vector>

namespace hapticon::core {

namespace {

using Json = nlohmann::ordered_json;

constexpr double kInf = std::numeric_limits<double>::infinity();
// Descriptions are a few kilobytes; anything this large is the wrong file.
constexpr std::uintmax_t kMaxFileBytes = 16u * 1024u * 1024u;
// Lengths beyond this are almost certainly millimetres written as metres.
constexpr double kMaxLength = 10.0;  // [m]

std::string escapePointerToken(const std::string& key) {
  std::string out;
  for (char c : key) {
    if (c == '~') {
      out += "~0";
    } else if (c == '/') {
      out += "~1";
    } else {
      out += c;
    }
  }
  return out;
}

std::string formatNumber(double x) {
  if (std::isnan(x)) return "NaN";
  if (std::isinf(x)) return x > 0 ? "inf" : "-inf";
  // 15 significant digits: what a person wrote, without binary noise (0.1505, not
  // 0.15050000000000002).
  std::ostringstream s;
  s.precision(15);
  s << x;
  return s.str();
}

// What a value is, for "got ..." in messages: short, and never the whole document.
std::string describe(const Json& v) {
  if (v.is_object()) return v.empty() ? "an empty object" : "an object";
  if (v.is_array()) {
    return v.empty() ? "an empty array" : "an array of " + std::to_string(v.size());
  }
  if (v.is_number_float()) {
    // 19.0 stays "19.0", so "expected an integer, got 19.0" does not read as a contradiction.
    const double x = v.get<double>();
    std::string text = formatNumber(x);
    if (std::isfinite(x) && text.find_first_of(".eE") == std::string::npos) text += ".0";
    return text;
  }
  std::string text = v.dump();
  if (text.size() > 60) text = text.substr(0, 57) + "...";
  return text;
}

// A number's admissible values: a sign condition plus an inclusive range, and its unit.
struct NumberSpec {
  enum class Sign { kAny, kPositive, kNonNegative };
  Sign sign = Sign::kAny;
  double lo = -kInf;
  double hi = kInf;
  const char* unit = "";

  // "a positive number [m]"; with `full`, the range as well ("... no larger than 10 [m]").
  std::string expectation(bool full) const {
    std::string text;
    const bool has_lo = std::isfinite(lo);
    const bool has_hi = std::isfinite(hi);
    switch (sign) {
      case Sign::kPositive:
        text = "a positive number";
        break;
      case Sign::kNonNegative:
        text = "a non-negative number";
        break;
      case Sign::kAny:
        text = (has_lo || has_hi) ? "a number" : "a finite number";
        break;
    }
    if (sign == Sign::kAny && has_lo && has_hi) {
      text += " in [" + formatNumber(lo) + ", " + formatNumber(hi) + "]";
    } else if (full || sign == Sign::kAny) {
      if (has_lo && sign == Sign::kAny) text += " no smaller than " + formatNumber(lo);
      if (has_hi) text += " no larger than " + formatNumber(hi);
    }
    if (*unit != '\0') text += std::string(" [") + unit + "]";
    return text;
  }
};

NumberSpec positive(const char* unit, double hi = kInf) {
  return {NumberSpec::Sign::kPositive, -kInf, hi, unit};
}
NumberSpec nonNegative(const char* unit, double hi = kInf) {
  return {NumberSpec::Sign::kNonNegative, -kInf, hi, unit};
}
NumberSpec finite(const char* unit) {
  return {NumberSpec::Sign::kAny, -kInf, kInf, unit};
}
NumberSpec range(double lo, double hi, const char* unit) {
  return {NumberSpec::Sign::kAny, lo, hi, unit};
}

class Reader;

// One JSON object being read: its pointer, and the keys it may hold.
class ObjectReader {
 public:
  ObjectReader(const Reader& reader, const Json& value, std::string pointer,
               std::vector<std::string> allowed);

  // Rejects any key not in `allowed`.
  void rejectUnknown() const;

  bool has(const std::string& key) const { return value_.contains(key); }
  const Json& raw(const std::string& key) const { return value_.at(key); }
  std::string pointer(const std::string& key) const {
    return pointer_ + "/" + escapePointerToken(key);
  }
  const std::string& pointer() const { return pointer_; }

  // Each throws DeviceModelError when the key is missing or its value does not fit.
  double number(const std::string& key, const NumberSpec& spec) const;
  template <std::size_t N>
  std::array<double, N> numbers(const std::string& key, const NumberSpec& spec) const;
  Mat3 matrix3(const std::string& key, const NumberSpec& spec) const;
  long long integer(const std::string& key, long long lo, long long hi) const;
  bool boolean(const std::string& key) const;
  std::string string(const std::string& key, bool non_empty) const;
  ObjectReader object(const std::string& key, std::vector<std::string> allowed) const;

 private:
  const Json& require(const std::string& key, const std::string& expectation) const;

  const Reader& reader_;
  const Json& value_;
  std::string pointer_;
  std::vector<std::string> allowed_;
};

class Reader {
 public:
  explicit Reader(std::string origin) : origin_(std::move(origin)) {}

  [[noreturn]] void fail(const std::string& pointer, const std::string& message) const {
    throw DeviceModelError(origin_, pointer, message);
  }
  [[noreturn]] void failExpected(const std::string& pointer, const std::string& expectation,
                                 const std::string& got) const {
    fail(pointer, "expected " + expectation + ", got " + got);
  }

  double number(const Json& v, const std::string& pointer, const NumberSpec& spec) const {
    if (!v.is_number()) failExpected(pointer, spec.expectation(false), describe(v));
    const double x = v.get<double>();
    if (!std::isfinite(x)) failExpected(pointer, spec.expectation(false), formatNumber(x));
    const bool sign_ok = spec.sign == NumberSpec::Sign::kPositive      ? x > 0.0
                         : spec.sign == NumberSpec::Sign::kNonNegative ? x >= 0.0
                                                                       : true;
    if (!sign_ok) failExpected(pointer, spec.expectation(false), formatNumber(x));
    if (x < spec.lo || x > spec.hi) failExpected(pointer, spec.expectation(true), formatNumber(x));
    return x;
  }

  template <std::size_t N>
  std::array<double, N> numbers(const Json& v, const std::string& pointer,
                                const NumberSpec& spec) const {
    if (!v.is_array() || v.size() != N) {
      failExpected(pointer, "an array of " + std::to_string(N) + " numbers [" + spec.unit + "]",
                   describe(v));
    }
    std::array<double, N> out{};
    for (std::size_t i = 0; i < N; ++i) {
      out[i] = number(v[i], pointer + "/" + std::to_string(i), spec);
    }
    return out;
  }

 private:
  std::string origin_;
};

ObjectReader::ObjectReader(const Reader& reader, const Json& value, std::string pointer,
                           std::vector<std::string> allowed)
    : reader_(reader), value_(value), pointer_(std::move(pointer)), allowed_(std::move(allowed)) {
  if (!value_.is_object()) {
    reader_.failExpected(pointer_,
                         pointer_.empty() ? "a JSON object at the top level" : "an object",
                         describe(value_));
  }
}

void ObjectReader::rejectUnknown() const {
  for (const auto& item : value_.items()) {
    if (std::find(allowed_.begin(), allowed_.end(), item.key()) != allowed_.end()) continue;
    std::string known;
    for (const auto& k : allowed_)
      known += (known.empty() ? "" : ", ") + k;
    reader_.fail(pointer(item.key()), "unknown field; expected one of: " + known);
  }
}

const Json& ObjectReader::require(const std::string& key, const std::string& expectation) const {
  assert(std::find(allowed_.begin(), allowed_.end(), key) != allowed_.end());
  if (!value_.contains(key)) reader_.fail(pointer(key), "missing field; expected " + expectation);
  return value_.at(key);
}

double ObjectReader::number(const std::string& key, const NumberSpec& spec) const {
  return reader_.number(require(key, spec.expectation(true)), pointer(key), spec);
}

template <std::size_t N>
std::array<double, N> ObjectReader::numbers(const std::string& key, const NumberSpec& spec) const {
  const std::string expectation =
      "an array of " + std::to_string(N) + " numbers [" + spec.unit + "]";
  return reader_.numbers<N>(require(key, expectation), pointer(key), spec);
}

Mat3 ObjectReader::matrix3(const std::string& key, const NumberSpec& spec) const {
  const std::string expectation = std::string("a 3x3 array of numbers [") + spec.unit + "]";
  const Json& v = require(key, expectation);
  const std::string ptr = pointer(key);
  if (!v.is_array() || v.size() != 3) reader_.failExpected(ptr, expectation, describe(v));
  Mat3 m;
  for (int i = 0; i < 3; ++i) {
    const auto row =
        reader_.numbers<3>(v[static_cast<std::size_t>(i)], ptr + "/" + std::to_string(i), spec);
    for (int j = 0; j < 3; ++j)
      m(i, j) = row[static_cast<std::size_t>(j)];
  }
  return m;
}

long long ObjectReader::integer(const std::string& key, long long lo, long long hi) const {
  const std::string expectation =
      "an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
  const Json& v = require(key, expectation);
  if (!v.is_number_integer()) reader_.failExpected(pointer(key), expectation, describe(v));
  if (v.is_number_unsigned() && v.get<std::uint64_t>() > static_cast<std::uint64_t>(hi)) {
    reader_.failExpected(pointer(key), expectation, describe(v));
  }
  const long long x = v.get<long long>();
  if (x < lo || x > hi) reader_.failExpected(pointer(key), expectation, describe(v));
  return x;
}

bool ObjectReader::boolean(const std::string& key) const {
  const Json& v = require(key, "true or false");
  if (!v.is_boolean()) reader_.failExpected(pointer(key), "true or false", describe(v));
  return v.get<bool>();
}

std::string ObjectReader::string(const std::string& key, bool non_empty) const {
  const char* expectation = non_empty ? "a non-empty string" : "a string";
  const Json& v = require(key, expectation);
  if (!v.is_string() || (non_empty && v.get_ref<const std::string&>().empty())) {
    reader_.failExpected(pointer(key), expectation, describe(v));
  }
  return v.get<std::string>();
}

ObjectReader ObjectReader::object(const std::string& key, std::vector<std::string> allowed) const {
  ObjectReader child(reader_, require(key, "an object"), pointer(key), std::move(allowed));
  child.rejectUnknown();
  return child;
}

template <std::size_t N>
Eigen::Matrix<double, static_cast<int>(N), 1> toVec(const std::array<double, N>& a) {
  Eigen::Matrix<double, static_cast<int>(N), 1> v;
  for (std::size_t i = 0; i < N; ++i)
    v(static_cast<Eigen::Index>(i)) = a[i];
  return v;
}

template <std::size_t N>
std::array<double, N> toRadians(const std::array<double, N>& a) {
  std::array<double, N> out{};
  for (std::size_t i = 0; i < N; ++i)
    out[i] = core::degToRad(a[i]);
  return out;
}

// Inertia about the centre of mass: symmetric, positive definite, and its principal moments
// obey the triangle inequality (no real body has one moment larger than the other two summed).
void checkInertia(const Reader& reader, const std::string& pointer, const Mat3& inertia) {
  const double scale = inertia.cwiseAbs().maxCoeff();
  for (int i = 0; i < 3; ++i) {
    for (int j = i + 1; j < 3; ++j) {
      if (std::abs(inertia(i, j) - inertia(j, i)) > 1e-9 * scale) {
        reader.fail(pointer, "expected a symmetric matrix [kg·m²], got [" + std::to_string(i) +
                                 "][" + std::to_string(j) + "] = " + formatNumber(inertia(i, j)) +
                                 " but [" + std::to_string(j) + "][" + std::to_string(i) +
                                 "] = " + formatNumber(inertia(j, i)));
      }
    }
  }
  const Eigen::SelfAdjointEigenSolver<Mat3> solver(inertia, Eigen::EigenvaluesOnly);
  const Vec3 moments = solver.eigenvalues();  // ascending
  const std::string list = "(" + formatNumber(moments(0)) + ", " + formatNumber(moments(1)) + ", " +
                           formatNumber(moments(2)) + ")";
  if (!(moments(0) > 0.0)) {
    reader.fail(pointer,
                "expected a positive-definite matrix [kg·m²], got principal moments " + list);
  }
  if (moments(2) > (moments(0) + moments(1)) * (1.0 + 1e-9)) {
    reader.fail(pointer,
                "expected principal moments obeying the triangle inequality (the largest no "
                "larger than the sum of the other two) [kg·m²], got " +
                    list);
  }
}

const std::vector<std::string> kTopKeys{
    "format_version", "name",     "description", "delta",   "wrist",    "inertia",      "gravity",
    "joint_limits",   "encoders", "motors",      "springs", "friction", "force_sensor", "can"};
const char* const kWristBodyNames[3] = {"link4", "link5", "handle"};

DeviceModel readModel(const Json& doc, const std::string& origin) {
  const Reader reader(origin);
  const ObjectReader top(reader, doc, "", kTopKeys);

  // The version first: a newer file is reported as such, not as a list of unknown fields.
  const long long version = top.integer("format_version", 1, 1'000'000);
  if (version != kDeviceFormatVersion) {
    reader.fail("/format_version", "expected " + std::to_string(kDeviceFormatVersion) +
                                       " (the only version this build reads), got " +
                                       std::to_string(version));
  }
  top.rejectUnknown();

  DeviceModel m;
  m.source = origin;
  m.name = top.string("name", true);
  if (top.has("description")) m.description = top.string("description", false);

  {
    const ObjectReader d = top.object(
        "delta", {"base_radius", "platform_radius", "upper_arm", "forearm", "arm_azimuth_deg"});
    m.delta.base_radius = d.number("base_radius", positive("m", kMaxLength));
    m.delta.platform_radius = d.number("platform_radius", positive("m", kMaxLength));
    m.delta.upper_arm = d.number("upper_arm", positive("m", kMaxLength));
    m.delta.forearm = d.number("forearm", positive("m", kMaxLength));
    const auto azimuth_deg = d.numbers<3>("arm_azimuth_deg", range(-360.0, 360.0, "deg"));
    for (std::size_t i = 0; i < 3; ++i) {
      for (std::size_t j = 0; j < i; ++j) {
        const double gap = std::remainder(azimuth_deg[i] - azimuth_deg[j], 360.0);
        if (std::abs(gap) < 1.0) {
          reader.fail(d.pointer("arm_azimuth_deg") + "/" + std::to_string(i),
                      "expected an azimuth at least 1 deg away from arm " + std::to_string(j) +
                          "'s (" + formatNumber(azimuth_deg[j]) + " deg), got " +
                          formatNumber(azimuth_deg[i]));
        }
      }
    }
    m.delta.arm_azimuth = toRadians(azimuth_deg);

    // At theta = 0 every elbow is at (R + l) u_i, so the sphere centres E_i - r u_i lie on the
    // circle of radius rho = R + l - r in the base plane; the spheres (radius L) meet on the z
    // axis at z = sqrt(L^2 - rho^2). The delta closes there only if rho > 0 and L > rho.
    const double rho = m.delta.base_radius + m.delta.upper_arm - m.delta.platform_radius;
    if (!(rho > 0.0)) {
      reader.fail(d.pointer("platform_radius"),
                  "expected a platform radius smaller than base_radius + upper_arm = " +
                      formatNumber(m.delta.base_radius + m.delta.upper_arm) + " [m], got " +
                      formatNumber(m.delta.platform_radius));
    }
    if (!(m.delta.forearm > rho)) {
      reader.fail(d.pointer("forearm"),
                  "expected a forearm longer than base_radius + upper_arm - platform_radius = " +
                      formatNumber(rho) +
                      " [m], or the delta cannot close at its home configuration (theta = 0), "
                      "got " +
                      formatNumber(m.delta.forearm));
    }
  }

  {
    const ObjectReader w = top.object("wrist", {"t5", "t6", "th"});
    const NumberSpec offset = range(-kMaxLength, kMaxLength, "m");
    m.wrist.t5 = toVec(w.numbers<3>("t5", offset));
    m.wrist.t6 = toVec(w.numbers<3>("t6", offset));
    m.wrist.th = toVec(w.numbers<3>("th", offset));
  }

  {
    const ObjectReader in =
        top.object("inertia", {"motor_inertia", "upper_arm_mass", "forearm_mass", "platform_mass",
                               "wrist_bodies", "gripper_inertia"});
    m.inertia.motor_inertia = in.number("motor_inertia", nonNegative("kg·m²"));
    m.inertia.upper_arm_mass = in.number("upper_arm_mass", positive("kg"));
    m.inertia.forearm_mass = in.number("forearm_mass", positive("kg"));
    m.inertia.platform_mass = in.number("platform_mass", positive("kg"));
    const ObjectReader bodies = in.object("wrist_bodies", {"link4", "link5", "handle"});
    for (std::size_t i = 0; i < 3; ++i) {
      const ObjectReader b = bodies.object(kWristBodyNames[i], {"mass", "com", "inertia"});
      WristBody& body = m.inertia.wrist[i];
      body.mass = b.number("mass", positive("kg"));
      body.com = toVec(b.numbers<3>("com", range(-kMaxLength, kMaxLength, "m")));
      body.inertia = b.matrix3("inertia", finite("kg·m²"));
      checkInertia(reader, b.pointer("inertia"), body.inertia);
    }
    m.inertia.gripper_inertia = in.number("gripper_inertia", positive("kg·m²"));
  }

  m.gravity.g = toVec(top.numbers<3>("gravity", finite("m/s²")));

  {
    const ObjectReader l = top.object("joint_limits", {"lower_deg", "upper_deg"});
    const auto lower = l.numbers<7>("lower_deg", range(-180.0, 180.0, "deg"));
    const auto upper = l.numbers<7>("upper_deg", range(-180.0, 180.0, "deg"));
    for (std::size_t i = 0; i < 7; ++i) {
      if (!(upper[i] > lower[i])) {
        reader.failExpected(
            l.pointer("upper_deg") + "/" + std::to_string(i),
            "a number greater than the lower limit " + formatNumber(lower[i]) + " [deg]",
            formatNumber(upper[i]));
      }
    }
    m.limits.lower = toVec(toRadians(lower));
    m.limits.upper = toVec(toRadians(upper));
  }

  {
    const ObjectReader e =
        top.object("encoders", {"accuracy_arcsec", "bits_per_turn", "noise_std"});
    m.encoders.accuracy_arcsec = e.number("accuracy_arcsec", nonNegative("arcsec", 3600.0));
    m.encoders.bits_per_turn = static_cast<int>(e.integer("bits_per_turn", 8, 32));
    m.encoders.noise_std = e.number("noise_std", nonNegative("rad", kPi));
  }

  {
    const ObjectReader mo = top.object("motors", {"torque_limit"});
    m.motors.torque_limit = toVec(mo.numbers<7>("torque_limit", positive("N·m", 1000.0)));
  }

  {
    const ObjectReader s = top.object("springs", {"enabled", "stiffness", "rest_angle_deg"});
    m.springs.enabled = s.boolean("enabled");
    m.springs.stiffness = s.numbers<3>("stiffness", nonNegative("N·m/rad"));
    m.springs.rest_angle = toRadians(s.numbers<3>("rest_angle_deg", range(-180.0, 180.0, "deg")));
  }

  {
    const ObjectReader f = top.object("friction", {"viscous", "coulomb"});
    m.friction.viscous = toVec(f.numbers<7>("viscous", nonNegative("N·m·s/rad")));
    m.friction.coulomb = toVec(f.numbers<7>("coulomb", nonNegative("N·m")));
  }

  {
    const ObjectReader fs = top.object("force_sensor", {"present"});
    m.has_force_sensor = fs.boolean("present");
  }

  if (top.has("can")) {
    const Json& can = top.raw("can");
    if (can.is_object()) {
      m.can.json = can.dump();
    } else if (!can.is_null()) {
      reader.failExpected("/can", "an object (the CAN mapping) or null", describe(can));
    }
  }
  return m;
}

// Records the first key that appears twice in one object (nlohmann keeps the last silently),
// with its JSON pointer.
class DuplicateKeyFinder {
 public:
  bool operator()(int /*depth*/, Json::parse_event_t event, Json& parsed) {
    using Event = Json::parse_event_t;
    switch (event) {
      case Event::object_start:
      case Event::array_start:
        beginElement();
        frames_.push_back(Frame{event == Event::object_start, {}, {}, -1});
        break;
      case Event::object_end:
      case Event::array_end:
        frames_.pop_back();
        break;
      case Event::key: {
        Frame& top = frames_.back();
        top.key = parsed.get<std::string>();
        if (!top.keys.insert(top.key).second && duplicate_.empty()) {
          duplicate_ = pointer();
          duplicate_key_ = top.key;
        }
        break;
      }
      case Event::value:
        beginElement();
        break;
    }
    return true;
  }

  const std::string& duplicate() const { return duplicate_; }
  const std::string& duplicateKey() const { return duplicate_key_; }

 private:
  struct Frame {
    bool is_object;
    std::set<std::string> keys;
    std::string key;
    long index;
  };

  void beginElement() {
    if (!frames_.empty() && !frames_.back().is_object) ++frames_.back().index;
  }

  std::string pointer() const {
    std::string p;
    for (const Frame& f : frames_) {
      p += "/" + (f.is_object ? escapePointerToken(f.key) : std::to_string(f.index));
    }
    return p;
  }

  std::vector<Frame> frames_;
  std::string duplicate_;
  std::string duplicate_key_;
};

Json parseJson(const std::string& text, const std::string& origin) {
  DuplicateKeyFinder duplicates;
  Json doc;
  try {
    doc = Json::parse(text, std::ref(duplicates));
  } catch (const nlohmann::json::parse_error& e) {
    // nlohmann's text: "[json.exception.parse_error.101] parse error at line L, column C: ...".
    std::string message = e.what();
    const auto at = message.find("line ");
    const auto colon = at == std::string::npos ? std::string::npos : message.find(": ", at);
    if (colon != std::string::npos) {
      message = message.substr(at, colon - at) + ": malformed JSON: " + message.substr(colon + 2);
    } else {
      message = "malformed JSON: " + message;
    }
    throw DeviceModelError(origin, "", message);
  } catch (const nlohmann::json::exception& e) {
    // E.g. "number overflow parsing '1e999'": JSON has no infinities.
    std::string message = e.what();
    const auto bracket = message.find("] ");
    if (bracket != std::string::npos) message = message.substr(bracket + 2);
    throw DeviceModelError(origin, "", "malformed JSON: " + message);
  }
  if (!duplicates.duplicate().empty()) {
    throw DeviceModelError(origin, duplicates.duplicate(),
                           "field \"" + duplicates.duplicateKey() +
                               "\" appears twice in the same object; expected it once");
  }
  return doc;
}

// Degrees for the file such that reading them back gives exactly `rad`; a short decimal when one
// does (so 90 deg is written as 90.0, not 89.99999999999999).
double degreesForFile(double rad) {
  const double deg = radToDeg(rad);
  for (int digits = 6; digits <= 17; ++digits) {
    std::ostringstream s;
    s.precision(digits);
    s << deg;
    const double candidate = std::strtod(s.str().c_str(), nullptr);
    if (core::degToRad(candidate) == rad) return candidate;
  }
  double up = deg;
  double down = deg;
  for (int k = 0; k < 8; ++k) {
    up = std::nextafter(up, kInf);
    if (core::degToRad(up) == rad) return up;
    down = std::nextafter(down, -kInf);
    if (core::degToRad(down) == rad) return down;
  }
  return deg;
}

Json toJson(const Vec3& v) {
  return Json::array({v(0), v(1), v(2)});
}
Json toJson(const Vec7& v) {
  Json a = Json::array();
  for (int i = 0; i < 7; ++i)
    a.push_back(v(i));
  return a;
}
template <std::size_t N>
Json toJson(const std::array<double, N>& v) {
  Json a = Json::array();
  for (double x : v)
    a.push_back(x);
  return a;
}
template <typename Vector>
Json degreesToJson(const Vector& rad) {
  Json a = Json::array();
  for (auto x : rad)
    a.push_back(degreesForFile(x));
  return a;
}
Json toJson(const Mat3& m) {
  Json a = Json::array();
  for (int i = 0; i < 3; ++i)
    a.push_back(Json::array({m(i, 0), m(i, 1), m(i, 2)}));
  return a;
}

std::string directoryOfExecutable() {
  std::vector<char> buffer(4096);
  const ssize_t n = ::readlink("/proc/self/exe", buffer.data(), buffer.size() - 1);
  if (n <= 0) return {};
  return std::filesystem::path(std::string(buffer.data(), static_cast<std::size_t>(n)))
      .parent_path()
      .string();
}

}  // namespace

Vec3 DeviceModel::armDirection(int i) const {
  assert(i >= 0 && i < 3);
  const double phi = delta.arm_azimuth[static_cast<std::size_t>(i)];
  return Vec3(std::cos(phi), std::sin(phi), 0.0);
}

DeviceModelError::DeviceModelError(std::string file, std::string field, std::string message)
    : std::runtime_error(file + ": " + (field.empty() ? std::string() : field + ": ") + message),
      file_(std::move(file)),
      field_(std::move(field)) {}

DeviceModel parseDeviceModel(const std::string& json_text, const std::string& origin) {
  const Json doc = parseJson(json_text, origin);
  try {
    return readModel(doc, origin);
  } catch (const nlohmann::json::exception& e) {
    // Every access is type-checked first, so this is a bug; still, name the file.
    throw DeviceModelError(origin, "", std::string("cannot read description: ") + e.what());
  }
}

DeviceModel loadDeviceModel(const std::string& path) {
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (ec || !std::filesystem::exists(status)) {
    throw DeviceModelError(path, "", "cannot open file: no such file");
  }
  if (!std::filesystem::is_regular_file(status)) {
    throw DeviceModelError(path, "", "cannot open file: not a regular file");
  }
  const auto size = std::filesystem::file_size(path, ec);
  if (!ec && size > kMaxFileBytes) {
    throw DeviceModelError(
        path, "", "file too large for a device description (" + std::to_string(size) + " bytes)");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw DeviceModelError(path, "", std::string("cannot open file: ") + std::strerror(errno));
  }
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) {
    throw DeviceModelError(path, "", std::string("cannot read file: ") + std::strerror(errno));
  }
  return parseDeviceModel(text, path);
}

std::string deviceModelToJson(const DeviceModel& model) {
  Json doc;
  doc["format_version"] = kDeviceFormatVersion;
  doc["name"] = model.name;
  if (!model.description.empty()) doc["description"] = model.description;

  doc["delta"] = {{"base_radius", model.delta.base_radius},
                  {"platform_radius", model.delta.platform_radius},
                  {"upper_arm", model.delta.upper_arm},
                  {"forearm", model.delta.forearm},
                  {"arm_azimuth_deg", degreesToJson(model.delta.arm_azimuth)}};
  doc["wrist"] = {{"t5", toJson(model.wrist.t5)},
                  {"t6", toJson(model.wrist.t6)},
                  {"th", toJson(model.wrist.th)}};

  Json bodies = Json::object();
  for (std::size_t i = 0; i < 3; ++i) {
    const WristBody& b = model.inertia.wrist[i];
    bodies[kWristBodyNames[i]] = {
        {"mass", b.mass}, {"com", toJson(b.com)}, {"inertia", toJson(b.inertia)}};
  }
  doc["inertia"] = {{"motor_inertia", model.inertia.motor_inertia},
                    {"upper_arm_mass", model.inertia.upper_arm_mass},
                    {"forearm_mass", model.inertia.forearm_mass},
                    {"platform_mass", model.inertia.platform_mass},
                    {"wrist_bodies", bodies},
                    {"gripper_inertia", model.inertia.gripper_inertia}};
  doc["gravity"] = toJson(model.gravity.g);
  doc["joint_limits"] = {{"lower_deg", degreesToJson(model.limits.lower)},
                         {"upper_deg", degreesToJson(model.limits.upper)}};
  doc["encoders"] = {{"accuracy_arcsec", model.encoders.accuracy_arcsec},
                     {"bits_per_turn", model.encoders.bits_per_turn},
                     {"noise_std", model.encoders.noise_std}};
  doc["motors"] = {{"torque_limit", toJson(model.motors.torque_limit)}};
  doc["springs"] = {{"enabled", model.springs.enabled},
                    {"stiffness", toJson(model.springs.stiffness)},
                    {"rest_angle_deg", degreesToJson(model.springs.rest_angle)}};
  doc["friction"] = {{"viscous", toJson(model.friction.viscous)},
                     {"coulomb", toJson(model.friction.coulomb)}};
  doc["force_sensor"] = {{"present", model.has_force_sensor}};
  if (model.can.json.empty()) {
    doc["can"] = nullptr;
  } else {
    try {
      doc["can"] = Json::parse(model.can.json);
    } catch (const nlohmann::json::exception& e) {
      throw DeviceModelError(model.source.empty() ? model.name : model.source, "/can",
                             std::string("expected the CAN mapping as JSON text: ") + e.what());
    }
  }
  return doc.dump(2) + "\n";
}

std::string referenceDevicePath() {
  namespace fs = std::filesystem;
  if (const char* dir = std::getenv("HAPTICON_RESOURCE_DIR"); dir != nullptr && *dir != '\0') {
    return (fs::path(dir) / "devices" / "reference.json").string();
  }
  const std::string exe_dir = directoryOfExecutable();
  if (!exe_dir.empty()) {
    const fs::path installed =
        fs::path(exe_dir) / ".." / "share" / "hapticon" / "devices" / "reference.json";
    std::error_code ec;
    if (fs::is_regular_file(installed, ec)) return installed.lexically_normal().string();
  }
  return (fs::path(HAPTICON_DEFAULT_RESOURCE_DIR) / "devices" / "reference.json").string();
}

DeviceModel referenceDevice() {
  return loadDeviceModel(referenceDevicePath());
}

}  // namespace hapticon::core
