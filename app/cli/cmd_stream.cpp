// SPDX-License-Identifier: MIT
// hapticon-cli stream-echo: listens to a state stream (run --stream, the console's Streams tab)
// and prints a JSON summary of what arrived: datagrams, accepted packets, malformed ones by
// reason, packets lost (gaps in seq), late ones, and the latency from the cycle's encoder read
// (t_mono) to the receipt here, on CLOCK_MONOTONIC (the sender on the same machine). --out
// writes the accepted packets as CSV.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "cli_app.hpp"
#include "dds_options.hpp"
#include "hapticon/stream/endpoint.hpp"
#include "hapticon/stream/stream_receiver.hpp"
#include "option_checks.hpp"

#ifdef HAPTICON_WITH_DDS
#include "hapticon/dds/dds_state_receiver.hpp"
#endif

namespace hapticon::cli {
namespace {

struct EchoOptions {
  std::string listen;
  bool allow_remote = false;
  std::string out;
  double duration_s = 10.0;
  std::uint64_t count = 0;
  DdsCliOptions dds;
};

struct Received {
  stream::StatePacket packet;
  double receipt_mono = 0.0;
};

// Nearest-rank percentile of sorted values.
double percentile(const std::vector<double>& sorted, double p) {
  const auto n = static_cast<double>(sorted.size());
  const auto rank = static_cast<std::size_t>(std::max(1.0, std::ceil(p * n)));
  return sorted[std::min(rank, sorted.size()) - 1];
}

void writeReceivedCsv(std::ostream& f, const std::vector<Received>& rows) {
  f.precision(17);
  f << "seq,cycle,t,t_mono,receipt_mono,latency_us,state,fault,flags,valid";
  for (const char* v : {"q", "qd", "qdd"}) {
    for (int i = 1; i <= 7; ++i)
      f << ',' << v << i;
  }
  f << ",x,y,z,qx,qy,qz,qw,vx,vy,vz,wx,wy,wz,ax,ay,az,gripper_angle,gripper_rate"
       ",fx,fy,fz,nx,ny,nz\n";
  const auto put = [&f](const auto& a) {
    for (double v : a)
      f << ',' << v;
  };
  for (const Received& r : rows) {
    const stream::StatePacket& p = r.packet;
    f << p.seq << ',' << p.cycle << ',' << p.t << ',' << p.t_mono << ',' << r.receipt_mono << ','
      << (r.receipt_mono - p.t_mono) * 1e6 << ',' << int(p.state) << ',' << int(p.fault) << ','
      << p.flags << ',' << (p.valid() ? 1 : 0);
    put(p.q);
    put(p.qd);
    put(p.qdd);
    put(p.position);
    put(p.quaternion);
    put(p.velocity);
    put(p.angular_velocity);
    put(p.acceleration);
    f << ',' << p.gripper_angle << ',' << p.gripper_rate;
    put(p.wrench_applied);
    f << '\n';
  }
}

nlohmann::json latencyJson(std::vector<double> lat) {
  if (lat.empty()) return nullptr;
  std::sort(lat.begin(), lat.end());
  return {{"count", lat.size()},
          {"p50", percentile(lat, 0.50) * 1e6},
          {"p99", percentile(lat, 0.99) * 1e6},
          {"max", lat.back() * 1e6}};
}

#ifdef HAPTICON_WITH_DDS
// stream-echo --listen dds: the five DDS topics joined into the state packets they came from.
void ddsEcho(CliContext& ctx, const EchoOptions& o) {
  auto domain = openDdsDomain(o.dds);
  std::unique_ptr<dds::DdsStateReceiver> rx;
  try {
    rx = std::make_unique<dds::DdsStateReceiver>(domain);
  } catch (const dds::DdsError& e) {
    throw CliError(std::string("--listen dds: ") + e.what());
  }
  std::vector<Received> rows;
  std::uint64_t first_seq = 0;
  std::uint64_t last_seq = 0;
  const auto start = std::chrono::steady_clock::now();
  const auto elapsed = [&start] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };
  for (;;) {
    const double left = o.duration_s - elapsed();
    if (left <= 0.0) break;
    if (o.count > 0 && rx->counts().accepted >= o.count) break;
    dds::DdsStateSample s;
    if (rx->receive(std::min(left, 0.05), s) != dds::DdsStateReceiver::Result::Sample) continue;
    if (rx->counts().accepted == 1) first_seq = s.packet.seq;
    last_seq = s.packet.seq;
    if (!o.out.empty()) rows.push_back({s.packet, s.receipt_mono});
  }
  const double listened = elapsed();
  const dds::DdsReceiverCounts& c = rx->counts();
  nlohmann::json doc;
  doc["listen"] = "dds";
  doc["format"] = "dds";
  doc["domain"] = domain->describe();
  doc["duration_s"] = listened;
  doc["messages"] = {{"pose", c.messages[0]},         {"twist", c.messages[1]},
                     {"accel", c.messages[2]},        {"joint_states", c.messages[3]},
                     {"state", c.messages[4]}};
  doc["received"] = c.accepted;
  doc["malformed"] = {{"total", c.malformed}};
  if (!rx->lastError().empty()) doc["last_error"] = rx->lastError();
  doc["incomplete"] = c.incomplete;
  doc["lost"] = c.lost;
  doc["late"] = c.late;
  doc["restarts"] = c.restarts;
  doc["first_seq"] = c.accepted ? nlohmann::json(first_seq) : nlohmann::json(nullptr);
  doc["last_seq"] = c.accepted ? nlohmann::json(last_seq) : nlohmann::json(nullptr);
  doc["latency_us"] = latencyJson(rx->latencies());
  if (!o.out.empty()) {
    writeCsvOrFail(o.out, [&rows](std::ostream& f) { writeReceivedCsv(f, rows); });
    doc["out"] = {{"file", o.out}, {"rows", rows.size()}};
  }
  ctx.print(doc);
}
#endif

void streamEcho(CliContext& ctx, const EchoOptions& o) {
  if (!(std::isfinite(o.duration_s) && o.duration_s > 0.0)) {
    throw CliError("--duration: expected a positive number of seconds, got " +
                   std::to_string(o.duration_s));
  }
  if (isDdsSpec(o.listen)) {
    requireDds("--listen");
#ifdef HAPTICON_WITH_DDS
    ddsEcho(ctx, o);
#endif
    return;
  }
  stream::Endpoint at;
  try {
    at = stream::parseEndpoint(o.listen, o.allow_remote);
  } catch (const stream::EndpointError& e) {
    throw CliError(std::string("--listen: ") + e.what());
  }
  std::unique_ptr<stream::StreamReceiver> rx;
  try {
    rx = std::make_unique<stream::StreamReceiver>(at);
  } catch (const stream::SocketError& e) {
    throw CliError(std::string("--listen: ") + e.what());
  }

  std::vector<Received> rows;
  std::uint64_t first_seq = 0;
  std::uint64_t last_seq = 0;
  const auto start = std::chrono::steady_clock::now();
  const auto elapsed = [&start] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };
  for (;;) {
    const double left = o.duration_s - elapsed();
    if (left <= 0.0) break;
    if (o.count > 0 && rx->counts().accepted >= o.count) break;
    stream::StatePacket p;
    double receipt = 0.0;
    const auto r = rx->receive(std::min(left, 0.05), p, receipt);
    if (r == stream::StreamReceiver::Result::Error) {
      throw std::runtime_error("stream-echo: receiving on '" + at.toString() + "' failed");
    }
    if (r != stream::StreamReceiver::Result::Packet) continue;
    if (rx->counts().accepted == 1) first_seq = p.seq;
    last_seq = p.seq;
    if (!o.out.empty()) rows.push_back({p, receipt});
  }
  const double listened = elapsed();

