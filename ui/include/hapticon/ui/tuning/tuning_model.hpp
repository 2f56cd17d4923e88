// SPDX-License-Identifier: MIT
#pragma once
// The Tuning panel's logic without widgets (docs/console.md, "Tuning"):
//   - the slider mapping of a parameter (logarithmic over [min, max] when the parameter says so
//     and min > 0, else linear), and the validation of a typed value;
//   - the live score of an estimator slot over a window of the TelemetryHistory, through
//     core::scoreEstimatorWindow (the ui holds no statistics of its own);
//   - the auto-tune input: the history's measured positions and torques as core::EstimatorInput.
//
// Threads: GUI thread only (plain functions and data).

#include <QString>
#include <vector>

#include "hapticon/core/estimation/estimator.hpp"
#include "hapticon/core/estimation/estimator_window_score.hpp"
#include "hapticon/ui/session/telemetry_history.hpp"

namespace hapticon::ui {

inline constexpr int kTuningSliderSteps = 1000;  // slider positions 0..kTuningSliderSteps

// True when the parameter is an on/off switch (unit "0/1").
bool isSwitchParameter(const core::ParameterInfo& p);
// True when the parameter's slider is logarithmic (log_scale and 0 < min < max).
bool usesLogSlider(const core::ParameterInfo& p);
// Slider position of a value (clamped to the range), and the value of a position.
int sliderPosition(const core::ParameterInfo& p, double value, int steps = kTuningSliderSteps);
double sliderValue(const core::ParameterInfo& p, int position, int steps = kTuningSliderSteps);

// Parses a typed value ("4.2e-4", "0.001"; C locale, surrounding blanks allowed). On failure
// returns false and sets `error` to what was wrong and what is expected.
bool parseParameterValue(const core::ParameterInfo& p, const QString& text, double& value,
                         QString& error);
// A value as shown and typed: 4 significant digits, scientific when small or large.
QString formatParameterValue(double value);

// Live score of one estimator slot (-1 primary) over the samples with t1 - window <= t <= t1
// (t1 the newest) for the given 0-based joints; truth used when the history has it. Degrees
// are not involved: the score is in SI units (rad, rad/s, rad/s²).
core::WindowScore scoreSlot(const TelemetryHistory& history, int slot,
                            const std::vector<int>& joints, double window_s, double rate_hz,
                            const core::WindowScoreOptions& options = {});

// The estimator input of the last `seconds` of the history: t, measured q, and the torque the
// estimator saw in that cycle (the torque written in the previous one; zero for the first).
std::vector<core::EstimatorInput> autotuneInput(const TelemetryHistory& history, double seconds);

}  // namespace hapticon::ui
