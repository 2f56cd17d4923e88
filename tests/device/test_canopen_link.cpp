// SPDX-License-Identifier: MIT
// The CANopen link under a real machine's timing: missed TPDOs within the tolerance are late
// samples (no fault), a TPDO in after its wait budget is handed in late at its own SYNC's time,
// and a new master brings drives back from whatever the last one left (50 connections in a row,
// one master killed with SIGKILL in the middle of a connection). Lock-step: deterministic.
#include <gtest/gtest.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <thread>

#include "hapticon/core/engine/engine.hpp"
#include "hapticon/core/estimation/estimator.hpp"
#include "hapticon/core/model/device_model.hpp"
#include "hapticon/device/canopen/can_mapping.hpp"
#include "hapticon/device/canopen/canopen_device.hpp"
#include "hapticon/device/canopen/drive_emulator.hpp"
#include "wait_for.hpp"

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

// The emulator (drives that stay powered across masters) and masters made on demand, wired by
// socket pairs.
struct LinkRig {
  LinkRig() : model(canopenModel()), mapping(canMappingOf(model)) {
    EmulatorOptions eo;
    eo.scenario = "static";
    eo.seed = 11;
    eo.lockstep = true;
    eo.persist = true;
    emulator = std::make_unique<DriveEmulator>(model, mapping, eo);
  }
  ~LinkRig() { emulator->stop(); }

  // A new master on new channels (the emulator keeps its drives' state).
  std::unique_ptr<CanopenDevice> connect(double tpdo_wait_s = 0.05) {
    emulator->stop();
    ends.clear();
    raw.clear();
    for (std::size_t b = 0; b < mapping.buses.size(); ++b) {
      auto pair = makeChannelPair("bus" + std::to_string(b));
      raw.push_back(pair.first.get());
      ends.push_back(std::move(pair.first));
      emulator->attach(b, std::move(pair.second));
    }
    emulator->start();
    CanopenOptions o;
    o.lockstep = true;
    o.rate_hz = 1000.0;
    o.tpdo_wait_s = tpdo_wait_s;
    o.open = [this](std::size_t b, const std::string&) { return std::move(ends[b]); };
    return std::make_unique<CanopenDevice>(model, mapping, o);
  }

  core::DeviceModel model;
  CanopenMapping mapping;
  std::unique_ptr<DriveEmulator> emulator;
  std::vector<std::unique_ptr<CanChannel>> ends;
  std::vector<CanChannel*> raw;
};

// read() + write() until every drive is in Operation enabled (at most `cycles`).
bool enableDrives(CanopenDevice& dev, DriveEmulator& emu, int cycles) {
  DeviceSample s;
  if (!dev.activate().ok()) return false;
  for (int k = 0; k < cycles; ++k) {
    if (!dev.read(s).ok()) return false;
    if (!dev.write(Vec7::Zero()).ok()) return false;
    bool all = true;
    for (const auto& st : emu.status())
      all = all && st.state == DriveState::OperationEnabled;
    if (all) return true;
  }
  return false;
}

CanopenStatus latest(CanopenDevice& d) {
  CanopenStatus s;
  d.pollStatus(s);
  return s;
}

TEST(CanopenLink, DefaultToleranceIsTwoMillisecondsOfSyncs) {
  EXPECT_EQ(resolveMaxMissed(-1, 1000.0), 2);
  EXPECT_EQ(resolveMaxMissed(-1, 2000.0), 4);
  EXPECT_EQ(resolveMaxMissed(-1, 4000.0), 8);
  EXPECT_EQ(resolveMaxMissed(-1, 500.0), 1);
  EXPECT_EQ(resolveMaxMissed(-1, 250.0), 0);
  EXPECT_EQ(resolveMaxMissed(3, 1000.0), 3);
}

