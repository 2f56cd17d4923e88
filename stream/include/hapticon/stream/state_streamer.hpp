// SPDX-License-Identifier: MIT
#pragma once
// StateStreamer: sends the device's state out over UDP, one datagram per telemetry sample (per
// control cycle) or decimated to a rate, to any number of endpoints, each in its own format
// (state_packet.hpp). It owns one thread and one telemetry subscription for all its streams
// (the hub has kMaxTelemetrySubscribers slots), so the engine's real-time thread never touches a
// socket: it only publishes telemetry, as for any other consumer.
//
// Rate: 0 sends every sample; otherwise a sample is sent when its device time t has reached the
// stream's next due time (due += 1/rate; a stream that fell behind, or whose device time went
// back, restarts from the sample), so rates that do not divide the engine's rate average out.
// Samples are skipped by the rate ("skipped"), lost by lagging behind the engine ("dropped",
// the subscription's count, shared by the streams), or sent ("sent") or refused by the kernel
// ("failed", with the last errno: no receiver on a loopback port, a full send buffer...).
//
// Latency: the streamer's thread wakes just after the engine's next publication, predicted from
// the last sample (its t_mono, the device period and its compute time, plus 10 µs), looks again
// every 20 µs when the sample is not there yet, and otherwise sleeps poll_interval_s at most. So
// in real time it wakes about once per cycle. Its per-packet path (encode, send) allocates
// nothing.
//
// Threads: construct, addStream, removeStream, streams(), stop() from control threads (any,
// serialised by a mutex the streamer's thread takes once per drain, never the engine's worker).

#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "hapticon/core/engine/telemetry.hpp"
#include "hapticon/stream/endpoint.hpp"
#include "hapticon/stream/state_packet.hpp"
#include "hapticon/stream/udp_socket.hpp"

namespace hapticon::stream {

struct StreamerOptions {
  double poll_interval_s = 200e-6;  // (0, 0.1] [s]
  // 0: the thread keeps normal scheduling. 1..99: it asks for SCHED_FIFO at this priority (below
  // the engine's, e.g. 10 under its 80), so that other work on the machine does not delay the
  // datagrams; refused without the permission, then normal scheduling (scheduler() says which).
  int rt_priority = 0;
};

// One stream's state, a snapshot.
struct StreamStatus {
  int id = -1;
  Endpoint endpoint;
  double rate_hz = 0.0;       // 0: every sample
  std::uint64_t sent = 0;     // datagrams handed to the kernel
  std::uint64_t failed = 0;   // datagrams the kernel refused
  std::uint64_t skipped = 0;  // samples left out by the rate
  std::uint64_t dropped = 0;  // samples lost by the streamer lagging (all streams alike)
  int last_errno = 0;         // of the last failure (0: none)
  std::string last_error;     // its text ("" when none)
};

class StateStreamer {
 public:
  // Starts the thread. Throws std::invalid_argument for a null subscription or bad options.
  explicit StateStreamer(std::unique_ptr<core::TelemetrySubscription> subscription,
                         StreamerOptions options = {});
  ~StateStreamer();  // stop()
  StateStreamer(const StateStreamer&) = delete;
  StateStreamer& operator=(const StateStreamer&) = delete;

  // Opens the stream's socket (SocketError when it cannot) and returns its id; it starts with
  // the next sample drained. rate_hz: 0 (every sample) or a positive rate [Hz]
  // (std::invalid_argument otherwise).
  int addStream(const Endpoint& endpoint, double rate_hz = 0.0);
  // Stops sending to stream `id` and closes its socket; false when there is no such stream.
  bool removeStream(int id);
  std::vector<StreamStatus> streams() const;

  // Drains what is queued, sends it, and ends the thread. Idempotent; the counters stay.
  void stop();

  std::uint64_t dropped() const { return subscription_->dropped(); }
  // The thread's scheduling once it has started: "SCHED_FIFO 10", "SCHED_OTHER (not requested)"
  // or "SCHED_OTHER (SCHED_FIFO refused: ...)".
  std::string scheduler() const;

 private:
  struct Stream;
  void threadMain();
  void sendSample(Stream& s, const core::TelemetrySample& sample);

  std::unique_ptr<core::TelemetrySubscription> subscription_;
  StreamerOptions options_;
  mutable std::mutex mutex_;  // streams_ and next_id_
  std::vector<std::unique_ptr<Stream>> streams_;
  int next_id_ = 0;
  StatePacket packet_;  // streamer thread only
  JsonBuffer json_;
  BinaryBuffer binary_;
  std::atomic<bool> stop_{false};
  std::atomic<bool> started_{false};
  std::string scheduler_;  // written by the thread before started_
  std::thread thread_;
};

}  // namespace hapticon::stream
