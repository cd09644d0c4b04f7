//! The e-puck's control interface: what a controller sees (an [`Observation`]) and what it
//! commands (a [`VelocityCommand`]), plus the robot's geometry and drive limits.
//!
//! This is the ARGoS idea: a controller is written against these types only, so the same
//! controller runs against the in-process simulator, the ROS 2 simulator node, or a real
//! e-puck driver. Nothing here knows where the data comes from.

use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Number of IR proximity sensors on an e-puck (`ps0`..`ps7`).
pub const PROXIMITY_SENSORS: usize = 8;

/// Raw proximity readings, `ps0`..`ps7`, in the e-puck's sensor units (larger = closer).
pub type ProximityReadings = [f64; PROXIMITY_SENSORS];

/// Geometry and drive of an e-puck, from the Webots e-puck model. Every field is a default
/// that a user can change (a different robot, a calibrated real e-puck).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EpuckGeometry {
    /// Radius of the round body; robots collide as discs of this radius.
    pub body_radius_m: f64,
    /// Wheel radius (Webots model: 0.02 m; the e-puck docs say 20.5 mm).
    pub wheel_radius_m: f64,
    /// Distance between the two wheels.
    pub axle_length_m: f64,
    /// Wheel speed limit of the stepper motors (6.28 rad/s ≈ 0.126 m/s at the rim).
    pub max_wheel_speed_rad_s: f64,
    /// Mounting angle of `ps0`..`ps7`, relative to the heading, counter-clockwise positive
    /// (so `ps0` at −15° is front-right and `ps7` at +15° front-left, as on the real robot).
    #[serde(deserialize_with = "crate::config::exact::array")]
    pub proximity_angles_rad: ProximityReadings,
    /// Distance of the IR emitters/receivers from the robot's centre.
    pub proximity_mount_radius_m: f64,
}

impl Default for EpuckGeometry {
    // 6.28 rad/s is the Webots e-puck motor's `maxVelocity`, a measured limit that only
    // happens to be close to 2π.
    #[allow(clippy::approx_constant)]
    fn default() -> Self {
        let deg = PI / 180.0;
        Self {
            body_radius_m: 0.037,
            wheel_radius_m: 0.02,
            axle_length_m: 0.052,
            max_wheel_speed_rad_s: 6.28,
            proximity_angles_rad: [
                -15.0 * deg,
                -45.0 * deg,
                -90.0 * deg,
                -150.0 * deg,
                150.0 * deg,
                90.0 * deg,
                45.0 * deg,
                15.0 * deg,
            ],
            proximity_mount_radius_m: 0.035,
        }
    }
}

/// Wheel angular speeds (rad/s), left and right.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WheelSpeeds {
    pub left_rad_s: f64,
    pub right_rad_s: f64,
}

impl EpuckGeometry {
    /// Top forward speed, both wheels at their limit.
    pub fn max_linear_speed_m_s(&self) -> f64 {
        self.max_wheel_speed_rad_s * self.wheel_radius_m
    }

    /// Top turn rate in place, wheels at opposite limits.
    pub fn max_angular_speed_rad_s(&self) -> f64 {
        2.0 * self.max_wheel_speed_rad_s * self.wheel_radius_m / self.axle_length_m
    }

    /// Differential-drive inverse kinematics with saturation: when a wheel would exceed its
    /// limit, both wheels are scaled down by the same factor, so the robot keeps the
    /// commanded curvature and only goes slower. Non-finite commands give stopped wheels.
    pub fn wheel_speeds(&self, cmd: VelocityCommand) -> WheelSpeeds {
        if !cmd.linear_m_s.is_finite() || !cmd.angular_rad_s.is_finite() {
            return WheelSpeeds {
                left_rad_s: 0.0,
                right_rad_s: 0.0,
            };
        }
        let half_axle = 0.5 * self.axle_length_m;
        let mut left = (cmd.linear_m_s - cmd.angular_rad_s * half_axle) / self.wheel_radius_m;
        let mut right = (cmd.linear_m_s + cmd.angular_rad_s * half_axle) / self.wheel_radius_m;
        let fastest = left.abs().max(right.abs());
        if fastest > self.max_wheel_speed_rad_s {
            let scale = self.max_wheel_speed_rad_s / fastest;
            left *= scale;
            right *= scale;
        }
        WheelSpeeds {
            left_rad_s: left,
            right_rad_s: right,
        }
    }

    /// Forward kinematics: the body twist that the given wheel speeds produce.
    pub fn twist(&self, wheels: WheelSpeeds) -> VelocityCommand {
        let r = self.wheel_radius_m;
        VelocityCommand {
            linear_m_s: 0.5 * r * (wheels.left_rad_s + wheels.right_rad_s),
            angular_rad_s: r * (wheels.right_rad_s - wheels.left_rad_s) / self.axle_length_m,
        }
    }
}

