// SPDX-License-Identifier: MIT
#pragma once
// Pacing of the threads that forward telemetry samples (StateStreamer, the DDS publisher): which
// samples a rate lets through, and when to wake up for the next one.
//
// RateGate: 0 lets every sample through; otherwise a sample passes when its device time t has
// reached the next due time (due += 1/rate; after a sample far behind, or a device time that went
// back, it restarts from the sample), so rates that do not divide the engine's rate average out.
//
// PublicationWait: the wake-up after a drain. The engine's next publication is predicted from the
// last sample (its t_mono, the device period and its compute time, plus 10 µs); the thread sleeps
// until then (at most `poll` after now), and looks again every 20 µs when the predicted sample is
// not there yet. So in real time it wakes about once per cycle just after the sample is out.
//
// Threads: one object per forwarding thread. Both allocate nothing.

#include <cstddef>
#include <string>

#include "hapticon/core/engine/telemetry.hpp"

namespace hapticon::stream {

class RateGate {
 public:
  explicit RateGate(double rate_hz = 0.0) : rate_hz_(rate_hz) {}
  double rateHz() const { return rate_hz_; }
  // True when sample time t is to be sent (and then counts it as sent).
  bool pass(double t);

 private:
  double rate_hz_;
  bool started_ = false;
  double due_t_ = 0.0;  // device time of the next sample due [s] (rate_hz_ > 0)
};

class PublicationWait {
 public:
  explicit PublicationWait(double poll_s) : poll_(poll_s) {}
  // Each sample drained, in order.
  void observe(const core::TelemetrySample& s);
  // After a drain that returned `drained` samples: sleeps until the next wake-up.
  void sleep(std::size_t drained);

 private:
  double poll_;
  double period_ = 0.0;  // device period, from consecutive samples [s]
  double prev_t_ = 0.0;
  bool have_prev_ = false;
  double last_t_mono_ = 0.0;
  double last_compute_ = 0.0;
  double expect_ = 0.0;  // predicted time of the next publication [s, CLOCK_MONOTONIC]
};

// For the calling forwarding thread: a timer slack of 1 µs (it wakes close to the asked time),
// and SCHED_FIFO at `rt_priority` when 1..99 (0: normal scheduling). Returns what it got:
// "SCHED_FIFO 10", "SCHED_OTHER (not requested)" or "SCHED_OTHER (SCHED_FIFO refused: ...)".
std::string setForwardingThreadScheduling(int rt_priority);

}  // namespace hapticon::stream
