//! Behaviour of the world: kinematics, contacts, emission, targets, sensors, determinism.

use epuck_interfaces::config::{FoundMeasuredFrom, IntensityCap};
use epuck_interfaces::robot::{Pose2, VelocityCommand};
use epuck_sim::{Target, World, WorldConfig};
use proptest::prelude::*;
use std::f64::consts::PI;

fn config(robots: usize) -> WorldConfig {
    WorldConfig {
        robots,
        ..WorldConfig::default()
    }
}

fn run(world: &mut World, cmd: VelocityCommand, seconds: f64) {
    let steps = (seconds / world.config().control_step_s).round() as usize;
    let cmds = vec![cmd; world.robot_count()];
    for _ in 0..steps {
        world.step(&cmds).unwrap();
    }
}

#[test]
fn straight_line_travels_commanded_distance() {
    let mut world = World::new(config(1), 0, 10.0, 1).unwrap();
    world.set_pose(
        0,
        Pose2 {
            x_m: 0.5,
            y_m: 2.0,
            heading_rad: 0.0,
        },
    );
    // 10 s at 0.064 s per step is 156.25 steps: run whole steps and scale the expectation.
    let steps = 156;
    let cmd = VelocityCommand {
        linear_m_s: 0.1,
        angular_rad_s: 0.0,
    };
    for _ in 0..steps {
        world.step(&[cmd]).unwrap();
    }
    let expected = 0.1 * steps as f64 * 0.064;
    let travelled = world.pose(0).x_m - 0.5;
    assert!(
        (travelled - expected).abs() <= 0.02 * expected,
        "{travelled} vs {expected}"
    );
    assert!((world.pose(0).y_m - 2.0).abs() < 1e-9);
    // And the paper-level figure: ≈ 1.0 m in ≈ 10 s.
    assert!((travelled - 1.0).abs() <= 0.02, "{travelled}");
}

#[test]
fn turn_in_place_rotates_at_commanded_rate() {
    let mut world = World::new(config(1), 0, 10.0, 2).unwrap();
    world.set_pose(
        0,
        Pose2 {
            x_m: 2.0,
            y_m: 2.0,
            heading_rad: 0.0,
        },
    );
    let cmd = VelocityCommand {
        linear_m_s: 0.0,
        angular_rad_s: 1.0,
    };
    for _ in 0..10 {
        world.step(&[cmd]).unwrap();
    }
    let expected = 10.0 * 0.064;
    assert!((world.pose(0).heading_rad - expected).abs() < 1e-9);
    assert!((world.pose(0).x_m - 2.0).abs() < 1e-12);
    // An arc: radius v/w.
    world.set_pose(
        0,
        Pose2 {
            x_m: 2.0,
            y_m: 1.0,
            heading_rad: 0.0,
        },
    );
    let arc = VelocityCommand {
        linear_m_s: 0.05,
        angular_rad_s: 0.5,
    };
    let steps = (PI / 0.5 / 0.064).round() as usize;
    for _ in 0..steps {
        world.step(&[arc]).unwrap();
    }
    let p = world.pose(0);
    // After about half a turn the robot is about 2 radii (0.2 m) above where it started.
    assert!((p.y_m - 1.2).abs() < 0.01, "{p:?}");
}

#[test]
fn wheel_saturation_limits_speed() {
    let mut world = World::new(config(1), 0, 10.0, 3).unwrap();
    world.set_pose(
        0,
        Pose2 {
            x_m: 0.5,
            y_m: 2.0,
            heading_rad: 0.0,
        },
    );
    let cmd = VelocityCommand {
        linear_m_s: 5.0,
        angular_rad_s: 0.0,
    };
    world.step(&[cmd]).unwrap();
    let w = world.wheel_speeds(0);
    // The Webots e-puck's limit, 6.28 rad/s, written out on purpose (not via the config).
    let limit = 628.0 / 100.0;
    assert!((w.left_rad_s - limit).abs() < 1e-12 && (w.right_rad_s - limit).abs() < 1e-12);
    let moved = world.pose(0).x_m - 0.5;
    assert!((moved - limit * 0.02 * 0.064).abs() < 1e-12, "{moved}");
}

