//! What a search strategy decides, and the one trait every strategy implements.
//!
//! A robot's search splits into two parts (ARGoS' split between a controller and the robot's
//! sensors and actuators, one level further in):
//!
//! - the **mover** ([`SearchController`](crate::SearchController)), the same for every
//!   strategy: it drives straight legs, counts their length by odometry
//!   ([`StepOdometry`](crate::config::StepOdometry)), turns in place to a new bearing, avoids
//!   obstacles reactively ([`Avoidance`](crate::config::Avoidance)), ignores invalid
//!   observations and keeps what the robot shares with its neighbours
//!   ([`SharedIntensity`](crate::config::SharedIntensity));
//! - the **strategy** ([`SearchStrategy`]), which decides, at each leg end, where the next leg
//!   goes ([`Decision`]) and how long it is ([`SearchStrategy::leg_length_m`]).
//!
//! So every strategy steps on the same `Observation` → `VelocityCommand` interface, with the
//! same sensors, the same avoidance rule and the same shared intensity, and a strategy is
//! only the paper's "what happens at a step end" (§3) in a different form. The §3 chemotaxis
//! is [`Chemotaxis`](crate::strategies::Chemotaxis); the others are in
//! [`strategies`](crate::strategies).

use epuck_interfaces::robot::Observation;
use rand::Rng;
use serde::{Deserialize, Serialize};
use std::fmt;

use crate::ParamError;

/// The outcome of a leg end: where the next leg goes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Decision {
    /// The intensity was higher than at the previous step end (or equal, with
    /// `ControllerConfig::keep_bearing_on_equal`): same bearing, a new leg at once.
    KeepBearing,
    /// A robot within `RL_RANGE` perceived more than we do: head straight for it.
    TowardNeighbour {
        /// The robot followed (its id as the relative-localisation board reports it).
        robot_id: u32,
        /// The neighbour's bearing relative to our heading at the step end (CCW positive).
        relative_bearing_rad: f64,
        range_m: f64,
        intensity: f64,
    },
    /// A random bearing `heading + π + offset_rad` (clockwise negative): §3's arc behind the
    /// robot, or the full circle of a random or Lévy walk.
    Random { offset_rad: f64 },
    /// A bearing in the odometry frame chosen by a plan (a sweep's next waypoint, a
    /// PSO-inspired velocity), not by chance nor by a neighbour.
    Heading { bearing_rad: f64 },
}

/// What a strategy may know about the robot it runs on beyond its sensors: which robot of
/// how many, and the arena (only a strategy that needs a global frame uses these, e.g. the
/// sweep, to know its strip).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotContext {
    pub index: usize,
    pub robots: usize,
    pub arena_width_m: f64,
    pub arena_height_m: f64,
}

impl RobotContext {
    /// Robot `index` of the configuration's swarm and arena.
    pub fn of(config: &epuck_interfaces::config::ExperimentConfig, index: usize) -> Self {
        Self {
            index,
            robots: config.world.robots,
            arena_width_m: config.world.arena.width_m,
            arena_height_m: config.world.arena.height_m,
        }
    }
}

/// A search strategy: what a robot does at each leg end.
///
/// The mover calls [`begin`](Self::begin) at the first valid observation after construction
/// or [`reset`](Self::reset) (the robot's heading is then the first leg's bearing), reads
/// [`leg_length_m`](Self::leg_length_m) after `begin`, after every `leg_end` and after
/// every `set_params` (so a parameter change can end the leg in progress; the length may
/// change only in those calls), and calls [`leg_end`](Self::leg_end) when the leg's odometry
/// travel reaches it. A strategy draws random numbers only from the RNG it is handed
/// and only in those calls, so a seeded run is reproducible; it never sees a clock, a
/// file or a topic.
pub trait SearchStrategy: fmt::Debug + Send + Sync {
    /// The name the configuration uses for it (`model.controller.strategy`).
    fn name(&self) -> &'static str;

    /// The free parameters the PSO tunes, in physical units, in the strategy's order.
    fn params(&self) -> &[f64];

    /// Replace the free parameters (same order and count as [`params`](Self::params)). Takes
    /// effect at the next observation; the memory of the evaluation in progress is kept.
    /// A wrong count is an error; values are not range-checked here (the configuration and
    /// the PSO's scaling check them before they reach a robot).
    fn set_params(&mut self, values: &[f64]) -> Result<(), ParamError>;

    /// Forget the evaluation in progress (called at the start of every PSO evaluation).
    fn reset(&mut self);

    /// The first valid observation after construction or [`reset`](Self::reset): the first
    /// leg starts here, along the robot's heading.
    fn begin(&mut self, obs: &Observation, rng: &mut dyn Rng);

    /// Every valid observation, before the mover acts on it (and before
    /// [`begin`](Self::begin) on the first): for a strategy that remembers what it sensed
    /// between leg ends. Draws nothing. Default: nothing.
    fn observe(&mut self, _obs: &Observation) {}

    /// The length the leg in progress must reach (odometry travel) before its end.
    fn leg_length_m(&self) -> f64;

    /// A leg end: where the next leg goes.
    fn leg_end(&mut self, obs: &Observation, rng: &mut dyn Rng) -> Decision;

    /// A copy behind a new box (a host builds one controller per robot from a prototype).
    fn clone_box(&self) -> Box<dyn SearchStrategy>;
}

impl Clone for Box<dyn SearchStrategy> {
    fn clone(&self) -> Self {
        self.clone_box()
    }
}

/// Checks that `values` has the `expected` count, for [`SearchStrategy::set_params`].
pub(crate) fn check_count(
    strategy: &'static str,
    values: &[f64],
    expected: usize,
) -> Result<(), ParamError> {
    if values.len() == expected {
        Ok(())
    } else {
        Err(ParamError::Count {
            strategy,
            expected,
            got: values.len(),
        })
    }
}
