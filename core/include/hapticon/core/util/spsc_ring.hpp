// SPDX-License-Identifier: MIT
#pragma once
// SpscRing<T, N>: a lock-free, wait-free single-producer/single-consumer ring of N elements
// (N a power of two), used for telemetry (engine -> UI/recorder), parameter commands
// (control thread -> engine) and command acknowledgements (engine -> control thread).
//
// Threads: exactly one thread calls tryPush() (the producer) and exactly one thread calls
// tryPop()/pop-side methods (the consumer) at any one time. size(), dropped() and pushed() may be
// read from any thread. tryPush() never blocks and never allocates: when the ring is full the new
// element is discarded and counted in dropped(), so a consumer that falls behind loses samples
// (the newest ones) and can see how many. Storage is allocated once, at construction.

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <new>
#include <type_traits>

namespace hapticon::core {

namespace detail {
// A cache line, so the producer's and the consumer's indices do not share one.
inline constexpr std::size_t kCacheLine = 64;
}  // namespace detail

template <typename T, std::size_t N>
class SpscRing {
  static_assert(N >= 2 && (N & (N - 1)) == 0, "SpscRing capacity must be a power of two >= 2");
  static_assert(std::is_copy_assignable_v<T>, "SpscRing elements are copied on push/pop");

 public:
  SpscRing() : slots_(std::make_unique<std::array<T, N>>()) {}
  SpscRing(const SpscRing&) = delete;
  SpscRing& operator=(const SpscRing&) = delete;

  static constexpr std::size_t capacity() { return N; }

  // Producer: copies `value` in; false (and dropped() + 1) when full.
  bool tryPush(const T& value) noexcept {
    const std::uint64_t head = head_.load(std::memory_order_relaxed);
    if (head - tail_cache_ >= N) {
      tail_cache_ = tail_.load(std::memory_order_acquire);
      if (head - tail_cache_ >= N) {
        dropped_.fetch_add(1, std::memory_order_relaxed);
        return false;
      }
    }
    (*slots_)[head & (N - 1)] = value;
    head_.store(head + 1, std::memory_order_release);
    return true;
  }

  // Consumer: copies the oldest element out; false when empty.
  bool tryPop(T& out) noexcept {
    const std::uint64_t tail = tail_.load(std::memory_order_relaxed);
    if (tail == head_cache_) {
      head_cache_ = head_.load(std::memory_order_acquire);
      if (tail == head_cache_) return false;
    }
    out = (*slots_)[tail & (N - 1)];
    tail_.store(tail + 1, std::memory_order_release);
    return true;
  }

  // Elements currently queued (a snapshot; exact only from the producer or the consumer).
  std::size_t size() const noexcept {
    const std::uint64_t tail = tail_.load(std::memory_order_acquire);
    const std::uint64_t head = head_.load(std::memory_order_acquire);
    return static_cast<std::size_t>(head - tail);
  }
  bool empty() const noexcept { return size() == 0; }
  // Elements discarded because the ring was full, since construction.
  std::uint64_t dropped() const noexcept { return dropped_.load(std::memory_order_relaxed); }
  // Elements accepted since construction.
  std::uint64_t pushed() const noexcept { return head_.load(std::memory_order_acquire); }

 private:
  std::unique_ptr<std::array<T, N>> slots_;
  alignas(detail::kCacheLine) std::atomic<std::uint64_t> head_{0};  // written by the producer
  std::uint64_t tail_cache_ = 0;                                    // producer's view of tail_
  std::atomic<std::uint64_t> dropped_{0};                           // written by the producer
  alignas(detail::kCacheLine) std::atomic<std::uint64_t> tail_{0};  // written by the consumer
  std::uint64_t head_cache_ = 0;                                    // consumer's view of head_
};

}  // namespace hapticon::core
