// SPDX-License-Identifier: MIT
#pragma once
// TimingHistogram: fixed-bin histogram of durations for percentiles without allocation:
// kBins bins of 1 µs covering [0, kBins) µs plus one overflow bin, and the exact maximum.
//
// Threads: one writer (the engine's worker: add(), clear() while stopped); any thread may read
// percentiles concurrently (relaxed atomics: a reader sees a consistent-enough snapshot, each bin
// exact).

#include <array>
#include <atomic>
#include <cstdint>

namespace hapticon::core {

struct Percentiles {
  double p50 = 0.0;  // [µs]
  double p99 = 0.0;  // [µs]
  double max = 0.0;  // [µs]
  std::uint64_t count = 0;
};

class TimingHistogram {
 public:
  static constexpr int kBins = 5000;  // 1 µs bins up to 5 ms

  // Records one duration [s] (negative values count as 0).
  void add(double seconds) noexcept {
    double us = seconds * 1e6;
    if (!(us > 0.0)) us = 0.0;
    const int bin = us >= kBins ? kBins : static_cast<int>(us);
    auto& b = bins_[static_cast<std::size_t>(bin)];
    b.store(b.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
    count_.store(count_.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
    if (us > max_us_.load(std::memory_order_relaxed)) max_us_.store(us, std::memory_order_relaxed);
  }

  void clear() noexcept {
    for (auto& b : bins_)
      b.store(0, std::memory_order_relaxed);
    count_.store(0, std::memory_order_relaxed);
    max_us_.store(0.0, std::memory_order_relaxed);
  }

  std::uint64_t count() const noexcept { return count_.load(std::memory_order_relaxed); }

  // p50/p99 as the upper edge of the bin holding that rank [µs] (resolution 1 µs; a rank in the
  // overflow bin reports the exact maximum); max exact.
  Percentiles percentiles() const noexcept {
    Percentiles p;
    std::uint64_t total = 0;
    for (const auto& b : bins_)
      total += b.load(std::memory_order_relaxed);
    p.count = total;
    p.max = max_us_.load(std::memory_order_relaxed);
    if (total == 0) return p;
    p.p50 = rank(total, 0.50, p.max);
    p.p99 = rank(total, 0.99, p.max);
    return p;
  }

 private:
  double rank(std::uint64_t total, double fraction, double max_us) const noexcept {
    // The smallest bin whose cumulative count reaches ceil(fraction * total).
    auto need = static_cast<std::uint64_t>(fraction * static_cast<double>(total));
    if (static_cast<double>(need) < fraction * static_cast<double>(total)) ++need;
    if (need == 0) need = 1;
    std::uint64_t cum = 0;
    for (int i = 0; i <= kBins; ++i) {
      cum += bins_[static_cast<std::size_t>(i)].load(std::memory_order_relaxed);
      if (cum >= need) {
        if (i == kBins) return max_us;
        const double edge = i + 1.0;
        return edge < max_us ? edge : max_us;
      }
    }
    return max_us;
  }

  std::array<std::atomic<std::uint64_t>, kBins + 1> bins_{};
  std::atomic<std::uint64_t> count_{0};
  std::atomic<double> max_us_{0.0};
};

}  // namespace hapticon::core
