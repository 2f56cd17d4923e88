// SPDX-License-Identifier: MIT
// LatestWins, the DDS publisher's choice of what to write (pacing.hpp), driven with chosen times
// (no thread, no clock): of the samples drained in one wake-up only the newest the rate lets
// through is kept, the older ones are counted as superseded, a sample older than max_age at its
// turn is never taken (counted as stale), and every sample offered is accounted for exactly once.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <random>

#include "hapticon/stream/pacing.hpp"

namespace hapticon::stream {
namespace {

constexpr double kMaxAge = 0.020;  // [s]

TEST(LatestWins, OneSamplePerWakeUpIsTakenEveryTime) {
  LatestWins w(0.0, kMaxAge);
  for (int k = 0; k < 100; ++k) {
    const double t_mono = 10.0 + 0.00025 * k;
    ASSERT_TRUE(w.offer(0.00025 * k));
    ASSERT_TRUE(w.pending());
    ASSERT_TRUE(w.take(t_mono, t_mono + 100e-6));
    ASSERT_FALSE(w.pending());
  }
  EXPECT_EQ(w.superseded(), 0u);
  EXPECT_EQ(w.stale(), 0u);
  EXPECT_EQ(w.skipped(), 0u);
}

TEST(LatestWins, ABacklogKeepsTheNewestAndCountsTheOthersAsSuperseded) {
  LatestWins w(0.0, kMaxAge);
  int kept = -1;
  for (int k = 0; k < 7; ++k) {
    if (w.offer(0.001 * k)) kept = k;
  }
  EXPECT_EQ(kept, 6);
  EXPECT_EQ(w.superseded(), 6u);
  EXPECT_TRUE(w.take(5.0, 5.001));
  // Nothing kept: nothing to take, nothing counted.
  EXPECT_FALSE(w.take(5.0, 5.001));
  EXPECT_EQ(w.stale(), 0u);
  EXPECT_EQ(w.superseded(), 6u);
}

TEST(LatestWins, AStaleSampleIsNeverTakenAndIsCounted) {
  LatestWins w(0.0, kMaxAge);
  ASSERT_TRUE(w.offer(1.0));
  EXPECT_FALSE(w.take(2.0, 2.0 + 0.0201));  // 20.1 ms old
  EXPECT_EQ(w.stale(), 1u);
  EXPECT_FALSE(w.pending());  // dropped, not retried
  ASSERT_TRUE(w.offer(1.001));
  EXPECT_TRUE(w.take(2.0, 2.0 + 0.0199));  // 19.9 ms old: still goes
  ASSERT_TRUE(w.offer(1.002));
  EXPECT_FALSE(w.take(std::numeric_limits<double>::quiet_NaN(), 2.0));  // no valid time
  EXPECT_EQ(w.stale(), 2u);
  EXPECT_EQ(w.superseded(), 0u);
}

TEST(LatestWins, TheRateDecidesFirstAndOnlyWhatPassesCanBeSuperseded) {
  // 250 Hz of a 1 kHz device time: 0.001 passes, then the next due at 0.005.
  LatestWins w(250.0, kMaxAge);
  double kept = -1.0;
  for (int k = 1; k <= 8; ++k) {
    const double t = 0.001 * k;
    if (w.offer(t)) kept = t;
  }
  EXPECT_DOUBLE_EQ(kept, 0.005);
  EXPECT_EQ(w.skipped(), 6u);
  EXPECT_EQ(w.superseded(), 1u);  // 0.001, replaced by 0.005 before its turn
  EXPECT_TRUE(w.take(3.0, 3.0));
}

// Seeded random wake-ups: batches of 0 to 40 samples, each taken at a random delay of up to
// 50 ms. No sample older than max_age is taken, and every offered sample is taken, skipped,
// superseded or stale, exactly once.
TEST(LatestWins, RandomWakeUpsNeverTakeAnOldSampleAndLoseNoneUncounted) {
  std::mt19937_64 rng(20261225);
  std::uniform_int_distribution<int> batch(0, 40);
  std::uniform_real_distribution<double> delay(0.0, 0.050);
  LatestWins w(1000.0, kMaxAge);  // every fourth of a 4 kHz device time
  std::uint64_t offered = 0, taken = 0;
  double t = 0.0;
  for (int wake = 0; wake < 20000; ++wake) {
    const int n = batch(rng);
    double kept_t_mono = std::nan("");
    for (int i = 0; i < n; ++i) {
      t += 0.00025;
      ++offered;
      if (w.offer(t)) kept_t_mono = 100.0 + t;  // t_mono = device time + a fixed offset
    }
    const double now = 100.0 + t + delay(rng);
    if (w.take(kept_t_mono, now)) {
      ++taken;
      ASSERT_LE(now - kept_t_mono, kMaxAge) << "wake-up " << wake;
    }
  }
  EXPECT_EQ(offered, taken + w.skipped() + w.superseded() + w.stale());
  EXPECT_GT(taken, 0u);
  EXPECT_GT(w.stale(), 0u);  // the delays above 20 ms happened and were refused
  EXPECT_GT(w.superseded(), 0u);
}

}  // namespace
}  // namespace hapticon::stream
