// SPDX-License-Identifier: MIT
#include "hapticon/dds/dds_publisher.hpp"

#include <cmath>
#include <mutex>
#include <stdexcept>

#include "dds_detail.hpp"
#include "hapticon/dds/topics.hpp"
#include "hapticon/stream/pacing.hpp"
#include "hapticon/stream/state_packet.hpp"

namespace hapticon::dds {

using namespace detail;

namespace {

void setVector(geometry_msgs_msg_dds__Vector3_& v, const std::array<double, 3>& a) {
  v.x = a[0];
  v.y = a[1];
  v.z = a[2];
}

void setHeader(std_msgs_msg_dds__Header_& h, const builtin_interfaces_msg_dds__Time_& stamp) {
  h.stamp = stamp;
  // Cyclone only reads the string; the messages never free it.
  h.frame_id = const_cast<char*>(kBaseFrame);
}

}  // namespace

struct DdsStatePublisher::Impl {
  OwnedEntity participant;
  dds_entity_t w_pose = 0, w_twist = 0, w_accel = 0, w_joints = 0, w_state = 0;
  // Publisher thread only.
  stream::StatePacket packet;
  std::uint64_t seq = 0;
  stream::LatestWins latest;
  core::TelemetrySample newest;  // the sample latest keeps
  geometry_msgs_msg_dds__PoseStamped_ pose{};
  geometry_msgs_msg_dds__TwistStamped_ twist{};
  geometry_msgs_msg_dds__AccelStamped_ accel{};
  sensor_msgs_msg_dds__JointState_ joints{};
  hapticon_msgs_msg_dds__DeviceState_ state{};
  std::array<char*, 7> names{};
  std::array<double, 7> position{}, velocity{}, effort{};
  // The last failed write.
  mutable std::mutex error_mutex;
  std::string last_error;
};

DdsStatePublisher::DdsStatePublisher(std::shared_ptr<DdsDomain> domain,
                                     std::unique_ptr<core::TelemetrySubscription> subscription,
                                     DdsPublisherOptions options)
    : domain_(std::move(domain)),
      subscription_(std::move(subscription)),
      options_(options),
      impl_(std::make_unique<Impl>()) {
  if (!domain_) throw std::invalid_argument("dds publisher: expected a domain");
  if (!subscription_) {
    throw std::invalid_argument("dds publisher: expected a telemetry subscription");
  }
  if (!(std::isfinite(options_.rate_hz) && options_.rate_hz >= 0.0)) {
    throw std::invalid_argument(
        "dds publisher: rate must be 0 (every cycle) or a positive rate [Hz], got " +
        std::to_string(options_.rate_hz));
  }
  if (!(options_.poll_interval_s > 0.0 && options_.poll_interval_s <= 0.1)) {
    throw std::invalid_argument("dds publisher: poll_interval_s must be in (0, 0.1] s, got " +
                                std::to_string(options_.poll_interval_s));
  }
  if (!(options_.max_age_s > 0.0 && options_.max_age_s <= 1.0)) {
    throw std::invalid_argument("dds publisher: max_age_s must be in (0, 1] s, got " +
                                std::to_string(options_.max_age_s));
  }
  if (options_.rt_priority < 0 || options_.rt_priority > 99) {
    throw std::invalid_argument("dds publisher: rt_priority must be 0 (normal) or 1 to 99, got " +
                                std::to_string(options_.rt_priority));
  }
  Impl& m = *impl_;
  m.latest = stream::LatestWins(options_.rate_hz, options_.max_age_s);
  m.participant = OwnedEntity(domain_->createParticipant());
  const dds_entity_t p = m.participant.get();
  const QosPtr qos = latestOnlyQos();
  const auto writer = [&](const dds_topic_descriptor_t* d, const char* name) {
    const dds_entity_t topic = createTopic(p, d, name);
    return check(dds_create_writer(p, topic, qos.get(), nullptr),
                 std::string("creating the writer of ") + name);
  };
  m.w_pose = writer(&geometry_msgs_msg_dds__PoseStamped__desc, kPoseTopic);
  m.w_twist = writer(&geometry_msgs_msg_dds__TwistStamped__desc, kTwistTopic);
  m.w_accel = writer(&geometry_msgs_msg_dds__AccelStamped__desc, kAccelTopic);
  m.w_joints = writer(&sensor_msgs_msg_dds__JointState__desc, kJointStatesTopic);
  m.w_state = writer(&hapticon_msgs_msg_dds__DeviceState__desc, kStateTopic);

  for (std::size_t i = 0; i < 7; ++i)
    m.names[i] = const_cast<char*>(kJointNames[i]);
  const auto borrow = [](dds_sequence_double& s, std::array<double, 7>& a) {
    s._maximum = 7;
    s._length = 7;
    s._buffer = a.data();
    s._release = false;
  };
  m.joints.name._maximum = 7;
  m.joints.name._length = 7;
  m.joints.name._buffer = m.names.data();
  m.joints.name._release = false;
  borrow(m.joints.position, m.position);
  borrow(m.joints.velocity, m.velocity);
  borrow(m.joints.effort, m.effort);

  thread_ = std::thread([this] { threadMain(); });
  while (!started_.load())
    std::this_thread::yield();
}

DdsStatePublisher::~DdsStatePublisher() {
  stop();
}

void DdsStatePublisher::stop() {
  stop_.store(true);
  if (thread_.joinable()) thread_.join();
}

DdsPublisherStatus DdsStatePublisher::status() const {
  DdsPublisherStatus s;
  s.domain = domain_->describe();
  s.rate_hz = options_.rate_hz;
  s.published = published_.load();
  s.failed = failed_.load();
  s.skipped = skipped_.load();
  s.superseded = superseded_.load();
  s.stale = stale_.load();
  s.dropped = subscription_->dropped();
  s.scheduler = started_.load() ? scheduler_ : std::string();
  std::lock_guard lock(impl_->error_mutex);
  s.last_error = impl_->last_error;
  return s;
}

int DdsStatePublisher::matchedReaders() const {
  dds_publication_matched_status_t st{};
  if (dds_get_publication_matched_status(impl_->w_pose, &st) < 0) return 0;
  return static_cast<int>(st.current_count);
}

// The five messages of `sample` (the preallocated ones of Impl), all with the same stamp.
void DdsStatePublisher::fillMessages(const core::TelemetrySample& sample) {
  Impl& m = *impl_;
  stream::StatePacket& p = m.packet;
  stream::makeStatePacket(sample, m.seq, p);
  const builtin_interfaces_msg_dds__Time_ stamp = toStamp(p.t_mono + realtimeOffset());

  setHeader(m.pose.header, stamp);
  m.pose.pose.position.x = p.position[0];
  m.pose.pose.position.y = p.position[1];
  m.pose.pose.position.z = p.position[2];
  m.pose.pose.orientation.x = p.quaternion[0];
  m.pose.pose.orientation.y = p.quaternion[1];
  m.pose.pose.orientation.z = p.quaternion[2];
  m.pose.pose.orientation.w = p.quaternion[3];

  setHeader(m.twist.header, stamp);
  setVector(m.twist.twist.linear, p.velocity);
  setVector(m.twist.twist.angular, p.angular_velocity);

  setHeader(m.accel.header, stamp);
  setVector(m.accel.accel.linear, p.acceleration);
  m.accel.accel.angular.x = sample.handle_accel(3);
  m.accel.accel.angular.y = sample.handle_accel(4);
  m.accel.accel.angular.z = sample.handle_accel(5);

  setHeader(m.joints.header, stamp);
  m.position = p.q;
  m.velocity = p.qd;
  for (std::size_t i = 0; i < 7; ++i)
    m.effort[i] = sample.tau(static_cast<Eigen::Index>(i));

  hapticon_msgs_msg_dds__DeviceState_& st = m.state;
  setHeader(st.header, stamp);
  st.t = p.t;
  st.t_mono = p.t_mono;
  st.seq = p.seq;
  st.cycle = p.cycle;
  st.state = p.state;
  st.fault = p.fault;
  st.flags = p.flags;
  st.valid = p.valid();
  for (std::size_t i = 0; i < 7; ++i)
    st.qdd[i] = p.qdd[i];
  st.gripper_angle = p.gripper_angle;
  st.gripper_rate = p.gripper_rate;
  st.wrench_applied.force.x = p.wrench_applied[0];
  st.wrench_applied.force.y = p.wrench_applied[1];
  st.wrench_applied.force.z = p.wrench_applied[2];
  st.wrench_applied.torque.x = p.wrench_applied[3];
  st.wrench_applied.torque.y = p.wrench_applied[4];
  st.wrench_applied.torque.z = p.wrench_applied[5];
}

// The five writes of the filled messages. The state topic last: a subscriber that has it has
// the others of the sample too, when none was lost. Best effort and keep last 1: a write never
// waits for a reader or for room in the history.
void DdsStatePublisher::writeMessages() {
  Impl& m = *impl_;
  dds_return_t rc = dds_write(m.w_pose, &m.pose);
  if (rc >= 0) rc = dds_write(m.w_twist, &m.twist);
  if (rc >= 0) rc = dds_write(m.w_accel, &m.accel);
  if (rc >= 0) rc = dds_write(m.w_joints, &m.joints);
  if (rc >= 0) rc = dds_write(m.w_state, &m.state);
  if (rc >= 0) {
    ++m.seq;
    published_.fetch_add(1, std::memory_order_relaxed);
  } else {
    failed_.fetch_add(1, std::memory_order_relaxed);
    std::lock_guard lock(m.error_mutex);
    m.last_error = "dds_write: " + retcodeText(rc);
  }
}

// Latest wins (stream::LatestWins): per wake-up, everything queued is drained and only the
// newest sample the rate lets through is written, if it is not older than max_age_s by then.
void DdsStatePublisher::threadMain() {
  scheduler_ = stream::setForwardingThreadScheduling(options_.rt_priority);
  started_.store(true);
  Impl& m = *impl_;
  stream::PublicationWait wait(options_.poll_interval_s);
  for (;;) {
    const bool stopping = stop_.load();
    const std::size_t n = subscription_->drain([&](const core::TelemetrySample& s) {
      if (m.latest.offer(s.t)) m.newest = s;
      wait.observe(s);
    });
    if (m.latest.take(m.newest.t_mono, stream::monotonicSeconds())) {
      fillMessages(m.newest);
      writeMessages();
    }
    skipped_.store(m.latest.skipped(), std::memory_order_relaxed);
    superseded_.store(m.latest.superseded(), std::memory_order_relaxed);
    stale_.store(m.latest.stale(), std::memory_order_relaxed);
    if (stopping) return;
    wait.sleep(n);
  }
}

}  // namespace hapticon::dds
