// SPDX-License-Identifier: MIT
#pragma once
// Named tuning presets for the estimators: values per estimator and parameter key, loadable from
// and savable to a JSON file. The console's tuning panel loads and saves these; `hapticon-cli
// estimate --preset` applies one. File format (docs/estimators.md, "Presets"):
//   {"format": "hapticon-estimator-preset", "version": 1, "name": "...", "description": "...",
//    "estimators": {"nmkf": {"sigma_q": 3.5e-06, ...}, "ti-kf": {...}}}
// Values are in the parameters' documented units (SI).
//
// Threads: plain data and pure functions; any thread (file I/O: not on the real-time path).

#include <map>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "hapticon/core/model/device_model.hpp"
#include "hapticon/core/estimation/estimator.hpp"

namespace hapticon::core {

struct EstimatorPreset {
  std::string name;
  std::string description;
  // estimator name -> parameter key -> value (the parameter's unit).
  std::map<std::string, std::map<std::string, double>> values;
};

// Built-in presets for a device and sample rate [Hz], in a stable order:
//  "device-default": every estimator's defaults, derived from the device description;
//  "paper": the paper's section 4 (sigma = 0.1 rad, W = 1e-4 N²·m² per step) with tau_ext a
//  random walk (the paper's constant cannot follow its load) for nmkf and ekf, sigma = 0.1 rad
//  for ti-kf and kf-pll.
std::vector<EstimatorPreset> estimatorPresets(const DeviceModel& model, double rate_hz);
std::vector<std::string> estimatorPresetNames();
// A built-in preset by name; throws std::invalid_argument listing the known names.
EstimatorPreset builtinPreset(std::string_view name, const DeviceModel& model, double rate_hz);

// The one tuning rule: the starting tuning for a simulated scenario, used by `benchmark`,
// `estimate` (on a recording that names its scenario), `run` and the console. "paper" for the
// paper scenario, whose Gaussian noise (sigma = 0.1 rad) the device description knows nothing
// of (with the description's encoder-level defaults the estimates follow that noise at tens of
// rad/s and the safety supervisor trips on the velocity at once), and for `noisy` (the same
// noise on operator motion); "" for every other scenario
// and for an unknown one: the estimators' defaults from the description.
std::string tuningForScenario(std::string_view scenario);
// How a report names a starting tuning: the preset's name, or kNoPresetLabel for "" and "none".
inline constexpr const char* kNoPresetLabel = "none: defaults";
std::string tuningLabel(std::string_view preset);
// The paper preset's tau_ext random-walk intensity [N·m/s^0.5] (docs/estimation-results.md).
inline constexpr double kPaperTauExtRw = 1.1;
// Applies the preset's values for estimator.name() (estimators it does not mention are left
// as they are). Throws std::invalid_argument (from setParameter) naming a bad key or value.
void applyPreset(Estimator& estimator, const EstimatorPreset& preset);
// The estimator's current values as a one-estimator preset.
EstimatorPreset presetFromEstimator(const Estimator& estimator, std::string name);

// JSON text of a preset, and back. Parse errors throw PresetError naming origin and field.
std::string presetToJson(const EstimatorPreset& preset);
EstimatorPreset presetFromJson(const std::string& text, const std::string& origin);
void savePreset(const EstimatorPreset& preset, const std::string& path);
EstimatorPreset loadPreset(const std::string& path);

class PresetError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace hapticon::core
