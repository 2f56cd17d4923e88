// SPDX-License-Identifier: MIT
#pragma once
// Runs a CalibrationProgram on a connected engine, on a control thread: widens the engine's joint
// margin to the program's box for the run, enables force, hands the program to the engine, waits
// for it to come back (finished or aborted), then turns force off and restores the limits.
//   stepped   the engine is not started: cycles run on the calling thread (a simulated device,
//             deterministic and as fast as the machine allows);
//   otherwise the engine's worker runs in real time (started here if it is not running).
// Throws std::runtime_error when force cannot be enabled or the program is refused (with the
// engine's reason); a program the engine aborted comes back with its reason (abortReason()).

#include <functional>
#include <memory>

#include "hapticon/core/calibration/calibration_program.hpp"
#include "hapticon/core/engine/engine.hpp"

namespace hapticon::core {

// progress(fraction, phase) is called on the calling thread, about ten times a second.
std::unique_ptr<CalibrationProgram> runCalibrationProgram(
    Engine& engine, std::unique_ptr<CalibrationProgram> program, bool stepped,
    const std::function<void(double, const char*)>& progress = {});

}  // namespace hapticon::core
