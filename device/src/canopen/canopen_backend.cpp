// SPDX-License-Identifier: MIT
// The "canopen" entry of the core backend registry and the CAN mapping file loader.

#include <nlohmann/json.hpp>
#include <stdexcept>

#include "hapticon/core/util/input_file.hpp"
#include "hapticon/core/util/json_input.hpp"
#include "hapticon/device/canopen/canopen_device.hpp"

namespace hapticon::device {

CanopenMapping loadCanMappingFile(const std::string& path) {
  std::string text;
  nlohmann::json doc;
  try {
    text =
        core::readInputFile(path, core::kMaxJsonFileBytes, "a CAN mapping or description (JSON)");
    doc = core::parseJsonInput(text);
  } catch (const core::InputFileError& e) {
    throw core::DeviceModelError(path, "", e.message());
  } catch (const core::JsonInputError& e) {
    throw core::DeviceModelError(path, "", e.what());
  }
  if (doc.is_object() && doc.contains("format_version")) {
    const core::DeviceModel m = core::parseDeviceModel(text, path);
    return canMappingOf(m);
  }
  // The depth is bounded by the parse above, so the dump cannot run out of stack.
  if (doc.is_object() && doc.contains("can")) return parseCanMapping(doc["can"].dump(), path);
  return parseCanMapping(text, path);
}

void registerCanopenBackend() {
  core::registerDeviceBackend("canopen", [](const core::DeviceModel& model,
                                            const core::DeviceBackendConfig& config) {
    CanopenOptions o;
    o.rate_hz = config.rate_hz;
    std::string mapping_file;
    std::string mapping_json;
    for (const auto& [key, value] : config.options) {
      if (key == "can") {
        std::size_t start = 0;
        while (start <= value.size()) {
          std::size_t end = value.find(',', start);
          if (end == std::string::npos) end = value.size();
          if (end > start) o.endpoints.push_back(value.substr(start, end - start));
          start = end + 1;
        }
      } else if (key == "mapping") {
        mapping_file = value;
      } else if (key == "mapping_json") {
        mapping_json = value;
      } else if (key == "lockstep") {
        if (value != "0" && value != "1") {
          throw std::invalid_argument("canopen: option lockstep='" + value + "' (expected 0 or 1)");
        }
        o.lockstep = value == "1";
      } else if (key == "max_missed") {
        try {
          std::size_t used = 0;
          const int v = std::stoi(value, &used);
          if (used != value.size() || v < 0 || v > 1000) throw std::invalid_argument("range");
          o.max_missed = v;
        } catch (const std::exception&) {
          throw std::invalid_argument("canopen: option max_missed='" + value +
                                      "' is not a whole number from 0 to 1000");
        }
      } else if (key == "tpdo_wait_ms" || key == "load_limit_percent") {
        double v = 0.0;
        try {
          std::size_t used = 0;
          v = std::stod(value, &used);
          if (used != value.size() || !(v > 0.0)) throw std::invalid_argument("range");
        } catch (const std::exception&) {
          throw std::invalid_argument("canopen: option " + key + "='" + value +
                                      "' is not a positive number");
        }
        if (key == "tpdo_wait_ms") {
          o.tpdo_wait_s = 1e-3 * v;
        } else {
          o.load_limit = v / 100.0;
        }
      } else {
        throw std::invalid_argument("canopen: unknown option '" + key +
                                    "' (known: can, mapping, mapping_json, lockstep, "
                                    "tpdo_wait_ms, load_limit_percent, max_missed)");
      }
    }
    if (!mapping_file.empty() && !mapping_json.empty()) {
      throw std::invalid_argument("canopen: give either option mapping or mapping_json, not both");
    }
    CanopenMapping mapping;
    try {
      if (!mapping_json.empty()) {
        mapping = parseCanMapping(mapping_json, "option mapping_json");
      } else {
        mapping = mapping_file.empty() ? canMappingOf(model) : loadCanMappingFile(mapping_file);
      }
    } catch (const core::DeviceModelError& e) {
      throw std::invalid_argument(std::string("canopen: ") + e.what());
    }
    if (o.load_limit > 0.0) mapping.load_limit = o.load_limit;
    const std::string load = checkBusLoad(mapping, o.rate_hz);
    if (!load.empty()) throw std::invalid_argument("canopen: " + load);
    return std::make_unique<CanopenDevice>(model, std::move(mapping), std::move(o));
  });
}

}  // namespace hapticon::device
