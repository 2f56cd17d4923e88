// SPDX-License-Identifier: MIT
#pragma once
// The wrench command packet: one external wrench command per datagram, sent by a client to the
// console's command port (docs/streams.md, "Commands in", specifies both formats byte by byte).
//   - JSON: {"version":1,"seq":N,"t_send":S,"wrench":[fx,fy,fz,nx,ny,nz],"gripper":G}, at most
//     kMaxCommandJsonSize bytes; version, seq and wrench are required, t_send and gripper
//     default to 0; any other key is refused;
//   - binary: kCommandBinarySize bytes, little-endian, magic "HPTC", version, size, seq, t_send,
//     wrench, gripper.
// The wrench is at the handle point in the base frame (f [N]; n [N·m]); gripper is the gripper
// force at its finger pad [N], positive toward opening (the device renders it on joint 7 through
// the description's commands.gripper_lever_m); t_send is the sender's CLOCK_MONOTONIC at sending
// [s] (0: unknown). Every number must be finite. The decoders are strict and never throw: a
// malformed, truncated, oversized or wrong-version packet gives a DecodeError (state_packet.hpp)
// and the field at fault.
//
// Threads: plain functions, any thread.

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

#include "hapticon/stream/state_packet.hpp"

namespace hapticon::stream {

inline constexpr std::uint16_t kCommandPacketVersion = 1;
inline constexpr std::size_t kCommandBinarySize = 80;
inline constexpr std::size_t kMaxCommandJsonSize = 1024;
// The largest t_send a decoder accepts [s]: CLOCK_MONOTONIC counts from boot, and no machine runs
// 30 years; a larger or negative one is refused (bad_value "t_send"), so it cannot skip the
// receiver's staleness check.
inline constexpr double kMaxCommandTSend = 1e9;
inline constexpr std::array<char, 4> kCommandMagic{'H', 'P', 'T', 'C'};

// Binary layout, version 1 (offsets in bytes).
inline constexpr std::size_t kCommandOffsetMagic = 0;     // char[4] "HPTC"
inline constexpr std::size_t kCommandOffsetVersion = 4;   // u16
inline constexpr std::size_t kCommandOffsetSize = 6;      // u16, = kCommandBinarySize
inline constexpr std::size_t kCommandOffsetSeq = 8;       // u64
inline constexpr std::size_t kCommandOffsetTSend = 16;    // f64 [s]
inline constexpr std::size_t kCommandOffsetWrench = 24;   // f64[6] (f [N]; n [N·m])
inline constexpr std::size_t kCommandOffsetGripper = 72;  // f64 [N]
static_assert(kCommandOffsetGripper + 8 == kCommandBinarySize);

struct CommandPacket {
  std::uint64_t seq = 0;
  double t_send = 0.0;             // [s], sender's CLOCK_MONOTONIC (0: unknown)
  std::array<double, 6> wrench{};  // (f [N]; n [N·m]) at the handle point, base frame
  double gripper = 0.0;            // gripper force at the finger pad [N]
};

using CommandJsonBuffer = std::array<char, kMaxCommandJsonSize>;
using CommandBinaryBuffer = std::array<std::uint8_t, kCommandBinarySize>;

// JSON: writes the text into `out` (no terminator) and returns its length.
std::size_t encodeCommandJson(const CommandPacket& p, CommandJsonBuffer& out);
DecodeResult decodeCommandJson(std::string_view text, CommandPacket& out);

void encodeCommandBinary(const CommandPacket& p, CommandBinaryBuffer& out);
DecodeResult decodeCommandBinary(std::span<const std::uint8_t> bytes, CommandPacket& out);

}  // namespace hapticon::stream
