//! `epuck_sim`: the world of the multi-robot search (Pugh & Martinoli, §4.1).
//!
//! A 4 m × 4 m walled arena, N e-pucks driven by velocity commands through saturated wheel
//! speeds, IR proximity sensors, a relative-localisation board, and targets whose emission
//! every robot perceives with background noise. The world is stepped by a caller (the
//! in-process experiment driver or the ROS 2 simulator node) and is deterministic for a
//! seed. It has no I/O and knows nothing of controllers or PSO.
//!
//! Modules: [`world`] (the state and its step), [`evaluation`] (what happens between two
//! evaluations), [`broad_phase`] (which pairs of robots can touch or see each other),
//! [`grid`] (which robots or targets are near a place, for large swarms). The
//! world's settings ([`WorldConfig`], with the paper's and Webots' defaults) and the
//! scenarios ([`Scenario`]) are part of the experiment's configuration,
//! [`epuck_interfaces::config`].

pub mod broad_phase;
pub mod evaluation;
pub mod grid;
#[cfg(feature = "ros")]
pub mod node;
#[cfg(feature = "ros")]
pub mod relay;
pub mod world;

pub use epuck_interfaces::config::world::ProximityConfig;
pub use epuck_interfaces::config::{BetweenEvaluations, Scenario, ScenarioPhase, WorldConfig};
pub use world::{RobotView, Target, World};

/// What the world rejects.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum SimError {
    #[error("invalid configuration: {0}")]
    Config(#[from] epuck_interfaces::config::ConfigError),
    #[error("expected {expected} velocity commands (one per robot), got {got}")]
    CommandCount { expected: usize, got: usize },
    #[error(
        "could not place {robots} robots without overlap in the arena after {attempts} attempts"
    )]
    Placement { robots: usize, attempts: usize },
}
