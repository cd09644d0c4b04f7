# ROS 2 interface package epuck_interfaces (this directory is also the Rust crate of the
# same name; cargo ignores this file and colcon ignores Cargo.toml for ament_cmake).
cmake_minimum_required(VERSION 3.8)
project(epuck_interfaces)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(std_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/ParticleState.msg"
  "msg/NeighbourReading.msg"
  "msg/Observation.msg"
  "msg/RelativeLocalisation.msg"
  "msg/SearchActivity.msg"
  "msg/SearchParameters.msg"
  "msg/SwarmStatus.msg"
  "msg/UnresponsiveRobots.msg"
  DEPENDENCIES builtin_interfaces std_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
