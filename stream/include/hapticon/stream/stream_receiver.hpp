// SPDX-License-Identifier: MIT
#pragma once
// StreamReceiver: the receiving end of a state stream (hapticon-cli stream-echo, the tests, a
// client's starting point). It listens on one endpoint, decodes each datagram in the endpoint's
// format, and counts: accepted packets, rejected ones by reason, packets lost (gaps in seq),
// late or repeated ones, and restarts (seq back to 0: a new sender). For accepted packets with
// a t_mono it measures the latency sample -> receipt on CLOCK_MONOTONIC (meaningful when the
// sender runs on the same machine).
//
// Threads: one thread uses a receiver.

#include <array>
#include <cstdint>
#include <vector>

#include "hapticon/stream/endpoint.hpp"
#include "hapticon/stream/state_packet.hpp"
#include "hapticon/stream/udp_socket.hpp"

namespace hapticon::stream {

struct ReceiverCounts {
  std::uint64_t datagrams = 0;  // everything that arrived
  std::uint64_t accepted = 0;
  std::array<std::uint64_t, kDecodeErrorCount> rejected{};  // by DecodeError
  std::uint64_t lost = 0;                                   // seq numbers skipped over
  std::uint64_t late = 0;      // seq at or below the last one (reordered or repeated)
  std::uint64_t restarts = 0;  // seq back to 0 after a later one
  std::uint64_t rejectedTotal() const;
};

class StreamReceiver {
 public:
  // Binds to `at` (SocketError when it cannot). The receive buffer asks for 4 MiB so a burst
  // of a free-running engine fits.
  explicit StreamReceiver(const Endpoint& at);

  enum class Result { Packet, Rejected, Timeout, Error };
  // Waits up to timeout_s for one datagram. Packet: `out` holds it and receipt_mono its receipt
  // time [s, CLOCK_MONOTONIC]. Rejected: counted by reason, last() says why.
  Result receive(double timeout_s, StatePacket& out, double& receipt_mono);
  // Decodes one datagram as if it had arrived (the tests and the fuzz test feed these).
  Result accept(std::span<const std::uint8_t> bytes, StatePacket& out);

  const Endpoint& endpoint() const { return endpoint_; }
  const ReceiverCounts& counts() const { return counts_; }
  const DecodeResult& last() const { return last_; }
  // Latencies receipt - t_mono of the accepted packets with t_mono > 0 [s], in arrival order.
  const std::vector<double>& latencies() const { return latencies_; }

 private:
  Endpoint endpoint_;
  UdpSocket socket_;
  std::vector<std::uint8_t> buffer_;
  ReceiverCounts counts_;
  DecodeResult last_;
  bool have_seq_ = false;
  std::uint64_t last_seq_ = 0;
  std::vector<double> latencies_;
};

}  // namespace hapticon::stream
