//! Behaviour tests against a tiny kinematic world: unicycle integration of the commands
//! with dt = 0.064 s, observations built from the world state.

use super::*;
use epuck_interfaces::config::NeighbourComparison;
use epuck_interfaces::robot::{NeighbourReading, NeighbourSensor};
use rand::SeedableRng;
use rand::rand_core::TryRng;
use rand_pcg::Pcg64Mcg;
use std::cell::Cell;
use std::convert::Infallible;

const DT: f64 = 0.064;

/// An RNG that counts how many words were drawn from it.
struct CountingRng {
    inner: Pcg64Mcg,
    draws: usize,
}

impl CountingRng {
    fn new(seed: u64) -> Self {
        Self {
            inner: Pcg64Mcg::seed_from_u64(seed),
            draws: 0,
        }
    }
}

impl TryRng for CountingRng {
    type Error = Infallible;
    fn try_next_u32(&mut self) -> Result<u32, Infallible> {
        self.draws += 1;
        Ok(self.inner.next_u32())
    }
    fn try_next_u64(&mut self) -> Result<u64, Infallible> {
        self.draws += 1;
        Ok(self.inner.next_u64())
    }
    fn try_fill_bytes(&mut self, dst: &mut [u8]) -> Result<(), Infallible> {
        self.draws += 1;
        self.inner.fill_bytes(dst);
        Ok(())
    }
}

/// A sensor that reports every reading regardless of range (a sloppy sensor) and records
/// the range it was asked for and how often.
struct RecordingSensor<'a> {
    readings: Vec<NeighbourReading>,
    calls: &'a Cell<usize>,
    asked: &'a Cell<Option<f64>>,
}

impl NeighbourSensor for RecordingSensor<'_> {
    fn for_each_within(&self, max_range_m: f64, visit: &mut dyn FnMut(NeighbourReading)) {
        self.calls.set(self.calls.get() + 1);
        self.asked.set(Some(max_range_m));
        for r in &self.readings {
            visit(*r);
        }
    }
}

/// Kinematic world: one robot, static neighbours at world positions, an intensity field.
struct World {
    pose: Pose2,
    intensity: Box<dyn Fn(&Pose2) -> f64>,
    proximity: ProximityReadings,
    /// (x, y, shared intensity)
    neighbours: Vec<(f64, f64, f64)>,
    queries: Cell<usize>,
    asked: Cell<Option<f64>>,
}

impl World {
    fn new(heading: f64, intensity: impl Fn(&Pose2) -> f64 + 'static) -> Self {
        Self {
            pose: Pose2 {
                x_m: 0.0,
                y_m: 0.0,
                heading_rad: heading,
            },
            intensity: Box::new(intensity),
            proximity: [0.0; 8],
            neighbours: vec![],
            queries: Cell::new(0),
            asked: Cell::new(None),
        }
    }

    fn readings(&self) -> Vec<NeighbourReading> {
        self.neighbours
            .iter()
            .enumerate()
            .map(|(id, &(x, y, intensity))| {
                let (dx, dy) = (x - self.pose.x_m, y - self.pose.y_m);
                NeighbourReading {
                    robot_id: id as u32,
                    range_m: dx.hypot(dy),
                    bearing_rad: wrap_angle(dy.atan2(dx) - self.pose.heading_rad),
                    intensity,
                    best: Default::default(),
                }
            })
            .collect()
    }

    /// Observe, step the controller, integrate the command for one control period.
    fn tick(&mut self, ctrl: &mut SearchController, rng: &mut CountingRng) -> VelocityCommand {
        let cmd = {
            let sensor = RecordingSensor {
                readings: self.readings(),
                calls: &self.queries,
                asked: &self.asked,
            };
            let obs = Observation {
                pose: self.pose,
                intensity: (self.intensity)(&self.pose),
                proximity: self.proximity,
                neighbours: &sensor,
            };
            ctrl.step(&obs, rng)
        };
        let h = self.pose.heading_rad;
        self.pose.x_m += cmd.linear_m_s * h.cos() * DT;
        self.pose.y_m += cmd.linear_m_s * h.sin() * DT;
        self.pose.heading_rad = wrap_angle(h + cmd.angular_rad_s * DT);
        cmd
    }
}

fn params(step: f64, rl: f64, cw: f64, ccw: f64) -> SearchParams {
    SearchParams {
        step_size_m: step,
        rl_range_m: rl,
        cw_limit_rad: cw,
        ccw_limit_rad: ccw,
    }
}

/// Most tests trigger a bearing choice with an unchanged intensity, so they use the strict
/// reading (equal counts as lower); the default (equal keeps the bearing) has its own test.
fn controller(p: SearchParams) -> SearchController {
    let config = ControllerConfig {
        keep_bearing_on_equal: false,
        ..ControllerConfig::default()
    };
    SearchController::try_new(config, p).unwrap()
}

/// `&[NeighbourReading]` cannot coerce to `&dyn NeighbourSensor` (the slice is unsized), so
/// wrap it; the wrapper delegates to the interface crate's slice implementation.
struct SliceSensor<'a>(&'a [NeighbourReading]);

static NONE: SliceSensor<'static> = SliceSensor(&[]);

impl NeighbourSensor for SliceSensor<'_> {
    fn for_each_within(&self, max_range_m: f64, visit: &mut dyn FnMut(NeighbourReading)) {
        self.0.for_each_within(max_range_m, visit);
    }
}

fn obs_at<'a>(
    x: f64,
    heading: f64,
    intensity: f64,
    neighbours: &'a SliceSensor<'a>,
) -> Observation<'a> {
    Observation {
        pose: Pose2 {
            x_m: x,
            y_m: 0.0,
            heading_rad: heading,
        },
        intensity,
        proximity: [0.0; 8],
        neighbours,
    }
}

