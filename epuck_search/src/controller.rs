//! The mover: the part of the search every strategy shares (§3's forward steps, turns and
//! reactive avoidance), as a state machine around one [`SearchStrategy`].

use crate::strategies::{Chemotaxis, RandomWalk};
use crate::strategy::{Decision, SearchStrategy};
use crate::{ConfigError, ControllerConfig};
use crate::{ParamError, SearchParams};
use epuck_interfaces::config::{Avoidance, SharedIntensity, StepOdometry, Strategy, TurnPrecision};
use epuck_interfaces::robot::{
    Observation, PROXIMITY_SENSORS, Pose2, ProximityReadings, VelocityCommand, wrap_angle,
};
use rand::Rng;
use serde::{Deserialize, Serialize};
use std::f64::consts::{FRAC_PI_2, PI};
use thiserror::Error;

pub use epuck_interfaces::robot::{Activity, Phase};

/// Counters since the last [`reset`](SearchController::reset).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct SearchStats {
    /// Completed forward steps (step ends), whatever the decision.
    pub steps_completed: u64,
    /// Step ends with an intensity gain.
    pub bearings_kept: u64,
    /// Step ends that turned towards a neighbour.
    pub toward_neighbour: u64,
    /// Step ends that drew a random bearing.
    pub random_bearings: u64,
    /// Step ends that took a planned bearing ([`Decision::Heading`]).
    pub planned_bearings: u64,
    /// Times reactive avoidance was entered.
    pub avoidance_events: u64,
    /// Observations ignored because a field was NaN or infinite.
    pub invalid_observations: u64,
}

/// Rejected construction by [`SearchController::try_new`].
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ControllerError {
    #[error("invalid controller config: {0}")]
    Config(#[from] ConfigError),
    #[error("invalid search parameters: {0}")]
    Params(#[from] ParamError),
}

/// Which way a proximity sensor looks, relative to the heading.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum SensorSide {
    /// Mounted more than 90° from the heading: cannot see what we drive into.
    Rear,
    /// Within 90° on the right (clockwise, negative angles).
    Right,
    /// Within 90° on the left.
    Left,
    /// Exactly ahead: counts for "blocked" but for neither side.
    Ahead,
}

impl SensorSide {
    fn of(angle_rad: f64) -> Self {
        let angle = wrap_angle(angle_rad);
        if angle.is_nan() || angle.abs() > FRAC_PI_2 + 1e-9 {
            Self::Rear
        } else if angle < 0.0 {
            Self::Right
        } else if angle > 0.0 {
            Self::Left
        } else {
            Self::Ahead
        }
    }
}

/// Front/side proximity activations of one observation.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct FrontActivation {
    /// Sum over the right-side sensors.
    right: f64,
    /// Sum over the left-side sensors.
    left: f64,
    /// The highest single front/side reading.
    peak: f64,
}

/// Distance travelled between two odometry poses, per [`StepOdometry`].
fn travel_m(odometry: StepOdometry, from: &Pose2, to: &Pose2) -> f64 {
    let (dx, dy) = (to.x_m - from.x_m, to.y_m - from.y_m);
    match odometry {
        // Not `hypot`: its overflow care costs ≈ 10 % of a whole evaluation, and odometry
        // steps are millimetres.
        StepOdometry::Displacement => (dx * dx + dy * dy).sqrt(),
        // Along the mean heading of the two poses, as a differential drive's
        // `(left + right) / 2` wheel travel would count it.
        StepOdometry::SignedWheelTravel => {
            let heading = from.heading_rad + 0.5 * wrap_angle(to.heading_rad - from.heading_rad);
            dx * heading.cos() + dy * heading.sin()
        }
    }
}

/// What the controller remembers about the step in progress.
#[derive(Debug, Clone, Copy, PartialEq)]
struct StepMemory {
    /// Intensity measured at the previous step end (or at the start): what
    /// [`SharedIntensity::StepEnd`] shares.
    previous_intensity: f64,
    /// Pose of the last accepted observation, for odometry distance.
    last_pose: Pose2,
    /// Distance driven in the current step.
    travelled_m: f64,
    /// The intensity of the last accepted observation.
    latest_intensity: f64,
    /// Sum and count of the samples since the last step end (for
    /// [`SharedIntensity::StepMean`]).
    step_sum: f64,
    step_samples: u32,
    /// The mean over the last completed step (the first sample before the first step end).
    last_step_mean: f64,
}

