// SPDX-License-Identifier: MIT
#include "hapticon/stream/stream_receiver.hpp"

#include <numeric>
#include <string_view>

namespace hapticon::stream {

namespace {
constexpr std::size_t kBufferSize = 65536;  // the largest UDP datagram
constexpr int kReceiveBuffer = 4 << 20;
}  // namespace

std::uint64_t ReceiverCounts::rejectedTotal() const {
  return std::accumulate(rejected.begin(), rejected.end(), std::uint64_t{0});
}

StreamReceiver::StreamReceiver(const Endpoint& at)
    : endpoint_(at), socket_(UdpSocket::receiver(at, kReceiveBuffer)), buffer_(kBufferSize) {
  latencies_.reserve(1 << 16);
}

StreamReceiver::Result StreamReceiver::receive(double timeout_s, StatePacket& out,
                                               double& receipt_mono) {
  const long n = socket_.receive(buffer_, timeout_s);
  if (n == UdpSocket::kReceiveTimeout) return Result::Timeout;
  if (n < 0) return Result::Error;
  receipt_mono = monotonicSeconds();
  const auto size = static_cast<std::size_t>(n);
  if (size > buffer_.size()) {
    // Cut by the buffer: longer than any packet, whatever its start says.
    ++counts_.datagrams;
    last_ = {DecodeError::Oversized, "longer than 65536 bytes"};
    ++counts_.rejected[static_cast<std::size_t>(last_.error)];
    return Result::Rejected;
  }
  const Result r = accept(std::span<const std::uint8_t>(buffer_.data(), size), out);
  if (r == Result::Packet && out.t_mono > 0.0) latencies_.push_back(receipt_mono - out.t_mono);
  return r;
}

StreamReceiver::Result StreamReceiver::accept(std::span<const std::uint8_t> bytes,
                                              StatePacket& out) {
  ++counts_.datagrams;
  if (endpoint_.format == StreamFormat::Json) {
    last_ = decodeJson(std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()),
                       out);
  } else {
    last_ = decodeBinary(bytes, out);
  }
  if (!last_.ok()) {
    ++counts_.rejected[static_cast<std::size_t>(last_.error)];
    return Result::Rejected;
  }
  ++counts_.accepted;
  if (have_seq_) {
    if (out.seq > last_seq_) {
      counts_.lost += out.seq - last_seq_ - 1;
    } else if (out.seq == 0 && last_seq_ > 0) {
      ++counts_.restarts;
    } else {
      ++counts_.late;
    }
  }
  if (!have_seq_ || out.seq > last_seq_ || out.seq == 0) last_seq_ = out.seq;
  have_seq_ = true;
  return Result::Packet;
}

}  // namespace hapticon::stream