/// Reset, start a step at x = 0, then observe at x = 1 m (past any step size <= 1 m) so
/// the second observation is a step end.
fn decide(
    ctrl: &mut SearchController,
    heading: f64,
    start_intensity: f64,
    end_intensity: f64,
    neighbours: &[NeighbourReading],
    rng: &mut CountingRng,
) -> VelocityCommand {
    let sensor = SliceSensor(neighbours);
    ctrl.reset();
    ctrl.step(&obs_at(0.0, heading, start_intensity, &sensor), rng);
    ctrl.step(&obs_at(1.0, heading, end_intensity, &sensor), rng)
}

fn reading(range: f64, bearing: f64, intensity: f64) -> NeighbourReading {
    NeighbourReading {
        robot_id: 1,
        range_m: range,
        bearing_rad: bearing,
        intensity,
        best: Default::default(),
    }
}

#[test]
fn keeps_bearing_while_intensity_rises() {
    let h0 = 0.3;
    let mut world = World::new(h0, move |p| {
        10.0 + 100.0 * (p.x_m * h0.cos() + p.y_m * h0.sin())
    });
    // A better neighbour in range must not matter: the sensor is not even asked.
    world.neighbours.push((0.0, 1.0, 1e6));
    let mut ctrl = controller(params(0.2, 3.0, 1.0, 1.0));
    let mut rng = CountingRng::new(1);
    let v = ctrl.config().forward_speed_m_s;
    for _ in 0..250 {
        let cmd = world.tick(&mut ctrl, &mut rng);
        assert_eq!(
            cmd,
            VelocityCommand {
                linear_m_s: v,
                angular_rad_s: 0.0
            }
        );
        assert_eq!(ctrl.phase(), Phase::Forward);
    }
    assert!((world.pose.heading_rad - h0).abs() < 1e-12);
    assert!((ctrl.bearing_rad() - h0).abs() < 1e-12);
    let s = ctrl.stats();
    assert!(s.steps_completed >= 8, "{s:?}");
    assert_eq!(s.bearings_kept, s.steps_completed);
    assert_eq!(ctrl.last_decision(), Some(Decision::KeepBearing));
    assert_eq!(rng.draws, 0);
    assert_eq!(world.queries.get(), 0);
}

