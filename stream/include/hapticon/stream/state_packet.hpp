// SPDX-License-Identifier: MIT
#pragma once
// The state packet: what a stream sends per control cycle, built from one TelemetrySample, and
// its two encodings (docs/streams.md specifies both byte by byte):
//   - JSON: one object per datagram, {"t", "seq", "state", "valid", "q", "qd", "qdd", "handle":
//     {"position", "quaternion", "velocity", "angular_velocity", "acceleration"}, "gripper":
//     {"angle", "rate"}, "wrench_applied", "passivity": {"environment", "external"}, "cycle",
//     "t_mono", "fault", "flags", "version"},
//     numbers in the shortest form that reads back to the same double, a non-finite one as null;
//   - binary: kBinaryPacketSize bytes, little-endian, magic "HPTS", version, size, then fixed
//     fields at fixed offsets (kBinaryOffset* below).
// SI units, base frame. q, qd, qdd: the primary estimate [rad, rad/s, rad/s²]; handle: its
// kinematics in the same cycle; quaternion [x, y, z, w] (w >= 0).
//
// Decoding never trusts its input: every malformed datagram is rejected with a DecodeError and
// a detail naming the field or offset, and never reads out of bounds.
//
// Threads: plain functions and values, any thread. The encoders allocate nothing.

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

#include "hapticon/core/engine/telemetry.hpp"

namespace hapticon::stream {

inline constexpr std::uint16_t kStatePacketVersion = 1;
inline constexpr std::array<std::uint8_t, 4> kBinaryMagic{'H', 'P', 'T', 'S'};
inline constexpr std::size_t kBinaryPacketSize = 408;
// The longest JSON packet the decoder accepts [bytes]; the encoder writes at most about 2.2 kB
// (tests/stream: the longest numbers in every field).
inline constexpr std::size_t kMaxJsonPacketSize = 4096;
// Room for one encoded JSON packet (kMaxJsonPacketSize).
using JsonBuffer = std::array<char, kMaxJsonPacketSize>;
using BinaryBuffer = std::array<std::uint8_t, kBinaryPacketSize>;

// Byte offsets of the binary packet (version 1). Integers unsigned, doubles IEEE 754 binary64.
inline constexpr std::size_t kBinaryOffsetMagic = 0;              // 4 bytes "HPTS"
inline constexpr std::size_t kBinaryOffsetVersion = 4;            // u16
inline constexpr std::size_t kBinaryOffsetSize = 6;               // u16, = kBinaryPacketSize
inline constexpr std::size_t kBinaryOffsetSeq = 8;                // u64
inline constexpr std::size_t kBinaryOffsetCycle = 16;             // u64
inline constexpr std::size_t kBinaryOffsetT = 24;                 // f64 [s]
inline constexpr std::size_t kBinaryOffsetTMono = 32;             // f64 [s]
inline constexpr std::size_t kBinaryOffsetState = 40;             // u8
inline constexpr std::size_t kBinaryOffsetFault = 41;             // u8
inline constexpr std::size_t kBinaryOffsetFlags = 42;             // u16
inline constexpr std::size_t kBinaryOffsetReserved = 44;          // u32, 0
inline constexpr std::size_t kBinaryOffsetQ = 48;                 // f64[7]
inline constexpr std::size_t kBinaryOffsetQd = 104;               // f64[7]
inline constexpr std::size_t kBinaryOffsetQdd = 160;              // f64[7]
inline constexpr std::size_t kBinaryOffsetPosition = 216;         // f64[3]
inline constexpr std::size_t kBinaryOffsetQuaternion = 240;       // f64[4] x, y, z, w
inline constexpr std::size_t kBinaryOffsetVelocity = 272;         // f64[3]
inline constexpr std::size_t kBinaryOffsetAngularVelocity = 296;  // f64[3]
inline constexpr std::size_t kBinaryOffsetAcceleration = 320;     // f64[3]
inline constexpr std::size_t kBinaryOffsetGripper = 344;          // f64 angle, f64 rate
inline constexpr std::size_t kBinaryOffsetWrench = 360;           // f64[6]
static_assert(kBinaryOffsetWrench + 6 * 8 == kBinaryPacketSize);

// Bits of StatePacket::flags.
enum StateFlag : std::uint16_t {
  kFlagEstimateValid = 1u << 0,      // q, qd, qdd are the primary estimator's valid output
  kFlagHandleValid = 1u << 1,        // the handle's kinematics succeeded
  kFlagMeasurementUsable = 1u << 2,  // this cycle's reading was fed to the estimators
  kFlagForceEnabled = 1u << 3,       // force output requested
  kFlagWrenchApplied = 1u << 4,      // the torque written carried the control law's wrench
  kFlagWallContact = 1u << 5,        // the handle is inside the virtual wall
  kFlagProgramActive = 1u << 6,      // a torque program (calibration) drives the device
  kFlagDeadlineMissed = 1u << 7,     // this cycle missed its deadline
  kFlagSaturated = 1u << 8,          // a joint's torque was clamped to its limit
};
inline constexpr std::uint16_t kKnownFlags = 0x01FF;

// One rendering path's time-domain passivity in a packet (core::PassivityTelemetry, JSON only).
struct PassivityPacket {
  bool observing = false;                 // the path renders and is observed
  bool enabled = false;                   // its controller is on
  bool active = false;                    // the controller acts this cycle
  double energy = 0.0;                    // observed energy, total [J] (>= 0: passive)
  std::array<double, 3> energy_axes{};    // per base axis [J]
  double dissipated = 0.0;                // by the controller since the observation began [J]
  double power = 0.0;                     // the controller's dissipated power this cycle [W]
  std::array<double, 3> damping{};        // its damping per axis this cycle [N·s/m]
  bool operator==(const PassivityPacket&) const = default;
};

struct StatePacket {
  std::uint64_t seq = 0;             // datagram number of this stream, from 0
  std::uint64_t cycle = 0;           // engine cycle of the sample
  double t = 0.0;                    // device time of the sample [s]
  double t_mono = 0.0;               // CLOCK_MONOTONIC just before the cycle's device read [s]
  std::uint8_t state = 0;            // core::DeviceState as an integer
  std::uint8_t fault = 0;            // core::FaultCode as an integer (0: none)
  std::uint16_t flags = 0;           // StateFlag bits
  std::array<double, 7> q{};         // [rad]
  std::array<double, 7> qd{};        // [rad/s]
  std::array<double, 7> qdd{};       // [rad/s²]
  std::array<double, 3> position{};  // handle point [m], base frame
  std::array<double, 4> quaternion{0, 0, 0, 1};  // handle orientation, x, y, z, w
  std::array<double, 3> velocity{};              // [m/s], base frame
  std::array<double, 3> angular_velocity{};      // [rad/s], base frame
  std::array<double, 3> acceleration{};          // [m/s²], base frame
  double gripper_angle = 0.0;                    // q7 [rad]
  double gripper_rate = 0.0;                     // qd7 [rad/s]
  std::array<double, 6> wrench_applied{};        // (f [N]; n [N·m]) at the handle, base frame
  // JSON only ("passivity": {"environment", "external"}); zero from a binary packet or a JSON
  // packet without the key (an older sender).
  PassivityPacket passivity_environment;  // the control law's wall and Cartesian spring
  PassivityPacket passivity_external;     // the external command path (clients, the scene)

