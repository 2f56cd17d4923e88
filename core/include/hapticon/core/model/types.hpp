// SPDX-License-Identifier: MIT
#pragma once
// Fixed-size Eigen types used on every hot path. Units are SI everywhere (m, rad, s, kg, N, N·m).

#include <Eigen/Core>

namespace hapticon::core {

constexpr int kDeltaJoints = 3;  // joints 1-3: the delta's actuated shoulders
constexpr int kModelJoints = 6;  // joints 1-6: the rigid-body model (delta + wrist)
constexpr int kAllJoints = 7;    // joints 1-7: joint 7 is the gripper

using Vec3 = Eigen::Vector3d;
using Vec6 = Eigen::Matrix<double, 6, 1>;
using Vec7 = Eigen::Matrix<double, 7, 1>;
using Mat3 = Eigen::Matrix3d;
using Mat6 = Eigen::Matrix<double, 6, 6>;
using Mat36 = Eigen::Matrix<double, 3, 6>;

}  // namespace hapticon::core
