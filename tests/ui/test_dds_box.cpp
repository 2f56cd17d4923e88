// SPDX-License-Identifier: MIT
// The Streams tab's "DDS (ROS 2)" group (DdsBox, DdsController). With DDS built: the sim in
// stepped mode, "Publish state" ticked, and a dds::DdsStateReceiver in this process reads, for
// each cycle run, the t and q of the engine's telemetry; a WrenchStamped written with
// dds::DdsWrenchSender reaches the engine through the console's arbiter (the demanded wrench is
// what was sent); unticking stops both (the peers lose their match, the arbiter its source).
// Without DDS: the group holds the not-built note and nothing else. Every participant is on the
// loopback configuration (127.0.0.1); polls are bounded and no timing is asserted.

#include <gtest/gtest.h>

#include <QCheckBox>
#include <QDoubleSpinBox>
#include <QLabel>
#include <QSpinBox>
#include <array>
#include <chrono>
#include <string>
#include <thread>

#include "hapticon/core/model/device_model.hpp"
#include "hapticon/stream/state_packet.hpp"
#include "hapticon/ui/session/device_session.hpp"
#include "hapticon/ui/session/engine_controller.hpp"
#include "hapticon/ui/streams/commands_controller.hpp"
#include "hapticon/ui/streams/dds_box.hpp"
#include "hapticon/ui/streams/dds_controller.hpp"
#include "hapticon/ui/streams/streams_controller.hpp"
#include "hapticon/ui/streams/streams_panel.hpp"
#include "qt_app.hpp"
#include "stepped_sim.hpp"

#ifdef HAPTICON_WITH_DDS
#include "hapticon/dds/dds_command.hpp"
#include "hapticon/dds/dds_domain.hpp"
#include "hapticon/dds/dds_state_receiver.hpp"
#endif

