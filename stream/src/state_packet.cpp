// SPDX-License-Identifier: MIT
#include "hapticon/stream/state_packet.hpp"

#include <time.h>

#include <Eigen/Geometry>

namespace hapticon::stream {

namespace {

template <std::size_t N, typename Derived>
void copy(std::array<double, N>& to, const Eigen::MatrixBase<Derived>& from) {
  for (std::size_t i = 0; i < N; ++i)
    to[i] = from(static_cast<Eigen::Index>(i));
}

}  // namespace

void makeStatePacket(const core::TelemetrySample& s, std::uint64_t seq, StatePacket& out) {
  out.seq = seq;
  out.cycle = s.cycle;
  out.t = s.t;
  out.t_mono = s.t_mono;
  out.state = static_cast<std::uint8_t>(s.state);
  out.fault = static_cast<std::uint8_t>(s.fault);

  const bool applied =
      s.force_enabled && s.state == core::DeviceState::Enabled && !s.program_active;
  std::uint16_t f = 0;
  if (s.primary.valid) f |= kFlagEstimateValid;
  if (s.handle_valid) f |= kFlagHandleValid;
  if (s.measurement_usable) f |= kFlagMeasurementUsable;
  if (s.force_enabled) f |= kFlagForceEnabled;
  if (applied) f |= kFlagWrenchApplied;
  if (s.wall_contact) f |= kFlagWallContact;
  if (s.program_active) f |= kFlagProgramActive;
  if (s.deadline_missed) f |= kFlagDeadlineMissed;
  if (s.saturated_mask != 0) f |= kFlagSaturated;
  out.flags = f;

  copy(out.q, s.primary.q);
  copy(out.qd, s.primary.qd);
  copy(out.qdd, s.primary.qdd);
  copy(out.position, s.handle_position);
  // Eigen stores a quaternion's coefficients as x, y, z, w: the packet's order.
  Eigen::Quaterniond quat(s.handle_rotation);
  quat.normalize();
  if (quat.w() < 0.0) quat.coeffs() = -quat.coeffs();
  copy(out.quaternion, quat.coeffs());
  copy(out.velocity, s.handle_twist.head<3>());
  copy(out.angular_velocity, s.handle_twist.tail<3>());
  copy(out.acceleration, s.handle_accel.head<3>());
  out.gripper_angle = s.primary.q(core::kAllJoints - 1);
  out.gripper_rate = s.primary.qd(core::kAllJoints - 1);
  const auto passivity = [](const core::PassivityTelemetry& t, PassivityPacket& o) {
    o.observing = t.observing;
    o.enabled = t.enabled;
    o.active = t.active;
    o.energy = t.energy_total;
    copy(o.energy_axes, t.energy);
    o.dissipated = t.dissipated_total;
    o.power = t.power;
    copy(o.damping, t.damping);
  };
  passivity(s.passivity_environment, out.passivity_environment);
  passivity(s.passivity_external, out.passivity_external);
  if (applied) {
    core::Vec6 w = s.env_wrench + s.external.applied;
    if (s.external.active) w.head<3>() += s.passivity_external.correction;
    copy(out.wrench_applied, w);
  } else {
    out.wrench_applied.fill(0.0);
  }
}

double monotonicSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

std::string_view toString(DecodeError e) {
  switch (e) {
    case DecodeError::None:
      return "none";
    case DecodeError::Truncated:
      return "truncated";
    case DecodeError::Oversized:
      return "oversized";
    case DecodeError::BadMagic:
      return "bad_magic";
    case DecodeError::WrongVersion:
      return "wrong_version";
    case DecodeError::BadSize:
      return "bad_size";
    case DecodeError::NotJson:
      return "not_json";
    case DecodeError::MissingField:
      return "missing_field";
    case DecodeError::WrongType:
      return "wrong_type";
    case DecodeError::WrongLength:
      return "wrong_length";
    case DecodeError::BadValue:
      return "bad_value";
  }
  return "unknown";
}

}  // namespace hapticon::stream
