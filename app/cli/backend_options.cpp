// SPDX-License-Identifier: MIT
#include "backend_options.hpp"

#include <filesystem>
#include <stdexcept>

#include "cli_app.hpp"
#include "hapticon/core/recording/recording_csv.hpp"
#include "hapticon/device/backends.hpp"
#include "option_checks.hpp"

namespace hapticon::cli {

void addBackendOptions(CLI::App* sub, BackendOptions& o) {
  sub->add_option("--plant-device", o.plant_device,
                  "sim: the unit the simulated plant and its encoders follow (an as-built "
                  "description: offsets, masses, gravity, springs, friction); the engine, the "
                  "estimators and the control law know only --device");
  sub->add_option("--can", o.can,
                  "canopen: CAN endpoints, one per bus of the mapping, comma-separated "
                  "(can0, vcan0, unix:PATH)");
  sub->add_option("--can-mapping", o.can_mapping,
                  "canopen: CAN mapping file (default: the description's \"can\" section, else "
                  "reference-canopen.json)");
  sub->add_flag("--can-lockstep", o.can_lockstep,
                "canopen: time by SYNC count and a long TPDO wait (with hapticon-devsim "
                "--lockstep: immune to the emulator's scheduling)");
  sub->add_option("--tpdo-wait-ms", o.tpdo_wait_ms,
                  "canopen: wait for the drives' TPDOs after each SYNC [ms] (default 0.6 period; "
                  "lock-step 300)")
      ->check(positiveUpTo(1000.0));
  sub->add_option("--max-missed", o.max_missed,
                  "canopen: consecutive SYNCs a drive may miss (late samples: the engine runs on "
                  "its prediction and ramps the torque toward zero) before the fault 'TPDO "
                  "missing' (default: the count within 2 ms, 2 at 1 kHz, 4 at 2 kHz; 0: fault at "
                  "the first)")
      ->check(integerIn(0, 1000));
}

void addReplayOptions(CLI::App* sub, BackendOptions& o) {
  sub->add_option("--input", o.input,
                  "replay: the recording to play (the simulate CSV format or a --record file; "
                  "its rate replaces --rate)");
  sub->add_option("--speed", o.speed,
                  "replay: wall-clock pace, 0.1 to 10 (1: the recording's own timing; free run "
                  "ignores it)")
      ->check(finiteIn(0.1, 10.0));
  sub->add_flag("--loop", o.loop,
                "replay: start over at the end (the estimators restart); needs --duration");
}

Backend makeBackendOrFail(const core::DeviceModel& model, double rate_hz, std::uint64_t seed,
                          const BackendOptions& o, bool scenario_controller,
                          const std::string& command) {
  device::registerBuiltinBackends();
  core::DeviceBackendConfig cfg;
  cfg.rate_hz = rate_hz;
  cfg.seed = seed;
  Backend out;
  if (!o.plant_device.empty() && o.backend != "sim") {
    throw CliError("--plant-device: only the sim backend simulates a plant (the device is '" +
                   o.backend + "'; hapticon-devsim takes --plant-device for canopen)");
  }
  if (o.backend == "sim") {
    cfg.options["scenario"] = o.scenario;
    cfg.options["scenario_controller"] = scenario_controller ? "1" : "0";
    if (!o.plant_device.empty()) cfg.options["plant_device"] = o.plant_device;
  }
  if (o.backend == "replay") {
    if (o.input.empty())
      throw CliError("--input: the replay device needs a recording (--input FILE.csv)");
    cfg.options["input"] = o.input;
    cfg.options["speed"] = std::to_string(o.speed);
    cfg.options["loop"] = o.loop ? "1" : "0";
  } else if (!o.input.empty()) {
    throw CliError("--input: only the replay device plays a recording (the device is '" +
                   o.backend + "')");
  }
  if (o.backend == "canopen") {
    if (!o.can.empty()) cfg.options["can"] = o.can;
    if (o.can_lockstep) cfg.options["lockstep"] = "1";
    if (o.tpdo_wait_ms > 0.0) cfg.options["tpdo_wait_ms"] = std::to_string(o.tpdo_wait_ms);
    if (o.max_missed >= 0) cfg.options["max_missed"] = std::to_string(o.max_missed);
    out.can_mapping = o.can_mapping;
    if (out.can_mapping.empty() && model.can.json.empty()) {
      out.can_mapping = (std::filesystem::path(core::referenceDevicePath()).parent_path() /
                         "reference-canopen.json")
                            .string();
    }
    if (!out.can_mapping.empty()) cfg.options["mapping"] = out.can_mapping;
  }
  try {
    out.device = core::makeDeviceBackend(o.backend, model, cfg);
  } catch (const core::DeviceModelError& e) {
    throw CliError(std::string("--plant-device: ") + e.what());
  } catch (const core::RecordingCsvError& e) {
    throw CliError(std::string("--input: ") + e.what());
  } catch (const std::invalid_argument& e) {
    throw CliError(command + ": " + e.what());
  }
  return out;
}

}  // namespace hapticon::cli
