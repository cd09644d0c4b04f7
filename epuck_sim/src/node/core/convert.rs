//! World state → ROS 2 messages, and `cmd_vel` → velocity command: small pure functions,
//! unit-tested without DDS.
//!
//! Frames (REP 105, one TF tree on `/tf` and `/tf_static` for the whole swarm, robots told
//! apart by a frame prefix): the simulator's odometry is ground truth in the arena frame
//! (origin at the arena's corner, walls at x = 0, x = width, y = 0, y = height), which all
//! simulated robots share, so `odom` is one frame called `odom`; each robot's body is
//! `<ns>/base_link` and its IR sensors `<ns>/ps0`..`<ns>/ps7`, with `<ns>` the robot's
//! namespace without the leading `/` (e.g. `epuck_7/base_link`). `/tf` carries every
//! robot's `odom → <ns>/base_link` each step ([`tf`]), `/tf_static` the sensors'
//! `<ns>/base_link → <ns>/ps<k>` once ([`tf_static`]); the relay publishes a real robot
//! into the same tree.

use epuck_interfaces::msg::builtin_interfaces::{Duration as RosDuration, Time};
use epuck_interfaces::msg::epuck::{
    NeighbourReading, Observation, RelativeLocalisation, SwarmStatus,
};
use epuck_interfaces::msg::geometry_msgs::{
    Point, Pose, Quaternion, Transform, TransformStamped, Twist, Vector3,
};
use epuck_interfaces::msg::nav_msgs::Odometry;
use epuck_interfaces::msg::rosgraph_msgs::Clock;
use epuck_interfaces::msg::sensor_msgs::{Illuminance, Range};
use epuck_interfaces::msg::std_msgs::{ColorRGBA, Header};
use epuck_interfaces::msg::tf2_msgs::TFMessage;
use epuck_interfaces::msg::visualization_msgs::{Marker, MarkerArray};
use epuck_interfaces::proximity::IrInverse;
use epuck_interfaces::robot::{
    EpuckGeometry, PROXIMITY_SENSORS, Pose2, VelocityCommand, wrap_angle,
};

use super::lockstep::TwistError;
use super::session::Session;
use crate::World;

/// The shared arena/odometry frame.
pub const ODOM_FRAME: &str = "odom";

/// Sim time of the world's current step, exact in integer nanoseconds (step count times the
/// control step rounded to the nanosecond), so stamps never drift.
pub fn sim_time(world: &World) -> Time {
    let step_ns = (world.config().control_step_s * 1e9).round();
    if !(step_ns >= 0.0 && step_ns < i64::MAX as f64) {
        return Time::MAX;
    }
    i64::try_from(world.steps())
        .ok()
        .and_then(|steps| steps.checked_mul(step_ns as i64))
        .map_or(Time::MAX, Time::from_nanos)
}

pub fn clock(world: &World) -> Clock {
    Clock {
        clock: sim_time(world),
    }
}

/// Frame names of one robot, made once.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotFrames {
    pub base_link: String,
    pub ps: [String; PROXIMITY_SENSORS],
}

impl RobotFrames {
    /// Frames of the robot in namespace `namespace` (e.g. `/epuck_7`).
    pub fn new(namespace: &str) -> Self {
        let prefix = namespace.trim_start_matches('/');
        Self {
            base_link: format!("{prefix}/base_link"),
            ps: std::array::from_fn(|k| format!("{prefix}/ps{k}")),
        }
    }
}

/// `odom` of robot `i`: ground-truth pose in the arena frame and the body twist the wheels
/// actually produced in the last step (after saturation), covariances zero (unknown).
pub fn odometry(world: &World, i: usize, frames: &RobotFrames) -> Odometry {
    let geometry = &world.config().geometry;
    Odometry::from_pose2(
        Header::new(sim_time(world), ODOM_FRAME),
        frames.base_link.clone(),
        world.pose(i),
        geometry.twist(world.wheel_speeds(i)),
    )
}

/// Robot `frames`' body at `pose` in the `odom` (arena) frame: the moving transform
/// `odom → <ns>/base_link`.
pub fn body_transform(stamp: Time, frames: &RobotFrames, pose: Pose2) -> TransformStamped {
    TransformStamped {
        header: Header::new(stamp, ODOM_FRAME),
        child_frame_id: frames.base_link.clone(),
        transform: Transform::planar(pose.x_m, pose.y_m, pose.heading_rad),
    }
}

