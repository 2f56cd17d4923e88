// SPDX-License-Identifier: MIT
#pragma once
// What the Calibration tab and the Device panel show about a calibration, computed without
// widgets (tested without a screen): the steps with what they do and their planned device time
// (from a core::CalibrationProgram planned for the shown settings), the result table in the
// console's units, the check's figures, and the calibration status of a description (from its
// "calibration" section).
//
// Threads: any (plain functions).

#include <QString>
#include <QStringList>
#include <string>
#include <vector>

#include "hapticon/core/calibration/calibration.hpp"
#include "hapticon/core/calibration/calibration_program.hpp"
#include "hapticon/core/model/device_model.hpp"

namespace hapticon::ui {

struct CalibrationStepInfo {
  QString id;              // "homing", "gravity", "friction", "check"
  QString title;           // "Homing"
  QString description;     // what it will do
  double planned_s = 0.0;  // planned device time of this step alone [s]; < 0: no plan
  QString error;           // why there is no plan
};
// The four steps for `settings` (each planned alone, on `model` at `rate_hz`).
std::vector<CalibrationStepInfo> calibrationSteps(const core::DeviceModel& model,
                                                  const core::CalibrationSettings& settings,
                                                  double rate_hz);
// Planned device time of the selected steps together [s]; < 0 with `error` set when none.
double plannedCalibrationTime(const core::DeviceModel& model,
                              const core::CalibrationSettings& settings, double rate_hz,
                              QString* error = nullptr);
// "1 min 23 s", "45 s".
QString formatDuration(double seconds);

struct CalibrationRow {
  QString group;      // "Encoder zeros", "Gravity", "Friction"
  QString parameter;  // "q3 zero offset", "c_arm", "q2 viscous"
  QString nominal;
  QString identified;
  QString sigma;  // "±3.1 arcsec", "±0.0012", "—"
  QString unit;
  double identified_value = 0.0;  // in `unit`
};
// The identified values beside the nominal ones: encoder offsets [deg, σ in arcsec], the
// gravity parameters the fit estimated and the mounting tilt [deg], friction per joint.
std::vector<CalibrationRow> calibrationRows(const core::DeviceModel& nominal,
                                            const core::CalibrationResult& result);
// The check's verdict and figures, one line each (empty when no check was done).
QStringList checkLines(const core::CheckResult& check);

// The Device panel's calibration status of a description: "not calibrated", or when, the steps,
// the nominal file and the last check recorded in its calibration section.
struct CalibrationStatus {
  bool calibrated = false;
  QString summary;  // one line
  QStringList details;
  bool has_check = false;
  bool check_passed = false;
};
CalibrationStatus calibrationStatus(const core::DeviceModel& model);
// The calibration section `provenance` (JSON text, non-empty) with the check's verdict recorded
// as "check": {passed, poses, force_rms_n, moment_rms_nm, time_utc} (time: now, UTC).
std::string withCheckRecorded(const std::string& provenance, const core::CheckResult& check);

}  // namespace hapticon::ui
