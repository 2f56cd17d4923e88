#include "hapticon/device/backends.hpp"

#include "hapticon/device/sim_device.hpp"

namespace hapticon::device {

void registerBuiltinBackends() {
  registerSimBackend();
}

}  // namespace hapticon::device
