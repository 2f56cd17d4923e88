// SPDX-License-Identifier: MIT
#include "hapticon/stream/endpoint.hpp"

#include <arpa/inet.h>

#include <charconv>

namespace hapticon::stream {

namespace {

constexpr const char* kExpected =
    "expected FORMAT:HOST:PORT with FORMAT json or bin, HOST an IPv4 address or localhost, "
    "PORT 1 to 65535, e.g. json:127.0.0.1:9870";

[[noreturn]] void fail(std::string_view spec, const std::string& what) {
  throw EndpointError("stream endpoint '" + std::string(spec) + "': " + what + " (" + kExpected +
                      ")");
}

std::string dotted(std::uint32_t a) {
  return std::to_string(a >> 24) + "." + std::to_string((a >> 16) & 0xFF) + "." +
         std::to_string((a >> 8) & 0xFF) + "." + std::to_string(a & 0xFF);
}

}  // namespace

std::string_view toString(StreamFormat f) {
  return f == StreamFormat::Binary ? "bin" : "json";
}

std::string Endpoint::toString() const {
  return std::string(stream::toString(format)) + ":" + host + ":" + std::to_string(port);
}

bool isLoopback(std::uint32_t address) {
  return (address >> 24) == 127;
}

Endpoint parseEndpoint(std::string_view spec, bool allow_remote) {
  const std::size_t first = spec.find(':');
  const std::size_t last = spec.rfind(':');
  if (first == std::string_view::npos || first == last) fail(spec, "missing ':' separator");
  const std::string_view format = spec.substr(0, first);
  const std::string_view host = spec.substr(first + 1, last - first - 1);
  const std::string_view port = spec.substr(last + 1);

  Endpoint e;
  if (format == "json") {
    e.format = StreamFormat::Json;
  } else if (format == "bin") {
    e.format = StreamFormat::Binary;
  } else {
    fail(spec, "unknown format '" + std::string(format) + "'");
  }

  if (host.empty()) fail(spec, "empty host");
  e.host = std::string(host);
  if (host == "localhost") {
    e.address = 0x7F000001u;
  } else {
    in_addr a{};
    if (inet_pton(AF_INET, e.host.c_str(), &a) != 1) {
      fail(spec, "host '" + e.host + "' is not an IPv4 address");
    }
    e.address = ntohl(a.s_addr);
  }
  e.loopback = isLoopback(e.address);

  unsigned value = 0;
  const auto [ptr, ec] = std::from_chars(port.data(), port.data() + port.size(), value);
  if (port.empty() || ec != std::errc() || ptr != port.data() + port.size() || value < 1 ||
      value > 65535) {
    fail(spec, "port '" + std::string(port) + "' is not a number from 1 to 65535");
  }
  e.port = static_cast<std::uint16_t>(value);

  if (!e.loopback && !allow_remote) {
    throw EndpointError(
        "stream endpoint '" + std::string(spec) + "': " + dotted(e.address) +
        " is not a loopback address; streams stay on 127.0.0.0/8 unless remote "
        "endpoints are allowed explicitly (--allow-remote; in the console, the Streams "
        "tab's Allow remote)");
  }
  return e;
}

}  // namespace hapticon::stream