/// One robot's search controller: the mover around a [`SearchStrategy`]. See the crate
/// documentation.
#[derive(Debug, Clone)]
pub struct SearchController {
    config: ControllerConfig,
    /// Where each proximity sensor looks, from `config.proximity_angles_rad` (computed once:
    /// the avoidance check runs every control step).
    sensor_sides: [SensorSide; PROXIMITY_SENSORS],
    strategy: Box<dyn SearchStrategy>,
    phase: Phase,
    bearing_rad: f64,
    /// `None` until the first valid observation after construction or [`reset`](Self::reset).
    memory: Option<StepMemory>,
    /// Turn direction (+1 CCW, −1 CW) chosen when avoidance started.
    avoid_sign: f64,
    /// Direction (+1 CCW, −1 CW) of the turn to a new bearing in progress, fixed by its
    /// first command ([`TurnPrecision::Overshoot`] ends the turn once the heading is past
    /// the bearing in that direction).
    turn_sign: Option<f64>,
    last_decision: Option<Decision>,
    stats: SearchStats,
    /// `strategy.leg_length_m()`, read whenever the strategy may change it, so the control
    /// step compares with a field rather than calling through the box.
    leg_length_m: f64,
}

/// Clamp to `[-limit, limit]` without `f64::clamp`'s panic on a NaN limit; NaN gives 0.
fn clamp_abs(value: f64, limit: f64) -> f64 {
    if value.is_finite() {
        value.max(-limit).min(limit)
    } else {
        0.0
    }
}

fn pose_is_finite(p: &Pose2) -> bool {
    p.x_m.is_finite() && p.y_m.is_finite() && p.heading_rad.is_finite()
}

impl SearchController {
    /// A controller running §3's chemotaxis with `params` (or, if `config.choices.strategy`
    /// says so, the random walk with `params.step_size_m`), that will start its first step
    /// at its first observation. Does not validate (the simulator builds controllers from
    /// already-scaled PSO particles); use [`try_new`](Self::try_new) for values from
    /// outside. Invalid values never make [`step`](Self::step) panic, they only make the
    /// behaviour meaningless. Other strategies: [`with_strategy`](Self::with_strategy).
    pub fn new(config: ControllerConfig, params: SearchParams) -> Self {
        let strategy: Box<dyn SearchStrategy> = match config.choices.strategy {
            Strategy::RandomWalk => Box::new(RandomWalk::new(params.step_size_m)),
            _ => Box::new(Chemotaxis::new(
                params,
                config.keep_bearing_on_equal,
                config.choices.neighbour_comparison,
            )),
        };
        Self::with_strategy(config, strategy)
    }

    /// A controller running `strategy` (the mover's settings from `config`; its
    /// `choices.strategy` is not consulted: see [`strategies::build`](crate::strategies::build)).
    pub fn with_strategy(config: ControllerConfig, strategy: Box<dyn SearchStrategy>) -> Self {
        Self {
            sensor_sides: config.proximity_angles_rad.map(SensorSide::of),
            config,
            leg_length_m: strategy.leg_length_m(),
            strategy,
            phase: Phase::Forward,
            bearing_rad: 0.0,
            memory: None,
            avoid_sign: 1.0,
            turn_sign: None,
            last_decision: None,
            stats: SearchStats::default(),
        }
    }

    /// [`new`](Self::new) after [`ControllerConfig::validate`] and
    /// [`SearchParams::validate`].
    pub fn try_new(
        config: ControllerConfig,
        params: SearchParams,
    ) -> Result<Self, ControllerError> {
        config.validate()?;
        params.validate()?;
        let strategy = config.choices.strategy;
        if !matches!(strategy, Strategy::Chemotaxis | Strategy::RandomWalk) {
            // `new` builds only these two from the chemotaxis' four parameters.
            return Err(ParamError::Strategy {
                strategy: strategy.name(),
                reason: "takes other parameters than the chemotaxis' four: build it with \
                         strategies::build"
                    .into(),
            }
            .into());
        }
        Ok(Self::new(config, params))
    }