TEST(CanopenLink, MissedTpdosWithinTheToleranceAreLateSamplesBeyondItAFault) {
  LinkRig rig;
  auto dev = rig.connect();
  ASSERT_TRUE(dev->configure().ok()) << dev->lastErrorDetail();
  EXPECT_EQ(dev->missTolerance(), 2);
  ASSERT_TRUE(enableDrives(*dev, *rig.emulator, 20));
  DeviceSample s;
  rig.emulator->dropTpdos(3, 2);  // joint 4 misses two SYNCs
  for (int k = 0; k < 2; ++k) {
    const core::IoResult r = dev->read(s);
    EXPECT_EQ(r.status, IoStatus::NoData);
    EXPECT_STREQ(r.reason, "canopen: TPDO late (a drive missed the SYNC's wait budget)");
    EXPECT_FALSE(s.valid[3]);
    EXPECT_TRUE(s.valid[2]);
    EXPECT_TRUE(dev->write(Vec7::Zero()).ok()) << "no fault within the tolerance";
  }
  for (int k = 0; k < 10; ++k) {
    ASSERT_TRUE(dev->read(s).ok());
    ASSERT_TRUE(dev->write(Vec7::Zero()).ok());
  }
  CanopenStatus st = latest(*dev);
  EXPECT_FALSE(st.fault);
  EXPECT_EQ(st.drives[3].missed_tpdos, 2u);
  EXPECT_EQ(st.drives[3].longest_gap, 2);
  EXPECT_DOUBLE_EQ(st.drives[3].longest_gap_s, 0.002);
  EXPECT_EQ(st.drives[3].missed_run, 0);
  EXPECT_EQ(st.drives[2].missed_tpdos, 0u);

  rig.emulator->dropTpdos(3, 3);  // three in a row: the third latches
  for (int k = 0; k < 2; ++k) {
    EXPECT_EQ(dev->read(s).status, IoStatus::NoData);
    EXPECT_TRUE(dev->write(Vec7::Zero()).ok());
  }
  const core::IoResult r = dev->read(s);
  EXPECT_EQ(r.status, IoStatus::NoData);
  EXPECT_STREQ(r.reason,
               "canopen: TPDO missing (a drive did not answer more SYNCs in a row than tolerated)");
  EXPECT_EQ(dev->write(Vec7::Constant(0.1)).status, IoStatus::Failed);
  st = latest(*dev);
  EXPECT_TRUE(st.fault);
  EXPECT_NE(std::string(st.fault_detail.data()).find("no TPDO for 3 SYNCs in a row (tolerated 2)"),
            std::string::npos)
      << st.fault_detail.data();
  EXPECT_EQ(st.drives[3].torque_cmd_nm, 0.0);
}

TEST(CanopenLink, ATpdoInAfterItsWaitIsHandedInLateAtItsSyncsTime) {
  LinkRig rig;
  auto dev = rig.connect();
  ASSERT_TRUE(dev->configure().ok()) << dev->lastErrorDetail();
  ASSERT_TRUE(enableDrives(*dev, *rig.emulator, 20));
  DeviceSample before, missed, after;
  ASSERT_TRUE(dev->read(before).ok());
  ASSERT_TRUE(dev->write(Vec7::Zero()).ok());
  // Nobody answers this SYNC within the budget: the emulator is stopped.
  rig.emulator->stop();
  EXPECT_EQ(dev->read(missed).status, IoStatus::NoData);
  EXPECT_FALSE(missed.has_late);
  ASSERT_TRUE(dev->write(Vec7::Zero()).ok());
  // The drives answer it now, before the next SYNC (the emulator handles what is queued).
  for (int k = 0; k < 5; ++k)
    rig.emulator->poll(0.0);
  rig.emulator->start();
  const core::IoResult r = dev->read(after);
  ASSERT_TRUE(r.ok()) << r.reason;
  ASSERT_TRUE(after.has_late);
  // Lock-step time: the late sample is at the missed SYNC's time, one period before this one.
  EXPECT_DOUBLE_EQ(after.late_t, missed.t);
  EXPECT_DOUBLE_EQ(after.t - after.late_t, 1e-3);
  // A static plant at zero torque: the positions of three consecutive SYNCs barely differ.
  EXPECT_LT((after.late_q - before.q).cwiseAbs().maxCoeff(), 1e-3);
  EXPECT_LT((after.late_q - after.q).cwiseAbs().maxCoeff(), 1e-3);
  ASSERT_TRUE(dev->write(Vec7::Zero()).ok());
  ASSERT_TRUE(dev->read(after).ok());
  EXPECT_FALSE(after.has_late);
  for (int k = 0; k < 10; ++k) {  // the status is published every 10 cycles
    ASSERT_TRUE(dev->write(Vec7::Zero()).ok());
    ASSERT_TRUE(dev->read(after).ok());
  }
  const CanopenStatus st = latest(*dev);
  EXPECT_FALSE(st.fault);
  for (int j = 0; j < 7; ++j) {
    EXPECT_EQ(st.drives[static_cast<std::size_t>(j)].missed_tpdos, 1u) << j;
    EXPECT_EQ(st.drives[static_cast<std::size_t>(j)].late_tpdos, 1u) << j;
  }
  EXPECT_EQ(dev->protocolStats().late_samples, 1u);
}

