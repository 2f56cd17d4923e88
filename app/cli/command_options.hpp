// SPDX-License-Identifier: MIT
#pragma once
// The command-port option of run: --command SPEC (json:HOST:PORT or bin:HOST:PORT, loopback
// unless --allow-remote, the one flag that also governs --stream), and CommandPort, which owns
// the receiver, posting through a CommandArbiter (stream/command_arbiter.hpp, one source: the
// port) into the engine's external wrench slot as the console does, and a monitor on its own telemetry subscription that measures, for each
// command the engine took, the latency from the client's send (t_send) to the torque written
// (ExternalWrenchTelemetry::t_written), both on CLOCK_MONOTONIC.
//
// Threads: CommandPort is built, stopped and reported on the command's thread; the receiver and
// the monitor run on threads of their own.

#include <CLI/CLI.hpp>
#include <atomic>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "hapticon/core/engine/engine.hpp"
#include "hapticon/stream/command_arbiter.hpp"
#include "hapticon/stream/command_receiver.hpp"
#include "hapticon/stream/endpoint.hpp"

namespace hapticon::cli {

struct CommandOptions {
  std::string spec;  // --command
};

void addCommandOptions(CLI::App* sub, CommandOptions& o);

// The endpoint of --command (nullopt when not given); CliError ("--command: ...") on bad input.
std::optional<stream::Endpoint> parseCommandOptions(const CommandOptions& o, bool allow_remote);

class CommandPort {
 public:
  // Binds the receiver and subscribes the monitor; std::runtime_error when either cannot.
  CommandPort(core::Engine& engine, const stream::Endpoint& at);
  ~CommandPort();
  CommandPort(const CommandPort&) = delete;
  CommandPort& operator=(const CommandPort&) = delete;

  void start();
  void stop();  // after the engine has stopped: drains the last samples
  // {"endpoint", "format", "datagrams", "accepted", "dropped": {...}, "client": {...},
  //  "arbiter": {"source", "posted", "refused"},
  //  "engine": {"accepted", "stale", "timeouts", "fading_cycles"}, "latency_us": {...}}.
  nlohmann::json report() const;

 private:
  void monitor();
  void take(const core::TelemetrySample& s);

  stream::Endpoint endpoint_;
  std::unique_ptr<core::TelemetrySubscription> sub_;
  stream::CommandArbiter arbiter_;
  int source_ = 0;  // the port's source in arbiter_
  std::unique_ptr<stream::CommandReceiver> receiver_;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  // Monitor thread (read by report() after stop()).
  std::vector<double> latencies_;  // t_written - t_send [s] of the commands taken
  core::ExternalWrenchTelemetry last_;
  std::uint64_t fading_cycles_ = 0;
  std::uint64_t samples_ = 0;
};

}  // namespace hapticon::cli
