// SPDX-License-Identifier: MIT
// hapticon-devsim: the device's drives emulated as CANopen slaves (CiA 301 + CiA 402), backed by
// the plant simulator, so the console runs against it exactly as against hardware.
//   hapticon-devsim --listen unix:/tmp/hc0[,unix:/tmp/hc1]   (one endpoint per bus of the mapping)
//   hapticon-devsim --can vcan0[,vcan1]                       (SocketCAN, where the kernel has it)
// Fault injection: --drop FRACTION, --delay-ms MS, --stop-heartbeat JOINT@SECONDS,
// --emcy JOINT:CODE@SECONDS, --bus-off BUS@SECONDS, --leave-enabled JOINT@SECONDS,
// --corrupt-length JOINT@SECONDS, --exit-after SECONDS (the emulator "dies").
// Times count from the first master connection; joints are 1-based (q1..q7).
// --plant-device FILE: the plant and its encoders follow the as-built unit FILE (the drives
// report its readings, offsets included); the mapping and the drives' objects come from --device.
// Timing: like the engine, it asks for SCHED_FIFO (--priority, default 70: below the engine's 80
// on a shared machine) and mlockall, and says on stderr what it got and why not;
// --no-realtime skips both.
#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <memory>
#include <stdexcept>
#include <thread>

#include "hapticon/core/model/device_model.hpp"
#include "hapticon/core/simulation/plant_simulator.hpp"
#include "hapticon/device/can/can_channel.hpp"
#include "hapticon/device/canopen/can_mapping.hpp"
#include "hapticon/device/canopen/canopen_device.hpp"
#include "hapticon/device/canopen/drive_emulator.hpp"
#include "hapticon/version.hpp"

namespace {

std::atomic<bool> g_stop{false};
void onSignal(int) {
  g_stop.store(true);
}

std::vector<std::string> splitList(const std::string& text) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (start <= text.size()) {
    std::size_t end = text.find(',', start);
    if (end == std::string::npos) end = text.size();
    if (end > start) out.push_back(text.substr(start, end - start));
    start = end + 1;
  }
  return out;
}

struct Timed {
  int target = 0;
  unsigned code = 0;
  double at = 0.0;
  bool done = false;
};

// "J@T" or "J:CODE@T".
Timed parseTimed(const std::string& text, const std::string& option, bool with_code) {
  Timed t;
  const auto at = text.find('@');
  if (at == std::string::npos)
    throw CLI::ValidationError(option, "expected TARGET@SECONDS, got '" + text + "'");
  std::string head = text.substr(0, at);
  try {
    t.at = std::stod(text.substr(at + 1));
    if (with_code) {
      const auto colon = head.find(':');
      if (colon == std::string::npos)
        throw CLI::ValidationError(option, "expected JOINT:CODE@SECONDS");
      t.code = static_cast<unsigned>(std::stoul(head.substr(colon + 1), nullptr, 16));
      head = head.substr(0, colon);
    }
    t.target = std::stoi(head);
  } catch (const std::logic_error&) {
    throw CLI::ValidationError(option, "expected numbers in '" + text + "'");
  }
  return t;
}

// SCHED_FIFO for the emulator's (this) thread and locked memory, as the engine asks for
// (core/engine); the line printed says what was obtained and why not.
void setupRealtime(bool requested, int priority) {
  if (!requested) {
    std::fprintf(stderr,
                 "hapticon-devsim: real-time not requested (--no-realtime): SCHED_OTHER, "
                 "memory not locked\n");
    return;
  }
  std::string memory = "memory locked";
  if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0) {
    const int e = errno;
    memory = std::string("memory not locked (mlockall: ") + std::strerror(e) +
             (e == ENOMEM || e == EPERM ? "; raise RLIMIT_MEMLOCK or grant CAP_IPC_LOCK" : "") +
             ")";
  }
  sched_param sp{};
  sp.sched_priority = priority;
  const int rc = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp);
  std::string sched = "SCHED_FIFO " + std::to_string(priority);
  if (rc != 0) {
    sched = std::string("SCHED_OTHER (SCHED_FIFO refused: ") + std::strerror(rc) +
            (rc == EPERM ? "; raise RLIMIT_RTPRIO or grant CAP_SYS_NICE" : "") + ")";
  }
  std::fprintf(stderr, "hapticon-devsim: %s, %s\n", sched.c_str(), memory.c_str());
}

}  // namespace

