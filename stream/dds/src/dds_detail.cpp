// SPDX-License-Identifier: MIT
#include "dds_detail.hpp"

#include <time.h>

#include <cmath>

namespace hapticon::dds::detail {

dds_return_t check(dds_return_t rc, const std::string& what) {
  if (rc < 0) throw DdsError("dds: " + what + " failed: " + retcodeText(rc));
  return rc;
}

QosPtr latestOnlyQos(int depth) {
  QosPtr q(dds_create_qos());
  dds_qset_reliability(q.get(), DDS_RELIABILITY_BEST_EFFORT, 0);
  dds_qset_durability(q.get(), DDS_DURABILITY_VOLATILE);
  dds_qset_history(q.get(), DDS_HISTORY_KEEP_LAST, depth);
  return q;
}

dds_entity_t createTopic(dds_entity_t participant, const dds_topic_descriptor_t* descriptor,
                         const char* name) {
  return check(dds_create_topic(participant, descriptor, name, nullptr, nullptr),
               std::string("creating topic ") + name + " (" + descriptor->m_typename + ")");
}

namespace {
double clockSeconds(clockid_t id) {
  timespec ts{};
  clock_gettime(id, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}
}  // namespace

double realtimeSeconds() {
  return clockSeconds(CLOCK_REALTIME);
}

double realtimeOffset() {
  // The offset read between two monotonic reads, from the tightest of three tries, so that a
  // preemption between the reads does not bias it.
  double best_gap = 1e9;
  double best = 0.0;
  for (int i = 0; i < 3; ++i) {
    const double m0 = clockSeconds(CLOCK_MONOTONIC);
    const double r = clockSeconds(CLOCK_REALTIME);
    const double m1 = clockSeconds(CLOCK_MONOTONIC);
    if (m1 - m0 < best_gap) {
      best_gap = m1 - m0;
      best = r - 0.5 * (m0 + m1);
    }
    if (best_gap < 5e-6) break;
  }
  return best;
}

builtin_interfaces_msg_dds__Time_ toStamp(double seconds) {
  builtin_interfaces_msg_dds__Time_ t{};
  if (!std::isfinite(seconds)) return t;
  const double whole = std::floor(seconds);
  auto ns = static_cast<std::int64_t>(std::llround((seconds - whole) * 1e9));
  auto sec = static_cast<std::int64_t>(whole);
  if (ns >= 1000000000LL) {
    ns -= 1000000000LL;
    ++sec;
  }
  t.sec = static_cast<std::int32_t>(sec);
  t.nanosec = static_cast<std::uint32_t>(ns);
  return t;
}

}  // namespace hapticon::dds::detail
