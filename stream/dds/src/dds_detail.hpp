// SPDX-License-Identifier: MIT
#pragma once
// Private helpers of hapticon::dds: entities that delete themselves, the QoS of the topics
// (topics.hpp), topic creation, and the clocks of a header stamp.

#include <dds/dds.h>

#include <cstdint>
#include <memory>
#include <string>

#include "hapticon/dds/dds_domain.hpp"
#include "hapticon_ros2.h"

namespace hapticon::dds::detail {

// Deletes its Cyclone entity (and the entity's children) when it goes.
class OwnedEntity {
 public:
  OwnedEntity() = default;
  explicit OwnedEntity(dds_entity_t e) : e_(e) {}
  ~OwnedEntity() { reset(); }
  OwnedEntity(const OwnedEntity&) = delete;
  OwnedEntity& operator=(const OwnedEntity&) = delete;
  OwnedEntity(OwnedEntity&& o) noexcept : e_(o.e_) { o.e_ = 0; }
  OwnedEntity& operator=(OwnedEntity&& o) noexcept {
    if (this != &o) {
      reset();
      e_ = o.e_;
      o.e_ = 0;
    }
    return *this;
  }
  void reset() {
    if (e_ > 0) dds_delete(e_);
    e_ = 0;
  }
  dds_entity_t get() const { return e_; }

 private:
  dds_entity_t e_ = 0;
};

// Throws DdsError("dds: <what> failed: <reason>") for a negative return code; returns rc.
dds_return_t check(dds_return_t rc, const std::string& what);

struct QosDeleter {
  void operator()(dds_qos_t* q) const { dds_delete_qos(q); }
};
using QosPtr = std::unique_ptr<dds_qos_t, QosDeleter>;

// Best effort, volatile, keep last `depth` (1: the state topics, the command reader).
QosPtr latestOnlyQos(int depth = 1);

// The topic `name` of `descriptor` in `participant` (throws DdsError).
dds_entity_t createTopic(dds_entity_t participant, const dds_topic_descriptor_t* descriptor,
                         const char* name);

// CLOCK_REALTIME [s].
double realtimeSeconds();
// CLOCK_REALTIME minus CLOCK_MONOTONIC now [s]: what turns a monotonic time into system time.
double realtimeOffset();

// A time in seconds [s] as a builtin_interfaces/Time (sec rounded down, nanosec in [0, 1e9)).
builtin_interfaces_msg_dds__Time_ toStamp(double seconds);
// A stamp in nanoseconds.
inline std::int64_t stampNanoseconds(const builtin_interfaces_msg_dds__Time_& t) {
  return static_cast<std::int64_t>(t.sec) * 1000000000LL + static_cast<std::int64_t>(t.nanosec);
}

}  // namespace hapticon::dds::detail
