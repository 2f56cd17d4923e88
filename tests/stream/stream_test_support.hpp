// SPDX-License-Identifier: MIT
#pragma once
// Shared by the stream tests: a telemetry sample with distinct, seeded values in every field a
// state packet carries, and a free loopback UDP port.

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <cstdint>
#include <random>

#include "hapticon/core/engine/telemetry.hpp"

namespace hapticon::stream::test {

inline core::TelemetrySample sampleTelemetry(std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  const auto vec = [&](auto& v) {
    for (Eigen::Index i = 0; i < v.size(); ++i)
      v(i) = u(rng);
  };
  core::TelemetrySample s;
  s.t = 12.345 + u(rng);
  s.cycle = 12345 + seed;
  s.t_mono = 98765.4321 + u(rng);
  s.state = core::DeviceState::Enabled;
  s.fault = core::FaultCode::None;
  s.force_enabled = true;
  s.primary.valid = true;
  s.handle_valid = true;
  s.measurement_usable = true;
  vec(s.primary.q);
  vec(s.primary.qd);
  vec(s.primary.qdd);
  vec(s.handle_position);
  Eigen::Quaterniond q(u(rng), u(rng), u(rng), u(rng));
  q.normalize();
  s.handle_rotation = q.toRotationMatrix();
  vec(s.handle_twist);
  vec(s.handle_accel);
  vec(s.env_wrench);
  return s;
}

// A port on 127.0.0.1 that was free a moment ago (bound to port 0, then closed).
inline std::uint16_t freeLoopbackPort() {
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = 0;
  ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof(a));
  socklen_t len = sizeof(a);
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
  ::close(fd);
  return ntohs(a.sin_port);
}

}  // namespace hapticon::stream::test
