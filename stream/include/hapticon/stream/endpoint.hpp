// SPDX-License-Identifier: MIT
#pragma once
// Stream endpoints: "FORMAT:HOST:PORT", the address a stream is sent to (or a receiver listens
// on) and the encoding of its datagrams.
//   FORMAT  json (one JSON object per datagram) or bin (the fixed binary packet, docs/streams.md)
//   HOST    an IPv4 literal (127.0.0.1) or localhost (= 127.0.0.1)
//   PORT    1 to 65535
// Exposure: an address outside 127.0.0.0/8 is refused unless the caller allows remote
// endpoints explicitly (--allow-remote, the console's "allow remote" checkbox).
//
// Threads: plain functions and values, any thread.

#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>

namespace hapticon::stream {

enum class StreamFormat : std::uint8_t { Json, Binary };
std::string_view toString(StreamFormat f);  // "json", "bin"

// Bad endpoint text or a refused address; what() names the spec, the part and what was expected.
class EndpointError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

struct Endpoint {
  StreamFormat format = StreamFormat::Json;
  std::string host;           // as written ("localhost" kept)
  std::uint32_t address = 0;  // IPv4 address, host byte order
  std::uint16_t port = 0;
  bool loopback = true;  // address in 127.0.0.0/8

  std::string toString() const;  // "json:127.0.0.1:9870" (host as written)
  bool operator==(const Endpoint&) const = default;
};

// True for 127.0.0.0/8 (host byte order).
bool isLoopback(std::uint32_t address);

// Parses `spec`; throws EndpointError for a malformed spec or, unless allow_remote, for an
// address that is not loopback.
Endpoint parseEndpoint(std::string_view spec, bool allow_remote = false);

}  // namespace hapticon::stream
