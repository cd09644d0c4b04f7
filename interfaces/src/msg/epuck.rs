//! Our messages, ROS package `epuck_interfaces` (`interfaces/msg/*.msg`; the fields, their
//! order and types are checked against those files by `interfaces/tests/msg_files.rs`).

use serde::{Deserialize, Serialize};

use super::builtin_interfaces::Time;
use super::ros_message_type;
use super::std_msgs::Header;
use crate::robot;

/// `epuck_interfaces/ParticleState`: one robot's PSO particle state on the neighbourhood
/// topic, broadcast after each iteration's two evaluations (§4.1). Mirrors
/// `pso_adapter::ParticleState` plus who sent it and when.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct ParticleState {
    /// Sender: robot (and particle) index, as in the namespace `epuck_<robot_id>`.
    pub robot_id: u32,
    /// PSO iteration this state is the result of, 0-based.
    pub iteration: u64,
    /// Personal best in the PSO's normalised space, unbounded (not clamped; §4.1), in the
    /// order STEP_SIZE, RL_RANGE, CW_LIMIT, CCW_LIMIT (§3).
    pub personal_best: Vec<f64>,
    /// Running mean of all evaluations of `personal_best` (fitness, 1.0 = intensity 255);
    /// meaningful only if `personal_best_evaluations > 0`.
    pub personal_best_fitness: f64,
    /// Number of evaluations averaged into `personal_best_fitness`; 0 = not evaluated yet.
    pub personal_best_evaluations: u32,
    /// For monitoring (the PSO update reads only the fields above): this iteration's
    /// re-evaluation of the personal best, and the new position's fitness.
    pub personal_best_evaluation_fitness: f64,
    pub position_fitness: f64,
    /// The new position as run this iteration (normalised, clamped to [0, 1]).
    pub evaluated_position: Vec<f64>,
    /// Non-finite intensity samples rejected in this iteration's two evaluations.
    pub rejected_samples: u64,
}

/// `epuck_interfaces/NeighbourReading`: one robot seen by a range-and-bearing board, with the
/// intensity it last shared (§3).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct NeighbourReading {
    /// The robot seen: its index, as in the namespace `epuck_<robot_id>`.
    pub robot_id: u32,
    /// Centre-to-centre distance, metres.
    pub range_m: f64,
    /// Direction relative to the observer's heading, radians, counter-clockwise positive,
    /// in (−π, π].
    pub bearing_rad: f64,
    /// The seen robot's most recent perceived emission intensity.
    pub intensity: f64,
    /// Where the seen robot reports it sensed the highest intensity since its evaluation
    /// began, in its odometry frame ([`robot::ReportedBest`]), metres.
    pub best_x_m: f64,
    pub best_y_m: f64,
    /// That intensity; `-inf` (or NaN): nothing reported. A message's default, 0 at the
    /// origin (ROS 2's zeros, as from a driver that does not send it), never beats an
    /// intensity a robot sensed (they are >= 0), so it draws no robot anywhere.
    pub best_intensity: f64,
}

impl NeighbourReading {
    /// The message for `reading` of robot `robot_id` (which replaces the reading's own id).
    pub fn new(robot_id: u32, reading: robot::NeighbourReading) -> Self {
        Self {
            robot_id,
            range_m: reading.range_m,
            bearing_rad: reading.bearing_rad,
            intensity: reading.intensity,
            best_x_m: reading.best.x_m,
            best_y_m: reading.best.y_m,
            best_intensity: reading.best.intensity,
        }
    }
}

impl From<&NeighbourReading> for robot::NeighbourReading {
    /// The controller's view of the reading.
    fn from(m: &NeighbourReading) -> Self {
        Self {
            robot_id: m.robot_id,
            range_m: m.range_m,
            bearing_rad: m.bearing_rad,
            intensity: m.intensity,
            best: robot::ReportedBest {
                x_m: m.best_x_m,
                y_m: m.best_y_m,
                intensity: m.best_intensity,
            },
        }
    }
}

impl From<NeighbourReading> for robot::NeighbourReading {
    fn from(m: NeighbourReading) -> Self {
        Self::from(&m)
    }
}

/// `epuck_interfaces/RelativeLocalisation`: what one robot's range-and-bearing board reports
/// at one instant (§3).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct RelativeLocalisation {
    /// Time of the readings and the observer's body frame.
    pub header: Header,
    /// Every robot the board sees, in the sensor's order.
    pub neighbours: Vec<NeighbourReading>,
}

impl RelativeLocalisation {
    /// The readings as the controller's [`robot::NeighbourReading`]s; a slice of them is a
    /// [`robot::NeighbourSensor`] (which skips readings with non-finite fields when choosing
    /// the brightest neighbour).
    pub fn readings(&self) -> Vec<robot::NeighbourReading> {
        self.neighbours.iter().map(Into::into).collect()
    }
}

