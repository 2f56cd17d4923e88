// SPDX-License-Identifier: MIT
#include "hapticon/ui/model/model_view_model.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

namespace hapticon::ui {

using core::KinStatus;
using core::Mat3;
using core::Vec3;
using core::Vec7;

double toDegrees(double radians) {
  return radians * 180.0 / core::kPi;
}
double toRadians(double degrees) {
  return degrees * core::kPi / 180.0;
}

void SceneBounds::extend(const Vec3& point) {
  if (!has_points) {
    min = point;
    max = point;
    has_points = true;
    return;
  }
  min = min.cwiseMin(point);
  max = max.cwiseMax(point);
}

Vec3 eulerZyx(const Mat3& r) {
  // R = Rz(a) Ry(b) Rx(c): r20 = -sin b, r10/r00 = tan a, r21/r22 = tan c.
  const double sb = std::clamp(-r(2, 0), -1.0, 1.0);
  const double b = std::asin(sb);
  if (std::abs(sb) > 1.0 - 1e-12) {
    // Gimbal lock: only a - c (b = +pi/2) or a + c (b = -pi/2) is defined; put it all in a.
    const double a = std::atan2(-r(0, 1), r(1, 1));
    return Vec3(a, b, 0.0);
  }
  return Vec3(std::atan2(r(1, 0), r(0, 0)), b, std::atan2(r(2, 1), r(2, 2)));
}

namespace {

std::string describe(KinStatus status) {
  switch (status) {
    case KinStatus::Ok:
      return {};
    case KinStatus::NoIntersection:
      return "the forearms cannot close the delta (the three spheres do not meet)";
    case KinStatus::Singular:
      return "the delta is singular here (its Jacobian cannot be inverted)";
    case KinStatus::NotFinite:
      return "a joint angle is not a finite number";
    case KinStatus::Unreachable:
      return "the point is out of reach of an arm";
  }
  return std::string(core::toString(status));
}

}  // namespace

MechanismPose computeMechanismPose(const core::DeviceModel& model, const Vec7& q) {
  MechanismPose pose;
  pose.gripper = q(6);
  for (int i = 0; i < 3; ++i)
    pose.shoulder[i] = model.delta.base_radius * model.armDirection(i);

  const Vec3 theta = q.head<3>();
  core::DeltaState state;
  const KinStatus delta_status = core::deltaState(model, theta, state);

  // core fills DeltaState only when the delta closes. The upper arms are rigid rods about the
  // shoulders, so they can still be drawn when it does not: E_i = A_i + l d_i with
  // d_i = cos(theta_i) u_i + sin(theta_i) z (docs/device-model.md).
  pose.elbows_valid = theta.allFinite();
  if (pose.elbows_valid) {
    for (int i = 0; i < 3; ++i) {
      pose.elbow[i] =
          delta_status == KinStatus::Ok
              ? Vec3(state.elbow.col(i))
              : Vec3(pose.shoulder[i] +
                     model.delta.upper_arm * (std::cos(theta(i)) * model.armDirection(i) +
                                              std::sin(theta(i)) * Vec3::UnitZ()));
    }
  }

  core::HandlePose handle;
  const KinStatus fk_status = core::handleForward(model, q.head<6>(), handle);
  core::Singularity sing;
  KinStatus status = fk_status;
  if (status == KinStatus::Ok) status = delta_status;
  if (status == KinStatus::Ok) status = core::deltaSingularity(model, theta, sing);
  pose.status = status;
  pose.reason = describe(status);
  // A singular delta still has a valid position, so it is drawn (with the warning); a delta
  // that cannot close has none, and nothing beyond the upper arms is drawn.
  if (fk_status != KinStatus::Ok) return pose;

  pose.delta_valid = true;
  pose.platform = handle.platform;
  for (int i = 0; i < 3; ++i) {
    pose.attach[i] = handle.platform + model.delta.platform_radius * model.armDirection(i);
  }
  // Intermediate wrist frames, composed from core's elementary rotations exactly as
  // docs/device-model.md chains them; the handle point itself comes from core::handleForward.
  const Mat3 r4 = core::rotZ(q(3));
  const Mat3 r5 = r4 * core::rotY(q(4));
  pose.joint5 = handle.platform + r4 * model.wrist.t5;
  pose.joint6 = pose.joint5 + r5 * model.wrist.t6;
  pose.handle = handle.position;
  pose.handle_rotation = handle.rotation;
  pose.euler_zyx = eulerZyx(handle.rotation);
  pose.cond_jd = sing.cond_jd;
  pose.cond_jx = sing.cond_jx;
  pose.min_jtheta = sing.min_jtheta;
  return pose;
}

void extendByPose(SceneBounds& bounds, const MechanismPose& pose) {
  for (const Vec3& a : pose.shoulder)
    bounds.extend(a);
  if (pose.elbows_valid) {
    for (const Vec3& e : pose.elbow)
      bounds.extend(e);
  }
  if (!pose.delta_valid) return;
  for (const Vec3& c : pose.attach)
    bounds.extend(c);
  bounds.extend(pose.platform);
  bounds.extend(pose.joint5);
  bounds.extend(pose.joint6);
  bounds.extend(pose.handle);
}

SceneBounds mechanismSceneBounds(const core::DeviceModel& model) {
  SceneBounds bounds;
  const double radius = model.delta.base_radius;
  bounds.extend(Vec3(-radius, -radius, 0.0));
  bounds.extend(Vec3(radius, radius, 0.0));
  constexpr int kSteps = 5;  // grid points per delta joint, limits included
  Vec7 q = Vec7::Zero();
  for (int j = 3; j < 7; ++j)
    q(j) = std::clamp(0.0, model.limits.lower(j), model.limits.upper(j));
  for (int index = 0; index < kSteps * kSteps * kSteps; ++index) {
    int rest = index;
    for (int j = 0; j < 3; ++j) {
      const double lo = model.limits.lower(j);
      const double hi = model.limits.upper(j);
      q(j) = lo + (hi - lo) * (rest % kSteps) / (kSteps - 1);
      rest /= kSteps;
    }
    extendByPose(bounds, computeMechanismPose(model, q));
  }
  return bounds;
}

std::string jointName(int i) {
  static const std::array<const char*, 7> names{"Shoulder 1", "Shoulder 2", "Shoulder 3", "Wrist z",
                                                "Wrist y",    "Wrist x",    "Gripper"};
  return (i >= 0 && i < 7) ? names[i] : "joint " + std::to_string(i + 1);
}

ModelViewModel::ModelViewModel(core::DeviceModel model) {
  setModel(std::move(model));
}

void ModelViewModel::setModel(core::DeviceModel model) {
  model_ = std::move(model);
  delta_bounds_ = mechanismSceneBounds(model_);
  home();
}

double ModelViewModel::setJoint(int i, double angle) {
  if (i < 0 || i >= core::kAllJoints) return 0.0;
  if (!std::isfinite(angle)) angle = 0.0;
  q_(i) = std::clamp(angle, model_.limits.lower(i), model_.limits.upper(i));
  update();
  return q_(i);
}

double ModelViewModel::setJointDegrees(int i, double degrees) {
  return toDegrees(setJoint(i, toRadians(degrees)));
}

double ModelViewModel::jointDegrees(int i) const {
  return toDegrees(q_(i));
}

void ModelViewModel::setJoints(const Vec7& q) {
  for (int i = 0; i < core::kAllJoints; ++i) {
    const double angle = std::isfinite(q(i)) ? q(i) : 0.0;
    q_(i) = std::clamp(angle, model_.limits.lower(i), model_.limits.upper(i));
  }
  update();
}

void ModelViewModel::home() {
  setJoints(Vec7::Zero());
}

double ModelViewModel::lowerDegrees(int i) const {
  return toDegrees(model_.limits.lower(i));
}
double ModelViewModel::upperDegrees(int i) const {
  return toDegrees(model_.limits.upper(i));
}

void ModelViewModel::update() {
  pose_ = computeMechanismPose(model_, q_);
  bounds_ = delta_bounds_;
  extendByPose(bounds_, pose_);
}

}  // namespace hapticon::ui