    /// Replace the strategy's free parameters (in its order and count). Takes effect at the
    /// next observation: a shorter step size can end the step in progress at once, a new
    /// `RL_RANGE` or arc applies to the next bearing choice. The step memory is kept (call
    /// [`reset`](Self::reset) for that). A wrong count is an error and changes nothing.
    pub fn set_params(&mut self, values: &[f64]) -> Result<(), ParamError> {
        self.strategy.set_params(values)?;
        self.leg_length_m = self.strategy.leg_length_m();
        Ok(())
    }

    /// Forget the step in progress, the previous intensity and the counters: the next
    /// observation starts afresh, as at the start of every PSO evaluation (otherwise a
    /// robot would compare its first intensity with one measured under other parameters,
    /// possibly somewhere else in the arena).
    pub fn reset(&mut self) {
        self.phase = Phase::Forward;
        self.memory = None;
        self.avoid_sign = 1.0;
        self.turn_sign = None;
        self.last_decision = None;
        self.stats = SearchStats::default();
        self.strategy.reset();
        self.leg_length_m = self.strategy.leg_length_m();
    }

    /// The strategy's free parameters, in its order.
    pub fn params(&self) -> &[f64] {
        self.strategy.params()
    }

    pub fn strategy(&self) -> &dyn SearchStrategy {
        self.strategy.as_ref()
    }

    pub fn config(&self) -> &ControllerConfig {
        &self.config
    }

    /// Current phase. Before the first observation (after [`reset`](Self::reset)) this is
    /// [`Phase::Forward`]; see [`has_started`](Self::has_started).
    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// Whether a valid observation has been seen since construction / reset.
    pub fn has_started(&self) -> bool {
        self.memory.is_some()
    }

    /// The bearing the robot is holding or turning to, in the odometry frame, wrapped to
    /// (−π, π]. Meaningless (0) before [`has_started`](Self::has_started).
    pub fn bearing_rad(&self) -> f64 {
        self.bearing_rad
    }

    /// Intensity measured at the last step end (or at the start of the first step).
    pub fn previous_intensity(&self) -> Option<f64> {
        self.memory.map(|m| m.previous_intensity)
    }

    /// What this robot shares with its neighbours over relative localisation, per
    /// [`SharedIntensity`] (`None` before the first valid observation after a reset: the
    /// board then shares the sensor's reading). A simulator or a driver passes it on.
    pub fn shared_intensity(&self) -> Option<f64> {
        self.memory
            .map(|m| match self.config.choices.shared_intensity {
                SharedIntensity::LatestSample => m.latest_intensity,
                SharedIntensity::StepEnd => m.previous_intensity,
                SharedIntensity::StepMean => m.last_step_mean,
            })
    }

    /// Distance driven in the current step (odometry, Euclidean between observations).
    pub fn travelled_m(&self) -> f64 {
        self.memory.map_or(0.0, |m| m.travelled_m)
    }

    /// What the robot is doing, for recordings and animations: its [`Phase`], and the
    /// neighbour whose brighter reading chose its bearing at the last step end (until the
    /// next one).
    pub fn activity(&self) -> Activity {
        Activity {
            phase: self.phase,
            following: match self.last_decision {
                Some(Decision::TowardNeighbour { robot_id, .. }) => Some(robot_id),
                _ => None,
            },
        }
    }

    /// Outcome of the most recent step end, if any since reset.
    pub fn last_decision(&self) -> Option<Decision> {
        self.last_decision
    }

    pub fn stats(&self) -> SearchStats {
        self.stats
    }

