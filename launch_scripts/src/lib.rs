//! # launch_scripts — drivers around the pure cores
//!
//! The in-process experiment driver ([`experiment`]), the ROS 2 launcher ([`launch`]) and
//! the `swarm` command line.

pub mod bench;
pub mod cli;
pub mod experiment;
pub mod launch;
pub mod reproduce;
pub use epuck_interfaces::seeds;
