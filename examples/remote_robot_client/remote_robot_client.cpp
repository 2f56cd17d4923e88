// SPDX-License-Identifier: MIT
// remote_robot_client: a stand-alone remote robot for Hapticon (plain C++ and POSIX sockets, no
// Hapticon header or library), the template to adapt to a real robot. It reads the binary state
// stream (run --stream bin:...), moves a simulated 3-DoF end effector toward the handle's
// position (a PD controller on a 1 kg point mass), against a stiff wall under its start, and
// sends the contact force back through the command port (run --command bin:...) for every state
// packet (docs/teleoperation.md, "The example client").
//
// It carries the robot's half of the passivity layer: the operator's energy into the network,
// E_in = sum of -f_k·(x_{k+1} - x_k) over the handle's samples (the force rendered in a cycle
// times the handle's displacement to the next: both are in the state packet), bounds the energy
// the reference's steps may deliver against the contact force, E_out = sum of -f_e·step; a step
// that would take more is shortened along the force. The drift this leaves is closed again
// whenever the step does not push against the contact force (in free motion: always).
//
//   remote_robot_client --state-port 9870 --command-port 9880 [--duration 10]
//                       [--wall-depth 0.01] [--wall-stiffness 10000] [--no-passivity]
//                       [--stamp]
//
// --wall-depth: the wall's surface below the handle's first position [m]; negative puts the start
// inside the wall (a test's known contact).
// --stamp: each command's t_send is the time of sending; by default it is 0 (unknown), which
// the command port accepts from behind a delaying relay (a stamped command older than 20 ms is
// dropped as stale). It ends after --duration seconds, or 0.5 s after the stream stops, and
// prints one JSON line: {"received", "rejected", "sent", "send_failed", "contact_packets",
// "max_force_n", "master_in_j", "robot_out_j", "limited_steps", "drift_m", "position": [...]}.

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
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

