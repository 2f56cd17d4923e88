// SPDX-License-Identifier: MIT
// hapticon-cli run --device canopen against an in-process drive emulator over unix: sockets
// (lock-step): the missed-sample tolerance option reaches the master and the report.
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <thread>

#include "cli_run.hpp"
#include "hapticon/core/model/device_model.hpp"
#include "hapticon/device/can/can_channel.hpp"
#include "hapticon/device/canopen/can_mapping.hpp"
#include "hapticon/device/canopen/drive_emulator.hpp"

namespace hapticon {
namespace {

using test::runCliInProcess;

TEST(CliRunCanopen, MaxMissedReachesTheMasterAndTheReport) {
  const core::DeviceModel model = core::loadDeviceModel(
      (std::filesystem::path(core::referenceDevicePath()).parent_path() / "reference-canopen.json")
          .string());
  const device::CanopenMapping mapping = device::canMappingOf(model);
  const std::string base = "/tmp/hapticon_cli_run_" + std::to_string(::getpid());
  std::vector<std::unique_ptr<device::UnixCanListener>> listeners;
  std::string ends;
  for (std::size_t b = 0; b < mapping.buses.size(); ++b) {
    const std::string path = base + "_" + std::to_string(b);
    listeners.push_back(std::make_unique<device::UnixCanListener>(path));
    ends += (b > 0 ? ",unix:" : "unix:") + path;
  }
  device::EmulatorOptions eo;
  eo.scenario = "static";
  eo.scenario_controller = true;  // the scenario holds the joints (the run writes no torque)
  eo.lockstep = true;
  device::DriveEmulator emu(model, mapping, eo);
  std::atomic<bool> stop{false};
  std::thread server([&] {
    while (!stop.load()) {
      for (std::size_t b = 0; b < listeners.size(); ++b) {
        if (auto ch = listeners[b]->accept(0.0)) emu.attach(b, std::move(ch));
      }
      emu.poll(0.0005);
    }
  });
  const auto r = runCliInProcess({"run", "--device", "canopen", "--can", ends, "--can-lockstep",
                                  "--duration", "0.2", "--no-realtime", "--max-missed", "3"});
  const auto bad = runCliInProcess(
      {"run", "--device", "canopen", "--can", ends, "--duration", "0.1", "--max-missed", "-1"});
  stop.store(true);
  server.join();
  for (std::size_t b = 0; b < listeners.size(); ++b)
    std::filesystem::remove(base + "_" + std::to_string(b));

  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json doc = nlohmann::json::parse(r.out);
  EXPECT_EQ(doc["cycles"], 200);
  EXPECT_TRUE(doc["faults"].empty()) << doc["faults"].dump();
  EXPECT_EQ(doc["missed_samples"]["tolerated"], 3);
  EXPECT_EQ(doc["missed_samples"]["total"], 0);  // lock-step: every TPDO within the budget
  EXPECT_EQ(doc["missed_samples"]["longest_gap_cycles"], 0);
  EXPECT_EQ(doc["can"]["protocol"]["max_missed"], 3);
  ASSERT_EQ(doc["can"]["drives"].size(), 7u);
  for (const auto& d : doc["can"]["drives"]) {
    EXPECT_EQ(d["missed_tpdos"], 0);
    EXPECT_EQ(d["longest_gap_cycles"], 0);
    EXPECT_TRUE(d.contains("late_tpdos"));
  }
  EXPECT_NE(bad.code, 0);
  EXPECT_NE(bad.err.find("--max-missed"), std::string::npos) << bad.err;
}

}  // namespace
}  // namespace hapticon