    /// One control step: observation in, velocity command out.
    ///
    /// An observation with a NaN or infinite pose, intensity or proximity reading is
    /// ignored: the robot is commanded to stop for this control step and no state changes
    /// (the odometry baseline stays at the last valid pose, so distance driven meanwhile is
    /// still counted at the next valid observation). Stopping is the safe choice: we neither
    /// know where we are nor what is around us.
    ///
    /// The neighbour sensor is queried only at a step end without intensity gain; at most
    /// one random number is drawn, and only when a random bearing is chosen.
    pub fn step(&mut self, obs: &Observation, rng: &mut dyn Rng) -> VelocityCommand {
        // Every reading checked without stopping at the first bad one: the common all-finite
        // case then needs no branch per reading.
        let proximity_finite = obs.proximity.iter().fold(true, |ok, p| ok & p.is_finite());
        if !(pose_is_finite(&obs.pose) && obs.intensity.is_finite() && proximity_finite) {
            self.stats.invalid_observations += 1;
            return VelocityCommand::STOP;
        }
        self.strategy.observe(obs);
        let pose = obs.pose;
        match &mut self.memory {
            None => {
                // §3: "measure the perceived emission intensity and make a forward movement".
                self.memory = Some(StepMemory {
                    previous_intensity: obs.intensity,
                    last_pose: pose,
                    travelled_m: 0.0,
                    latest_intensity: obs.intensity,
                    step_sum: 0.0,
                    step_samples: 0,
                    last_step_mean: obs.intensity,
                });
                self.bearing_rad = wrap_angle(pose.heading_rad);
                self.phase = Phase::Forward;
                self.strategy.begin(obs, rng);
                self.leg_length_m = self.strategy.leg_length_m();
            }
            Some(m) => {
                // Turning in place adds (almost) nothing; drift during a turn, e.g. when
                // pushed by another robot, counts as travel like any other odometry motion.
                // The phase is the one the last command was given in, so it says what the
                // motion since the last observation was.
                let choices = &self.config.choices;
                if choices.avoidance_travel_counts || self.phase != Phase::Avoiding {
                    m.travelled_m += travel_m(choices.step_odometry, &m.last_pose, &pose);
                }
                m.last_pose = pose;
                m.latest_intensity = obs.intensity;
                m.step_sum += obs.intensity;
                m.step_samples += 1;
            }
        }
        match self.phase {
            Phase::Forward => {
                if self.travelled_m() >= self.leg_length_m {
                    self.end_step(obs, rng)
                } else {
                    self.drive(obs)
                }
            }
            Phase::Turning => self.turn(obs),
            Phase::Avoiding => self.avoid(obs),
        }
    }

    /// Step end (§3): the strategy chooses where the next step goes.
    fn end_step(&mut self, obs: &Observation, rng: &mut dyn Rng) -> VelocityCommand {
        self.stats.steps_completed += 1;
        if let Some(m) = &mut self.memory {
            if m.step_samples > 0 {
                m.last_step_mean = m.step_sum / f64::from(m.step_samples);
                m.step_sum = 0.0;
                m.step_samples = 0;
            }
            m.previous_intensity = obs.intensity;
        }
        let decision = self.strategy.leg_end(obs, rng);
        self.leg_length_m = self.strategy.leg_length_m();
        self.last_decision = Some(decision);
        let heading = obs.pose.heading_rad;
        self.bearing_rad = match decision {
            Decision::KeepBearing => {
                self.stats.bearings_kept += 1;
                self.start_forward_step();
                return self.drive(obs);
            }
            Decision::TowardNeighbour {
                relative_bearing_rad,
                ..
            } => {
                self.stats.toward_neighbour += 1;
                wrap_angle(heading + relative_bearing_rad)
            }
            Decision::Random { offset_rad } => {
                self.stats.random_bearings += 1;
                wrap_angle(heading + PI + offset_rad)
            }
            Decision::Heading { bearing_rad } => {
                self.stats.planned_bearings += 1;
                wrap_angle(bearing_rad)
            }
        };
        self.phase = Phase::Turning;
        self.turn_sign = None;
        self.turn(obs)
    }

    /// Turn in place towards the bearing; once within tolerance, start the step and drive
    /// in this same control step (no idle control period between turn and step).
    fn turn(&mut self, obs: &Observation) -> VelocityCommand {
        let err = wrap_angle(self.bearing_rad - obs.pose.heading_rad);
        let sign = *self
            .turn_sign
            .get_or_insert(if err < 0.0 { -1.0 } else { 1.0 });
        let passed = self.config.choices.turn == TurnPrecision::Overshoot && err * sign < 0.0;
        if err.abs() <= self.config.heading_tolerance_rad || passed {
            self.start_forward_step();
            return self.drive(obs);
        }
        let angular_rad_s = match self.config.choices.turn {
            // The rate that would close the error in one control period, capped at the
            // turn speed: full speed for most of the turn, then exactly the remainder, so
            // the last command does not overshoot the bearing.
            TurnPrecision::Exact => clamp_abs(
                err / self.config.control_step_s,
                self.config.turn_speed_rad_s,
            ),
            TurnPrecision::Overshoot => sign * self.config.turn_speed_rad_s,
        };
        VelocityCommand {
            linear_m_s: 0.0,
            angular_rad_s,
        }
    }

