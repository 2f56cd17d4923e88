// SPDX-License-Identifier: MIT
#pragma once
// The connection the console's command and stream tests use: the simulated device at 1 kHz in
// stepped mode (the test runs the cycles), held still by the static scenario's controller.

#include <cstdint>
#include <string>

#include "hapticon/ui/session/engine_controller.hpp"

namespace hapticon::test {

inline ui::ConnectionSettings steppedStaticSim(std::uint64_t seed = 3) {
  ui::ConnectionSettings s;
  s.backend = "sim";
  s.config.rate_hz = 1000.0;
  s.config.seed = seed;
  s.config.options.insert_or_assign("scenario", std::string("static"));
  s.config.options.insert_or_assign("scenario_controller", std::string("1"));
  s.mode = ui::EngineMode::Stepped;
  s.try_realtime = false;
  return s;
}

}  // namespace hapticon::test
