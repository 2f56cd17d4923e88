// SPDX-License-Identifier: MIT
// The Streams tab: streams added in the form reach a receiver on 127.0.0.1 once a device is
// connected (stepped mode: counts, not timing), counters show in the table, a remote address is
// refused without "Allow remote" and warned about with it, and streams survive a reconnection.

#include <gtest/gtest.h>

#include <QLabel>
#include <QTableWidget>
#include <string>

#include "hapticon/core/model/device_model.hpp"
#include "hapticon/stream/stream_receiver.hpp"
#include "hapticon/ui/session/device_session.hpp"
#include "hapticon/ui/session/engine_controller.hpp"
#include "hapticon/ui/streams/commands_controller.hpp"
#include "hapticon/ui/streams/streams_controller.hpp"
#include "hapticon/ui/streams/streams_panel.hpp"
#include "qt_app.hpp"

namespace hapticon::ui {
namespace {

ConnectionSettings stepped(const std::string& scenario = "static") {
  ConnectionSettings s;
  s.backend = "sim";
  s.config.rate_hz = 1000.0;
  s.config.seed = 3;
  s.config.options.insert_or_assign("scenario", scenario);
  s.config.options.insert_or_assign("scenario_controller", std::string("1"));
  s.mode = EngineMode::Stepped;
  s.try_realtime = false;
  return s;
}

// A receiver on a free loopback port (bound to port 0 first to find one).
std::unique_ptr<stream::StreamReceiver> receiver(stream::StreamFormat format) {
  stream::Endpoint at = stream::parseEndpoint("json:127.0.0.1:1");
  at.port = 0;  // the kernel picks a free port
  stream::UdpSocket probe = stream::UdpSocket::receiver(at);
  at.port = probe.localPort();
  at.format = format;
  probe = stream::UdpSocket();
  return std::make_unique<stream::StreamReceiver>(at);
}

class StreamsTab : public ::testing::Test {
 protected:
  StreamsTab() : session_(core::DeviceModel{}) { test::qtApp(); }
  DeviceSession session_;
};

TEST_F(StreamsTab, StreamsSendWhileConnectedAndShowTheirCounters) {
  EngineController controller(session_);
  StreamsController& streams = streamsController(controller);
  EXPECT_EQ(&streams, &streamsController(controller));  // one per controller
  StreamsPanel panel(streams, commandsController(controller));
  auto json_rx = receiver(stream::StreamFormat::Json);
  auto bin_rx = receiver(stream::StreamFormat::Binary);

  // Added before connecting: waits for a device.
  panel.setForm(QStringLiteral("json"), QStringLiteral("127.0.0.1"), json_rx->endpoint().port, 0.0,
                false);
  ASSERT_EQ(panel.add(), QString());
  panel.setForm(QStringLiteral("bin"), QStringLiteral("localhost"), bin_rx->endpoint().port, 500.0,
                false);
  ASSERT_EQ(panel.add(), QString());
  EXPECT_FALSE(streams.active());
  ASSERT_EQ(panel.table()->rowCount(), 2);
  EXPECT_EQ(panel.table()->item(1, 2)->text(), QStringLiteral("500 Hz"));
  EXPECT_FALSE(panel.warning()->isVisibleTo(&panel));

  // A duplicate is refused.
  panel.setForm(QStringLiteral("bin"), QStringLiteral("127.0.0.1"), json_rx->endpoint().port, 0.0,
                false);
  EXPECT_NE(panel.add().indexOf(QStringLiteral("already streaming")), -1);

  ASSERT_EQ(controller.connectDevice(stepped()), QString());
  EXPECT_TRUE(streams.active());
  constexpr int kCycles = 10;
  controller.runCycles(kCycles);
  for (int k = 0; k < kCycles; ++k) {
    stream::StatePacket p;
    double receipt = 0.0;
    ASSERT_EQ(json_rx->receive(5.0, p, receipt), stream::StreamReceiver::Result::Packet) << k;
    EXPECT_EQ(p.seq, std::uint64_t(k));
    EXPECT_EQ(p.cycle, std::uint64_t(k));
    if (k % 2 == 0) {  // 500 Hz of 1 kHz
      ASSERT_EQ(bin_rx->receive(5.0, p, receipt), stream::StreamReceiver::Result::Packet) << k;
      EXPECT_EQ(p.cycle, std::uint64_t(k));
    }
  }
  controller.disconnectDevice();  // stops the streamer: every counter final
  EXPECT_FALSE(streams.active());
  ASSERT_EQ(streams.rows().size(), 2u);
  EXPECT_EQ(streams.rows()[0].counters.sent, std::uint64_t(kCycles));
  EXPECT_EQ(streams.rows()[1].counters.sent, std::uint64_t(kCycles / 2));
  EXPECT_EQ(streams.rows()[1].counters.skipped, std::uint64_t(kCycles / 2));
  EXPECT_EQ(panel.table()->item(0, 3)->text(), QString::number(kCycles));
  EXPECT_EQ(panel.table()->item(1, 5)->text(), QString::number(kCycles / 2));

  // A reconnection streams again, from seq 0.
  ASSERT_EQ(controller.connectDevice(stepped()), QString());
  controller.runCycles(1);
  stream::StatePacket p;
  double receipt = 0.0;
  ASSERT_EQ(json_rx->receive(5.0, p, receipt), stream::StreamReceiver::Result::Packet);
  EXPECT_EQ(p.seq, 0u);
  EXPECT_TRUE(streams.removeStream(0));
  EXPECT_EQ(panel.table()->rowCount(), 1);
  controller.disconnectDevice();
}

TEST_F(StreamsTab, RemoteAddressesNeedAllowRemoteAndStayWarnedAbout) {
  EngineController controller(session_);
  StreamsPanel panel(streamsController(controller), commandsController(controller));
  panel.setForm(QStringLiteral("json"), QStringLiteral("192.168.7.9"), 9870, 0.0, false);
  EXPECT_TRUE(panel.warning()->isVisibleTo(&panel));
  EXPECT_NE(panel.warning()->text().indexOf(QStringLiteral("tick \"Allow remote\"")), -1);
  const QString refused = panel.add();
  EXPECT_NE(refused.indexOf(QStringLiteral("192.168.7.9 is not a loopback address")), -1)
      << refused.toStdString();
  EXPECT_TRUE(panel.message()->isVisibleTo(&panel));
  EXPECT_EQ(panel.table()->rowCount(), 0);

  panel.setForm(QStringLiteral("json"), QStringLiteral("192.168.7.9"), 9870, 0.0, true);
  ASSERT_EQ(panel.add(), QString());  // not connected: no datagram leaves
  EXPECT_TRUE(streamsController(controller).anyRemote());
  panel.setForm(QStringLiteral("json"), QStringLiteral("127.0.0.1"), 9870, 0.0, false);
  EXPECT_TRUE(panel.warning()->isVisibleTo(&panel));  // the remote stream in the list
  EXPECT_NE(panel.warning()->text().indexOf(QStringLiteral("Streaming to a remote address")), -1);
  EXPECT_NE(panel.table()->item(0, 0)->text().indexOf(QStringLiteral("remote")), -1);
  ASSERT_TRUE(streamsController(controller).removeStream(0));
  EXPECT_FALSE(panel.warning()->isVisibleTo(&panel));
}

}  // namespace
}  // namespace hapticon::ui
