// SPDX-License-Identifier: MIT
// The DDS state topics in one process on the loopback configuration: a DdsStatePublisher on a
// telemetry hub fed by the test, and a subscriber. The type names are exactly ROS 2's (checked
// on the subscriber's topics and, with Cyclone's C API, on the publisher's matched writers);
// every field of every topic equals an expectation computed here from the telemetry sample it
// came from (the quaternion from the rotation matrix, the flags bit by bit, the stamp the
// encoder sample's time on the system clock); the JointState names are the seven joints'.
// Synchronisation by bounded polling only; nothing about timing is asserted.

#include <dds/dds.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "dds_test_support.hpp"
#include "hapticon/core/engine/telemetry.hpp"
#include "hapticon/dds/dds_publisher.hpp"
#include "hapticon/dds/dds_state_receiver.hpp"
#include "hapticon/dds/topics.hpp"
#include "hapticon_ros2.h"
#include "stream_test_support.hpp"

namespace hapticon::dds {
namespace {

struct DdsStreamTopics : ::testing::Test {
  std::shared_ptr<core::TelemetryHub> hub = std::make_shared<core::TelemetryHub>();
  std::shared_ptr<DdsDomain> domain;

  void open(int k) {
    DdsOptions o;
    o.domain = test::testDomain(k);
    domain = DdsDomain::open(o);
  }
};

core::TelemetrySample sampleAt(int k) {
  core::TelemetrySample s = stream::test::sampleTelemetry(static_cast<std::uint32_t>(100 + k));
  s.t = 0.001 * (k + 1);
  s.cycle = static_cast<std::uint64_t>(k);
  s.t_mono = test::clockSeconds(CLOCK_MONOTONIC);
  for (int j = 0; j < 7; ++j)
    s.tau(j) = 0.1 * (j + 1) + 0.01 * k;
  s.external.applied = core::Vec6::Constant(0.25 * k);
  s.wall_contact = (k % 2) == 1;
  s.saturated_mask = (k % 3) == 0 ? 0x04 : 0;
  return s;
}

// Every sample the publisher has dealt with: written, failed, or left out (rate, latest wins,
// stale).
std::uint64_t handled(const DdsStatePublisher& pub) {
  const DdsPublisherStatus st = pub.status();
  return st.published + st.failed + st.skipped + st.superseded + st.stale;
}

// Publishes `s` on the hub and waits until the publisher has dealt with it, so that each sample
// is alone in its wake-up and latest wins keeps it.
void publishOne(core::TelemetryHub& hub, const DdsStatePublisher& pub,
                const core::TelemetrySample& s) {
  const std::uint64_t before = handled(pub);
  hub.publish(s);
  ASSERT_TRUE(test::pollUntil([&] { return handled(pub) == before + 1; }))
      << "the publisher never dealt with sample " << s.cycle;
}

TEST_F(DdsStreamTopics, TheTypeNamesAreExactlyRos2s) {
  open(10);
  DdsStatePublisher pub(domain, hub->subscribe());
  DdsStateReceiver rx(domain);
  ASSERT_TRUE(
      test::pollUntil([&] { return rx.matchedWriters() >= 1 && pub.matchedReaders() >= 1; }));
  const std::array<std::string, 5> want{
      "geometry_msgs::msg::dds_::PoseStamped_", "geometry_msgs::msg::dds_::TwistStamped_",
      "geometry_msgs::msg::dds_::AccelStamped_", "sensor_msgs::msg::dds_::JointState_",
      "hapticon_msgs::msg::dds_::DeviceState_"};
  EXPECT_EQ(rx.typeNames(), want);
  EXPECT_STREQ(kPoseType, want[0].c_str());
  EXPECT_STREQ(kStateType, want[4].c_str());
  EXPECT_STREQ(kWrenchCommandType, "geometry_msgs::msg::dds_::WrenchStamped_");
  EXPECT_STREQ(geometry_msgs_msg_dds__WrenchStamped__desc.m_typename,
               "geometry_msgs::msg::dds_::WrenchStamped_");

  // A reader of another participant, created with Cyclone's C API on ROS 2's topic name and type,
  // matches the publisher's writer: the names and types are what a ROS 2 subscriber asks for.
  const dds_entity_t p = domain->createParticipant();
  const dds_entity_t t = dds_create_topic(p, &geometry_msgs_msg_dds__PoseStamped__desc,
                                          "rt/hapticon/pose", nullptr, nullptr);
  ASSERT_GT(t, 0);
  char name[128] = {};
  ASSERT_GE(dds_get_type_name(t, name, sizeof(name)), 0);
  EXPECT_STREQ(name, "geometry_msgs::msg::dds_::PoseStamped_");
  dds_qos_t* q = dds_create_qos();
  dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
  const dds_entity_t r = dds_create_reader(p, t, q, nullptr);
  dds_qset_reliability(q, DDS_RELIABILITY_BEST_EFFORT, 0);
  const dds_entity_t r_be = dds_create_reader(p, t, q, nullptr);
  dds_delete_qos(q);
  ASSERT_GT(r, 0);
  ASSERT_GT(r_be, 0);
  EXPECT_TRUE(test::pollUntil([&] {
    dds_subscription_matched_status_t st{};
    dds_get_subscription_matched_status(r_be, &st);
    return st.current_count == 1;
  }));
  // A reliable reader does not match a best-effort writer (ROS 2 subscribers need the sensor-data
  // QoS, docs/dds.md): one reader more on the pose topic, the best-effort one.
  EXPECT_TRUE(test::pollUntil([&] { return pub.matchedReaders() == 2; }));
  dds_subscription_matched_status_t st{};
  dds_get_subscription_matched_status(r, &st);
  EXPECT_EQ(st.current_count, 0u);
  dds_delete(p);
}

TEST_F(DdsStreamTopics, EveryFieldOfEveryTopicEqualsTheTelemetrySampleItCameFrom) {
  open(11);
  auto sub = hub->subscribe();
  ASSERT_TRUE(sub);
  // A generous age limit: a publisher thread held up on a loaded machine must not make this
  // test's samples stale (staleness has its own test below).
  DdsPublisherOptions o;
  o.max_age_s = 1.0;
  DdsStatePublisher pub(domain, std::move(sub), o);
  DdsStateReceiver rx(domain);
  ASSERT_TRUE(
      test::pollUntil([&] { return rx.matchedWriters() >= 1 && pub.matchedReaders() >= 1; }));

  constexpr int kSamples = 40;
  std::vector<core::TelemetrySample> sent;
  const double offset_before = test::realtimeMinusMonotonic();
  for (int k = 0; k < kSamples; ++k) {
    sent.push_back(sampleAt(k));
    publishOne(*hub, pub, sent.back());
  }
  std::vector<DdsStateSample> got;
  ASSERT_TRUE(test::pollUntil([&] {
    DdsStateSample s;
    while (rx.receive(0.01, s) == DdsStateReceiver::Result::Sample)
      got.push_back(s);
    return got.size() >= std::size_t(kSamples);
  }));
  const double offset_after = test::realtimeMinusMonotonic();
  ASSERT_EQ(got.size(), std::size_t(kSamples));
  EXPECT_EQ(rx.counts().malformed, 0u) << rx.lastError();
  EXPECT_EQ(rx.counts().lost, 0u);
  EXPECT_EQ(rx.counts().incomplete, 0u);
  EXPECT_EQ(pub.status().published, std::uint64_t(kSamples));
  EXPECT_EQ(pub.status().failed, 0u);

  for (int k = 0; k < kSamples; ++k) {
    SCOPED_TRACE("sample " + std::to_string(k));
    const core::TelemetrySample& s = sent[std::size_t(k)];
    const DdsStateSample& d = got[std::size_t(k)];
    const stream::StatePacket& p = d.packet;
    // Header: the base frame on all five; the stamp the encoder sample on the system clock,
    // t_mono plus the realtime-monotonic offset (read here before and after: 1 ms either side
    // for the reads and a slewing clock).
    for (const std::string& f : d.frame_ids)
      EXPECT_EQ(f, "hapticon_base");
    const double stamp = double(d.stamp_sec) + 1e-9 * double(d.stamp_nanosec);
    EXPECT_LT(d.stamp_nanosec, 1000000000u);
    EXPECT_GE(stamp, s.t_mono + std::min(offset_before, offset_after) - 1e-3);
    EXPECT_LE(stamp, s.t_mono + std::max(offset_before, offset_after) + 1e-3);
    // pose
    for (int i = 0; i < 3; ++i)
      EXPECT_EQ(p.position[std::size_t(i)], s.handle_position(i));
    const Eigen::Quaterniond q(p.quaternion[3], p.quaternion[0], p.quaternion[1], p.quaternion[2]);
    EXPECT_NEAR(q.norm(), 1.0, 1e-12);
    EXPECT_GE(q.w(), 0.0);
    EXPECT_LT((q.toRotationMatrix() - s.handle_rotation).cwiseAbs().maxCoeff(), 1e-12);
    // twist, accel
    for (int i = 0; i < 3; ++i) {
      EXPECT_EQ(p.velocity[std::size_t(i)], s.handle_twist(i));
      EXPECT_EQ(p.angular_velocity[std::size_t(i)], s.handle_twist(3 + i));
      EXPECT_EQ(p.acceleration[std::size_t(i)], s.handle_accel(i));
      EXPECT_EQ(d.angular_acceleration[std::size_t(i)], s.handle_accel(3 + i));
    }
    // joint_states
    const std::array<std::string, 7> names{"delta_1", "delta_2", "delta_3", "wrist_z",
                                           "wrist_y", "wrist_x", "gripper"};
    EXPECT_EQ(d.joint_names, names);
    for (int j = 0; j < 7; ++j) {
      EXPECT_EQ(p.q[std::size_t(j)], s.primary.q(j));
      EXPECT_EQ(p.qd[std::size_t(j)], s.primary.qd(j));
      EXPECT_EQ(d.effort[std::size_t(j)], 0.1 * (j + 1) + 0.01 * k);
    }
    // state
    EXPECT_EQ(p.t, 0.001 * (k + 1));
    EXPECT_EQ(p.t_mono, s.t_mono);
    EXPECT_EQ(p.seq, std::uint64_t(k));
    EXPECT_EQ(p.cycle, std::uint64_t(k));
    EXPECT_EQ(p.state, 3);  // Enabled
    EXPECT_EQ(p.fault, 0);
    // estimate valid, handle valid, measurement usable, force enabled, wrench applied (enabled,
    // force on, no program), wall contact on odd samples, saturated on every third.
    const std::uint16_t flags =
        0x01 | 0x02 | 0x04 | 0x08 | 0x10 | ((k % 2) == 1 ? 0x20 : 0) | ((k % 3) == 0 ? 0x100 : 0);
    EXPECT_EQ(p.flags, flags);
    EXPECT_TRUE(p.valid());
    for (int j = 0; j < 7; ++j)
      EXPECT_EQ(p.qdd[std::size_t(j)], s.primary.qdd(j));
    EXPECT_EQ(p.gripper_angle, s.primary.q(6));
    EXPECT_EQ(p.gripper_rate, s.primary.qd(6));
    for (int i = 0; i < 6; ++i)
      EXPECT_EQ(p.wrench_applied[std::size_t(i)], s.env_wrench(i) + 0.25 * k);
  }
}

TEST_F(DdsStreamTopics, ARateDecimatesByDeviceTime) {
  open(12);
  DdsPublisherOptions o;
  o.rate_hz = 250.0;  // every 4th sample of a 1 kHz device time
  o.max_age_s = 1.0;  // never stale here, however late the thread runs
  DdsStatePublisher pub(domain, hub->subscribe(), o);
  DdsStateReceiver rx(domain);
  ASSERT_TRUE(
      test::pollUntil([&] { return rx.matchedWriters() >= 1 && pub.matchedReaders() >= 1; }));
  for (int k = 0; k < 40; ++k)
    publishOne(*hub, pub, sampleAt(k));
  std::vector<DdsStateSample> got;
  ASSERT_TRUE(test::pollUntil([&] {
    DdsStateSample s;
    while (rx.receive(0.01, s) == DdsStateReceiver::Result::Sample)
      got.push_back(s);
    return got.size() >= 10;
  }));
  ASSERT_EQ(got.size(), 10u);
  for (std::size_t i = 0; i < got.size(); ++i) {
    EXPECT_EQ(got[i].packet.cycle, 4 * i);
    EXPECT_EQ(got[i].packet.seq, i);
  }
  EXPECT_EQ(pub.status().skipped, 30u);
  EXPECT_EQ(pub.status().superseded, 0u);
}

// Latest wins: a sample older than max_age_s at its turn is never written (counted as stale),
// and of a burst queued at once the newest is written and every one is accounted for.
TEST_F(DdsStreamTopics, AStaleSampleIsNeverWrittenAndABurstEndsWithItsNewest) {
  open(13);
  DdsPublisherOptions o;
  o.max_age_s = 1.0;  // the burst stays fresh however late the thread runs; the old one is not
  DdsStatePublisher pub(domain, hub->subscribe(), o);
  DdsStateReceiver rx(domain);
  ASSERT_TRUE(
      test::pollUntil([&] { return rx.matchedWriters() >= 1 && pub.matchedReaders() >= 1; }));
  core::TelemetrySample old = sampleAt(0);
  old.t_mono -= 100.0;  // far beyond the limit
  publishOne(*hub, pub, old);
  EXPECT_EQ(pub.status().stale, 1u);
  EXPECT_EQ(pub.status().published, 0u);

  constexpr int kBurst = 200;
  for (int k = 1; k <= kBurst; ++k)
    hub->publish(sampleAt(k));
  ASSERT_TRUE(test::pollUntil([&] { return handled(pub) == 1u + kBurst; }))
      << "handled " << handled(pub);
  const DdsPublisherStatus st = pub.status();
  EXPECT_EQ(st.stale, 1u);  // the burst is fresh
  EXPECT_EQ(st.failed, 0u);
  EXPECT_EQ(st.skipped, 0u);
  EXPECT_EQ(st.published + st.superseded, std::uint64_t(kBurst));
  // The receiver gets the published ones in order, the newest last; never the stale one.
  std::vector<DdsStateSample> got;
  ASSERT_TRUE(test::pollUntil([&] {
    DdsStateSample s;
    while (rx.receive(0.01, s) == DdsStateReceiver::Result::Sample)
      got.push_back(s);
    return !got.empty() && got.back().packet.cycle == std::uint64_t(kBurst);
  })) << "the burst's newest sample never arrived";
  EXPECT_EQ(got.size(), st.published);
  for (std::size_t i = 0; i < got.size(); ++i) {
    EXPECT_EQ(got[i].packet.seq, i);  // seq counts what was written, from 0
    EXPECT_NE(got[i].packet.cycle, 0u);
    if (i > 0) {
      EXPECT_GT(got[i].packet.cycle, got[i - 1].packet.cycle);
    }
  }
}

}  // namespace
}  // namespace hapticon::dds