#[test]
fn bad_command_count_is_an_error_not_a_panic() {
    let mut world = World::new(config(3), 0, 10.0, 4).unwrap();
    assert!(world.step(&[VelocityCommand::STOP]).is_err());
    // Non-finite commands stop the wheels.
    let nan = VelocityCommand {
        linear_m_s: f64::NAN,
        angular_rad_s: f64::INFINITY,
    };
    let before = world.pose(0);
    world.step(&[nan; 3]).unwrap();
    assert_eq!(world.pose(0), before);
}

#[test]
fn too_many_robots_is_a_placement_error() {
    let mut c = config(5000);
    c.arena.width_m = 1.0;
    c.arena.height_m = 1.0;
    assert!(matches!(
        World::new(c, 0, 1.0, 5),
        Err(epuck_sim::SimError::Placement { .. })
    ));
}

fn max_overlap_and_outside(world: &World) -> (f64, f64) {
    let r = world.config().geometry.body_radius_m;
    let (w, h) = (world.config().arena.width_m, world.config().arena.height_m);
    let n = world.robot_count();
    let mut overlap = 0.0f64;
    let mut outside = 0.0f64;
    for i in 0..n {
        let p = world.pose(i);
        outside = outside
            .max(r - p.x_m)
            .max(p.x_m + r - w)
            .max(r - p.y_m)
            .max(p.y_m + r - h);
        for j in i + 1..n {
            let q = world.pose(j);
            let d = ((p.x_m - q.x_m).powi(2) + (p.y_m - q.y_m).powi(2)).sqrt();
            overlap = overlap.max(2.0 * r - d);
        }
    }
    (overlap, outside)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 12, ..ProptestConfig::default() })]

    /// Robots driven at random (including straight into each other and the walls, at full
    /// speed) never leave the arena and never overlap by more than 1 mm.
    #[test]
    fn robots_stay_in_arena_without_overlap(seed in any::<u64>(), robots in 2usize..120, arena in 0.6f64..4.0) {
        let mut c = config(robots);
        c.arena.width_m = arena;
        c.arena.height_m = arena;
        let Ok(mut world) = World::new(c, 2, 10.0, seed) else {
            // Too crowded to place: not what this property is about.
            return Ok(());
        };
        let mut state = seed | 1;
        let mut next = move || { state ^= state << 13; state ^= state >> 7; state ^= state << 17; (state >> 11) as f64 / (1u64 << 53) as f64 };
        let mut cmds = vec![VelocityCommand::STOP; robots];
        for step in 0..1500 {
            if step % 40 == 0 {
                for c in cmds.iter_mut() {
                    *c = VelocityCommand { linear_m_s: 0.2 * (next() - 0.2), angular_rad_s: 4.0 * (next() - 0.5) };
                }
            }
            world.step(&cmds).unwrap();
            if step % 50 == 0 || step == 1499 {
                let (overlap, outside) = max_overlap_and_outside(&world);
                prop_assert!(overlap <= 1e-3, "overlap {overlap} at step {step}");
                prop_assert!(outside <= 1e-9, "outside by {outside} at step {step}");
            }
        }
    }
}

#[test]
fn crowd_pushing_into_a_corner_stays_separated() {
    // Everybody drives to the same corner: the hardest case for the projection.
    let mut world = World::new(config(80), 0, 10.0, 9).unwrap();
    for _ in 0..3000 {
        let cmds: Vec<_> = (0..world.robot_count())
            .map(|i| {
                let p = world.pose(i);
                let goal = (-p.y_m).atan2(-p.x_m);
                let err = epuck_interfaces::robot::wrap_angle(goal - p.heading_rad);
                VelocityCommand {
                    linear_m_s: 0.13,
                    angular_rad_s: 4.0 * err,
                }
            })
            .collect();
        world.step(&cmds).unwrap();
    }
    let (overlap, outside) = max_overlap_and_outside(&world);
    assert!(overlap <= 1e-3, "overlap {overlap}");
    assert!(outside <= 1e-9, "outside {outside}");
    // And they really are packed in the corner.
    let near = (0..80)
        .filter(|&i| world.pose(i).x_m + world.pose(i).y_m < 1.5)
        .count();
    assert!(near > 60, "{near}");
}