  const stream::ReceiverCounts& c = rx->counts();
  nlohmann::json malformed = {{"total", c.rejectedTotal()}};
  for (std::size_t i = 1; i < stream::kDecodeErrorCount; ++i) {
    malformed[std::string(stream::toString(static_cast<stream::DecodeError>(i)))] = c.rejected[i];
  }
  nlohmann::json doc;
  doc["listen"] = at.toString();
  doc["format"] = std::string(stream::toString(at.format));
  doc["duration_s"] = listened;
  doc["datagrams"] = c.datagrams;
  doc["received"] = c.accepted;
  doc["malformed"] = malformed;
  doc["lost"] = c.lost;
  doc["late"] = c.late;
  doc["restarts"] = c.restarts;
  doc["first_seq"] = c.accepted ? nlohmann::json(first_seq) : nlohmann::json(nullptr);
  doc["last_seq"] = c.accepted ? nlohmann::json(last_seq) : nlohmann::json(nullptr);
  doc["latency_us"] = latencyJson(rx->latencies());
  if (!o.out.empty()) {
    writeCsvOrFail(o.out, [&rows](std::ostream& f) { writeReceivedCsv(f, rows); });
    doc["out"] = {{"file", o.out}, {"rows", rows.size()}};
  }
  ctx.print(doc);
}

}  // namespace

void registerStreamCommands(CLI::App& app, CliContext& ctx) {
  auto o = std::make_shared<EchoOptions>();
  CLI::App* sub = app.add_subcommand(
      "stream-echo",
      "Listen to a state stream (run --stream, the console's Streams tab) and print a JSON "
      "summary: {\"received\", \"malformed\": {\"total\", by reason}, \"lost\" (gaps in seq), "
      "\"late\", \"latency_us\": {\"p50\", \"p99\", \"max\"} (the cycle's device read to the "
      "receipt here, on CLOCK_MONOTONIC: the sender on the same machine), ...}. Ends after "
      "--count packets or --duration seconds, whichever comes first.");
  sub->add_option("--listen", o->listen,
                  "FORMAT:HOST:PORT to listen on: json or bin, 127.0.0.1 or localhost unless "
                  "--allow-remote, e.g. json:127.0.0.1:9870; or dds: the DDS topics of run "
                  "--stream dds (--dds-domain, --dds-config), the five joined per sample")
      ->required()
      ->type_name("SPEC");
  sub->add_flag("--allow-remote", o->allow_remote,
                "Allow listening on an address outside 127.0.0.0/8");
  sub->add_option("--out", o->out, "Write the received packets to this CSV file");
  sub->add_option("--duration", o->duration_s, "Listen at most this long [s]")
      ->check(positiveUpTo(1e6));
  sub->add_option("--count", o->count, "Stop after this many packets (0: no limit)")
      ->check(unsignedIn(0, std::numeric_limits<std::uint64_t>::max()));
  addDdsOptions(sub, o->dds);
  sub->callback([&ctx, o] { ctx.action = [&ctx, o] { streamEcho(ctx, *o); }; });
}

}  // namespace hapticon::cli