    /// Forward motion, unless the front/side sensors see an obstacle. Straight ahead with
    /// zero angular speed: the step is a straight line from where the turn ended; a heading
    /// hold would fight the avoidance turns and add a gain to tune, and odometric heading
    /// drift over one step (≤ 1 m) is small.
    fn drive(&mut self, obs: &Observation) -> VelocityCommand {
        if let Some(front) = self.front_obstacle(&obs.proximity) {
            // Away from the more activated side: more on the left → clockwise (negative).
            // A tie (e.g. a wall dead ahead) turns counter-clockwise: an arbitrary but
            // deterministic choice, so avoidance never consumes random numbers.
            self.avoid_sign = if front.left > front.right { -1.0 } else { 1.0 };
            self.phase = Phase::Avoiding;
            self.stats.avoidance_events += 1;
            return self.avoid_command(&front);
        }
        VelocityCommand {
            linear_m_s: self.config.forward_speed_m_s,
            angular_rad_s: 0.0,
        }
    }

    /// Keep turning in the direction chosen when avoidance started until the front/side
    /// sensors are clear. The direction is latched: re-deciding every control step makes
    /// the robot dither in corners, where the busier side alternates as it turns.
    fn avoid(&mut self, obs: &Observation) -> VelocityCommand {
        if let Some(front) = self.front_obstacle(&obs.proximity) {
            return self.avoid_command(&front);
        }
        // Clear: the new heading is the new bearing, the step continues with the distance
        // already travelled.
        self.bearing_rad = wrap_angle(obs.pose.heading_rad);
        self.phase = Phase::Forward;
        self.drive(obs)
    }

    /// The command while an obstacle is seen, per [`Avoidance`].
    fn avoid_command(&self, front: &FrontActivation) -> VelocityCommand {
        let turn = self.config.turn_speed_rad_s;
        match self.config.choices.avoidance {
            Avoidance::Latched => VelocityCommand {
                linear_m_s: 0.0,
                angular_rad_s: self.avoid_sign * turn,
            },
            Avoidance::Proportional => {
                let sum = front.right + front.left;
                let push = if sum > 0.0 {
                    (front.right - front.left) / sum
                } else {
                    0.0
                };
                // Nearly symmetric (a wall dead ahead): counter-clockwise at full rate, the
                // latched rule's tie-break.
                let push = if push.abs() < 0.1 { 1.0 } else { push };
                let threshold = self.config.obstacle_threshold;
                let slow = if threshold > 0.0 {
                    (2.0 - front.peak / threshold).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                VelocityCommand {
                    linear_m_s: self.config.forward_speed_m_s * slow,
                    angular_rad_s: clamp_abs(push * turn, turn),
                }
            }
        }
    }

    /// The front/side activations if any front/side sensor (mounted within ±90° of the
    /// heading: ps0, ps1, ps2, ps5, ps6, ps7 on the e-puck) reads above the threshold. The
    /// rear sensors cannot see anything we would drive into.
    fn front_obstacle(&self, proximity: &ProximityReadings) -> Option<FrontActivation> {
        // Most control steps see nothing ahead: decide that first, and sum the sides only
        // when something is there (the same sums, in the same order).
        let threshold = self.config.obstacle_threshold;
        let sides = proximity.iter().zip(&self.sensor_sides);
        // Without stopping at the first: no branch per sensor in the common clear case.
        let blocked = sides.clone().fold(false, |seen, (&reading, &side)| {
            seen | (side != SensorSide::Rear && reading > threshold)
        });
        if !blocked {
            return None;
        }
        let mut front = FrontActivation::default();
        for (&reading, &side) in sides {
            match side {
                SensorSide::Rear => continue,
                SensorSide::Right => front.right += reading,
                SensorSide::Left => front.left += reading,
                SensorSide::Ahead => {}
            }
            front.peak = front.peak.max(reading);
        }
        Some(front)
    }

    fn start_forward_step(&mut self) {
        if let Some(m) = &mut self.memory {
            m.travelled_m = 0.0;
        }
        self.phase = Phase::Forward;
    }
}

#[cfg(test)]
mod tests;
