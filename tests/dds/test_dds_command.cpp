// SPDX-License-Identifier: MIT
// Wrench commands over DDS. The rules alone (process()): the stamp orders a writer's commands
// (a duplicate and an older stamp are dropped and counted), a stale stamp is dropped, malformed
// samples are counted by reason and never reach the sink, one writer at a time with take-over
// after silence. Live on the loopback configuration: two writers, of which only the first is
// heard; and a command written on rt/hapticon/wrench_command reaching an engine (stepped, a
// scripted device holding a pose) through a CommandArbiter source, rendered as J_h^T w with J_h
// from finite differences of the forward kinematics.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>
#include <mutex>
#include <vector>

#include "dds_test_support.hpp"
#include "engine_test_support.hpp"
#include "hapticon/core/engine/engine.hpp"
#include "hapticon/core/model/dynamics.hpp"
#include "hapticon/core/model/kinematics.hpp"
#include "hapticon/dds/dds_command.hpp"
#include "hapticon/stream/command_arbiter.hpp"

namespace hapticon::dds {
namespace {

using core::ExternalWrenchCommand;

WrenchCommandSample at(std::int32_t sec, std::uint32_t nanosec, double fx = 1.0) {
  WrenchCommandSample s;
  s.sec = sec;
  s.nanosec = nanosec;
  s.frame_id = "hapticon_base";
  s.wrench = {fx, 2.0, 3.0, 0.1, 0.2, 0.3};
  return s;
}

struct DdsStreamCommandRules : ::testing::Test {
  std::vector<ExternalWrenchCommand> got;
  DdsCommandReceiver rx{[this](const ExternalWrenchCommand& c) { got.push_back(c); }};
  // The receipt clocks of the test: system time 1000 s ahead of the monotonic one.
  static constexpr double kMono = 500.0;
  static constexpr double kReal = 1500.0;
};

TEST_F(DdsStreamCommandRules, TheStampOrdersTheCommandsAndIsTheirSendTime) {
  // Sent 2 ms before receipt, on the system clock.
  EXPECT_TRUE(rx.process(at(1499, 998000000), 7, kMono, kReal));
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].seq, 1499998000000ull);
  EXPECT_NEAR(got[0].t_send, kMono - 0.002, 1e-9);
  EXPECT_EQ(got[0].t_receive, kMono);
  EXPECT_EQ(got[0].wrench, (core::Vec6() << 1.0, 2.0, 3.0, 0.1, 0.2, 0.3).finished());
  EXPECT_EQ(got[0].gripper_force, 0.0);
  EXPECT_EQ(got[0].sender, 1u);

  EXPECT_FALSE(rx.process(at(1499, 998000000, 5.0), 7, kMono + 0.001, kReal + 0.001));  // same
  EXPECT_FALSE(rx.process(at(1499, 997000000), 7, kMono + 0.001, kReal + 0.001));       // older
  EXPECT_TRUE(rx.process(at(1499, 999000000), 7, kMono + 0.001, kReal + 0.001));
  // 21 ms old on arrival: stale (20 ms), and its stamp still counts as seen.
  EXPECT_FALSE(rx.process(at(1499, 999500000), 7, kMono + 0.0215, kReal + 0.0215));
  EXPECT_FALSE(rx.process(at(1499, 999500000), 7, kMono + 0.0216, kReal + 0.0216));

  const stream::CommandReceiverStatus st = rx.status();
  EXPECT_EQ(st.counts.datagrams, 6u);
  EXPECT_EQ(st.counts.accepted, 2u);
  EXPECT_EQ(st.counts.duplicate, 2u);
  EXPECT_EQ(st.counts.out_of_order, 1u);
  EXPECT_EQ(st.counts.stale, 1u);
  EXPECT_EQ(st.counts.droppedTotal(), 4u);
  EXPECT_TRUE(st.client.present);
  EXPECT_EQ(st.client.address, "writer 7");
  EXPECT_EQ(st.client.accepted, 2u);
  EXPECT_EQ(st.client.last_seq, 1499999500000ull);
  EXPECT_EQ(got.size(), 2u);
}

