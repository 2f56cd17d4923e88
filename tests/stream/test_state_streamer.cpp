// SPDX-License-Identifier: MIT
// The streamer live: the engine on the simulated device in stepped mode, a StateStreamer with
// streams to 127.0.0.1, and receivers. Every datagram arrives in order and holds exactly the
// packet of the telemetry sample of its cycle; a decimated stream sends every k-th sample; a
// stream nobody listens to counts its failures; the per-packet path allocates nothing.

#include <gtest/gtest.h>

#include <cerrno>
#include <memory>
#include <string>

#include "alloc_guard.hpp"
#include "hapticon/core/engine/engine.hpp"
#include "hapticon/device/sim/sim_device.hpp"
#include "hapticon/stream/state_streamer.hpp"
#include "hapticon/stream/stream_receiver.hpp"
#include "stream_test_support.hpp"

namespace hapticon::stream {
namespace {

Endpoint loopback(StreamFormat f) {
  Endpoint e = parseEndpoint("json:127.0.0.1:" + std::to_string(test::freeLoopbackPort()));
  e.format = f;
  return e;
}

struct StreamerFixture : ::testing::Test {
  core::DeviceModel model;
  std::unique_ptr<core::Engine> engine;
  std::unique_ptr<core::TelemetrySubscription> tel;

