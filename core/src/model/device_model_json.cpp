// SPDX-License-Identifier: MIT
// Writing a DeviceModel as a device description file (docs/device-description.md), such that
// reading it back gives the same model to the bit.

#include <cmath>
#include <cstdlib>
#include <sstream>

#include "hapticon/core/model/device_model.hpp"
#include "model/device_model_detail.hpp"

namespace hapticon::core {

namespace {

using detail::Json;
using detail::kInf;

// Degrees for the file such that reading them back gives exactly `rad`; a short decimal when one
// does (so 90 deg is written as 90.0, not 89.99999999999999).
double degreesForFile(double rad) {
  const double deg = radToDeg(rad);
  for (int digits = 6; digits <= 17; ++digits) {
    std::ostringstream s;
    s.precision(digits);
    s << deg;
    const double candidate = std::strtod(s.str().c_str(), nullptr);
    if (core::degToRad(candidate) == rad) return candidate;
  }
  double up = deg;
  double down = deg;
  for (int k = 0; k < 8; ++k) {
    up = std::nextafter(up, kInf);
    if (core::degToRad(up) == rad) return up;
    down = std::nextafter(down, -kInf);
    if (core::degToRad(down) == rad) return down;
  }
  return deg;
}

Json toJson(const Vec3& v) {
  return Json::array({v(0), v(1), v(2)});
}
Json toJson(const Vec7& v) {
  Json a = Json::array();
  for (int i = 0; i < 7; ++i)
    a.push_back(v(i));
  return a;
}
template <std::size_t N>
Json toJson(const std::array<double, N>& v) {
  Json a = Json::array();
  for (double x : v)
    a.push_back(x);
  return a;
}
template <typename Vector>
Json degreesToJson(const Vector& rad) {
  Json a = Json::array();
  for (auto x : rad)
    a.push_back(degreesForFile(x));
  return a;
}
Json toJson(const Mat3& m) {
  Json a = Json::array();
  for (int i = 0; i < 3; ++i)
    a.push_back(Json::array({m(i, 0), m(i, 1), m(i, 2)}));
  return a;
}

}  // namespace

std::string deviceModelToJson(const DeviceModel& model) {
  Json doc;
  doc["format_version"] = kDeviceFormatVersion;
  doc["name"] = model.name;
  if (!model.description.empty()) doc["description"] = model.description;

  doc["delta"] = {{"base_radius", model.delta.base_radius},
                  {"platform_radius", model.delta.platform_radius},
                  {"upper_arm", model.delta.upper_arm},
                  {"forearm", model.delta.forearm},
                  {"arm_azimuth_deg", degreesToJson(model.delta.arm_azimuth)}};
  doc["wrist"] = {{"t5", toJson(model.wrist.t5)},
                  {"t6", toJson(model.wrist.t6)},
                  {"th", toJson(model.wrist.th)}};

  Json bodies = Json::object();
  for (std::size_t i = 0; i < 3; ++i) {
    const WristBody& b = model.inertia.wrist[i];
    bodies[detail::kWristBodyNames[i]] = {
        {"mass", b.mass}, {"com", toJson(b.com)}, {"inertia", toJson(b.inertia)}};
  }
  doc["inertia"] = {{"motor_inertia", model.inertia.motor_inertia},
                    {"upper_arm_mass", model.inertia.upper_arm_mass},
                    {"forearm_mass", model.inertia.forearm_mass},
                    {"platform_mass", model.inertia.platform_mass},
                    {"wrist_bodies", bodies},
                    {"gripper_inertia", model.inertia.gripper_inertia}};
  doc["gravity"] = toJson(model.gravity.g);
  doc["joint_limits"] = {{"lower_deg", degreesToJson(model.limits.lower)},
                         {"upper_deg", degreesToJson(model.limits.upper)}};
  doc["encoders"] = {{"accuracy_arcsec", model.encoders.accuracy_arcsec},
                     {"bits_per_turn", model.encoders.bits_per_turn},
                     {"noise_std", model.encoders.noise_std}};
  if (!model.encoders.zero_offset.isZero(0.0))
    doc["encoders"]["zero_offset_deg"] = degreesToJson(model.encoders.zero_offset);
  doc["motors"] = {{"torque_limit", toJson(model.motors.torque_limit)}};
  doc["springs"] = {{"enabled", model.springs.enabled},
                    {"stiffness", toJson(model.springs.stiffness)},
                    {"rest_angle_deg", degreesToJson(model.springs.rest_angle)}};
  doc["friction"] = {{"viscous", toJson(model.friction.viscous)},
                     {"coulomb", toJson(model.friction.coulomb)}};
  if (model.drives.current_loop_bandwidth_hz != 0.0 || model.drives.compute_delay_cycles != 0) {
    doc["drives"] = {{"current_loop_bandwidth_hz", model.drives.current_loop_bandwidth_hz},
                     {"compute_delay_cycles", model.drives.compute_delay_cycles}};
  }
  doc["force_sensor"] = {{"present", model.has_force_sensor}};
  const ExternalCommandLimits d{};
  const ExternalCommandLimits& m = model.commands;
  if (m.force_cap != d.force_cap || m.torque_cap != d.torque_cap ||
      m.gripper_cap != d.gripper_cap || m.gripper_lever != d.gripper_lever ||
      m.force_rate != d.force_rate || m.torque_rate != d.torque_rate || m.timeout != d.timeout ||
      m.fade != d.fade) {
    const ExternalCommandLimits& c = model.commands;
    doc["commands"] = {
        {"force_cap_n", toJson(c.force_cap)}, {"torque_cap_nm", toJson(c.torque_cap)},
        {"gripper_cap_n", c.gripper_cap},     {"gripper_lever_m", c.gripper_lever},
        {"force_rate_n_per_s", c.force_rate}, {"torque_rate_nm_per_s", c.torque_rate},
        {"timeout_ms", c.timeout * 1e3},      {"fade_ms", c.fade * 1e3}};
  }
  if (!model.zwidth.empty()) doc["zwidth"] = detail::zwidthToJson(model.zwidth);
  if (model.can.json.empty()) {
    doc["can"] = nullptr;
  } else {
    try {
      doc["can"] = Json::parse(model.can.json);
    } catch (const nlohmann::json::exception& e) {
      throw DeviceModelError(model.source.empty() ? model.name : model.source, "/can",
                             std::string("expected the CAN mapping as JSON text: ") + e.what());
    }
  }
  if (!model.calibration.json.empty()) {
    try {
      doc["calibration"] = Json::parse(model.calibration.json);
    } catch (const nlohmann::json::exception& e) {
      throw DeviceModelError(
          model.source.empty() ? model.name : model.source, "/calibration",
          std::string("expected the calibration section as JSON text: ") + e.what());
    }
  }
  return doc.dump(2) + "\n";
}

}  // namespace hapticon::core
