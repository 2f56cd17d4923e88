// SPDX-License-Identifier: MIT
#pragma once
// Registers every backend this layer provides ("sim", "canopen", "replay") in core's backend
// registry, so that core::makeDeviceBackend(name, ...) finds them. Call once from a program's
// start-up (the CLI, the console, tests); calling again is harmless. Thread-safe.

namespace hapticon::device {

void registerBuiltinBackends();

}  // namespace hapticon::device
