// SPDX-License-Identifier: MIT
#include "stream_options.hpp"

#include <cmath>

#include "cli_app.hpp"
#include "dds_options.hpp"
#include "hapticon/core/engine/engine.hpp"
#include "option_checks.hpp"

namespace hapticon::cli {

void addStreamOptions(CLI::App* sub, StreamOptions& o) {
  sub->add_option("--stream", o.specs,
                  "Send the device's state to FORMAT:HOST:PORT over UDP, one datagram per cycle "
                  "(repeatable): json (one JSON object, e.g. for PlotJuggler's UDP server) or bin "
                  "(the binary packet of docs/streams.md); HOST 127.0.0.1 or localhost unless "
                  "--allow-remote. Or dds: the state on ROS 2 topics rt/hapticon/{pose, twist, "
                  "accel, joint_states, state} over DDS (--dds-domain, --dds-config)")
      ->type_name("SPEC");
  sub->add_option("--stream-rate", o.rate_hz,
                  "Send at most this many datagrams per second per stream, decimating by device "
                  "time [Hz] (0: every cycle)")
      ->check(finiteIn(0.0, core::kMaxEngineRate,
                       "0 (every cycle) or a positive rate in Hz up to 4000"));
  sub->add_flag("--allow-remote", o.allow_remote,
                "Allow stream and --command addresses outside 127.0.0.0/8 (the state then leaves "
                "this machine, and commands may come from another)");
  sub->add_option("--stream-priority", o.priority,
                  "SCHED_FIFO priority of the streams' thread, 1 to 79: below the engine's 80 "
                  "(0: normal scheduling; refused without the permission, then normal)")
      ->check(helperPriority());
}

std::vector<stream::Endpoint> parseStreamOptions(const StreamOptions& o) {
  if (!(std::isfinite(o.rate_hz) && o.rate_hz >= 0.0)) {
    throw CliError("--stream-rate: expected 0 (every cycle) or a positive rate in Hz, got " +
                   std::to_string(o.rate_hz));
  }
  if (o.priority < 0 || o.priority > kMaxHelperPriority) {
    throw CliError("--stream-priority: expected 0 (normal scheduling) or 1 to " +
                   std::to_string(kMaxHelperPriority) + ", below the engine's 80, got " +
                   std::to_string(o.priority));
  }
  std::vector<stream::Endpoint> out;
  for (const std::string& spec : o.specs) {
    if (isDdsSpec(spec)) {
      requireDds("--stream");
      continue;
    }
    try {
      out.push_back(stream::parseEndpoint(spec, o.allow_remote));
    } catch (const stream::EndpointError& e) {
      throw CliError(std::string("--stream: ") + e.what());
    }
  }
  return out;
}

bool streamsDds(const StreamOptions& o) {
  int n = 0;
  for (const std::string& spec : o.specs)
    n += isDdsSpec(spec) ? 1 : 0;
  if (n > 1) throw CliError("--stream: dds given " + std::to_string(n) + " times, at most once");
  return n == 1;
}

std::unique_ptr<stream::StateStreamer> startStreams(core::Engine& engine,
                                                    const std::vector<stream::Endpoint>& to,
                                                    const StreamOptions& o) {
  if (to.empty()) return nullptr;
  auto sub = engine.subscribe();
  if (!sub) throw std::runtime_error("--stream: no telemetry subscription left for the streams");
  stream::StreamerOptions so;
  so.rt_priority = o.priority;
  auto streamer = std::make_unique<stream::StateStreamer>(std::move(sub), so);
  for (const stream::Endpoint& e : to) {
    try {
      streamer->addStream(e, o.rate_hz);
    } catch (const stream::SocketError& err) {
      throw std::runtime_error(std::string("--stream: ") + err.what());
    }
  }
  return streamer;
}

nlohmann::json streamsJson(const stream::StateStreamer& streamer) {
  nlohmann::json out = nlohmann::json::array();
  for (const stream::StreamStatus& s : streamer.streams()) {
    nlohmann::json j{{"endpoint", s.endpoint.toString()},
                     {"format", std::string(stream::toString(s.endpoint.format))},
                     {"rate_hz", s.rate_hz},
                     {"sent", s.sent},
                     {"failed", s.failed},
                     {"skipped", s.skipped},
                     {"dropped", s.dropped}};
    j["last_error"] = s.last_error.empty() ? nlohmann::json(nullptr) : nlohmann::json(s.last_error);
    j["scheduler"] = streamer.scheduler();
    out.push_back(j);
  }
  return out;
}

}  // namespace hapticon::cli
