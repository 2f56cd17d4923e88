// SPDX-License-Identifier: MIT
#pragma once
// UDP ports on 127.0.0.1 for the tests of streams and commands: a free port to listen on, and a
// bounded wait until something has bound a port (a probe can no longer bind it).

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdint>
#include <thread>

namespace hapticon::test {

// Binds a probe to 127.0.0.1:port: 0 when it was free (then closed again), else the errno.
inline int probeUdpPort(std::uint16_t port) {
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  if (fd < 0) return errno;
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = htons(port);
  const int r = ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof(a)) == 0 ? 0 : errno;
  ::close(fd);
  return r;
}

// A port of 127.0.0.1 the kernel has just handed out as free (0 when no socket could be made).
inline std::uint16_t freeUdpPort() {
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  if (fd < 0) return 0;
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t len = sizeof(a);
  const bool ok = ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof(a)) == 0 &&
                  ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len) == 0;
  ::close(fd);
  return ok ? ntohs(a.sin_port) : 0;
}

// Waits (at most 20 s, against a hang) until 127.0.0.1:port is bound; fails the test if not.
inline void waitUdpPortBound(std::uint16_t port, const char* what = "nothing") {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (probeUdpPort(port) != EADDRINUSE && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  ASSERT_EQ(probeUdpPort(port), EADDRINUSE) << what << " bound 127.0.0.1:" << port;
}

}  // namespace hapticon::test
