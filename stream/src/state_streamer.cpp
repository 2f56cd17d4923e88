// SPDX-License-Identifier: MIT
#include "hapticon/stream/state_streamer.hpp"

#include <cmath>
#include <cstring>
#include <stdexcept>

#include "hapticon/stream/pacing.hpp"

namespace hapticon::stream {

struct StateStreamer::Stream {
  int id = -1;
  Endpoint endpoint;
  double rate_hz = 0.0;
  UdpSocket socket;
  // Streamer thread only.
  std::uint64_t seq = 0;
  RateGate gate;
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
  s->gate = RateGate(rate_hz);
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
  if (!s.gate.pass(sample.t)) {
    s.skipped.fetch_add(1, std::memory_order_relaxed);
    return;
  }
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
  scheduler_ = setForwardingThreadScheduling(options_.rt_priority);
  started_.store(true);

  // Wake-up: just after the engine's next publication (pacing.hpp).
  PublicationWait wait(options_.poll_interval_s);
  for (;;) {
    const bool stopping = stop_.load();
    std::size_t n = 0;
    {
      std::lock_guard lock(mutex_);
      n = subscription_->drain([&](const core::TelemetrySample& sample) {
        for (auto& s : streams_)
          sendSample(*s, sample);
        wait.observe(sample);
      });
    }
    if (stopping) return;
    wait.sleep(n);
  }
}

}  // namespace hapticon::stream
