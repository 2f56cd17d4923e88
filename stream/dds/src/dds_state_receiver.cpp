// SPDX-License-Identifier: MIT
#include "hapticon/dds/dds_state_receiver.hpp"

#include <cmath>
#include <cstring>
#include <deque>
#include <map>

#include "dds_detail.hpp"
#include "hapticon/dds/topics.hpp"

namespace hapticon::dds {

using namespace detail;

namespace {

constexpr int kTopics = 5;
constexpr std::uint8_t kAllParts = (1u << kTopics) - 1;
constexpr int kTakeBatch = 64;
constexpr int kReaderDepth = 1024;
// A partial sample this much older (by stamp) than the newest complete one is given up [ns].
constexpr std::int64_t kGiveUpNs = 500'000'000;
constexpr std::size_t kMaxPending = 8192;

const dds_topic_descriptor_t* const kDescriptors[kTopics] = {
    &geometry_msgs_msg_dds__PoseStamped__desc, &geometry_msgs_msg_dds__TwistStamped__desc,
    &geometry_msgs_msg_dds__AccelStamped__desc, &sensor_msgs_msg_dds__JointState__desc,
    &hapticon_msgs_msg_dds__DeviceState__desc};
const char* const kNames[kTopics] = {kPoseTopic, kTwistTopic, kAccelTopic, kJointStatesTopic,
                                     kStateTopic};

void get3(std::array<double, 3>& a, const geometry_msgs_msg_dds__Vector3_& v) {
  a = {v.x, v.y, v.z};
}

const char* frameOf(const std_msgs_msg_dds__Header_& h) {
  return h.frame_id != nullptr ? h.frame_id : "";
}

}  // namespace

struct DdsStateReceiver::Impl {
  OwnedEntity participant;
  std::array<dds_entity_t, kTopics> topics{};
  std::array<dds_entity_t, kTopics> readers{};
  OwnedEntity waitset;
  struct Pending {
    std::uint8_t parts = 0;
    DdsStateSample sample;
  };
  std::map<std::int64_t, Pending> pending;  // by stamp [ns]
  std::deque<DdsStateSample> ready;
  bool have_complete = false;
  std::int64_t newest_complete = 0;
};

DdsStateReceiver::DdsStateReceiver(std::shared_ptr<DdsDomain> domain)
    : domain_(std::move(domain)), impl_(std::make_unique<Impl>()) {
  if (!domain_) throw std::invalid_argument("dds state receiver: expected a domain");
  Impl& m = *impl_;
  m.participant = OwnedEntity(domain_->createParticipant());
  const dds_entity_t p = m.participant.get();
  m.waitset = OwnedEntity(check(dds_create_waitset(p), "creating a waitset"));
  const QosPtr qos = latestOnlyQos(kReaderDepth);
  for (int i = 0; i < kTopics; ++i) {
    m.topics[i] = createTopic(p, kDescriptors[i], kNames[i]);
    m.readers[i] = check(dds_create_reader(p, m.topics[i], qos.get(), nullptr),
                         std::string("creating the reader of ") + kNames[i]);
  }
  // The waitset wakes on the state topic only. The publisher writes it last of a sample's five,
  // so when it is there the other four normally are too, and one wake-up takes the whole sample
  // (waking on each topic cost five wake-ups per sample, milliseconds on a loaded machine). A
  // message of the sample that comes after its state message waits for the next wake-up.
  const dds_entity_t rc = check(dds_create_readcondition(m.readers[kTopics - 1], DDS_ANY_STATE),
                                "creating a read condition");
  check(dds_waitset_attach(m.waitset.get(), rc, 0), "attaching a condition");
}

DdsStateReceiver::~DdsStateReceiver() {
  impl_->waitset.reset();
  impl_->participant.reset();
}

int DdsStateReceiver::matchedWriters() const {
  int least = 1 << 30;
  for (dds_entity_t r : impl_->readers) {
    dds_subscription_matched_status_t st{};
    if (dds_get_subscription_matched_status(r, &st) < 0) return 0;
    least = std::min(least, static_cast<int>(st.current_count));
  }
  return least;
}

std::array<std::string, 5> DdsStateReceiver::typeNames() const {
  std::array<std::string, 5> out;
  for (int i = 0; i < kTopics; ++i) {
    char name[256] = {};
    if (dds_get_type_name(impl_->topics[i], name, sizeof(name)) >= 0) out[i] = name;
  }
  return out;
}

DdsStateReceiver::Result DdsStateReceiver::receive(double timeout_s, DdsStateSample& out) {
  const double deadline = stream::monotonicSeconds() + std::max(0.0, timeout_s);
  for (;;) {
    if (!impl_->ready.empty()) {
      out = std::move(impl_->ready.front());
      impl_->ready.pop_front();
      account(out);
      return Result::Sample;
    }
    const double left = deadline - stream::monotonicSeconds();
    if (left <= 0.0) {
      takeAll();  // whatever arrived meanwhile
      if (impl_->ready.empty()) return Result::Timeout;
      continue;
    }
    dds_waitset_wait(impl_->waitset.get(), nullptr, 0,
                     static_cast<dds_duration_t>(std::ceil(left * 1e9)));
    takeAll();
  }
}

void DdsStateReceiver::takeAll() {
  Impl& m = *impl_;
  void* samples[kTakeBatch];
  dds_sample_info_t infos[kTakeBatch];
  const double receipt = stream::monotonicSeconds();
  for (int topic = 0; topic < kTopics; ++topic) {
    for (;;) {
      samples[0] = nullptr;  // loaned by Cyclone
      const dds_return_t n = dds_take(m.readers[topic], samples, infos, kTakeBatch, kTakeBatch);
      if (n <= 0) break;
      for (int i = 0; i < n; ++i) {
        if (!infos[i].valid_data) continue;
        ++counts_.messages[static_cast<std::size_t>(topic)];
        // Every type starts with its header.
        const auto* header = static_cast<const std_msgs_msg_dds__Header_*>(samples[i]);
        const char* frame = frameOf(*header);
        if (std::strcmp(frame, kBaseFrame) != 0) {
          ++counts_.malformed;
          last_error_ = std::string(kNames[topic]) + ": frame_id '" + frame + "', expected '" +
                        kBaseFrame + "'";
          continue;
        }
        const std::int64_t stamp = stampNanoseconds(header->stamp);
        Impl::Pending& slot = m.pending[stamp];
        DdsStateSample& s = slot.sample;
        stream::StatePacket& p = s.packet;
        s.stamp_sec = header->stamp.sec;
        s.stamp_nanosec = header->stamp.nanosec;
        s.frame_ids[static_cast<std::size_t>(topic)] = frame;
        bool ok = true;
        switch (topic) {
          case 0: {
            const auto* x = static_cast<const geometry_msgs_msg_dds__PoseStamped_*>(samples[i]);
            p.position = {x->pose.position.x, x->pose.position.y, x->pose.position.z};
            p.quaternion = {x->pose.orientation.x, x->pose.orientation.y, x->pose.orientation.z,
                            x->pose.orientation.w};
            break;
          }
          case 1: {
            const auto* x = static_cast<const geometry_msgs_msg_dds__TwistStamped_*>(samples[i]);
            get3(p.velocity, x->twist.linear);
            get3(p.angular_velocity, x->twist.angular);
            break;
          }
          case 2: {
            const auto* x = static_cast<const geometry_msgs_msg_dds__AccelStamped_*>(samples[i]);
            get3(p.acceleration, x->accel.linear);
            get3(s.angular_acceleration, x->accel.angular);
            break;
          }
          case 3: {
            const auto* x = static_cast<const sensor_msgs_msg_dds__JointState_*>(samples[i]);
            if (x->name._length != 7 || x->position._length != 7 || x->velocity._length != 7 ||
                x->effort._length != 7) {
              ok = false;
              last_error_ = std::string(kJointStatesTopic) +
                            ": expected 7 names, positions, velocities and efforts";
              break;
            }
            for (std::size_t j = 0; j < 7; ++j) {
              const char* name = x->name._buffer[j] != nullptr ? x->name._buffer[j] : "";
              if (std::strcmp(name, kJointNames[j]) != 0) {
                ok = false;
                last_error_ = std::string(kJointStatesTopic) + ": joint " + std::to_string(j + 1) +
                              " named '" + name + "', expected '" + kJointNames[j] + "'";
                break;
              }
              s.joint_names[j] = name;
              p.q[j] = x->position._buffer[j];
              p.qd[j] = x->velocity._buffer[j];
              s.effort[j] = x->effort._buffer[j];
            }
            break;
          }
          default: {
            const auto* x = static_cast<const hapticon_msgs_msg_dds__DeviceState_*>(samples[i]);
            p.t = x->t;
            p.t_mono = x->t_mono;
            p.seq = x->seq;
            p.cycle = x->cycle;
            p.state = x->state;
            p.fault = x->fault;
            p.flags = x->flags;
            for (std::size_t j = 0; j < 7; ++j)
              p.qdd[j] = x->qdd[j];
            p.gripper_angle = x->gripper_angle;
            p.gripper_rate = x->gripper_rate;
            p.wrench_applied = {x->wrench_applied.force.x,  x->wrench_applied.force.y,
                                x->wrench_applied.force.z,  x->wrench_applied.torque.x,
                                x->wrench_applied.torque.y, x->wrench_applied.torque.z};
            if (x->valid != p.valid()) {
              ok = false;
              last_error_ = std::string(kStateTopic) + ": valid disagrees with flags bit 0";
            }
            break;
          }
        }
        if (!ok) {
          ++counts_.malformed;
          continue;
        }
        slot.parts |= static_cast<std::uint8_t>(1u << topic);
        if (slot.parts == kAllParts) {
          s.receipt_mono = receipt;
          m.ready.push_back(std::move(s));
          m.pending.erase(stamp);
          if (!m.have_complete || stamp > m.newest_complete) m.newest_complete = stamp;
          m.have_complete = true;
        }
      }
      dds_return_loan(m.readers[topic], samples, n);
      if (n < kTakeBatch) break;
    }
  }
  // Give up partial samples long older than the newest complete one, or beyond the bound.
  while (!m.pending.empty() &&
         ((m.have_complete && m.pending.begin()->first < m.newest_complete - kGiveUpNs) ||
          m.pending.size() > kMaxPending)) {
    m.pending.erase(m.pending.begin());
    ++counts_.incomplete;
  }
}

void DdsStateReceiver::account(const DdsStateSample& s) {
  // Sequence accounting of the samples handed out, in the order they completed, as
  // StreamReceiver's.
  const std::uint64_t seq = s.packet.seq;
  ++counts_.accepted;
  if (have_seq_) {
    if (seq > last_seq_) {
      counts_.lost += seq - last_seq_ - 1;
      last_seq_ = seq;
    } else if (seq == 0) {
      ++counts_.restarts;
      last_seq_ = 0;
    } else {
      ++counts_.late;
    }
  } else {
    have_seq_ = true;
    last_seq_ = seq;
  }
  if (s.packet.t_mono > 0.0) latencies_.push_back(s.receipt_mono - s.packet.t_mono);
}

}  // namespace hapticon::dds
