// SPDX-License-Identifier: MIT
#include "hapticon/stream/command_receiver.hpp"

#include <arpa/inet.h>

#include <algorithm>
#include <utility>
#include <vector>

namespace hapticon::stream {

namespace {

std::string formatAddress(const SourceAddress& a) {
  return std::to_string((a.address >> 24) & 0xFF) + "." + std::to_string((a.address >> 16) & 0xFF) +
         "." + std::to_string((a.address >> 8) & 0xFF) + "." + std::to_string(a.address & 0xFF) +
         ":" + std::to_string(a.port);
}

constexpr double kRateWindow = 0.25;  // [s]

}  // namespace

std::uint64_t CommandCounts::malformedTotal() const {
  std::uint64_t n = 0;
  for (std::size_t i = 1; i < malformed.size(); ++i)
    n += malformed[i];
  return n;
}

std::uint64_t CommandCounts::droppedTotal() const {
  return malformedTotal() + duplicate + out_of_order + stale + future + other_sender;
}

CommandReceiver::CommandReceiver(const Endpoint& at, Sink sink, CommandReceiverOptions options)
    : endpoint_(at),
      format_(at.format),
      sink_(std::move(sink)),
      options_(options),
      socket_(UdpSocket::receiver(at, 1 << 20)) {}

CommandReceiver::CommandReceiver(StreamFormat format, Sink sink, CommandReceiverOptions options)
    : format_(format), sink_(std::move(sink)), options_(options) {}

CommandReceiver::~CommandReceiver() {
  stop();
}

void CommandReceiver::start() {
  if (thread_.joinable() || !socket_.isOpen()) return;
  stop_.store(false);
  running_.store(true);
  thread_ = std::thread([this] { threadMain(); });
}

void CommandReceiver::stop() {
  stop_.store(true);
  if (thread_.joinable()) thread_.join();
  running_.store(false);
}

void CommandReceiver::threadMain() {
  std::vector<std::uint8_t> buffer(kMaxCommandJsonSize + 1);
  while (!stop_.load(std::memory_order_relaxed)) {
    SourceAddress from;
    const long n = socket_.receive(buffer, 0.05, from);
    if (n == UdpSocket::kReceiveTimeout || n < 0) continue;
    const std::size_t size = static_cast<std::size_t>(n);
    if (size > buffer.size()) {  // cut: oversized whatever the format
      std::lock_guard lock(mutex_);
      ++counts_.datagrams;
      ++counts_.malformed[static_cast<std::size_t>(DecodeError::Oversized)];
      last_error_ = {DecodeError::Oversized, "longer than the receive buffer"};
      continue;
    }
    process(std::span<const std::uint8_t>(buffer.data(), size), from, monotonicSeconds());
  }
}

bool CommandReceiver::process(std::span<const std::uint8_t> bytes, const SourceAddress& from,
                              double now) {
  CommandPacket p;
  const DecodeResult r =
      format_ == StreamFormat::Binary
          ? decodeCommandBinary(bytes, p)
          : decodeCommandJson(
                std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()), p);
  core::ExternalWrenchCommand cmd;
  {
    std::lock_guard lock(mutex_);
    ++counts_.datagrams;
    if (!r.ok()) {
      ++counts_.malformed[static_cast<std::size_t>(r.error)];
      last_error_ = r;
      return false;
    }
    // One sender at a time.
    const bool owner_silent =
        client_.present && now - client_.last_receipt > options_.sender_silence_s;
    if (!client_.present || (owner_silent && !(from == client_.from))) {
      client_ = CommandClient{};
      client_.present = true;
      client_.sender = static_cast<std::uint32_t>(++counts_.senders);
      client_.from = from;
      client_.address = formatAddress(from);
      client_.last_receipt = now;
      have_seq_ = false;
      rate_window_start_ = now;
      rate_window_count_ = 0;
    } else if (!(from == client_.from)) {
      ++counts_.other_sender;
      return false;
    }
    if (have_seq_ && p.seq == client_.last_seq) {
      ++counts_.duplicate;
      return false;
    }
    if (have_seq_ && p.seq < client_.last_seq) {
      ++counts_.out_of_order;
      return false;
    }
    // The seq counts as seen even when the command is stale, so a late copy stays dropped.
    have_seq_ = true;
    client_.last_seq = p.seq;
    client_.last_receipt = now;
    if (options_.stale_s > 0.0 && p.t_send > 0.0 && isLoopback(from.address)) {
      if (now - p.t_send > options_.stale_s) {
        ++counts_.stale;
        return false;
      }
      if (p.t_send - now > options_.stale_s) {
        ++counts_.future;
        return false;
      }
    }
    ++counts_.accepted;
    ++client_.accepted;
    ++rate_window_count_;
    if (now - rate_window_start_ >= kRateWindow) {
      client_.rate_hz = static_cast<double>(rate_window_count_) / (now - rate_window_start_);
      rate_window_start_ = now;
      rate_window_count_ = 0;
    }
    cmd.sender = client_.sender;
  }
  cmd.seq = p.seq;
  cmd.t_send = p.t_send;
  cmd.t_receive = now;
  for (int i = 0; i < 6; ++i)
    cmd.wrench(i) = p.wrench[static_cast<std::size_t>(i)];
  cmd.gripper_force = p.gripper;
  if (sink_) sink_(cmd);
  return true;
}

CommandReceiverStatus CommandReceiver::status() const {
  return status(monotonicSeconds());
}

CommandReceiverStatus CommandReceiver::status(double now) const {
  CommandReceiverStatus s;
  s.endpoint = endpoint_.port != 0 ? endpoint_.toString() : std::string();
  s.running = running_.load();
  std::lock_guard lock(mutex_);
  s.counts = counts_;
  s.client = client_;
  if (s.client.present) {
    s.client.age = now - s.client.last_receipt;
    // A client that went quiet: its rate is at most what one more command now would make it
    // over the open window, so the rate shown falls toward 0 instead of keeping its last value.
    const double open = now - rate_window_start_;
    if (open > kRateWindow) {
      s.client.rate_hz =
          std::min(s.client.rate_hz, static_cast<double>(rate_window_count_ + 1) / open);
    }
  }
  s.last_error = last_error_;
  return s;
}

}  // namespace hapticon::stream
