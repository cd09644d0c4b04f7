//! The relay's logic without DDS: the latest reading of every sensor topic, turned into one
//! [`Observation`] per odometry message, and what a run reports ([`Summary`]).
//!
//! Odometry drives the relay because the controller acts once per pose update; the other
//! sensors are sampled at their own rates, so each observation carries the latest reading
//! of each, provided it is at most `max_age_s` older than the pose (else the step is
//! skipped and counted: a controller acting on a dead sensor is worse than one that waits).

use epuck_interfaces::msg::epuck::{NeighbourReading, Observation, RelativeLocalisation};
use epuck_interfaces::msg::nav_msgs::Odometry;
use epuck_interfaces::msg::sensor_msgs::{Illuminance, Range};
use epuck_interfaces::msg::std_msgs::Header;
use epuck_interfaces::msg::tf2_msgs::TFMessage;
use epuck_interfaces::proximity::range_to_raw;
use epuck_interfaces::robot::{EpuckGeometry, PROXIMITY_SENSORS, Pose2, wrap_angle};
use serde::Serialize;

use crate::ProximityConfig;
use crate::node::core::convert::{RobotFrames, body_transform, tf_static};

/// What the relay refuses (logged and counted by the shell; the relay goes on).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Rejection {
    #[error("odometry without a usable pose ({0:?})")]
    Odometry(epuck_interfaces::msg::nav_msgs::InvalidOdometry),
    #[error("ps{sensor}: range is NaN (REP 117: an invalid reading)")]
    Range { sensor: usize },
    #[error("intensity {0} is not finite")]
    Intensity(f64),
    #[error("relative_localisation: reading of robot {0} has a non-finite range or bearing")]
    Neighbour(u32),
    #[error("{what}: stamp is not a valid time")]
    Stamp { what: &'static str },
}

/// What the relay did, printed at exit: what [`RelayCore`] counted, and what the shell
/// counted around it.
#[derive(Debug, Clone, Default, Serialize)]
pub struct Summary {
    #[serde(flatten)]
    pub counters: RelayCounters,
    /// Samples that did not decode.
    pub malformed_messages: u64,
    pub write_errors: u64,
    /// `max_age_s` changes taken from parameter clients.
    pub ros_parameter_changes: u64,
}

/// What [`RelayCore`] counts.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize)]
pub struct RelayCounters {
    pub observations: u64,
    /// Odometry that came before every proximity sensor and the intensity had reported once.
    pub waiting_for_sensors: u64,
    /// Odometry skipped because a proximity or intensity reading was older than `max_age_s`.
    pub stale_sensors: u64,
    pub rejected_odometry: u64,
    pub rejected_ranges: u64,
    pub rejected_intensity: u64,
    pub rejected_neighbours: u64,
}

/// A reading and its stamp in seconds.
#[derive(Debug, Clone, Copy)]
struct Stamped<T> {
    at_s: f64,
    value: T,
}

/// Assembles observations from the e-puck's sensor topics.
#[derive(Debug, Clone)]
pub struct RelayCore {
    /// The robot's frames in the swarm's TF tree (`<ns>/base_link`, `<ns>/ps<k>`).
    frames: RobotFrames,
    table: ProximityConfig,
    origin: Pose2,
    max_age_s: f64,
    proximity: [Option<Stamped<f64>>; PROXIMITY_SENSORS],
    intensity: Option<Stamped<f64>>,
    neighbours: Option<Stamped<Vec<NeighbourReading>>>,
    counters: RelayCounters,
}

fn stamp_s(header: &Header, what: &'static str) -> Result<f64, Rejection> {
    let t = header.stamp;
    if t.nanosec >= 1_000_000_000 {
        return Err(Rejection::Stamp { what });
    }
    Ok(t.as_secs_f64())
}

impl RelayCore {
    /// `frames`: the robot's frames in the swarm's TF tree (its observations are stamped
    /// with its `<ns>/base_link`, whatever frames the driver uses); `table`: the IR response
    /// used to turn `ps<k>` ranges back into raw values (the controller's obstacle
    /// threshold is in raw units); `origin`: the pose of the odometry frame in the arena
    /// frame (a real robot's odometry starts at its own power-on pose); `max_age_s`: how
    /// much older than the pose a reading may be.
    pub fn new(frames: RobotFrames, table: ProximityConfig, origin: Pose2, max_age_s: f64) -> Self {
        Self {
            frames,
            table,
            origin,
            max_age_s,
            proximity: [None; PROXIMITY_SENSORS],
            intensity: None,
            neighbours: None,
            counters: RelayCounters::default(),
        }
    }

