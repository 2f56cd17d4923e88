// SPDX-License-Identifier: MIT
#include "hapticon/core/recording/recording_meta.hpp"

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

namespace hapticon::core {

std::string recordingMetaPath(const std::string& csv_path) {
  return csv_path + ".meta.json";
}

std::string recordingScenario(const std::string& csv_path) {
  const std::string path = recordingMetaPath(csv_path);
  if (!std::filesystem::exists(path)) return {};
  std::ifstream f(path);
  if (!f) throw RecordingMetaError(path + ": cannot open for reading");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(f);
  } catch (const nlohmann::json::parse_error& e) {
    throw RecordingMetaError(path + ": malformed JSON: " + e.what());
  }
  if (!j.is_object() || j.value("format", std::string()) != "hapticon-recording-meta") {
    throw RecordingMetaError(path + ": /format: expected \"hapticon-recording-meta\"");
  }
  if (!j.contains("scenario") || !j["scenario"].is_string()) {
    throw RecordingMetaError(path + ": /scenario: expected a string");
  }
  return j["scenario"].get<std::string>();
}

}  // namespace hapticon::core
