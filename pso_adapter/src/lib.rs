//! Noise-resistant Particle Swarm Optimization, as used by Pugh & Martinoli,
//! "Distributed Adaptation in Multi-Robot Search using Particle Swarm
//! Optimization" (§2 for the PSO equations, §4.1 for the noise-resistant
//! variant and its parameters).
//!
//! Each of the 50 robots owns one [`Particle`] (4 controller parameters in
//! normalised \[0, 1\]) and its own RNG. The crate is a pure core: no I/O, no
//! clocks, no threads; randomness comes only from the RNGs it is handed.
//!
//! # One iteration (synchronous, as assumed in §4.1)
//! 1. The robot evaluates its **new position** once
//!    ([`Particle::evaluation_position`], i.e. clamped to \[0, 1\]) and
//!    **re-evaluates its personal best**
//!    ([`Particle::evaluation_personal_best`]): two evaluations per iteration.
//! 2. The re-evaluation is folded into the personal best's **running mean**
//!    ([`Particle::record_personal_best_evaluation`]), so a lucky noisy
//!    sample is averaged away over time.
//! 3. The new position **replaces** the personal best when its single fitness
//!    value is strictly greater than that mean
//!    ([`Particle::record_position_evaluation`]; both in order via
//!    [`Particle::record_iteration`]).
//! 4. The robot broadcasts its [`ParticleState`], receives its neighbours'
//!    ([`Neighbourhood`]: lbest, ibest or gbest), picks the best
//!    ([`neighbourhood_best`]) and moves ([`Particle::update`], or both via
//!    [`Particle::update_from_neighbours`]).
//!
//! [`Swarm`] runs the same cycle in-process for all particles using exactly
//! these methods, so a distributed run and an in-process run with the same
//! per-particle RNG streams and fitness values are bit-identical.
//!
//! ```
//! use pso_adapter::{Neighbourhood, PsoParams, Swarm};
//! use rand::SeedableRng;
//! use rand_pcg::Pcg64Mcg;
//!
//! let params = PsoParams::default();
//! let rngs = (0..50).map(|i| Pcg64Mcg::seed_from_u64(i)).collect();
//! let mut swarm = Swarm::new(params, Neighbourhood::ibest(), 50, rngs).unwrap();
//! let f = |x: &[f64]| 1.0 - x.iter().map(|v| (v - 0.5).powi(2)).sum::<f64>() / 4.0;
//! for _ in 0..5 {
//!     let pb: Vec<f64> = swarm.evaluation_personal_bests().iter().map(|x| f(x)).collect();
//!     let pos: Vec<f64> = swarm.evaluation_positions().iter().map(|x| f(x)).collect();
//!     swarm.step(&pb, &pos).unwrap();
//! }
//! assert_eq!(swarm.iteration(), 5);
//! ```

mod error;
mod fitness;
#[cfg(feature = "ros")]
pub mod node;
mod particle;
mod robot;
mod swarm;

/// The PSO's constants and neighbourhoods are part of the experiment's configuration.
pub use epuck_interfaces::config::{Neighbourhood, PsoParams};
pub use error::PsoError;
pub use fitness::FitnessMeter;
pub use particle::{
    Particle, ParticleState, check_shared_state, check_unit_fitness, neighbourhood_best,
};
pub use robot::{
    AdapterAction, AdapterConfig, EVALUATIONS_PER_ITERATION, EvaluationKind, JoinAt,
    ParticleMessage, Rejected, RobotAdapter,
};
pub use swarm::{Swarm, best_index};