  bool valid() const { return (flags & kFlagEstimateValid) != 0; }
  bool operator==(const StatePacket&) const = default;
};

// CLOCK_MONOTONIC [s], the clock of StatePacket::t_mono.
double monotonicSeconds();

// The packet of sample `s` as datagram `seq` of a stream. wrench_applied is the control law's
// environment wrench plus the external wrench command applied (TelemetrySample::external) when
// the torque written this cycle carried it (force enabled, device enabled, no torque program),
// else zero.
void makeStatePacket(const core::TelemetrySample& s, std::uint64_t seq, StatePacket& out);

enum class DecodeError : std::uint8_t {
  None,
  Truncated,     // shorter than its header says, or than a complete JSON text
  Oversized,     // longer than the packet (binary) or kMaxJsonPacketSize (JSON)
  BadMagic,      // binary: not "HPTS"
  WrongVersion,  // a version this decoder does not know
  BadSize,       // binary: the size field is not kBinaryPacketSize for its version
  NotJson,       // JSON: not a JSON object
  MissingField,  // JSON: a required key is absent
  WrongType,     // JSON: a value of the wrong type
  WrongLength,   // JSON: an array of the wrong length
  BadValue,      // a value out of its range (state, flags, reserved bits, seq, ...)
};
inline constexpr std::size_t kDecodeErrorCount = 11;
std::string_view toString(DecodeError e);  // "truncated", "oversized", "bad_magic", ...

struct DecodeResult {
  DecodeError error = DecodeError::None;
  const char* detail = "";  // the field or offset at fault (a string literal)
  bool ok() const { return error == DecodeError::None; }
};

// JSON: writes the text into `out` (no terminator) and returns its length.
std::size_t encodeJson(const StatePacket& p, JsonBuffer& out);
DecodeResult decodeJson(std::string_view text, StatePacket& out);

// Binary: writes exactly kBinaryPacketSize bytes.
void encodeBinary(const StatePacket& p, BinaryBuffer& out);
DecodeResult decodeBinary(std::span<const std::uint8_t> bytes, StatePacket& out);

}  // namespace hapticon::stream
