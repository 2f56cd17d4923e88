// SPDX-License-Identifier: MIT
// End-to-end: the CANopen master (CanopenDevice, under the engine) against the drive emulator over
// in-process AF_UNIX SOCK_SEQPACKET socket pairs, in lock-step mode (deterministic).
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <memory>

#include "alloc_guard.hpp"
#include "hapticon/core/engine/engine.hpp"
#include "hapticon/core/estimation/estimator.hpp"
#include "hapticon/core/model/device_model.hpp"
#include "hapticon/device/backends.hpp"
#include "hapticon/device/canopen/can_mapping.hpp"
#include "hapticon/device/canopen/canopen_device.hpp"
#include "hapticon/device/canopen/drive_emulator.hpp"
#include "hapticon/device/sim/sim_device.hpp"

namespace hapticon::device {
namespace {

using canopen::DriveState;
using core::DeviceSample;
using core::IoStatus;
using core::Vec7;

core::DeviceModel canopenModel() {
  const std::filesystem::path ref = core::referenceDevicePath();
  return core::loadDeviceModel((ref.parent_path() / "reference-canopen.json").string());
}

// Emulator + master wired through socket pairs.
struct Rig {
  explicit Rig(const std::string& scenario = "operator", std::uint64_t seed = 7)
      : model(canopenModel()), mapping(canMappingOf(model)) {
    EmulatorOptions eo;
    eo.scenario = scenario;
    eo.seed = seed;
    eo.lockstep = true;
    emulator = std::make_unique<DriveEmulator>(model, mapping, eo);
    for (std::size_t b = 0; b < mapping.buses.size(); ++b) {
      auto pair = makeChannelPair("bus" + std::to_string(b));
      master_ends.push_back(std::move(pair.first));
      emulator->attach(b, std::move(pair.second));
    }
    emulator->start();
    CanopenOptions o;
    o.lockstep = true;
    o.rate_hz = 1000.0;
    o.open = [this](std::size_t b, const std::string&) { return std::move(master_ends[b]); };
    auto dev = std::make_unique<CanopenDevice>(model, mapping, o);
    device = dev.get();
    owned = std::move(dev);
  }
  ~Rig() { emulator->stop(); }

  std::unique_ptr<core::Engine> makeEngine() {
    auto est = core::makeEstimator("nmkf", model, 1000.0);
    core::EngineOptions eo;
    eo.rate_hz = 1000.0;
    eo.try_realtime = false;
    eo.lock_memory = false;
    return std::make_unique<core::Engine>(model, std::move(owned), std::move(est), eo);
  }

