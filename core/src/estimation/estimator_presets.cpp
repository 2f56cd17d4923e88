// SPDX-License-Identifier: MIT
// Built-in estimator presets and their JSON file format.

#include "hapticon/core/estimation/estimator_presets.hpp"

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "hapticon/core/util/input_file.hpp"
#include "hapticon/core/util/json_input.hpp"

namespace hapticon::core {

namespace {
constexpr const char* kFormat = "hapticon-estimator-preset";
constexpr int kVersion = 1;
}  // namespace

std::vector<std::string> estimatorPresetNames() {
  return {"device-default", "paper"};
}

std::vector<EstimatorPreset> estimatorPresets(const DeviceModel& model, double rate_hz) {
  EstimatorPreset dev{"device-default",
                      "defaults derived from the device description (encoder resolution and "
                      "accuracy, torque limits)",
                      {}};
  for (const std::string& name : estimatorNames()) {
    const auto e = makeEstimator(name, model, rate_hz);
    auto& m = dev.values[name];
    for (const ParameterInfo& p : e->parameters())
      m[p.key] = p.default_value;
  }

  // The paper's section 4: R = 0.01 I rad² (sigma = 0.1 rad); W = 1e-4 I N²·m² per step of
  // T = 1 ms through Gamma, i.e. a continuous torque PSD W·T (same velocity covariance per
  // step). The paper models tau_ext as constant; that filter cannot follow eq. (7)'s wrench and
  // runs away on the paper scenario (docs/estimation-results.md, section 1), so tau_ext takes a
  // random walk of kPaperTauExtRw instead, found by truth-tune on a paper recording.
  const double dt = 1.0 / rate_hz;
  EstimatorPreset paper{"paper",
                        "the paper's section 4 tuning: sigma_q = 0.1 rad, W = 1e-4 N²·m² per "
                        "1 ms step; tau_ext a random walk of 1.1 N·m/s^0.5 (the paper's constant "
                        "tau_ext cannot follow its eq. (7) wrench)",
                        {}};
  paper.values["nmkf"] = {{"sigma_q", 0.1},
                          {"torque_noise", std::sqrt(1e-4 * dt)},
                          {"tau_ext_rw", kPaperTauExtRw},
                          {"filtered_positions", 0.0},
                          {"coriolis", 1.0}};
  paper.values["ekf"] = {{"sigma_q", 0.1},
                         {"torque_noise", std::sqrt(1e-4 * dt)},
                         {"tau_ext_rw", kPaperTauExtRw},
                         {"coriolis", 1.0}};
  paper.values["ti-kf"] = {{"sigma_q", 0.1}};
  paper.values["kf-pll"] = {{"sigma_q", 0.1}};
  return {dev, paper};
}

EstimatorPreset builtinPreset(std::string_view name, const DeviceModel& model, double rate_hz) {
  for (EstimatorPreset& p : estimatorPresets(model, rate_hz)) {
    if (p.name == name) return p;
  }
  std::string known;
  for (const std::string& n : estimatorPresetNames())
    known += (known.empty() ? "" : ", ") + n;
  throw std::invalid_argument("unknown preset '" + std::string(name) + "' (known: " + known + ")");
}

void applyPreset(Estimator& estimator, const EstimatorPreset& preset) {
  const auto it = preset.values.find(std::string(estimator.name()));
  if (it == preset.values.end()) return;
  for (const auto& [key, value] : it->second)
    estimator.setParameter(key, value);
}

EstimatorPreset presetFromEstimator(const Estimator& estimator, std::string name) {
  EstimatorPreset p;
  p.name = std::move(name);
  auto& m = p.values[std::string(estimator.name())];
  for (const ParameterInfo& info : estimator.parameters())
    m[info.key] = estimator.parameter(info.key);
  return p;
}

std::string presetToJson(const EstimatorPreset& preset) {
  nlohmann::json j;
  j["format"] = kFormat;
  j["version"] = kVersion;
  j["name"] = preset.name;
  j["description"] = preset.description;
  nlohmann::json est = nlohmann::json::object();
  for (const auto& [name, values] : preset.values) {
    nlohmann::json v = nlohmann::json::object();
    for (const auto& [key, value] : values)
      v[key] = value;
    est[name] = v;
  }
  j["estimators"] = est;
  return j.dump(2) + "\n";
}

EstimatorPreset presetFromJson(const std::string& text, const std::string& origin) {
  nlohmann::json j;
  try {
    j = parseJsonInput(text);
  } catch (const JsonInputError& e) {
    throw PresetError(origin + ": " + e.what());
  }
  auto fail = [&](const std::string& field, const std::string& what) -> PresetError {
    return PresetError(origin + ": " + field + ": " + what);
  };
  if (!j.is_object()) throw fail("/", "expected a JSON object");
  if (!j.contains("format") || j["format"] != kFormat) {
    throw fail("/format", std::string("expected \"") + kFormat + "\"");
  }
  if (!j.contains("version") || !j["version"].is_number_integer() || j["version"] != kVersion) {
    throw fail("/version", "expected " + std::to_string(kVersion));
  }
  EstimatorPreset p;
  if (j.contains("name")) {
    if (!j["name"].is_string()) throw fail("/name", "expected a string");
    p.name = j["name"].get<std::string>();
  }
  if (j.contains("description")) {
    if (!j["description"].is_string()) throw fail("/description", "expected a string");
    p.description = j["description"].get<std::string>();
  }
  if (!j.contains("estimators") || !j["estimators"].is_object()) {
    throw fail("/estimators", "expected an object of estimator name -> {key: value}");
  }
  for (const auto& [name, values] : j["estimators"].items()) {
    if (!values.is_object()) throw fail("/estimators/" + name, "expected an object {key: value}");
    auto& m = p.values[name];
    for (const auto& [key, v] : values.items()) {
      if (!v.is_number() || !std::isfinite(v.get<double>())) {
        throw fail("/estimators/" + name + "/" + key, "expected a finite number");
      }
      m[key] = v.get<double>();
    }
  }
  return p;
}

void savePreset(const EstimatorPreset& preset, const std::string& path) {
  std::ofstream f(path);
  if (!f) throw PresetError(path + ": cannot open for writing");
  f << presetToJson(preset);
  if (!f) throw PresetError(path + ": write failed");
}

EstimatorPreset loadPreset(const std::string& path) {
  std::string text;
  try {
    text = readInputFile(path, kMaxJsonFileBytes, "a preset file (JSON)");
  } catch (const InputFileError& e) {
    throw PresetError(e.what());
  }
  return presetFromJson(text, path);
}

std::string tuningForScenario(std::string_view scenario) {
  // `noisy` has the paper's 0.1 rad noise on operator motion: the same start, for the same
  // reason (the self-tuning's first values from the data come at 3 s, after the supervisor).
  return scenario == "paper" || scenario == "noisy" ? std::string("paper") : std::string();
}

std::string tuningLabel(std::string_view preset) {
  return preset.empty() || preset == "none" ? std::string(kNoPresetLabel) : std::string(preset);
}

}  // namespace hapticon::core