#[test]
fn background_noise_is_half_normal_with_sigma_10() {
    let mut world = World::new(config(50), 0, 0.0, 11).unwrap();
    let mut sum = 0.0;
    let mut sum2 = 0.0;
    let mut n = 0.0;
    for _ in 0..400 {
        world.step(&vec![VelocityCommand::STOP; 50]).unwrap();
        for i in 0..50 {
            let v = world.intensity(i);
            assert!(v >= 0.0);
            sum += v;
            sum2 += v * v;
            n += 1.0;
        }
    }
    let mean = sum / n;
    // E|N(0, σ)| = σ √(2/π) = 7.979; E[X²] = σ² = 100.
    assert!((mean - 7.979).abs() < 0.1, "mean {mean}");
    assert!((sum2 / n - 100.0).abs() < 3.0, "second moment {}", sum2 / n);
}

#[test]
fn intensity_follows_inverse_square_and_is_capped() {
    let mut c = config(2);
    c.emission.noise_sigma = 0.0;
    let mut world = World::new(c, 1, 10.0, 12).unwrap();
    world.set_pose(
        0,
        Pose2 {
            x_m: 1.0,
            y_m: 1.0,
            heading_rad: 0.0,
        },
    );
    world.set_pose(
        1,
        Pose2 {
            x_m: 3.0,
            y_m: 3.0,
            heading_rad: 0.0,
        },
    );
    world.set_target(
        0,
        Target {
            x_m: 1.0,
            y_m: 1.5,
            power: 10.0,
        },
    );
    assert!((world.intensity(0) - 10.0 / 0.25).abs() < 1e-9);
    world.set_target(
        0,
        Target {
            x_m: 1.0,
            y_m: 1.12,
            power: 10.0,
        },
    );
    // 10 / 0.0144 = 694 > 255.
    assert_eq!(world.intensity(0), 255.0);
}

#[test]
fn a_sensing_range_drops_the_targets_beyond_it_and_only_those() {
    let pose = |x_m, y_m| Pose2 {
        x_m,
        y_m,
        heading_rad: 0.0,
    };
    let target = |x_m, y_m| Target {
        x_m,
        y_m,
        power: 10.0,
    };
    for (range, expect) in [
        (None, 10.0 + 10.0 / 4.0),
        (Some(1.5), 10.0),
        (Some(0.5), 0.0),
    ] {
        let mut c = config(1);
        c.emission.noise_sigma = 0.0;
        c.emission.sensing_range_m = range;
        let mut world = World::new(c, 2, 10.0, 12).unwrap();
        world.set_pose(0, pose(1.0, 1.0));
        // One target 1 m away, one 2 m away.
        world.set_target(0, target(2.0, 1.0));
        world.set_target(1, target(1.0, 3.0));
        let got = world.intensity(0);
        assert!((got - expect).abs() < 1e-12, "range {range:?}: {got}");
    }
    // A range that covers the arena gives the paper's sum, up to the order of addition.
    let (mut all, mut ranged) = (config(30), config(30));
    ranged.emission.sensing_range_m = Some(5.66);
    all.emission.noise_sigma = 0.0;
    ranged.emission.noise_sigma = 0.0;
    let (all, ranged) = (
        World::new(all, 80, 10.0, 4).unwrap(),
        World::new(ranged, 80, 10.0, 4).unwrap(),
    );
    for i in 0..30 {
        let (a, b) = (all.intensity(i), ranged.intensity(i));
        assert!((a - b).abs() <= 1e-12 * a, "robot {i}: {a} vs {b}");
    }
    // Refused: not positive, not finite.
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let mut c = config(1);
        c.emission.sensing_range_m = Some(bad);
        let err = World::new(c, 1, 10.0, 1).unwrap_err().to_string();
        assert!(
            err.contains("world.emission.sensing_range_m"),
            "{bad}: {err}"
        );
    }
}

