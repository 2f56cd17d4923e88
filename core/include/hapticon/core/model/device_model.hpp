// SPDX-License-Identifier: MIT
#pragma once
// DeviceModel: the immutable description of one haptic device, loaded from a JSON description
// file (resources/devices/reference.json is the reference device of docs/device-model.md).
// Algorithms take `const DeviceModel&` plus a per-thread workspace; nothing here changes after
// loading, so one model may be shared by any number of threads.

#include <array>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "hapticon/core/haptics/zwidth_boundary.hpp"
#include "hapticon/core/model/types.hpp"

namespace hapticon::core {

inline constexpr double kPi = 3.14159265358979323846;
// The one degree/radian conversion: description files give angles in degrees ("..._deg" keys).
constexpr double degToRad(double deg) {
  return deg * (kPi / 180.0);
}
constexpr double radToDeg(double rad) {
  return rad * (180.0 / kPi);
}

// Current (and only) version of the description file format; "format_version" in the file.
inline constexpr int kDeviceFormatVersion = 1;

// Every default below is the reference device of docs/device-model.md, so a default-constructed
// DeviceModel equals the shipped reference.json (tests check that they agree).

// Delta geometry [m]: base radius R, platform radius r, upper arm l, forearm L.
struct DeltaGeometry {
  double base_radius = 0.105;
  double platform_radius = 0.0545;
  double upper_arm = 0.100;
  double forearm = 0.200;
  std::array<double, 3> arm_azimuth{0.0, degToRad(120), degToRad(240)};  // phi_i [rad]
};

// Wrist offsets [m]: t5 in link-4 frame, t6 in link-5 frame, handle point t_h in link-6 frame.
struct WristGeometry {
  Vec3 t5{0.0, -0.1, 0.1165};
  Vec3 t6{-0.1, 0.142, 0.0};
  Vec3 th{0.1, 0.0, 0.0};
};

// A rigid body of the wrist: mass [kg], centre of mass in its own frame [m], inertia about the
// centre of mass in its own frame [kg·m²].
struct WristBody {
  double mass = 0.015;
  Vec3 com = Vec3::Zero();
  Mat3 inertia = Mat3::Identity() * 1e-3;
};

struct Inertia {
  double motor_inertia = 1e-5;   // rotor inertia J_m added to each diagonal entry of B [kg·m²]
  double upper_arm_mass = 0.05;  // m1, uniform rod A_i→E_i [kg]
  double forearm_mass = 0.05;    // m2, equivalent rod E_i→C_i [kg]
  double platform_mass = 0.1;    // m_p at p [kg]
  // Link 4, link 5, handle (link 6); centres of mass at t5/2, t6/2, t_h/2.
  std::array<WristBody, 3> wrist{
      WristBody{0.015, Vec3(0.0, -0.05, 0.05825), Mat3::Identity() * 1e-3},
      WristBody{0.015, Vec3(-0.05, 0.071, 0.0), Mat3::Identity() * 1e-3},
      WristBody{0.015, Vec3(0.05, 0.0, 0.0), Mat3::Identity() * 1e-3}};
  // Gripper (joint 7) about its own axis, motor included; outside the 6-joint model [kg·m²].
  double gripper_inertia = 2e-5;
};

// Gravity vector in the base frame [m/s²]; the reference device has g = -9.81·x.
struct Gravity {
  Vec3 g{-9.81, 0.0, 0.0};
};

// Joint limits of joints 1-7 [rad] (file: degrees). Defaults: the reference device.
struct JointLimits {
  Vec7 lower = (Vec7() << degToRad(-45), degToRad(-45), degToRad(-45), degToRad(-90), degToRad(-90),
                degToRad(-90), 0.0)
                   .finished();  // [rad]
  Vec7 upper = (Vec7() << degToRad(90), degToRad(90), degToRad(90), degToRad(90), degToRad(90),
                degToRad(90), degToRad(30))
                   .finished();  // [rad]
};

struct Encoders {
  double accuracy_arcsec = 150.0;  // bounded accuracy error, ± [arcsec]
  int bits_per_turn = 19;          // resolution
  double noise_std = 0.0;          // additive Gaussian noise [rad]
  // Each joint's reading is its true angle plus this offset (where the encoder's zero was
  // mounted); the engine subtracts it from every reading [rad] (file: zero_offset_deg).
  Vec7 zero_offset = Vec7::Zero();
};

struct Motors {
  Vec7 torque_limit = (Vec7() << 2.0, 2.0, 2.0, 0.3, 0.3, 0.3, 0.15).finished();  // per joint [N·m]
};

// Torsion springs on joints 1-3: tau_s,i = -stiffness_i (theta_i - rest_i).
struct Springs {
  bool enabled = false;
  std::array<double, 3> stiffness{0.0, 0.0, 0.0};   // [N·m/rad]
  std::array<double, 3> rest_angle{0.0, 0.0, 0.0};  // theta_0,i [rad]
};

// Optional friction of the simulated plant (unknown to the filters).
struct Friction {
  Vec7 viscous = Vec7::Zero();  // [N·m·s/rad]
  Vec7 coulomb = Vec7::Zero();  // [N·m]
};

// The drives between the torque command and the joint (docs/device-description.md, "drives"):
// the current loop as a first-order lag of bandwidth f_c (0: ideal, the torque is applied as
// commanded) and whole control cycles between a sample and the torque computed from it reaching
// the motors (0: read, compute and write within one cycle, as the simulated device does). The
// simulated plant and the Z-width bench apply them (PlantOptions::drives). Optional in the file.
struct Drives {
  double current_loop_bandwidth_hz = 0.0;  // [Hz], 0: ideal
  int compute_delay_cycles = 0;            // 0..4
};

// CAN mapping: filled by the CANopen issue. Kept as a raw JSON text until then, so that a
// description carrying one still loads.
struct CanMapping {
  std::string json;  // empty = none
};

// Provenance of a calibrated description ("calibration" section: time, steps, poses, residuals,
// standard deviations, the nominal file), kept as raw JSON text; empty: not calibrated.
struct CalibrationInfo {
  std::string json;
};

// Forces commanded from outside (docs/streams.md, "Commands in"): the engine caps each axis of an
// external wrench, limits its rate of change, and fades a command older than the timeout to zero.
// Optional in the file ("commands"); these defaults apply when it is absent.
struct ExternalCommandLimits {
  Vec3 force_cap = Vec3::Constant(10.0);  // |f_i| per base axis [N]
  Vec3 torque_cap = Vec3::Constant(0.3);  // |n_i| per base axis [N·m]
  double gripper_cap = 3.0;               // |F| of the gripper force at the finger pad [N]
  // From the gripper's axis (joint 7) to its finger pad [m]: a gripper force F is rendered as
  // tau_7 = F * gripper_lever. The default is a nominal value for a sigma.7-class gripper.
  double gripper_lever = 0.03;
  double force_rate = 2000.0;  // per force axis, also the gripper force's [N/s]
  double torque_rate = 60.0;   // per torque axis [N·m/s]
  double timeout = 0.020;      // a command older than this starts fading [s]
  double fade = 0.010;         // linear fade to zero over this long [s]
};

struct DeviceModel {
  std::string name;
  std::string description;  // free text, optional in the file
  std::string source;       // file it was loaded from (empty for built-in)
  DeltaGeometry delta;
  WristGeometry wrist;
  Inertia inertia;
  Gravity gravity;
  JointLimits limits;
  Encoders encoders;
  Motors motors;
  Springs springs;
  Friction friction;
  Drives drives;
  CanMapping can;
  CalibrationInfo calibration;
  ExternalCommandLimits commands;
  // The unit's measured Z-width ("zwidth" section, written by `hapticon-cli zwidth`); empty: not
  // measured, and renderings use the conservative default (zwidth_boundary.hpp).
  ZWidthBoundary zwidth;
  bool has_force_sensor = false;