TEST_F(DdsStreamCommandRules, MalformedSamplesAreCountedAndNeverReachTheSink) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  WrenchCommandSample s = at(1499, 999000000);
  s.wrench[4] = nan;
  EXPECT_FALSE(rx.process(s, 7, kMono, kReal));
  EXPECT_STREQ(rx.status().last_error.detail, "wrench: a component is not finite");
  s = at(1499, 999000000);
  s.wrench[0] = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(rx.process(s, 7, kMono, kReal));
  EXPECT_FALSE(rx.process(at(0, 0), 7, kMono, kReal));
  EXPECT_STREQ(rx.status().last_error.detail,
               "header.stamp: expected the send time (ROS time, positive), got zero or negative");
  EXPECT_FALSE(rx.process(at(-3, 5), 7, kMono, kReal));
  EXPECT_FALSE(rx.process(at(1499, 1000000000), 7, kMono, kReal));
  EXPECT_STREQ(rx.status().last_error.detail, "header.stamp.nanosec: expected below 1000000000");
  s = at(1499, 999000000);
  s.frame_id = "tool0";
  EXPECT_FALSE(rx.process(s, 7, kMono, kReal));
  EXPECT_STREQ(rx.status().last_error.detail,
               "header.frame_id: expected \"hapticon_base\" or empty");
  s.frame_id = "";  // empty: the base frame
  EXPECT_TRUE(rx.process(s, 7, kMono, kReal));

  const stream::CommandReceiverStatus st = rx.status();
  EXPECT_EQ(st.counts.malformedTotal(), 6u);
  EXPECT_EQ(st.counts.malformed[std::size_t(stream::DecodeError::BadValue)], 6u);
  EXPECT_EQ(st.counts.accepted, 1u);
  EXPECT_EQ(st.counts.senders, 1u);  // malformed samples never made an owner
  EXPECT_EQ(got.size(), 1u);
}

TEST_F(DdsStreamCommandRules, OneWriterAtATimeAndATakeOverAfterSilence) {
  EXPECT_TRUE(rx.process(at(1499, 999000000), 7, kMono, kReal));
  EXPECT_FALSE(rx.process(at(1499, 999500000), 8, kMono + 0.1, kReal + 0.1 - 0.0005));
  EXPECT_EQ(rx.status().counts.other_sender, 1u);
  // Writer 7 silent for more than 0.5 s: writer 8 takes over with a sequence of its own (an
  // older stamp than 7's last is fine) and a new sender id.
  EXPECT_TRUE(rx.process(at(1500, 600000000), 8, kMono + 0.6, kReal + 0.6));
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got[1].sender, 2u);
  EXPECT_FALSE(rx.process(at(1500, 700000000), 7, kMono + 0.7, kReal + 0.7));
  const stream::CommandReceiverStatus st = rx.status();
  EXPECT_EQ(st.counts.other_sender, 2u);
  EXPECT_EQ(st.counts.senders, 2u);
  EXPECT_EQ(st.client.address, "writer 8");
}

TEST(DdsStreamCommand, OnlyTheFirstOfTwoWritersIsHeardOverDds) {
  DdsOptions o;
  o.domain = test::testDomain(20);
  const auto domain = DdsDomain::open(o);
  std::vector<ExternalWrenchCommand> got;
  std::mutex m;
  DdsCommandReceiver rx(domain, [&](const ExternalWrenchCommand& c) {
    std::lock_guard lock(m);
    got.push_back(c);
  });
  rx.start();
  DdsWrenchSender a(domain);
  DdsWrenchSender b(domain, /*reliable=*/true);  // ROS 2's default QoS matches too
  ASSERT_TRUE(test::pollUntil([&] {
    return rx.matchedWriters() == 2 && a.matchedReaders() == 1 && b.matchedReaders() == 1;
  }));
  const std::array<double, 6> wa{1, 0, 0, 0, 0, 0}, wb{0, 1, 0, 0, 0, 0};
  // a until one is accepted (best effort: resend), then b until it is refused as another writer.
  ASSERT_TRUE(test::pollUntil([&] {
    a.sendNow(wa);
    return rx.status().counts.accepted >= 1;
  }));
  ASSERT_TRUE(test::pollUntil([&] {
    b.sendNow(wb);
    return rx.status().counts.other_sender >= 1;
  }));
  rx.stop();
  const stream::CommandReceiverStatus st = rx.status();
  EXPECT_EQ(st.counts.senders, 1u);
  EXPECT_EQ(st.counts.malformedTotal(), 0u);
  EXPECT_EQ(st.client.address.rfind("writer ", 0), 0u);
  EXPECT_EQ(st.client.address.size(), std::string("writer ").size() + 32 + 3) << st.client.address;
  std::lock_guard lock(m);
  for (const ExternalWrenchCommand& c : got) {
    EXPECT_EQ(c.wrench(0), 1.0);  // only a's
    EXPECT_EQ(c.wrench(1), 0.0);
  }
}

