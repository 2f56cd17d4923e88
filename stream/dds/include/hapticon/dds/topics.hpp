// SPDX-License-Identifier: MIT
#pragma once
// Hapticon's DDS topics: ROS 2's topic names (the DDS name of ROS topic /hapticon/pose is
// rt/hapticon/pose) and type names (ROS 2 type geometry_msgs/msg/PoseStamped is DDS type
// geometry_msgs::msg::dds_::PoseStamped_), as rmw_cyclonedds_cpp names them. The types are those
// of idl/hapticon_ros2.idl (ROS 2 Humble's message definitions, the same in Jazzy).
//
// QoS (docs/dds.md, "QoS", says why): the state topics best effort, volatile, keep last 1
// (a late sample is worth nothing, a retransmission only delays the next); the command topic's
// reader best effort, volatile, keep last 16 (every command that arrived while the receiver woke
// is seen and counted; the engine renders the newest), which matches a reliable writer (ROS 2's
// default) as well as a best-effort one.
//
// Threads: constants.

#include <array>
#include <string_view>

namespace hapticon::dds {

inline constexpr const char* kPoseTopic = "rt/hapticon/pose";
inline constexpr const char* kTwistTopic = "rt/hapticon/twist";
inline constexpr const char* kAccelTopic = "rt/hapticon/accel";
inline constexpr const char* kJointStatesTopic = "rt/hapticon/joint_states";
inline constexpr const char* kStateTopic = "rt/hapticon/state";
inline constexpr const char* kWrenchCommandTopic = "rt/hapticon/wrench_command";

inline constexpr const char* kPoseType = "geometry_msgs::msg::dds_::PoseStamped_";
inline constexpr const char* kTwistType = "geometry_msgs::msg::dds_::TwistStamped_";
inline constexpr const char* kAccelType = "geometry_msgs::msg::dds_::AccelStamped_";
inline constexpr const char* kJointStatesType = "sensor_msgs::msg::dds_::JointState_";
inline constexpr const char* kStateType = "hapticon_msgs::msg::dds_::DeviceState_";
inline constexpr const char* kWrenchCommandType = "geometry_msgs::msg::dds_::WrenchStamped_";

// header.frame_id of every state topic: the device's base frame (docs/device-model.md). A
// command's frame_id must be this or empty.
inline constexpr const char* kBaseFrame = "hapticon_base";

// JointState names of joints 1..7 (docs/device-model.md): the delta's three motors, the wrist's
// three joints (z, y, x in the chain's order) and the gripper.
inline constexpr std::array<const char*, 7> kJointNames{"delta_1", "delta_2", "delta_3", "wrist_z",
                                                        "wrist_y", "wrist_x", "gripper"};

}  // namespace hapticon::dds
