// SPDX-License-Identifier: MIT
#pragma once
// Waiting on a condition, never on a time: waitFor(done) polls `done` until it holds and returns
// true, or returns false once `bound_s` has passed without it. The bound only turns a hang into
// a clear failure (ASSERT_TRUE(waitFor(...)) << "what never happened"); nothing is asserted about
// how long it took, so a loaded machine only makes a test slower, never wrong.
//
// Between polls it yields, then after the first thousand polls sleeps 1 ms, so that a long
// wait does not spin a core the condition's producer needs.

#include <chrono>
#include <thread>

namespace hapticon::test {

inline constexpr double kWaitBoundS = 60.0;

template <typename F>
bool waitFor(F&& done, double bound_s = kWaitBoundS) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(bound_s);
  for (long polls = 0; !done(); ++polls) {
    if (std::chrono::steady_clock::now() > end) return done();
    if (polls < 1000) {
      std::this_thread::yield();
    } else {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  }
  return true;
}

}  // namespace hapticon::test