#[test]
fn intensity_cap_on_fitness_only_leaves_the_sensor_uncapped() {
    let mut c = config(1);
    c.emission.noise_sigma = 0.0;
    c.emission.cap_applies_to = IntensityCap::FitnessOnly;
    let mut world = World::new(c, 1, 10.0, 12).unwrap();
    world.set_pose(
        0,
        Pose2 {
            x_m: 1.0,
            y_m: 1.0,
            heading_rad: 0.0,
        },
    );
    world.set_target(
        0,
        Target {
            x_m: 1.0,
            y_m: 1.12,
            power: 10.0,
        },
    );
    // The default caps this reading at 255 (test above); here the sensor reads 10 / 0.12².
    assert!((world.intensity(0) - 10.0 / 0.0144).abs() < 1e-9);
}

#[test]
fn found_radius_from_the_body_edge_adds_the_body_radius() {
    let mut c = config(1);
    c.emission.found_measured_from = FoundMeasuredFrom::BodyEdge;
    let reach = c.emission.found_radius_m + c.geometry.body_radius_m;
    let mut world = World::new(c, 1, 10.0, 13).unwrap();
    world.set_pose(
        0,
        Pose2 {
            x_m: 1.0,
            y_m: 1.0,
            heading_rad: 0.0,
        },
    );
    // 0.105 m from the centre: not found from the centre (test below), found from the edge.
    world.set_target(
        0,
        Target {
            x_m: 1.105,
            y_m: 1.0,
            power: 10.0,
        },
    );
    world.step(&[VelocityCommand::STOP]).unwrap();
    assert_eq!(world.targets_found(), 1);
    for (offset, found) in [(reach + 0.002, 1), (reach - 0.002, 2)] {
        world.set_target(
            0,
            Target {
                x_m: 1.0 + offset,
                y_m: 1.0,
                power: 10.0,
            },
        );
        world.step(&[VelocityCommand::STOP]).unwrap();
        assert_eq!(
            world.targets_found(),
            found,
            "target {offset} m from the centre"
        );
    }
}

#[test]
fn target_within_reach_is_found_counted_and_respawned_inside() {
    let mut world = World::new(config(1), 1, 10.0, 13).unwrap();
    world.set_pose(
        0,
        Pose2 {
            x_m: 1.0,
            y_m: 1.0,
            heading_rad: 0.0,
        },
    );
    world.set_target(
        0,
        Target {
            x_m: 1.105,
            y_m: 1.0,
            power: 10.0,
        },
    );
    world.step(&[VelocityCommand::STOP]).unwrap();
    assert_eq!(
        world.targets_found(),
        0,
        "0.105 m is outside the 0.10 m reach"
    );
    world.set_target(
        0,
        Target {
            x_m: 1.095,
            y_m: 1.0,
            power: 10.0,
        },
    );
    world.step(&[VelocityCommand::STOP]).unwrap();
    assert_eq!(world.targets_found(), 1);
    let t = world.targets()[0];
    assert!(
        (t.x_m - 1.095).abs() > 1e-6 || (t.y_m - 1.0).abs() > 1e-6,
        "moved"
    );
    assert_eq!(t.power, 10.0);
    // Respawns land inside the arena.
    for k in 0..200 {
        let t = world.targets()[0];
        assert!(
            (0.0..=4.0).contains(&t.x_m) && (0.0..=4.0).contains(&t.y_m),
            "{t:?}"
        );
        let p = world.pose(0);
        world.set_target(
            0,
            Target {
                x_m: p.x_m + 0.05,
                y_m: p.y_m,
                ..t
            },
        );
        world.step(&[VelocityCommand::STOP]).unwrap();
        assert_eq!(world.targets_found(), 2 + k);
    }
}

