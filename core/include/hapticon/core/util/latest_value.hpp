// SPDX-License-Identifier: MIT
#pragma once
// LatestValue: hands the newest value of a type from one thread to another (the CANopen master's
// status snapshot to the console, canopen_device.hpp; an external wrench command from the
// command receiver to the engine's worker, engine.hpp).
//
// Threads: publish() on one writer thread (the real-time path: no allocation, no lock, no wait),
// take() on one reader thread.

#include <array>
#include <atomic>

namespace hapticon::core {

// Latest-value exchange between one writer and one reader (a triple buffer): the writer never
// waits and the reader always gets the newest complete value. Lock-free, no allocation.
template <typename T>
class LatestValue {
 public:
  // Writer.
  void publish(const T& v) {
    buffers_[back_] = v;
    const unsigned prev = middle_.exchange(back_ | kFresh, std::memory_order_acq_rel);
    back_ = prev & kIndex;
  }
  // Reader: false when nothing new since the last take.
  bool take(T& out) {
    if ((middle_.load(std::memory_order_acquire) & kFresh) == 0) return false;
    const unsigned prev = middle_.exchange(front_, std::memory_order_acq_rel);
    front_ = prev & kIndex;
    out = buffers_[front_];
    return true;
  }

 private:
  static constexpr unsigned kFresh = 4u;
  static constexpr unsigned kIndex = 3u;
  std::array<T, 3> buffers_{};
  unsigned back_ = 0;
  unsigned front_ = 1;
  std::atomic<unsigned> middle_{2};
};

}  // namespace hapticon::core
