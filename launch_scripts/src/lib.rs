//! # launch_scripts — drivers around the pure cores
//!
//! The in-process experiment driver ([`experiment`]) and the `swarm` command line.

pub mod seeds;
