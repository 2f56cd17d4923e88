// SPDX-License-Identifier: MIT
#include "hapticon/stream/udp_socket.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <utility>

namespace hapticon::stream {

namespace {

sockaddr_in socketAddress(std::uint32_t address, std::uint16_t port) {
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(address);
  a.sin_port = htons(port);
  return a;
}

[[noreturn]] void fail(const char* what, const Endpoint& e, int err) {
  throw SocketError(std::string("stream ") + what + " '" + e.toString() +
                    "': " + std::strerror(err));
}

int openUdp(const Endpoint& e) {
  const int fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd < 0) fail("socket for", e, errno);
  return fd;
}

}  // namespace

UdpSocket UdpSocket::sender(const Endpoint& to) {
  UdpSocket s(openUdp(to));
  if (to.loopback) {
    const sockaddr_in local = socketAddress(0x7F000001u, 0);
    if (::bind(s.fd_, reinterpret_cast<const sockaddr*>(&local), sizeof(local)) != 0) {
      fail("bind to 127.0.0.1 for", to, errno);
    }
  }
  const sockaddr_in remote = socketAddress(to.address, to.port);
  if (::connect(s.fd_, reinterpret_cast<const sockaddr*>(&remote), sizeof(remote)) != 0) {
    fail("connect to", to, errno);
  }
  return s;
}

UdpSocket UdpSocket::receiver(const Endpoint& at, int receive_buffer_bytes) {
  UdpSocket s(openUdp(at));
  if (receive_buffer_bytes > 0) {
    // Best effort: the kernel caps it at net.core.rmem_max.
    ::setsockopt(s.fd_, SOL_SOCKET, SO_RCVBUF, &receive_buffer_bytes, sizeof(int));
  }
  const sockaddr_in local = socketAddress(at.address, at.port);
  if (::bind(s.fd_, reinterpret_cast<const sockaddr*>(&local), sizeof(local)) != 0) {
    fail("bind to", at, errno);
  }
  return s;
}

UdpSocket::~UdpSocket() {
  if (fd_ >= 0) ::close(fd_);
}

UdpSocket::UdpSocket(UdpSocket&& other) noexcept : fd_(std::exchange(other.fd_, -1)) {}

UdpSocket& UdpSocket::operator=(UdpSocket&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = std::exchange(other.fd_, -1);
  }
  return *this;
}

std::uint16_t UdpSocket::localPort() const {
  sockaddr_in a{};
  socklen_t len = sizeof(a);
  if (fd_ < 0 || ::getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &len) != 0) return 0;
  return ntohs(a.sin_port);
}

int UdpSocket::send(const char* data, std::size_t size) noexcept {
  for (;;) {
    const ssize_t n = ::send(fd_, data, size, MSG_DONTWAIT | MSG_NOSIGNAL);
    if (n >= 0) return 0;
    if (errno != EINTR) return errno;
  }
}

int UdpSocket::send(std::span<const std::uint8_t> bytes) noexcept {
  return send(reinterpret_cast<const char*>(bytes.data()), bytes.size());
}

long UdpSocket::receive(std::span<std::uint8_t> buffer, double timeout_s) noexcept {
  SourceAddress ignored;
  return receive(buffer, timeout_s, ignored);
}

long UdpSocket::receive(std::span<std::uint8_t> buffer, double timeout_s,
                        SourceAddress& from) noexcept {
  pollfd p{fd_, POLLIN, 0};
  const int ms = timeout_s <= 0.0 ? 0 : static_cast<int>(std::ceil(timeout_s * 1e3));
  for (;;) {
    const int r = ::poll(&p, 1, ms);
    if (r == 0) return kReceiveTimeout;
    if (r < 0) {
      if (errno == EINTR) continue;
      return -1;
    }
    // MSG_TRUNC: the return value is the datagram's real length, even when it was cut.
    sockaddr_in a{};
    socklen_t len = sizeof(a);
    const ssize_t n = ::recvfrom(fd_, buffer.data(), buffer.size(), MSG_TRUNC | MSG_DONTWAIT,
                                 reinterpret_cast<sockaddr*>(&a), &len);
    if (n >= 0) {
      from.address = ntohl(a.sin_addr.s_addr);
      from.port = ntohs(a.sin_port);
      return static_cast<long>(n);
    }
    if (errno == EINTR || errno == EAGAIN) continue;
    return -1;
  }
}

}  // namespace hapticon::stream