    /// How much older than the pose a reading may be, from the next odometry on (the
    /// relay's writable ROS parameter `max_age_s`; the caller checks the value with
    /// [`check_max_age_s`](super::settings::check_max_age_s)).
    pub fn set_max_age_s(&mut self, max_age_s: f64) {
        self.max_age_s = max_age_s;
    }

    pub fn max_age_s(&self) -> f64 {
        self.max_age_s
    }

    pub fn counters(&self) -> &RelayCounters {
        &self.counters
    }

    /// `ps<sensor>`: the range in metres back to a raw value through the response table
    /// (`+∞` = nothing in range = the table's clear value; below the table's first
    /// distance, or `−∞`, saturates at contact).
    pub fn on_range(&mut self, sensor: usize, msg: &Range) -> Result<(), Rejection> {
        let reading = stamp_s(&msg.header, "ps").and_then(|at_s| {
            let range = f64::from(msg.range);
            if range.is_nan() || sensor >= PROXIMITY_SENSORS {
                return Err(Rejection::Range { sensor });
            }
            Ok(Stamped {
                at_s,
                value: range_to_raw(range, &self.table),
            })
        });
        match reading {
            Ok(r) => {
                self.proximity[sensor] = Some(r);
                Ok(())
            }
            Err(e) => {
                self.counters.rejected_ranges += 1;
                Err(e)
            }
        }
    }

    /// The perceived emission intensity (`illuminance`).
    pub fn on_intensity(&mut self, msg: &Illuminance) -> Result<(), Rejection> {
        let reading = stamp_s(&msg.header, "intensity").and_then(|at_s| {
            if msg.illuminance.is_finite() {
                Ok(Stamped {
                    at_s,
                    value: msg.illuminance,
                })
            } else {
                Err(Rejection::Intensity(msg.illuminance))
            }
        });
        match reading {
            Ok(r) => {
                self.intensity = Some(r);
                Ok(())
            }
            Err(e) => {
                self.counters.rejected_intensity += 1;
                Err(e)
            }
        }
    }

    /// What the range-and-bearing board sees. Optional: without it (or when it is older
    /// than `max_age_s`) observations have no neighbours, and the controller searches
    /// alone. A message with a non-finite range or bearing is refused whole.
    pub fn on_neighbours(&mut self, msg: &RelativeLocalisation) -> Result<(), Rejection> {
        let checked = stamp_s(&msg.header, "relative_localisation").and_then(|at_s| {
            match msg
                .neighbours
                .iter()
                .find(|n| !n.range_m.is_finite() || !n.bearing_rad.is_finite())
            {
                Some(bad) => Err(Rejection::Neighbour(bad.robot_id)),
                None => Ok(at_s),
            }
        });
        match checked {
            Ok(at_s) => {
                self.neighbours = Some(Stamped {
                    at_s,
                    value: msg.neighbours.clone(),
                });
                Ok(())
            }
            Err(e) => {
                self.counters.rejected_neighbours += 1;
                Err(e)
            }
        }
    }

    /// A pose update: the observation to publish, `None` while a sensor has not reported
    /// yet or is stale (counted).
    pub fn on_odometry(&mut self, msg: &Odometry) -> Result<Option<Observation>, Rejection> {
        let checked = stamp_s(&msg.header, "odom")
            .and_then(|at_s| Ok((at_s, msg.pose2().map_err(Rejection::Odometry)?)));
        let (at_s, local) = checked.inspect_err(|_| self.counters.rejected_odometry += 1)?;
        let (Some(intensity), true) = (self.intensity, self.proximity.iter().all(Option::is_some))
        else {
            self.counters.waiting_for_sensors += 1;
            return Ok(None);
        };
        let fresh = |t: f64| at_s - t <= self.max_age_s;
        let proximity: [Stamped<f64>; PROXIMITY_SENSORS] =
            std::array::from_fn(|k| self.proximity[k].expect("checked above"));
        if !fresh(intensity.at_s) || !proximity.iter().all(|p| fresh(p.at_s)) {
            self.counters.stale_sensors += 1;
            return Ok(None);
        }
        let neighbours = match &self.neighbours {
            Some(n) if fresh(n.at_s) => n.value.clone(),
            _ => Vec::new(),
        };
        let pose = self.in_arena(local);
        self.counters.observations += 1;
        Ok(Some(Observation {
            header: Header::new(msg.header.stamp, self.frames.base_link.clone()),
            x_m: pose.x_m,
            y_m: pose.y_m,
            heading_rad: pose.heading_rad,
            intensity: intensity.value,
            proximity: proximity.map(|p| p.value),
            neighbours,
        }))
    }