TEST(CanopenLink, FiftyConnectionsInARowFromWhateverTheLastOneLeft) {
  LinkRig rig;
  for (int i = 0; i < 50; ++i) {
    SCOPED_TRACE(i);
    auto dev = rig.connect();
    const core::IoResult c = dev->configure();
    ASSERT_TRUE(c.ok()) << c.reason << ": " << dev->lastErrorDetail();
    ASSERT_TRUE(enableDrives(*dev, *rig.emulator, 20)) << dev->lastErrorDetail();
    DeviceSample s;
    for (int k = 0; k < 5; ++k) {
      ASSERT_TRUE(dev->read(s).ok());
      ASSERT_TRUE(dev->write(Vec7::Constant(0.01)).ok());
    }
    // Leave the drives in a different state each time.
    switch (i % 4) {
      case 0:  // a clean shutdown (switched on disabled / ready to switch on)
        break;
      case 1:  // quick stop: the shutdown controlword does not leave it
        dev->quickStop();
        ASSERT_EQ(dev->read(s).status, IoStatus::Ok);
        dev->write(Vec7::Zero());
        ASSERT_EQ(dev->read(s).status, IoStatus::Ok);
        dev->write(Vec7::Zero());
        break;
      case 2:  // a drive in fault
        rig.emulator->raiseEmcy(i % 7, 0x2310);
        dev->read(s);
        dev->write(Vec7::Zero());
        break;
      case 3:  // a fault on another drive, latched in the master when it shuts down
        rig.emulator->raiseEmcy((i + 3) % 7, 0x4310);
        dev->read(s);
        dev->write(Vec7::Zero());
        break;
    }
    bool left_odd = false;
    for (const auto& st : rig.emulator->status())
      left_odd =
          left_odd || st.state == DriveState::Fault || st.state == DriveState::QuickStopActive;
    if (i % 4 != 0) {
      EXPECT_TRUE(left_odd) << "the case should leave a drive in fault or quick stop";
    }
    dev->shutdown();
  }
}

// A master in a child process, killed with SIGKILL while it runs the cycle with torque (param
// false) or while it sets the drives up (true: just after the emulator answered its first SDO
// request, inside configure()); the next master (this process) connects to the same emulator
// and enables the drives.
class CanopenKill : public ::testing::TestWithParam<bool> {};

