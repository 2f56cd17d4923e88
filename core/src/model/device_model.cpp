// SPDX-License-Identifier: MIT
// DeviceModel's own quantities, its error type and where the reference description is found.
// Reading a description is in device_model_load.cpp (with device_model_reader.cpp), writing
// one in device_model_json.cpp.

#include "hapticon/core/model/device_model.hpp"

#include <unistd.h>

#include <cassert>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <vector>

namespace hapticon::core {

namespace {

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
