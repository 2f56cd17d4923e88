// SPDX-License-Identifier: MIT
#include "hapticon/dds/dds_command.hpp"

#include <cmath>
#include <cstdio>
#include <utility>

#include "dds_detail.hpp"
#include "hapticon/dds/topics.hpp"
#include "hapticon/stream/state_packet.hpp"

namespace hapticon::dds {

using namespace detail;

namespace {

constexpr double kRateWindow = 0.25;  // [s]
constexpr int kTakeBatch = 16;
// The reader keeps the last 16 samples, so that the receiver sees (and counts) every command that
// arrived while it was waking up; the engine still renders only the newest.
constexpr int kReaderDepth = 16;

std::string guidText(const dds_guid_t& g) {
  std::string out;
  out.reserve(2 * sizeof(g.v) + 3);
  char hex[3];
  for (std::size_t i = 0; i < sizeof(g.v); ++i) {
    std::snprintf(hex, sizeof(hex), "%02x", static_cast<unsigned>(g.v[i]));
    out += hex;
    if (i == 3 || i == 7 || i == 11) out += ':';
  }
  return out;
}

}  // namespace

struct DdsCommandReceiver::Impl {
  OwnedEntity participant;
  dds_entity_t reader = 0;
  OwnedEntity waitset;
  dds_entity_t condition = 0;
};

DdsCommandReceiver::DdsCommandReceiver(std::shared_ptr<DdsDomain> domain, Sink sink,
                                       DdsCommandOptions options)
    : domain_(std::move(domain)), sink_(std::move(sink)), options_(options) {
  if (!domain_) throw std::invalid_argument("dds command receiver: expected a domain");
  impl_ = std::make_unique<Impl>();
  impl_->participant = OwnedEntity(domain_->createParticipant());
  const dds_entity_t p = impl_->participant.get();
  const dds_entity_t topic =
      createTopic(p, &geometry_msgs_msg_dds__WrenchStamped__desc, kWrenchCommandTopic);
  const QosPtr qos = latestOnlyQos(kReaderDepth);
  impl_->reader = check(dds_create_reader(p, topic, qos.get(), nullptr),
                        std::string("creating the reader of ") + kWrenchCommandTopic);
  impl_->waitset = OwnedEntity(check(dds_create_waitset(p), "creating a waitset"));
  impl_->condition =
      check(dds_create_readcondition(impl_->reader, DDS_ANY_STATE), "creating a read condition");
  check(dds_waitset_attach(impl_->waitset.get(), impl_->condition, 0), "attaching a condition");
}

DdsCommandReceiver::DdsCommandReceiver(Sink sink, DdsCommandOptions options)
    : sink_(std::move(sink)), options_(options) {}

DdsCommandReceiver::~DdsCommandReceiver() {
  stop();
  if (impl_) {
    // The waitset first (it references the condition), then the participant and its children.
    impl_->waitset.reset();
    impl_->participant.reset();
  }
}

void DdsCommandReceiver::start() {
  if (thread_.joinable() || !impl_) return;
  stop_.store(false);
  running_.store(true);
  thread_ = std::thread([this] { threadMain(); });
}

void DdsCommandReceiver::stop() {
  stop_.store(true);
  if (impl_ && impl_->waitset.get() > 0) dds_waitset_set_trigger(impl_->waitset.get(), true);
  if (thread_.joinable()) thread_.join();
  if (impl_ && impl_->waitset.get() > 0) dds_waitset_set_trigger(impl_->waitset.get(), false);
  running_.store(false);
}

int DdsCommandReceiver::matchedWriters() const {
  if (!impl_) return 0;
  dds_subscription_matched_status_t st{};
  if (dds_get_subscription_matched_status(impl_->reader, &st) < 0) return 0;
  return static_cast<int>(st.current_count);
}

std::string DdsCommandReceiver::writerName(std::uint64_t handle) const {
  if (impl_) {
    dds_builtintopic_endpoint_t* e = dds_get_matched_publication_data(impl_->reader, handle);
    if (e != nullptr) {
      std::string name = "writer " + guidText(e->key);
      dds_builtintopic_free_endpoint(e);
      return name;
    }
  }
  return "writer " + std::to_string(handle);
}

void DdsCommandReceiver::threadMain() {
  void* samples[kTakeBatch] = {};
  dds_sample_info_t infos[kTakeBatch];
  while (!stop_.load(std::memory_order_relaxed)) {
    const dds_return_t woke = dds_waitset_wait(impl_->waitset.get(), nullptr, 0, DDS_MSECS(50));
    if (woke <= 0 || stop_.load(std::memory_order_relaxed)) continue;
    for (;;) {
      samples[0] = nullptr;  // loaned by Cyclone
      const dds_return_t n = dds_take(impl_->reader, samples, infos, kTakeBatch, kTakeBatch);
      if (n <= 0) break;
      const double now_mono = stream::monotonicSeconds();
      const double now_real = realtimeSeconds();
      for (int i = 0; i < n; ++i) {
        if (!infos[i].valid_data) continue;  // a writer's disposal or unregistration
        const auto* m = static_cast<const geometry_msgs_msg_dds__WrenchStamped_*>(samples[i]);
        WrenchCommandSample s;
        s.sec = m->header.stamp.sec;
        s.nanosec = m->header.stamp.nanosec;
        s.frame_id = m->header.frame_id != nullptr ? m->header.frame_id : "";
        s.wrench = {m->wrench.force.x,  m->wrench.force.y,  m->wrench.force.z,
                    m->wrench.torque.x, m->wrench.torque.y, m->wrench.torque.z};
        const std::uint64_t writer = infos[i].publication_handle;
        bool known = false;
        {
          std::lock_guard lock(mutex_);
          known = client_.present && owner_writer_ == writer;
        }
        process(s, writer, now_mono, now_real, known ? std::string() : writerName(writer));
      }
      dds_return_loan(impl_->reader, samples, n);
      if (n < kTakeBatch) break;
    }
  }
}

bool DdsCommandReceiver::process(const WrenchCommandSample& sample, std::uint64_t writer,
                                 double now_mono, double now_real, const std::string& writer_name) {
  const auto bad = [this](const char* detail) {
    ++counts_.malformed[static_cast<std::size_t>(stream::DecodeError::BadValue)];
    last_error_ = {stream::DecodeError::BadValue, detail};
    return false;
  };
  core::ExternalWrenchCommand cmd;
  const std::int64_t stamp_ns =
      static_cast<std::int64_t>(sample.sec) * 1000000000LL + std::int64_t(sample.nanosec);
  const double stamp_s = static_cast<double>(sample.sec) + 1e-9 * double(sample.nanosec);
  {
    std::lock_guard lock(mutex_);
    ++counts_.datagrams;
    for (double v : sample.wrench) {
      if (!std::isfinite(v)) return bad("wrench: a component is not finite");
    }
    if (sample.nanosec >= 1000000000U) {
      return bad("header.stamp.nanosec: expected below 1000000000");
    }
    if (sample.sec < 0 || stamp_ns == 0) {
      return bad(
          "header.stamp: expected the send time (ROS time, positive), got zero or "
          "negative");
    }
    if (!(sample.frame_id.empty() || sample.frame_id == kBaseFrame)) {
      return bad("header.frame_id: expected \"hapticon_base\" or empty");
    }
    // One writer at a time.
    const bool owner_silent =
        client_.present && now_mono - client_.last_receipt > options_.sender_silence_s;
    if (!client_.present || (owner_silent && writer != owner_writer_)) {
      client_ = stream::CommandClient{};
      client_.present = true;
      client_.sender = static_cast<std::uint32_t>(++counts_.senders);
      client_.address = writer_name.empty() ? "writer " + std::to_string(writer) : writer_name;
      client_.last_receipt = now_mono;
      owner_writer_ = writer;
      have_stamp_ = false;
      rate_window_start_ = now_mono;
      rate_window_count_ = 0;
    } else if (writer != owner_writer_) {
      ++counts_.other_sender;
      return false;
    }
    if (have_stamp_ && stamp_ns == last_stamp_ns_) {
      ++counts_.duplicate;
      return false;
    }
    if (have_stamp_ && stamp_ns < last_stamp_ns_) {
      ++counts_.out_of_order;
      return false;
    }
    // The stamp counts as seen even when the command is stale, so a late copy stays dropped.
    have_stamp_ = true;
    last_stamp_ns_ = stamp_ns;
    client_.last_seq = static_cast<std::uint64_t>(stamp_ns);
    client_.last_receipt = now_mono;
    if (options_.check_stale && options_.stale_s > 0.0 && now_real - stamp_s > options_.stale_s) {
      ++counts_.stale;
      return false;
    }
    ++counts_.accepted;
    ++client_.accepted;
    ++rate_window_count_;
    if (now_mono - rate_window_start_ >= kRateWindow) {
      client_.rate_hz = static_cast<double>(rate_window_count_) / (now_mono - rate_window_start_);
      rate_window_start_ = now_mono;
      rate_window_count_ = 0;
    }
    cmd.sender = client_.sender;
  }
  cmd.seq = static_cast<std::uint64_t>(stamp_ns);
  cmd.t_send = stamp_s - (now_real - now_mono);
  cmd.t_receive = now_mono;
  for (int i = 0; i < 6; ++i)
    cmd.wrench(i) = sample.wrench[static_cast<std::size_t>(i)];
  cmd.gripper_force = 0.0;
  if (sink_) sink_(cmd);
  return true;
}

stream::CommandReceiverStatus DdsCommandReceiver::status() const {
  stream::CommandReceiverStatus s;
  s.endpoint =
      domain_ ? "dds:" + std::to_string(domain_->id()) + "/" + kWrenchCommandTopic : std::string();
  s.running = running_.load();
  const double now = stream::monotonicSeconds();
  std::lock_guard lock(mutex_);
  s.counts = counts_;
  s.client = client_;
  if (s.client.present) s.client.age = now - s.client.last_receipt;
  s.last_error = last_error_;
  return s;
}

struct DdsWrenchSender::Impl {
  OwnedEntity participant;
  dds_entity_t writer = 0;
};

DdsWrenchSender::DdsWrenchSender(std::shared_ptr<DdsDomain> domain, bool reliable)
    : domain_(std::move(domain)), impl_(std::make_unique<Impl>()) {
  if (!domain_) throw std::invalid_argument("dds wrench sender: expected a domain");
  impl_->participant = OwnedEntity(domain_->createParticipant());
  const dds_entity_t p = impl_->participant.get();
  const dds_entity_t topic =
      createTopic(p, &geometry_msgs_msg_dds__WrenchStamped__desc, kWrenchCommandTopic);
  const QosPtr qos = latestOnlyQos();
  if (reliable) dds_qset_reliability(qos.get(), DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
  impl_->writer = check(dds_create_writer(p, topic, qos.get(), nullptr),
                        std::string("creating the writer of ") + kWrenchCommandTopic);
}

DdsWrenchSender::~DdsWrenchSender() = default;

std::int32_t DdsWrenchSender::send(const std::array<double, 6>& w, std::int32_t sec,
                                   std::uint32_t nanosec, const char* frame_id) {
  geometry_msgs_msg_dds__WrenchStamped_ m{};
  m.header.stamp.sec = sec;
  m.header.stamp.nanosec = nanosec;
  m.header.frame_id = const_cast<char*>(frame_id != nullptr ? frame_id : kBaseFrame);
  m.wrench.force = {w[0], w[1], w[2]};
  m.wrench.torque = {w[3], w[4], w[5]};
  return dds_write(impl_->writer, &m);
}

std::int32_t DdsWrenchSender::sendNow(const std::array<double, 6>& w, double* stamp_out) {
  const double now = realtimeSeconds();
  const builtin_interfaces_msg_dds__Time_ t = toStamp(now);
  if (stamp_out != nullptr) *stamp_out = now;
  return send(w, t.sec, t.nanosec);
}

int DdsWrenchSender::matchedReaders() const {
  dds_publication_matched_status_t st{};
  if (dds_get_publication_matched_status(impl_->writer, &st) < 0) return 0;
  return static_cast<int>(st.current_count);
}

}  // namespace hapticon::dds