/// `epuck_interfaces/SearchParameters`: the free parameters of a robot's search strategy in
/// physical units, for one evaluation: the chemotaxis' four (§3) by name, every
/// strategy's in `values` (in the strategy's order,
/// [`config::StrategyParams`](crate::config::StrategyParams)). The search node reads them
/// ([`Self::params`]).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct SearchParameters {
    /// Sim time from which they apply (the first sample of the evaluation): the search node
    /// resets its controller at the first observation stamped at or after it.
    pub valid_from: Time,
    /// How long they apply, sim seconds (one evaluation); 0 = until replaced.
    pub duration_s: f64,
    /// PSO iteration and evaluation within it (0 = personal best, 1 = new position).
    pub iteration: u64,
    pub evaluation: u32,
    /// The strategy's parameters in its order (empty: the four fields below, chemotaxis
    /// only). Before them, not after: an empty sequence of doubles as the last field makes
    /// Fast CDR (rclpy) write four bytes of alignment after its count that a reader of
    /// ours would not expect; here the count ends 8-aligned.
    pub values: Vec<f64>,
    /// STEP_SIZE, metres.
    pub step_size_m: f64,
    /// RL_RANGE, metres.
    pub rl_range_m: f64,
    /// CW_LIMIT, radians.
    pub cw_limit_rad: f64,
    /// CCW_LIMIT, radians.
    pub ccw_limit_rad: f64,
}

impl SearchParameters {
    /// An assignment of `params`: `values` always, the four named fields too when they are
    /// the chemotaxis' (so an rclpy script reads them by name), 0 otherwise.
    pub fn with_params(params: &crate::config::StrategyParams) -> Self {
        let named = params
            .as_search_params()
            .unwrap_or(crate::config::SearchParams {
                step_size_m: 0.0,
                rl_range_m: 0.0,
                cw_limit_rad: 0.0,
                ccw_limit_rad: 0.0,
            });
        Self {
            step_size_m: named.step_size_m,
            rl_range_m: named.rl_range_m,
            cw_limit_rad: named.cw_limit_rad,
            ccw_limit_rad: named.ccw_limit_rad,
            values: params.values().to_vec(),
            ..Self::default()
        }
    }

    /// The parameters for `strategy` this message carries, checked for count and
    /// finiteness (not for range: [`StrategyParams::validate`](crate::config::StrategyParams::validate)).
    /// `values` when given; the four named fields when `values` is empty and the strategy
    /// is the chemotaxis. Both given: they must agree (another strategy's named fields must
    /// be 0), so a message that says two things is refused rather than half read.
    pub fn params(
        &self,
        strategy: crate::config::Strategy,
    ) -> Result<crate::config::StrategyParams, crate::config::ParamError> {
        use crate::config::{ParamError, Strategy, StrategyParams};
        let named = [
            self.step_size_m,
            self.rl_range_m,
            self.cw_limit_rad,
            self.ccw_limit_rad,
        ];
        let chemotaxis = strategy == Strategy::Chemotaxis;
        if self.values.is_empty() {
            if !chemotaxis {
                return Err(ParamError::Strategy {
                    strategy: strategy.name(),
                    reason: format!(
                        "its {} parameters go in `values` ({}); the four named fields are the \
                         chemotaxis'",
                        strategy.params().len(),
                        strategy
                            .params()
                            .iter()
                            .map(|p| p.name)
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                });
            }
            return StrategyParams::new(strategy, named.to_vec());
        }
        let agree = if chemotaxis {
            named == [0.0; 4] || named[..] == self.values[..]
        } else {
            named == [0.0; 4]
        };
        if !agree {
            return Err(ParamError::Strategy {
                strategy: strategy.name(),
                reason: format!(
                    "the named fields {named:?} disagree with `values` {:?}",
                    self.values
                ),
            });
        }
        StrategyParams::new(strategy, self.values.clone())
    }
}

/// `epuck_interfaces/Observation`: everything the search controller reads at one control
/// step in one message (§3), published by the simulator next to the per-sensor topics with
/// the same, unrounded values.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Observation {
    /// Time of the readings and the robot's body frame.
    pub header: Header,
    /// Odometry pose in the `odom` frame: metres, radians (CCW from +x, in (−π, π]).
    pub x_m: f64,
    pub y_m: f64,
    pub heading_rad: f64,
    /// Perceived emission intensity.
    pub intensity: f64,
    /// Raw IR values of `ps0`..`ps7` (e-puck units).
    pub proximity: robot::ProximityReadings,
    /// Every robot the relative-localisation board sees, in the sensor's order.
    pub neighbours: Vec<NeighbourReading>,
}