  // Unit vector u_i = (cos phi_i, sin phi_i, 0) of arm i, i in {0, 1, 2}; base frame.
  Vec3 armDirection(int i) const;
};

// Error while loading or validating a description: names the file, the field (JSON pointer,
// e.g. "/delta/forearm") and what was expected. what() reads
//   "reference.json: /delta/forearm: expected a positive number [m], got -0.2"
// field() is empty for errors about the file as a whole (cannot open it, malformed JSON: then
// the message starts with "line L, column C").
class DeviceModelError : public std::runtime_error {
 public:
  DeviceModelError(std::string file, std::string field, std::string message);
  const std::string& file() const { return file_; }
  const std::string& field() const { return field_; }

 private:
  std::string file_;
  std::string field_;
};

// The file format is documented in docs/device-description.md.
// Loads and validates a description file. Throws DeviceModelError.
DeviceModel loadDeviceModel(const std::string& path);
// Parses and validates a description from JSON text; `origin` names it in errors.
DeviceModel parseDeviceModel(const std::string& json_text, const std::string& origin);
// Serialises a model back to JSON text (round-trips through parseDeviceModel).
std::string deviceModelToJson(const DeviceModel& model);

// Path of the shipped reference description (resources/devices/reference.json): the
// HAPTICON_RESOURCE_DIR environment variable, else next to the executable's share dir, else the
// source tree.
std::string referenceDevicePath();
// The reference device, loaded from referenceDevicePath().
DeviceModel referenceDevice();

}  // namespace hapticon::core
