// SPDX-License-Identifier: MIT
#pragma once
// DdsStateReceiver: the receiving end of the DDS state topics (hapticon-cli stream-echo --listen
// dds, the tests). It reads the five topics (topics.hpp), joins the messages of one sample by
// their header.stamp (the publisher gives all five the same), and returns each complete sample
// as the state packet it was made from, plus what only the DDS topics carry (the torque written,
// the angular acceleration, the frame ids and joint names as received). It counts like
// stream::StreamReceiver: samples complete, lost (gaps in the state topic's seq), late or
// repeated, restarts (seq back to 0), messages by topic, samples left incomplete (a message of
// one topic lost), and malformed ones (a frame_id other than kBaseFrame, JointState names or
// array lengths other than the seven joints'), dropped.
//
// It wakes when a state message arrives (the publisher writes that topic last of the five) and
// then takes what the five readers hold, so one wake-up usually completes a sample.
//
// Threads: one thread uses a receiver.

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "hapticon/dds/dds_domain.hpp"
#include "hapticon/stream/state_packet.hpp"

namespace hapticon::dds {

struct DdsStateSample {
  stream::StatePacket packet;  // t_mono, seq, ... from rt/hapticon/state
  std::int32_t stamp_sec = 0;  // header.stamp, the same on the five topics
  std::uint32_t stamp_nanosec = 0;
  std::array<double, 7> effort{};                // joint_states.effort: the torque written [N·m]
  std::array<double, 3> angular_acceleration{};  // accel.angular [rad/s²]
  std::array<std::string, 5> frame_ids;          // pose, twist, accel, joint_states, state
  std::array<std::string, 7> joint_names;
  double receipt_mono = 0.0;  // CLOCK_MONOTONIC when the sample was complete [s]
};

struct DdsReceiverCounts {
  std::array<std::uint64_t, 5> messages{};  // by topic: pose, twist, accel, joint_states, state
  std::uint64_t accepted = 0;               // complete samples handed out by receive()
  std::uint64_t malformed = 0;
  std::uint64_t incomplete = 0;  // samples that never got all five messages
  std::uint64_t lost = 0;        // seq numbers skipped over
  std::uint64_t late = 0;        // seq at or below the last one
  std::uint64_t restarts = 0;    // seq back to 0 after a later one
};

class DdsStateReceiver {
 public:
  // Creates a participant and the five readers (DdsError).
  explicit DdsStateReceiver(std::shared_ptr<DdsDomain> domain);
  ~DdsStateReceiver();
  DdsStateReceiver(const DdsStateReceiver&) = delete;
  DdsStateReceiver& operator=(const DdsStateReceiver&) = delete;

  enum class Result { Sample, Timeout };
  // Waits up to timeout_s for one complete sample.
  Result receive(double timeout_s, DdsStateSample& out);

  const DdsReceiverCounts& counts() const { return counts_; }
  const std::string& lastError() const { return last_error_; }
  // Latencies receipt - t_mono of the complete samples [s], in arrival order.
  const std::vector<double>& latencies() const { return latencies_; }
  // Writers matched on each of the five topics (tests wait for the publisher with it).
  int matchedWriters() const;
  // The DDS type name of each topic as the reader's topic has it (pose .. state).
  std::array<std::string, 5> typeNames() const;

 private:
  struct Impl;
  void takeAll();
  void account(const DdsStateSample& s);

  std::shared_ptr<DdsDomain> domain_;
  std::unique_ptr<Impl> impl_;
  DdsReceiverCounts counts_;
  std::string last_error_;
  bool have_seq_ = false;
  std::uint64_t last_seq_ = 0;
  std::vector<double> latencies_;
};

}  // namespace hapticon::dds
