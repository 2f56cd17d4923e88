// SPDX-License-Identifier: MIT
// The console's command port (the Streams tab's "Commands in" group) and its way into the
// engine: datagrams sent from this test to 127.0.0.1 reach the panel's counters and client
// (bounded polls, no timing asserted), the engine in stepped mode takes the newest command
// through EngineController::commands(), the port keeps listening across disconnect and
// reconnect, a remote address is refused without "Allow remote" and warned about with it (parse
// only: nothing is sent or bound off the loopback), and the arbiter posts nowhere once the
// engine is gone, also while a receiver's thread posts during a reconnection or the
// controller's destruction.

#include <gtest/gtest.h>

#include <QCheckBox>
#include <QLabel>
#include <QTableWidget>
#include <array>
#include <atomic>
#include <chrono>
#include <string>
#include <thread>
#include <vector>

#include "hapticon/core/model/device_model.hpp"
#include "hapticon/stream/command_arbiter.hpp"
#include "hapticon/stream/command_packet.hpp"
#include "hapticon/stream/state_packet.hpp"
#include "hapticon/stream/udp_socket.hpp"
#include "hapticon/ui/session/device_session.hpp"
#include "hapticon/ui/session/engine_controller.hpp"
#include "hapticon/ui/streams/command_port_box.hpp"
#include "hapticon/ui/streams/commands_controller.hpp"
#include "hapticon/ui/streams/streams_controller.hpp"
#include "hapticon/ui/streams/streams_panel.hpp"
#include "qt_app.hpp"
#include "stepped_sim.hpp"
#include "wait_for.hpp"

