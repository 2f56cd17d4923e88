// SPDX-License-Identifier: MIT
#include "hapticon/core/engine/telemetry.hpp"

#include <thread>

namespace hapticon::core {

TelemetrySubscription::TelemetrySubscription(std::shared_ptr<TelemetryHub> hub, int slot)
    : hub_(std::move(hub)), slot_(slot), ring_(std::make_unique<TelemetryRing>()) {}

TelemetrySubscription::~TelemetrySubscription() {
  hub_->unsubscribe(slot_);
}

std::unique_ptr<TelemetrySubscription> TelemetryHub::subscribe() {
  std::lock_guard lock(control_mutex_);
  for (int i = 0; i < kMaxTelemetrySubscribers; ++i) {
    auto& slot = rings_[static_cast<std::size_t>(i)];
    if (slot.load() == nullptr) {
      std::unique_ptr<TelemetrySubscription> sub(new TelemetrySubscription(shared_from_this(), i));
      slot.store(sub->ring_.get());
      return sub;
    }
  }
  return nullptr;
}

void TelemetryHub::unsubscribe(int slot) {
  std::lock_guard lock(control_mutex_);
  rings_[static_cast<std::size_t>(slot)].store(nullptr);
  // The worker may still hold the old pointer inside publish(): wait until that publish ends.
  const std::uint64_t seq = publish_seq_.load();
  if (seq % 2 == 1) {
    while (publish_seq_.load() == seq)
      std::this_thread::yield();
  }
}

void TelemetryHub::publish(const TelemetrySample& s) noexcept {
  publish_seq_.fetch_add(1);  // odd: publishing
  for (auto& slot : rings_) {
    TelemetryRing* ring = slot.load();
    if (ring != nullptr) ring->tryPush(s);
  }
  publish_seq_.fetch_add(1);  // even: done
}

int TelemetryHub::subscribers() const {
  int n = 0;
  for (const auto& slot : rings_)
    n += slot.load() != nullptr ? 1 : 0;
  return n;
}

}  // namespace hapticon::core
