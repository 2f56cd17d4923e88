// SPDX-License-Identifier: MIT
#pragma once
// The device backend of the commands that run the engine (run, calibrate, calibration-check):
// the options that choose it and the one function that builds it, so every command reads them
// the same way.

#include <CLI/CLI.hpp>
#include <cstdint>
#include <memory>
#include <string>

#include "hapticon/core/engine/device_io.hpp"
#include "hapticon/core/model/device_model.hpp"

namespace hapticon::cli {

struct BackendOptions {
  std::string backend = "sim";
  std::string scenario = "static";  // sim
  std::string plant_device;         // sim: the as-built unit the plant follows (empty: --device)
  std::string can;                  // canopen: endpoints, one per bus
  bool can_lockstep = false;        // canopen: time by SYNC count, long TPDO wait
  double tpdo_wait_ms = -1.0;       // canopen: TPDO wait budget (< 0: the backend's default)
  int max_missed = -1;              // canopen: missed-sample tolerance (< 0: the backend's, 2 ms)
  std::string can_mapping;          // canopen: mapping file (default: description's, else reference)
  std::string input;                // replay: the recording (CSV)
  double speed = 1.0;               // replay: wall-clock pace, 0.1 to 10
  bool loop = false;                // replay: start over at the end
};

struct Backend {
  std::unique_ptr<core::DeviceIo> device;
  std::string can_mapping;  // the mapping file used (canopen), empty otherwise
};

// Adds --plant-device and the canopen options (--can, --can-mapping, --can-lockstep,
// --tpdo-wait-ms, --max-missed) to a subcommand; the backend and scenario options stay the
// command's own.
void addBackendOptions(CLI::App* sub, BackendOptions& o);

// Adds the replay options (--input, --speed, --loop) to a subcommand.
void addReplayOptions(CLI::App* sub, BackendOptions& o);

// Builds the backend; CliError ("<command>: ...", "--plant-device: ...", "--input: FILE: line
// L, column C (name): ...") on bad input.
Backend makeBackendOrFail(const core::DeviceModel& model, double rate_hz, std::uint64_t seed,
                          const BackendOptions& o, bool scenario_controller,
                          const std::string& command);

}  // namespace hapticon::cli