namespace hapticon::ui {
namespace {

ConnectionSettings stepped() {
  return test::steppedStaticSim();
}

// A free port on 127.0.0.1 (bound to port 0 once to find one).
std::uint16_t freePort() {
  stream::Endpoint at = stream::parseEndpoint("json:127.0.0.1:1");
  at.port = 0;
  const stream::UdpSocket probe = stream::UdpSocket::receiver(at);
  return probe.localPort();
}

const std::array<double, 6> kWrench{0.5, -0.25, 1.0, 0.01, 0.0, -0.02};

int sendJson(stream::UdpSocket& s, std::uint64_t seq, const std::array<double, 6>& w = kWrench,
             double gripper = 0.4) {
  stream::CommandPacket p;
  p.seq = seq;
  p.t_send = 0.0;  // unknown: no stale check, whatever the machine's load
  p.wrench = w;
  p.gripper = gripper;
  stream::CommandJsonBuffer b;
  const std::size_t n = stream::encodeCommandJson(p, b);
  return s.send(b.data(), n);
}

// Refreshes and processes events until `done` or about 20 s (bounded; no timing asserted).
template <typename F>
bool pollUntil(CommandsController& commands, F done) {
  for (int i = 0; i < 4000; ++i) {
    QCoreApplication::processEvents();
    commands.refresh();
    if (done()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return false;
}

bool has(const QLabel* l, const QString& s) {
  return l->text().contains(s);
}

class CommandPort : public ::testing::Test {
 protected:
  CommandPort() : session_(core::DeviceModel{}) { test::qtApp(); }
  DeviceSession session_;
};

TEST_F(CommandPort, ShowsTheClientItsRateAndEveryCounterAndReachesTheEngine) {
  test::QtWarningGuard guard;
  EngineController controller(session_);
  CommandsController& commands = commandsController(controller);
  EXPECT_EQ(&commands, &commandsController(controller));  // one per controller
  StreamsPanel panel(streamsController(controller), commands);
  CommandPortBox* box = panel.commandPort();
  ASSERT_NE(box, nullptr);
  EXPECT_NE(box->state()->text().indexOf(QStringLiteral("Not listening")), -1);
  EXPECT_NE(box->note()->text().indexOf(QStringLiteral("No device connected")), -1);

  const std::uint16_t port = freePort();
  box->setEndpoint(QStringLiteral("json"), QStringLiteral("127.0.0.1"), port);
  ASSERT_EQ(box->listen(), QString());
  ASSERT_TRUE(commands.listening());
  const std::string spec = "json:127.0.0.1:" + std::to_string(port);
  EXPECT_NE(box->state()->text().indexOf(QString::fromStdString(spec)), -1);
  EXPECT_FALSE(panel.warning()->isVisibleTo(&panel));

  ASSERT_EQ(controller.connectDevice(stepped()), QString());
  controller.runCycles(3);
  commands.refresh();
  ASSERT_TRUE(box->note()->isVisibleTo(&panel));
  EXPECT_NE(box->note()->text().indexOf(QStringLiteral("Force output is off")), -1);
  ASSERT_EQ(controller.enableForce(true), QString());
  controller.runCycles(3);
  ASSERT_TRUE(controller.status().force_enabled);
  commands.refresh();
  EXPECT_FALSE(box->note()->isVisibleTo(&panel));

  // Batches of 100 commands a millisecond or more apart until the receiver has a rate (its
  // 0.25 s window closed on a receipt; under load a batch may arrive in one burst), then one of
  // each drop: a duplicate, an older seq, a malformed datagram, another sender.
  const stream::Endpoint to = stream::parseEndpoint(spec);
  stream::UdpSocket tx = stream::UdpSocket::sender(to);
  stream::UdpSocket other = stream::UdpSocket::sender(to);
  std::uint64_t sent = 0;
  for (int batch = 0; batch < 20 && !(commands.receiver().client.rate_hz > 0.0); ++batch) {
    for (int k = 0; k < 100; ++k) {
      ASSERT_EQ(sendJson(tx, ++sent), 0);
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    ASSERT_TRUE(pollUntil(commands, [&] { return commands.receiver().counts.accepted >= sent; }));
  }
  ASSERT_GT(commands.receiver().client.rate_hz, 0.0);
  const std::uint64_t kSent = sent;
  ASSERT_EQ(sendJson(tx, kSent), 0);  // duplicate
  ASSERT_EQ(sendJson(tx, 10), 0);     // out of order
  const std::string junk = "not json";
  ASSERT_EQ(tx.send(junk.data(), junk.size()), 0);
  ASSERT_EQ(sendJson(other, 1), 0);  // the first client owns the port
  ASSERT_TRUE(pollUntil(commands, [&] {
    return commands.receiver().counts.datagrams >= kSent + 4;
  })) << commands.receiver().counts.datagrams;

  const stream::CommandReceiverStatus& r = commands.receiver();
  EXPECT_EQ(r.counts.datagrams, kSent + 4);
  EXPECT_EQ(r.counts.accepted, kSent);
  EXPECT_EQ(r.counts.duplicate, 1u);
  EXPECT_EQ(r.counts.out_of_order, 1u);
  EXPECT_EQ(r.counts.other_sender, 1u);
  EXPECT_EQ(r.counts.malformed[static_cast<std::size_t>(stream::DecodeError::NotJson)], 1u);
  EXPECT_EQ(r.counts.stale, 0u);
  ASSERT_TRUE(r.client.present);
  EXPECT_EQ(r.client.sender, 1u);
  EXPECT_EQ(r.client.last_seq, kSent);

  // The panel shows what the controller read, in the same refresh.
  EXPECT_TRUE(has(box->client(), QString::fromStdString(r.client.address))) << r.client.address;
  EXPECT_EQ(r.client.address.rfind("127.0.0.1:", 0), 0u);
  EXPECT_TRUE(has(box->client(), QStringLiteral("sender 1")));
  EXPECT_TRUE(has(box->client(), QStringLiteral("%1 Hz").arg(r.client.rate_hz, 0, 'f', 0)))
      << box->client()->text().toStdString();
  EXPECT_TRUE(has(box->client(), QStringLiteral("ms ago")) ||
              has(box->client(), QStringLiteral("s ago")));
  EXPECT_TRUE(
      has(box->client(), QStringLiteral("<b>%1</b> of %2 datagrams").arg(kSent).arg(kSent + 4)))
      << box->client()->text().toStdString();
  EXPECT_TRUE(has(box->drops(), QStringLiteral("<b>4</b>"))) << box->drops()->text().toStdString();
  EXPECT_TRUE(has(box->drops(), QStringLiteral("not_json 1")));
  for (const char* kind : {"duplicate", "out of order", "other sender"}) {
    EXPECT_TRUE(has(box->drops(), QStringLiteral("<td>%1</td><td>&nbsp;&nbsp;</td><td>1</td>")
                                      .arg(QString::fromLatin1(kind))))
        << kind << ": " << box->drops()->text().toStdString();
  }

  // The arbiter passed every accepted command on; the port's source owns the slot.
  ASSERT_EQ(commands.sources().size(), 1u);
  EXPECT_EQ(commands.sources()[0].name, "udp " + spec);
  EXPECT_EQ(commands.sources()[0].posted, kSent);
  EXPECT_TRUE(commands.sources()[0].owner);
  EXPECT_TRUE(has(box->engine(), QString::fromStdString("udp " + spec + " (posted " +
                                                        std::to_string(kSent) + ", refused 0)")))
      << box->engine()->text().toStdString();

  // The engine takes the newest command at its next cycle: what it demanded is what was sent.
  controller.runCycles(1);
  commands.refresh();
  ASSERT_TRUE(commands.engineSide().has_value());
  const core::ExternalWrenchTelemetry e = *commands.engineSide();
  EXPECT_EQ(e.accepted, 1u);
  EXPECT_EQ(e.seq, kSent);
  for (int i = 0; i < 6; ++i) {
    EXPECT_EQ(e.demanded(i), kWrench[static_cast<std::size_t>(i)]) << i;
    const int digits = i >= 3 ? 4 : 3;
    EXPECT_EQ(box->wrench()->item(0, i)->text(),
              QString::number(kWrench[static_cast<std::size_t>(i)], 'f', digits))
        << i;
    EXPECT_EQ(box->wrench()->item(1, i)->text(), QString::number(e.applied(i), 'f', digits)) << i;
  }
  EXPECT_EQ(e.gripper_demanded, 0.4);  // the gripper force sent [N], unchanged on the way
  EXPECT_EQ(box->wrench()->item(0, 6)->text(), QStringLiteral("0.400"));
  EXPECT_EQ(box->wrench()->item(1, 6)->text(), QString::number(e.gripper_applied, 'f', 3));
  EXPECT_TRUE(has(box->engine(), QStringLiteral("1, dropped by seq 0")))
      << box->engine()->text().toStdString();
  // The console's status carries the engine's command counters.
  EXPECT_EQ(controller.status().external_accepted, 1u);

  // Disconnected, the port keeps listening and counting; a reconnection renders again.
  controller.disconnectDevice();
  commands.refresh();
  EXPECT_TRUE(commands.listening());
  EXPECT_FALSE(commands.engineSide().has_value());
  EXPECT_NE(box->note()->text().indexOf(QStringLiteral("No device connected")), -1);
  ASSERT_EQ(sendJson(tx, kSent + 1), 0);
  ASSERT_TRUE(
      pollUntil(commands, [&] { return commands.receiver().counts.accepted == kSent + 1; }));
  ASSERT_EQ(controller.connectDevice(stepped()), QString());
  controller.runCycles(2);
  commands.refresh();
  ASSERT_TRUE(commands.engineSide().has_value());
  EXPECT_EQ(commands.engineSide()->accepted, 0u);  // nothing posted while disconnected arrives
  ASSERT_EQ(sendJson(tx, kSent + 2), 0);
  ASSERT_TRUE(
      pollUntil(commands, [&] { return commands.receiver().counts.accepted == kSent + 2; }));
  controller.runCycles(1);
  commands.refresh();
  EXPECT_EQ(commands.engineSide()->accepted, 1u);
  EXPECT_EQ(commands.engineSide()->seq, kSent + 2);

  // Stop keeps the last counters and gives the arbiter's slot up.
  box->stop();
  EXPECT_FALSE(commands.listening());
  EXPECT_TRUE(commands.sources().empty());
  EXPECT_EQ(commands.receiver().counts.accepted, kSent + 2);
  EXPECT_NE(box->state()->text().indexOf(QStringLiteral("Stopped")), -1);
  controller.disconnectDevice();
  EXPECT_TRUE(guard.warnings().isEmpty()) << guard.warnings().join('\n').toStdString();
}

TEST_F(CommandPort, ARemoteAddressNeedsAllowRemoteAndIsWarnedAbout) {
  EngineController controller(session_);
  StreamsPanel panel(streamsController(controller), commandsController(controller));
  CommandPortBox* box = panel.commandPort();
  EXPECT_FALSE(panel.warning()->isVisibleTo(&panel));
  box->setEndpoint(QStringLiteral("bin"), QStringLiteral("192.168.7.9"), 9880);
  EXPECT_TRUE(panel.warning()->isVisibleTo(&panel));
  EXPECT_NE(panel.warning()->text().indexOf(
                QStringLiteral("tick \"Allow remote\" to accept commands from another machine")),
            -1)
      << panel.warning()->text().toStdString();
  const QString refused = box->listen();
  EXPECT_NE(refused.indexOf(QStringLiteral("192.168.7.9 is not a loopback address")), -1)
      << refused.toStdString();
  EXPECT_TRUE(box->message()->isVisibleTo(&panel));
  EXPECT_FALSE(commandsController(controller).listening());

  // The tab's one checkbox: ticked, the warning says what a remote port means (nothing is bound).
  panel.allowRemote()->setChecked(true);
  EXPECT_TRUE(panel.warning()->isVisibleTo(&panel));
  EXPECT_NE(panel.warning()->text().indexOf(QStringLiteral("accepts forces from another machine")),
            -1)
      << panel.warning()->text().toStdString();
  box->setEndpoint(QStringLiteral("bin"), QStringLiteral("127.0.0.1"), 9880);
  EXPECT_FALSE(panel.warning()->isVisibleTo(&panel));
  // The same checkbox governs the streams' form.
  panel.setForm(QStringLiteral("json"), QStringLiteral("192.168.7.9"), 9870, 0.0, false);
  EXPECT_FALSE(panel.allowRemote()->isChecked());
  EXPECT_TRUE(panel.warning()->isVisibleTo(&panel));
}

// The arbiter of EngineController posts into the engine connected now, and nowhere once it is
// gone: a command posted while disconnected never reaches the next engine, and a thread posting
// all along a series of reconnections crashes nothing.
TEST_F(CommandPort, TheControllersArbiterReachesTheCurrentEngineOnly) {
  EngineController controller(session_);
  stream::CommandArbiter& arbiter = controller.commands();
  const int source = arbiter.addSource("test");
  const auto sink = arbiter.sinkFor(source);
  core::ExternalWrenchCommand c;
  c.sender = 1;
  c.wrench << 0.3, 0.0, -0.2, 0.0, 0.01, 0.0;

  sink(c);  // no engine: goes nowhere
  ASSERT_EQ(controller.connectDevice(stepped()), QString());
  controller.runCycles(2);
  EXPECT_EQ(controller.latest().external.accepted, 0u);
  c.seq = 1;
  sink(c);
  controller.runCycles(1);
  EXPECT_EQ(controller.latest().external.accepted, 1u);
  EXPECT_EQ(controller.latest().external.demanded, c.wrench);
  EXPECT_EQ(controller.status().external_accepted, 1u);

  controller.disconnectDevice();
  c.seq = 2;
  sink(c);
  ASSERT_EQ(controller.connectDevice(stepped()), QString());
  controller.runCycles(2);
  EXPECT_EQ(controller.latest().external.accepted, 0u);
  EXPECT_EQ(controller.status().external_accepted, 0u);

  // A poster on a thread of its own while the engine comes and goes: every command passes the
  // arbiter (the only source), and the engine connected at the end renders the last one.
  std::atomic<bool> stop{false};
  std::atomic<std::uint64_t> posted{0};
  std::atomic<std::uint64_t> last_seq{0};
  std::thread poster([&] {
    core::ExternalWrenchCommand p = c;
    for (std::uint64_t k = 10; !stop.load(); ++k) {
      p.seq = k;
      sink(p);
      last_seq.store(k);
      posted.fetch_add(1);
      std::this_thread::yield();
    }
  });
  for (int round = 0; round < 5; ++round) {
    controller.disconnectDevice();
    ASSERT_EQ(controller.connectDevice(stepped()), QString());
    controller.runCycles(5);
  }
  // Some commands posted into the last engine, then the poster stops.
  const std::uint64_t at_last_connect = posted.load();
  const bool more = hapticon::test::waitFor([&] { return posted.load() >= at_last_connect + 20; });
  stop.store(true);
  poster.join();
  ASSERT_TRUE(more) << "the poster stopped posting";
  const std::vector<stream::CommandSourceStatus> st = arbiter.sources(stream::monotonicSeconds());
  ASSERT_EQ(st.size(), 1u);
  EXPECT_EQ(st[0].posted, 3u + posted.load());  // the three single ones above, and the thread's
  EXPECT_EQ(st[0].refused, 0u);
  controller.runCycles(1);
  EXPECT_EQ(controller.latest().external.seq, last_seq.load());
  EXPECT_EQ(controller.latest().external.demanded, c.wrench);
  controller.disconnectDevice();
  EXPECT_TRUE(arbiter.removeSource(source));
}

// The controller goes away while a client is sending to the console's port: the receiver stops
// before the arbiter it posts into (EngineController::closing()).
TEST_F(CommandPort, DestroyingTheControllerWhileACommandArrivesCrashesNothing) {
  const std::uint16_t port = freePort();
  const std::string spec = "bin:127.0.0.1:" + std::to_string(port);
  std::atomic<bool> stop{false};
  std::atomic<std::uint64_t> arrived{0};
  {
    auto controller = std::make_unique<EngineController>(session_);
    CommandsController& commands = commandsController(*controller);
    ASSERT_EQ(commands.listen(QString::fromStdString(spec), false), QString());
    ASSERT_EQ(controller->connectDevice(stepped()), QString());
    std::thread client([&] {
      stream::UdpSocket tx = stream::UdpSocket::sender(stream::parseEndpoint(spec));
      stream::CommandPacket p;
      for (std::uint64_t k = 1; !stop.load(); ++k) {
        p.seq = k;
        stream::CommandBinaryBuffer b;
        stream::encodeCommandBinary(p, b);
        tx.send(b);
        std::this_thread::sleep_for(std::chrono::microseconds(300));
      }
    });
    ASSERT_TRUE(pollUntil(commands, [&] { return commands.receiver().counts.accepted >= 20; }));
    arrived.store(commands.receiver().counts.accepted);
    controller.reset();  // while the client still sends
    stop.store(true);
    client.join();
  }
  EXPECT_GE(arrived.load(), 20u);
}

}  // namespace
}  // namespace hapticon::ui