/// `/tf` of the current step: every robot's `odom → <ns>/base_link` at the pose its `odom`
/// message carries, stamped with the step's sim time. `frames[i]` are robot `i`'s.
pub fn tf(world: &World, frames: &[RobotFrames]) -> TFMessage {
    let stamp = sim_time(world);
    TFMessage {
        transforms: frames
            .iter()
            .enumerate()
            .map(|(i, f)| body_transform(stamp, f, world.pose(i)))
            .collect(),
    }
}

/// `/tf_static`: for each robot of `frames`, `<ns>/base_link → <ns>/ps<k>` at the IR
/// sensors' mounting poses (`proximity_mount_radius_m` from the centre at
/// `proximity_angles_rad`, x axis along the beam as REP 117 wants for a `Range`), in one
/// message (latched: a late TF listener gets them all). Static transforms have no time;
/// the stamp is 0.
pub fn tf_static<'a>(
    geometry: &EpuckGeometry,
    frames: impl IntoIterator<Item = &'a RobotFrames>,
) -> TFMessage {
    let r = geometry.proximity_mount_radius_m;
    let mut transforms = Vec::new();
    for f in frames {
        for (ps, &a) in f.ps.iter().zip(&geometry.proximity_angles_rad) {
            transforms.push(TransformStamped {
                header: Header::new(Time::default(), f.base_link.clone()),
                child_frame_id: ps.clone(),
                transform: Transform::planar(r * a.cos(), r * a.sin(), a),
            });
        }
    }
    TFMessage { transforms }
}

/// `intensity` of robot `i`: `illuminance` is the perceived emission intensity of §4.1
/// (η + Σ P/d², capped at the sensor's limit), variance 0 (unknown: the noise is |N(0, σ)|,
/// not Gaussian).
pub fn illuminance(world: &World, i: usize, frames: &RobotFrames) -> Illuminance {
    Illuminance {
        header: Header::new(sim_time(world), frames.base_link.clone()),
        illuminance: world.intensity(i),
        variance: 0.0,
    }
}

/// `ps0`..`ps7` of robot `i` as `sensor_msgs/Range` (INFRARED): the raw reading turned into
/// a distance from the sensor by [`IrInverse`]; `+∞` when nothing is in range. Without an
/// inverse (a user table that is not strictly decreasing) `range` is NaN, REP 117's
/// "invalid reading". `field_of_view` is 0: the simulated sensor is one ray. `variance` 0
/// (unknown).
pub fn proximity_ranges(
    world: &World,
    i: usize,
    inverse: Option<&IrInverse>,
    frames: &RobotFrames,
) -> [Range; PROXIMITY_SENSORS] {
    let stamp = sim_time(world);
    let raw = world.proximity(i);
    let table = &world.config().proximity;
    let (min_range, max_range) = match inverse {
        Some(inv) => (inv.min_range_m(), inv.max_range_m()),
        None => (
            table.response.first().map_or(0.0, |r| r[0]),
            table.range_m(),
        ),
    };
    std::array::from_fn(|k| Range {
        header: Header::new(stamp, frames.ps[k].clone()),
        radiation_type: Range::INFRARED,
        field_of_view: 0.0,
        min_range: min_range as f32,
        max_range: max_range as f32,
        range: inverse.map_or(f64::NAN, |inv| inv.distance_m(raw[k])) as f32,
        variance: 0.0,
    })
}

/// `relative_localisation` of robot `i`: every other robot within the board's hardware
/// range (`range_and_bearing.range_m`), in index order, with its id, centre distance,
/// bearing relative to `i`'s heading and its latest perceived intensity: the same readings
/// as `World::for_each_neighbour` (a unit test checks it), plus the ids.
/// `observation` of robot `i`: the controller's whole input in one message, with exactly
/// the values of `odom` (pose), `intensity`, the raw IR values behind `ps0`..`ps7`, and
/// `relative_localisation` (same readings, same order).
pub fn observation(world: &World, i: usize, frames: &RobotFrames) -> Observation {
    observation_with(world, i, relative_localisation(world, i, frames))
}

/// [`observation`] around the robot's [`relative_localisation`] of this step (a recording
/// writes both topics: the readings are computed once).
pub fn observation_with(
    world: &World,
    i: usize,
    localisation: RelativeLocalisation,
) -> Observation {
    let pose = world.pose(i);
    let RelativeLocalisation { header, neighbours } = localisation;
    Observation {
        header,
        x_m: pose.x_m,
        y_m: pose.y_m,
        heading_rad: pose.heading_rad,
        intensity: world.intensity(i),
        proximity: world.robot(i).observe().proximity,
        neighbours,
    }
}

