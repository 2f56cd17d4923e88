// SPDX-License-Identifier: MIT
// Reading device description files field by field (docs/device-description.md): the JSON
// pointer bookkeeping, the number checks, and the parse that rejects a key written twice.
//
// Unknown fields are rejected at every level, before the known ones are read, so that a
// misspelt key is reported as such rather than as a missing one.

#include <algorithm>
#include <cassert>
#include <set>
#include <sstream>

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

namespace {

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

}  // namespace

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

}  // namespace hapticon::core::detail
