// SPDX-License-Identifier: MIT
#pragma once
// The command options of run: --command SPEC, repeatable: a UDP command port (json:HOST:PORT
// or bin:HOST:PORT, loopback unless --allow-remote) and/or dds (the DDS topic
// rt/hapticon/wrench_command, --dds-domain, --dds-config). CommandPort owns the receivers, one
// CommandArbiter into the engine's external wrench slot with a source per receiver (one source
// at a time), and a monitor on its own telemetry subscription that measures, for each command
// the engine took, the latency from the client's send (t_send) to the torque written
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

#include "dds_options.hpp"
#include "hapticon/core/engine/engine.hpp"
#include "hapticon/stream/command_arbiter.hpp"
#include "hapticon/stream/command_receiver.hpp"
#include "hapticon/stream/endpoint.hpp"

namespace hapticon::cli {

struct CommandOptions {
  std::vector<std::string> specs;  // --command
};

struct CommandTargets {
  std::optional<stream::Endpoint> udp;
  bool dds = false;
  bool any() const { return udp.has_value() || dds; }
};

void addCommandOptions(CLI::App* sub, CommandOptions& o);

// The command sources of --command (at most one UDP endpoint and dds once); CliError
// ("--command: ...") on bad input.
CommandTargets parseCommandOptions(const CommandOptions& o, bool allow_remote);

class CommandPort {
 public:
  // Binds the receivers and subscribes the monitor; std::runtime_error (or CliError for the
  // DDS options) when any cannot.
  CommandPort(core::Engine& engine, const CommandTargets& at, const DdsCliOptions& dds = {});
  ~CommandPort();
  CommandPort(const CommandPort&) = delete;
  CommandPort& operator=(const CommandPort&) = delete;

  void start();
  void stop();  // after the engine has stopped: drains the last samples
  // {"endpoint", "format", "datagrams", "accepted", "dropped": {...}, "client": {...},
  //  "engine": {"accepted", "stale", "timeouts", "fading_cycles"}, "latency_us": {...},
  //  "sources": [{"name", "posted", "refused"}]}: the receiver's fields are the UDP port's, or
  // the DDS topic's without one ("format": "dds"); with both, "dds" holds the DDS topic's.
  nlohmann::json report() const;
  // The arbiter its receivers post through, for another source of the run (--scene).
  stream::CommandArbiter& arbiter() { return *arbiter_; }

 private:
  struct DdsSide;
  void monitor();
  void take(const core::TelemetrySample& s);

  std::optional<stream::Endpoint> endpoint_;
  std::unique_ptr<core::TelemetrySubscription> sub_;
  std::unique_ptr<stream::CommandArbiter> arbiter_;
  std::unique_ptr<stream::CommandReceiver> receiver_;
  std::unique_ptr<DdsSide> dds_;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  // Monitor thread (read by report() after stop()).
  std::vector<double> latencies_;  // t_written - t_send [s] of the commands taken
  core::ExternalWrenchTelemetry last_;
  std::uint64_t fading_cycles_ = 0;
  std::uint64_t samples_ = 0;
};

}  // namespace hapticon::cli