namespace hapticon::ui {
namespace {

class DdsGroup : public ::testing::Test {
 protected:
  DdsGroup() : session_(core::DeviceModel{}) { test::qtApp(); }
  DeviceSession session_;
};

// Each test exists in every build; the ones that do not apply to this build report themselves as
// skipped, with the reason.
constexpr const char* kNeedsDds =
    "this console is built without the DDS transport (HAPTICON_WITH_DDS off: Cyclone DDS, "
    "cyclonedds-dev, was not found): the DDS group cannot publish or take commands";
constexpr const char* kNeedsNoDds =
    "this console has the DDS transport: the \"not built in\" note is for builds without it";

#ifdef HAPTICON_WITH_DDS

ConnectionSettings stepped() {
  return test::steppedStaticSim(5);
}

// Processes events and polls `done` until it holds or about 20 s passed (bounded; no timing
// asserted).
template <typename F>
bool pollUntil(F done) {
  for (int i = 0; i < 4000; ++i) {
    QCoreApplication::processEvents();
    if (done()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return done();
}

// Domains 170.. for the console's tests (the DDS tests use 150.., the CLI's 200..).
constexpr int kDomain = 171;

#endif

TEST_F(DdsGroup, PublishesTheEnginesStateAndTakesWrenchCommandsThroughTheArbiter) {
#ifndef HAPTICON_WITH_DDS
  GTEST_SKIP() << kNeedsDds;
#else
  test::QtWarningGuard guard;
  EngineController controller(session_);
  DdsController& dds = ddsController(controller);
  EXPECT_EQ(&dds, &ddsController(controller));  // one per controller
  StreamsPanel panel(streamsController(controller), commandsController(controller), &dds);
  DdsBox* box = panel.dds();
  ASSERT_NE(box, nullptr);
  ASSERT_NE(box->publish(), nullptr);
  EXPECT_TRUE(box->note()->text().contains(QStringLiteral("127.0.0.1")));
  EXPECT_TRUE(box->note()->text().contains(QStringLiteral("multicast off")));
  EXPECT_TRUE(box->note()->text().contains(
      QStringLiteral("rt/hapticon/pose, twist, accel, joint_states, state")));
  EXPECT_EQ(box->rate()->value(), DdsController::kDefaultRateHz);

  box->domain()->setValue(kDomain);
  ASSERT_EQ(dds.domain(), kDomain);
  box->rate()->setValue(0.0);  // every cycle: one sample per cycle run
  ASSERT_EQ(controller.connectDevice(stepped()), QString());
  box->publish()->setChecked(true);
  ASSERT_TRUE(dds.publishing());
  ASSERT_TRUE(dds.publisherActive()) << dds.problem().toStdString();
  EXPECT_FALSE(box->domain()->isEnabled());  // the domain is fixed while publishing
  // A domain change is refused while on, with the reason.
  EXPECT_NE(dds.setDomain(kDomain + 1), QString());
  EXPECT_EQ(dds.domain(), kDomain);

  const std::shared_ptr<dds::DdsDomain> domain = dds::DdsDomain::open({kDomain, ""});
  ASSERT_TRUE(domain->loopback());
  dds::DdsStateReceiver rx(domain);
  ASSERT_TRUE(pollUntil([&] {
    dds.refresh();
    return rx.matchedWriters() >= 1 && dds.publisher().readers >= 1;
  }));
  EXPECT_TRUE(box->publisher()->text().contains(QStringLiteral("<b>1</b> matched")))
      << box->publisher()->text().toStdString();

  // One cycle at a time: the sample received is the one the engine just produced.
  int matched = 0;
  for (int k = 0; k < 20; ++k) {
    controller.runCycles(1);
    ASSERT_TRUE(controller.hasLatest());
    stream::StatePacket want;
    stream::makeStatePacket(controller.latest(), 0, want);
    dds::DdsStateSample got;
    bool same = false;
    // Best effort, keep last 1: wait for this cycle's sample (an older one may come first).
    for (int tries = 0; tries < 2000 && !same; ++tries) {
      if (rx.receive(0.01, got) != dds::DdsStateReceiver::Result::Sample) continue;
      same = got.packet.t == want.t;
    }
    if (!same) continue;  // lost on the way: counted below, not a failure of the console
    ++matched;
    for (int j = 0; j < 7; ++j)
      EXPECT_EQ(got.packet.q[static_cast<std::size_t>(j)], want.q[static_cast<std::size_t>(j)]);
  }
  EXPECT_GE(matched, 10) << "of 20 cycles";
  // The publisher counts a sample after writing it, so its count may trail the last receipt.
  EXPECT_TRUE(pollUntil([&] {
    dds.refresh();
    return dds.publisher().published >= static_cast<std::uint64_t>(matched);
  })) << dds.publisher().published
      << " published, " << matched << " received";
  EXPECT_TRUE(box->publisher()->text().contains(QStringLiteral("publishing at every cycle")));
  // A new rate while publishing restarts the publisher at it.
  box->rate()->setValue(500.0);
  EXPECT_TRUE(dds.publisherActive());
  EXPECT_EQ(dds.rateHz(), 500.0);
  EXPECT_EQ(dds.publisher().rate_hz, 500.0);
  EXPECT_TRUE(box->publisher()->text().contains(QStringLiteral("publishing at 500 Hz")));

  // Wrench commands: through the arbiter's "dds" source into the stepped engine.
  ASSERT_EQ(controller.enableForce(true), QString());
  controller.runCycles(2);
  box->commands()->setChecked(true);
  ASSERT_TRUE(dds.takingCommands());
  ASSERT_GT(dds.source(), 0);
  dds::DdsWrenchSender tx(domain);
  ASSERT_TRUE(pollUntil([&] {
    dds.refresh();
    return tx.matchedReaders() >= 1 && dds.writers() >= 1;
  }));
  const std::array<double, 6> kWrench{0.5, -0.25, 1.0, 0.01, 0.0, -0.02};
  // A command older than 20 ms on arrival is stale: on a loaded machine send again.
  bool accepted = false;
  for (int tries = 0; tries < 50 && !accepted; ++tries) {
    ASSERT_EQ(tx.sendNow(kWrench), 0);
    const std::uint64_t before = dds.receiver().counts.datagrams;
    pollUntil([&] {
      dds.refresh();
      return dds.receiver().counts.datagrams > before;
    });
    accepted = dds.receiver().counts.accepted >= 1;
  }
  ASSERT_TRUE(accepted) << "stale " << dds.receiver().counts.stale;
  ASSERT_TRUE(dds.receiver().client.present);
  EXPECT_TRUE(box->receiver()->text().contains(
      QString::fromStdString(dds.receiver().client.address).toHtmlEscaped()));
  const std::vector<stream::CommandSourceStatus> sources =
      controller.commands().sources(stream::monotonicSeconds());
  ASSERT_EQ(sources.size(), 1u);
  EXPECT_EQ(sources[0].name, DdsController::kSourceName);
  EXPECT_TRUE(sources[0].owner);
  controller.runCycles(1);
  const core::ExternalWrenchTelemetry& e = controller.latest().external;
  EXPECT_GE(e.accepted, 1u);
  for (int i = 0; i < 6; ++i)
    EXPECT_EQ(e.demanded(i), kWrench[static_cast<std::size_t>(i)]) << i;

  // The receiver keeps running across a reconnection; the publisher starts anew.
  controller.disconnectDevice();
  EXPECT_TRUE(dds.takingCommands());
  EXPECT_FALSE(dds.publisherActive());
  EXPECT_TRUE(dds.publishing());
  ASSERT_EQ(controller.connectDevice(stepped()), QString());
  EXPECT_TRUE(dds.publisherActive());
  EXPECT_EQ(dds.publisher().published, 0u);

  // Unticking stops both: the peers lose their match, the arbiter the source.
  box->publish()->setChecked(false);
  box->commands()->setChecked(false);
  EXPECT_FALSE(dds.publishing());
  EXPECT_FALSE(dds.publisherActive());
  EXPECT_FALSE(dds.takingCommands());
  EXPECT_EQ(dds.source(), 0);
  EXPECT_TRUE(controller.commands().sources(stream::monotonicSeconds()).empty());
  EXPECT_TRUE(box->domain()->isEnabled());
  EXPECT_TRUE(pollUntil([&] { return rx.matchedWriters() == 0 && tx.matchedReaders() == 0; }));
  // What the reader still holds from before is taken; the cycles run now publish nothing.
  dds::DdsStateSample late;
  while (rx.receive(0.05, late) == dds::DdsStateReceiver::Result::Sample) {
  }
  const std::uint64_t published = dds.publisher().published;
  controller.runCycles(5);
  EXPECT_EQ(rx.receive(0.05, late), dds::DdsStateReceiver::Result::Timeout);
  dds.refresh();
  EXPECT_EQ(dds.publisher().published, published);  // the last counters stay on show
  EXPECT_TRUE(guard.warnings().isEmpty()) << guard.warnings().join('\n').toStdString();
#endif
}

TEST_F(DdsGroup, KeepsTakingCommandsUntilTheControllerCloses) {
#ifndef HAPTICON_WITH_DDS
  GTEST_SKIP() << kNeedsDds;
#else
  auto controller = std::make_unique<EngineController>(session_);
  DdsController& dds = ddsController(*controller);
  ASSERT_EQ(dds.setDomain(kDomain + 2), QString());
  EXPECT_NE(dds.setDomain(-1), QString());
  EXPECT_NE(dds.setPublishing(true, -5.0), QString());
  EXPECT_FALSE(dds.publishing());
  ASSERT_EQ(dds.setCommands(true), QString());
  ASSERT_EQ(dds.setPublishing(true), QString());  // no device: starts on connect
  EXPECT_FALSE(dds.publisherActive());
  ASSERT_EQ(controller->connectDevice(stepped()), QString());
  EXPECT_TRUE(dds.publisherActive());
  controller->runCycles(3);
  controller.reset();  // closing(): both stop before the arbiter and the engine go
#endif
}

TEST_F(DdsGroup, SaysDdsIsNotBuiltIn) {
#ifdef HAPTICON_WITH_DDS
  GTEST_SKIP() << kNeedsNoDds;
#else
  EngineController controller(session_);
  DdsController& dds = ddsController(controller);
  EXPECT_FALSE(DdsController::built());
  EXPECT_EQ(dds.setPublishing(true), QString::fromLatin1(DdsController::kNotBuilt));
  EXPECT_EQ(dds.setCommands(true), QString::fromLatin1(DdsController::kNotBuilt));
  StreamsPanel panel(streamsController(controller), commandsController(controller), &dds);
  DdsBox* box = panel.dds();
  ASSERT_NE(box, nullptr);
  EXPECT_EQ(box->note()->text(),
            QStringLiteral("DDS is not built in (Cyclone DDS was not found at build time)"));
  EXPECT_FALSE(box->note()->isEnabled());
  EXPECT_EQ(box->publish(), nullptr);
  EXPECT_EQ(box->commands(), nullptr);
  EXPECT_EQ(box->publisher(), nullptr);
#endif
}

}  // namespace
}  // namespace hapticon::ui
