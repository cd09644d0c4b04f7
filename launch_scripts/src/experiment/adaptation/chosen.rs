//! Which robots are lost or slowed: chosen from the run's seed, by one rule for the
//! in-process drivers and `swarm launch --fail-robots`.

use rand::SeedableRng;
use rand::seq::index::sample;
use rand_pcg::Pcg64Mcg;

use crate::seeds::{Stream, derive};

/// [`chosen_robots`] purpose: the robots lost (the same as `swarm launch --fail-robots`).
pub const LOST: u64 = 0;
/// [`chosen_robots`] purpose: the slowed robots.
pub const SLOWED: u64 = 1;

/// How far into its iteration a robot is lost (in process, `robots.lost_at_iteration`) or
/// killed (`swarm launch --fail-robots COUNT@iteration:K`): the middle of the first
/// evaluation.
pub const LOSS_INTO_ITERATION: f64 = 0.25;

/// `count` of `swarm` robots chosen from the run's seed for `purpose` ([`LOST`],
/// [`SLOWED`]), sorted. The one rule for the in-process driver and the launcher's fault
/// injection, so both lose the same robots.
pub fn chosen_robots(seed: u64, purpose: u64, swarm: usize, count: usize) -> Vec<usize> {
    let mut rng = Pcg64Mcg::seed_from_u64(derive(seed, Stream::Faults, purpose));
    let mut robots = sample(&mut rng, swarm, count.min(swarm)).into_vec();
    robots.sort_unstable();
    robots
}