pub fn relative_localisation(
    world: &World,
    i: usize,
    frames: &RobotFrames,
) -> RelativeLocalisation {
    let range = world.config().range_and_bearing.range_m;
    let range2 = range * range;
    let me = world.pose(i);
    let mut neighbours = Vec::new();
    for j in 0..world.robot_count() {
        if j == i {
            continue;
        }
        let other = world.pose(j);
        let (dx, dy) = (other.x_m - me.x_m, other.y_m - me.y_m);
        let d2 = dx * dx + dy * dy;
        if d2 <= range2 {
            let best = world.reported_best(j);
            neighbours.push(NeighbourReading {
                robot_id: j as u32,
                range_m: d2.sqrt(),
                bearing_rad: wrap_angle(dy.atan2(dx) - me.heading_rad),
                intensity: world.intensity(j),
                best_x_m: best.x_m,
                best_y_m: best.y_m,
                best_intensity: best.intensity,
            });
        }
    }
    RelativeLocalisation {
        header: Header::new(sim_time(world), frames.base_link.clone()),
        neighbours,
    }
}

/// Where the experiment stands at a step, besides the world: what `/swarm/status` says.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StatusFields {
    pub iteration: u64,
    pub evaluation: u32,
    pub targets_found_in_evaluation: u64,
    /// Sim seconds per wall second lately (0 when not measured, e.g. in a bag written in
    /// process, where no wall clock paces the steps).
    pub real_time_factor: f64,
}

impl StatusFields {
    /// The session's current step.
    pub fn of(session: &Session, real_time_factor: f64) -> Self {
        Self {
            iteration: session.iteration(),
            evaluation: session.evaluation_in_iteration(),
            targets_found_in_evaluation: session.targets_found_in_evaluation(),
            real_time_factor,
        }
    }
}

/// `/swarm/status` for the world's current step.
pub fn swarm_status(world: &World, fields: &StatusFields) -> SwarmStatus {
    SwarmStatus {
        stamp: sim_time(world),
        iteration: fields.iteration,
        evaluation: fields.evaluation,
        targets_found: world.targets_found(),
        targets_found_in_evaluation: fields.targets_found_in_evaluation,
        sim_time_s: world.time_s(),
        real_time_factor: if fields.real_time_factor.is_finite() {
            fields.real_time_factor
        } else {
            0.0
        },
    }
}

/// The velocity command of a `cmd_vel`: `linear.x` and `angular.z`, as the e-puck driver
/// reads them (the other components cannot be driven and are ignored). Non-finite values
/// are rejected; finite ones beyond the wheels' limits are saturated by the world
/// (`EpuckGeometry::wheel_speeds`, keeping the curvature).
pub fn command_from_twist(t: &Twist) -> Result<VelocityCommand, TwistError> {
    if t.linear.x.is_finite() && t.angular.z.is_finite() {
        Ok(VelocityCommand::from(t))
    } else {
        Err(TwistError::NonFinite)
    }
}

