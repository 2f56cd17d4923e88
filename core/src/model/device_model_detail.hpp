// SPDX-License-Identifier: MIT
#pragma once
// The JSON reading shared by the device-description sources (device_model_load.cpp reads the
// sections, device_model_json.cpp writes them): a Reader that knows the JSON pointer of what it
// reads, so that each error names the file, the field and what was expected; the admissible
// values of a number; and the parse with duplicate-key detection (device_model_reader.cpp).
//
// Threads: any; nothing here is shared.

#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "hapticon/core/model/device_model.hpp"

namespace hapticon::core::detail {

using Json = nlohmann::ordered_json;

constexpr double kInf = std::numeric_limits<double>::infinity();

// The wrist's bodies in the file's order (/inertia/wrist_bodies).
inline const char* const kWristBodyNames[3] = {"link4", "link5", "handle"};

// A key as a JSON pointer token ("~" -> "~0", "/" -> "~1").
std::string escapePointerToken(const std::string& key);
// A number as a person wrote it (15 significant digits), "NaN", "inf" or "-inf".
std::string formatNumber(double x);
// What a value is, for "got ..." in messages: short, and never the whole document.
std::string describe(const Json& v);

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

inline NumberSpec positive(const char* unit, double hi = kInf) {
  return {NumberSpec::Sign::kPositive, -kInf, hi, unit};
}
inline NumberSpec nonNegative(const char* unit, double hi = kInf) {
  return {NumberSpec::Sign::kNonNegative, -kInf, hi, unit};
}
inline NumberSpec finite(const char* unit) {
  return {NumberSpec::Sign::kAny, -kInf, kInf, unit};
}
inline NumberSpec range(double lo, double hi, const char* unit) {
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

template <std::size_t N>
std::array<double, N> ObjectReader::numbers(const std::string& key, const NumberSpec& spec) const {
  const std::string expectation =
      "an array of " + std::to_string(N) + " numbers [" + spec.unit + "]";
  return reader_.numbers<N>(require(key, expectation), pointer(key), spec);
}

// The "zwidth" section (device_model_zwidth.cpp): read from the top object into m.zwidth, and
// written back.
void readZWidth(const Reader& reader, const ObjectReader& top, DeviceModel& m);
Json zwidthToJson(const ZWidthBoundary& boundary);

// Parses a description's text; throws DeviceModelError for malformed JSON or a key that
// appears twice in one object.
Json parseJson(const std::string& text, const std::string& origin);

}  // namespace hapticon::core::detail
