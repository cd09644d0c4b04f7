//! PSO-inspired physical search (Pugh & Martinoli's earlier line of work, which §6 asks
//! to compare with): each robot moves like a particle in the arena, attracted to the best
//! place it sensed and to the best place a neighbour reported.
//!
//! At every leg end the robot computes its next leg with [`PsoMotion::next_leg`] from
//!
//! - its position `x`: odometry ([`Observation::pose`]);
//! - its own best `p`: the place of the highest intensity it observed since its evaluation
//!   began, every control step (not only at leg ends);
//! - the neighbourhood's best `n`: the best report ([`ReportedBest`]) of a robot within
//!   `range_m`, if better than its own best, else its own best (the PSO's lbest, which
//!   includes the particle itself);
//! - its last leg `v` (the leg it chose, not the one avoidance let it drive).
//!
//! The leg is driven as a bearing in the odometry frame ([`Decision::Heading`]) and a
//! length between the fixed `min_leg_m` and the tuned `max_leg_m`.
//!
//! **Positions are odometry.** In simulation odometry is exact and starts in the arena's
//! frame, so a neighbour's report is a place in ours. On a real e-puck odometry drifts (a
//! few per cent of the distance driven) and each robot's frame starts where it was
//! switched on: a remembered best then points to the wrong place, more so the longer ago
//! it was found, and a neighbour's report is in a frame of its own. This strategy, like the
//! sweep, assumes what the simulation gives; the chemotaxis needs neither.

mod legs;

pub use legs::{PsoMotion, Vec2};

use epuck_interfaces::robot::{Observation, ReportedBest};
use rand::{Rng, RngExt};

use crate::ParamError;
use crate::strategy::{Decision, SearchStrategy, check_count};

/// Number of free parameters: inertia, own weight, neighbour weight, range, longest leg.
pub const PSO_MOTION_PARAMS: usize = 5;

/// The strategy. Its free parameters are
/// `[inertia, own_weight, neighbour_weight, range_m, max_leg_m]`; the shortest leg is a
/// fixed setting (`[strategies.pso_motion]`).
#[derive(Debug, Clone)]
pub struct PsoMotionSearch {
    values: [f64; PSO_MOTION_PARAMS],
    min_leg_m: f64,
    /// The last leg chosen, metres in the odometry frame.
    velocity: Vec2,
    /// The best place observed since the evaluation began.
    own_best: ReportedBest,
    leg_m: f64,
}

impl PsoMotionSearch {
    pub const NAME: &'static str = epuck_interfaces::config::Strategy::PsoMotion.name();

    /// The strategy with `values`; negative values, or a longest leg not above `min_leg_m`,
    /// are an error naming the value.
    pub fn new(values: [f64; PSO_MOTION_PARAMS], min_leg_m: f64) -> Result<Self, ParamError> {
        Self::check(&values, min_leg_m)?;
        Ok(Self {
            values,
            min_leg_m,
            velocity: Vec2::default(),
            own_best: ReportedBest::NONE,
            leg_m: min_leg_m,
        })
    }

    fn check(values: &[f64; PSO_MOTION_PARAMS], min_leg_m: f64) -> Result<(), ParamError> {
        epuck_interfaces::config::check_pso_motion(values, min_leg_m)
    }

    fn motion(&self) -> PsoMotion {
        let [inertia, own_weight, neighbour_weight, _, max_leg_m] = self.values;
        PsoMotion {
            inertia,
            own_weight,
            neighbour_weight,
            max_leg_m,
        }
    }

    /// The best place observed since the evaluation began.
    pub fn own_best(&self) -> ReportedBest {
        self.own_best
    }

    /// The last leg chosen.
    pub fn velocity(&self) -> Vec2 {
        self.velocity
    }
}

impl SearchStrategy for PsoMotionSearch {
    fn name(&self) -> &'static str {
        Self::NAME
    }

    fn params(&self) -> &[f64] {
        &self.values
    }

    fn set_params(&mut self, values: &[f64]) -> Result<(), ParamError> {
        check_count(Self::NAME, values, PSO_MOTION_PARAMS)?;
        let values = [values[0], values[1], values[2], values[3], values[4]];
        Self::check(&values, self.min_leg_m)?;
        self.values = values;
        Ok(())
    }

    fn reset(&mut self) {
        self.velocity = Vec2::default();
        self.own_best = ReportedBest::NONE;
        self.leg_m = self.min_leg_m;
    }

    fn observe(&mut self, obs: &Observation) {
        if obs.intensity > self.own_best.intensity {
            self.own_best = ReportedBest {
                x_m: obs.pose.x_m,
                y_m: obs.pose.y_m,
                intensity: obs.intensity,
            };
        }
    }

    /// The first leg: the longest, along the robot's heading (a particle's first velocity,
    /// drawn by the random placement's heading rather than from the RNG).
    fn begin(&mut self, obs: &Observation, _rng: &mut dyn Rng) {
        let max_leg_m = self.values[4];
        let h = obs.pose.heading_rad;
        self.velocity = Vec2::new(max_leg_m * h.cos(), max_leg_m * h.sin());
        self.leg_m = max_leg_m;
    }

    fn leg_length_m(&self) -> f64 {
        self.leg_m
    }

    /// Draw order: `r₁`, then `r₂` (two draws per leg end).
    fn leg_end(&mut self, obs: &Observation, rng: &mut dyn Rng) -> Decision {
        let x = Vec2::new(obs.pose.x_m, obs.pose.y_m);
        let own = self.own_best;
        let mut heard = own;
        obs.neighbours.for_each_within(self.values[3], &mut |r| {
            if r.best.is_reported() && r.best.intensity > heard.intensity {
                heard = r.best;
            }
        });
        let at = |b: ReportedBest| Vec2::new(b.x_m, b.y_m);
        let (r1, r2): (f64, f64) = (rng.random(), rng.random());
        let own_best = if own.is_reported() { at(own) } else { x };
        let neighbour_best = heard.is_reported().then(|| at(heard));
        let v = self
            .motion()
            .next_leg(self.velocity, x, own_best, neighbour_best, r1, r2);
        self.velocity = v;
        let len = v.norm();
        self.leg_m = len.max(self.min_leg_m);
        if len > 0.0 {
            Decision::Heading {
                bearing_rad: v.y.atan2(v.x),
            }
        } else {
            Decision::KeepBearing
        }
    }

    fn clone_box(&self) -> Box<dyn SearchStrategy> {
        Box::new(self.clone())
    }
}

#[cfg(test)]
mod tests;
