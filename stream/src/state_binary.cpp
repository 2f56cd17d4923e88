// SPDX-License-Identifier: MIT
// The binary state packet (version 1): fixed offsets, little-endian whatever the host.
#include <bit>
#include <cstring>

#include "hapticon/stream/state_packet.hpp"
#include "wire_detail.hpp"

namespace hapticon::stream {

namespace {

using detail::getDouble;
using detail::getUint;
using detail::putDouble;
using detail::putUint;

template <std::size_t N>
void putDoubles(std::uint8_t* base, std::size_t offset, const std::array<double, N>& v) {
  for (std::size_t i = 0; i < N; ++i)
    putDouble(base + offset + 8 * i, v[i]);
}

template <std::size_t N>
void getDoubles(const std::uint8_t* base, std::size_t offset, std::array<double, N>& v) {
  for (std::size_t i = 0; i < N; ++i)
    v[i] = getDouble(base + offset + 8 * i);
}

}  // namespace

void encodeBinary(const StatePacket& p, BinaryBuffer& out) {
  std::uint8_t* b = out.data();
  std::memcpy(b + kBinaryOffsetMagic, kBinaryMagic.data(), kBinaryMagic.size());
  putUint<std::uint16_t>(b + kBinaryOffsetVersion, kStatePacketVersion);
  putUint<std::uint16_t>(b + kBinaryOffsetSize, static_cast<std::uint16_t>(kBinaryPacketSize));
  putUint<std::uint64_t>(b + kBinaryOffsetSeq, p.seq);
  putUint<std::uint64_t>(b + kBinaryOffsetCycle, p.cycle);
  putDouble(b + kBinaryOffsetT, p.t);
  putDouble(b + kBinaryOffsetTMono, p.t_mono);
  b[kBinaryOffsetState] = p.state;
  b[kBinaryOffsetFault] = p.fault;
  putUint<std::uint16_t>(b + kBinaryOffsetFlags, p.flags);
  putUint<std::uint32_t>(b + kBinaryOffsetReserved, 0);
  putDoubles(b, kBinaryOffsetQ, p.q);
  putDoubles(b, kBinaryOffsetQd, p.qd);
  putDoubles(b, kBinaryOffsetQdd, p.qdd);
  putDoubles(b, kBinaryOffsetPosition, p.position);
  putDoubles(b, kBinaryOffsetQuaternion, p.quaternion);
  putDoubles(b, kBinaryOffsetVelocity, p.velocity);
  putDoubles(b, kBinaryOffsetAngularVelocity, p.angular_velocity);
  putDoubles(b, kBinaryOffsetAcceleration, p.acceleration);
  putDouble(b + kBinaryOffsetGripper, p.gripper_angle);
  putDouble(b + kBinaryOffsetGripper + 8, p.gripper_rate);
  putDoubles(b, kBinaryOffsetWrench, p.wrench_applied);
}

DecodeResult decodeBinary(std::span<const std::uint8_t> bytes, StatePacket& out) {
  // The 8-byte preamble (magic, version, size) is the same in every version.
  if (bytes.size() < 8) return {DecodeError::Truncated, "shorter than the 8-byte preamble"};
  const std::uint8_t* b = bytes.data();
  if (std::memcmp(b + kBinaryOffsetMagic, kBinaryMagic.data(), kBinaryMagic.size()) != 0) {
    return {DecodeError::BadMagic, "bytes 0-3 are not \"HPTS\""};
  }
  if (getUint<std::uint16_t>(b + kBinaryOffsetVersion) != kStatePacketVersion) {
    return {DecodeError::WrongVersion, "bytes 4-5: version other than 1"};
  }
  if (getUint<std::uint16_t>(b + kBinaryOffsetSize) != kBinaryPacketSize) {
    return {DecodeError::BadSize, "bytes 6-7: size other than 408 for version 1"};
  }
  if (bytes.size() < kBinaryPacketSize) {
    return {DecodeError::Truncated, "shorter than the size field (408 bytes)"};
  }
  if (bytes.size() > kBinaryPacketSize) {
    return {DecodeError::Oversized, "longer than the size field (408 bytes)"};
  }
  const auto flags = getUint<std::uint16_t>(b + kBinaryOffsetFlags);
  if ((flags & ~kKnownFlags) != 0) return {DecodeError::BadValue, "bytes 42-43: unknown flag bits"};
  if (getUint<std::uint32_t>(b + kBinaryOffsetReserved) != 0) {
    return {DecodeError::BadValue, "bytes 44-47: reserved, must be zero"};
  }
  if (b[kBinaryOffsetState] > static_cast<std::uint8_t>(core::DeviceState::Fault)) {
    return {DecodeError::BadValue, "byte 40: state beyond 4 (fault)"};
  }
  StatePacket p;
  p.seq = getUint<std::uint64_t>(b + kBinaryOffsetSeq);
  p.cycle = getUint<std::uint64_t>(b + kBinaryOffsetCycle);
  p.t = getDouble(b + kBinaryOffsetT);
  p.t_mono = getDouble(b + kBinaryOffsetTMono);
  p.state = b[kBinaryOffsetState];
  p.fault = b[kBinaryOffsetFault];
  p.flags = flags;
  getDoubles(b, kBinaryOffsetQ, p.q);
  getDoubles(b, kBinaryOffsetQd, p.qd);
  getDoubles(b, kBinaryOffsetQdd, p.qdd);
  getDoubles(b, kBinaryOffsetPosition, p.position);
  getDoubles(b, kBinaryOffsetQuaternion, p.quaternion);
  getDoubles(b, kBinaryOffsetVelocity, p.velocity);
  getDoubles(b, kBinaryOffsetAngularVelocity, p.angular_velocity);
  getDoubles(b, kBinaryOffsetAcceleration, p.acceleration);
  p.gripper_angle = getDouble(b + kBinaryOffsetGripper);
  p.gripper_rate = getDouble(b + kBinaryOffsetGripper + 8);
  getDoubles(b, kBinaryOffsetWrench, p.wrench_applied);
  out = p;
  return {};
}

}  // namespace hapticon::stream
