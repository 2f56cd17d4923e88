// SPDX-License-Identifier: MIT
// hapticon-cli run: runs the real-time engine headless with a device backend (the simulated
// device now) and prints a JSON report of the run: cycles, deadline misses, period jitter and
// compute time percentiles, the real-time scheduling obtained, faults and the final state.
//
// `run --device NAME` names the backend; it is an option of the `run` subcommand, distinct from
// the global `--device FILE` (the device description), which goes before the subcommand.

#include <chrono>
#include <cmath>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "backend_options.hpp"
#include "cli_app.hpp"
#include "command_options.hpp"
#include "dds_options.hpp"
#include "hapticon/core/engine/device_io.hpp"
#include "hapticon/core/engine/engine.hpp"
#include "hapticon/core/estimation/estimator.hpp"
#include "hapticon/core/recording/recorder.hpp"
#include "hapticon/core/simulation/plant_simulator.hpp"
#include "hapticon/device/backends.hpp"
#include "hapticon/device/canopen/canopen_device.hpp"
#include "hapticon/device/replay/replay_device.hpp"
#include "scene_options.hpp"
#include "stream_options.hpp"

namespace hapticon::cli {
namespace {

struct RunOptions {
  std::string backend = "sim";
  std::string scenario = "static";
  std::uint64_t seed = 1;
  double rate_hz = 1000.0;
  double duration_s = 10.0;
  std::string record;
  std::string estimator;  // empty: the factory's first
  std::string compare;
  std::string preset;  // empty: core::tuningForScenario (paper for the paper scenario), else none
  bool duration_given = false;  // --duration on the command line (replay: else its length)
  bool enable_force = false;
  bool free_run = false;
  bool adapt_with_force = false;
  bool no_realtime = false;
  int priority = 80;
  double spin_us = 0.0;
  BackendOptions dev;      // --plant-device and the canopen options
  StreamOptions streams;   // --stream, --stream-rate, --allow-remote
  CommandOptions command;  // --command (uses --allow-remote too)
  DdsCliOptions dds;       // --dds-domain, --dds-config (--stream dds, --command dds)
  SceneOptions scene;      // --scene, --scene-param
  std::string passivity = "on";  // --passivity: the command path's passivity controller
};

nlohmann::json passivityJson(const core::PassivityStatus& p) {
  return {{"enabled", p.enabled},          {"energy_j", p.energy},
          {"min_energy_j", p.min_energy},  {"dissipated_j", p.dissipated},
          {"active_cycles", p.active_cycles}, {"observations", p.observations}};
}

// The soft joint spring of --enable-force. Joints 1-6: 1 N*m/rad, 0.02 N*m*s/rad (damping rate
// D/J of about 20 1/s on the reference wrist). The gripper, a fiftieth of a wrist joint's inertia
// (2e-5 kg*m^2), gets gains scaled to it, the static scenario's 0.05 N*m/rad and
// 0.001 N*m*s/rad (50 rad/s, damping ratio 0.5, D/J = 50 1/s). The joints' 1 and 0.02 would ask
// the gripper for D/J = 1000 1/s and 224 rad/s, beyond the bandwidth of its velocity estimate
// (the estimators' 1-DoF filter of the gripper): the delayed damping then pumps energy in and
// the gripper rings at about 100 Hz against its 0.15 N*m torque limit, +-0.024 rad, at 1 and
// 4 kHz alike (tests/device/test_engine_sim.cpp).
const core::Vec7 kHoldStiffness = (core::Vec7() << 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 0.05).finished();
const core::Vec7 kHoldDamping =
    (core::Vec7() << 0.02, 0.02, 0.02, 0.02, 0.02, 0.02, 0.001).finished();

nlohmann::json percentiles(const core::Percentiles& p) {
  return {{"p50", p.p50}, {"p99", p.p99}, {"max", p.max}};
}

std::vector<std::string> splitNames(const std::string& text) {
  std::vector<std::string> names;
  std::size_t start = 0;
  while (start <= text.size()) {
    std::size_t end = text.find(',', start);
    if (end == std::string::npos) end = text.size();
    std::string item = text.substr(start, end - start);
    while (!item.empty() && item.front() == ' ')
      item.erase(0, 1);
    while (!item.empty() && item.back() == ' ')
      item.pop_back();
    if (item.empty()) throw CliError("--compare: empty estimator name in '" + text + "'");
    names.push_back(item);
    start = end + 1;
  }
  return names;
}

std::unique_ptr<core::Estimator> estimatorOrError(const std::string& name,
                                                  const core::DeviceModel& m, double rate,
                                                  const std::string& option) {
  try {
    return core::makeEstimator(name, m, rate);
  } catch (const std::invalid_argument& e) {
    throw CliError(option + ": " + e.what());
  }
}

// The primary's self-tuning at the end of the run (docs/estimators.md, "Self-tuning").
nlohmann::json selfTuneJson(const core::EstimatorSelfTune& st, const core::EngineStatus& es) {
  nlohmann::json j;
  j["supported"] = st.status.supported;
  j["adapt_with_force"] = es.adapt_with_force;
  if (!st.status.supported) return j;
  j["enabled"] = st.status.enabled;
  j["held"] = st.status.held;
  j["async"] = st.status.async;
  j["tunes"] = st.status.tunes;
  j["late"] = st.status.late;
  j["skipped"] = st.status.skipped;
  j["last_tune_t"] = st.status.last_tune_t >= 0.0 ? nlohmann::json(st.status.last_tune_t)
                                                  : nlohmann::json(nullptr);
  j["search_cpu_s"] = st.status.search_cpu_s;
  nlohmann::json values = nlohmann::json::object();
  nlohmann::json pinned = nlohmann::json::array();
  for (std::size_t i = 0; i < st.schema.size(); ++i) {
    if (!st.schema[i].adaptive) continue;
    values[st.schema[i].key] = st.values[i];
    if (st.pinned[i]) pinned.push_back(st.schema[i].key);
  }
  j["values"] = values;
  j["pinned"] = pinned;
  return j;
}

void runEngine(CliContext& ctx, const RunOptions& given) {
  // A replay runs at its recording's rate and, without --duration, to its end.
  RunOptions o = given;
  std::unique_ptr<core::DeviceIo> replay_dev;
  if (o.backend == "replay") {
    BackendOptions rb = o.dev;
    rb.backend = o.backend;
    replay_dev =
        makeBackendOrFail(ctx.model(), o.rate_hz, o.seed, rb, false, "run --device").device;
    o.rate_hz = replay_dev->rateHz();
    if (o.dev.loop && !o.duration_given) {
      throw CliError("--loop: give --duration too (a looping replay never ends by itself)");
    }
    if (!o.duration_given) {
      const auto* r = dynamic_cast<const device::ReplayDevice*>(replay_dev.get());
      o.duration_s = double(r->rows()) / o.rate_hz;
    }
  }
  if (!(std::isfinite(o.duration_s) && o.duration_s > 0.0)) {
    throw CliError("--duration: expected a positive number of seconds, got " +
                   std::to_string(o.duration_s));
  }
  if (!(o.rate_hz >= core::kMinEngineRate && o.rate_hz <= core::kMaxEngineRate)) {
    throw CliError("--rate: " + std::to_string(o.rate_hz) + " Hz is out of range (expected " +
                   std::to_string(int(core::kMinEngineRate)) + " to " +
                   std::to_string(int(core::kMaxEngineRate)) + " Hz)");
  }
  const auto cycles = static_cast<std::uint64_t>(std::llround(o.duration_s * o.rate_hz));
  if (cycles < 1) throw CliError("--duration: shorter than one period at --rate");
  const std::vector<stream::Endpoint> stream_to = parseStreamOptions(o.streams);
  const bool stream_dds = streamsDds(o.streams);
  const CommandTargets command_at = parseCommandOptions(o.command, o.streams.allow_remote);
  // Bad DDS options are refused before the engine starts; the domain is held for the run.
  const auto dds_domain = stream_dds || command_at.dds ? openDdsDomain(o.dds) : nullptr;
  const std::optional<core::HapticScene> scene = parseSceneOptions(o.scene, o.rate_hz);

  const core::DeviceModel& model = ctx.model();
  BackendOptions bo = o.dev;
  bo.backend = o.backend;
  bo.scenario = o.scenario;
  // The scenario's own controller holds the simulated device unless the engine drives it.
  Backend backend =
      replay_dev ? Backend{std::move(replay_dev), {}}
                 : makeBackendOrFail(model, o.rate_hz, o.seed, bo, !o.enable_force, "run --device");
  std::unique_ptr<core::DeviceIo> dev = std::move(backend.device);
  const std::string can_mapping = backend.can_mapping;

  const std::string primary_name =
      o.estimator.empty() ? core::estimatorNames().front() : o.estimator;
  auto primary = estimatorOrError(primary_name, model, o.rate_hz, "--estimator");
  std::vector<std::string> compare_names;
  if (!o.compare.empty()) compare_names = splitNames(o.compare);
  if (compare_names.size() > std::size_t(core::kMaxComparisonEstimators)) {
    throw CliError("--compare: " + std::to_string(compare_names.size()) + " estimators, at most " +
                   std::to_string(core::kMaxComparisonEstimators));
  }
  std::vector<std::unique_ptr<core::Estimator>> comparisons;
  for (const std::string& n : compare_names) {
    comparisons.push_back(estimatorOrError(n, model, o.rate_hz, "--compare"));
  }
  // Unset: the tuning rule for the simulated scenario (the paper's tuning for its noise); a
  // real device has no scenario, so the defaults; a replay the scenario its sidecar names, as
  // `estimate` reads the same file.
  const std::string replayed =
      o.backend == "replay" ? recordingScenario(o.dev.input) : std::string();
  const StartingTuning tuning =
      o.backend == "replay"
          ? startingTuning(o.preset, replayed,
                           (replayed.empty() ? "no " : "") + recordingMetaPath(o.dev.input))
          : startingTuning(o.preset, o.backend == "sim" ? o.scenario : std::string(),
                           o.backend == "sim" ? std::string() : "device " + o.backend);
  applyStartingTuning(*primary, tuning, model, o.rate_hz);
  for (auto& c : comparisons)
    applyStartingTuning(*c, tuning, model, o.rate_hz);
  const nlohmann::json adaptation = adaptationJson(*primary);

  core::EngineOptions eo;
  eo.rate_hz = o.rate_hz;
  eo.free_run = o.free_run;
  eo.try_realtime = !o.no_realtime;
  eo.lock_memory = !o.no_realtime;
  eo.rt_priority = o.priority;
  eo.spin_s = o.spin_us * 1e-6;
  // A replay without --loop ends at the end of its recording (and, given, at --duration).
  eo.max_cycles = o.backend == "replay" && !o.duration_given ? 0 : cycles;
  eo.stop_at_device_end = true;
  eo.adapt_with_force = o.adapt_with_force;
  if (o.passivity != "on" && o.passivity != "off")
    throw CliError("run: --passivity: expected on or off, got '" + o.passivity + "'");
  eo.control.external_passivity.enabled = o.passivity == "on";
  if (o.enable_force && dev->simulated() && o.backend == "sim") {
    // Gravity compensation plus a soft joint spring holding the scenario's initial pose.
    eo.control.spring_mode = core::SpringMode::Joint;
    eo.control.joint_setpoint = core::makeScenario(o.scenario, o.seed)->initialState(model).q;
    eo.control.joint_stiffness = kHoldStiffness;
    eo.control.joint_damping = kHoldDamping;
  }
  auto* canopen = dynamic_cast<device::CanopenDevice*>(dev.get());
  auto* replay = dynamic_cast<device::ReplayDevice*>(dev.get());
  std::unique_ptr<core::Engine> engine;
  try {
    engine = std::make_unique<core::Engine>(model, std::move(dev), std::move(primary), eo);
  } catch (const std::invalid_argument& e) {
    throw CliError(std::string("run: ") + e.what());
  }
  for (std::size_t i = 0; i < comparisons.size(); ++i) {
    const auto t = engine->setComparisonEstimator(static_cast<int>(i), std::move(comparisons[i]));
    if (!t.posted()) throw std::runtime_error(t.error);
  }
  try {
    engine->connect();
  } catch (const std::runtime_error& e) {
    if (canopen == nullptr) throw;
    throw std::runtime_error(std::string(e.what()) + ": " + canopen->lastErrorDetail());
  }
  if (o.enable_force) {
    const auto t = engine->enableForce(true);
    if (!t.posted()) throw CliError("--enable-force: " + t.error);
  }
  std::unique_ptr<core::Recorder> recorder;
  if (!o.record.empty()) {
    core::RecorderOptions ro;
    ro.ground_truth = engine->simulatedDevice() && (replay == nullptr || replay->hasTruth());
    try {
      recorder = std::make_unique<core::Recorder>(engine->subscribe(), o.record, ro);
    } catch (const std::runtime_error& e) {
      throw CliError(std::string("--record: ") + e.what());
    }
  }

  const std::unique_ptr<stream::StateStreamer> streamer =
      startStreams(*engine, stream_to, o.streams);

  std::unique_ptr<DdsStream> dds_stream;
  if (stream_dds) {
    dds_stream =
        std::make_unique<DdsStream>(*engine, o.dds, o.streams.rate_hz, o.streams.priority);
  }

  std::unique_ptr<CommandPort> command_port;
  if (command_at.any()) {
    command_port = std::make_unique<CommandPort>(*engine, command_at, o.dds);
    command_port->start();
  }
  std::unique_ptr<ScenePort> scene_port;
  // With --command too, the scene is one more source of the command port's arbiter (one source
  // at a time, stream/command_arbiter.hpp).
  if (scene) {
    scene_port = std::make_unique<ScenePort>(*engine, *scene, o.scene,
                                             command_port ? &command_port->arbiter() : nullptr);
  }

  const auto wall_start = std::chrono::steady_clock::now();
  engine->start();
  engine->wait();
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  if (recorder) recorder->stop();
  if (streamer) streamer->stop();
  if (dds_stream) dds_stream->stop();
  if (command_port) command_port->stop();
  if (scene_port) scene_port->stop();

  const core::EngineStatus st = engine->status();
  nlohmann::json faults = nlohmann::json::array();
  for (const core::FaultInfo& f : engine->faults()) {
    nlohmann::json jf;
    jf["code"] = std::string(core::toString(f.code));
    jf["text"] = f.text;
    jf["joint"] = f.joint >= 0 ? nlohmann::json(f.joint + 1) : nlohmann::json(nullptr);
    jf["value"] = std::isfinite(f.value) ? nlohmann::json(f.value) : nlohmann::json(nullptr);
    jf["limit"] = f.limit;
    jf["cycle"] = f.cycle;
    jf["t"] = f.t;
    faults.push_back(jf);
  }
  nlohmann::json doc;
  doc["cycles"] = st.cycles;
  doc["rate_hz"] = o.rate_hz;
  doc["duration_s"] = o.duration_s;
  doc["missed_deadlines"] = st.missed_deadlines;
  doc["missed_fraction"] = st.cycles ? double(st.missed_deadlines) / double(st.cycles) : 0.0;
  doc["skipped_periods"] = st.skipped_periods;
  doc["period_jitter_us"] = percentiles(st.period_jitter_us);
  doc["compute_us"] = percentiles(st.compute_us);
  doc["wake_latency_us"] = percentiles(st.wake_latency_us);
  doc["realtime"] = {
      {"scheduler", st.scheduler}, {"memory_locked", st.memory_locked}, {"free_run", o.free_run}};
  if (!st.memory_lock_error.empty()) doc["realtime"]["memory_lock_error"] = st.memory_lock_error;
  doc["faults"] = faults;
  // Cycles without a fresh sample (run on the prediction), late samples used, the longest gap.
  doc["missed_samples"] = {
      {"total", st.missed_samples},
      {"per_10k_cycles", st.cycles ? 1e4 * double(st.missed_samples) / double(st.cycles) : 0.0},
      {"late_used", st.late_samples},
      {"longest_gap_cycles", st.longest_gap_cycles},
      {"longest_gap_s", st.longest_gap_cycles / o.rate_hz},
      {"tolerated", st.miss_tolerance}};
  doc["final_state"] = std::string(core::toString(st.state));
  doc["force_enabled"] = st.force_enabled;
  doc["external_commands"] = {{"accepted", st.external_accepted},
                              {"stale", st.external_stale},
                              {"timeouts", st.external_timeouts},
                              {"active", st.external_active}};
  // Time-domain passivity per rendering path (docs/haptics.md, "Passivity that adapts").
  doc["passivity"] = {{"environment", passivityJson(st.passivity_environment)},
                      {"external", passivityJson(st.passivity_external)}};
  doc["sim_time_s"] = st.sim_time;
  doc["wall_time_s"] = wall_s;
  doc["realtime_factor"] = wall_s > 0.0 ? (double(st.cycles) / o.rate_hz) / wall_s : 0.0;
  doc["device"] = o.backend;
  if (replay != nullptr) {
    doc["replay"] = {{"input", replay->input()},       {"rows", replay->rows()},
                     {"speed", replay->speed()},       {"loop", replay->loop()},
                     {"loops", replay->loops()},       {"end_of_recording", replay->finished()},
                     {"has_truth", replay->hasTruth()}};
  }
  if (o.backend == "sim") {
    doc["scenario"] = o.scenario;
    doc["seed"] = o.seed;
    doc["scenario_controller"] = !o.enable_force;
  }
  if (canopen != nullptr) {
    // Per-bus frame counts, errors and load; the drives' last state.
    device::CanopenStatus cs;
    const bool have = canopen->pollStatus(cs);
    const auto loads = canopen->busLoads();
    const auto counters = canopen->counters();
    nlohmann::json buses = nlohmann::json::array();
    for (std::size_t b = 0; b < loads.size(); ++b) {
      const device::CanCountersSnapshot c =
          b < counters.size() ? counters[b] : device::CanCountersSnapshot{};
      buses.push_back({{"interface", loads[b].interface_name},
                       {"rx_frames", c.rx_frames},
                       {"tx_frames", c.tx_frames},
                       {"error_frames", c.rx_errors},
                       {"malformed", c.malformed},
                       {"tx_dropped", c.tx_dropped},
                       {"rx_overflow", c.rx_overflow},
                       {"io_errors", c.io_errors},
                       {"load_unstuffed_percent", 100.0 * loads[b].load_unstuffed},
                       {"load_worst_percent", 100.0 * loads[b].load_worst},
                       {"bus_off", have && cs.buses[b].bus_off}});
    }
    nlohmann::json drives = nlohmann::json::array();
    if (have) {
      for (int j = 0; j < cs.drive_count && j < core::kAllJoints; ++j) {
        const device::DriveStatusView& d = cs.drives[static_cast<std::size_t>(j)];
        drives.push_back(
            {{"joint", d.joint + 1},
             {"node_id", d.node_id},
             {"bus", d.bus},
             {"nmt", device::canopen::toString(d.nmt)},
             {"cia402", device::canopen::toString(d.state)},
             {"last_emcy", d.emcy_count > 0 ? nlohmann::json({{"code", d.last_emcy_code},
                                                              {"text", d.last_emcy_text}})
                                            : nlohmann::json(nullptr)},
             {"missed_tpdos", d.missed_tpdos},
             {"late_tpdos", d.late_tpdos},
             {"longest_gap_cycles", d.longest_gap},
             {"longest_gap_s", d.longest_gap_s}});
      }
    }
    const device::ProtocolStats ps = canopen->protocolStats();
    doc["can"] = {
        {"buses", buses},
        {"drives", drives},
        {"protocol",
         {{"cycles", ps.cycles},
          {"cpu_us", {{"p50", ps.cpu_p50_us}, {"p99", ps.cpu_p99_us}, {"max", ps.cpu_max_us}}},
          {"tpdo_wait_us",
           {{"p50", ps.wait_p50_us}, {"p99", ps.wait_p99_us}, {"max", ps.wait_max_us}}},
          {"late_cycles", ps.late_cycles},
          {"late_samples", ps.late_samples},
          {"max_missed", ps.max_missed}}}};
    if (!can_mapping.empty()) doc["can"]["mapping"] = can_mapping;
    if (have && cs.fault) doc["can"]["fault"] = std::string(cs.fault_detail.data());
  }
  const core::EstimatorTable table = engine->estimatorTable();
  doc["estimator"] = table.primary;
  nlohmann::json cmp = nlohmann::json::array();
  for (const std::string& n : table.comparison) {
    if (!n.empty()) cmp.push_back(n);
  }
  doc["compare"] = cmp;
  doc["preset"] = core::tuningLabel(tuning.preset);
  doc["tuning"] = tuningJson(tuning);
  doc["adaptation"] = adaptation;
  doc["self_tune"] = selfTuneJson(engine->estimatorSelfTune(-1), engine->status());
  if (recorder) {
    doc["record"] = {
        {"file", o.record}, {"rows", recorder->rowsWritten()}, {"dropped", recorder->dropped()}};
    if (!recorder->error().empty()) doc["record"]["error"] = recorder->error();
  }
  if (streamer) doc["streams"] = streamsJson(*streamer);
  if (dds_stream) doc["dds"] = dds_stream->report();
  if (command_port) doc["command"] = command_port->report();
  if (scene_port) doc["scene"] = scene_port->report();
  ctx.print(doc);
}

}  // namespace

void registerRunCommands(CLI::App& app, CliContext& ctx) {
  auto o = std::make_shared<RunOptions>();
  CLI::App* sub = app.add_subcommand(
      "run",
      "Run the real-time engine headless with a device backend and print a JSON report:\n"
      "{\"cycles\", \"rate_hz\", \"missed_deadlines\", \"period_jitter_us\": {\"p50\",\"p99\","
      "\"max\"}, \"compute_us\": {...}, \"realtime\": {\"scheduler\", \"memory_locked\"}, "
      "\"faults\": [...], \"missed_samples\": {\"total\", \"per_10k_cycles\", \"late_used\", "
      "\"longest_gap_cycles\", \"longest_gap_s\", \"tolerated\"}, \"final_state\", \"self_tune\": "
      "{\"tunes\", \"late\", \"skipped\", "
      "\"last_tune_t\", \"held\", \"values\", ...}, \"passivity\": {\"environment\", \"external\"}, "
      "...}.\n"
      "Deadline miss: a cycle whose compute time exceeds the period, or that woke more than one "
      "period late. Jitter: |period - 1/rate| between consecutive wake-ups.");
  sub->add_option(
      "--device", o->backend,
      "Device backend (registry name): sim, canopen, replay (--input FILE.csv). Distinct from "
      "the global --device FILE, which goes before 'run'");
  std::string scenarios;
  for (const std::string& n : core::scenarioNames())
    scenarios += (scenarios.empty() ? "" : ", ") + n;
  sub->add_option("--scenario", o->scenario, "Simulated world: " + scenarios);
  sub->add_option("--seed", o->seed, "Seed of the simulated device (scenario, encoder noise)");
  sub->add_option("--rate", o->rate_hz, "Control rate [Hz], 100 to 4000");
  sub->add_option("--duration", o->duration_s,
                  "Run length [s] (rate x duration cycles; replay: at most the recording's "
                  "length unless --loop, default all of it)");
  sub->add_option("--record", o->record, "Record the telemetry to this CSV file");
  sub->add_option("--estimator", o->estimator, "Primary estimator (default: the factory's first)");
  sub->add_option("--compare", o->compare, "Comparison estimators, comma-separated (at most 8)");
  sub->add_option("--preset", o->preset,
                  "Tuning preset for the estimators: a built-in (device-default, paper), a preset "
                  "JSON file, or none (default: paper for the paper scenario, else none: the "
                  "estimators' defaults from the device description)");
  sub->add_flag("--enable-force", o->enable_force,
                "Enable force output: the engine's control law (gravity compensation and a soft "
                "joint spring, 1 N*m/rad, 0.02 N*m*s/rad; gripper 0.05 N*m/rad, 0.001 N*m*s/rad; "
                "holding the scenario's initial pose) drives the motors. Without it the simulated "
                "device is held by the scenario's "
                "own controller (its holding impedance; the operator scenario's floor) and the "
                "engine writes zero torque");
  sub->add_flag("--free-run", o->free_run,
                "No sleeping: cycle as fast as possible in simulated time (simulated devices)");
  sub->add_flag("--adapt-with-force", o->adapt_with_force,
                "Let the estimators' self-tuning adapt while force output is on (default: held "
                "at their values while it is, since the control law's damping uses the "
                "estimates)");
  sub->add_option("--passivity", o->passivity,
                  "The command path's time-domain passivity controller (the scene and --command): "
                  "on (default) or off; its observer runs either way (docs/haptics.md)");
  sub->add_flag("--no-realtime", o->no_realtime, "Do not request SCHED_FIFO or mlockall");
  sub->add_option("--priority", o->priority, "SCHED_FIFO priority, 1 to 99");
  sub->add_option("--spin-us", o->spin_us,
                  "Sleep until this many µs before each deadline, then spin to it (0: sleep "
                  "only; at most half a period)");
  addBackendOptions(sub, o->dev);
  addReplayOptions(sub, o->dev);
  addStreamOptions(sub, o->streams);
  addCommandOptions(sub, o->command);
  addDdsOptions(sub, o->dds);
  addSceneOptions(sub, o->scene);
  sub->callback([&ctx, o, sub] {
    o->duration_given = sub->get_option("--duration")->count() > 0;
    ctx.action = [&ctx, o] { runEngine(ctx, *o); };
  });
}

}  // namespace hapticon::cli
