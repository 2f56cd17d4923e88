// SPDX-License-Identifier: MIT
#pragma once
// DeviceLifecycle: the one state machine every device backend runs under (ros2_control style).
//
//   disconnected --connect--> connecting --(configure ok)--> configured
//                               \--(configure failed)--> disconnected
//   configured --enable (activate)--> enabled      enabled --disable (deactivate)--> configured
//   enabled --fault(reason)--> fault               fault --reset--> enabled
//   fault --disable (deactivate)--> configured     any state --disconnect--> disconnected
//
// Invalid transitions are refused with a reason and change nothing. read() is allowed in
// configured, enabled and fault (the engine keeps watching the device while faulted); write() is
// allowed only in enabled; in fault it refuses so that no torque but zero reaches the motors
// (the engine writes zero through writeZero()).
//
// Threads: the transition methods and read()/write() are called by one thread at a time (the
// engine's worker while it runs, else the control thread). state() and lastError() may be read
// from any thread (atomics; lastError() points to a string literal).

#include <atomic>
#include <memory>
#include <string_view>

#include "hapticon/core/engine/device_io.hpp"

namespace hapticon::core {

enum class DeviceState : std::uint8_t { Disconnected, Connecting, Configured, Enabled, Fault };
std::string_view toString(DeviceState s);

class DeviceLifecycle {
 public:
  explicit DeviceLifecycle(std::unique_ptr<DeviceIo> backend);
  ~DeviceLifecycle();  // disconnects
  DeviceLifecycle(const DeviceLifecycle&) = delete;
  DeviceLifecycle& operator=(const DeviceLifecycle&) = delete;

  DeviceState state() const { return state_.load(std::memory_order_acquire); }
  // Reason of the last refused transition or failed backend call (a string literal).
  const char* lastError() const { return last_error_.load(std::memory_order_acquire); }
  DeviceIo& backend() { return *backend_; }
  const DeviceIo& backend() const { return *backend_; }

  IoResult connect();     // disconnected -> connecting -> configured (backend configure)
  IoResult enable();      // configured -> enabled (backend activate)
  IoResult disable();     // enabled | fault -> configured (backend deactivate)
  IoResult fault();       // enabled -> fault (drives stay powered, torque commanded zero)
  IoResult reset();       // fault -> enabled
  IoResult disconnect();  // any -> disconnected (deactivate if active, then shutdown)

  // Real-time path.
  IoResult read(DeviceSample& sample);
  IoResult write(const Vec7& tau);  // enabled only
  IoResult writeZero();             // enabled or fault: commands zero torque

 private:
  IoResult refuse(const char* reason);
  void setState(DeviceState s) { state_.store(s, std::memory_order_release); }

  std::unique_ptr<DeviceIo> backend_;
  std::atomic<DeviceState> state_{DeviceState::Disconnected};
  std::atomic<const char*> last_error_{""};
};

}  // namespace hapticon::core
