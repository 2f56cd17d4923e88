// SPDX-License-Identifier: MIT
#pragma once
// The identification of the calibration (docs/calibration.md), run off the real-time thread on
// what a CalibrationProgram recorded:
//   - encoder zeros: per joint and stop, the line q = a + b·f through the (contact force, angle)
//     samples of the push ramps, extrapolated to zero force (a: the stop's reading); the offset
//     is the mean of (a − limit) over both stops;
//   - gravity and springs: G(q) − τ_s(q) = Y(q; g) π (gravity_model.hpp) fitted to the holding
//     torques of the static poses; the mounting tilt (the direction of g) by Gauss-Newton on the
//     variable-projection residual, the linear parameters by least squares: the identifiable
//     (base) combinations from a rank-revealing QR, with standard deviations and the condition
//     number; the physical values by the smallest change from the nominal that reproduces them;
//     a fifth of the poses held out for validation;
//   - friction: per joint, (τ_forward − τ_back)/2 = f_v·v + f_c·sign(v) at three speeds.
// The encoder zeros and the gravity model are refined together (each uses the other), three
// rounds. Quality checks decide whether the result may be written (CalibrationResult::failures).

#include <string>
#include <vector>

#include "hapticon/core/calibration/calibration_program.hpp"
#include "hapticon/core/calibration/gravity_model.hpp"
#include "hapticon/core/model/device_model.hpp"

namespace hapticon::core {

struct OffsetResult {
  bool done = false;
  Vec7 offset = Vec7::Zero();          // reading − true angle, to add to the description's [rad]
  Vec7 offset_std = Vec7::Zero();      // [rad]
  Vec7 lower_reading = Vec7::Zero();   // the stops' readings after the correction [rad]
  Vec7 upper_reading = Vec7::Zero();
  Vec7 stiffness_lower = Vec7::Zero();  // fitted stop stiffness [N·m/rad]
  Vec7 stiffness_upper = Vec7::Zero();
  Vec7 range_error = Vec7::Zero();     // (upper − lower stop) − (upper − lower limit) [rad]
  std::array<int, kAllJoints> samples{};
};

struct BaseParameter {
  std::string name;  // e.g. "c_arm" or "s5.y + 0.42*s6.z"
  double value = 0.0;
  double std = 0.0;
};

struct GravityResult {
  bool done = false;
  Vec3 g = Vec3::Zero();          // identified gravity vector [m/s²], base frame
  double tilt_deg = 0.0;          // angle between g and the nominal g
  double tilt_std_deg = 0.0;
  GravityVec pi = GravityVec::Zero();      // physical parameters (min change from nominal)
  GravityVec pi_std = GravityVec::Zero();  // their standard deviations (0 where fixed)
  std::array<bool, kGravityParams> identifiable{};  // alone, not only in a combination
  std::array<bool, kGravityParams> estimated{};     // a column of the fit (springs: if present)
  std::vector<BaseParameter> base;
  double condition_number = 0.0;  // of the column-scaled base regressor
  int rank = 0;
  int poses_fit = 0;               // samples (pose, approach) used in the fit
  int poses_held_out = 0;
  Vec6 residual_rms = Vec6::Zero();  // fit residual per joint [N·m]
  Vec6 holdout_rms = Vec6::Zero();   // on the held-out samples [N·m]
  Vec6 torque_rms = Vec6::Zero();    // RMS of the measured holding torque (scale) [N·m]
  struct PoseResidual {
    int pose = 0;
    int approach = 0;
    bool held_out = false;
    Vec6 residual = Vec6::Zero();  // measured − model [N·m]
  };
  std::vector<PoseResidual> residuals;
};

struct FrictionResult {
  bool done = false;
  Vec7 viscous = Vec7::Zero();  // [N·m·s/rad]
  Vec7 coulomb = Vec7::Zero();  // [N·m]
  Vec7 residual = Vec7::Zero();  // RMS of the fit over the speed levels [N·m]
  std::array<Vec3, kAllJoints> speeds{};  // mean speed per level [rad/s]
};

struct CheckResult {
  bool done = false;
  bool passed = false;
  int poses = 0;
  double force_rms = 0.0;  // residual handle force |f| [N]
  double force_max = 0.0;
  double moment_rms = 0.0;  // residual handle moment |n| [N·m]
  Vec7 torque_rms = Vec7::Zero();  // residual joint torque [N·m]
  Vec7 torque_max = Vec7::Zero();
  Vec7 torque_tolerance = Vec7::Zero();
  bool stops_checked = false;
  Vec7 stop_error = Vec7::Zero();  // lower-stop reading − the calibration's [rad]
  double stop_tolerance = 0.0;     // [rad]
  std::vector<std::string> failures;
};

struct CalibrationResult {
  CalibrationSteps steps;
  double duration_s = 0.0;  // device time
  OffsetResult offsets;
  GravityResult gravity;
  FrictionResult friction;
  CheckResult check;
  DeviceModel calibrated;  // the nominal with the identified values
  std::vector<std::string> failures;  // quality checks that failed: nothing may be written
  bool ok() const { return failures.empty(); }
};

// Identifies everything the program recorded (it must be Done). `nominal` is the description
// the program ran on. The calibration section of `calibrated` is filled (calibrationJson).
CalibrationResult identifyCalibration(const DeviceModel& nominal, const CalibrationProgram& program);

// Evaluates a program's check records on the description it ran (which should be calibrated:
// its calibration section gives the lower stops' readings). Fills the check part only.
CheckResult evaluateCheck(const DeviceModel& model, const CalibrationProgram& program);

// Fits the stops of the program's push records: the contact force from `model` evaluated at the
// readings corrected by `delta` (the current estimate of the offsets), the line through the
// readings themselves, so the offsets returned are relative to the program's description.
OffsetResult fitStops(const DeviceModel& model, const CalibrationProgram& program,
                      const Vec7& delta);

}  // namespace hapticon::core
