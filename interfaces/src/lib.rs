//! `epuck_interfaces`: the interfaces between the packages.
//!
//! - [`robot`]: the e-puck's control interface (observation in, velocity command out) and
//!   its geometry. The simulator, the controller and the ROS 2 nodes all speak it, and none
//!   of them depends on another.
//! - [`msg`]: the ROS 2 messages as serde structs: ours (`interfaces/msg/*.msg`, ROS package
//!   `epuck_interfaces`, built with colcon by `tools/ros-venv`) and the standard ones the
//!   nodes use (`geometry_msgs/Twist`, `nav_msgs/Odometry`, `sensor_msgs/Range`, ...), with
//!   conversions to and from [`robot`]'s types.

pub mod msg;
pub mod robot;
