// SPDX-License-Identifier: MIT
// hapticon-cli send-wrench: sends external wrench commands to a command port (run --command),
// once or at a rate for a duration, and prints {"to", "format", "sent", "failed", "first_seq",
// "last_seq", "duration_s"}. Each command carries its send time on CLOCK_MONOTONIC, so the
// console measures the latency to the torque written.

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <string>
#include <thread>
#include <vector>

#include "cli_app.hpp"
#include "dds_options.hpp"
#include "hapticon/stream/command_packet.hpp"
#include "hapticon/stream/endpoint.hpp"
#include "hapticon/stream/udp_socket.hpp"
#include "option_checks.hpp"

#ifdef HAPTICON_WITH_DDS
#include "hapticon/dds/dds_command.hpp"
#endif

namespace hapticon::cli {
namespace {

// The largest first --seq: 2^53, the integers a double holds exactly, so a client's JSON reader
// (JavaScript, Python's json with floats) sees the same seq.
constexpr std::uint64_t kMaxFirstSeq = std::uint64_t(1) << 53;

struct SendOptions {
  std::string to;
  bool allow_remote = false;
  std::vector<double> force{0.0, 0.0, 0.0};   // [N]
  std::vector<double> torque{0.0, 0.0, 0.0};  // [N·m]
  double gripper = 0.0;                       // [N]
  double rate_hz = 0.0;                       // 0: one command
  double duration_s = 1.0;
  std::uint64_t first_seq = 1;
  bool reliable = false;
  DdsCliOptions dds;
};

std::uint64_t commandCount(const SendOptions& o) {
  return o.rate_hz > 0.0 ? std::max<std::uint64_t>(1, std::llround(o.rate_hz * o.duration_s)) : 1;
}

void sleepUntilDue(const SendOptions& o, std::chrono::steady_clock::time_point start,
                   std::uint64_t k) {
  if (o.rate_hz > 0.0) {
    std::this_thread::sleep_until(start + std::chrono::duration_cast<std::chrono::nanoseconds>(
                                              std::chrono::duration<double>(k / o.rate_hz)));
  }
}

#ifdef HAPTICON_WITH_DDS
// send-wrench --to dds: WrenchStamped on rt/hapticon/wrench_command, each stamped with its send
// time on the system clock (ROS time). Waits up to 5 s for the reader to be discovered first.
void sendWrenchDds(CliContext& ctx, const SendOptions& o) {
  if (std::abs(o.gripper) > 0.0) {
    throw CliError("--gripper: a DDS command has no gripper torque (WrenchStamped has no field "
                   "for it); send it to a UDP command port");
  }
  auto domain = openDdsDomain(o.dds);
  std::unique_ptr<dds::DdsWrenchSender> tx;
  try {
    tx = std::make_unique<dds::DdsWrenchSender>(domain, o.reliable);
  } catch (const dds::DdsError& e) {
    throw CliError(std::string("--to dds: ") + e.what());
  }
  const auto wait_start = std::chrono::steady_clock::now();
  while (tx->matchedReaders() == 0 &&
         std::chrono::steady_clock::now() - wait_start < std::chrono::seconds(5)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  const int matched = tx->matchedReaders();
  const std::array<double, 6> w{o.force[0],  o.force[1],  o.force[2],
                                o.torque[0], o.torque[1], o.torque[2]};
  const std::uint64_t count = commandCount(o);
  std::uint64_t sent = 0, failed = 0;
  double first_stamp = 0.0, last_stamp = 0.0;
  const auto start = std::chrono::steady_clock::now();
  for (std::uint64_t k = 0; k < count; ++k) {
    sleepUntilDue(o, start, k);
    double stamp = 0.0;
    (tx->sendNow(w, &stamp) >= 0 ? sent : failed) += 1;
    if (k == 0) first_stamp = stamp;
    last_stamp = stamp;
  }
  nlohmann::json doc;
  doc["to"] = "dds";
  doc["format"] = "dds";
  doc["domain"] = domain->describe();
  doc["topic"] = "rt/hapticon/wrench_command";
  doc["reliable"] = o.reliable;
  doc["matched_readers"] = matched;
  doc["sent"] = sent;
  doc["failed"] = failed;
  doc["first_stamp"] = first_stamp;
  doc["last_stamp"] = last_stamp;
  doc["duration_s"] =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ctx.print(doc);
}
#endif

void checkTriple(const std::vector<double>& v, const char* option, const char* unit) {
  if (v.size() != 3) {
    throw CliError(std::string(option) + ": expected three comma-separated numbers [" + unit +
                   "], got " + std::to_string(v.size()));
  }
  for (double x : v) {
    if (!std::isfinite(x)) throw CliError(std::string(option) + ": expected finite numbers");
  }
}

void sendWrench(CliContext& ctx, const SendOptions& o) {
  checkTriple(o.force, "--force", "N");
  checkTriple(o.torque, "--torque", "N·m");
  if (!std::isfinite(o.gripper)) throw CliError("--gripper: expected a finite number [N]");
  if (!(std::isfinite(o.rate_hz) && o.rate_hz >= 0.0 && o.rate_hz <= 10000.0)) {
    throw CliError("--rate: expected 0 (one command) or a rate up to 10000 Hz, got " +
                   std::to_string(o.rate_hz));
  }
  if (!(std::isfinite(o.duration_s) && o.duration_s > 0.0)) {
    throw CliError("--duration: expected a positive number of seconds, got " +
                   std::to_string(o.duration_s));
  }
  if (isDdsSpec(o.to)) {
    requireDds("--to");
#ifdef HAPTICON_WITH_DDS
    sendWrenchDds(ctx, o);
#endif
    return;
  }
  stream::Endpoint to;
  try {
    to = stream::parseEndpoint(o.to, o.allow_remote);
  } catch (const stream::EndpointError& e) {
    throw CliError(std::string("--to: ") + e.what());
  }
  stream::UdpSocket socket;
  try {
    socket = stream::UdpSocket::sender(to);
  } catch (const stream::SocketError& e) {
    throw CliError(std::string("--to: ") + e.what());
  }
  stream::CommandPacket p;
  for (std::size_t i = 0; i < 3; ++i) {
    p.wrench[i] = o.force[i];
    p.wrench[i + 3] = o.torque[i];
  }
  p.gripper = o.gripper;
  const std::uint64_t count = commandCount(o);
  std::uint64_t sent = 0, failed = 0;
  const auto start = std::chrono::steady_clock::now();
  for (std::uint64_t k = 0; k < count; ++k) {
    sleepUntilDue(o, start, k);
    p.seq = o.first_seq + k;
    p.t_send = stream::monotonicSeconds();
    int err = 0;
    if (to.format == stream::StreamFormat::Binary) {
      stream::CommandBinaryBuffer b;
      stream::encodeCommandBinary(p, b);
      err = socket.send(b);
    } else {
      stream::CommandJsonBuffer b;
      const std::size_t n = stream::encodeCommandJson(p, b);
      err = socket.send(b.data(), n);
    }
    (err == 0 ? sent : failed) += 1;
  }
  nlohmann::json doc;
  doc["to"] = to.toString();
  doc["format"] = std::string(stream::toString(to.format));
  doc["sent"] = sent;
  doc["failed"] = failed;
  doc["first_seq"] = o.first_seq;
  doc["last_seq"] = o.first_seq + count - 1;
  doc["duration_s"] =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ctx.print(doc);
}

}  // namespace

void registerSendWrenchCommands(CLI::App& app, CliContext& ctx) {
  auto o = std::make_shared<SendOptions>();
  CLI::App* sub = app.add_subcommand(
      "send-wrench",
      "Send external wrench commands to a command port (run --command): a wrench at the handle "
      "point in the base frame, once, or at --rate for --duration with increasing seq");
  sub->add_option("--to", o->to,
                  "FORMAT:HOST:PORT of the command port: json or bin, 127.0.0.1 or localhost "
                  "unless --allow-remote, e.g. bin:127.0.0.1:9880; or dds: WrenchStamped on the "
                  "DDS topic rt/hapticon/wrench_command of run --command dds, stamped with the "
                  "send time (--dds-domain, --dds-config)")
      ->required()
      ->type_name("SPEC");
  sub->add_flag("--allow-remote", o->allow_remote,
                "Allow sending to an address outside 127.0.0.0/8");
  sub->add_option("--force", o->force, "fx,fy,fz [N], base frame")
      ->delimiter(',')
      ->check(finiteIn(-1e6, 1e6));
  sub->add_option("--torque", o->torque, "nx,ny,nz [N·m], base frame")
      ->delimiter(',')
      ->check(finiteIn(-1e6, 1e6));
  sub->add_option("--gripper", o->gripper,
                  "Gripper force at the finger pad [N], positive toward opening")
      ->check(finiteIn(-1e6, 1e6));
  sub->add_option("--rate", o->rate_hz, "Send at this rate [Hz] (0: one command)")
      ->check(finiteIn(0.0, 10000.0));
  sub->add_option("--duration", o->duration_s, "With --rate: send for this long [s]")
      ->check(positiveUpTo(1e6));
  sub->add_option("--seq", o->first_seq, "The first command's sequence number (UDP)")
      ->check(unsignedIn(0, kMaxFirstSeq));
  sub->add_flag("--reliable", o->reliable,
                "dds: a reliable writer (ROS 2's default QoS) instead of best effort");
  addDdsOptions(sub, o->dds);
  sub->callback([&ctx, o] { ctx.action = [&ctx, o] { sendWrench(ctx, *o); }; });
}

}  // namespace hapticon::cli
