# SPDX-License-Identifier: MIT
# hapticon_msgs: the message type of Hapticon's rt/hapticon/state topic, for ROS 2 (Humble or
# Jazzy). Not part of Hapticon's own build: copy or link this folder into a colcon workspace's
# src/ and `colcon build --packages-select hapticon_msgs` (docs/dds.md).
cmake_minimum_required(VERSION 3.8)
project(hapticon_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/DeviceState.msg"
  DEPENDENCIES std_msgs geometry_msgs)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
