//! Every number Pugh & Martinoli's paper gives for its experiments, in one place, each with
//! the section it comes from. These are the *defaults* of the configuration types
//! ([`crate::config`]), which a user can change in the experiment file; no other code
//! writes one of these numbers itself.
//!
//! Numbers that come from the e-puck (Webots model) rather than the paper, such as the
//! wheel radius or the IR response table, are the defaults of
//! [`EpuckGeometry`](crate::robot::EpuckGeometry) and of the world's proximity settings.

use std::f64::consts::PI;

/// §4.1: "We use a swarm size of 50", one particle per e-puck.
pub const ROBOTS: usize = 50;
/// §4.1: "a 4.0 m x 4.0 m square arena with no additional obstacles".
pub const ARENA_SIDE_M: f64 = 4.0;
/// §4.1: a target is found when a robot comes within r = 0.10 m of it.
pub const FOUND_RADIUS_M: f64 = 0.10;
/// §4.1: the background noise η is |N(0, σ)| with σ = 10.
pub const NOISE_SIGMA: f64 = 10.0;
/// §4.1: fitness is "normalized to a maximum of 1.0, assuming an upper intensity limit of
/// 255".
pub const MAX_INTENSITY: f64 = 255.0;
/// §4.1: robots average their perceived intensity "sampling every 64 milliseconds"; the
/// controller runs at the same period.
pub const CONTROL_STEP_S: f64 = 0.064;
/// §4.1: a candidate solution is evaluated "for a span of 120 seconds".
pub const EVALUATION_S: f64 = 120.0;
/// §4.1: "100 iterations of the PSO algorithm".
pub const ITERATIONS: usize = 100;
/// §4.1: the noise-resistant PSO "requires twice as many fitness evaluations at each
/// iteration": the personal best's re-evaluation and the new position's evaluation.
pub const EVALUATIONS_PER_ITERATION: u32 = 2;

/// §4.1: four parameters are optimised (`STEP_SIZE`, `RL_RANGE`, `CW_LIMIT`, `CCW_LIMIT`).
pub const PSO_DIMENSIONS: usize = 4;
/// §4.1: inertia w = 0.6.
pub const PSO_INERTIA: f64 = 0.6;
/// §4.1: pw = 2.0.
pub const PSO_PERSONAL_WEIGHT: f64 = 2.0;
/// §4.1: nw = 2.0.
pub const PSO_NEIGHBOURHOOD_WEIGHT: f64 = 2.0;
/// §4.1: velocity "randomly initialized in the range [−0.5, 0.5] and prevented from ever
/// going outside this range".
pub const PSO_VELOCITY_LIMIT: f64 = 0.5;
/// §4.1: "Initial particle elements are randomly generated in the range [0.0, 1.0]", and
/// are clamped to the same range for evaluation.
pub const PSO_UNIT_RANGE: [f64; 2] = [0.0, 1.0];

/// §4.1: the ring neighbours per side of *lbest* ("one neighbor on each side").
pub const LBEST_PER_SIDE: usize = 1;
/// §4.1: the ring neighbours per side of *ibest* ("five neighbors on each side").
pub const IBEST_PER_SIDE: usize = 5;

/// §4.1: `STEP_SIZE` is scaled to [0.1, 1.0] m.
pub const STEP_SIZE_RANGE_M: [f64; 2] = [0.1, 1.0];
/// §4.1: `RL_RANGE` is scaled to [0.0, 3.9] m (also the range-and-bearing board's range).
pub const RL_RANGE_RANGE_M: [f64; 2] = [0.0, 3.9];
/// §4.1: `CW_LIMIT` and `CCW_LIMIT` are scaled to [0, π].
pub const TURN_LIMIT_RANGE_RAD: [f64; 2] = [0.0, PI];

/// §4.1 (static scenario): "three targets with emission power P_j = 10".
pub const STATIC_TARGETS: usize = 3;
/// §4.1: P_j = 10.
pub const STATIC_POWER: f64 = 10.0;
/// §5: "At the start of adaptation, we use three targets with emission power P_j = 3".
pub const NON_STATIC_FIRST_TARGETS: usize = 3;
/// §5: P_j = 3 before the switch.
pub const NON_STATIC_FIRST_POWER: f64 = 3.0;
/// §5: "After 50 iterations, we switch ...".
pub const NON_STATIC_SWITCH_ITERATION: usize = 50;
/// §5: "... to using ten targets with emission power P_j = 10".
pub const NON_STATIC_SECOND_TARGETS: usize = 10;
/// §5: P_j = 10 after the switch.
pub const NON_STATIC_SECOND_POWER: f64 = 10.0;

/// §4.2: Figures 2–4 average "over 250 runs".
pub const RUNS: usize = 250;
/// §4.2: "The final average group fitness was taken as the average group fitness over the
/// last five adaptation iterations".
pub const FINAL_WINDOW: usize = 5;
/// §4.2: the best found controller was selected "by evaluating the final personal best
/// solutions for all particles five times".
pub const BEST_FOUND_REEVALUATIONS: usize = 5;
