//! `swarm reproduce`: the paper's experiment grid (§4.2, §5) and its storage. The tables,
//! figures and report made from the stored runs are [`crate::analysis`].
//!
//! - [`grid`]: what the grid is: its cells, jobs, seeds and shards;
//! - [`runs`]: running the jobs and storing one JSON file per finished run; reading them
//!   back.

pub mod grid;
pub mod runs;
