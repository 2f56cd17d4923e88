// SPDX-License-Identifier: MIT
// CommandReceiver: the rules through process() (no socket: malformed, one sender at a time,
// duplicate, out of order, stale) and one run on a 127.0.0.1 socket end to end.

#include <gtest/gtest.h>

#include <chrono>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "hapticon/stream/command_packet.hpp"
#include "hapticon/stream/command_receiver.hpp"
#include "stream_test_support.hpp"
#include "wait_for.hpp"

namespace hapticon::stream {
namespace {

using Bytes = std::vector<std::uint8_t>;
constexpr std::uint32_t kLoopback = 0x7F000001;

Bytes packet(std::uint64_t seq, double fx, double t_send = 0.0) {
  CommandPacket p;
  p.seq = seq;
  p.t_send = t_send;
  p.wrench = {fx, -1.0, 0.5, 0.01, 0.0, -0.02};
  p.gripper = 0.003;
  CommandBinaryBuffer b;
  encodeCommandBinary(p, b);
  return Bytes(b.begin(), b.end());
}

struct Collect {
  std::mutex m;
  std::vector<core::ExternalWrenchCommand> got;
  CommandReceiver::Sink sink() {
    return [this](const core::ExternalWrenchCommand& c) {
      std::lock_guard lock(m);
      got.push_back(c);
    };
  }
};

TEST(CommandReceiver, AcceptsInOrderCommandsFromOneSenderAndCountsEveryDrop) {
  Collect c;
  CommandReceiver r(StreamFormat::Binary, c.sink());
  const SourceAddress a{kLoopback, 40000}, b{kLoopback, 40001};
  EXPECT_TRUE(r.process(packet(1, 2.0), a, 10.0));
  EXPECT_TRUE(r.process(packet(2, 3.0), a, 10.001));
  EXPECT_FALSE(r.process(packet(2, 3.0), a, 10.002));  // duplicate
  EXPECT_FALSE(r.process(packet(1, 3.0), a, 10.003));  // out of order
  EXPECT_FALSE(r.process(packet(9, 3.0), b, 10.004));  // another sender
  const Bytes bad(10, 0);
  EXPECT_FALSE(r.process(bad, a, 10.005));            // malformed
  EXPECT_TRUE(r.process(packet(5, 4.0), a, 10.006));  // a gap is fine
  // Stale on arrival (same clock: loopback): older than 20 ms.
  EXPECT_FALSE(r.process(packet(6, 4.0, 10.006), a, 10.030));
  EXPECT_TRUE(r.process(packet(7, 4.0, 10.025), a, 10.030));

  CommandReceiverStatus s = r.status();
  EXPECT_EQ(s.counts.datagrams, 9u);
  EXPECT_EQ(s.counts.accepted, 4u);
  EXPECT_EQ(s.counts.duplicate, 1u);
  EXPECT_EQ(s.counts.out_of_order, 1u);
  EXPECT_EQ(s.counts.other_sender, 1u);
  EXPECT_EQ(s.counts.stale, 1u);
  EXPECT_EQ(s.counts.malformed[static_cast<std::size_t>(DecodeError::BadMagic)], 1u);
  EXPECT_EQ(s.counts.droppedTotal(), 5u);
  EXPECT_EQ(s.client.address, "127.0.0.1:40000");
  EXPECT_EQ(s.client.sender, 1u);
  EXPECT_EQ(s.client.last_seq, 7u);
  ASSERT_EQ(c.got.size(), 4u);
  EXPECT_EQ(c.got[1].seq, 2u);
  EXPECT_EQ(c.got[1].wrench(0), 3.0);
  EXPECT_EQ(c.got[1].wrench(5), -0.02);
  EXPECT_EQ(c.got[1].gripper_force, 0.003);
  EXPECT_EQ(c.got[1].t_receive, 10.001);
  EXPECT_EQ(c.got[3].t_send, 10.025);

  // The owner silent for more than 0.5 s: the next sender takes over with its own sequence.
  EXPECT_FALSE(r.process(packet(1, 1.0), b, 10.4));
  EXPECT_TRUE(r.process(packet(1, 1.0), b, 10.6));
  s = r.status();
  EXPECT_EQ(s.client.sender, 2u);
  EXPECT_EQ(s.client.address, "127.0.0.1:40001");
  EXPECT_EQ(s.counts.senders, 2u);
  EXPECT_EQ(c.got.back().sender, 2u);
  EXPECT_FALSE(r.process(packet(8, 1.0), a, 10.61));  // the old owner is now the other one
}

TEST(CommandReceiver, JsonCommandsAndMalformedOnesByReason) {
  Collect c;
  CommandReceiver r(StreamFormat::Json, c.sink());
  const SourceAddress a{kLoopback, 40000};
  const auto feed = [&](std::string_view t, double now) {
    return r.process(
        std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(t.data()), t.size()), a,
        now);
  };
  EXPECT_TRUE(feed(R"({"version":1,"seq":1,"wrench":[1,2,3,0,0,0],"gripper":0.01})", 1.0));
  EXPECT_FALSE(feed(R"({"version":2,"seq":2,"wrench":[1,2,3,0,0,0]})", 1.001));
  EXPECT_FALSE(feed(R"({"version":1,"seq":2,"wrench":[1,2,3]})", 1.002));
  EXPECT_FALSE(feed("not json", 1.003));
  const CommandReceiverStatus s = r.status();
  EXPECT_EQ(s.counts.accepted, 1u);
  EXPECT_EQ(s.counts.malformed[static_cast<std::size_t>(DecodeError::WrongVersion)], 1u);
  EXPECT_EQ(s.counts.malformed[static_cast<std::size_t>(DecodeError::WrongLength)], 1u);
  EXPECT_EQ(s.counts.malformed[static_cast<std::size_t>(DecodeError::NotJson)], 1u);
  EXPECT_EQ(s.last_error.error, DecodeError::NotJson);
  ASSERT_EQ(c.got.size(), 1u);
  EXPECT_EQ(c.got[0].wrench(2), 3.0);
}

// The client's rate over windows of 0.25 s (closed by the first receipt at least 0.25 s after
// the window opened) while it sends, and once it has been quiet, at most (commands since the
// window opened + 1) / time since, so it falls instead of holding. Times are exact binary
// fractions (a 1024 Hz sender) passed to process() and status(now): the counts are exact.
TEST(CommandReceiver, TheRateFallsWhenTheClientGoesQuiet) {
  constexpr double kStep = 1.0 / 1024.0;  // [s], exact
  constexpr double kT0 = 1000.0;
  const auto at = [](std::uint64_t k) { return kT0 + kStep * static_cast<double>(k); };
  Collect c;
  CommandReceiver r(StreamFormat::Binary, c.sink(), {.sender_silence_s = 100.0, .stale_s = 0.0});
  const SourceAddress a{kLoopback, 40000};
  // 1000 commands, k = 0 .. 999 at kT0 + k / 1024 s. The first window opens at k = 0 and holds
  // k = 0 .. 256 (257 commands) when k = 256 closes it at 0.25 s; the next two hold 256 each
  // (closed at k = 512 and 768); k = 769 .. 999 (231) are in the open one.
  for (std::uint64_t k = 0; k < 1000; ++k)
    ASSERT_TRUE(r.process(packet(k + 1, 1.0), a, at(k)));
  const CommandReceiverStatus live = r.status(at(999));
  ASSERT_TRUE(live.client.present);
  EXPECT_EQ(live.client.age, 0.0);
  EXPECT_EQ(live.client.rate_hz, 256.0 / 0.25);  // the last closed window's
  // 10 s after the last command: (231 + 1) over the 10 s plus 231 steps since k = 768.
  const double now = at(999) + 10.0;
  const CommandReceiverStatus quiet = r.status(now);
  EXPECT_EQ(quiet.client.age, 10.0);
  EXPECT_DOUBLE_EQ(quiet.client.rate_hz, 232.0 / (now - at(768)));
  EXPECT_EQ(quiet.client.accepted, 1000u);

  // The first window alone: 257 commands over its 0.25 s.
  CommandReceiver first(StreamFormat::Binary, c.sink(),
                        {.sender_silence_s = 100.0, .stale_s = 0.0});
  for (std::uint64_t k = 0; k < 300; ++k)
    ASSERT_TRUE(first.process(packet(k + 1, 1.0), a, at(k)));
  EXPECT_EQ(first.status(at(299)).client.rate_hz, 257.0 / 0.25);
}

TEST(CommandReceiver, ReceivesOnTheLoopbackPort) {
  Collect c;
  const Endpoint at = parseEndpoint("bin:127.0.0.1:" + std::to_string(test::freeLoopbackPort()));
  CommandReceiver r(at, c.sink());
  r.start();
  UdpSocket tx = UdpSocket::sender(at);
  const double before = monotonicSeconds();
  for (std::uint64_t k = 1; k <= 5; ++k) {
    const Bytes b = packet(k, static_cast<double>(k));
    ASSERT_EQ(tx.send(b), 0);
  }
  const Bytes junk(300, 0xAB);
  ASSERT_EQ(tx.send(junk), 0);
  // Wait for all six datagrams (no assertion on how long it takes).
  ASSERT_TRUE(hapticon::test::waitFor([&] { return r.status().counts.datagrams >= 6; }))
      << r.status().counts.datagrams << " of 6 datagrams arrived";
  r.stop();
  const double after = monotonicSeconds();
  const CommandReceiverStatus s = r.status();
  EXPECT_EQ(s.counts.datagrams, 6u);
  EXPECT_EQ(s.counts.accepted, 5u);
  EXPECT_EQ(s.counts.malformedTotal(), 1u);
  EXPECT_EQ(s.client.address.rfind("127.0.0.1:", 0), 0u) << s.client.address;
  ASSERT_EQ(c.got.size(), 5u);
  for (std::size_t k = 0; k < 5; ++k) {
    EXPECT_EQ(c.got[k].seq, k + 1);
    EXPECT_EQ(c.got[k].wrench(0), static_cast<double>(k + 1));
    EXPECT_EQ(c.got[k].wrench(1), -1.0);
    EXPECT_EQ(c.got[k].gripper_force, 0.003);
    // Stamped on receipt, on CLOCK_MONOTONIC: between the first send and the stop.
    EXPECT_GE(c.got[k].t_receive, before);
    EXPECT_LE(c.got[k].t_receive, after);
    if (k > 0) {
      EXPECT_GE(c.got[k].t_receive, c.got[k - 1].t_receive);
    }
  }
}

}  // namespace
}  // namespace hapticon::stream
