// SPDX-License-Identifier: MIT
// CommandArbiter: one owner of the engine's slot across sources, take-over after silence,
// release, per-source sender ids, and many threads posting as one writer.

#include <gtest/gtest.h>

#include <atomic>
#include <set>
#include <stdexcept>
#include <thread>
#include <vector>

#include "hapticon/stream/command_arbiter.hpp"

namespace hapticon::stream {
namespace {

core::ExternalWrenchCommand command(std::uint32_t sender, std::uint64_t seq) {
  core::ExternalWrenchCommand c;
  c.sender = sender;
  c.seq = seq;
  c.wrench[0] = static_cast<double>(seq);
  return c;
}

TEST(CommandArbiter, FirstPosterOwnsUntilSilentThenAnotherTakesOver) {
  std::vector<core::ExternalWrenchCommand> got;
  CommandArbiter arbiter([&](const core::ExternalWrenchCommand& c) { got.push_back(c); }, 0.5);
  const int udp = arbiter.addSource("udp");
  const int scene = arbiter.addSource("scene");
  EXPECT_EQ(arbiter.owner(0.0), 0);

  EXPECT_TRUE(arbiter.post(udp, command(1, 1), 10.0));
  EXPECT_EQ(arbiter.owner(10.0), udp);
  EXPECT_FALSE(arbiter.post(scene, command(1, 1), 10.2));  // udp spoke 0.2 s ago
  EXPECT_TRUE(arbiter.post(udp, command(1, 2), 10.4));
  EXPECT_FALSE(arbiter.post(scene, command(1, 2), 10.9));  // 0.5 s after: not yet silent
  EXPECT_TRUE(arbiter.post(scene, command(1, 3), 10.95));  // 0.55 s: udp is silent
  EXPECT_EQ(arbiter.owner(10.95), scene);
  EXPECT_FALSE(arbiter.post(udp, command(1, 3), 11.0));

  ASSERT_EQ(got.size(), 3u);
  EXPECT_EQ(got[0].seq, 1u);
  EXPECT_EQ(got[1].seq, 2u);
  EXPECT_EQ(got[2].seq, 3u);
  // The two sources' sender 1 are different senders for the engine.
  EXPECT_EQ(got[0].sender, got[1].sender);
  EXPECT_NE(got[0].sender, got[2].sender);

  const auto status = arbiter.sources(11.0);
  ASSERT_EQ(status.size(), 2u);
  EXPECT_EQ(status[0].name, "udp");
  EXPECT_EQ(status[0].posted, 2u);
  EXPECT_EQ(status[0].refused, 1u);
  EXPECT_FALSE(status[0].owner);
  EXPECT_EQ(status[1].posted, 1u);
  EXPECT_EQ(status[1].refused, 2u);
  EXPECT_TRUE(status[1].owner);
  EXPECT_DOUBLE_EQ(status[1].last_post, 10.95);
}

TEST(CommandArbiter, ReleaseAndRemoveFreeTheSlotAtOnce) {
  int posted = 0;
  CommandArbiter arbiter([&](const core::ExternalWrenchCommand&) { ++posted; });
  const int a = arbiter.addSource("a");
  const int b = arbiter.addSource("b");
  EXPECT_TRUE(arbiter.post(a, command(1, 1), 1.0));
  arbiter.release(a);
  EXPECT_EQ(arbiter.owner(1.0), 0);
  EXPECT_TRUE(arbiter.post(b, command(1, 1), 1.01));
  EXPECT_TRUE(arbiter.removeSource(b));
  EXPECT_FALSE(arbiter.removeSource(b));
  EXPECT_EQ(arbiter.owner(1.02), 0);
  EXPECT_FALSE(arbiter.post(b, command(1, 2), 1.02));  // unknown now
  EXPECT_TRUE(arbiter.post(a, command(1, 2), 1.03));
  EXPECT_EQ(posted, 3);
}

TEST(CommandArbiter, ANewClientOfOneSourceIsANewSender) {
  std::set<std::uint32_t> senders;
  CommandArbiter arbiter([&](const core::ExternalWrenchCommand& c) { senders.insert(c.sender); });
  const int udp = arbiter.addSource("udp");
  EXPECT_TRUE(arbiter.post(udp, command(1, 5), 0.0));
  EXPECT_TRUE(arbiter.post(udp, command(2, 1), 0.1));
  EXPECT_TRUE(arbiter.post(udp, command(1, 6), 0.2));
  EXPECT_EQ(senders.size(), 2u);
}

TEST(CommandArbiter, RefusesBadArguments) {
  EXPECT_THROW(CommandArbiter(nullptr), std::invalid_argument);
  EXPECT_THROW(CommandArbiter([](const core::ExternalWrenchCommand&) {}, 0.0),
               std::invalid_argument);
  EXPECT_THROW(CommandArbiter([](const core::ExternalWrenchCommand&) {}, -1.0),
               std::invalid_argument);
}

// Two threads posting through their sinks: the post function is never entered by two at once
// (it stands for the engine slot's single writer).
TEST(CommandArbiter, SinksOfManyThreadsAreOneWriter) {
  std::atomic<int> inside{0};
  std::atomic<int> overlaps{0};
  std::atomic<int> posted{0};
  CommandArbiter arbiter(
      [&](const core::ExternalWrenchCommand&) {
        if (inside.fetch_add(1) != 0) overlaps.fetch_add(1);
        posted.fetch_add(1);
        inside.fetch_sub(1);
      },
      100.0);
  const int a = arbiter.addSource("a");
  auto sink = arbiter.sinkFor(a);
  std::vector<std::thread> threads;
  for (int t = 0; t < 2; ++t)
    threads.emplace_back([&, t] {
      for (int i = 0; i < 20000; ++i)
        sink(command(static_cast<std::uint32_t>(t + 1), i));
    });
  for (auto& th : threads)
    th.join();
  EXPECT_EQ(overlaps.load(), 0);
  EXPECT_EQ(posted.load(), 40000);
}

}  // namespace
}  // namespace hapticon::stream
