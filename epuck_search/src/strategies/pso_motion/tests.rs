//! The PSO-inspired search on scripted scenes: its choices at a leg end, and robots that
//! drive (through the mover) to a lone target.

use super::*;
use crate::SearchController;
use epuck_interfaces::config::ControllerConfig;
use epuck_interfaces::robot::{NeighbourReading, NeighbourSensor, Pose2, wrap_angle};
use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;

struct Readings(Vec<NeighbourReading>);

impl NeighbourSensor for Readings {
    fn for_each_within(&self, max_range_m: f64, visit: &mut dyn FnMut(NeighbourReading)) {
        self.0[..].for_each_within(max_range_m, visit);
    }
}

fn obs<'a>(x: f64, y: f64, intensity: f64, neighbours: &'a Readings) -> Observation<'a> {
    Observation {
        pose: Pose2 {
            x_m: x,
            y_m: y,
            heading_rad: 0.0,
        },
        intensity,
        proximity: [0.0; 8],
        neighbours,
    }
}

fn neighbour(range_m: f64, best: ReportedBest) -> NeighbourReading {
    NeighbourReading {
        robot_id: 3,
        range_m,
        bearing_rad: 0.0,
        intensity: 0.0,
        best,
    }
}

fn best(x_m: f64, y_m: f64, intensity: f64) -> ReportedBest {
    ReportedBest {
        x_m,
        y_m,
        intensity,
    }
}

#[test]
fn impossible_parameters_and_wrong_counts_are_errors_naming_them() {
    let e = PsoMotionSearch::new([-0.1, 1.0, 1.0, 0.5, 0.5], 0.05)
        .unwrap_err()
        .to_string();
    assert!(e.contains("pso_motion") && e.contains("-0.1"), "{e}");
    let e = PsoMotionSearch::new([0.5, 1.0, 1.0, 0.5, 0.04], 0.05)
        .unwrap_err()
        .to_string();
    assert!(e.contains("max_leg_m") && e.contains("0.04"), "{e}");
    let mut s = PsoMotionSearch::new([0.5, 1.0, 1.0, 0.5, 0.5], 0.05).unwrap();
    let e = s.set_params(&[0.5, 1.0]).unwrap_err().to_string();
    assert_eq!(e, "strategy pso_motion has 5 parameters, got 2");
    assert!(s.set_params(&[f64::NAN, 1.0, 1.0, 0.5, 0.5]).is_err());
    assert_eq!(
        s.params(),
        &[0.5, 1.0, 1.0, 0.5, 0.5],
        "a refused vector changes nothing"
    );
}

/// The own best follows the highest intensity observed, every step; `reset` forgets it.
#[test]
fn the_own_best_is_the_brightest_place_observed_until_reset() {
    let none = Readings(vec![]);
    let mut s = PsoMotionSearch::new([0.5, 1.0, 1.0, 0.5, 0.5], 0.05).unwrap();
    for (x, i) in [(0.0, 1.0), (0.1, 5.0), (0.2, 3.0)] {
        s.observe(&obs(x, 0.0, i, &none));
    }
    assert_eq!(s.own_best(), best(0.1, 0.0, 5.0));
    s.reset();
    assert!(!s.own_best().is_reported());
}

/// With only the neighbour's attraction, the next leg heads for the best place a neighbour
/// within range reported, if it beats the robot's own; reports out of range, not better,
/// or not made are ignored (the leg is then the minimum, along the heading). Two draws
/// per leg end.
#[test]
fn a_leg_heads_for_the_best_report_heard_within_range() {
    let mut rng = Pcg64Mcg::seed_from_u64(4);
    let only_neighbour = [0.0, 0.0, 2.0, 1.0, 1.0];
    let leg = |readings: Vec<NeighbourReading>, rng: &mut Pcg64Mcg| {
        let sensor = Readings(readings);
        let mut s = PsoMotionSearch::new(only_neighbour, 0.05).unwrap();
        let o = obs(1.0, 1.0, 10.0, &sensor);
        s.observe(&o);
        s.begin(&o, rng);
        (s.leg_end(&o, rng), s.leg_length_m())
    };
    let target = best(1.0, 2.0, 50.0);
    let (d, len) = leg(vec![neighbour(0.9, target)], &mut rng);
    let Decision::Heading { bearing_rad } = d else {
        panic!("{d:?}")
    };
    assert!(
        (bearing_rad - std::f64::consts::FRAC_PI_2).abs() < 1e-12,
        "{bearing_rad}"
    );
    assert!(len > 0.05 && len <= 1.0, "{len}");
    for ignored in [
        neighbour(1.1, target),
        neighbour(0.5, best(1.0, 2.0, 9.0)),
        neighbour(0.5, ReportedBest::NONE),
        neighbour(0.5, best(f64::NAN, 2.0, 50.0)),
    ] {
        let (d, len) = leg(vec![ignored], &mut rng);
        assert_eq!((d, len), (Decision::KeepBearing, 0.05), "{ignored:?}");
    }
    // The better of two reports wins, whatever their order.
    let (d, _) = leg(
        vec![neighbour(0.5, best(2.0, 1.0, 20.0)), neighbour(0.6, target)],
        &mut rng,
    );
    assert!(
        matches!(d, Decision::Heading { bearing_rad } if (bearing_rad - std::f64::consts::FRAC_PI_2).abs() < 1e-12)
    );

    struct Counting(Pcg64Mcg, usize);
    impl rand::rand_core::TryRng for Counting {
        type Error = std::convert::Infallible;
        fn try_next_u32(&mut self) -> Result<u32, Self::Error> {
            self.1 += 1;
            Ok(rand::Rng::next_u32(&mut self.0))
        }
        fn try_next_u64(&mut self) -> Result<u64, Self::Error> {
            self.1 += 1;
            Ok(rand::Rng::next_u64(&mut self.0))
        }
        fn try_fill_bytes(&mut self, dst: &mut [u8]) -> Result<(), Self::Error> {
            self.1 += 1;
            rand::Rng::fill_bytes(&mut self.0, dst);
            Ok(())
        }
    }
    let mut counting = Counting(Pcg64Mcg::seed_from_u64(1), 0);
    let sensor = Readings(vec![]);
    let mut s = PsoMotionSearch::new(only_neighbour, 0.05).unwrap();
    let o = obs(1.0, 1.0, 10.0, &sensor);
    s.begin(&o, &mut counting);
    assert_eq!(counting.1, 0, "the first leg draws nothing");
    s.leg_end(&o, &mut counting);
    s.leg_end(&o, &mut counting);
    assert_eq!(counting.1, 4, "two draws per leg end");
}

