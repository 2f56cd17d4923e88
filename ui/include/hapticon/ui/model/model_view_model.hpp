// SPDX-License-Identifier: MIT
#pragma once
// ModelViewModel: the logic behind the Model panel, free of widgets and of QObject so it is
// tested without a screen. It holds a device description and the seven joint angles the
// operator dialled in, and turns them into everything the panel shows: the handle pose, the
// delta's condition numbers and the points of the mechanism drawing. All physics is delegated
// to hapticon::core; this class only composes and formats its results.
//
// Threads: GUI thread only.

#include <array>
#include <string>

#include "hapticon/core/model/device_model.hpp"
#include "hapticon/core/model/kinematics.hpp"
#include "hapticon/core/model/types.hpp"

namespace hapticon::ui {

// Axis-aligned box in the base frame [m].
struct SceneBounds {
  core::Vec3 min = core::Vec3::Zero();
  core::Vec3 max = core::Vec3::Zero();
  bool has_points = false;
  void extend(const core::Vec3& point);
};

// The mechanism at one joint configuration, all points in the base frame [m].
// When `status` is not Ok, only the members flagged valid may be drawn: out of reach (the delta
// cannot close) leaves the base and the upper arms; Singular keeps everything valid.
struct MechanismPose {
  core::KinStatus status = core::KinStatus::Ok;
  std::string reason;  // empty when status is Ok; else what is wrong with the configuration

  std::array<core::Vec3, 3> shoulder{};  // A_i on the base circle; always valid
  bool elbows_valid = false;
  std::array<core::Vec3, 3> elbow{};  // E_i (DeltaState::elbow columns)

  bool delta_valid = false;                  // platform, forearms and wrist valid (status Ok)
  std::array<core::Vec3, 3> attach{};        // C_i = p + r u_i, forearm ends on the platform
  core::Vec3 platform = core::Vec3::Zero();  // p, centre of the platform (joint 4)
  core::Vec3 joint5 = core::Vec3::Zero();    // origin of joint 5
  core::Vec3 joint6 = core::Vec3::Zero();    // origin of joint 6
  core::Vec3 handle = core::Vec3::Zero();    // handle point (core::handleForward)
  core::Mat3 handle_rotation = core::Mat3::Identity();  // handle orientation, base frame
  core::Vec3 euler_zyx = core::Vec3::Zero();  // (z, y, x) Euler angles of handle_rotation [rad]

  double cond_jd = 0.0;     // condition number of J_d
  double cond_jx = 0.0;     // condition number of J_x
  double min_jtheta = 0.0;  // normalised min |J_theta,ii| in [0, 1]
  double gripper = 0.0;     // joint 7 [rad]
};

// z-y-x Euler angles (a, b, c) [rad] with R = Rz(a) Ry(b) Rx(c); b in [-pi/2, pi/2]. At gimbal
// lock (|b| = pi/2) c is set to 0 and a carries the whole rotation about the locked axis.
core::Vec3 eulerZyx(const core::Mat3& rotation);

// Computes the mechanism at joint angles q [rad] (joints 1-7) using hapticon::core only.
MechanismPose computeMechanismPose(const core::DeviceModel& model, const core::Vec7& q);

// Box around the base circle and every valid pose of the delta on a 5-point grid per delta joint
// over its limits (wrist and gripper at home). It fixes the drawing scale, so the drawing does
// not jump while the delta joints move; see ModelViewModel::sceneBounds().
SceneBounds mechanismSceneBounds(const core::DeviceModel& model);
// Extends `bounds` by every drawable point of `pose`.
void extendByPose(SceneBounds& bounds, const MechanismPose& pose);

// Human-readable name of joint i in 0..6 ("Shoulder 1", ..., "Gripper").
std::string jointName(int i);

class ModelViewModel {
 public:
  explicit ModelViewModel(core::DeviceModel model = core::DeviceModel{});

  // Replaces the device; joints go back to home (0, clamped into the new limits).
  void setModel(core::DeviceModel model);
  const core::DeviceModel& model() const { return model_; }

  // Joint i in 0..6, angle [rad], clamped into the joint limits. Returns the value kept.
  double setJoint(int i, double angle);
  // Same in degrees, as the sliders speak.
  double setJointDegrees(int i, double degrees);
  double jointDegrees(int i) const;
  const core::Vec7& joints() const { return q_; }
  // Sets all joints at once (each clamped).
  void setJoints(const core::Vec7& q);
  // Joints to home (0 clamped into the limits).
  void home();

  // Joint limits of joint i in degrees.
  double lowerDegrees(int i) const;
  double upperDegrees(int i) const;

  // The mechanism at the current joints (recomputed by every setter).
  const MechanismPose& pose() const { return pose_; }
  // mechanismSceneBounds() of the device extended by the current pose: the scale only changes
  // when the wrist swings the handle outside the delta's reach box.
  const SceneBounds& sceneBounds() const { return bounds_; }

 private:
  void update();

  core::DeviceModel model_;
  core::Vec7 q_ = core::Vec7::Zero();
  MechanismPose pose_;
  SceneBounds delta_bounds_;
  SceneBounds bounds_;
};

double toDegrees(double radians);
double toRadians(double degrees);

}  // namespace hapticon::ui
