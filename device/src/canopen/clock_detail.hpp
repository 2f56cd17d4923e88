// SPDX-License-Identifier: MIT
#pragma once
// The clocks of the CANopen master (canopen_device*.cpp) and the drive emulator
// (drive_emulator*.cpp), in seconds. No allocation, no lock: usable on the real-time path.
//
// Threads: any.

#include <time.h>

namespace hapticon::device::detail {

// CLOCK_MONOTONIC [s].
inline double monotonic() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// CPU time of the calling thread [s].
inline double threadCpu() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

}  // namespace hapticon::device::detail