/// Five robots, driven by the mover with the PSO-inspired strategy, start in a corner of an
/// empty 4 × 4 m arena; a lone target in the opposite quarter makes a noiseless intensity
/// that falls with distance. Each robot reports the best place it sensed (as the simulator
/// does) to robots within its range. After 240 s the farthest robot is within 0.3 m of the
/// target (at the start the closest is 2.1 m away); without attraction (both weights 0)
/// it is more than 1 m away.
#[test]
fn robots_driven_by_the_mover_converge_on_a_lone_target() {
    const DT: f64 = 0.064;
    let target = (3.0, 3.0);
    let intensity =
        |x: f64, y: f64| 100.0 / (1.0 + (x - target.0).powi(2) + (y - target.1).powi(2));
    let run = |values: [f64; 5]| {
        let mut rng = Pcg64Mcg::seed_from_u64(11);
        let starts = [(0.5, 0.5), (1.0, 0.5), (0.5, 1.0), (1.0, 1.0), (1.5, 1.5)];
        let mut poses: Vec<Pose2> = starts
            .iter()
            .enumerate()
            .map(|(k, &(x_m, y_m))| Pose2 {
                x_m,
                y_m,
                heading_rad: k as f64,
            })
            .collect();
        let mut reported: Vec<ReportedBest> = poses
            .iter()
            .map(|p| best(p.x_m, p.y_m, intensity(p.x_m, p.y_m)))
            .collect();
        let mut robots: Vec<SearchController> = (0..poses.len())
            .map(|_| {
                let s = PsoMotionSearch::new(values, 0.05).unwrap();
                SearchController::with_strategy(ControllerConfig::default(), Box::new(s))
            })
            .collect();
        for _ in 0..(240.0 / DT) as usize {
            let before = poses.clone();
            for (i, robot) in robots.iter_mut().enumerate() {
                let me = before[i];
                let readings = Readings(
                    (0..before.len())
                        .filter(|&j| j != i)
                        .map(|j| {
                            let (dx, dy) = (before[j].x_m - me.x_m, before[j].y_m - me.y_m);
                            NeighbourReading {
                                robot_id: j as u32,
                                range_m: dx.hypot(dy),
                                bearing_rad: wrap_angle(dy.atan2(dx) - me.heading_rad),
                                intensity: intensity(before[j].x_m, before[j].y_m),
                                best: reported[j],
                            }
                        })
                        .collect(),
                );
                let o = Observation {
                    pose: me,
                    intensity: intensity(me.x_m, me.y_m),
                    proximity: [0.0; 8],
                    neighbours: &readings,
                };
                let cmd = robot.step(&o, &mut rng);
                let h = me.heading_rad;
                let p = &mut poses[i];
                p.x_m = (me.x_m + cmd.linear_m_s * h.cos() * DT).clamp(0.0, 4.0);
                p.y_m = (me.y_m + cmd.linear_m_s * h.sin() * DT).clamp(0.0, 4.0);
                p.heading_rad = wrap_angle(h + cmd.angular_rad_s * DT);
            }
            for (p, b) in poses.iter().zip(&mut reported) {
                let sensed = intensity(p.x_m, p.y_m);
                if sensed > b.intensity {
                    *b = best(p.x_m, p.y_m, sensed);
                }
            }
        }
        poses
            .iter()
            .map(|p| (p.x_m - target.0).hypot(p.y_m - target.1))
            .fold(0.0, f64::max)
    };
    let attracted = run([0.6, 1.5, 1.5, 1.5, 0.5]);
    assert!(
        attracted < 0.3,
        "farthest robot {attracted} m from the target"
    );
    let drifting = run([0.6, 0.0, 0.0, 1.5, 0.5]);
    assert!(
        drifting > 1.0,
        "without attraction the farthest is {drifting} m away"
    );
}
