// SPDX-License-Identifier: MIT
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <random>
#include <thread>
#include <vector>

#include "hapticon/core/util/spsc_ring.hpp"
#include "hapticon/core/engine/timing_histogram.hpp"

namespace hapticon::core {
namespace {

TEST(SpscRing, FifoOrderAndWrapAround) {
  SpscRing<int, 8> ring;
  int out = -1;
  EXPECT_FALSE(ring.tryPop(out));
  int next_in = 0, next_out = 0;
  // Push and pop in uneven batches so the indices wrap many times.
  for (int round = 0; round < 50; ++round) {
    const int n_push = 1 + round % 4;  // at most 4 queued before: never full
    for (int i = 0; i < n_push; ++i)
      ASSERT_TRUE(ring.tryPush(next_in++));
    const int n_pop = n_push - (round % 3 == 0 ? 1 : 0);
    for (int i = 0; i < n_pop; ++i) {
      ASSERT_TRUE(ring.tryPop(out));
      EXPECT_EQ(out, next_out++);
    }
    while (ring.size() > 4) {
      ASSERT_TRUE(ring.tryPop(out));
      EXPECT_EQ(out, next_out++);
    }
  }
  while (ring.tryPop(out))
    EXPECT_EQ(out, next_out++);
  EXPECT_EQ(next_out, next_in);
  EXPECT_EQ(ring.dropped(), 0u);
}

TEST(SpscRing, FullRingDropsNewestAndCounts) {
  SpscRing<int, 4> ring;
  for (int i = 0; i < 4; ++i)
    EXPECT_TRUE(ring.tryPush(i));
  EXPECT_FALSE(ring.tryPush(100));
  EXPECT_FALSE(ring.tryPush(101));
  EXPECT_EQ(ring.dropped(), 2u);
  EXPECT_EQ(ring.size(), 4u);
  EXPECT_EQ(ring.pushed(), 4u);
  int out = 0;
  for (int i = 0; i < 4; ++i) {
    ASSERT_TRUE(ring.tryPop(out));
    EXPECT_EQ(out, i);  // the oldest survive
  }
  EXPECT_TRUE(ring.tryPush(5));
  ASSERT_TRUE(ring.tryPop(out));
  EXPECT_EQ(out, 5);
}

// A producer and a slow consumer on two threads: every received item arrives in order, nothing
// is duplicated, and received + dropped == produced.
TEST(SpscRing, ProducerConsumerThreadsCountEverything) {
  struct Item {
    std::uint64_t seq = 0;
    std::uint64_t check = 0;  // seq * constant: detects torn copies
  };
  constexpr std::uint64_t kItems = 400000;
  constexpr std::uint64_t kMul = 0x9E3779B97F4A7C15ull;
  SpscRing<Item, 256> ring;
  std::atomic<bool> done{false};
  std::uint64_t received = 0, last = 0, torn = 0, out_of_order = 0;
  std::thread consumer([&] {
    Item it;
    bool first = true;
    std::uint64_t spin = 0;
    for (;;) {
      if (ring.tryPop(it)) {
        if (it.check != it.seq * kMul) ++torn;
        if (!first && it.seq <= last) ++out_of_order;
        first = false;
        last = it.seq;
        ++received;
        // Lag now and then so the producer overruns the ring.
        if ((++spin & 0xFF) == 0) std::this_thread::yield();
      } else if (done.load(std::memory_order_acquire)) {
        if (!ring.tryPop(it)) break;
        if (it.check != it.seq * kMul) ++torn;
        if (!first && it.seq <= last) ++out_of_order;
        first = false;
        last = it.seq;
        ++received;
      }
    }
  });
  for (std::uint64_t i = 0; i < kItems; ++i)
    ring.tryPush(Item{i, i * kMul});
  done.store(true, std::memory_order_release);
  consumer.join();
  EXPECT_EQ(torn, 0u);
  EXPECT_EQ(out_of_order, 0u);
  EXPECT_EQ(received + ring.dropped(), kItems);
  EXPECT_EQ(ring.pushed(), received);
  EXPECT_GT(received, 0u);
}

TEST(TimingHistogram, PercentilesMatchSortedSamples) {
  TimingHistogram h;
  std::mt19937_64 rng(7);
  std::exponential_distribution<double> dist(1.0 / 40e-6);  // mean 40 µs
  std::vector<double> us;
  for (int i = 0; i < 20000; ++i) {
    const double s = dist(rng);
    h.add(s);
    us.push_back(s * 1e6);
  }
  std::sort(us.begin(), us.end());
  const auto at = [&](double f) {
    const auto k = static_cast<std::size_t>(std::ceil(f * static_cast<double>(us.size()))) - 1;
    return us[k];
  };
  const Percentiles p = h.percentiles();
  EXPECT_EQ(p.count, 20000u);
  // Reported as the upper edge of the 1 µs bin holding the rank.
  EXPECT_LE(at(0.5), p.p50);
  EXPECT_GT(at(0.5) + 1.0, p.p50);
  EXPECT_LE(at(0.99), p.p99);
  EXPECT_GT(at(0.99) + 1.0, p.p99);
  EXPECT_DOUBLE_EQ(p.max, us.back());
}

TEST(TimingHistogram, OverflowBinReportsTheExactMaximum) {
  TimingHistogram h;
  for (int i = 0; i < 10; ++i)
    h.add(0.5);  // 500 ms, far beyond the 5 ms of bins
  h.add(-1.0);   // negative counts as zero
  const Percentiles p = h.percentiles();
  EXPECT_EQ(p.count, 11u);
  EXPECT_DOUBLE_EQ(p.max, 500000.0);
  EXPECT_DOUBLE_EQ(p.p50, 500000.0);
  h.clear();
  EXPECT_EQ(h.percentiles().count, 0u);
  EXPECT_EQ(h.percentiles().p99, 0.0);
}

}  // namespace
}  // namespace hapticon::core
