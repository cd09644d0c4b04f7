//! # launch_scripts — the composition root: drivers around the pure cores
//!
//! The only crate that knows the simulator, the controller and the PSO together:
//!
//! - [`experiment`]: the in-process experiment (the adaptation loop, the files a run
//!   writes, its progress);
//! - [`launch`]: `swarm launch`, the same experiment as a ROS 2 system over DDS;
//! - [`recording`]: rosbag2 bags of a run (in process or over DDS) and their replay;
//! - [`reproduction`]: the paper's grid of runs, stored, resumable and shardable;
//! - [`analysis`]: tables, statistics (ANOVA, t-tests), figures and `REPORT.md` from a
//!   grid's runs;
//! - [`study`]: studies of the model (the fitness landscape of fixed parameters);
//! - [`render`]: animations of an evaluation, from a bag or replayed in process;
//! - [`bench`]: the evaluation benchmark (`swarm bench`);
//! - [`cli`]: the `swarm` command line;
//! - [`provenance`]: the record of the code (version, git commit) in every output.

pub mod analysis;
pub mod atomic;
pub mod bench;
pub mod cli;
pub mod experiment;
pub mod launch;
pub mod provenance;
pub mod recording;
pub mod render;
pub mod reproduction;
pub mod study;
pub use epuck_interfaces::seeds;
