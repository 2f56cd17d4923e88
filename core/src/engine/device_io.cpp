// SPDX-License-Identifier: MIT
#include "hapticon/core/engine/device_io.hpp"

#include <mutex>
#include <stdexcept>
#include <utility>

namespace hapticon::core {

std::string_view toString(IoStatus s) {
  switch (s) {
    case IoStatus::Ok:
      return "ok";
    case IoStatus::NoData:
      return "no_data";
    case IoStatus::NotReady:
      return "not_ready";
    case IoStatus::InvalidArgument:
      return "invalid_argument";
    case IoStatus::Failed:
      return "failed";
  }
  return "unknown";
}

namespace {

struct Registry {
  std::mutex mutex;
  std::map<std::string, DeviceBackendFactory> factories;
};

Registry& registry() {
  static Registry r;
  return r;
}

}  // namespace

void registerDeviceBackend(const std::string& name, DeviceBackendFactory factory) {
  if (name.empty() || !factory) {
    throw std::invalid_argument("registerDeviceBackend: expected a non-empty name and a creator");
  }
  Registry& r = registry();
  std::lock_guard lock(r.mutex);
  r.factories[name] = std::move(factory);
}

std::vector<std::string> deviceBackendNames() {
  Registry& r = registry();
  std::lock_guard lock(r.mutex);
  std::vector<std::string> names;
  names.reserve(r.factories.size());
  for (const auto& [name, factory] : r.factories)
    names.push_back(name);
  return names;
}

std::unique_ptr<DeviceIo> makeDeviceBackend(std::string_view name, const DeviceModel& model,
                                            const DeviceBackendConfig& config) {
  DeviceBackendFactory factory;
  {
    Registry& r = registry();
    std::lock_guard lock(r.mutex);
    const auto it = r.factories.find(std::string(name));
    if (it != r.factories.end()) factory = it->second;
  }
  if (!factory) {
    std::string known;
    for (const std::string& n : deviceBackendNames())
      known += (known.empty() ? "" : ", ") + n;
    throw std::invalid_argument("unknown device backend '" + std::string(name) +
                                "' (known: " + (known.empty() ? "none registered" : known) + ")");
  }
  return factory(model, config);
}

}  // namespace hapticon::core
