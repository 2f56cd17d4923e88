// SPDX-License-Identifier: MIT
#pragma once
// Shared by the DDS tests: a domain id per test (ctest runs each test in a process of its own,
// possibly in parallel: distinct domains keep their topics apart), bounded polling, and the
// system clock's offset from CLOCK_MONOTONIC.

#include <time.h>

#include <chrono>
#include <functional>
#include <thread>

namespace hapticon::dds::test {

// Domains 150.. for the tests (the CLI tests use 200..).
inline int testDomain(int k) {
  return 150 + k;
}

// Polls `done` every millisecond until it holds or `bound_s` has passed; returns its last value.
// The bound only guards against a hang: nothing is asserted about how long it took.
inline bool pollUntil(const std::function<bool()>& done, double bound_s = 20.0) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(bound_s);
  while (!done()) {
    if (std::chrono::steady_clock::now() > end) return done();
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return true;
}

inline double clockSeconds(clockid_t id) {
  timespec ts{};
  clock_gettime(id, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

// CLOCK_REALTIME - CLOCK_MONOTONIC [s].
inline double realtimeMinusMonotonic() {
  const double m0 = clockSeconds(CLOCK_MONOTONIC);
  const double r = clockSeconds(CLOCK_REALTIME);
  const double m1 = clockSeconds(CLOCK_MONOTONIC);
  return r - 0.5 * (m0 + m1);
}

}  // namespace hapticon::dds::test