#[test]
fn proximity_sees_walls_and_robots_in_front_only() {
    let mut world = World::new(config(2), 0, 10.0, 14).unwrap();
    let clear = world.config().proximity.clear_value();
    world.set_pose(
        0,
        Pose2 {
            x_m: 2.0,
            y_m: 2.0,
            heading_rad: 0.0,
        },
    );
    world.set_pose(
        1,
        Pose2 {
            x_m: 3.0,
            y_m: 3.0,
            heading_rad: 0.0,
        },
    );
    assert_eq!(world.proximity(0), [clear; 8]);
    // A robot 0.02 m ahead of the front sensors' rays (centre at 0.035+0.02+0.037 ahead).
    world.set_pose(
        1,
        Pose2 {
            x_m: 2.0 + 0.035 + 0.02 + 0.037,
            y_m: 2.0,
            heading_rad: 0.0,
        },
    );
    let p = world.proximity(0);
    assert!(p[0] > 200.0 && p[7] > 200.0, "front sensors {p:?}");
    assert_eq!(p[3], clear);
    assert_eq!(p[4], clear);
    // A wall on the left: ps5 (+90°) sees it, ps2 (−90°) does not.
    world.set_pose(
        1,
        Pose2 {
            x_m: 3.0,
            y_m: 3.0,
            heading_rad: 0.0,
        },
    );
    world.set_pose(
        0,
        Pose2 {
            x_m: 2.0,
            y_m: 4.0 - 0.06,
            heading_rad: 0.0,
        },
    );
    let p = world.proximity(0);
    assert!(p[5] > 250.0, "ps5 is 0.025 m from the wall: {p:?}");
    assert_eq!(p[2], clear);
}

#[test]
fn neighbours_have_range_bearing_and_shared_intensity() {
    let mut world = World::new(config(3), 0, 10.0, 15).unwrap();
    world.set_pose(
        0,
        Pose2 {
            x_m: 1.0,
            y_m: 1.0,
            heading_rad: PI / 2.0,
        },
    );
    world.set_pose(
        1,
        Pose2 {
            x_m: 2.0,
            y_m: 1.0,
            heading_rad: 0.0,
        },
    );
    world.set_pose(
        2,
        Pose2 {
            x_m: 1.0,
            y_m: 3.5,
            heading_rad: 0.0,
        },
    );
    let mut seen = vec![];
    world.for_each_neighbour(0, 1.5, &mut |r| seen.push(r));
    assert_eq!(seen.len(), 1);
    assert!((seen[0].range_m - 1.0).abs() < 1e-12);
    // Robot 1 is to the right of a robot facing +y: bearing −90°.
    assert!((seen[0].bearing_rad + PI / 2.0).abs() < 1e-12);
    assert_eq!(seen[0].intensity, world.intensity(1));
    let mut all = 0;
    world.for_each_neighbour(0, 10.0, &mut |_| all += 1);
    assert_eq!(all, 2, "3.9 m hardware range covers both");
    // A controller that shares something else (`model.controller.shared_intensity`): the
    // board reports it, the brightest choice uses it; `None` or NaN falls back to the sensor.
    let sensed = world.intensity(1);
    world.set_shared_intensity(1, Some(sensed + 100.0));
    let mut seen = vec![];
    world.for_each_neighbour(0, 1.5, &mut |r| seen.push(r));
    assert_eq!(seen[0].intensity, sensed + 100.0);
    let brightest = world.brightest_neighbour(0, 1.5, sensed + 50.0).unwrap();
    assert_eq!(brightest.intensity, sensed + 100.0);
    for fallback in [None, Some(f64::NAN)] {
        world.set_shared_intensity(1, fallback);
        assert_eq!(world.shared_intensity(1), sensed);
        assert!(world.brightest_neighbour(0, 1.5, sensed + 50.0).is_none());
    }
    world.set_shared_intensity(7, Some(1.0)); // no such robot: ignored
    let mut c = config(2);
    c.range_and_bearing.range_m = 0.5;
    let world = World::new(c, 0, 10.0, 16).unwrap();
    let mut far = 0;
    world.for_each_neighbour(0, 10.0, &mut |r| {
        assert!(r.range_m <= 0.5);
        far += 1
    });
    assert!(far <= 1);
}

