// SPDX-License-Identifier: MIT
// Loading and validating device description files (docs/device-description.md): each section
// of the file read into the DeviceModel, with the checks across fields (the delta closes, the
// joint limits are ordered, the inertias are physical).

#include <Eigen/Eigenvalues>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "hapticon/core/model/device_model.hpp"
#include "model/device_model_detail.hpp"

namespace hapticon::core {

namespace detail {
namespace {

// Descriptions are a few kilobytes; anything this large is the wrong file.
constexpr std::uintmax_t kMaxFileBytes = 16u * 1024u * 1024u;
// Lengths beyond this are almost certainly millimetres written as metres.
constexpr double kMaxLength = 10.0;  // [m]

template <std::size_t N>
Eigen::Matrix<double, static_cast<int>(N), 1> toVec(const std::array<double, N>& a) {
  Eigen::Matrix<double, static_cast<int>(N), 1> v;
  for (std::size_t i = 0; i < N; ++i)
    v(static_cast<Eigen::Index>(i)) = a[i];
  return v;
}

template <std::size_t N>
std::array<double, N> toRadians(const std::array<double, N>& a) {
  std::array<double, N> out{};
  for (std::size_t i = 0; i < N; ++i)
    out[i] = core::degToRad(a[i]);
  return out;
}

// Inertia about the centre of mass: symmetric, positive definite, and its principal moments
// obey the triangle inequality (no real body has one moment larger than the other two summed).
void checkInertia(const Reader& reader, const std::string& pointer, const Mat3& inertia) {
  const double scale = inertia.cwiseAbs().maxCoeff();
  for (int i = 0; i < 3; ++i) {
    for (int j = i + 1; j < 3; ++j) {
      if (std::abs(inertia(i, j) - inertia(j, i)) > 1e-9 * scale) {
        reader.fail(pointer, "expected a symmetric matrix [kg·m²], got [" + std::to_string(i) +
                                 "][" + std::to_string(j) + "] = " + formatNumber(inertia(i, j)) +
                                 " but [" + std::to_string(j) + "][" + std::to_string(i) +
                                 "] = " + formatNumber(inertia(j, i)));
      }
    }
  }
  const Eigen::SelfAdjointEigenSolver<Mat3> solver(inertia, Eigen::EigenvaluesOnly);
  const Vec3 moments = solver.eigenvalues();  // ascending
  const std::string list = "(" + formatNumber(moments(0)) + ", " + formatNumber(moments(1)) + ", " +
                           formatNumber(moments(2)) + ")";
  if (!(moments(0) > 0.0)) {
    reader.fail(pointer,
                "expected a positive-definite matrix [kg·m²], got principal moments " + list);
  }
  if (moments(2) > (moments(0) + moments(1)) * (1.0 + 1e-9)) {
    reader.fail(pointer,
                "expected principal moments obeying the triangle inequality (the largest no "
                "larger than the sum of the other two) [kg·m²], got " +
                    list);
  }
}

const std::vector<std::string> kTopKeys{
    "format_version", "name",         "description", "delta",    "wrist",   "inertia",
    "gravity",        "joint_limits", "encoders",    "motors",   "springs", "friction",
    "force_sensor",   "can",          "calibration", "commands", "drives",  "zwidth"};

DeviceModel readModel(const Json& doc, const std::string& origin) {
  const Reader reader(origin);
  const ObjectReader top(reader, doc, "", kTopKeys);

  // The version first: a newer file is reported as such, not as a list of unknown fields.
  const long long version = top.integer("format_version", 1, 1'000'000);
  if (version != kDeviceFormatVersion) {
    reader.fail("/format_version", "expected " + std::to_string(kDeviceFormatVersion) +
                                       " (the only version this build reads), got " +
                                       std::to_string(version));
  }
  top.rejectUnknown();

  DeviceModel m;
  m.source = origin;
  m.name = top.string("name", true);
  if (top.has("description")) m.description = top.string("description", false);

  {
    const ObjectReader d = top.object(
        "delta", {"base_radius", "platform_radius", "upper_arm", "forearm", "arm_azimuth_deg"});
    m.delta.base_radius = d.number("base_radius", positive("m", kMaxLength));
    m.delta.platform_radius = d.number("platform_radius", positive("m", kMaxLength));
    m.delta.upper_arm = d.number("upper_arm", positive("m", kMaxLength));
    m.delta.forearm = d.number("forearm", positive("m", kMaxLength));
    const auto azimuth_deg = d.numbers<3>("arm_azimuth_deg", range(-360.0, 360.0, "deg"));
    for (std::size_t i = 0; i < 3; ++i) {
      for (std::size_t j = 0; j < i; ++j) {
        const double gap = std::remainder(azimuth_deg[i] - azimuth_deg[j], 360.0);
        if (std::abs(gap) < 1.0) {
          reader.fail(d.pointer("arm_azimuth_deg") + "/" + std::to_string(i),
                      "expected an azimuth at least 1 deg away from arm " + std::to_string(j) +
                          "'s (" + formatNumber(azimuth_deg[j]) + " deg), got " +
                          formatNumber(azimuth_deg[i]));
        }
      }
    }
    m.delta.arm_azimuth = toRadians(azimuth_deg);

    // At theta = 0 every elbow is at (R + l) u_i, so the sphere centres E_i - r u_i lie on the
    // circle of radius rho = R + l - r in the base plane; the spheres (radius L) meet on the z
    // axis at z = sqrt(L^2 - rho^2). The delta closes there only if rho > 0 and L > rho.
    const double rho = m.delta.base_radius + m.delta.upper_arm - m.delta.platform_radius;
    if (!(rho > 0.0)) {
      reader.fail(d.pointer("platform_radius"),
                  "expected a platform radius smaller than base_radius + upper_arm = " +
                      formatNumber(m.delta.base_radius + m.delta.upper_arm) + " [m], got " +
                      formatNumber(m.delta.platform_radius));
    }
    if (!(m.delta.forearm > rho)) {
      reader.fail(d.pointer("forearm"),
                  "expected a forearm longer than base_radius + upper_arm - platform_radius = " +
                      formatNumber(rho) +
                      " [m], or the delta cannot close at its home configuration (theta = 0), "
                      "got " +
                      formatNumber(m.delta.forearm));
    }
  }

  {
    const ObjectReader w = top.object("wrist", {"t5", "t6", "th"});
    const NumberSpec offset = range(-kMaxLength, kMaxLength, "m");
    m.wrist.t5 = toVec(w.numbers<3>("t5", offset));
    m.wrist.t6 = toVec(w.numbers<3>("t6", offset));
    m.wrist.th = toVec(w.numbers<3>("th", offset));
  }

  {
    const ObjectReader in =
        top.object("inertia", {"motor_inertia", "upper_arm_mass", "forearm_mass", "platform_mass",
                               "wrist_bodies", "gripper_inertia"});
    m.inertia.motor_inertia = in.number("motor_inertia", nonNegative("kg·m²"));
    m.inertia.upper_arm_mass = in.number("upper_arm_mass", positive("kg"));
    m.inertia.forearm_mass = in.number("forearm_mass", positive("kg"));
    m.inertia.platform_mass = in.number("platform_mass", positive("kg"));
    const ObjectReader bodies = in.object("wrist_bodies", {"link4", "link5", "handle"});
    for (std::size_t i = 0; i < 3; ++i) {
      const ObjectReader b = bodies.object(kWristBodyNames[i], {"mass", "com", "inertia"});
      WristBody& body = m.inertia.wrist[i];
      body.mass = b.number("mass", positive("kg"));
      body.com = toVec(b.numbers<3>("com", range(-kMaxLength, kMaxLength, "m")));
      body.inertia = b.matrix3("inertia", finite("kg·m²"));
      checkInertia(reader, b.pointer("inertia"), body.inertia);
    }
    m.inertia.gripper_inertia = in.number("gripper_inertia", positive("kg·m²"));
  }

  m.gravity.g = toVec(top.numbers<3>("gravity", finite("m/s²")));

  {
    const ObjectReader l = top.object("joint_limits", {"lower_deg", "upper_deg"});
    const auto lower = l.numbers<7>("lower_deg", range(-180.0, 180.0, "deg"));
    const auto upper = l.numbers<7>("upper_deg", range(-180.0, 180.0, "deg"));
    for (std::size_t i = 0; i < 7; ++i) {
      if (!(upper[i] > lower[i])) {
        reader.failExpected(
            l.pointer("upper_deg") + "/" + std::to_string(i),
            "a number greater than the lower limit " + formatNumber(lower[i]) + " [deg]",
            formatNumber(upper[i]));
      }
    }
    m.limits.lower = toVec(toRadians(lower));
    m.limits.upper = toVec(toRadians(upper));
  }

  {
    const ObjectReader e = top.object(
        "encoders", {"accuracy_arcsec", "bits_per_turn", "noise_std", "zero_offset_deg"});
    m.encoders.accuracy_arcsec = e.number("accuracy_arcsec", nonNegative("arcsec", 3600.0));
    m.encoders.bits_per_turn = static_cast<int>(e.integer("bits_per_turn", 8, 32));
    m.encoders.noise_std = e.number("noise_std", nonNegative("rad", kPi));
    // Optional: where each encoder's zero sits (reading = true angle + offset); default 0.
    if (e.has("zero_offset_deg"))
      m.encoders.zero_offset =
          toVec(toRadians(e.numbers<7>("zero_offset_deg", range(-180.0, 180.0, "deg"))));
  }

  {
    const ObjectReader mo = top.object("motors", {"torque_limit"});
    m.motors.torque_limit = toVec(mo.numbers<7>("torque_limit", positive("N·m", 1000.0)));
  }

  {
    const ObjectReader s = top.object("springs", {"enabled", "stiffness", "rest_angle_deg"});
    m.springs.enabled = s.boolean("enabled");
    m.springs.stiffness = s.numbers<3>("stiffness", nonNegative("N·m/rad"));
    m.springs.rest_angle = toRadians(s.numbers<3>("rest_angle_deg", range(-180.0, 180.0, "deg")));
  }

  {
    const ObjectReader f = top.object("friction", {"viscous", "coulomb"});
    m.friction.viscous = toVec(f.numbers<7>("viscous", nonNegative("N·m·s/rad")));
    m.friction.coulomb = toVec(f.numbers<7>("coulomb", nonNegative("N·m")));
  }

  if (top.has("drives")) {
    const ObjectReader dr =
        top.object("drives", {"current_loop_bandwidth_hz", "compute_delay_cycles"});
    if (dr.has("current_loop_bandwidth_hz"))
      m.drives.current_loop_bandwidth_hz =
          dr.number("current_loop_bandwidth_hz", nonNegative("Hz", 1e6));
    if (dr.has("compute_delay_cycles"))
      m.drives.compute_delay_cycles = static_cast<int>(dr.integer("compute_delay_cycles", 0, 4));
  }

  {
    const ObjectReader fs = top.object("force_sensor", {"present"});
    m.has_force_sensor = fs.boolean("present");
  }

  if (top.has("commands")) {
    const ObjectReader c = top.object(
        "commands", {"force_cap_n", "torque_cap_nm", "gripper_cap_n", "gripper_lever_m",
                     "force_rate_n_per_s", "torque_rate_nm_per_s", "timeout_ms", "fade_ms"});
    ExternalCommandLimits& x = m.commands;
    if (c.has("force_cap_n"))
      x.force_cap = toVec(c.numbers<3>("force_cap_n", nonNegative("N", 1000.0)));
    if (c.has("torque_cap_nm"))
      x.torque_cap = toVec(c.numbers<3>("torque_cap_nm", nonNegative("N·m", 100.0)));
    if (c.has("gripper_cap_n")) x.gripper_cap = c.number("gripper_cap_n", nonNegative("N", 1000.0));
    if (c.has("gripper_lever_m"))
      x.gripper_lever = c.number("gripper_lever_m", range(0.001, 0.2, "m"));
    if (c.has("force_rate_n_per_s"))
      x.force_rate = c.number("force_rate_n_per_s", positive("N/s", 1e6));
    if (c.has("torque_rate_nm_per_s"))
      x.torque_rate = c.number("torque_rate_nm_per_s", positive("N·m/s", 1e5));
    if (c.has("timeout_ms")) x.timeout = c.number("timeout_ms", range(1.0, 1000.0, "ms")) * 1e-3;
    if (c.has("fade_ms")) x.fade = c.number("fade_ms", range(0.25, 10.0, "ms")) * 1e-3;
  }

  readZWidth(reader, top, m);

  if (top.has("can")) {
    const Json& can = top.raw("can");
    if (can.is_object()) {
      m.can.json = can.dump();
    } else if (!can.is_null()) {
      reader.failExpected("/can", "an object (the CAN mapping) or null", describe(can));
    }
  }
  if (top.has("calibration")) {
    const Json& cal = top.raw("calibration");
    if (cal.is_object()) {
      m.calibration.json = cal.dump();
    } else if (!cal.is_null()) {
      reader.failExpected("/calibration", "an object (the calibration's provenance) or null",
                          describe(cal));
    }
  }
  return m;
}

}  // namespace
}  // namespace detail

DeviceModel parseDeviceModel(const std::string& json_text, const std::string& origin) {
  const detail::Json doc = detail::parseJson(json_text, origin);
  try {
    return detail::readModel(doc, origin);
  } catch (const nlohmann::json::exception& e) {
    // Every access is type-checked first, so this is a bug; still, name the file.
    throw DeviceModelError(origin, "", std::string("cannot read description: ") + e.what());
  }
}

DeviceModel loadDeviceModel(const std::string& path) {
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (ec || !std::filesystem::exists(status)) {
    throw DeviceModelError(path, "", "cannot open file: no such file");
  }
  if (!std::filesystem::is_regular_file(status)) {
    throw DeviceModelError(path, "", "cannot open file: not a regular file");
  }
  const auto size = std::filesystem::file_size(path, ec);
  if (!ec && size > detail::kMaxFileBytes) {
    throw DeviceModelError(
        path, "", "file too large for a device description (" + std::to_string(size) + " bytes)");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw DeviceModelError(path, "", std::string("cannot open file: ") + std::strerror(errno));
  }
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) {
    throw DeviceModelError(path, "", std::string("cannot read file: ") + std::strerror(errno));
  }
  return parseDeviceModel(text, path);
}

}  // namespace hapticon::core