struct V3 {
  double x = 0, y = 0, z = 0;
};
V3 operator+(V3 a, V3 b) {
  return {a.x + b.x, a.y + b.y, a.z + b.z};
}
V3 operator-(V3 a, V3 b) {
  return {a.x - b.x, a.y - b.y, a.z - b.z};
}
V3 operator*(double s, V3 a) {
  return {s * a.x, s * a.y, s * a.z};
}
double dot(V3 a, V3 b) {
  return a.x * b.x + a.y * b.y + a.z * b.z;
}
double norm(V3 a) {
  return std::sqrt(dot(a, a));
}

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
V3 getV3(const unsigned char* p) {
  return {getF64(p), getF64(p + 8), getF64(p + 16)};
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

// The robot: a point mass under a PD toward its reference, a one-sided wall along -x.
struct Robot {
  double mass = 1.0, friction = 2.0, kp = 1500.0, kd = 100.0;
  double wall_x = -0.01, wall_k = 10000.0, wall_b = 5.0;
  V3 x, v, reference, contact;

  V3 wallForce(V3 p, V3 vel) const {
    const double d = wall_x - p.x;
    if (d <= 0.0) return {};
    return {std::fmax(0.0, wall_k * d - wall_b * vel.x), 0.0, 0.0};
  }
  // Advances dt [s] in 1 ms sub-steps (semi-implicit Euler, the PD force held per sub-step).
  void advance(double dt, V3 reference_velocity) {
    const int n = static_cast<int>(std::ceil(dt / 1e-3));
    const double h = n > 0 ? dt / n : 0.0;
    for (int i = 0; i < n; ++i) {
      const V3 f =
          kp * (reference - x) + kd * (reference_velocity - v) + wallForce(x, v) - friction * v;
      v = v + (h / mass) * f;
      x = x + h * v;
    }
    contact = wallForce(x, v);
  }
};

// The robot's half of the passivity layer and the drift compensator.
struct PassivityHalf {
  bool on = true;
  double master_in = 0.0, robot_out = 0.0;
  unsigned long long limited = 0;

  void observeMaster(V3 f_prev, V3 x_prev, V3 x_now) {
    const double w = dot(f_prev, x_now - x_prev);  // the network's work on the hand
    if (w < 0.0) master_in -= w;
  }
  // A step of the reference against the contact force f, shortened to the energy available.
  V3 limit(V3 step, V3 f) {
    const double out = -dot(f, step);
    const double available = std::fmax(0.0, master_in - robot_out);
    const double f2 = dot(f, f);
    if (on && out > available && f2 > 0.0) {
      step = step + ((out - available) / f2) * f;
      ++limited;
    }
    robot_out += std::fmax(0.0, -dot(f, step));
    return step;
  }
};

// The compensator's step toward the target: 0.2 s time constant, at most 50 mm/s per dt, never
// against the contact force.
V3 compensation(V3 drift, V3 f, double dt) {
  V3 c = (dt / 0.2) * drift;
  const double n = norm(c), cap = 0.05 * dt;
  if (n > cap) c = (cap / n) * c;
  const double fn = norm(f);
  if (fn > 0.0) {
    const V3 u = (1.0 / fn) * f;
    const double along = dot(c, u);
    if (along < 0.0) c = c - along * u;
  }
  return c;
}

int usage() {
  std::fprintf(stderr,
               "usage: remote_robot_client --state-port P --command-port Q [--duration s] "
               "[--wall-depth m] [--wall-stiffness N/m] [--no-passivity] [--stamp]\n");
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  int state_port = 0, command_port = 0;
  double duration = 10.0, wall_depth = 0.01, wall_k = 10000.0;
  bool passivity = true, stamp = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--no-passivity" || a == "--stamp") {
      (a == "--stamp" ? stamp : passivity) = a == "--stamp";
      continue;
    }
    const char* v = i + 1 < argc ? argv[i + 1] : nullptr;
    if (v == nullptr) return usage();
    ++i;
    if (a == "--state-port")
      state_port = std::atoi(v);
    else if (a == "--command-port")
      command_port = std::atoi(v);
    else if (a == "--duration")
      duration = std::atof(v);
    else if (a == "--wall-depth")
      wall_depth = std::atof(v);
    else if (a == "--wall-stiffness")
      wall_k = std::atof(v);
    else
      return usage();
  }
  if (state_port <= 0 || state_port > 65535 || command_port <= 0 || command_port > 65535 ||
      !(duration > 0.0 && duration <= 3600.0) || !(wall_depth > -0.05 && wall_depth < 1.0) ||
      !(wall_k > 0.0 && wall_k <= 1e6))
    return usage();

  // Both sockets on the loopback interface only.
  const int rx = ::socket(AF_INET, SOCK_DGRAM, 0);
  const int tx = ::socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in local{};
  local.sin_family = AF_INET;
  local.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  local.sin_port = htons(static_cast<std::uint16_t>(state_port));
  if (rx < 0 || tx < 0 || ::bind(rx, reinterpret_cast<sockaddr*>(&local), sizeof local) != 0) {
    std::fprintf(stderr, "remote_robot_client: cannot bind 127.0.0.1:%d: %s\n", state_port,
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
    std::fprintf(stderr, "remote_robot_client: cannot connect to 127.0.0.1:%d: %s\n", command_port,
                 std::strerror(errno));
    return 1;
  }

  Robot robot;
  robot.wall_x = -wall_depth;
  robot.wall_k = wall_k;
  PassivityHalf half;
  half.on = passivity;
  bool registered = false;
  std::uint64_t last_seq = 0;
  double last_t = 0.0;
  V3 origin, last_x, last_f, commanded;
  unsigned long long received = 0, rejected = 0, sent = 0, failed = 0, contact = 0;
  double max_force = 0.0;
  unsigned char in[1024];
  unsigned char out[kCommandSize];
  const double end = monotonic() + duration;
  double last_packet = 0.0;
  for (;;) {
    const double now = monotonic();
    const double left = end - now;
    if (left <= 0.0 || (last_packet > 0.0 && now - last_packet > 0.5)) break;
    pollfd p{rx, POLLIN, 0};
    if (::poll(&p, 1, static_cast<int>(std::ceil(std::fmin(left, 0.05) * 1e3))) <= 0) continue;
    const ssize_t n = ::recv(rx, in, sizeof in, 0);
    if (n < 0) continue;
    // The preamble first: magic "HPTS", version 1, size 408; then seq newer than the last.
    if (static_cast<std::size_t>(n) != kStateSize || std::memcmp(in, "HPTS", 4) != 0 ||
        getU16(in + 4) != 1 || getU16(in + 6) != kStateSize ||
        (registered && getU64(in + 8) <= last_seq) || (getU16(in + 42) & 0x2) == 0) {
      ++rejected;
      continue;
    }
    ++received;
    last_packet = monotonic();
    const std::uint64_t seq = getU64(in + 8);
    const double t = getF64(in + 24);
    const V3 x = getV3(in + 216), f = getV3(in + 360);
    if (!registered) {  // the handle's first position is the robot's start
      origin = x;
      registered = true;
      last_t = t;
    } else {
      half.observeMaster(last_f, last_x, x);
    }
    const V3 target = x - origin;
    // The reference's step: the handle's motion since the last packet, the drift compensator's
    // step, both through the passivity half.
    const double dt = std::fmin(std::fmax(t - last_t, 0.0), 0.01);
    V3 step = target - commanded;
    if (passivity)
      step = half.limit(step + compensation(commanded - robot.reference, robot.contact, dt),
                        robot.contact);
    else
      step = target - robot.reference;
    robot.reference = robot.reference + step;
    commanded = target;
    robot.advance(dt, dt > 0.0 ? (1.0 / dt) * step : V3{});
    last_seq = seq;
    last_t = t;
    last_x = x;
    last_f = f;
    const double fc = norm(robot.contact);
    if (fc > 0.0) ++contact;
    max_force = std::fmax(max_force, fc);

    std::memcpy(out, "HPTC", 4);
    putU16(out + 4, 1);
    putU16(out + 6, kCommandSize);
    putU64(out + 8, seq + 1);  // increasing, never 0
    putF64(out + 16, stamp ? monotonic() : 0.0);
    putF64(out + 24, robot.contact.x);
    putF64(out + 32, robot.contact.y);
    putF64(out + 40, robot.contact.z);
    for (int i = 3; i < 6; ++i)
      putF64(out + 24 + 8 * i, 0.0);
    putF64(out + 72, 0.0);  // no gripper force
    if (::send(tx, out, sizeof out, 0) == static_cast<ssize_t>(sizeof out))
      ++sent;
    else
      ++failed;
  }
  ::close(rx);
  ::close(tx);
  const V3 target = last_x - origin;
  std::printf(
      "{\"received\":%llu,\"rejected\":%llu,\"sent\":%llu,\"send_failed\":%llu,"
      "\"contact_packets\":%llu,\"max_force_n\":%.6g,\"master_in_j\":%.9g,\"robot_out_j\":%.9g,"
      "\"limited_steps\":%llu,\"drift_m\":%.9g,\"position\":[%.9g,%.9g,%.9g]}\n",
      received, rejected, sent, failed, contact, max_force, half.master_in, half.robot_out,
      half.limited, norm(target - robot.reference), robot.x.x, robot.x.y, robot.x.z);
  return 0;
}