TEST_P(CanopenKill, AMasterKilledMidConnectionDoesNotStopTheNext) {
  const bool during_setup = GetParam();
  const core::DeviceModel model = canopenModel();
  const CanopenMapping mapping = canMappingOf(model);
  const std::string base =
      "/tmp/hapticon_link_" + std::to_string(::getpid()) + (during_setup ? "_setup" : "_cycle");
  std::vector<std::string> endpoints;
  std::vector<std::unique_ptr<UnixCanListener>> listeners;
  for (std::size_t b = 0; b < mapping.buses.size(); ++b) {
    endpoints.push_back("unix:" + base + "_" + std::to_string(b));
    listeners.push_back(std::make_unique<UnixCanListener>(endpoints.back().substr(5)));
  }
  CanopenOptions mo;
  mo.lockstep = true;
  mo.rate_hz = 1000.0;
  mo.endpoints = endpoints;
  int ready[2];
  ASSERT_EQ(::pipe(ready), 0);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    // The master to be killed: connect, enable, cycle until killed.
    ::close(ready[0]);
    CanopenDevice dev(model, mapping, mo);
    const char one = 1;
    if (during_setup && ::write(ready[1], &one, 1) != 1) ::_exit(5);
    if (!dev.configure().ok()) ::_exit(3);
    if (!dev.activate().ok()) ::_exit(4);
    DeviceSample s;
    bool told = false;
    for (int k = 0; k < 200000; ++k) {
      dev.read(s);
      dev.write(Vec7::Constant(0.02));
      if (!told && !during_setup && k == 20) {
        const char c = 1;
        if (::write(ready[1], &c, 1) != 1) ::_exit(5);
        told = true;
      }
    }
    ::_exit(6);
  }
  ::close(ready[1]);
  EmulatorOptions eo;
  eo.scenario = "static";
  eo.lockstep = true;
  eo.persist = true;
  DriveEmulator emu(model, mapping, eo);
  std::atomic<bool> stop{false};
  std::thread server([&] {
    // As hapticon-devsim: accept (re)connections, run the drives.
    while (!stop.load()) {
      for (std::size_t b = 0; b < listeners.size(); ++b) {
        if (auto ch = listeners[b]->accept(0.0)) emu.attach(b, std::move(ch));
      }
      emu.poll(0.0005);
    }
  });
  char c = 0;
  pollfd p{ready[0], POLLIN, 0};
  const bool up = ::poll(&p, 1, 20000) == 1 && ::read(ready[0], &c, 1) == 1;
  if (during_setup) {
    // Kill it inside the set-up: once the emulator has answered its first SDO request (bounded
    // wait; the child blocks in configure() until the emulator answers).
    EXPECT_TRUE(hapticon::test::waitFor([&] { return emu.sdoRequests() > 0; }))
        << "the first master sent no SDO request";
  }
  ::kill(child, SIGKILL);
  int status = 0;
  ::waitpid(child, &status, 0);
  ::close(ready[0]);
  EXPECT_TRUE(up) << "the first master did not come up (exit " << WEXITSTATUS(status) << ")";
  EXPECT_TRUE(WIFSIGNALED(status));
  bool enabled_left = false;
  for (const auto& st : emu.status())
    enabled_left = enabled_left || st.state == DriveState::OperationEnabled;
  (void)enabled_left;  // enabled until the emulator sees the channel close, then fault

  CanopenDevice next(model, mapping, mo);
  const core::IoResult r = next.configure();
  EXPECT_TRUE(r.ok()) << r.reason << ": " << next.lastErrorDetail();
  if (r.ok()) {
    EXPECT_TRUE(enableDrives(next, emu, 20)) << next.lastErrorDetail();
    DeviceSample s;
    for (int k = 0; k < 50; ++k) {
      EXPECT_TRUE(next.read(s).ok());
      EXPECT_TRUE(next.write(Vec7::Zero()).ok());
    }
    EXPECT_FALSE(latest(next).fault);
    next.shutdown();
  }
  stop.store(true);
  server.join();
  for (const auto& e : endpoints)
    std::filesystem::remove(e.substr(5));
}

INSTANTIATE_TEST_SUITE_P(Link, CanopenKill, ::testing::Bool(),
                         [](const ::testing::TestParamInfo<bool>& i) {
                           return std::string(i.param ? "DuringSetUp" : "WhileCycling");
                         });

}  // namespace
}  // namespace hapticon::device
