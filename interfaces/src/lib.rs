//! `epuck_interfaces`: the interfaces between the packages.
//!
//! - [`robot`]: the e-puck's control interface (observation in, velocity command out) and
//!   its geometry. The simulator, the controller and (later) the ROS 2 nodes all speak it,
//!   and none of them depends on another.
//!
//! The ROS 2 message types (`msg/*.msg` and their serde structs) join this crate with the
//! ROS 2 nodes.

pub mod robot;
