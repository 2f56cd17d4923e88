// SPDX-License-Identifier: MIT
#include "hapticon/stream/state_streamer.hpp"

#include <pthread.h>
#include <sched.h>
#include <sys/prctl.h>
#include <time.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <stdexcept>

namespace hapticon::stream {

struct StateStreamer::Stream {
  int id = -1;
  Endpoint endpoint;
  double rate_hz = 0.0;
  UdpSocket socket;
  // Streamer thread only.
  std::uint64_t seq = 0;
  bool started = false;
  double due_t = 0.0;  // device time of the next sample due [s] (rate_hz > 0)
  // Written by the streamer thread, read by streams().
  std::atomic<std::uint64_t> sent{0};
  std::atomic<std::uint64_t> failed{0};
  std::atomic<std::uint64_t> skipped{0};
  std::atomic<int> last_errno{0};
};

StateStreamer::StateStreamer(std::unique_ptr<core::TelemetrySubscription> subscription,
                             StreamerOptions options)
    : subscription_(std::move(subscription)), options_(options) {
  if (!subscription_) throw std::invalid_argument("streamer: expected a telemetry subscription");
  if (!(options_.poll_interval_s > 0.0 && options_.poll_interval_s <= 0.1)) {
    throw std::invalid_argument("streamer: poll_interval_s must be in (0, 0.1] s, got " +
                                std::to_string(options_.poll_interval_s));
  }
  if (options_.rt_priority < 0 || options_.rt_priority > 99) {
    throw std::invalid_argument("streamer: rt_priority must be 0 (normal) or 1 to 99, got " +
                                std::to_string(options_.rt_priority));
  }
  thread_ = std::thread([this] { threadMain(); });
  while (!started_.load())
    std::this_thread::yield();
}

StateStreamer::~StateStreamer() {
  stop();
}

int StateStreamer::addStream(const Endpoint& endpoint, double rate_hz) {
  if (!(std::isfinite(rate_hz) && rate_hz >= 0.0)) {
    throw std::invalid_argument(
        "stream rate: expected 0 (every cycle) or a positive rate [Hz], "
        "got " +
        std::to_string(rate_hz));
  }
  auto s = std::make_unique<Stream>();
  s->endpoint = endpoint;
  s->rate_hz = rate_hz;
  s->socket = UdpSocket::sender(endpoint);  // on the caller: SocketError reaches it
  std::lock_guard lock(mutex_);
  s->id = next_id_++;
  const int id = s->id;
  streams_.push_back(std::move(s));
  return id;
}

bool StateStreamer::removeStream(int id) {
  std::unique_ptr<Stream> gone;  // closed outside the lock
  std::lock_guard lock(mutex_);
  for (auto it = streams_.begin(); it != streams_.end(); ++it) {
    if ((*it)->id == id) {
      gone = std::move(*it);
      streams_.erase(it);
      return true;
    }
  }
  return false;
}

std::vector<StreamStatus> StateStreamer::streams() const {
  std::vector<StreamStatus> out;
  const std::uint64_t dropped = subscription_->dropped();
  std::lock_guard lock(mutex_);
  for (const auto& s : streams_) {
    StreamStatus st;
    st.id = s->id;
    st.endpoint = s->endpoint;
    st.rate_hz = s->rate_hz;
    st.sent = s->sent.load();
    st.failed = s->failed.load();
    st.skipped = s->skipped.load();
    st.dropped = dropped;
    st.last_errno = s->last_errno.load();
    if (st.last_errno != 0) st.last_error = std::strerror(st.last_errno);
    out.push_back(std::move(st));
  }
  return out;
}

void StateStreamer::stop() {
  stop_.store(true);
  if (thread_.joinable()) thread_.join();
}

void StateStreamer::sendSample(Stream& s, const core::TelemetrySample& sample) {
  if (s.rate_hz > 0.0) {
    const double period = 1.0 / s.rate_hz;
    // 1 µs of slack: device times are multiples of the engine's period up to rounding.
    constexpr double kSlack = 1e-6;
    if (!s.started || sample.t + period < s.due_t - kSlack || sample.t >= s.due_t + period) {
      s.due_t = sample.t;  // first sample, time went back, or far behind: restart here
    }
    if (sample.t < s.due_t - kSlack) {
      s.skipped.fetch_add(1, std::memory_order_relaxed);
      return;
    }
    s.due_t += period;
  }
  s.started = true;
  makeStatePacket(sample, s.seq++, packet_);
  int err = 0;
  if (s.endpoint.format == StreamFormat::Json) {
    const std::size_t n = encodeJson(packet_, json_);
    err = s.socket.send(json_.data(), n);
  } else {
    encodeBinary(packet_, binary_);
    err = s.socket.send(binary_);
  }
  if (err == 0) {
    s.sent.fetch_add(1, std::memory_order_relaxed);
  } else {
    s.failed.fetch_add(1, std::memory_order_relaxed);
    s.last_errno.store(err, std::memory_order_relaxed);
  }
}

std::string StateStreamer::scheduler() const {
  return scheduler_;
}

void StateStreamer::threadMain() {
  // Wake close to the asked interval (the default slack is 50 µs).
  ::prctl(PR_SET_TIMERSLACK, 1000UL, 0UL, 0UL, 0UL);
  if (options_.rt_priority > 0) {
    sched_param sp{};
    sp.sched_priority = options_.rt_priority;
    const int err = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp);
    scheduler_ = err == 0
                     ? "SCHED_FIFO " + std::to_string(options_.rt_priority)
                     : std::string("SCHED_OTHER (SCHED_FIFO refused: ") + std::strerror(err) + ")";
  } else {
    scheduler_ = "SCHED_OTHER (not requested)";
  }
  started_.store(true);

  // Wake-up: a poll interval after the last one at the latest, and earlier when the engine's next
  // publication is due, predicted from the last sample: its cycle start (t_mono) plus one device
  // period plus its compute time, plus a margin. A sample not there yet by then is polled for
  // every kRetry until a poll interval after the prediction. So in real time the streamer wakes
  // about once per cycle just after the sample is out, and a sample waits for the streamer
  // about the margin rather than half a poll interval.
  constexpr double kMargin = 10e-6;  // [s]
  constexpr double kRetry = 20e-6;   // [s]
  const double poll = options_.poll_interval_s;
  double period = 0.0;  // device period, from consecutive samples [s]
  double prev_t = 0.0;
  bool have_prev = false;
  double expect = 0.0;  // predicted time of the next publication [s, CLOCK_MONOTONIC]
  for (;;) {
    const bool stopping = stop_.load();
    std::size_t n = 0;
    double last_t_mono = 0.0;
    double last_compute = 0.0;
    {
      std::lock_guard lock(mutex_);
      n = subscription_->drain([&](const core::TelemetrySample& sample) {
        for (auto& s : streams_)
          sendSample(*s, sample);
        if (have_prev && sample.t > prev_t) period = sample.t - prev_t;
        prev_t = sample.t;
        have_prev = true;
        last_t_mono = sample.t_mono;
        last_compute = sample.compute;
      });
    }
    if (stopping) return;
    const double now = monotonicSeconds();
    if (n > 0 && period > 0.0) expect = last_t_mono + period + last_compute + kMargin;
    double wake = now + poll;
    if (n == 0 && expect > 0.0 && now >= expect && now < expect + poll) {
      wake = now + kRetry;  // the sample is due: look again soon
    } else if (expect > now && expect < wake) {
      wake = expect;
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
}

}  // namespace hapticon::stream
