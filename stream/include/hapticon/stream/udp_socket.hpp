// SPDX-License-Identifier: MIT
#pragma once
// UdpSocket: one IPv4 UDP socket, non-blocking, as a sender connected to an endpoint or as a
// receiver bound to one. A sender to a loopback endpoint is itself bound to 127.0.0.1, so a
// stream never leaves the loopback interface unless its endpoint is remote (allowed explicitly,
// see endpoint.hpp).
//
// Threads: one owner thread at a time (a StateStreamer's thread, a receiver's thread); moving it
// to another thread between uses is fine.

#include <cstddef>
#include <cstdint>
#include <span>
#include <stdexcept>
#include <string>

#include "hapticon/stream/endpoint.hpp"

namespace hapticon::stream {

// A socket that could not be opened, bound or connected; what() names the endpoint and errno.
class SocketError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Where a datagram came from (host byte order).
struct SourceAddress {
  std::uint32_t address = 0;
  std::uint16_t port = 0;
  bool operator==(const SourceAddress&) const = default;
};

class UdpSocket {
 public:
  // A socket sending datagrams to `to`. Throws SocketError.
  static UdpSocket sender(const Endpoint& to);
  // A socket bound to `at` (the endpoint's address and port). Throws SocketError.
  // receive_buffer_bytes: SO_RCVBUF asked for (0: the system's default).
  static UdpSocket receiver(const Endpoint& at, int receive_buffer_bytes = 0);

  UdpSocket() = default;
  ~UdpSocket();
  UdpSocket(UdpSocket&& other) noexcept;
  UdpSocket& operator=(UdpSocket&& other) noexcept;
  UdpSocket(const UdpSocket&) = delete;
  UdpSocket& operator=(const UdpSocket&) = delete;

  bool isOpen() const { return fd_ >= 0; }
  int fd() const { return fd_; }
  std::uint16_t localPort() const;

  // Sends one datagram without blocking. Returns 0, or the errno of a failure (EAGAIN: the send
  // buffer is full; ECONNREFUSED: nothing listened on the port when an earlier datagram arrived).
  int send(std::span<const std::uint8_t> bytes) noexcept;
  int send(const char* data, std::size_t size) noexcept;

  // Waits up to timeout_s for a datagram and copies at most buffer.size() bytes of it. Returns
  // the datagram's full length (which may exceed buffer.size(): it was cut; 0 for an empty
  // datagram), kReceiveTimeout when none came, or -1 on an error (errno set).
  static constexpr long kReceiveTimeout = -2;
  long receive(std::span<std::uint8_t> buffer, double timeout_s) noexcept;
  // The same, with the sender's address.
  long receive(std::span<std::uint8_t> buffer, double timeout_s, SourceAddress& from) noexcept;

 private:
  explicit UdpSocket(int fd) : fd_(fd) {}
  int fd_ = -1;
};

}  // namespace hapticon::stream