int main(int argc, char** argv) {
  using namespace hapticon;
  CLI::App app{"hapticon-devsim: CANopen drive emulator backed by the plant simulator"};
  std::string listen, can, device_file, scenario = "operator", mapping_file, plant_file;
  double rate = 1000.0, drop = 0.0, delay_ms = 0.0, exit_after = -1.0;
  bool lockstep = false, no_realtime = false, persist = false;
  int priority = 70;
  std::uint64_t seed = 1;
  std::vector<std::string> stop_hb, emcy, bus_off, leave, corrupt;
  app.add_option("--listen", listen, "unix:PATH[,unix:PATH...]: one listening endpoint per bus");
  app.add_option("--can", can, "SocketCAN interfaces, one per bus (e.g. vcan0,vcan1)");
  app.add_option("--device", device_file,
                 "Device description with a \"can\" section (default: reference-canopen.json)");
  app.add_option("--can-mapping", mapping_file, "CAN mapping file (overrides the description's)");
  app.add_option("--plant-device", plant_file,
                 "The unit the plant and its encoders follow (an as-built description: offsets, "
                 "masses, gravity, springs, friction; default: --device). The drives report its "
                 "readings, offsets included");
  std::string scenarios;
  for (const std::string& n : hapticon::core::scenarioNames())
    scenarios += (scenarios.empty() ? "" : ", ") + n;
  app.add_option("--scenario", scenario, "Plant scenario (" + scenarios + ")")
      ->capture_default_str();
  app.add_option("--seed", seed, "Seed of the plant, encoder and frame drops")
      ->capture_default_str();
  app.add_option("--rate", rate, "Plant step per SYNC until the master writes 0x1006 [Hz]")
      ->capture_default_str();
  app.add_option("--drop", drop, "Fraction of transmitted frames dropped [0, 1]");
  app.add_option("--delay-ms", delay_ms, "Delay before answering each SYNC [ms]");
  app.add_option("--stop-heartbeat", stop_hb, "JOINT@SECONDS: the node stops its heartbeat");
  app.add_option("--emcy", emcy, "JOINT:CODE@SECONDS: EMCY with hex CODE, the drive faults");
  app.add_option("--bus-off", bus_off, "BUS@SECONDS: the bus goes off (0-based bus index)");
  app.add_option("--leave-enabled", leave, "JOINT@SECONDS: the drive leaves Operation enabled");
  app.add_option("--corrupt-length", corrupt, "JOINT@SECONDS: one TPDO one byte short");
  app.add_option("--exit-after", exit_after, "Exit (close every channel) after SECONDS");
  app.add_flag("--lockstep", lockstep,
               "Heartbeats by SYNC count instead of the wall clock (for a master in lock-step)");
  app.add_flag("--persist", persist,
               "The drives stay powered across masters: a new connection finds them as the last "
               "master left them (a master that vanishes faults the enabled drives), as real "
               "drives; default: every connection is a power-on");
  app.add_flag("--no-realtime", no_realtime, "Do not request SCHED_FIFO or mlockall");
  app.add_option("--priority", priority, "SCHED_FIFO priority, 1 to 99")
      ->check(CLI::Range(1, 99))
      ->capture_default_str();
  app.set_version_flag("--version", std::string("hapticon-devsim ") + kVersionLine,
                       "Print the version and the git commit built, then exit");
  CLI11_PARSE(app, argc, argv);

  try {
    if (listen.empty() == can.empty())
      throw std::invalid_argument("give exactly one of --listen unix:PATH or --can IFACE");
    if (device_file.empty()) {
      device_file = (std::filesystem::path(core::referenceDevicePath()).parent_path() /
                     "reference-canopen.json")
                        .string();
    }
    const core::DeviceModel model = core::loadDeviceModel(device_file);
    const device::CanopenMapping mapping = mapping_file.empty()
                                               ? device::canMappingOf(model)
                                               : device::loadCanMappingFile(mapping_file);
    const std::vector<std::string> endpoints = splitList(listen.empty() ? can : listen);
    if (endpoints.size() != mapping.buses.size()) {
      throw std::invalid_argument(
          std::to_string(endpoints.size()) + " endpoint(s) given, the mapping has " +
          std::to_string(mapping.buses.size()) + " buses (expected one each, comma-separated)");
    }
    std::vector<Timed> hb_events, emcy_events, busoff_events, leave_events, corrupt_events;
    for (const auto& s : stop_hb)
      hb_events.push_back(parseTimed(s, "--stop-heartbeat", false));
    for (const auto& s : emcy)
      emcy_events.push_back(parseTimed(s, "--emcy", true));
    for (const auto& s : bus_off)
      busoff_events.push_back(parseTimed(s, "--bus-off", false));
    for (const auto& s : leave)
      leave_events.push_back(parseTimed(s, "--leave-enabled", false));
    for (const auto& s : corrupt)
      corrupt_events.push_back(parseTimed(s, "--corrupt-length", false));

    device::EmulatorOptions eo;
    eo.scenario = scenario;
    eo.seed = seed;
    eo.rate_hz = rate;
    eo.lockstep = lockstep;
    eo.persist = persist;
    eo.drop_fraction = drop;
    eo.delay_s = 1e-3 * delay_ms;
    if (!plant_file.empty()) {
      try {
        eo.plant_model =
            std::make_shared<const core::DeviceModel>(core::loadDeviceModel(plant_file));
      } catch (const core::DeviceModelError& e) {
        throw std::invalid_argument(std::string("--plant-device: ") + e.what());
      }
    }
    device::DriveEmulator emu(model, mapping, eo);
    setupRealtime(!no_realtime, priority);
    std::signal(SIGINT, onSignal);
    std::signal(SIGTERM, onSignal);

    std::vector<std::unique_ptr<device::UnixCanListener>> listeners;
    if (!listen.empty()) {
      for (const auto& e : endpoints) {
        if (e.rfind("unix:", 0) != 0)
          throw std::invalid_argument("--listen expects unix:PATH, got '" + e + "'");
        listeners.push_back(std::make_unique<device::UnixCanListener>(e.substr(5)));
      }
      std::fprintf(stderr, "hapticon-devsim: %zu drive(s) on %zu bus(es), listening on %s\n",
                   static_cast<std::size_t>(mapping.driveCount()), mapping.buses.size(),
                   listen.c_str());
    } else {
      for (std::size_t b = 0; b < endpoints.size(); ++b) {
        device::ChannelOptions co;
        co.fd_frames = mapping.buses[b].fd();
        emu.attach(b, device::CanChannel::open(endpoints[b], co));
      }
    }
    bool connected = listen.empty();
    bool open_channels = false;
    auto t0 = std::chrono::steady_clock::now();
    while (!g_stop.load()) {
      if (!listeners.empty()) {
        // (Re)connections: a master connecting to every endpoint starts a fresh emulation
        // (--persist: the drives keep their state). No master: wait in accept, not a spin.
        for (std::size_t b = 0; b < listeners.size(); ++b) {
          if (auto ch = listeners[b]->accept(open_channels || b > 0 ? 0.0 : 0.002)) {
            emu.attach(b, std::move(ch));
            if (!connected) t0 = std::chrono::steady_clock::now();
            connected = true;
            std::fprintf(stderr, "hapticon-devsim: master connected on %s\n", endpoints[b].c_str());
          }
        }
      }
      open_channels = emu.poll(0.0002);
      if (!open_channels && listeners.empty()) break;
      if (!connected) continue;
      const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      for (auto& e : hb_events) {
        if (!e.done && t >= e.at) emu.setHeartbeatStopped(e.target - 1, e.done = true);
      }
      for (auto& e : emcy_events) {
        if (!e.done && t >= e.at) {
          emu.raiseEmcy(e.target - 1, static_cast<std::uint16_t>(e.code));
          e.done = true;
        }
      }
      for (auto& e : busoff_events) {
        if (!e.done && t >= e.at) emu.setBusOff(e.target, e.done = true);
      }
      for (auto& e : leave_events) {
        if (!e.done && t >= e.at) {
          emu.leaveOperationEnabled(e.target - 1);
          e.done = true;
        }
      }
      for (auto& e : corrupt_events) {
        if (!e.done && t >= e.at) {
          emu.corruptTpdoLength(e.target - 1, 1);
          e.done = true;
        }
      }
      if (exit_after >= 0.0 && t >= exit_after) {
        std::fprintf(stderr, "hapticon-devsim: exiting after %.3f s (--exit-after)\n", t);
        emu.disconnectAll();
        return 0;
      }
    }
    emu.disconnectAll();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hapticon-devsim: %s\n", e.what());
    return 2;
  }
  return 0;
}
