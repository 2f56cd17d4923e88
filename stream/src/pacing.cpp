// SPDX-License-Identifier: MIT
#include "hapticon/stream/pacing.hpp"

#include <pthread.h>
#include <sched.h>
#include <sys/prctl.h>
#include <time.h>

#include <cerrno>
#include <cstring>

#include "hapticon/stream/state_packet.hpp"

namespace hapticon::stream {

bool RateGate::pass(double t) {
  if (rate_hz_ <= 0.0) return true;
  const double period = 1.0 / rate_hz_;
  // 1 µs of slack: device times are multiples of the engine's period up to rounding.
  constexpr double kSlack = 1e-6;
  if (!started_ || t + period < due_t_ - kSlack || t >= due_t_ + period) {
    due_t_ = t;  // first sample, time went back, or far behind: restart here
  }
  if (t < due_t_ - kSlack) return false;
  due_t_ += period;
  started_ = true;
  return true;
}

bool LatestWins::offer(double t) {
  if (!gate_.pass(t)) {
    ++skipped_;
    return false;
  }
  if (pending_) ++superseded_;
  pending_ = true;
  return true;
}

bool LatestWins::take(double t_mono, double now) {
  if (!pending_) return false;
  pending_ = false;
  if (!(now - t_mono <= max_age_)) {  // also a non-finite age
    ++stale_;
    return false;
  }
  return true;
}

void PublicationWait::observe(const core::TelemetrySample& s) {
  if (have_prev_ && s.t > prev_t_) period_ = s.t - prev_t_;
  prev_t_ = s.t;
  have_prev_ = true;
  last_t_mono_ = s.t_mono;
  last_compute_ = s.compute;
}

void PublicationWait::sleep(std::size_t drained) {
  constexpr double kMargin = 10e-6;  // [s]
  constexpr double kRetry = 20e-6;   // [s]
  const double now = monotonicSeconds();
  if (drained > 0 && period_ > 0.0) expect_ = last_t_mono_ + period_ + last_compute_ + kMargin;
  double wake = now + poll_;
  if (drained == 0 && expect_ > 0.0 && now >= expect_ && now < expect_ + poll_) {
    wake = now + kRetry;  // the sample is due: look again soon
  } else if (expect_ > now && expect_ < wake) {
    wake = expect_;
  }
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(wake);
  ts.tv_nsec = static_cast<long>((wake - static_cast<double>(ts.tv_sec)) * 1e9);
  if (ts.tv_nsec >= 1000000000L) {
    ts.tv_sec += 1;
    ts.tv_nsec -= 1000000000L;
  }
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

std::string setForwardingThreadScheduling(int rt_priority) {
  ::prctl(PR_SET_TIMERSLACK, 1000UL, 0UL, 0UL, 0UL);  // the default slack is 50 µs
  if (rt_priority <= 0) return "SCHED_OTHER (not requested)";
  sched_param sp{};
  sp.sched_priority = rt_priority;
  const int err = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp);
  return err == 0 ? "SCHED_FIFO " + std::to_string(rt_priority)
                  : std::string("SCHED_OTHER (SCHED_FIFO refused: ") + std::strerror(err) + ")";
}

}  // namespace hapticon::stream
