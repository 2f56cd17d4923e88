// SPDX-License-Identifier: MIT
#include "hapticon/ui/can/can_link.hpp"

#include "hapticon/ui/session/engine_controller.hpp"

namespace hapticon::ui {

namespace {
constexpr const char* kLinkName = "canopenLink";
constexpr int kTickMs = 50;           // 20 Hz frame drain
constexpr int kStatusEveryTicks = 4;  // 5 Hz status
}  // namespace

CanopenLink::CanopenLink(EngineController& controller, QObject* parent)
    : QObject(parent), controller_(controller) {
  setObjectName(QString::fromLatin1(kLinkName));
  batch_.reserve(device::CanopenDevice::FrameRing::capacity());
  timer_.setInterval(kTickMs);
  connect(&timer_, &QTimer::timeout, this, [this] { poll(++ticks_ % kStatusEveryTicks == 0); });
  connect(&controller_, &EngineController::engineChanged, this, &CanopenLink::onEngineChanged);
  onEngineChanged();
}

device::CanopenDevice* CanopenLink::device() const {
  if (controller_.engine() == nullptr) return nullptr;
  return dynamic_cast<device::CanopenDevice*>(controller_.backend());
}

std::uint64_t CanopenLink::framesDropped() const {
  device::CanopenDevice* dev = device();
  return dev != nullptr ? dev->frameLog().dropped() : dropped_at_disconnect_;
}

void CanopenLink::onEngineChanged() {
  device::CanopenDevice* dev = device();
  const bool now_active = dev != nullptr;
  if (now_active) {
    bus_names_.clear();
    endpoints_.clear();
    for (const device::BusMapping& b : dev->mapping().buses)
      bus_names_.push_back(b.interface_name);
    device::CanopenStatus s;
    if (dev->pollStatus(s)) {
      status_ = s;
      has_status_ = true;
    }
    for (int i = 0; i < status_.bus_count; ++i)
      endpoints_.emplace_back(status_.buses[std::size_t(i)].interface_name.data());
    frames_received_ = 0;
    dropped_at_disconnect_ = 0;
    ticks_ = 0;
    poll(false);
    timer_.start();
  } else {
    timer_.stop();
    status_.configured = false;
    status_.enabled = false;
    status_.enabling = false;
  }
  if (now_active != was_active_) {
    was_active_ = now_active;
    emit activeChanged(now_active);
  }
  emit statusUpdated();
}

void CanopenLink::poll(bool with_status) {
  device::CanopenDevice* dev = device();
  if (dev == nullptr) return;
  device::CanopenDevice::FrameRing& ring = dev->frameLog();
  batch_.clear();
  device::TimedFrame f;
  while (batch_.size() < batch_.capacity() && ring.tryPop(f))
    batch_.push_back(f);
  dropped_at_disconnect_ = ring.dropped();
  if (!batch_.empty()) {
    frames_received_ += batch_.size();
    emit framesArrived(batch_);
  }
  if (with_status) {
    device::CanopenStatus s;
    if (dev->pollStatus(s)) {
      status_ = s;
      has_status_ = true;
      if (endpoints_.empty()) {
        for (int i = 0; i < status_.bus_count; ++i)
          endpoints_.emplace_back(status_.buses[std::size_t(i)].interface_name.data());
      }
      emit statusUpdated();
    }
  }
}

CanopenLink& canopenLink(EngineController& controller) {
  auto* link = controller.findChild<CanopenLink*>(QString::fromLatin1(kLinkName),
                                                  Qt::FindDirectChildrenOnly);
  if (link == nullptr) link = new CanopenLink(controller, &controller);
  return *link;
}

}  // namespace hapticon::ui
