// SPDX-License-Identifier: MIT
#pragma once
// DdsStatePublisher: the device's state on five DDS topics with ROS 2's names and types
// (topics.hpp), one sample of each per telemetry sample (per control cycle) or decimated to a
// rate, from a thread of its own on one telemetry subscription, like StateStreamer: the engine's
// real-time thread never touches DDS.
//
// Latest wins (stream::LatestWins): the thread wakes about once per cycle, drains everything
// queued and writes only the newest sample the rate lets through. A publisher that fell behind
// (five writes cost more than a cycle on a loaded machine) drops the older samples, counted as
// superseded, instead of queueing them, and a sample older than max_age_s when its turn comes is
// not written (counted as stale): no state older than that is ever published, and nothing the
// publisher does waits on the engine or holds it.
//
// Per sample, with p = makeStatePacket(sample) (the content of the UDP streams):
//   rt/hapticon/pose          PoseStamped: p.position, p.quaternion (x, y, z, w; w >= 0)
//   rt/hapticon/twist         TwistStamped: p.velocity, p.angular_velocity
//   rt/hapticon/accel         AccelStamped: p.acceleration, the handle's angular acceleration
//   rt/hapticon/joint_states  JointState: kJointNames, position p.q, velocity p.qd, effort the
//                             torque written (TelemetrySample::tau)
//   rt/hapticon/state         DeviceState: t, t_mono, seq, cycle, state, fault, flags, valid,
//                             qdd, gripper, wrench_applied
// All five carry the same header: frame_id kBaseFrame, stamp the encoder sample's time on the
// system clock (CLOCK_REALTIME, ROS 2's time): t_mono plus the realtime-monotonic offset read at
// publication. seq counts this publisher's samples from 0.
//
// The per-sample path fills preallocated messages (the JointState names and arrays point to
// static and member buffers) and allocates nothing of its own; Cyclone serialises each write
// into a buffer of its own.
//
// Threads: construct, status(), stop() from control threads.

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <thread>

#include "hapticon/core/engine/telemetry.hpp"
#include "hapticon/dds/dds_domain.hpp"

namespace hapticon::dds {

struct DdsPublisherOptions {
  double rate_hz = 0.0;             // 0: every sample; else at most this rate [Hz]
  double poll_interval_s = 200e-6;  // (0, 0.1] [s]
  double max_age_s = 0.020;         // (0, 1] [s]: an older sample is never written
  int rt_priority = 0;              // as StreamerOptions::rt_priority
};

struct DdsPublisherStatus {
  std::string domain;  // DdsDomain::describe()
  double rate_hz = 0.0;
  std::uint64_t published = 0;   // samples written (all five topics)
  std::uint64_t failed = 0;      // samples of which a write failed
  std::uint64_t skipped = 0;     // left out by the rate
  std::uint64_t superseded = 0;  // replaced by a newer sample before their turn (latest wins)
  std::uint64_t stale = 0;       // older than max_age_s at their turn, not written
  std::uint64_t dropped = 0;     // lost by the publisher lagging (the subscription's count)
  std::string last_error;        // of the last failed write ("" when none)
  std::string scheduler;
};

class DdsStatePublisher {
 public:
  // Creates the participant, the topics and the writers, then starts the thread. Throws
  // DdsError, or std::invalid_argument for a null subscription or bad options.
  DdsStatePublisher(std::shared_ptr<DdsDomain> domain,
                    std::unique_ptr<core::TelemetrySubscription> subscription,
                    DdsPublisherOptions options = {});
  ~DdsStatePublisher();  // stop()
  DdsStatePublisher(const DdsStatePublisher&) = delete;
  DdsStatePublisher& operator=(const DdsStatePublisher&) = delete;

  // Drains what is queued, publishes the newest (latest wins), ends the thread. Idempotent;
  // the counters stay.
  void stop();
  DdsPublisherStatus status() const;
  // Readers matched on the pose topic (tests wait for a subscriber with it).
  int matchedReaders() const;

 private:
  struct Impl;
  void threadMain();
  void fillMessages(const core::TelemetrySample& sample);
  void writeMessages();

  std::shared_ptr<DdsDomain> domain_;
  std::unique_ptr<core::TelemetrySubscription> subscription_;
  DdsPublisherOptions options_;
  std::unique_ptr<Impl> impl_;
  std::atomic<std::uint64_t> published_{0};
  std::atomic<std::uint64_t> failed_{0};
  std::atomic<std::uint64_t> skipped_{0};
  std::atomic<std::uint64_t> superseded_{0};
  std::atomic<std::uint64_t> stale_{0};
  std::atomic<bool> stop_{false};
  std::atomic<bool> started_{false};
  std::string scheduler_;  // written by the thread before started_
  std::thread thread_;
};

}  // namespace hapticon::dds