  void SetUp() override {
    device::SimDeviceOptions so;
    so.scenario = "smooth";
    so.rate_hz = 1000.0;
    so.seed = 5;
    so.scenario_controller = true;
    core::EngineOptions eo;
    eo.rate_hz = 1000.0;
    engine = std::make_unique<core::Engine>(model, std::make_unique<device::SimDevice>(model, so),
                                            core::makeEstimator("nmkf", model, 1000.0), eo);
    engine->connect();
    tel = engine->subscribe();
  }
};

// Waits for the next datagram (the streamer sends within its poll interval; the timeout only
// guards against a hang).
StatePacket next(StreamReceiver& rx) {
  StatePacket p;
  double receipt = 0.0;
  const auto r = rx.receive(5.0, p, receipt);
  EXPECT_EQ(r, StreamReceiver::Result::Packet)
      << "last: " << toString(rx.last().error) << " " << rx.last().detail;
  return p;
}

TEST_F(StreamerFixture, EveryCycleArrivesInOrderWithTheTelemetryOfItsCycle) {
  StreamReceiver json_rx(loopback(StreamFormat::Json));
  StreamReceiver bin_rx(loopback(StreamFormat::Binary));
  StreamReceiver slow_rx(loopback(StreamFormat::Binary));
  StateStreamer streamer(engine->subscribe());
  const int a = streamer.addStream(json_rx.endpoint());
  const int b = streamer.addStream(bin_rx.endpoint());
  const int c = streamer.addStream(slow_rx.endpoint(), 250.0);  // every 4th cycle at 1 kHz
  EXPECT_NE(a, b);

  constexpr int kCycles = 200;
  for (int k = 0; k < kCycles; ++k) {
    engine->runCycles(1);
    core::TelemetrySample s;
    ASSERT_TRUE(tel->pop(s));
    ASSERT_EQ(s.cycle, std::uint64_t(k));
    StatePacket want;
    makeStatePacket(s, std::uint64_t(k), want);
    EXPECT_GT(want.t_mono, 0.0);
    const StatePacket j = next(json_rx);
    const StatePacket bin = next(bin_rx);
    ASSERT_EQ(j, want) << "json, cycle " << k;
    StatePacket want_bin = want;  // the binary packet does not carry the passivity
    want_bin.passivity_environment = PassivityPacket{};
    want_bin.passivity_external = PassivityPacket{};
    ASSERT_EQ(bin, want_bin) << "bin, cycle " << k;
    if (k % 4 == 0) {
      const StatePacket d = next(slow_rx);
      EXPECT_EQ(d.seq, std::uint64_t(k / 4));
      EXPECT_EQ(d.cycle, std::uint64_t(k));
      EXPECT_EQ(d.t, s.t);
    }
  }
  // The estimate became valid and the handle moved (the smooth scenario): real content.
  StatePacket last;
  makeStatePacket(
      [&] {
        core::TelemetrySample s;
        engine->runCycles(1);
        EXPECT_TRUE(tel->pop(s));
        return s;
      }(),
      0, last);
  EXPECT_TRUE(last.valid());
  EXPECT_TRUE(last.flags & kFlagHandleValid);
  streamer.stop();

  for (const StreamReceiver* rx : {&json_rx, &bin_rx}) {
    EXPECT_EQ(rx->counts().accepted, std::uint64_t(kCycles));
    EXPECT_EQ(rx->counts().rejectedTotal(), 0u);
    EXPECT_EQ(rx->counts().lost, 0u);
    EXPECT_EQ(rx->counts().late, 0u);
    EXPECT_EQ(rx->latencies().size(), std::size_t(kCycles));
    for (double l : rx->latencies())
      EXPECT_GT(l, 0.0);  // received after the cycle began
  }
  const auto st = streamer.streams();
  ASSERT_EQ(st.size(), 3u);
  EXPECT_EQ(st[0].id, a);
  EXPECT_EQ(st[0].sent, std::uint64_t(kCycles + 1));
  EXPECT_EQ(st[1].sent, std::uint64_t(kCycles + 1));
  EXPECT_EQ(st[2].id, c);
  EXPECT_EQ(st[2].rate_hz, 250.0);
  EXPECT_EQ(st[2].sent, std::uint64_t(kCycles / 4 + 1));
  EXPECT_EQ(st[2].skipped, std::uint64_t(kCycles + 1 - (kCycles / 4 + 1)));
  for (const StreamStatus& x : st) {
    EXPECT_EQ(x.failed, 0u);
    EXPECT_EQ(x.dropped, 0u);
    EXPECT_EQ(x.last_error, "");
  }
}

TEST_F(StreamerFixture, ARemovedStreamStopsWhileTheOthersGoOn) {
  StreamReceiver rx(loopback(StreamFormat::Json));
  StateStreamer streamer(engine->subscribe());
  const Endpoint nobody = loopback(StreamFormat::Binary);  // bound by no one
  const int dead = streamer.addStream(nobody);
  const int live = streamer.addStream(rx.endpoint());
  constexpr int kCycles = 20;
  for (int k = 0; k < kCycles; ++k) {
    engine->runCycles(1);
    EXPECT_EQ(next(rx).seq, std::uint64_t(k));  // the other stream is not held up
  }
  EXPECT_TRUE(streamer.removeStream(dead));
  EXPECT_FALSE(streamer.removeStream(dead));
  engine->runCycles(1);
  EXPECT_EQ(next(rx).seq, std::uint64_t(kCycles));
  streamer.stop();
  const auto st = streamer.streams();
  ASSERT_EQ(st.size(), 1u);
  EXPECT_EQ(st[0].id, live);
  EXPECT_EQ(st[0].sent, std::uint64_t(kCycles + 1));
  EXPECT_EQ(st[0].failed, 0u);
}

TEST_F(StreamerFixture, NoReceiverMeansRefusedDatagrams) {
  StreamReceiver rx(loopback(StreamFormat::Json));  // paces the test
  StateStreamer streamer(engine->subscribe());
  const int dead = streamer.addStream(loopback(StreamFormat::Binary));
  streamer.addStream(rx.endpoint());
  constexpr int kCycles = 10;
  for (int k = 0; k < kCycles; ++k) {
    engine->runCycles(1);
    next(rx);
  }
  streamer.stop();
  const auto st = streamer.streams();
  ASSERT_EQ(st[0].id, dead);
  // Loopback answers a datagram to a closed port with ICMP port unreachable; the socket reports
  // it on its next send, which fails.
  EXPECT_EQ(st[0].sent + st[0].failed, std::uint64_t(kCycles));
  EXPECT_GE(st[0].failed, 1u);
  EXPECT_EQ(st[0].last_errno, ECONNREFUSED);
  EXPECT_FALSE(st[0].last_error.empty());
}

TEST(StateStreamer, RefusesBadArguments) {
  EXPECT_THROW(StateStreamer(nullptr), std::invalid_argument);
  auto hub = std::make_shared<core::TelemetryHub>();
  EXPECT_THROW(StateStreamer(hub->subscribe(), StreamerOptions{0.0}), std::invalid_argument);
  EXPECT_THROW(StateStreamer(hub->subscribe(), StreamerOptions{200e-6, 100}),
               std::invalid_argument);
  EXPECT_THROW(StateStreamer(hub->subscribe(), StreamerOptions{200e-6, -1}), std::invalid_argument);
  StateStreamer s(hub->subscribe());
  EXPECT_EQ(s.scheduler(), "SCHED_OTHER (not requested)");
  const Endpoint e = loopback(StreamFormat::Json);
  EXPECT_THROW(s.addStream(e, -1.0), std::invalid_argument);
  EXPECT_THROW(s.addStream(e, std::numeric_limits<double>::quiet_NaN()), std::invalid_argument);
  EXPECT_TRUE(s.streams().empty());
  // A port already bound cannot be listened on twice.
  StreamReceiver rx(e);
  EXPECT_THROW(StreamReceiver{e}, SocketError);
}

TEST(StateStreamer, PerPacketPathAllocatesNothing) {
  const core::TelemetrySample s = test::sampleTelemetry(9);
  StreamReceiver rx(loopback(StreamFormat::Json));
  UdpSocket tx = UdpSocket::sender(rx.endpoint());
  StatePacket p;
  JsonBuffer json;
  BinaryBuffer bin;
  long allocations = 0;
  {
    hapticon::test::AllocationGuard guard;
    makeStatePacket(s, 1, p);
    const std::size_t n = encodeJson(p, json);
    encodeBinary(p, bin);
    EXPECT_EQ(tx.send(json.data(), n), 0);
    allocations = guard.count();
  }
  EXPECT_EQ(allocations, 0);
  StatePacket got;
  double receipt = 0.0;
  ASSERT_EQ(rx.receive(5.0, got, receipt), StreamReceiver::Result::Packet);
  EXPECT_EQ(got, p);
}

}  // namespace
}  // namespace hapticon::stream