#[test]
fn same_seed_same_world_different_seed_different_world() {
    let trace = |seed| {
        let mut world = World::new(config(20), 3, 10.0, seed).unwrap();
        run(
            &mut world,
            VelocityCommand {
                linear_m_s: 0.12,
                angular_rad_s: 0.3,
            },
            60.0,
        );
        (0..20)
            .map(|i| (world.pose(i), world.intensity(i)))
            .collect::<Vec<_>>()
    };
    assert_eq!(trace(7), trace(7));
    assert_ne!(trace(7), trace(8));
}

/// A sensor that only has `for_each_within`, so `brightest_within` is the trait's default.
struct Listed(Vec<epuck_interfaces::robot::NeighbourReading>);

impl epuck_interfaces::robot::NeighbourSensor for Listed {
    fn for_each_within(
        &self,
        max_range_m: f64,
        visit: &mut dyn FnMut(epuck_interfaces::robot::NeighbourReading),
    ) {
        self.0.as_slice().for_each_within(max_range_m, visit)
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    /// The world's fast brightest-neighbour query picks exactly what the trait's generic
    /// definition picks from the full list of readings.
    #[test]
    fn brightest_neighbour_matches_the_generic_definition(
        seed in any::<u64>(), robots in 2usize..60, range in 0.0f64..5.0, above in 0.0f64..40.0,
    ) {
        use epuck_interfaces::robot::NeighbourSensor;
        let mut world = World::new(config(robots), 3, 10.0, seed).unwrap();
        run(&mut world, VelocityCommand { linear_m_s: 0.1, angular_rad_s: 0.3 }, 3.0);
        for i in 0..robots {
            let mut all = vec![];
            world.for_each_neighbour(i, f64::INFINITY, &mut |r| all.push(r));
            let generic = Listed(all).brightest_within(range, above);
            let fast = world.robot(i).brightest_within(range, above);
            prop_assert_eq!(generic, fast);
        }
    }
}

/// What a robot reports as its best place is where it sensed the highest intensity since
/// its evaluation began (`reset_best`), kept every step from the intensity it senses, and
/// its neighbours read it over relative localisation.
#[test]
fn reported_best_is_the_brightest_place_sensed_since_the_reset() {
    let mut c = config(2);
    c.emission.noise_sigma = 0.0;
    let mut world = World::new(c, 1, 10.0, 3).unwrap();
    world.set_target(
        0,
        Target {
            x_m: 3.0,
            y_m: 2.0,
            power: 10.0,
        },
    );
    let at = |x_m, y_m| Pose2 {
        x_m,
        y_m,
        heading_rad: 0.0,
    };
    // 0.3 m beside the target's line: never within the found radius, never at the cap.
    world.set_pose(0, at(0.5, 2.3));
    world.set_pose(1, at(0.5, 0.5));
    world.step(&[VelocityCommand::STOP; 2]).unwrap();
    world.reset_bests();
    let start = world.reported_best(0);
    assert_eq!((start.x_m, start.y_m), (0.5, 2.3));
    assert_eq!(start.intensity, world.intensity(0));
    // Along the target, and past it: the best is the closest place.
    let mut closest = (f64::INFINITY, 0.0);
    for _ in 0..400 {
        world
            .step(&[
                VelocityCommand {
                    linear_m_s: 0.12,
                    angular_rad_s: 0.0,
                },
                VelocityCommand::STOP,
            ])
            .unwrap();
        let p = world.pose(0);
        let d = (p.x_m - 3.0).hypot(p.y_m - 2.0);
        if d < closest.0 {
            closest = (d, p.x_m);
        }
    }
    let best = world.reported_best(0);
    assert!(world.pose(0).x_m > 3.5, "drove past the target");
    assert!(
        (best.x_m - closest.1).abs() < 1e-12,
        "{best:?} vs {closest:?}"
    );
    assert!(best.intensity > world.intensity(0));
    let mut heard = vec![];
    world.for_each_neighbour(1, 10.0, &mut |r| heard.push(r.best));
    assert_eq!(heard, vec![best]);
    // The next evaluation starts from where the robot is.
    world.reset_best(0);
    assert_eq!(world.reported_best(0).x_m, world.pose(0).x_m);
    world.reset_best(9); // no such robot: ignored
}
