// SPDX-License-Identifier: MIT
#include "hapticon/device/backends.hpp"

#include "hapticon/device/canopen/canopen_device.hpp"
#include "hapticon/device/replay/replay_device.hpp"
#include "hapticon/device/sim/sim_device.hpp"

namespace hapticon::device {

void registerBuiltinBackends() {
  registerSimBackend();
  registerCanopenBackend();
  registerReplayBackend();
}

}  // namespace hapticon::device