  core::DeviceModel model;
  CanopenMapping mapping;
  std::unique_ptr<DriveEmulator> emulator;
  std::vector<std::unique_ptr<CanChannel>> master_ends;
  CanopenDevice* device = nullptr;
  std::unique_ptr<CanopenDevice> owned;
};

CanopenStatus latestStatus(CanopenDevice& d) {
  CanopenStatus s;
  EXPECT_TRUE(d.pollStatus(s));
  return s;
}

TEST(CanopenE2E, BringUpReachesOperationEnabledInCst) {
  Rig rig;
  CanopenDevice& dev = *rig.owned;
  ASSERT_TRUE(dev.configure().ok()) << dev.lastErrorDetail();
  for (const auto& s : rig.emulator->status()) {
    EXPECT_EQ(s.state, DriveState::SwitchedOn) << "joint " << s.joint;
    EXPECT_EQ(s.mode, canopen::kModeCst);
  }
  DeviceSample sample;
  ASSERT_TRUE(dev.read(sample).ok());  // every TPDO answered: the nodes are operational
  for (const auto& s : rig.emulator->status()) {
    EXPECT_EQ(s.nmt, canopen::NmtState::Operational) << "joint " << s.joint;
  }
  ASSERT_TRUE(dev.write(Vec7::Zero()).ok());
  ASSERT_TRUE(dev.activate().ok());
  int cycles = 0;
  bool enabled = false;
  for (; cycles < 20 && !enabled; ++cycles) {
    {
      const core::IoResult r = dev.read(sample);
      ASSERT_TRUE(r.ok()) << r.reason << " | " << dev.lastErrorDetail();
    }
    ASSERT_TRUE(dev.write(Vec7::Zero()).ok());
    enabled = true;
    for (const auto& s : rig.emulator->status())
      enabled = enabled && s.state == DriveState::OperationEnabled;
  }
  EXPECT_TRUE(enabled);
  // Switched on -> Operation enabled is one transition: the controlword sent in cycle 1 takes
  // effect at the SYNC of cycle 2.
  EXPECT_EQ(cycles, 2);
  for (int i = 0; i < 3; ++i) {
    {
      const core::IoResult r = dev.read(sample);
      ASSERT_TRUE(r.ok()) << r.reason << " | " << dev.lastErrorDetail();
    }
    ASSERT_TRUE(dev.write(Vec7::Zero()).ok());
  }
  const CanopenStatus st = latestStatus(dev);
  EXPECT_FALSE(st.fault);
  EXPECT_FALSE(st.enabling);
  ASSERT_EQ(st.drive_count, 7);
  for (int j = 0; j < 7; ++j) {
    EXPECT_EQ(st.drives[static_cast<std::size_t>(j)].state, DriveState::OperationEnabled);
    EXPECT_EQ(st.drives[static_cast<std::size_t>(j)].node_id, j + 1);
  }
  EXPECT_TRUE(dev.shutdown().ok());
}

TEST(CanopenE2E, TorqueTakesEffectOneCycleLaterInPermilleOfRatedTorque) {
  Rig rig("static");
  CanopenDevice& dev = *rig.owned;
  ASSERT_TRUE(dev.configure().ok()) << dev.lastErrorDetail();
  ASSERT_TRUE(dev.activate().ok());
  DeviceSample sample;
  for (int i = 0; i < 5; ++i) {
    {
      const core::IoResult r = dev.read(sample);
      ASSERT_TRUE(r.ok()) << r.reason << " | " << dev.lastErrorDetail();
    }
    ASSERT_TRUE(dev.write(Vec7::Zero()).ok());
  }
  Vec7 tau;
  tau << 0.5, -0.25, 0.1234, 0.05, -0.02, 0.01, 0.03;
  {
    const core::IoResult r = dev.read(sample);
    ASSERT_TRUE(r.ok()) << r.reason << " | " << dev.lastErrorDetail();
  }
  ASSERT_TRUE(dev.write(tau).ok());
  // Not yet applied: the RPDO waits for the next SYNC.
  for (const auto& s : rig.emulator->status())
    EXPECT_EQ(s.applied_torque, 0.0);
  {
    const core::IoResult r = dev.read(sample);  // SYNC: applied now
    ASSERT_TRUE(r.ok()) << r.reason << " | " << dev.lastErrorDetail();
  }
  for (const auto& s : rig.emulator->status()) {
    const double rated = rig.mapping.buses[s.joint < 3 ? 0 : 1]
                             .drives[static_cast<std::size_t>(s.joint < 3 ? s.joint : s.joint - 3)]
                             .rated_torque;
    // Per-mille quantisation: within half a step of the rated torque / 1000.
    EXPECT_NEAR(s.applied_torque, tau(s.joint), 0.5e-3 * rated + 1e-12) << "joint " << s.joint;
  }
}

TEST(CanopenE2E, EstimatesMatchTheInProcessSimulatorOverSeveralSeconds) {
  constexpr std::uint64_t kCycles = 3000;  // 3 s at 1 kHz
  Rig rig("operator", 11);
  auto engine = rig.makeEngine();
  auto sub = engine->subscribe();
  engine->connect();

  registerBuiltinBackends();
  core::DeviceBackendConfig cfg;
  cfg.rate_hz = 1000.0;
  cfg.seed = 11;
  cfg.options["scenario"] = "operator";
  auto sim = core::makeDeviceBackend("sim", rig.model, cfg);
  core::EngineOptions eo;
  eo.try_realtime = false;
  eo.lock_memory = false;
  core::Engine reference(rig.model, std::move(sim), core::makeEstimator("nmkf", rig.model, 1000.0),
                         eo);
  auto ref_sub = reference.subscribe();
  reference.connect();

  // Increments per revolution 2^19: half an increment is pi / 2^19 rad.
  const double half_inc = 3.14159265358979 / 524288.0;
  double max_q = 0.0, max_qhat = 0.0, motion = 0.0;
  std::uint64_t compared = 0;
  core::TelemetrySample a, b;
  for (std::uint64_t done = 0; done < kCycles; done += 500) {
    engine->runCycles(500);
    reference.runCycles(500);
    while (sub->pop(a)) {
      ASSERT_TRUE(ref_sub->pop(b));
      ASSERT_EQ(a.cycle, b.cycle);
      EXPECT_NEAR(a.t, b.t, 1e-9);
      for (int j = 0; j < 7; ++j) {
        max_q = std::max(max_q, std::abs(a.q_meas(j) - b.q_meas(j)));
        max_qhat = std::max(max_qhat, std::abs(a.primary.q(j) - b.primary.q(j)));
        motion = std::max(motion, std::abs(b.q_meas(j) - 0.0));
      }
      ++compared;
    }
  }
  EXPECT_EQ(compared, kCycles);
  const core::EngineStatus st = engine->status();
  EXPECT_EQ(st.fault_count, 0u);
  EXPECT_EQ(st.state, core::DeviceState::Enabled);
  EXPECT_LE(max_q, half_inc * 1.0001);
  EXPECT_LE(max_qhat, 4.0 * half_inc);
  EXPECT_GT(motion, 100.0 * half_inc);  // the plant moved (the comparison is not trivial)
}

// Runs the engine until the device has been enabled for a while, then injects `inject`, and
// checks: the trip reason, that torque is zero in the trip cycle, the detection delay, and the
// recovery after `clear`.
struct FaultCase {
  const char* name;
  const char* reason;
  std::function<void(DriveEmulator&)> inject;
  std::function<void(DriveEmulator&)> clear;
  int max_detect_cycles;
  core::FaultCode code = core::FaultCode::DeviceError;
};

class CanopenFault : public ::testing::TestWithParam<int> {};

std::vector<FaultCase> faultCases() {
  return {
      {"heartbeat", "canopen: heartbeat lost",
       [](DriveEmulator& e) { e.setHeartbeatStopped(1, true); },
       [](DriveEmulator& e) { e.setHeartbeatStopped(1, false); }, 60},
      {"emcy", "canopen: EMCY from a drive", [](DriveEmulator& e) { e.raiseEmcy(4, 0x4310); },
       [](DriveEmulator&) {}, 2},
      // Two missed SYNCs are tolerated at 1 kHz (late samples); the third trips the engine's
      // watchdog and latches the drive's fault in the same cycle.
      {"missing_pdo",
       "canopen: TPDO missing (a drive did not answer more SYNCs in a row than tolerated)",
       [](DriveEmulator& e) { e.dropTpdos(2, 3); }, [](DriveEmulator&) {}, 4,
       core::FaultCode::MissingSample},
      {"pdo_length", "canopen: TPDO of the wrong length",
       [](DriveEmulator& e) { e.corruptTpdoLength(5, 1); }, [](DriveEmulator&) {}, 2},
      {"bus_off", "canopen: bus-off", [](DriveEmulator& e) { e.setBusOff(1, true); },
       [](DriveEmulator& e) { e.setBusOff(1, false); }, 2},
      {"left_enabled", "canopen: a drive left Operation enabled",
       [](DriveEmulator& e) { e.leaveOperationEnabled(0); }, [](DriveEmulator&) {}, 2},
  };
}

TEST_P(CanopenFault, TripsWithZeroTorqueAndRecoversByReset) {
  const FaultCase fc = faultCases()[static_cast<std::size_t>(GetParam())];
  SCOPED_TRACE(fc.name);
  Rig rig("static", 3);
  CanopenDevice* dev = rig.device;
  auto engine = rig.makeEngine();
  auto sub = engine->subscribe();
  engine->connect();
  core::ControlParams cp = engine->options().control;
  engine->runCycles(20);
  ASSERT_TRUE(engine->enableForce(true).posted());
  engine->runCycles(30);
  core::TelemetrySample s;
  while (sub->pop(s)) {
  }
  ASSERT_EQ(engine->status().state, core::DeviceState::Enabled);
  ASSERT_EQ(engine->status().fault_count, 0u);

  const std::uint64_t injected_after = engine->status().cycles;
  fc.inject(*rig.emulator);
  std::uint64_t trip_cycle = 0;
  for (int i = 0; i < 100 && trip_cycle == 0; ++i) {
    engine->runCycles(1);
    while (sub->pop(s)) {
      if (s.state == core::DeviceState::Fault && trip_cycle == 0) {
        trip_cycle = s.cycle + 1;
        EXPECT_EQ(s.tau.norm(), 0.0) << "torque must be zero in the cycle the fault is seen";
      }
    }
  }
  ASSERT_NE(trip_cycle, 0u) << "no trip";
  EXPECT_LE(trip_cycle - injected_after, static_cast<std::uint64_t>(fc.max_detect_cycles));
  // The figure docs/canopen-results.md quotes (lock-step: the same on every run).
  RecordProperty("cycles_to_zero_torque", static_cast<int>(trip_cycle - injected_after));
  std::printf("[ figure   ] %s: zero torque written %d cycle(s) after the injection\n", fc.name,
              static_cast<int>(trip_cycle - injected_after));
  const auto faults = engine->faults();
  ASSERT_FALSE(faults.empty());
  EXPECT_EQ(faults.back().code, fc.code);
  EXPECT_STREQ(faults.back().text, fc.reason);
  // The emulator applies zero torque from the next SYNC on.
  engine->runCycles(2);
  for (const auto& st : rig.emulator->status())
    EXPECT_EQ(st.applied_torque, 0.0) << "joint " << st.joint;
  CanopenStatus cs;
  ASSERT_TRUE(dev->pollStatus(cs));
  EXPECT_TRUE(cs.fault);
  EXPECT_NE(std::string(cs.fault_detail.data()).find(fc.reason), std::string::npos);

  // Recovery: clear the cause, reset (fault reset on the drives, re-enable).
  fc.clear(*rig.emulator);
  engine->runCycles(60);
  const auto ticket = engine->resetFault();
  ASSERT_TRUE(ticket.posted());
  engine->runCycles(20);
  auto ack = engine->commandResult(ticket.seq);
  ASSERT_TRUE(ack.has_value());
  EXPECT_TRUE(ack->ok) << ack->text();
  EXPECT_EQ(engine->status().state, core::DeviceState::Enabled);
  engine->runCycles(50);
  EXPECT_EQ(engine->status().state, core::DeviceState::Enabled);
  EXPECT_EQ(engine->faults().size(), faults.size())
      << "tripped again: " << engine->faults().back().text;
  for (const auto& st : rig.emulator->status()) {
    EXPECT_EQ(st.state, DriveState::OperationEnabled) << "joint " << st.joint;
  }
  (void)cp;
}

// The CANopen backend's cycle under the engine (SYNC, the TPDO wait and decode, the RPDO, the
// status snapshot, the safety checks) allocates nothing on the engine's thread, as the simulated
// one's (test_engine_sim.cpp): with force on, then in every cycle from the injection of each
// fault to its trip and two after. The emulator's thread allocates as it likes; the guard counts
// this thread only.
TEST_P(CanopenFault, TheEngineCycleAllocatesNothingRunningAndThroughTheTrip) {
  const FaultCase fc = faultCases()[static_cast<std::size_t>(GetParam())];
  SCOPED_TRACE(fc.name);
  Rig rig("operator", 5);
  auto engine = rig.makeEngine();
  auto sub = engine->subscribe();
  engine->connect();
  engine->runCycles(20);
  ASSERT_TRUE(engine->enableForce(true).posted());
  engine->runCycles(30);
  ASSERT_EQ(engine->status().state, core::DeviceState::Enabled);
  ASSERT_TRUE(engine->status().force_enabled);
  core::TelemetrySample s;
  const auto oneCycle = [&](const char* when, int k) {
    long count = 0;
    {
      hapticon::test::AllocationGuard guard;
      engine->runCycles(1);
      count = guard.count();
    }
    EXPECT_EQ(count, 0) << when << " cycle " << k;
    while (sub->pop(s)) {
    }
  };
  for (int k = 0; k < 20; ++k)
    oneCycle("running", k);
  fc.inject(*rig.emulator);
  int k = 0;
  for (; k < 100 && engine->status().state != core::DeviceState::Fault; ++k)
    oneCycle("after the injection", k);
  ASSERT_EQ(engine->status().state, core::DeviceState::Fault) << "no trip in " << k << " cycles";
  for (int j = 0; j < 2; ++j)
    oneCycle("in fault", j);
}

INSTANTIATE_TEST_SUITE_P(Faults, CanopenFault, ::testing::Range(0, 6),
                         [](const ::testing::TestParamInfo<int>& i) {
                           return std::string(faultCases()[static_cast<std::size_t>(i.param)].name);
                         });

TEST(CanopenE2E, ResetIsRefusedWhileTheHeartbeatIsStillMissing) {
  Rig rig("static", 3);
  auto engine = rig.makeEngine();
  engine->connect();
  engine->runCycles(20);
  rig.emulator->setHeartbeatStopped(6, true);
  engine->runCycles(80);
  ASSERT_EQ(engine->status().state, core::DeviceState::Fault);
  const auto t = engine->resetFault();
  engine->runCycles(2);
  auto ack = engine->commandResult(t.seq);
  ASSERT_TRUE(ack.has_value());
  EXPECT_FALSE(ack->ok);
  EXPECT_EQ(ack->text(), "canopen: heartbeat lost");
  EXPECT_EQ(engine->status().state, core::DeviceState::Fault);
}

TEST(CanopenE2E, EmulatorGoneEndsInFaultWithTorqueOff) {
  Rig rig("static", 3);
  auto engine = rig.makeEngine();
  auto sub = engine->subscribe();
  engine->connect();
  engine->runCycles(30);
  rig.emulator->stop();
  rig.emulator->disconnectAll();
  engine->runCycles(5);
  EXPECT_EQ(engine->status().state, core::DeviceState::Fault);
  const auto faults = engine->faults();
  ASSERT_FALSE(faults.empty());
  EXPECT_STREQ(faults.back().text, "canopen: connection to the bus lost");
  core::TelemetrySample s;
  while (sub->pop(s)) {
    if (s.state == core::DeviceState::Fault) {
      EXPECT_EQ(s.tau.norm(), 0.0);
    }
  }
  const auto t = engine->resetFault();
  engine->runCycles(2);
  auto ack = engine->commandResult(t.seq);
  ASSERT_TRUE(ack.has_value());
  EXPECT_FALSE(ack->ok);
}

TEST(CanopenE2E, ConfigureRefusesABusOverTheLoadLimitWithTheFigure) {
  core::DeviceModel model = canopenModel();
  CanopenMapping m = canMappingOf(model);
  // All seven drives on one classic bus: far over 80 % worst case at 1 kHz.
  for (const auto& d : m.buses[1].drives)
    m.buses[0].drives.push_back(d);
  m.buses.resize(1);
  CanopenOptions o;
  o.open = [](std::size_t, const std::string&) -> std::unique_ptr<CanChannel> {
    ADD_FAILURE() << "must not open the bus";
    return nullptr;
  };
  CanopenDevice dev(model, m, o);
  const core::IoResult r = dev.configure();
  EXPECT_EQ(r.status, IoStatus::InvalidArgument);
  EXPECT_NE(dev.lastErrorDetail().find("worst-case load"), std::string::npos)
      << dev.lastErrorDetail();
  EXPECT_NE(dev.lastErrorDetail().find("exceeds the limit 80 %"), std::string::npos);
}

TEST(CanopenE2E, ConfigureReportsAMissingBootUpAndSdoAborts) {
  core::DeviceModel model = canopenModel();
  CanopenMapping m = canMappingOf(model);
  // A mapping whose rated torque differs from the drive's 0x6076.
  CanopenMapping wrong = m;
  wrong.buses[0].drives[1].rated_torque = 0.8;
  EmulatorOptions eo;
  DriveEmulator emu(model, m, eo);
  std::vector<std::unique_ptr<CanChannel>> ends;
  for (std::size_t b = 0; b < m.buses.size(); ++b) {
    auto p = makeChannelPair("b");
    ends.push_back(std::move(p.first));
    emu.attach(b, std::move(p.second));
  }
  emu.start();
  CanopenOptions o;
  o.lockstep = true;
  o.open = [&](std::size_t b, const std::string&) { return std::move(ends[b]); };
  CanopenDevice dev(model, wrong, o);
  const core::IoResult r = dev.configure();
  EXPECT_FALSE(r.ok());
  EXPECT_STREQ(r.reason, "canopen: a drive does not match the CAN mapping");
  EXPECT_NE(dev.lastErrorDetail().find("node 2 on can0: rated torque 0x6076 is 1000"),
            std::string::npos)
      << dev.lastErrorDetail();
  emu.stop();

  // Nobody answers: no boot-up.
  auto lonely = makeChannelPair("x");
  auto lonely2 = makeChannelPair("y");
  std::vector<std::unique_ptr<CanChannel>> quiet;
  quiet.push_back(std::move(lonely.first));
  quiet.push_back(std::move(lonely2.first));
  CanopenOptions q;
  q.boot_timeout_s = 0.05;
  q.open = [&](std::size_t b, const std::string&) { return std::move(quiet[b]); };
  CanopenDevice dev2(model, m, q);
  const core::IoResult r2 = dev2.configure();
  EXPECT_STREQ(r2.reason, "canopen: a drive did not boot (no boot-up message)");
  EXPECT_NE(dev2.lastErrorDetail().find("no boot-up from node(s) 1, 2, 3"), std::string::npos)
      << dev2.lastErrorDetail();
}

}  // namespace
}  // namespace hapticon::device
