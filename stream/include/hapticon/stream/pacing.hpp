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
// LatestWins: the choice of a latest-wins forwarder (the DDS publisher, whose five writes per
// sample cost more than a cycle when the machine is loaded). A state sample is worth something
// only until the next one, so of the samples drained in one wake-up only the newest the rate lets
// through is sent; the older ones it replaces are counted as superseded instead of queued. At
// send time a sample older than max_age (its t_mono against now) is not sent but counted as
// stale, so a forwarder that was held up never publishes old state.
//
// Threads: one object per forwarding thread. They allocate nothing.

#include <cstddef>
#include <cstdint>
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

class LatestWins {
 public:
  // rate_hz as RateGate's; max_age_s > 0 [s].
  explicit LatestWins(double rate_hz = 0.0, double max_age_s = 0.020)
      : gate_(rate_hz), max_age_(max_age_s) {}
  double maxAgeS() const { return max_age_; }
  // A sample drained, with its device time t [s], in order. True when it is now the one to send
  // (the caller keeps it); a sample kept before and not sent yet is then counted as superseded.
  // False when the rate leaves it out (counted as skipped).
  bool offer(double t);
  // Whether a sample is kept and not sent yet.
  bool pending() const { return pending_; }
  // At send time: true when the kept sample, taken at t_mono [s, CLOCK_MONOTONIC], may still go
  // at now [s, same clock], i.e. now - t_mono <= max_age; false counts it as stale. Either way
  // nothing is kept afterwards. False without a kept sample (nothing counted).
  bool take(double t_mono, double now);

  std::uint64_t skipped() const { return skipped_; }
  std::uint64_t superseded() const { return superseded_; }
  std::uint64_t stale() const { return stale_; }

 private:
  RateGate gate_;
  double max_age_;
  bool pending_ = false;
  std::uint64_t skipped_ = 0;
  std::uint64_t superseded_ = 0;
  std::uint64_t stale_ = 0;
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