/// A velocity command, as carried by geometry_msgs/Twist (`linear.x`, `angular.z`).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct VelocityCommand {
    pub linear_m_s: f64,
    /// Counter-clockwise positive.
    pub angular_rad_s: f64,
}

impl VelocityCommand {
    pub const STOP: Self = Self {
        linear_m_s: 0.0,
        angular_rad_s: 0.0,
    };
}

/// A planar pose in the odometry frame.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Pose2 {
    pub x_m: f64,
    pub y_m: f64,
    /// Counter-clockwise from the x axis.
    pub heading_rad: f64,
}

/// What a controller is doing between two observations (§3's step, turn and reactive
/// avoidance).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Phase {
    /// Driving ahead and counting distance until the step is `STEP_SIZE` long.
    #[default]
    Forward,
    /// Turning in place to a newly chosen bearing (after a step with no intensity gain).
    Turning,
    /// Turning in place away from an obstacle seen by the front/side sensors.
    Avoiding,
}

/// What a controller is doing, as telemetry for recordings and animations: nothing a
/// controller reads or commands.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Activity {
    pub phase: Phase,
    /// The robot whose brighter shared intensity chose the current bearing (§3's
    /// collaboration), if it did.
    pub following: Option<u32>,
}

/// One robot seen by the relative-localisation (range-and-bearing) board, with the emission
/// intensity it last shared (§3: robots "continually share their current position and most
/// recent perceived emission intensity").
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct NeighbourReading {
    /// The robot seen: its index, as in the namespace `epuck_<robot_id>` (a controller may
    /// say whom it follows; it decides by range, bearing and intensity only).
    pub robot_id: u32,
    pub range_m: f64,
    /// Direction of the other robot relative to this robot's heading, counter-clockwise
    /// positive, in (−π, π].
    pub bearing_rad: f64,
    /// The other robot's most recent perceived intensity.
    pub intensity: f64,
    /// The best place the other robot reports having sensed since its evaluation began
    /// (what a PSO-inspired search is attracted to; the other strategies ignore it).
    pub best: ReportedBest,
}

/// Where a robot sensed the highest intensity since its evaluation began, in its odometry
/// frame, and that intensity: what it reports over the range-and-bearing board's
/// communication channel (§3's boards carry data as well as range and bearing).
///
/// In simulation every robot's odometry is exact and starts in the arena's frame, so a
/// neighbour's report is in ours. On a real robot each robot's odometry drifts (the error
/// grows with the distance driven) and starts wherever the robot was switched on: a
/// report then needs a common frame (or a conversion through the board's range and
/// bearing) that this model does not provide.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ReportedBest {
    pub x_m: f64,
    pub y_m: f64,
    /// `-inf`: nothing reported. (A real robot's driver that does not send it leaves 0 at
    /// the origin in the message, which never beats a sensed intensity: they are >= 0.)
    pub intensity: f64,
}

impl ReportedBest {
    /// Nothing reported.
    pub const NONE: Self = Self {
        x_m: 0.0,
        y_m: 0.0,
        intensity: f64::NEG_INFINITY,
    };

    /// Whether this is a report a strategy can use: every field finite.
    pub fn is_reported(&self) -> bool {
        self.intensity.is_finite() && self.x_m.is_finite() && self.y_m.is_finite()
    }
}

impl Default for ReportedBest {
    fn default() -> Self {
        Self::NONE
    }
}

/// The relative-localisation sensor. A controller asks it only when it needs it (when it
/// chooses a new bearing), so a simulator can answer from a spatial index instead of
/// computing every pair every step.
pub trait NeighbourSensor {
    /// Call `visit` once for every robot seen with `range_m <= max_range_m`.
    fn for_each_within(&self, max_range_m: f64, visit: &mut dyn FnMut(NeighbourReading));

    /// The robot within `max_range_m` whose shared intensity is the highest and strictly
    /// above `above_intensity` (§3: "the robot with highest perceived intensity"), if any.
    /// Ties go to the first robot in the sensor's order; readings with a non-finite field
    /// are skipped. A sensor may override this to compute range and bearing only for the
    /// winner (the simulator does: a bearing costs an `atan2`).
    fn brightest_within(&self, max_range_m: f64, above_intensity: f64) -> Option<NeighbourReading> {
        let mut best: Option<NeighbourReading> = None;
        self.for_each_within(max_range_m, &mut |r| {
            let usable = r.range_m <= max_range_m
                && r.range_m.is_finite()
                && r.bearing_rad.is_finite()
                && r.intensity.is_finite();
            let floor = best.map_or(above_intensity, |b| b.intensity);
            if usable && r.intensity > floor {
                best = Some(r);
            }
        });
        best
    }
}

