// SPDX-License-Identifier: MIT
#pragma once
// CommandReceiver: the console's command port. A thread of its own listens on one endpoint
// (json or bin, loopback unless allowed otherwise, endpoint.hpp), decodes each datagram as a
// wrench command (command_packet.hpp) and hands the accepted ones to a sink: the engine's
// external wrench slot (Engine::postExternalWrench), which renders them under its own caps,
// rate limit and timeout. The real-time thread never touches the socket.
//
// Rules, in order, for each datagram:
//   - malformed (truncated, oversized, wrong version, bad values...): counted by reason, dropped;
//   - one sender at a time: the first sender (source address:port) owns the port until it has
//     been silent for `sender_silence_s`; datagrams from anyone else are counted (other_sender)
//     and dropped. A new owner gets a new sender id and its own sequence;
//   - sequence: a seq equal to the owner's last is a duplicate, a smaller one out of order: both
//     dropped;
//   - stale: a command whose t_send (sender's CLOCK_MONOTONIC, checked only for a loopback
//     sender, which shares the clock) is older than `stale_s` on arrival is dropped;
//   - future: one whose t_send is more than `stale_s` ahead of the receiver's clock (a clock that
//     is not the one it claims, which would skip the stale check) is dropped.
//
// Threads: start()/stop() and the destructor on one control thread; status() from any thread
// (a short mutex the receiving thread takes once per datagram); the sink runs on the receiving
// thread. process() is the same logic without a socket, for tests: call it from one thread and
// never while the thread runs.

#include <array>
#include <atomic>
#include <cstdint>
#include <functional>
#include <mutex>
#include <span>
#include <string>
#include <thread>

#include "hapticon/core/engine/external_wrench.hpp"
#include "hapticon/stream/command_packet.hpp"
#include "hapticon/stream/endpoint.hpp"
#include "hapticon/stream/udp_socket.hpp"

namespace hapticon::stream {

struct CommandReceiverOptions {
  double sender_silence_s = 0.5;  // the owner loses the port after this long without a datagram
  double stale_s = 0.020;         // older on arrival than this: dropped (0: no check) [s]
};

struct CommandCounts {
  std::uint64_t datagrams = 0;
  std::uint64_t accepted = 0;                                // handed to the sink
  std::array<std::uint64_t, kDecodeErrorCount> malformed{};  // by DecodeError
  std::uint64_t duplicate = 0;
  std::uint64_t out_of_order = 0;
  std::uint64_t stale = 0;
  std::uint64_t future = 0;  // loopback t_send ahead of the receiver's clock by more than stale_s
  std::uint64_t other_sender = 0;
  std::uint64_t senders = 0;  // owners so far
  std::uint64_t malformedTotal() const;
  std::uint64_t droppedTotal() const;
};

struct CommandClient {
  bool present = false;      // an owner holds the port (it may be silent)
  std::uint32_t sender = 0;  // its sender id (1, 2, ...)
  SourceAddress from;
  std::string address;  // "127.0.0.1:40000"
  std::uint64_t accepted = 0;
  std::uint64_t last_seq = 0;
  // Accepted commands per second over the last ~0.25 s; once the client is quiet for longer,
  // at most (commands since + 1) / time since, so it falls toward 0.
  double rate_hz = 0.0;
  double last_receipt = 0.0;  // CLOCK_MONOTONIC [s]
  double age = 0.0;           // since its last accepted command, at status() [s]
};

struct CommandReceiverStatus {
  std::string endpoint;
  bool running = false;
  CommandCounts counts;
  CommandClient client;
  DecodeResult last_error;  // the last malformed datagram's reason
};

class CommandReceiver {
 public:
  using Sink = std::function<void(const core::ExternalWrenchCommand&)>;

  // Binds to `at` (SocketError when it cannot); the thread starts with start().
  CommandReceiver(const Endpoint& at, Sink sink, CommandReceiverOptions options = {});
  // A receiver without a socket: process() only (tests).
  CommandReceiver(StreamFormat format, Sink sink, CommandReceiverOptions options = {});
  ~CommandReceiver();
  CommandReceiver(const CommandReceiver&) = delete;
  CommandReceiver& operator=(const CommandReceiver&) = delete;

  void start();
  void stop();
  std::uint16_t localPort() const { return socket_.localPort(); }

  CommandReceiverStatus status() const;  // status(monotonicSeconds())
  // As seen at `now` [s, CLOCK_MONOTONIC]: the client's age and quiet-time rate are computed
  // against it (tests pass the times process() was given).
  CommandReceiverStatus status(double now) const;

  // One datagram from `from`, received at `now` [s, CLOCK_MONOTONIC]. True when accepted.
  bool process(std::span<const std::uint8_t> bytes, const SourceAddress& from, double now);

 private:
  void threadMain();

  Endpoint endpoint_;
  StreamFormat format_;
  Sink sink_;
  CommandReceiverOptions options_;
  UdpSocket socket_;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  std::atomic<bool> running_{false};

  mutable std::mutex mutex_;  // guards the fields below
  CommandCounts counts_;
  CommandClient client_;
  DecodeResult last_error_;
  bool have_seq_ = false;
  double rate_window_start_ = 0.0;
  std::uint64_t rate_window_count_ = 0;
};

}  // namespace hapticon::stream
