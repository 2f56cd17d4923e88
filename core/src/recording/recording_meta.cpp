// SPDX-License-Identifier: MIT
#include "hapticon/core/recording/recording_meta.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "hapticon/core/simulation/plant_simulator.hpp"
#include "hapticon/core/util/input_file.hpp"
#include "hapticon/core/util/json_input.hpp"

namespace hapticon::core {

namespace {

using Json = nlohmann::json;

constexpr const char* kFormat = "hapticon-recording-meta";
constexpr int kVersion = 1;

// What a value is, for "got ...": short, never the whole document.
std::string describe(const Json& v) {
  std::string text = v.dump();
  if (text.size() > 40) text = text.substr(0, 37) + "...";
  return text;
}

std::string joined(const std::vector<std::string>& names) {
  std::string out;
  for (const std::string& n : names)
    out += (out.empty() ? "" : ", ") + n;
  return out;
}

class MetaReader {
 public:
  MetaReader(std::string path, const Json& doc) : path_(std::move(path)), doc_(doc) {}

  [[noreturn]] void fail(const std::string& pointer, const std::string& message) const {
    throw RecordingMetaError(path_ + ": " + pointer + ": " + message);
  }

  void checkKeys(const std::vector<std::string>& known) const {
    if (!doc_.is_object()) fail("/", "expected a JSON object, got " + describe(doc_));
    for (const auto& item : doc_.items()) {
      if (std::find(known.begin(), known.end(), item.key()) == known.end()) {
        fail("/" + item.key(), "unknown field; expected one of: " + joined(known));
      }
    }
  }

  const Json* optional(const std::string& key) const {
    const auto it = doc_.find(key);
    return it == doc_.end() ? nullptr : &*it;
  }

  const Json& required(const std::string& key, const std::string& expectation) const {
    const Json* v = optional(key);
    if (v == nullptr) fail("/" + key, "missing field; expected " + expectation);
    return *v;
  }

  void positiveNumber(const std::string& key, const char* unit) const {
    const Json* v = optional(key);
    if (v == nullptr) return;
    if (!v->is_number() || !std::isfinite(v->get<double>()) || !(v->get<double>() > 0.0)) {
      fail("/" + key,
           std::string("expected a positive number [") + unit + "], got " + describe(*v));
    }
  }

 private:
  std::string path_;
  const Json& doc_;
};

}  // namespace

std::string recordingMetaPath(const std::string& csv_path) {
  return csv_path + ".meta.json";
}

std::string recordingScenario(const std::string& csv_path) {
  const std::string path = recordingMetaPath(csv_path);
  std::error_code ec;
  // Nothing there: a recording without a sidecar (a real device's). Anything else is read, and
  // refused unless it is a regular file of sane size.
  if (!std::filesystem::exists(std::filesystem::symlink_status(path, ec))) return {};
  std::string text;
  try {
    text = readInputFile(path, kMaxSidecarFileBytes, "a recording sidecar (JSON)");
  } catch (const InputFileError& e) {
    throw RecordingMetaError(e.what());
  }
  return parseRecordingScenario(text, path);
}

std::string parseRecordingScenario(const std::string& text, const std::string& path) {
  Json doc;
  try {
    doc = parseJsonInput(text);
  } catch (const JsonInputError& e) {
    throw RecordingMetaError(path + ": " + e.what());
  }
  const MetaReader r(path, doc);
  r.checkKeys({"format", "version", "scenario", "seed", "rate_hz", "duration_s"});
  const Json& format = r.required("format", std::string("\"") + kFormat + "\"");
  if (format != kFormat) {
    r.fail("/format", std::string("expected \"") + kFormat + "\", got " + describe(format));
  }
  const Json& version = r.required("version", std::to_string(kVersion));
  if (!version.is_number_integer() || version.get<long long>() != kVersion) {
    r.fail("/version", "expected " + std::to_string(kVersion) +
                           " (the only version this build reads), got " + describe(version));
  }
  const std::vector<std::string> names = scenarioNames();
  const std::string expectation = "a string naming a scenario (one of " + joined(names) + ")";
  const Json& scenario = r.required("scenario", expectation);
  if (!scenario.is_string() ||
      std::find(names.begin(), names.end(), scenario.get<std::string>()) == names.end()) {
    r.fail("/scenario", "expected " + expectation + ", got " + describe(scenario));
  }
  if (const Json* seed = r.optional("seed"); seed != nullptr && !seed->is_number_unsigned()) {
    r.fail("/seed", "expected a non-negative integer, got " + describe(*seed));
  }
  r.positiveNumber("rate_hz", "Hz");
  r.positiveNumber("duration_s", "s");
  return scenario.get<std::string>();
}

}  // namespace hapticon::core