    /// The robot in the swarm's TF tree at `obs`, an observation this core made:
    /// `odom → <ns>/base_link` at the observation's pose and stamp (`/tf`).
    pub fn transform(&self, obs: &Observation) -> TFMessage {
        let pose = Pose2 {
            x_m: obs.x_m,
            y_m: obs.y_m,
            heading_rad: obs.heading_rad,
        };
        TFMessage {
            transforms: vec![body_transform(obs.header.stamp, &self.frames, pose)],
        }
    }

    /// The robot's sensors in the swarm's TF tree (`/tf_static`): `<ns>/base_link →
    /// <ns>/ps<k>` at `geometry`'s mounts, as the simulator publishes them.
    pub fn static_transforms(&self, geometry: &EpuckGeometry) -> TFMessage {
        tf_static(geometry, [&self.frames])
    }

    /// An odometry pose in the arena frame.
    fn in_arena(&self, p: Pose2) -> Pose2 {
        let (s, c) = self.origin.heading_rad.sin_cos();
        Pose2 {
            x_m: self.origin.x_m + c * p.x_m - s * p.y_m,
            y_m: self.origin.y_m + s * p.x_m + c * p.y_m,
            heading_rad: wrap_angle(self.origin.heading_rad + p.heading_rad),
        }
    }
}

#[cfg(test)]
mod tests {
    use std::f64::consts::FRAC_PI_2;

    use epuck_interfaces::msg::builtin_interfaces::Time;
    use epuck_interfaces::robot::VelocityCommand;

    use super::*;

    /// As the real e-puck driver stamps its messages: frames without a robot prefix.
    fn header(t: f64) -> Header {
        Header::new(Time::from_secs_f64(t), "base_link")
    }

    fn frames() -> RobotFrames {
        RobotFrames::new("/epuck_2")
    }

    fn odom(t: f64, x: f64, y: f64, yaw: f64) -> Odometry {
        Odometry::from_pose2(
            Header::new(Time::from_secs_f64(t), "odom"),
            "base_link",
            Pose2 {
                x_m: x,
                y_m: y,
                heading_rad: yaw,
            },
            VelocityCommand::default(),
        )
    }

    fn range(t: f64, r: f32) -> Range {
        Range {
            header: header(t),
            radiation_type: Range::INFRARED,
            range: r,
            ..Range::default()
        }
    }

    fn light(t: f64, v: f64) -> Illuminance {
        Illuminance {
            header: header(t),
            illuminance: v,
            variance: 0.0,
        }
    }

    fn ready(core: &mut RelayCore, t: f64) {
        for k in 0..PROXIMITY_SENSORS {
            core.on_range(k, &range(t, if k == 1 { 0.03 } else { f32::INFINITY }))
                .unwrap();
        }
        core.on_intensity(&light(t, 42.0)).unwrap();
    }

    #[test]
    fn waits_for_every_sensor_then_relays_the_latest_readings() {
        let table = ProximityConfig::default();
        let mut core = RelayCore::new(frames(), table.clone(), Pose2::default(), 0.5);
        assert_eq!(core.on_odometry(&odom(1.0, 0.1, 0.2, 0.3)), Ok(None));
        ready(&mut core, 1.0);
        let obs = core
            .on_odometry(&odom(1.0, 0.1, 0.2, 0.3))
            .unwrap()
            .unwrap();
        assert_eq!((obs.x_m, obs.y_m), (0.1, 0.2));
        assert!((obs.heading_rad - 0.3).abs() < 1e-12);
        assert_eq!(obs.intensity, 42.0);
        assert_eq!(obs.proximity[0], table.clear_value());
        assert_eq!(obs.proximity[1], table.response_at(f64::from(0.03f32)).0);
        assert_eq!(obs.header.stamp, Time::from_secs_f64(1.0));
        assert_eq!(obs.header.frame_id, "epuck_2/base_link");
        assert!(obs.neighbours.is_empty());
        let c = core.counters();
        assert_eq!((c.observations, c.waiting_for_sensors), (1, 1));
    }

