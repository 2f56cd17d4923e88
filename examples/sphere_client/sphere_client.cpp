// SPDX-License-Identifier: MIT
// sphere_client: a stand-alone client of Hapticon's streams (plain C++ and POSIX sockets, no
// Hapticon header or library). It reads the binary state stream (run --stream bin:...), renders
// a virtual solid sphere at the handle point, and sends the contact force back through the
// command port (run --command bin:...) for every state packet, so at the loop rate:
//
//   d = r - |x - c|;  f = k d (x - c) / |x - c|  when d > 0, else 0   (pushes out of the sphere)
//
// Both packets are little-endian with fixed offsets (docs/streams.md, "Binary format" and
// "Commands in"); this file decodes them by hand as any client would.
//
//   sphere_client --state-port 9870 --command-port 9880 --center 0,0,0.2 --radius 0.05
//                 --stiffness 400 --duration 2 [--gripper N] [--relative] [--log packets.csv]
//
// --gripper: a constant gripper force [N] at the finger pad sent with every command (positive
// opens; the console renders it on joint 7 through its description's gripper lever), 0 if not
// given.
//
// --relative: the centre is given relative to the first valid handle position (so a test can
// put the handle a known depth inside the sphere wherever the device starts). --stamp-sample:
// each command's t_send is the state packet's t_mono (the cycle's device read) instead of the
// time of sending, so the console's send-to-torque latency becomes the whole round trip.
// It ends after --duration seconds, or 0.5 s after the stream stops, and prints one JSON line:
// {"received", "rejected", "sent", "send_failed", "contact", "max_force_n", "center": [x, y, z]}.

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <string>