/// `/swarm/markers` for RViz, in the `odom` (arena) frame: the arena's walls (ns `arena`),
/// one cylinder per robot (ns `robots`, id = robot index) with an arrow for its heading
/// (ns `headings`), and one disc per target with the found radius (ns `targets`). Markers
/// last until replaced; a `DELETEALL` first clears targets of an earlier, larger set.
pub fn markers(world: &World) -> MarkerArray {
    let cfg = world.config();
    let stamp = sim_time(world);
    let header = || Header::new(stamp, ODOM_FRAME);
    let flat = |x: f64, y: f64, z: f64| Pose {
        position: Point::new(x, y, z),
        orientation: Quaternion::IDENTITY,
    };
    let base = |ns: &str, id: i32, r#type: i32| Marker {
        header: header(),
        ns: ns.into(),
        id,
        r#type,
        action: Marker::ADD,
        lifetime: RosDuration::ZERO,
        ..Marker::default()
    };
    let mut out = Vec::with_capacity(2 + 2 * world.robot_count() + world.targets().len());
    out.push(Marker {
        action: Marker::DELETEALL,
        ..base("targets", 0, Marker::SPHERE)
    });
    let (w, h) = (cfg.arena.width_m, cfg.arena.height_m);
    out.push(Marker {
        pose: flat(0.0, 0.0, 0.0),
        scale: Vector3::new(0.02, 0.0, 0.0),
        color: ColorRGBA::new(0.6, 0.6, 0.6, 1.0),
        points: [(0.0, 0.0), (w, 0.0), (w, h), (0.0, h), (0.0, 0.0)]
            .iter()
            .map(|&(x, y)| Point::new(x, y, 0.0))
            .collect(),
        ..base("arena", 0, Marker::LINE_STRIP)
    });
    let r = cfg.geometry.body_radius_m;
    for i in 0..world.robot_count() {
        let p = world.pose(i);
        out.push(Marker {
            pose: flat(p.x_m, p.y_m, 0.025),
            scale: Vector3::new(2.0 * r, 2.0 * r, 0.05),
            color: ColorRGBA::new(0.1, 0.5, 0.9, 1.0),
            ..base("robots", i as i32, Marker::CYLINDER)
        });
        out.push(Marker {
            pose: Pose {
                position: Point::new(p.x_m, p.y_m, 0.06),
                orientation: Quaternion::from_yaw(p.heading_rad),
            },
            scale: Vector3::new(2.0 * r, 0.01, 0.01),
            color: ColorRGBA::new(1.0, 1.0, 1.0, 1.0),
            ..base("headings", i as i32, Marker::ARROW)
        });
    }
    let found = cfg.emission.found_radius_m.max(0.01);
    for (t, target) in world.targets().iter().enumerate() {
        out.push(Marker {
            pose: flat(target.x_m, target.y_m, 0.005),
            scale: Vector3::new(2.0 * found, 2.0 * found, 0.01),
            color: ColorRGBA::new(1.0, 0.6, 0.0, 0.8),
            ..base("targets", t as i32, Marker::CYLINDER)
        });
    }
    MarkerArray { markers: out }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::BetweenEvaluations;
    use crate::ProximityConfig;
    use crate::WorldConfig;
    use crate::{Scenario, Target};
    use epuck_interfaces::robot::{NeighbourSensor, Pose2};

    fn world(robots: usize, seed: u64) -> World {
        World::new(
            WorldConfig {
                robots,
                ..WorldConfig::default()
            },
            3,
            10.0,
            seed,
        )
        .unwrap()
    }

    #[test]
    fn stamps_count_steps_exactly() {
        let mut w = world(2, 1);
        assert_eq!(sim_time(&w), Time::ZERO);
        for _ in 0..1875 {
            w.step(&[VelocityCommand::STOP; 2]).unwrap();
        }
        assert_eq!(sim_time(&w), Time::new(120, 0));
        assert_eq!(clock(&w).clock, Time::new(120, 0));
    }

    #[test]
    fn tf_carries_each_robot_at_its_odometry_pose_and_the_sensors_at_their_mounts() {
        let mut w = world(3, 7);
        let spin = VelocityCommand {
            linear_m_s: 0.1,
            angular_rad_s: 1.0,
        };
        for _ in 0..20 {
            w.step(&[spin; 3]).unwrap();
        }
        let frames: Vec<RobotFrames> = (0..3)
            .map(|i| RobotFrames::new(&format!("/epuck_{i}")))
            .collect();
        let m = tf(&w, &frames);
        assert_eq!(m.transforms.len(), 3);
        for (i, t) in m.transforms.iter().enumerate() {
            let o = odometry(&w, i, &frames[i]);
            assert_eq!(t.header, o.header, "same stamp, parent frame odom");
            assert_eq!(t.child_frame_id, o.child_frame_id);
            let p = &o.pose.pose;
            assert_eq!(t.transform.translation.x, p.position.x);
            assert_eq!(t.transform.translation.y, p.position.y);
            assert_eq!(t.transform.rotation, p.orientation);
        }
        let g = EpuckGeometry::default();
        let s = tf_static(&g, &frames);
        assert_eq!(s.transforms.len(), 3 * PROXIMITY_SENSORS);
        let ps3 = &s.transforms[PROXIMITY_SENSORS + 3];
        assert_eq!(ps3.header.frame_id, "epuck_1/base_link");
        assert_eq!(ps3.child_frame_id, "epuck_1/ps3");
        let a = g.proximity_angles_rad[3];
        assert!((ps3.transform.translation.x - 0.035 * a.cos()).abs() < 1e-15);
        assert!((ps3.transform.translation.y - 0.035 * a.sin()).abs() < 1e-15);
        assert!((ps3.transform.rotation.yaw().unwrap() - a).abs() < 1e-12);
        // Every frame a robot's messages carry is in the tree.
        let children: Vec<&str> = m
            .transforms
            .iter()
            .chain(&s.transforms)
            .map(|t| t.child_frame_id.as_str())
            .collect();
        for f in &frames {
            assert!(children.contains(&f.base_link.as_str()));
            assert!(f.ps.iter().all(|p| children.contains(&p.as_str())));
        }
    }

    #[test]
    fn odometry_is_the_ground_truth_pose_and_wheel_twist() {
        let mut w = world(3, 2);
        let cmd = VelocityCommand {
            linear_m_s: 0.05,
            angular_rad_s: 0.5,
        };
        w.step(&[cmd, VelocityCommand::STOP, VelocityCommand::STOP])
            .unwrap();
        let frames = RobotFrames::new("/epuck_0");
        let o = odometry(&w, 0, &frames);
        assert_eq!(o.header.frame_id, "odom");
        assert_eq!(o.child_frame_id, "epuck_0/base_link");
        assert_eq!(o.header.stamp, Time::new(0, 64_000_000));
        let p = w.pose(0);
        let back = o.pose2().unwrap();
        assert_eq!((back.x_m, back.y_m), (p.x_m, p.y_m));
        assert!((back.heading_rad - p.heading_rad).abs() < 1e-12);
        assert!((o.twist.twist.linear.x - 0.05).abs() < 1e-12);
        assert!((o.twist.twist.angular.z - 0.5).abs() < 1e-12);
        assert!(o.pose.covariance.iter().all(|&c| c == 0.0));
    }

    #[test]
    fn illuminance_is_the_perceived_intensity() {
        let w = world(4, 3);
        let frames = RobotFrames::new("/swarm/epuck_2");
        let m = illuminance(&w, 2, &frames);
        assert_eq!(m.illuminance, w.intensity(2));
        assert_eq!(m.header.frame_id, "swarm/epuck_2/base_link");
    }

    #[test]
    fn a_table_without_inverse_gives_nan_ranges() {
        let mut table = ProximityConfig::default();
        table.response[3][1] = 3000.0; // no longer decreasing: no inverse (crate::proximity)
        assert!(IrInverse::new(&table).is_none());
        let mut cfg = WorldConfig {
            robots: 1,
            ..WorldConfig::default()
        };
        cfg.proximity = table;
        let w = World::new(cfg, 0, 10.0, 1).unwrap();
        let r = proximity_ranges(&w, 0, None, &RobotFrames::new("/epuck_0"));
        assert!(r.iter().all(|m| m.range.is_nan()));
        assert!(r.iter().all(|m| m.max_range == 0.07_f32));
    }

    #[test]
    fn a_robot_facing_a_wall_sees_it_on_its_front_sensors_only() {
        let mut w = world(1, 4);
        // Facing the wall x = 0 from 0.037 + 0.02 m: the front sensors (ps0 at −15°, ps7 at
        // +15°) are ≈ 0.02 m from it along their rays, the back ones see nothing.
        w.set_pose(
            0,
            Pose2 {
                x_m: 0.057,
                y_m: 2.0,
                heading_rad: std::f64::consts::PI,
            },
        );
        let inv = IrInverse::new(&w.config().proximity).unwrap();
        let r = proximity_ranges(&w, 0, Some(&inv), &RobotFrames::new("/epuck_0"));
        assert_eq!(r[0].header.frame_id, "epuck_0/ps0");
        assert!(r.iter().all(|m| m.radiation_type == Range::INFRARED));
        for k in [0, 7] {
            let d = r[k].range;
            // The ray from the mount point (0.035 m out at ±15°) to the wall, with noise.
            let expect = (0.057 - 0.035 * (15f64.to_radians()).cos()) / 15f64.to_radians().cos();
            assert!((d as f64 - expect).abs() < 0.004, "ps{k}: {d} vs {expect}");
        }
        for k in [3, 4] {
            assert_eq!(r[k].range, f32::INFINITY, "ps{k} looks away from the wall");
        }
    }

    #[test]
    fn relative_localisation_matches_the_worlds_sensor_and_names_robots() {
        let mut cfg = WorldConfig {
            robots: 20,
            ..WorldConfig::default()
        };
        cfg.range_and_bearing.range_m = 1.5;
        let w = World::new(cfg, 3, 10.0, 7).unwrap();
        let frames = RobotFrames::new("/epuck_5");
        let m = relative_localisation(&w, 5, &frames);
        let mut expected = Vec::new();
        w.robot(5)
            .for_each_within(f64::INFINITY, &mut |r| expected.push(r));
        assert_eq!(m.neighbours.len(), expected.len());
        assert!(
            m.neighbours.len() < 19,
            "the 1.5-m range must exclude someone"
        );
        for (got, want) in m.neighbours.iter().zip(&expected) {
            assert_eq!(got.range_m, want.range_m);
            assert_eq!(got.bearing_rad, want.bearing_rad);
            assert_eq!(got.intensity, w.intensity(got.robot_id as usize));
            assert_eq!(got.intensity, want.intensity);
            assert_eq!(
                (got.best_x_m, got.best_y_m, got.best_intensity),
                (want.best.x_m, want.best.y_m, want.best.intensity)
            );
            assert_eq!(want.best, w.reported_best(got.robot_id as usize));
            assert_ne!(got.robot_id, 5);
            let o = w.pose(got.robot_id as usize);
            let me = w.pose(5);
            assert!(((o.x_m - me.x_m).hypot(o.y_m - me.y_m) - got.range_m).abs() < 1e-12);
        }
        assert!(
            m.neighbours
                .windows(2)
                .all(|p| p[0].robot_id < p[1].robot_id)
        );
    }

    #[test]
    fn swarm_status_reports_the_session() {
        let mut s = Session::new(
            WorldConfig {
                robots: 1,
                ..WorldConfig::default()
            },
            epuck_interfaces::schedule::Schedule::new(
                10,
                100,
                epuck_interfaces::config::EvaluationOrder::PersonalBestFirst,
                BetweenEvaluations::Keep,
                Scenario::paper_static(),
            )
            .unwrap(),
            3,
        )
        .unwrap();
        for _ in 0..25 {
            s.step(&[VelocityCommand::STOP]).unwrap();
        }
        let p = s.world().pose(0);
        s.world_mut().set_target(
            0,
            Target {
                x_m: p.x_m,
                y_m: p.y_m,
                power: 10.0,
            },
        );
        s.step(&[VelocityCommand::STOP]).unwrap();
        let st = swarm_status(s.world(), &StatusFields::of(&s, f64::NAN));
        assert_eq!(st.iteration, 1);
        assert_eq!(st.evaluation, 0);
        assert!(st.targets_found >= 1 && st.targets_found_in_evaluation >= 1);
        assert_eq!(st.stamp, Time::from_nanos(26 * 64_000_000));
        assert!((st.sim_time_s - 26.0 * 0.064).abs() < 1e-12);
        assert_eq!(st.real_time_factor, 0.0);
    }

    #[test]
    fn twists_are_checked() {
        let mut t = Twist::default();
        t.linear.x = 0.1;
        t.angular.z = -1.0;
        t.linear.y = f64::NAN; // not driven, ignored
        assert_eq!(
            command_from_twist(&t),
            Ok(VelocityCommand {
                linear_m_s: 0.1,
                angular_rad_s: -1.0
            })
        );
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let mut a = t;
            a.linear.x = bad;
            assert_eq!(command_from_twist(&a), Err(TwistError::NonFinite));
            let mut b = t;
            b.angular.z = bad;
            assert_eq!(command_from_twist(&b), Err(TwistError::NonFinite));
        }
        // Huge but finite: accepted here, saturated by the wheels.
        t.linear.x = 1e300;
        assert!(command_from_twist(&t).is_ok());
    }

    #[test]
    fn markers_show_arena_robots_and_targets() {
        let w = world(4, 9);
        let m = markers(&w);
        let count = |ns: &str| {
            m.markers
                .iter()
                .filter(|k| k.ns == ns && k.action == Marker::ADD)
                .count()
        };
        assert_eq!(count("robots"), 4);
        assert_eq!(count("headings"), 4);
        assert_eq!(count("targets"), 3);
        assert_eq!(count("arena"), 1);
        assert_eq!(m.markers[0].action, Marker::DELETEALL);
        assert!(m.markers.iter().all(|k| k.header.frame_id == "odom"));
        let r2 = m
            .markers
            .iter()
            .find(|k| k.ns == "robots" && k.id == 2)
            .unwrap();
        assert_eq!(r2.pose.position.x, w.pose(2).x_m);
    }
}
