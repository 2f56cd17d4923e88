// SPDX-License-Identifier: MIT
#pragma once
// Wrench commands over DDS: DdsCommandReceiver reads rt/hapticon/wrench_command
// (geometry_msgs/WrenchStamped, topics.hpp) on a thread of its own and hands the accepted
// commands to a sink, in the shape of the UDP command port (stream::CommandReceiver): the
// console posts them through a stream::CommandArbiter source into the engine's external wrench
// slot, under the engine's caps, rate limit and timeout. DdsWrenchSender writes the topic
// (hapticon-cli send-wrench --to dds, the tests).
//
// A command is the wrench at the handle point in the base frame (force [N], torque [N·m]);
// WrenchStamped has no gripper field, so a DDS command never moves the gripper (gripper 0; the
// gripper torque is the UDP command port's, docs/dds.md says why).
//
// Rules, in order, for each sample (the counters and the client are stream::CommandCounts and
// stream::CommandClient, as for the UDP port):
//   - malformed: a wrench component not finite, a header.stamp of zero, negative or with
//     nanosec >= 1e9, a frame_id other than kBaseFrame or empty: counted (BadValue), dropped;
//   - one writer at a time: the first DataWriter (its publication handle) owns the topic until it
//     has been silent for `sender_silence_s`; samples of any other writer are counted
//     (other_sender) and dropped. A new owner gets a new sender id;
//   - order: header.stamp is the send time and orders a writer's commands: a stamp equal to the
//     owner's last is a duplicate, an older one out of order, both dropped. The engine's seq is
//     the stamp in nanoseconds;
//   - stale: with `check_stale` (the loopback configuration: the writer shares this machine's
//     clock), a stamp older than `stale_s` on the system clock at receipt is dropped.
// The stamp is ROS 2 time, the system clock (CLOCK_REALTIME); the command's t_send is that time
// on CLOCK_MONOTONIC (stamp minus the realtime-monotonic offset at receipt), so the engine's
// latency from send to torque written reads as for the UDP commands.
//
// Threads: start()/stop() and the destructor on one control thread; status() from any thread;
// the sink runs on the receiving thread. process() is the rule logic alone, for tests: from one
// thread, never while the thread runs.

#include <array>
#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <thread>

#include "hapticon/core/engine/external_wrench.hpp"
#include "hapticon/dds/dds_domain.hpp"
#include "hapticon/stream/command_receiver.hpp"

namespace hapticon::dds {

struct DdsCommandOptions {
  double sender_silence_s = 0.5;  // the owner loses the topic after this long without a sample
  double stale_s = 0.020;         // older on arrival than this: dropped (0: no check) [s]
  bool check_stale = true;        // the writers share this machine's clock
};

// One WrenchStamped sample's content.
struct WrenchCommandSample {
  std::int32_t sec = 0;  // header.stamp
  std::uint32_t nanosec = 0;
  std::string_view frame_id;
  std::array<double, 6> wrench{};  // force x, y, z [N]; torque x, y, z [N·m]
};

class DdsCommandReceiver {
 public:
  using Sink = std::function<void(const core::ExternalWrenchCommand&)>;

  // Creates the participant and the reader (DdsError); the thread starts with start().
  DdsCommandReceiver(std::shared_ptr<DdsDomain> domain, Sink sink, DdsCommandOptions options = {});
  // A receiver without DDS entities: process() only (tests).
  explicit DdsCommandReceiver(Sink sink, DdsCommandOptions options = {});
  ~DdsCommandReceiver();
  DdsCommandReceiver(const DdsCommandReceiver&) = delete;
  DdsCommandReceiver& operator=(const DdsCommandReceiver&) = delete;

  void start();
  void stop();
  // endpoint: "dds:DOMAIN/rt/hapticon/wrench_command"; client.address: "writer GUID".
  stream::CommandReceiverStatus status() const;
  int matchedWriters() const;

  // One sample from writer `writer` (a publication handle, non-zero), received at now_mono
  // (CLOCK_MONOTONIC) and now_real (CLOCK_REALTIME) [s]. True when accepted. writer_name is
  // shown as the client's address when it becomes the owner ("" : "writer <handle>").
  bool process(const WrenchCommandSample& sample, std::uint64_t writer, double now_mono,
               double now_real, const std::string& writer_name = "");

 private:
  struct Impl;
  void threadMain();
  std::string writerName(std::uint64_t handle) const;

  std::shared_ptr<DdsDomain> domain_;
  Sink sink_;
  DdsCommandOptions options_;
  std::unique_ptr<Impl> impl_;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  std::atomic<bool> running_{false};

  mutable std::mutex mutex_;  // guards the fields below
  stream::CommandCounts counts_;
  stream::CommandClient client_;
  stream::DecodeResult last_error_;
  std::uint64_t owner_writer_ = 0;
  bool have_stamp_ = false;
  std::int64_t last_stamp_ns_ = 0;
  double rate_window_start_ = 0.0;
  std::uint64_t rate_window_count_ = 0;
};

class DdsWrenchSender {
 public:
  // Creates a participant and a writer of rt/hapticon/wrench_command (DdsError). reliable: the
  // writer's reliability (ROS 2's default); best effort otherwise.
  explicit DdsWrenchSender(std::shared_ptr<DdsDomain> domain, bool reliable = false);
  ~DdsWrenchSender();
  DdsWrenchSender(const DdsWrenchSender&) = delete;
  DdsWrenchSender& operator=(const DdsWrenchSender&) = delete;

  // Writes one command; returns Cyclone's return code (0: written).
  std::int32_t send(const std::array<double, 6>& wrench, std::int32_t sec, std::uint32_t nanosec,
                    const char* frame_id = nullptr);
  // Stamped now on the system clock; stamp_out the stamp [s, CLOCK_REALTIME].
  std::int32_t sendNow(const std::array<double, 6>& wrench, double* stamp_out = nullptr);
  int matchedReaders() const;

 private:
  struct Impl;
  std::shared_ptr<DdsDomain> domain_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace hapticon::dds