impl Observation {
    pub fn pose(&self) -> robot::Pose2 {
        robot::Pose2 {
            x_m: self.x_m,
            y_m: self.y_m,
            heading_rad: self.heading_rad,
        }
    }

    /// The readings as the controller's [`robot::NeighbourReading`]s (see
    /// [`RelativeLocalisation::readings`]).
    pub fn readings(&self) -> Vec<robot::NeighbourReading> {
        self.neighbours.iter().map(Into::into).collect()
    }
}

/// `epuck_interfaces/SwarmStatus`: progress of the whole swarm (group fitness and where the
/// adaptation stands), published by the simulator.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct SwarmStatus {
    /// Sim time of this status.
    pub stamp: Time,
    /// PSO iteration in progress, 0-based.
    pub iteration: u64,
    /// Evaluation within the iteration: 0 = personal bests re-evaluated, 1 = new positions.
    pub evaluation: u32,
    /// Targets found by the swarm since the start.
    pub targets_found: u64,
    /// Targets found by the swarm in the current evaluation.
    pub targets_found_in_evaluation: u64,
    /// Simulated time since the start, seconds.
    pub sim_time_s: f64,
    /// Simulated seconds per wall-clock second.
    pub real_time_factor: f64,
}

/// `epuck_interfaces/UnresponsiveRobots`: the robots the simulator no longer waits for
/// (no command for `give_up_after_steps` steps in a row), published when the set changes.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct UnresponsiveRobots {
    /// Sim time of the change.
    pub stamp: Time,
    /// Simulator step of the change.
    pub step: u64,
    /// Robot indices, ascending.
    pub robots: Vec<u32>,
}

/// `epuck_interfaces/SearchActivity`: what one robot's search controller is doing at one
/// control step (telemetry for watching and recording; no node decides on it).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct SearchActivity {
    /// Time of the observation answered and the robot's body frame.
    pub header: Header,
    /// [`Self::FORWARD`], [`Self::TURNING`] or [`Self::AVOIDING`].
    pub phase: u8,
    /// The current step's bearing was chosen towards a neighbour that perceived more.
    pub following: bool,
    /// That neighbour (0 unless `following`).
    pub followed_robot_id: u32,
}

impl SearchActivity {
    pub const FORWARD: u8 = 0;
    pub const TURNING: u8 = 1;
    pub const AVOIDING: u8 = 2;

    /// The message of `activity`, stamped `header`.
    pub fn new(header: Header, activity: robot::Activity) -> Self {
        Self {
            header,
            phase: match activity.phase {
                robot::Phase::Forward => Self::FORWARD,
                robot::Phase::Turning => Self::TURNING,
                robot::Phase::Avoiding => Self::AVOIDING,
            },
            following: activity.following.is_some(),
            followed_robot_id: activity.following.unwrap_or(0),
        }
    }

    /// The activity this message describes; `None` for an unknown phase code.
    pub fn activity(&self) -> Option<robot::Activity> {
        let phase = match self.phase {
            Self::FORWARD => robot::Phase::Forward,
            Self::TURNING => robot::Phase::Turning,
            Self::AVOIDING => robot::Phase::Avoiding,
            _ => return None,
        };
        Some(robot::Activity {
            phase,
            following: self.following.then_some(self.followed_robot_id),
        })
    }
}

ros_message_type!(
    SearchActivity => "epuck_interfaces",
    ParticleState => "epuck_interfaces",
    NeighbourReading => "epuck_interfaces",
    Observation => "epuck_interfaces",
    RelativeLocalisation => "epuck_interfaces",
    SearchParameters => "epuck_interfaces",
    SwarmStatus => "epuck_interfaces",
    UnresponsiveRobots => "epuck_interfaces",
);

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::NeighbourSensor;

    #[test]
    fn neighbour_readings_convert_both_ways() {
        let r = robot::NeighbourReading {
            robot_id: 7,
            range_m: 0.8,
            bearing_rad: -1.0,
            intensity: 42.0,
            best: robot::ReportedBest {
                x_m: 1.5,
                y_m: -0.25,
                intensity: 60.0,
            },
        };
        let m = NeighbourReading::new(7, r);
        assert_eq!(m.robot_id, 7);
        assert_eq!(robot::NeighbourReading::from(m), r);
        let rl = RelativeLocalisation {
            header: Header::default(),
            neighbours: vec![
                m,
                NeighbourReading::new(
                    9,
                    robot::NeighbourReading {
                        robot_id: 9,
                        range_m: 2.5,
                        intensity: 99.0,
                        ..r
                    },
                ),
            ],
        };
        let readings = rl.readings();
        assert_eq!(readings.len(), 2);
        assert_eq!(readings[..].brightest_within(1.0, 0.0), Some(r));
    }
}
