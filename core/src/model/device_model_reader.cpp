// SPDX-License-Identifier: MIT
// Reading device description files field by field (docs/device-description.md): the JSON
// pointer bookkeeping, the number checks, and the parse (core/util/json_input.hpp: bounded
// depth, a key written twice refused).
//
// Unknown fields are rejected at every level, before the known ones are read, so that a
// misspelt key is reported as such rather than as a missing one.

#include <algorithm>
#include <cassert>
#include <sstream>

#include "hapticon/core/util/json_input.hpp"
#include "model/device_model_detail.hpp"

namespace hapticon::core::detail {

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

Json parseJson(const std::string& text, const std::string& origin) {
  try {
    return parseOrderedJsonInput(text);
  } catch (const JsonInputError& e) {
    // A duplicate key has a pointer; every other problem a line and column.
    if (e.kind() == JsonInputError::Kind::kDuplicateKey) {
      throw DeviceModelError(origin, e.where(), e.message());
    }
    throw DeviceModelError(origin, "", e.what());
  }
}

}  // namespace hapticon::core::detail
