// SPDX-License-Identifier: MIT
#pragma once
// What the wire formats of the state and command packets share (private to the stream layer):
// little-endian fields whatever the host, and the parse of one JSON datagram with its errors.
#include <bit>
#include <cstddef>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string_view>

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

// Parses one JSON datagram into `doc`: Truncated when the text stops early, NotJson when it is
// not JSON, also for a number beyond a double's range (nlohmann's out_of_range, e.g. 1e999),
// which must never escape a decoder. Does not check the size or that it is an object.
inline DecodeResult parseJsonDatagram(std::string_view text, nlohmann::json& doc) {
  try {
    doc = nlohmann::json::parse(text.begin(), text.end());
  } catch (const nlohmann::json::parse_error& e) {
    if (e.byte >= text.size()) return {DecodeError::Truncated, "the JSON text ends early"};
    return {DecodeError::NotJson, "not valid JSON"};
  } catch (const nlohmann::json::exception&) {
    return {DecodeError::NotJson, "not valid JSON (a number out of range)"};
  }
  return {};
}

}  // namespace hapticon::stream::detail
