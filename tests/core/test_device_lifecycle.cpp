// SPDX-License-Identifier: MIT
#include <gtest/gtest.h>

#include <memory>
#include <string>

#include "engine_test_support.hpp"
#include "hapticon/core/engine/device_lifecycle.hpp"

namespace hapticon::core {
namespace {

using test::ScriptedDevice;

struct LifecycleFixture : ::testing::Test {
  ScriptedDevice::Script script;
  ScriptedDevice* dev = nullptr;
  std::unique_ptr<DeviceLifecycle> lc;

  void SetUp() override {
    auto d = std::make_unique<ScriptedDevice>(1000.0, &script);
    dev = d.get();
    lc = std::make_unique<DeviceLifecycle>(std::move(d));
  }
  void toEnabled() {
    ASSERT_TRUE(lc->connect().ok());
    ASSERT_TRUE(lc->enable().ok());
  }
  void toFault() {
    toEnabled();
    ASSERT_TRUE(lc->fault().ok());
  }
};

TEST_F(LifecycleFixture, StartsDisconnectedAndRefusesEverythingButConnectAndDisconnect) {
  EXPECT_EQ(lc->state(), DeviceState::Disconnected);
  EXPECT_EQ(lc->enable().status, IoStatus::NotReady);
  EXPECT_EQ(lc->disable().status, IoStatus::NotReady);
  EXPECT_EQ(lc->fault().status, IoStatus::NotReady);
  EXPECT_EQ(lc->reset().status, IoStatus::NotReady);
  DeviceSample s;
  EXPECT_EQ(lc->read(s).status, IoStatus::NotReady);
  EXPECT_EQ(lc->write(Vec7::Zero()).status, IoStatus::NotReady);
  EXPECT_EQ(lc->state(), DeviceState::Disconnected);
  EXPECT_TRUE(lc->disconnect().ok());
  EXPECT_EQ(dev->configures + dev->activates + dev->shutdowns + dev->reads, 0);
}

TEST_F(LifecycleFixture, ConnectConfiguresAndSecondConnectIsRefused) {
  EXPECT_TRUE(lc->connect().ok());
  EXPECT_EQ(lc->state(), DeviceState::Configured);
  EXPECT_EQ(dev->configures, 1);
  const IoResult again = lc->connect();
  EXPECT_EQ(again.status, IoStatus::NotReady);
  EXPECT_NE(std::string(again.reason).find("already connected"), std::string::npos);
  EXPECT_EQ(dev->configures, 1);
  EXPECT_EQ(lc->state(), DeviceState::Configured);
}

TEST_F(LifecycleFixture, FailedConfigureReturnsToDisconnectedWithReason) {
  script.fail_configure = true;
  const IoResult r = lc->connect();
  EXPECT_EQ(r.status, IoStatus::Failed);
  EXPECT_EQ(lc->state(), DeviceState::Disconnected);
  EXPECT_STREQ(lc->lastError(), "scripted: configure failed");
}

TEST_F(LifecycleFixture, ConfiguredReadsButDoesNotWrite) {
  ASSERT_TRUE(lc->connect().ok());
  DeviceSample s;
  EXPECT_TRUE(lc->read(s).ok());
  EXPECT_EQ(lc->write(Vec7::Ones()).status, IoStatus::NotReady);
  EXPECT_EQ(lc->writeZero().status, IoStatus::NotReady);
  EXPECT_TRUE(dev->writes.empty());
  EXPECT_EQ(lc->fault().status, IoStatus::NotReady);
  EXPECT_EQ(lc->reset().status, IoStatus::NotReady);
}

TEST_F(LifecycleFixture, EnableActivatesAndWritesPass) {
  toEnabled();
  EXPECT_EQ(lc->state(), DeviceState::Enabled);
  EXPECT_EQ(dev->activates, 1);
  EXPECT_TRUE(lc->write(Vec7::Constant(0.5)).ok());
  ASSERT_EQ(dev->writes.size(), 1u);
  EXPECT_EQ(dev->writes[0].tau, Vec7::Constant(0.5));
  EXPECT_EQ(lc->enable().status, IoStatus::NotReady);
  EXPECT_EQ(lc->reset().status, IoStatus::NotReady);
}

TEST_F(LifecycleFixture, FaultBlocksWritesButAllowsZeroAndReads) {
  toFault();
  EXPECT_EQ(lc->state(), DeviceState::Fault);
  EXPECT_EQ(lc->write(Vec7::Constant(0.5)).status, IoStatus::NotReady);
  EXPECT_TRUE(lc->writeZero().ok());
  ASSERT_EQ(dev->writes.size(), 1u);
  EXPECT_EQ(dev->writes[0].tau, Vec7::Zero());
  DeviceSample s;
  EXPECT_TRUE(lc->read(s).ok());
  const IoResult en = lc->enable();
  EXPECT_EQ(en.status, IoStatus::NotReady);
  EXPECT_NE(std::string(en.reason).find("reset"), std::string::npos);
  EXPECT_EQ(lc->fault().status, IoStatus::NotReady);
}

TEST_F(LifecycleFixture, ResetReturnsFromFaultToEnabled) {
  toFault();
  EXPECT_TRUE(lc->reset().ok());
  EXPECT_EQ(lc->state(), DeviceState::Enabled);
  EXPECT_TRUE(lc->write(Vec7::Ones()).ok());
}

TEST_F(LifecycleFixture, DisableFromEnabledAndFromFaultDeactivatesWithZeroTorque) {
  toEnabled();
  EXPECT_TRUE(lc->disable().ok());
  EXPECT_EQ(lc->state(), DeviceState::Configured);
  EXPECT_EQ(dev->deactivates, 1);
  ASSERT_FALSE(dev->writes.empty());
  EXPECT_EQ(dev->writes.back().tau, Vec7::Zero());
  EXPECT_EQ(lc->disable().status, IoStatus::NotReady);

  ASSERT_TRUE(lc->enable().ok());
  ASSERT_TRUE(lc->fault().ok());
  EXPECT_TRUE(lc->disable().ok());
  EXPECT_EQ(lc->state(), DeviceState::Configured);
  EXPECT_EQ(dev->deactivates, 2);
}

TEST_F(LifecycleFixture, DisconnectFromEveryStateShutsDown) {
  ASSERT_TRUE(lc->connect().ok());
  EXPECT_TRUE(lc->disconnect().ok());
  EXPECT_EQ(lc->state(), DeviceState::Disconnected);
  EXPECT_EQ(dev->shutdowns, 1);
  EXPECT_EQ(dev->deactivates, 0);

  toEnabled();
  EXPECT_TRUE(lc->disconnect().ok());
  EXPECT_EQ(lc->state(), DeviceState::Disconnected);
  EXPECT_EQ(dev->shutdowns, 2);
  EXPECT_EQ(dev->deactivates, 1);
  EXPECT_EQ(dev->writes.back().tau, Vec7::Zero());

  toFault();
  EXPECT_TRUE(lc->disconnect().ok());
  EXPECT_EQ(lc->state(), DeviceState::Disconnected);
  EXPECT_EQ(dev->shutdowns, 3);
  EXPECT_EQ(dev->deactivates, 2);

  // And back again: the machine is reusable.
  toEnabled();
  EXPECT_EQ(lc->state(), DeviceState::Enabled);
}

TEST(DeviceLifecycle, RejectsNullBackend) {
  EXPECT_THROW(DeviceLifecycle(nullptr), std::invalid_argument);
}

TEST(DeviceLifecycle, StateNames) {
  EXPECT_EQ(toString(DeviceState::Disconnected), "disconnected");
  EXPECT_EQ(toString(DeviceState::Connecting), "connecting");
  EXPECT_EQ(toString(DeviceState::Configured), "configured");
  EXPECT_EQ(toString(DeviceState::Enabled), "enabled");
  EXPECT_EQ(toString(DeviceState::Fault), "fault");
}

}  // namespace
}  // namespace hapticon::core