#[test]
fn turns_toward_higher_intensity_neighbour_in_range() {
    let mut world = World::new(0.0, |_| 50.0);
    world.neighbours = vec![
        (0.3, -0.4, 40.0), // lower: ignored although closest
        (0.0, -1.0, 50.0), // equal: not strictly higher, ignored
        (1.0, 1.2, 80.0),  // the best in range
        (0.6, 0.6, 70.0),  // higher but not the highest
    ];
    let mut ctrl = controller(params(0.3, 2.0, 0.0, 0.0));
    let mut rng = CountingRng::new(2);
    let mut decision_pose = None;
    for _ in 0..100 {
        let before = world.pose;
        world.tick(&mut ctrl, &mut rng);
        if ctrl.phase() == Phase::Turning {
            decision_pose = Some(before);
            break;
        }
    }
    let p = decision_pose.expect("no step end");
    let rel = (1.2 - p.y_m).atan2(1.0 - p.x_m) - p.heading_rad;
    let expected = wrap_angle(p.heading_rad + rel);
    assert!((ctrl.bearing_rad() - expected).abs() < 1e-9);
    match ctrl.last_decision() {
        Some(Decision::TowardNeighbour {
            relative_bearing_rad,
            intensity,
            ..
        }) => {
            assert!((relative_bearing_rad - rel).abs() < 1e-9);
            assert_eq!(intensity, 80.0);
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(world.asked.get(), Some(2.0));
    assert_eq!(world.queries.get(), 1);
    assert_eq!(rng.draws, 0);

    // Turn in place without overshoot, then drive on the bearing.
    let initial_err = wrap_angle(expected - world.pose.heading_rad);
    assert!(initial_err > 0.5);
    for _ in 0..10 {
        let cmd = world.tick(&mut ctrl, &mut rng);
        let err = wrap_angle(expected - world.pose.heading_rad);
        assert!(err >= -1e-9, "overshoot: {err}");
        if ctrl.phase() == Phase::Forward {
            assert!(cmd.linear_m_s > 0.0);
            break;
        }
        assert_eq!(cmd.linear_m_s, 0.0);
    }
    assert_eq!(ctrl.phase(), Phase::Forward);
    assert!(wrap_angle(expected - world.pose.heading_rad).abs() <= 0.02);
}

#[test]
fn picks_highest_neighbour_first_on_ties() {
    let mut ctrl = controller(params(0.5, 2.0, 0.5, 0.5));
    let mut rng = CountingRng::new(3);
    let readings = [
        reading(1.0, 0.5, 60.0),
        reading(1.0, -0.7, 90.0),
        reading(1.5, 2.0, 90.0),
        reading(0.5, 1.0, 70.0),
    ];
    decide(&mut ctrl, 0.4, 50.0, 50.0, &readings, &mut rng);
    assert!((ctrl.bearing_rad() - (0.4 - 0.7)).abs() < 1e-12);
    assert_eq!(rng.draws, 0);
    assert_eq!(ctrl.stats().toward_neighbour, 1);
}

#[test]
fn ignores_neighbours_outside_range_or_not_better() {
    let mut ctrl = controller(params(0.5, 1.0, 0.0, 0.0));
    let mut rng = CountingRng::new(4);
    let calls = Cell::new(0);
    let asked = Cell::new(None);
    let sensor = RecordingSensor {
        // The sensor is sloppy and reports everything: the controller must still only use
        // robots with range <= RL_RANGE.
        readings: vec![
            reading(1.5, 0.3, 200.0), // outside RL_RANGE
            reading(0.4, -0.3, 10.0), // lower than own
            reading(0.6, 1.1, 30.0),  // equal to own current intensity
            reading(f64::NAN, 1.0, 500.0),
            reading(0.5, f64::NAN, 500.0),
            reading(0.5, 0.2, f64::NAN),
        ],
        calls: &calls,
        asked: &asked,
    };
    let h = 0.25;
    ctrl.step(
        &Observation {
            neighbours: &sensor,
            ..obs_at(0.0, h, 40.0, &NONE)
        },
        &mut rng,
    );
    assert_eq!(calls.get(), 0, "queried outside a step end");
    let cmd = ctrl.step(
        &Observation {
            neighbours: &sensor,
            ..obs_at(1.0, h, 30.0, &NONE)
        },
        &mut rng,
    );
    assert_eq!(calls.get(), 1);
    assert_eq!(asked.get(), Some(1.0));
    // Both limits 0: exactly 180°, and exactly one random draw.
    assert!((ctrl.bearing_rad() - wrap_angle(h + PI)).abs() < 1e-12);
    assert_eq!(
        ctrl.last_decision(),
        Some(Decision::Random { offset_rad: 0.0 })
    );
    assert_eq!(rng.draws, 1);
    assert_eq!(ctrl.phase(), Phase::Turning);
    assert_eq!(cmd.linear_m_s, 0.0);
    assert!((cmd.angular_rad_s.abs() - ctrl.config().turn_speed_rad_s).abs() < 1e-12);
}

#[test]
fn neighbour_exactly_at_rl_range_counts() {
    let mut ctrl = controller(params(0.5, 1.0, 0.0, 0.0));
    let mut rng = CountingRng::new(5);
    decide(
        &mut ctrl,
        0.0,
        50.0,
        50.0,
        &[reading(1.0, -1.0, 60.0)],
        &mut rng,
    );
    assert!((ctrl.bearing_rad() + 1.0).abs() < 1e-12);
}

#[test]
fn random_bearings_fall_inside_asymmetric_arc() {
    let (cw, ccw) = (0.3, 1.0);
    let mut ctrl = controller(params(0.5, 2.0, cw, ccw));
    let mut rng = CountingRng::new(6);
    let n = 4000;
    let (mut lo, mut hi, mut negative) = (f64::MAX, f64::MIN, 0usize);
    for i in 0..n {
        let h = wrap_angle(i as f64 * 0.37);
        let draws = rng.draws;
        decide(&mut ctrl, h, 50.0, 40.0, &[], &mut rng);
        assert_eq!(rng.draws - draws, 1, "exactly one draw per random bearing");
        // Offset from straight behind, CCW positive.
        let offset = wrap_angle(ctrl.bearing_rad() - h - PI);
        assert!(
            (-cw - 1e-9..=ccw + 1e-9).contains(&offset),
            "offset {offset} outside [-{cw}, {ccw}]"
        );
        match ctrl.last_decision() {
            Some(Decision::Random { offset_rad }) => assert!((offset_rad - offset).abs() < 1e-9),
            other => panic!("{other:?}"),
        }
        lo = lo.min(offset);
        hi = hi.max(offset);
        negative += usize::from(offset < 0.0);
    }
    assert!(lo < -cw + 0.02, "CW end not approached: {lo}");
    assert!(hi > ccw - 0.02, "CCW end not approached: {hi}");
    // Uniform over the arc: the clockwise share is cw / (cw + ccw) ≈ 0.23.
    let share = negative as f64 / n as f64;
    assert!((share - cw / (cw + ccw)).abs() < 0.04, "{share}");
}

#[test]
fn step_length_matches_step_size() {
    let mut world = World::new(0.0, |_| 50.0);
    let mut ctrl = controller(params(0.5, 0.0, 0.0, 0.0));
    let mut rng = CountingRng::new(7);
    let per_tick = ctrl.config().forward_speed_m_s * DT;
    let mut step_start = world.pose;
    let mut lengths = vec![];
    let mut was_forward = true;
    for _ in 0..400 {
        let before = world.pose;
        world.tick(&mut ctrl, &mut rng);
        let forward = ctrl.phase() == Phase::Forward;
        if was_forward && !forward {
            lengths.push((before.x_m - step_start.x_m).hypot(before.y_m - step_start.y_m));
        }
        if !was_forward && forward {
            step_start = before;
        }
        was_forward = forward;
    }
    assert!(lengths.len() >= 3, "{lengths:?}");
    for l in lengths {
        assert!(l >= 0.5 - 1e-9 && l <= 0.5 + per_tick + 1e-9, "step {l}");
    }
}

#[test]
fn avoids_wall_ahead() {
    let mut rng = CountingRng::new(8);
    let turn = ControllerConfig::default().turn_speed_rad_s;
    let check = |prox: [f64; 8], expected_angular: f64| {
        let mut ctrl = controller(params(0.5, 1.0, 0.5, 0.5));
        let mut rng = CountingRng::new(9);
        let obs = Observation {
            proximity: prox,
            ..obs_at(0.0, 0.0, 10.0, &NONE)
        };
        let cmd = ctrl.step(&obs, &mut rng);
        assert_eq!(cmd.linear_m_s, 0.0, "{prox:?}");
        assert_eq!(cmd.angular_rad_s, expected_angular, "{prox:?}");
        assert_eq!(ctrl.phase(), Phase::Avoiding);
        assert_eq!(rng.draws, 0);
    };
    // Wall dead ahead: symmetric, turns (counter-clockwise by convention).
    check([1000.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1000.0], turn);
    // More on the left (ps5..ps7) → clockwise.
    check([100.0, 200.0, 300.0, 0.0, 0.0, 600.0, 800.0, 900.0], -turn);
    // Mirror image → counter-clockwise.
    check([900.0, 800.0, 600.0, 0.0, 0.0, 300.0, 200.0, 100.0], turn);
    // Only a side sensor above threshold still counts.
    check([0.0, 0.0, 0.0, 0.0, 0.0, 400.0, 0.0, 0.0], -turn);

    // Rear sensors are ignored while driving forward.
    let mut ctrl = controller(params(0.5, 1.0, 0.5, 0.5));
    let obs = Observation {
        proximity: [0.0, 0.0, 0.0, 3000.0, 3000.0, 0.0, 0.0, 0.0],
        ..obs_at(0.0, 0.0, 10.0, &NONE)
    };
    let cmd = ctrl.step(&obs, &mut rng);
    assert!(cmd.linear_m_s > 0.0);
    assert_eq!(ctrl.phase(), Phase::Forward);
    // Just at the threshold is not an obstacle (strictly above).
    let obs = Observation {
        proximity: [150.0; 8],
        ..obs_at(0.0, 0.0, 10.0, &NONE)
    };
    assert!(ctrl.step(&obs, &mut rng).linear_m_s > 0.0);
}

#[test]
fn avoidance_keeps_distance_and_adopts_heading_as_bearing() {
    let mut world = World::new(0.0, |_| 50.0);
    let mut ctrl = controller(params(0.5, 0.0, 0.0, 0.0));
    let mut rng = CountingRng::new(10);
    while world.pose.x_m < 0.2 {
        world.tick(&mut ctrl, &mut rng);
    }
    let per_tick = ctrl.config().forward_speed_m_s * DT;
    world.proximity = [100.0, 200.0, 300.0, 0.0, 0.0, 600.0, 800.0, 900.0];
    let mut travelled = 0.0;
    for i in 0..5 {
        let cmd = world.tick(&mut ctrl, &mut rng);
        assert_eq!(cmd.linear_m_s, 0.0);
        assert!(cmd.angular_rad_s < 0.0);
        if i == 0 {
            // This observation still includes the last forward motion.
            travelled = ctrl.travelled_m();
            assert!((travelled - world.pose.x_m).abs() < 1e-9);
            assert!(travelled >= 0.2);
        }
        if i == 2 {
            // Sides swap mid-turn: the direction is latched.
            world.proximity = [900.0, 800.0, 600.0, 0.0, 0.0, 300.0, 200.0, 100.0];
        }
    }
    assert_eq!(ctrl.phase(), Phase::Avoiding);
    assert_eq!(ctrl.stats().avoidance_events, 1);
    world.proximity = [0.0; 8];
    let heading = world.pose.heading_rad;
    assert!(heading < -1.0, "{heading}");
    let cmd = world.tick(&mut ctrl, &mut rng);
    assert!(cmd.linear_m_s > 0.0);
    assert_eq!(cmd.angular_rad_s, 0.0);
    assert_eq!(ctrl.phase(), Phase::Forward);
    assert!((ctrl.bearing_rad() - heading).abs() < 1e-12);
    assert!((ctrl.travelled_m() - travelled).abs() < 1e-9);
    // The step ends after the remaining ≈ 0.3 m, not a full new 0.5 m.
    let mut after = 0.0;
    while ctrl.phase() == Phase::Forward {
        world.tick(&mut ctrl, &mut rng);
        after += per_tick;
    }
    assert!(
        (after - (0.5 - travelled)).abs() <= 2.0 * per_tick,
        "{after}"
    );
    assert_eq!(ctrl.stats().steps_completed, 1);
}

#[test]
fn reset_forgets_previous_intensity() {
    let mut ctrl = controller(params(0.5, 1.0, 0.5, 0.5));
    let mut rng = CountingRng::new(11);
    ctrl.step(&obs_at(0.0, 0.0, 100.0, &NONE), &mut rng);
    assert_eq!(ctrl.previous_intensity(), Some(100.0));
    ctrl.reset();
    assert_eq!(ctrl.previous_intensity(), None);
    assert!(!ctrl.has_started());
    assert_eq!(ctrl.stats(), SearchStats::default());
    ctrl.step(&obs_at(5.0, 1.0, 10.0, &NONE), &mut rng);
    assert_eq!(ctrl.previous_intensity(), Some(10.0));
    assert_eq!(
        ctrl.travelled_m(),
        0.0,
        "reset must also forget the odometry baseline"
    );
    assert!((ctrl.bearing_rad() - 1.0).abs() < 1e-12);
    // 20 > 10 (but < 100 from before the reset): keep the bearing.
    ctrl.step(&obs_at(6.0, 1.0, 20.0, &NONE), &mut rng);
    assert_eq!(ctrl.last_decision(), Some(Decision::KeepBearing));
    assert_eq!(ctrl.phase(), Phase::Forward);
    assert_eq!(rng.draws, 0);
}

#[test]
fn equal_intensity_counts_as_lower_when_configured() {
    let mut ctrl = controller(params(0.5, 1.0, 0.0, 0.0));
    let mut rng = CountingRng::new(12);
    decide(&mut ctrl, 0.0, 50.0, 50.0, &[], &mut rng);
    assert_eq!(ctrl.phase(), Phase::Turning);
    assert_eq!(ctrl.previous_intensity(), Some(50.0));
    assert_eq!(rng.draws, 1);
}

#[test]
fn equal_intensity_keeps_the_bearing_by_default() {
    let mut ctrl =
        SearchController::try_new(ControllerConfig::default(), params(0.5, 1.0, 0.0, 0.0)).unwrap();
    let mut rng = CountingRng::new(12);
    decide(&mut ctrl, 0.0, 255.0, 255.0, &[], &mut rng);
    assert_eq!(ctrl.phase(), Phase::Forward);
    assert_eq!(ctrl.last_decision(), Some(Decision::KeepBearing));
    assert_eq!(rng.draws, 0);
}

#[test]
fn non_finite_observation_stops_and_keeps_state() {
    let mut ctrl = controller(params(0.5, 1.0, 0.5, 0.5));
    let mut rng = CountingRng::new(13);
    // Before the first valid observation: stays un-started.
    assert_eq!(
        ctrl.step(&obs_at(0.0, 0.0, f64::NAN, &NONE), &mut rng),
        VelocityCommand::STOP
    );
    assert!(!ctrl.has_started());
    ctrl.step(&obs_at(0.0, 0.0, 10.0, &NONE), &mut rng);
    ctrl.step(&obs_at(0.2, 0.0, 10.0, &NONE), &mut rng);
    let before = (
        ctrl.phase(),
        ctrl.bearing_rad(),
        ctrl.travelled_m(),
        ctrl.previous_intensity(),
    );
    let mut bad = vec![
        obs_at(0.3, 0.0, f64::NAN, &NONE),
        obs_at(f64::NAN, 0.0, 10.0, &NONE),
        obs_at(0.3, f64::INFINITY, 10.0, &NONE),
        obs_at(0.3, 0.0, f64::NEG_INFINITY, &NONE),
    ];
    let mut prox = obs_at(0.3, 0.0, 10.0, &NONE);
    prox.proximity[3] = f64::NAN;
    bad.push(prox);
    let mut nan_y = obs_at(0.3, 0.0, 10.0, &NONE);
    nan_y.pose.y_m = f64::NAN;
    bad.push(nan_y);
    for o in &bad {
        assert_eq!(ctrl.step(o, &mut rng), VelocityCommand::STOP);
        assert_eq!(
            (
                ctrl.phase(),
                ctrl.bearing_rad(),
                ctrl.travelled_m(),
                ctrl.previous_intensity()
            ),
            before
        );
    }
    assert_eq!(ctrl.stats().invalid_observations, bad.len() as u64 + 1);
    // A valid observation afterwards counts the distance from the last valid pose.
    ctrl.step(&obs_at(0.4, 0.0, 10.0, &NONE), &mut rng);
    assert!((ctrl.travelled_m() - 0.4).abs() < 1e-12);
    assert_eq!(rng.draws, 0);
}

#[test]
fn invalid_params_never_panic() {
    let mut ctrl = SearchController::new(
        ControllerConfig {
            turn_speed_rad_s: f64::NAN,
            ..ControllerConfig::default()
        },
        params(f64::NAN, f64::NAN, f64::NAN, f64::INFINITY),
    );
    let mut rng = CountingRng::new(14);
    let near = SliceSensor(&[NeighbourReading {
        robot_id: 1,
        range_m: 0.1,
        bearing_rad: 0.0,
        intensity: 99.0,
        best: Default::default(),
    }]);
    for i in 0..10 {
        let cmd = ctrl.step(&obs_at(i as f64, 0.0, 10.0, &near), &mut rng);
        let _ = cmd;
    }
    let mut ctrl =
        SearchController::new(ControllerConfig::default(), params(0.0, 1.0, f64::NAN, 0.5));
    for i in 0..10 {
        ctrl.step(&obs_at(i as f64 * 0.01, 0.0, 10.0, &NONE), &mut rng);
    }
    assert!(
        SearchController::try_new(ControllerConfig::default(), params(0.0, 1.0, 0.1, 0.1)).is_err()
    );
}

#[test]
fn set_params_takes_effect_immediately() {
    let mut ctrl = controller(params(1.0, 1.0, 0.0, 0.0));
    let mut rng = CountingRng::new(15);
    ctrl.step(&obs_at(0.0, 0.0, 10.0, &NONE), &mut rng);
    ctrl.step(&obs_at(0.3, 0.0, 10.0, &NONE), &mut rng);
    assert_eq!(ctrl.phase(), Phase::Forward);
    ctrl.set_params(&params(0.2, 1.0, 0.0, 0.0).to_array())
        .unwrap();
    assert_eq!(ctrl.params()[0], 0.2);
    assert!(matches!(
        ctrl.set_params(&[0.3, 1.0]),
        Err(ParamError::Count {
            strategy: "chemotaxis",
            expected: 4,
            got: 2
        })
    ));
    assert_eq!(ctrl.params()[0], 0.2, "a rejected vector changes nothing");
    ctrl.step(&obs_at(0.31, 0.0, 10.0, &NONE), &mut rng);
    assert_eq!(ctrl.phase(), Phase::Turning);
    assert_eq!(ctrl.stats().steps_completed, 1);
}

#[test]
fn aligned_decision_drives_in_same_control_step() {
    // A better neighbour straight ahead: the turn is already done, drive at once.
    let mut ctrl = controller(params(0.5, 1.0, 0.5, 0.5));
    let mut rng = CountingRng::new(16);
    let cmd = decide(
        &mut ctrl,
        0.0,
        50.0,
        50.0,
        &[reading(0.5, 0.01, 90.0)],
        &mut rng,
    );
    assert_eq!(ctrl.phase(), Phase::Forward);
    assert!(cmd.linear_m_s > 0.0);
    assert_eq!(ctrl.travelled_m(), 0.0);
}

#[test]
fn sensor_queried_only_at_non_rising_step_ends() {
    // A wavy intensity field gives a mix of rising and falling steps.
    let mut world = World::new(0.0, |p| {
        100.0 + 50.0 * (3.0 * p.x_m).sin() * (2.0 * p.y_m).cos()
    });
    world.neighbours = vec![(1.0, 1.0, 120.0), (-1.0, 0.5, 20.0)];
    let mut ctrl = controller(params(0.2, 1.5, 0.8, 0.8));
    let mut rng = CountingRng::new(17);
    for _ in 0..3000 {
        world.tick(&mut ctrl, &mut rng);
    }
    let s = ctrl.stats();
    assert!(s.bearings_kept > 0 && s.random_bearings > 0, "{s:?}");
    assert_eq!(
        s.steps_completed,
        s.bearings_kept + s.toward_neighbour + s.random_bearings
    );
    assert_eq!(
        world.queries.get() as u64,
        s.toward_neighbour + s.random_bearings
    );
    assert_eq!(rng.draws as u64, s.random_bearings);
}

// --- The open modelling choices (`[model.controller]`) ---------------------------------

fn controller_with(
    p: SearchParams,
    choose: impl FnOnce(&mut epuck_interfaces::config::ControllerChoices),
) -> SearchController {
    let mut config = ControllerConfig {
        keep_bearing_on_equal: false,
        ..ControllerConfig::default()
    };
    choose(&mut config.choices);
    SearchController::try_new(config, p).unwrap()
}

#[test]
fn neighbour_comparison_current_or_previous_intensity() {
    let mut rng = CountingRng::new(21);
    // The step fell from 100 to 60; a neighbour shares 80: brighter than now, dimmer than
    // before the step.
    let between = [reading(0.5, 1.0, 80.0)];
    let mut current = controller(params(0.5, 1.0, 0.5, 0.5));
    decide(&mut current, 0.0, 100.0, 60.0, &between, &mut rng);
    assert!(matches!(
        current.last_decision(),
        Some(Decision::TowardNeighbour {
            intensity: 80.0,
            ..
        })
    ));
    let mut previous = controller_with(params(0.5, 1.0, 0.5, 0.5), |c| {
        c.neighbour_comparison = NeighbourComparison::Previous
    });
    decide(&mut previous, 0.0, 100.0, 60.0, &between, &mut rng);
    assert!(matches!(
        previous.last_decision(),
        Some(Decision::Random { .. })
    ));
    // Brighter than both: both follow it.
    let above = [reading(0.5, 1.0, 120.0)];
    decide(&mut previous, 0.0, 100.0, 60.0, &above, &mut rng);
    assert!(matches!(
        previous.last_decision(),
        Some(Decision::TowardNeighbour {
            intensity: 120.0,
            ..
        })
    ));
}

#[test]
fn proportional_avoidance_slides_and_is_not_latched() {
    let config = ControllerConfig::default();
    let (turn, v, threshold) = (
        config.turn_speed_rad_s,
        config.forward_speed_m_s,
        config.obstacle_threshold,
    );
    let mut ctrl = controller_with(params(0.5, 1.0, 0.5, 0.5), |c| {
        c.avoidance = Avoidance::Proportional
    });
    let mut rng = CountingRng::new(22);
    let step = |ctrl: &mut SearchController, rng: &mut CountingRng, prox: [f64; 8]| {
        let obs = Observation {
            proximity: prox,
            ..obs_at(0.0, 0.0, 10.0, &NONE)
        };
        ctrl.step(&obs, rng)
    };
    // More on the left, peak 1.5 × threshold: clockwise at (right − left) / sum of the
    // turn rate, half speed ahead.
    let (right, left) = (100.0, 1.5 * threshold);
    let cmd = step(
        &mut ctrl,
        &mut rng,
        [0.0, 0.0, right, 0.0, 0.0, left, 0.0, 0.0],
    );
    assert_eq!(ctrl.phase(), Phase::Avoiding);
    assert!((cmd.angular_rad_s - turn * (right - left) / (right + left)).abs() < 1e-12);
    assert!((cmd.linear_m_s - 0.5 * v).abs() < 1e-12, "{cmd:?}");
    // The sides swap: the turn follows at once (the latched rule would keep turning
    // clockwise, see `avoidance_keeps_distance_and_adopts_heading_as_bearing`).
    let cmd = step(
        &mut ctrl,
        &mut rng,
        [0.0, 0.0, left, 0.0, 0.0, right, 0.0, 0.0],
    );
    assert!(cmd.angular_rad_s > 0.0, "{cmd:?}");
    // At twice the threshold it stops ahead; a wall dead ahead turns CCW at full rate.
    let cmd = step(
        &mut ctrl,
        &mut rng,
        [
            2.0 * threshold,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            2.0 * threshold,
        ],
    );
    assert_eq!(cmd.linear_m_s, 0.0);
    assert_eq!(cmd.angular_rad_s, turn);
    assert_eq!(ctrl.stats().avoidance_events, 1);
    assert_eq!(rng.draws, 0);
    // Clear: driving on.
    let cmd = step(&mut ctrl, &mut rng, [0.0; 8]);
    assert_eq!(ctrl.phase(), Phase::Forward);
    assert_eq!(cmd.linear_m_s, v);
}

#[test]
fn step_odometry_displacement_or_signed_wheel_travel() {
    let mut rng = CountingRng::new(23);
    // Heading 0, pushed 0.6 m sideways (a robot shoving it) then observed: the displacement
    // ends a 0.5 m step, wheel travel counts nothing.
    let push = |ctrl: &mut SearchController, rng: &mut CountingRng, y: f64| {
        let obs = Observation {
            pose: Pose2 {
                x_m: 0.0,
                y_m: y,
                heading_rad: 0.0,
            },
            ..obs_at(0.0, 0.0, 50.0, &NONE)
        };
        ctrl.step(&obs, rng);
    };
    let mut displacement = controller(params(0.5, 0.0, 0.0, 0.0));
    let mut wheels = controller_with(params(0.5, 0.0, 0.0, 0.0), |c| {
        c.step_odometry = StepOdometry::SignedWheelTravel
    });
    for ctrl in [&mut displacement, &mut wheels] {
        push(ctrl, &mut rng, 0.0);
        push(ctrl, &mut rng, 0.6);
    }
    assert_eq!(displacement.stats().steps_completed, 1);
    assert_eq!(wheels.stats().steps_completed, 0);
    assert!(wheels.travelled_m().abs() < 1e-12);
    // Pushed back 0.2 m along the heading: wheel travel goes negative, displacement up.
    let back = |ctrl: &mut SearchController, rng: &mut CountingRng, x: f64| {
        ctrl.step(&obs_at(x, 0.0, 50.0, &NONE), rng);
    };
    let mut wheels = controller_with(params(0.5, 0.0, 0.0, 0.0), |c| {
        c.step_odometry = StepOdometry::SignedWheelTravel
    });
    let mut displacement = controller(params(0.5, 0.0, 0.0, 0.0));
    for ctrl in [&mut displacement, &mut wheels] {
        back(ctrl, &mut rng, 0.0);
        back(ctrl, &mut rng, -0.2);
    }
    assert!((wheels.travelled_m() + 0.2).abs() < 1e-12);
    assert!((displacement.travelled_m() - 0.2).abs() < 1e-12);
}

#[test]
fn travel_while_avoiding_counts_only_if_chosen() {
    let mut rng = CountingRng::new(24);
    let threshold = ControllerConfig::default().obstacle_threshold;
    let prox = [0.0, 0.0, 0.0, 0.0, 0.0, 1.2 * threshold, 0.0, 0.0];
    let run = |counts: bool, rng: &mut CountingRng| {
        let mut world = World::new(0.0, |_| 50.0);
        let mut ctrl = controller_with(params(1.0, 0.0, 0.0, 0.0), |c| {
            c.avoidance = Avoidance::Proportional;
            c.avoidance_travel_counts = counts;
        });
        world.tick(&mut ctrl, rng);
        world.proximity = prox;
        world.tick(&mut ctrl, rng); // enters avoidance; the motion before counts
        let entered = ctrl.travelled_m();
        for _ in 0..10 {
            let cmd = world.tick(&mut ctrl, rng);
            assert!(cmd.linear_m_s > 0.0, "proportional avoidance slides on");
        }
        assert_eq!(ctrl.phase(), Phase::Avoiding);
        ctrl.travelled_m() - entered
    };
    let counted = run(true, &mut rng);
    let per_tick = 0.8 * ControllerConfig::default().forward_speed_m_s * DT;
    assert!((counted - 10.0 * per_tick).abs() < 1e-9, "{counted}");
    assert_eq!(run(false, &mut rng), 0.0);
}

#[test]
fn turn_exact_lands_on_the_bearing_overshoot_passes_it() {
    let turn_rate = ControllerConfig::default().turn_speed_rad_s;
    let tolerance = ControllerConfig::default().heading_tolerance_rad;
    let run = |precision: TurnPrecision| {
        // A neighbour at bearing +1.0 rad after a failed step: a turn of 1.0 rad.
        let mut world = World::new(0.0, |_| 50.0);
        world
            .neighbours
            .push((0.3 * 1.0f64.cos(), 0.3 * 1.0f64.sin(), 90.0));
        let mut ctrl = controller_with(params(0.1, 1.0, 0.0, 0.0), |c| c.turn = precision);
        let mut rng = CountingRng::new(25);
        let mut rates = vec![];
        while ctrl.stats().steps_completed == 0 || ctrl.phase() == Phase::Turning {
            let cmd = world.tick(&mut ctrl, &mut rng);
            if ctrl.phase() == Phase::Turning {
                rates.push(cmd.angular_rad_s);
            }
            assert!(rates.len() < 100);
        }
        (ctrl.bearing_rad(), world.pose.heading_rad, rates)
    };
    let (bearing, heading, rates) = run(TurnPrecision::Exact);
    assert!(
        (heading - bearing).abs() <= tolerance,
        "{heading} vs {bearing}"
    );
    assert!(rates.last().unwrap().abs() < turn_rate, "{rates:?}");
    let (bearing, heading, rates) = run(TurnPrecision::Overshoot);
    assert!(rates.iter().all(|&r| r == turn_rate), "{rates:?}");
    let past = heading - bearing;
    assert!(past > tolerance && past < turn_rate * DT, "{past}");
}

#[test]
fn random_walk_ignores_intensity_and_neighbours() {
    let mut rng = CountingRng::new(26);
    let mut walk = controller_with(params(0.5, 3.0, 0.0, 0.0), |c| {
        c.strategy = epuck_interfaces::config::Strategy::RandomWalk
    });
    // Rising intensity and a brighter neighbour: chemotaxis keeps the bearing, the walk
    // draws a bearing anyway, from the full circle although the arc limits are 0.
    let brighter = [reading(0.5, 1.0, 500.0)];
    let mut offsets = vec![];
    for _ in 0..200 {
        decide(&mut walk, 0.0, 10.0, 20.0, &brighter, &mut rng);
        match walk.last_decision() {
            Some(Decision::Random { offset_rad }) => offsets.push(offset_rad),
            other => panic!("{other:?}"),
        }
    }
    assert!(offsets.iter().all(|o| (-PI..PI).contains(o)));
    assert!(offsets.iter().any(|&o| o < -2.0) && offsets.iter().any(|&o| o > 2.0));
    let mut chemotaxis = controller(params(0.5, 3.0, 0.0, 0.0));
    decide(&mut chemotaxis, 0.0, 10.0, 20.0, &brighter, &mut rng);
    assert_eq!(chemotaxis.last_decision(), Some(Decision::KeepBearing));
}

#[test]
fn shared_intensity_latest_sample_step_end_or_step_mean() {
    let mut rng = CountingRng::new(23);
    let share = |mode: SharedIntensity, rng: &mut CountingRng| -> Vec<f64> {
        let mut ctrl = controller_with(params(0.25, 0.0, 0.5, 0.5), |c| c.shared_intensity = mode);
        assert_eq!(
            ctrl.shared_intensity(),
            None,
            "nothing to share before a sample"
        );
        // Start at 10, then samples 20, 30, 40 at x = 0.1, 0.2, 0.3: the third ends the
        // 0.25-m step (rising: 40 > 10, bearing kept), then 50 at x = 0.4.
        let mut shared = Vec::new();
        for (k, intensity) in [10.0, 20.0, 30.0, 40.0, 50.0].into_iter().enumerate() {
            ctrl.step(&obs_at(0.1 * k as f64, 0.0, intensity, &NONE), rng);
            shared.push(ctrl.shared_intensity().unwrap());
        }
        assert_eq!(ctrl.stats().steps_completed, 1);
        shared
    };
    assert_eq!(
        share(SharedIntensity::LatestSample, &mut rng),
        [10.0, 20.0, 30.0, 40.0, 50.0]
    );
    assert_eq!(
        share(SharedIntensity::StepEnd, &mut rng),
        [10.0, 10.0, 10.0, 40.0, 40.0]
    );
    // The mean of the step's samples after its start (20, 30, 40).
    assert_eq!(
        share(SharedIntensity::StepMean, &mut rng),
        [10.0, 10.0, 10.0, 30.0, 30.0]
    );
}

/// A Lévy walk through the mover in an open plane: the legs' lengths, measured as the
/// distance between the robot's positions at consecutive step ends (turns are in place),
/// follow the strategy's law (Kolmogorov–Smirnov at α = 0.001), and a law 0.4 off in the
/// exponent is told apart by the same statistic; the new headings cover every octant.
#[test]
fn levy_walk_legs_follow_the_run_length_law() {
    use crate::strategies::LevyWalk;
    let walk = LevyWalk::new([2.0, 0.5], 6.0).unwrap();
    let law = walk.law_in_use();
    let mut ctrl = SearchController::with_strategy(ControllerConfig::default(), Box::new(walk));
    let mut world = World::new(0.0, |_| 10.0);
    let mut rng = CountingRng::new(11);
    let mut ends = vec![(0.0, 0.0)];
    let mut headings = [0usize; 8];
    let mut seen = 0;
    while ends.len() <= 2000 {
        world.tick(&mut ctrl, &mut rng);
        let done = ctrl.stats().steps_completed;
        if done > seen {
            seen = done;
            ends.push((world.pose.x_m, world.pose.y_m));
            let b = ctrl.bearing_rad() + PI;
            headings[((b / (2.0 * PI) * 8.0) as usize).min(7)] += 1;
        }
    }
    assert_eq!(ctrl.stats().random_bearings, seen);
    let mut lengths: Vec<f64> = ends
        .windows(2)
        .map(|w| (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1))
        .collect();
    lengths.sort_by(f64::total_cmp);
    let n = lengths.len() as f64;
    let ks = |cdf: &dyn Fn(f64) -> f64| {
        lengths
            .iter()
            .enumerate()
            .map(|(i, &l)| {
                let f = cdf(l);
                (f - i as f64 / n).abs().max((f - (i + 1) as f64 / n).abs())
            })
            .fold(0.0, f64::max)
    };
    let critical = 1.95 / n.sqrt();
    let d = ks(&|l| law.cdf(l));
    assert!(d < critical, "KS distance {d} >= {critical}");
    let wrong = crate::strategies::levy::RunLengthLaw::new(2.4, 0.5, 6.0).unwrap();
    let d_wrong = ks(&|l| wrong.cdf(l));
    assert!(d_wrong > critical, "exponent 2.4 not told apart: {d_wrong}");
    for (k, &c) in headings.iter().enumerate() {
        assert!(c > 160, "octant {k} got {c} of 2000 headings: {headings:?}");
    }
}

/// A sweep through the mover in an empty 2 × 2 m arena: robot 1 of 2 starts in its strip,
/// visits its waypoints in order (each within `ARRIVED_M`), and its path covers its strip:
/// every point of the strip inside the margin is within half a lane spacing (and a
/// control step) of where the robot drove.
#[test]
fn a_sweep_visits_its_waypoints_and_covers_its_strip() {
    use crate::strategies::Sweep;
    use crate::strategies::sweep::ARRIVED_M;
    use crate::strategy::RobotContext;
    let robot = RobotContext {
        index: 1,
        robots: 2,
        arena_width_m: 2.0,
        arena_height_m: 2.0,
    };
    let spacing = 0.25;
    let sweep = Sweep::new(spacing, robot, 0.1).unwrap();
    let waypoints = sweep.waypoints().to_vec();
    assert_eq!(
        waypoints.len(),
        8,
        "a 1 m strip at 0.25 m: 4 lanes, 2 ends each"
    );
    let mut ctrl = SearchController::with_strategy(ControllerConfig::default(), Box::new(sweep));
    let mut world = World::new(0.3, |_| 10.0);
    world.pose.x_m = 1.5;
    world.pose.y_m = 1.0;
    let mut rng = CountingRng::new(2);
    let mut path = Vec::new();
    let mut visited = 0;
    // Long enough for the whole plan (≈ 8 m at 0.128 m/s, plus turns), not twice.
    for _ in 0..2000 {
        world.tick(&mut ctrl, &mut rng);
        path.push((world.pose.x_m, world.pose.y_m));
        let w = waypoints[visited % waypoints.len()];
        if (world.pose.x_m - w.x_m).hypot(world.pose.y_m - w.y_m) <= ARRIVED_M {
            visited += 1;
        }
    }
    assert!(
        visited >= waypoints.len(),
        "visited {visited} of {}",
        waypoints.len()
    );
    assert_eq!(rng.draws, 0, "a sweep draws no random numbers");
    assert!(ctrl.stats().planned_bearings >= waypoints.len() as u64);
    let reach = spacing / 2.0 + ARRIVED_M;
    for i in 0..=16 {
        for j in 0..=16 {
            let (x, y) = (1.0 + i as f64 / 16.0, 0.1 + 1.8 * j as f64 / 16.0);
            let near = path.iter().any(|&(px, py)| (px - x).hypot(py - y) <= reach);
            assert!(near, "({x:.2}, {y:.2}) of the strip was not swept");
        }
    }
    // It stayed in its strip (with the tolerance of a turn).
    assert!(
        path.iter().all(|&(x, _)| x >= 1.0 - ARRIVED_M),
        "left its strip"
    );
}
