//! `[robots]`: the robots as separate machines, each with its own clock, that can be slow or
//! die (issue #10; not in the paper, which assumes "all robots are synchronized in their
//! evaluation", §4.1, and never fail).
//!
//! Over DDS every robot is such a machine anyway (`swarm launch`; robots are killed there
//! with `--fail-robots`). In process, a configuration that loses or slows robots, or runs
//! the asynchronous PSO (`pso.synchrony`), is run by the per-robot driver: one PSO adapter
//! per robot, as in the adapter nodes, each fed its own robot's samples on its own clock.

use serde::{Deserialize, Serialize};

use super::ConfigError;

/// Sim seconds a robot's PSO adapter waits for its neighbours' particle states before it
/// moves with those that came (ours: a bound, so that a missing neighbour never blocks the
/// swarm; 5 s is 78 control steps of 64 ms).
pub const NEIGHBOUR_TIMEOUT_S: f64 = 5.0;

/// Bound on [`RobotsConfig::slowdown`].
pub const MAX_SLOWDOWN: u32 = 1000;

/// `[robots]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RobotsConfig {
    /// How long an adapter waits for its neighbours, in its own robot's time (sim seconds
    /// at full speed). `swarm launch --neighbour-timeout-s` overrides it over DDS.
    pub neighbour_timeout_s: f64,
    /// Robots lost during the run (chosen from the seed, the same robots `swarm launch
    /// --fail-robots COUNT@…` kills): they stop where they are, stay in the arena as
    /// obstacles, and neither measure nor broadcast again. 0: none.
    pub lost: usize,
    /// The iteration in whose first evaluation they are lost, a quarter of an iteration in
    /// (as `--fail-robots COUNT@iteration:K`).
    pub lost_at_iteration: usize,
    /// Robots whose controller is slowed (chosen from the seed, independently of the lost
    /// ones). 0: none.
    pub slowed: usize,
    /// A slowed robot runs its control loop (sample, fitness, controller, PSO clock) once
    /// every `slowdown` control steps and holds its wheel command in between: its 120-s
    /// evaluation takes `slowdown` × 120 s of the swarm's time.
    pub slowdown: u32,
    /// Run every robot on its own clock with its own PSO adapter even when nothing above
    /// needs it (a check: without lost or slowed robots the synchronous PSO gives the
    /// shared-clock driver's results bit for bit, more slowly). Implied by lost or slowed
    /// robots and by `pso.synchrony = "asynchronous"`.
    pub own_clocks: bool,
}

impl Default for RobotsConfig {
    fn default() -> Self {
        Self {
            neighbour_timeout_s: NEIGHBOUR_TIMEOUT_S,
            lost: 0,
            lost_at_iteration: 0,
            slowed: 0,
            slowdown: 2,
            own_clocks: false,
        }
    }
}

impl RobotsConfig {
    /// Does a robot die or run slow?
    pub fn disturbed(&self) -> bool {
        self.lost > 0 || (self.slowed > 0 && self.slowdown > 1)
    }

    /// Checks against a swarm of `robots` and a run of `iterations`: at least one robot at
    /// full speed survives (it keeps every iteration's record non-empty).
    pub fn validate(&self, robots: usize, iterations: usize) -> Result<(), ConfigError> {
        super::non_negative("robots.neighbour_timeout_s", self.neighbour_timeout_s)?;
        if self.neighbour_timeout_s > super::limits::MAX_EVALUATION_S {
            return Err(ConfigError::invalid(
                "robots.neighbour_timeout_s",
                format!(
                    "must be at most {} s, got {}",
                    super::limits::MAX_EVALUATION_S,
                    self.neighbour_timeout_s
                ),
            ));
        }
        if !(1..=MAX_SLOWDOWN).contains(&self.slowdown) {
            return Err(ConfigError::invalid(
                "robots.slowdown",
                format!(
                    "must be between 1 and {MAX_SLOWDOWN}, got {}",
                    self.slowdown
                ),
            ));
        }
        if self.lost > 0 && self.lost_at_iteration >= iterations {
            return Err(ConfigError::invalid(
                "robots.lost_at_iteration",
                format!(
                    "iteration {} is not in a run of {iterations} iterations",
                    self.lost_at_iteration
                ),
            ));
        }
        if self.lost >= robots || self.slowed > robots {
            return Err(ConfigError::invalid(
                if self.lost >= robots {
                    "robots.lost"
                } else {
                    "robots.slowed"
                },
                format!(
                    "{} lost and {} slowed of {robots} robots: at least one must survive",
                    self.lost, self.slowed
                ),
            ));
        }
        // The lost and the slowed robots are chosen independently; in the worst case they
        // are all different robots.
        if self.slowdown > 1 && self.lost + self.slowed >= robots {
            return Err(ConfigError::invalid(
                "robots.slowed",
                format!(
                    "{} lost and {} slowed of {robots} robots: at least one robot at full \
                     speed must survive",
                    self.lost, self.slowed
                ),
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bounds_name_their_key() {
        let ok = RobotsConfig {
            lost: 10,
            lost_at_iteration: 20,
            slowed: 10,
            ..RobotsConfig::default()
        };
        ok.validate(50, 100).unwrap();
        assert!(ok.disturbed() && !RobotsConfig::default().disturbed());
        let err = |c: RobotsConfig| c.validate(50, 100).unwrap_err().to_string();
        assert!(
            err(RobotsConfig {
                slowdown: 0,
                ..ok.clone()
            })
            .starts_with("robots.slowdown")
        );
        assert!(
            err(RobotsConfig {
                lost_at_iteration: 100,
                ..ok.clone()
            })
            .contains("iteration 100 is not in a run of 100 iterations")
        );
        assert!(
            err(RobotsConfig {
                slowed: 40,
                ..ok.clone()
            })
            .contains("at full speed")
        );
        assert!(
            err(RobotsConfig {
                neighbour_timeout_s: f64::NAN,
                ..ok.clone()
            })
            .starts_with("robots.neighbour_timeout_s")
        );
        // Slowdown 1 slows nothing: any number of "slowed" robots at full speed is fine.
        RobotsConfig {
            slowed: 50,
            slowdown: 1,
            ..RobotsConfig::default()
        }
        .validate(50, 100)
        .unwrap();
    }
}
