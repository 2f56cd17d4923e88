// SPDX-License-Identifier: MIT
#include "hapticon/core/engine/device_lifecycle.hpp"

#include <stdexcept>
#include <utility>

namespace hapticon::core {

std::string_view toString(DeviceState s) {
  switch (s) {
    case DeviceState::Disconnected:
      return "disconnected";
    case DeviceState::Connecting:
      return "connecting";
    case DeviceState::Configured:
      return "configured";
    case DeviceState::Enabled:
      return "enabled";
    case DeviceState::Fault:
      return "fault";
  }
  return "unknown";
}

DeviceLifecycle::DeviceLifecycle(std::unique_ptr<DeviceIo> backend) : backend_(std::move(backend)) {
  if (!backend_)
    throw std::invalid_argument("DeviceLifecycle: expected a device backend, got null");
}

DeviceLifecycle::~DeviceLifecycle() {
  disconnect();
}

IoResult DeviceLifecycle::refuse(const char* reason) {
  last_error_.store(reason, std::memory_order_release);
  return {IoStatus::NotReady, reason};
}

IoResult DeviceLifecycle::connect() {
  if (state() != DeviceState::Disconnected) return refuse("connect: device is already connected");
  setState(DeviceState::Connecting);
  const IoResult r = backend_->configure();
  if (!r.ok()) {
    last_error_.store(r.reason, std::memory_order_release);
    setState(DeviceState::Disconnected);
    return r;
  }
  setState(DeviceState::Configured);
  return r;
}

IoResult DeviceLifecycle::enable() {
  if (state() != DeviceState::Configured) {
    return refuse(state() == DeviceState::Fault ? "enable: device is in fault (reset it first)"
                                                : "enable: device is not in the configured state");
  }
  const IoResult r = backend_->activate();
  if (!r.ok()) {
    last_error_.store(r.reason, std::memory_order_release);
    return r;
  }
  setState(DeviceState::Enabled);
  return r;
}

IoResult DeviceLifecycle::disable() {
  const DeviceState s = state();
  if (s != DeviceState::Enabled && s != DeviceState::Fault) {
    return refuse("disable: device is not enabled");
  }
  backend_->write(Vec7::Zero());
  const IoResult r = backend_->deactivate();
  if (!r.ok()) last_error_.store(r.reason, std::memory_order_release);
  // The drives are considered off even when the backend complained: nothing more is written.
  setState(DeviceState::Configured);
  return r;
}

IoResult DeviceLifecycle::fault() {
  if (state() != DeviceState::Enabled) return refuse("fault: device is not enabled");
  setState(DeviceState::Fault);
  return IoResult::success();
}

IoResult DeviceLifecycle::reset() {
  if (state() != DeviceState::Fault) return refuse("reset: device is not in fault");
  const IoResult r = backend_->recover();
  if (!r.ok()) {
    last_error_.store(r.reason, std::memory_order_release);
    return r;
  }
  setState(DeviceState::Enabled);
  return IoResult::success();
}

IoResult DeviceLifecycle::disconnect() {
  const DeviceState s = state();
  if (s == DeviceState::Disconnected) return IoResult::success();
  if (s == DeviceState::Enabled || s == DeviceState::Fault) {
    backend_->write(Vec7::Zero());
    backend_->deactivate();
  }
  const IoResult r = backend_->shutdown();
  if (!r.ok()) last_error_.store(r.reason, std::memory_order_release);
  setState(DeviceState::Disconnected);
  return r;
}

IoResult DeviceLifecycle::read(DeviceSample& sample) {
  const DeviceState s = state();
  if (s != DeviceState::Configured && s != DeviceState::Enabled && s != DeviceState::Fault) {
    return {IoStatus::NotReady, "read: device is not connected"};
  }
  return backend_->read(sample);
}

IoResult DeviceLifecycle::write(const Vec7& tau) {
  if (state() != DeviceState::Enabled) return {IoStatus::NotReady, "write: device is not enabled"};
  return backend_->write(tau);
}

IoResult DeviceLifecycle::writeZero() {
  const DeviceState s = state();
  if (s != DeviceState::Enabled && s != DeviceState::Fault) {
    return {IoStatus::NotReady, "write: device is not enabled"};
  }
  return backend_->write(Vec7::Zero());
}

}  // namespace hapticon::core