/// A list of readings (as received in a message) is a sensor too.
impl NeighbourSensor for [NeighbourReading] {
    fn for_each_within(&self, max_range_m: f64, visit: &mut dyn FnMut(NeighbourReading)) {
        for reading in self {
            if reading.range_m <= max_range_m {
                visit(*reading);
            }
        }
    }
}

/// An owned list too (a `&Vec` is a `&dyn NeighbourSensor`, a `&[_]` cannot be).
impl NeighbourSensor for Vec<NeighbourReading> {
    fn for_each_within(&self, max_range_m: f64, visit: &mut dyn FnMut(NeighbourReading)) {
        self[..].for_each_within(max_range_m, visit);
    }
}

/// Everything a controller sees at one control step.
#[derive(Clone, Copy)]
pub struct Observation<'a> {
    /// Own pose from odometry.
    pub pose: Pose2,
    /// Own perceived emission intensity, sampled this control step.
    pub intensity: f64,
    /// IR proximity readings `ps0`..`ps7`.
    pub proximity: ProximityReadings,
    /// Robots seen by relative localisation.
    pub neighbours: &'a dyn NeighbourSensor,
}

/// Control steps in `duration_s` at `control_step_s` per step: the quotient rounded to the
/// nearest whole step. The one rule by which every part counts an evaluation (§4.1: 120 s
/// at 64 ms = 1875 steps), so the in-process run, the simulator node and the adapters agree
/// on where an evaluation ends even when the two do not divide.
pub fn control_steps(duration_s: f64, control_step_s: f64) -> f64 {
    (duration_s / control_step_s).round()
}

/// Wrap an angle to (−π, π].
pub fn wrap_angle(angle_rad: f64) -> f64 {
    // Most angles are already in range; `%` is a libm `fmod` call.
    if angle_rad > -PI && angle_rad <= PI {
        return angle_rad;
    }
    let mut a = angle_rad % (2.0 * PI);
    if a > PI {
        a -= 2.0 * PI;
    } else if a <= -PI {
        a += 2.0 * PI;
    }
    a
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn saturation_scales_both_wheels_and_keeps_curvature() {
        let g = EpuckGeometry::default();
        let cmd = VelocityCommand {
            linear_m_s: 1.0,
            angular_rad_s: 2.0,
        };
        let w = g.wheel_speeds(cmd);
        assert!(
            (w.left_rad_s.abs().max(w.right_rad_s.abs()) - g.max_wheel_speed_rad_s).abs() < 1e-12
        );
        let t = g.twist(w);
        assert!((t.angular_rad_s / t.linear_m_s - 2.0).abs() < 1e-9);
        assert!(t.linear_m_s <= g.max_linear_speed_m_s() + 1e-12);
    }

    #[test]
    fn unsaturated_command_round_trips() {
        let g = EpuckGeometry::default();
        let cmd = VelocityCommand {
            linear_m_s: 0.05,
            angular_rad_s: 0.3,
        };
        let t = g.twist(g.wheel_speeds(cmd));
        assert!((t.linear_m_s - 0.05).abs() < 1e-12);
        assert!((t.angular_rad_s - 0.3).abs() < 1e-12);
    }

    #[test]
    fn non_finite_command_stops() {
        let g = EpuckGeometry::default();
        let w = g.wheel_speeds(VelocityCommand {
            linear_m_s: f64::NAN,
            angular_rad_s: 0.0,
        });
        assert_eq!((w.left_rad_s, w.right_rad_s), (0.0, 0.0));
    }

    #[test]
    fn wrap_angle_range() {
        for k in -20..=20 {
            let a = wrap_angle(k as f64 * 0.7);
            assert!(a > -PI && a <= PI, "{a}");
        }
        assert!((wrap_angle(3.0 * PI) - PI).abs() < 1e-12);
    }

    #[test]
    fn slice_sensor_filters_by_range() {
        let readings = [
            NeighbourReading {
                robot_id: 0,
                range_m: 0.5,
                bearing_rad: 0.0,
                intensity: 1.0,
                best: ReportedBest::NONE,
            },
            NeighbourReading {
                robot_id: 1,
                range_m: 2.0,
                bearing_rad: 0.0,
                intensity: 2.0,
                best: ReportedBest::NONE,
            },
        ];
        let mut seen = vec![];
        readings[..].for_each_within(1.0, &mut |r| seen.push(r.intensity));
        assert_eq!(seen, vec![1.0]);
    }
}