    #[test]
    fn stale_sensors_skip_the_step_and_old_neighbours_are_dropped() {
        let mut core = RelayCore::new(frames(), ProximityConfig::default(), Pose2::default(), 0.5);
        ready(&mut core, 1.0);
        let seen = RelativeLocalisation {
            header: header(1.0),
            neighbours: vec![NeighbourReading {
                robot_id: 4,
                range_m: 0.3,
                bearing_rad: 0.1,
                intensity: 7.0,
                ..NeighbourReading::default()
            }],
        };
        core.on_neighbours(&seen).unwrap();
        let obs = core
            .on_odometry(&odom(1.4, 0.0, 0.0, 0.0))
            .unwrap()
            .unwrap();
        assert_eq!(obs.neighbours, seen.neighbours);
        core.on_intensity(&light(1.5, 43.0)).unwrap();
        // The ranges are 0.6 s old now.
        assert_eq!(core.on_odometry(&odom(1.6, 0.0, 0.0, 0.0)), Ok(None));
        assert_eq!(core.counters().stale_sensors, 1);
        for k in 0..PROXIMITY_SENSORS {
            core.on_range(k, &range(1.6, f32::INFINITY)).unwrap();
        }
        let obs = core
            .on_odometry(&odom(1.6, 0.0, 0.0, 0.0))
            .unwrap()
            .unwrap();
        assert_eq!(obs.intensity, 43.0);
        assert!(
            obs.neighbours.is_empty(),
            "the board's reading is 0.6 s old"
        );
    }

    #[test]
    fn bad_readings_are_refused_and_keep_the_last_good_one() {
        let mut core = RelayCore::new(frames(), ProximityConfig::default(), Pose2::default(), 0.5);
        ready(&mut core, 1.0);
        assert_eq!(
            core.on_range(3, &range(1.0, f32::NAN)),
            Err(Rejection::Range { sensor: 3 })
        );
        assert!(core.on_range(8, &range(1.0, 0.01)).is_err());
        assert!(core.on_intensity(&light(1.0, f64::INFINITY)).is_err());
        let mut nan = odom(1.0, 0.0, 0.0, 0.0);
        nan.pose.pose.position.x = f64::NAN;
        assert!(matches!(
            core.on_odometry(&nan),
            Err(Rejection::Odometry(_))
        ));
        let mut bad_stamp = light(1.0, 1.0);
        bad_stamp.header.stamp.nanosec = 2_000_000_000;
        assert!(core.on_intensity(&bad_stamp).is_err());
        let bad_board = RelativeLocalisation {
            header: header(1.0),
            neighbours: vec![NeighbourReading {
                robot_id: 9,
                range_m: f64::NAN,
                ..NeighbourReading::default()
            }],
        };
        assert_eq!(core.on_neighbours(&bad_board), Err(Rejection::Neighbour(9)));
        let obs = core
            .on_odometry(&odom(1.0, 0.0, 0.0, 0.0))
            .unwrap()
            .unwrap();
        assert_eq!(obs.intensity, 42.0);
        assert!(obs.proximity.iter().all(|p| p.is_finite()));
        let c = core.counters();
        assert_eq!(
            (
                c.rejected_ranges,
                c.rejected_intensity,
                c.rejected_odometry,
                c.rejected_neighbours
            ),
            (2, 2, 1, 1)
        );
    }

    #[test]
    fn odometry_is_placed_in_the_arena_by_the_origin() {
        let origin = Pose2 {
            x_m: 1.0,
            y_m: 2.0,
            heading_rad: FRAC_PI_2,
        };
        let mut core = RelayCore::new(frames(), ProximityConfig::default(), origin, 0.5);
        ready(&mut core, 0.0);
        let obs = core
            .on_odometry(&odom(0.0, 0.5, 0.0, FRAC_PI_2))
            .unwrap()
            .unwrap();
        assert!((obs.x_m - 1.0).abs() < 1e-12);
        assert!((obs.y_m - 2.5).abs() < 1e-12);
        assert!((obs.heading_rad - std::f64::consts::PI).abs() < 1e-12);
        // The robot in the swarm's TF tree: where its observation says, under its prefix.
        assert_eq!(obs.header.frame_id, "epuck_2/base_link");
        let tf = core.transform(&obs);
        let t = &tf.transforms[0];
        assert_eq!(t.header.frame_id, "odom");
        assert_eq!(t.child_frame_id, "epuck_2/base_link");
        assert_eq!(t.header.stamp, obs.header.stamp);
        assert!((t.transform.translation.x - 1.0).abs() < 1e-12);
        assert!((t.transform.translation.y - 2.5).abs() < 1e-12);
        assert!((t.transform.rotation.yaw().unwrap() - std::f64::consts::PI).abs() < 1e-12);
        let s = core.static_transforms(&EpuckGeometry::default());
        assert_eq!(s.transforms.len(), PROXIMITY_SENSORS);
        assert_eq!(s.transforms[7].child_frame_id, "epuck_2/ps7");
    }
}
