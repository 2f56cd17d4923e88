// SPDX-License-Identifier: MIT
#pragma once
// The state-stream options of the commands that run the engine (run): --stream SPEC
// (repeatable), --stream-rate HZ, --allow-remote, and the helpers that start the streams and
// report them, so the command itself only wires them.

#include <CLI/CLI.hpp>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "hapticon/core/engine/engine.hpp"
#include "hapticon/stream/endpoint.hpp"
#include "hapticon/stream/state_streamer.hpp"

namespace hapticon::cli {

struct StreamOptions {
  std::vector<std::string> specs;  // --stream
  double rate_hz = 0.0;            // --stream-rate (0: every cycle)
  bool allow_remote = false;       // --allow-remote
  int priority = 0;                // --stream-priority (0: normal scheduling)
};

void addStreamOptions(CLI::App* sub, StreamOptions& o);

// The UDP endpoints of --stream (a "dds" spec is not one: streamsDds says whether it is there);
// CliError ("--stream: ...", "--stream-rate: ...") on bad input, or for dds in a build without
// the DDS transport.
std::vector<stream::Endpoint> parseStreamOptions(const StreamOptions& o);
// True when --stream dds was given (at most once: CliError otherwise).
bool streamsDds(const StreamOptions& o);

// A streamer on its own subscription of the engine sending to every endpoint (nullptr when there
// is none); std::runtime_error when a socket cannot be opened.
std::unique_ptr<stream::StateStreamer> startStreams(core::Engine& engine,
                                                    const std::vector<stream::Endpoint>& to,
                                                    const StreamOptions& o);

// [{"endpoint", "format", "rate_hz", "sent", "failed", "skipped", "dropped", "last_error",
//   "scheduler"}].
nlohmann::json streamsJson(const stream::StateStreamer& streamer);

}  // namespace hapticon::cli
