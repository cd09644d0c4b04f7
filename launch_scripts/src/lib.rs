//! # launch_scripts — drivers around the pure cores
//!
//! The in-process experiment driver ([`experiment`]) and the `swarm` command line.

pub mod bench;
pub mod cli;
pub mod experiment;
pub mod reproduce;
pub mod seeds;