// The handle Jacobian by central differences of the forward kinematics: linear rows from the
// handle point, angular rows from R(q + h e_j) R(q - h e_j)^T = I + 2h [omega_j]x.
core::Mat6 finiteDifferenceJacobian(const core::DeviceModel& m, const core::Vec6& q) {
  const double h = 1e-6;
  core::Mat6 J;
  for (int j = 0; j < 6; ++j) {
    core::Vec6 qp = q, qm = q;
    qp(j) += h;
    qm(j) -= h;
    core::HandlePose a, b;
    EXPECT_EQ(core::handleForward(m, qp, a), core::KinStatus::Ok);
    EXPECT_EQ(core::handleForward(m, qm, b), core::KinStatus::Ok);
    J.block<3, 1>(0, j) = (a.position - b.position) / (2 * h);
    const core::Mat3 d = a.rotation * b.rotation.transpose();
    J.block<3, 1>(3, j) =
        core::Vec3(d(2, 1) - d(1, 2), d(0, 2) - d(2, 0), d(1, 0) - d(0, 1)) / (4 * h);
  }
  return J;
}

TEST(DdsStreamCommand, AWrenchWrittenOnTheTopicReachesTheEngineAsJTransposeW) {
  const core::Vec7 home = (core::Vec7() << 0.35, 0.35, 0.35, 0.1, -0.2, 0.15, 0.26).finished();
  core::DeviceModel model;
  // The engine's command timeout (20 ms) has tests of its own; here the command must not fade
  // while the shared machine schedules the test's threads.
  model.commands.timeout = 60.0;
  hapticon::test::ScriptedDevice::Script script;
  script.q = home;
  core::EngineOptions eo;
  eo.rate_hz = 1000.0;
  auto dev_owned = std::make_unique<hapticon::test::ScriptedDevice>(1000.0, &script);
  hapticon::test::ScriptedDevice* dev = dev_owned.get();
  core::Engine engine(model, std::move(dev_owned),
                      std::make_unique<hapticon::test::DifferenceEstimator>(1000.0), eo);
  auto tel = engine.subscribe();
  engine.connect();
  const core::CommandTicket t = engine.enableForce(true);
  ASSERT_TRUE(t.posted()) << t.error;
  engine.runCycles(3);

  stream::CommandArbiter arbiter(
      [&engine](const ExternalWrenchCommand& c) { engine.postExternalWrench(c); });
  const int source = arbiter.addSource("dds");
  DdsOptions o;
  o.domain = test::testDomain(21);
  const auto domain = DdsDomain::open(o);
  DdsCommandReceiver rx(domain, arbiter.sinkFor(source));
  rx.start();
  DdsWrenchSender tx(domain);
  ASSERT_TRUE(
      test::pollUntil([&] { return rx.matchedWriters() == 1 && tx.matchedReaders() == 1; }));

  const std::array<double, 6> w{2.0, -1.0, 1.5, 0.05, -0.02, 0.03};
  ASSERT_TRUE(test::pollUntil([&] {
    tx.sendNow(w);
    return rx.status().counts.accepted >= 1;
  }));
  rx.stop();
  engine.runCycles(5);  // the rate limit reaches it in 1 cycle (2 N/ms, 0.06 N·m/ms)
  core::TelemetrySample last;
  tel->drain([&](const core::TelemetrySample& s) { last = s; });
  ASSERT_TRUE(last.external.active);
  // The engine's mailbox holds the latest command: it took one or more of those accepted.
  EXPECT_GE(last.external.accepted, 1u);
  EXPECT_LE(last.external.accepted, rx.status().counts.accepted);
  EXPECT_GT(last.external.t_send, 0.0);
  for (int i = 0; i < 6; ++i)
    EXPECT_EQ(last.external.applied(i), w[std::size_t(i)]);

  core::Vec6 G;
  ASSERT_EQ(core::computeGravity(model, home.head<6>(), G), core::KinStatus::Ok);
  core::Vec7 gravity = core::Vec7::Zero();
  gravity.head<6>() = G - core::springTorques(model, home.head<6>());
  const core::Vec7 external = dev->writes.back().tau - gravity;
  const core::Mat6 J = finiteDifferenceJacobian(model, home.head<6>());
  const core::Vec6 expected = J.transpose() * Eigen::Map<const core::Vec6>(w.data());
  for (int i = 0; i < 6; ++i)
    EXPECT_NEAR(external(i), expected(i), 1e-6) << "joint " << i + 1;
  EXPECT_NEAR(external(6), 0.0, 1e-12);  // no gripper over DDS
  const auto sources = arbiter.sources(stream::monotonicSeconds());
  ASSERT_EQ(sources.size(), 1u);
  EXPECT_EQ(sources[0].posted, rx.status().counts.accepted);
}

}  // namespace
}  // namespace hapticon::dds