namespace {

constexpr std::size_t kStateSize = 408;
constexpr std::size_t kCommandSize = 80;

std::uint64_t getU64(const unsigned char* p) {
  std::uint64_t v = 0;
  for (int i = 0; i < 8; ++i)
    v |= static_cast<std::uint64_t>(p[i]) << (8 * i);
  return v;
}
std::uint16_t getU16(const unsigned char* p) {
  return static_cast<std::uint16_t>(p[0] | (p[1] << 8));
}
double getF64(const unsigned char* p) {
  const std::uint64_t v = getU64(p);
  double d;
  std::memcpy(&d, &v, sizeof d);
  return d;
}
void putU64(unsigned char* p, std::uint64_t v) {
  for (int i = 0; i < 8; ++i)
    p[i] = static_cast<unsigned char>(v >> (8 * i));
}
void putU16(unsigned char* p, std::uint16_t v) {
  p[0] = static_cast<unsigned char>(v);
  p[1] = static_cast<unsigned char>(v >> 8);
}
void putF64(unsigned char* p, double d) {
  std::uint64_t v;
  std::memcpy(&v, &d, sizeof v);
  putU64(p, v);
}

double monotonic() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

bool parseTriple(const char* s, double out[3]) {
  return std::sscanf(s, "%lf,%lf,%lf", &out[0], &out[1], &out[2]) == 3;
}

int usage() {
  std::fprintf(stderr,
               "usage: sphere_client --state-port P --command-port Q [--center x,y,z] "
               "[--radius m] [--stiffness N/m] [--duration s] [--gripper N] [--relative] "
               "[--stamp-sample] [--log file.csv]\n");
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  int state_port = 0, command_port = 0;
  double center[3] = {0.0, 0.0, 0.2}, radius = 0.05, stiffness = 400.0, duration = 2.0;
  double gripper = 0.0;  // [N]
  const char* log_path = nullptr;
  bool relative = false, stamp_sample = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--relative" || a == "--stamp-sample") {
      (a == "--relative" ? relative : stamp_sample) = true;
      continue;
    }
    const char* v = i + 1 < argc ? argv[i + 1] : nullptr;
    if (v == nullptr) return usage();
    ++i;
    if (a == "--state-port")
      state_port = std::atoi(v);
    else if (a == "--command-port")
      command_port = std::atoi(v);
    else if (a == "--center") {
      if (!parseTriple(v, center)) return usage();
    } else if (a == "--radius")
      radius = std::atof(v);
    else if (a == "--stiffness")
      stiffness = std::atof(v);
    else if (a == "--duration")
      duration = std::atof(v);
    else if (a == "--gripper")
      gripper = std::atof(v);
    else if (a == "--log")
      log_path = v;
    else
      return usage();
  }
  if (state_port <= 0 || state_port > 65535 || command_port <= 0 || command_port > 65535 ||
      !std::isfinite(gripper))
    return usage();

  // Both sockets on the loopback interface only.
  const int rx = ::socket(AF_INET, SOCK_DGRAM, 0);
  const int tx = ::socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in local{};
  local.sin_family = AF_INET;
  local.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  local.sin_port = htons(static_cast<std::uint16_t>(state_port));
  if (rx < 0 || tx < 0 || ::bind(rx, reinterpret_cast<sockaddr*>(&local), sizeof local) != 0) {
    std::fprintf(stderr, "sphere_client: cannot bind 127.0.0.1:%d: %s\n", state_port,
                 std::strerror(errno));
    return 1;
  }
  sockaddr_in self{};
  self.sin_family = AF_INET;
  self.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  to.sin_port = htons(static_cast<std::uint16_t>(command_port));
  if (::bind(tx, reinterpret_cast<sockaddr*>(&self), sizeof self) != 0 ||
      ::connect(tx, reinterpret_cast<sockaddr*>(&to), sizeof to) != 0) {
    std::fprintf(stderr, "sphere_client: cannot connect to 127.0.0.1:%d: %s\n", command_port,
                 std::strerror(errno));
    return 1;
  }
  std::FILE* log = log_path != nullptr ? std::fopen(log_path, "w") : nullptr;
  if (log_path != nullptr && log == nullptr) {
    std::fprintf(stderr, "sphere_client: cannot write %s\n", log_path);
    return 1;
  }
  if (log != nullptr)
    std::fprintf(log,
                 "seq,t_mono,flags,x,y,z,applied_fx,applied_fy,applied_fz,sent_fx,sent_fy,"
                 "sent_fz\n");

  unsigned char in[1024];
  unsigned char out[kCommandSize];
  unsigned long long received = 0, rejected = 0, sent = 0, failed = 0, contact = 0;
  double max_force = 0.0;
  const double end = monotonic() + duration;
  double last_packet = 0.0;
  for (;;) {
    const double now = monotonic();
    const double left = end - now;
    if (left <= 0.0 || (last_packet > 0.0 && now - last_packet > 0.5)) break;
    pollfd p{rx, POLLIN, 0};
    const int ms = static_cast<int>(std::ceil(std::fmin(left, 0.05) * 1e3));
    if (::poll(&p, 1, ms) <= 0) continue;
    const ssize_t n = ::recv(rx, in, sizeof in, 0);
    if (n < 0) continue;
    // The preamble first: magic "HPTS", version 1, size 408.
    if (static_cast<std::size_t>(n) != kStateSize || std::memcmp(in, "HPTS", 4) != 0 ||
        getU16(in + 4) != 1 || getU16(in + 6) != kStateSize) {
      ++rejected;
      continue;
    }
    ++received;
    last_packet = monotonic();
    const std::uint64_t seq = getU64(in + 8);
    const double t_mono = getF64(in + 32);
    const std::uint16_t flags = getU16(in + 42);
    double x[3], applied[3];
    for (int i = 0; i < 3; ++i) {
      x[i] = getF64(in + 216 + 8 * i);
      applied[i] = getF64(in + 360 + 8 * i);
    }
    // The sphere's contact force.
    double f[3] = {0.0, 0.0, 0.0};
    const bool handle_valid = (flags & 0x2) != 0;
    if (relative && handle_valid) {
      for (int i = 0; i < 3; ++i)
        center[i] += x[i];
      relative = false;
    }
    if (relative) continue;
    const double dx = x[0] - center[0], dy = x[1] - center[1], dz = x[2] - center[2];
    const double dist = std::sqrt(dx * dx + dy * dy + dz * dz);
    if (handle_valid && dist > 1e-9 && dist < radius) {
      const double s = stiffness * (radius - dist) / dist;
      f[0] = s * dx;
      f[1] = s * dy;
      f[2] = s * dz;
      ++contact;
      max_force = std::fmax(max_force, stiffness * (radius - dist));
    }
    std::memcpy(out, "HPTC", 4);
    putU16(out + 4, 1);
    putU16(out + 6, kCommandSize);
    putU64(out + 8, seq + 1);  // increasing, never 0
    putF64(out + 16, stamp_sample ? t_mono : monotonic());
    for (int i = 0; i < 3; ++i) {
      putF64(out + 24 + 8 * i, f[i]);
      putF64(out + 48 + 8 * i, 0.0);
    }
    putF64(out + 72, gripper);  // the gripper force [N]
    if (::send(tx, out, sizeof out, 0) == static_cast<ssize_t>(sizeof out))
      ++sent;
    else
      ++failed;
    if (log != nullptr)
      std::fprintf(log, "%llu,%.9f,%u,%.12g,%.12g,%.12g,%.12g,%.12g,%.12g,%.12g,%.12g,%.12g\n",
                   static_cast<unsigned long long>(seq), t_mono, static_cast<unsigned>(flags), x[0],
                   x[1], x[2], applied[0], applied[1], applied[2], f[0], f[1], f[2]);
  }
  if (log != nullptr) std::fclose(log);
  ::close(rx);
  ::close(tx);
  std::printf(
      "{\"received\":%llu,\"rejected\":%llu,\"sent\":%llu,\"send_failed\":%llu,"
      "\"contact\":%llu,\"max_force_n\":%.6g,\"center\":[%.17g,%.17g,%.17g]}\n",
      received, rejected, sent, failed, contact, max_force, center[0], center[1], center[2]);
  return 0;
}
