// SPDX-License-Identifier: MIT
// The wrench command packet (command_packet.hpp): binary (little-endian, fixed offsets) and JSON.
#include "hapticon/stream/command_packet.hpp"

#include <bit>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <nlohmann/json.hpp>

#include "wire_detail.hpp"

namespace hapticon::stream {

namespace {

using detail::getDouble;
using detail::getUint;
using detail::putDouble;
using detail::putUint;

using nlohmann::json;

DecodeResult finiteAll(const CommandPacket& p) {
  // CLOCK_MONOTONIC seconds (0: unknown) are never negative, and never beyond the bound.
  if (!(p.t_send >= 0.0 && p.t_send <= kMaxCommandTSend)) return {DecodeError::BadValue, "t_send"};
  for (double w : p.wrench) {
    if (!std::isfinite(w)) return {DecodeError::BadValue, "wrench"};
  }
  if (!std::isfinite(p.gripper)) return {DecodeError::BadValue, "gripper"};
  return {};
}

}  // namespace

void encodeCommandBinary(const CommandPacket& p, CommandBinaryBuffer& out) {
  std::uint8_t* b = out.data();
  std::memcpy(b + kCommandOffsetMagic, kCommandMagic.data(), kCommandMagic.size());
  putUint<std::uint16_t>(b + kCommandOffsetVersion, kCommandPacketVersion);
  putUint<std::uint16_t>(b + kCommandOffsetSize, static_cast<std::uint16_t>(kCommandBinarySize));
  putUint<std::uint64_t>(b + kCommandOffsetSeq, p.seq);
  putDouble(b + kCommandOffsetTSend, p.t_send);
  for (std::size_t i = 0; i < 6; ++i)
    putDouble(b + kCommandOffsetWrench + 8 * i, p.wrench[i]);
  putDouble(b + kCommandOffsetGripper, p.gripper);
}

DecodeResult decodeCommandBinary(std::span<const std::uint8_t> bytes, CommandPacket& out) {
  const std::uint8_t* b = bytes.data();
  // The header first, so a packet of another version is reported as such.
  if (bytes.size() < kCommandOffsetSeq) return {DecodeError::Truncated, "header"};
  if (std::memcmp(b, kCommandMagic.data(), kCommandMagic.size()) != 0)
    return {DecodeError::BadMagic, "magic"};
  if (getUint<std::uint16_t>(b + kCommandOffsetVersion) != kCommandPacketVersion)
    return {DecodeError::WrongVersion, "version"};
  if (getUint<std::uint16_t>(b + kCommandOffsetSize) != kCommandBinarySize)
    return {DecodeError::BadSize, "size"};
  if (bytes.size() < kCommandBinarySize) return {DecodeError::Truncated, "body"};
  if (bytes.size() > kCommandBinarySize) return {DecodeError::Oversized, "longer than 80 bytes"};
  CommandPacket p;
  p.seq = getUint<std::uint64_t>(b + kCommandOffsetSeq);
  p.t_send = getDouble(b + kCommandOffsetTSend);
  for (std::size_t i = 0; i < 6; ++i)
    p.wrench[i] = getDouble(b + kCommandOffsetWrench + 8 * i);
  p.gripper = getDouble(b + kCommandOffsetGripper);
  if (DecodeResult r = finiteAll(p); !r.ok()) return r;
  out = p;
  return {};
}

std::size_t encodeCommandJson(const CommandPacket& p, CommandJsonBuffer& out) {
  // %.17g round-trips every finite double; the packet holds only finite numbers.
  const int n = std::snprintf(
      out.data(), out.size(),
      "{\"version\":%u,\"seq\":%" PRIu64
      ",\"t_send\":%.17g,\"wrench\":[%.17g,%.17g,%.17g,%.17g,%.17g,%.17g],\"gripper\":%.17g}",
      static_cast<unsigned>(kCommandPacketVersion), p.seq, p.t_send, p.wrench[0], p.wrench[1],
      p.wrench[2], p.wrench[3], p.wrench[4], p.wrench[5], p.gripper);
  if (n < 0) return 0;
  return std::min(static_cast<std::size_t>(n), out.size() - 1);
}

DecodeResult decodeCommandJson(std::string_view text, CommandPacket& out) {
  if (text.size() > kMaxCommandJsonSize) return {DecodeError::Oversized, "longer than 1024 bytes"};
  json doc;
  if (const DecodeResult r = detail::parseJsonDatagram(text, doc); !r.ok()) return r;
  if (!doc.is_object()) return {DecodeError::NotJson, "not a JSON object"};
  const auto version = doc.find("version");
  if (version == doc.end()) return {DecodeError::MissingField, "version"};
  if (!version->is_number_integer()) return {DecodeError::WrongType, "version"};
  if (!version->is_number_unsigned() || version->get<std::uint64_t>() != kCommandPacketVersion)
    return {DecodeError::WrongVersion, "version"};
  for (const auto& [key, value] : doc.items()) {
    if (key != "version" && key != "seq" && key != "t_send" && key != "wrench" && key != "gripper")
      return {DecodeError::BadValue, "an unknown key"};
  }
  CommandPacket p;
  const auto seq = doc.find("seq");
  if (seq == doc.end()) return {DecodeError::MissingField, "seq"};
  if (seq->is_number_unsigned()) {
    p.seq = seq->get<std::uint64_t>();
  } else if (seq->is_number_integer()) {
    return {DecodeError::BadValue, "seq"};
  } else {
    return {DecodeError::WrongType, "seq"};
  }
  const auto number = [&](const char* key, double& v) -> DecodeResult {
    const auto it = doc.find(key);
    if (it == doc.end()) return {};  // optional: stays 0
    if (!it->is_number()) return {DecodeError::WrongType, key};
    v = it->get<double>();
    return {};
  };
  if (DecodeResult r = number("t_send", p.t_send); !r.ok()) return r;
  if (DecodeResult r = number("gripper", p.gripper); !r.ok()) return r;
  const auto wrench = doc.find("wrench");
  if (wrench == doc.end()) return {DecodeError::MissingField, "wrench"};
  if (!wrench->is_array()) return {DecodeError::WrongType, "wrench"};
  if (wrench->size() != 6) return {DecodeError::WrongLength, "wrench"};
  for (std::size_t i = 0; i < 6; ++i) {
    const json& e = (*wrench)[i];
    if (!e.is_number()) return {DecodeError::WrongType, "wrench"};
    p.wrench[i] = e.get<double>();
  }
  if (DecodeResult r = finiteAll(p); !r.ok()) return r;
  out = p;
  return {};
}

}  // namespace hapticon::stream
