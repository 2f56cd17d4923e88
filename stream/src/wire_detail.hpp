// SPDX-License-Identifier: MIT
#pragma once
// What the wire formats of the state and command packets share (private to the stream layer):
// little-endian fields whatever the host, and the parse of one JSON datagram with its errors.
#include <bit>
#include <cstddef>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string_view>

#include "hapticon/core/util/json_input.hpp"
#include "hapticon/stream/state_packet.hpp"

namespace hapticon::stream::detail {

template <typename U>
void putUint(std::uint8_t* p, U v) {
  for (std::size_t i = 0; i < sizeof(U); ++i)
    p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}

template <typename U>
U getUint(const std::uint8_t* p) {
  U v = 0;
  for (std::size_t i = 0; i < sizeof(U); ++i)
    v = static_cast<U>(v | (static_cast<U>(p[i]) << (8 * i)));
  return v;
}

inline void putDouble(std::uint8_t* p, double v) {
  putUint<std::uint64_t>(p, std::bit_cast<std::uint64_t>(v));
}

inline double getDouble(const std::uint8_t* p) {
  return std::bit_cast<double>(getUint<std::uint64_t>(p));
}

// Nesting a packet may have: the state packet's arrays in its object are 2 levels.
inline constexpr int kMaxDatagramDepth = 4;

// Parses one JSON datagram into `doc` (core::parseJsonInput): Truncated when the text stops
// before the value does, TrailingData for anything after it (a NUL byte included), DuplicateKey
// for a key twice in one object, NotJson when it is not JSON, nested deeper than
// kMaxDatagramDepth or has a number beyond a double's range (1e999). Never throws. Does not
// check the size or that it is an object.
inline DecodeResult parseJsonDatagram(std::string_view text, nlohmann::json& doc) {
  using Kind = core::JsonInputError::Kind;
  try {
    doc = core::parseJsonInput(text, kMaxDatagramDepth);
  } catch (const core::JsonInputError& e) {
    switch (e.kind()) {
      case Kind::kTruncated:
        return {DecodeError::Truncated, "the JSON text ends early"};
      case Kind::kTrailingData:
        return {DecodeError::TrailingData, "more after the JSON object"};
      case Kind::kDuplicateKey:
        return {DecodeError::DuplicateKey, "a key twice in one object"};
      case Kind::kOutOfRange:
        return {DecodeError::NotJson, "not valid JSON (a number out of range)"};
      case Kind::kTooDeep:
        return {DecodeError::NotJson, "not valid JSON (nested too deeply)"};
      case Kind::kMalformed:
        break;
    }
    return {DecodeError::NotJson, "not valid JSON"};
  }
  return {};
}

}  // namespace hapticon::stream::detail
