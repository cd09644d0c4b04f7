//! The world's shortcuts change nothing but speed, bit for bit: a crowded world stepped
//! with and without grids stays identical, and so do its neighbour queries; the IR rays
//! skipped would have missed; a repeated command drives as a newly computed one.

use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;

use super::*;
use epuck_interfaces::robot::{
    NeighbourReading, NeighbourSensor, Pose2, VelocityCommand, WheelSpeeds,
};

fn pair(robots: usize, targets: usize) -> (World, World) {
    let config = WorldConfig {
        robots,
        ..WorldConfig::default()
    };
    let grid = World::with_grid_min_points(config.clone(), targets, 10.0, 7, 1).unwrap();
    let scan = World::with_grid_min_points(config, targets, 10.0, 7, usize::MAX).unwrap();
    assert!(grid.robot_grid.is_some() && grid.target_grid.is_some() == (targets > 0));
    assert!(scan.robot_grid.is_none() && scan.target_grid.is_none());
    (grid, scan)
}

fn neighbours(world: &World, i: usize, range_m: f64) -> Vec<(u32, u64, u64)> {
    let mut seen = vec![];
    world.for_each_neighbour(i, range_m, &mut |r| {
        seen.push((r.robot_id, r.range_m.to_bits(), r.bearing_rad.to_bits()))
    });
    seen
}

#[test]
fn grids_change_nothing_but_speed() {
    // 300 robots in the 4 m arena (crowded: many contacts and IR hits), 80 targets so
    // that some are found and moved every few steps.
    let (mut grid, mut scan) = pair(300, 80);
    assert_eq!(grid.x, scan.x, "placement differs");
    let mut rng = Pcg64Mcg::seed_from_u64(3);
    let mut commands = vec![VelocityCommand::default(); 300];
    for step in 0..400 {
        if step % 20 == 0 {
            for c in &mut commands {
                *c = VelocityCommand {
                    linear_m_s: rng.random_range(-0.05..0.13),
                    angular_rad_s: rng.random_range(-2.0..2.0),
                };
            }
        }
        grid.step(&commands).unwrap();
        scan.step(&commands).unwrap();
        assert_eq!(grid.x, scan.x, "step {step}");
        assert_eq!(grid.y, scan.y, "step {step}");
        assert_eq!(grid.intensity, scan.intensity, "step {step}");
        assert_eq!(grid.targets, scan.targets, "step {step}");
        if step % 50 == 0 {
            for i in (0..300).step_by(7) {
                for range in [0.0, 0.1, 0.35, 0.8, 5.0] {
                    assert_eq!(neighbours(&grid, i, range), neighbours(&scan, i, range));
                    let (g, s) = (grid.robot(i), scan.robot(i));
                    for above in [0.0, 8.0, 20.0] {
                        let key = |r: Option<NeighbourReading>| r.map(|r| r.robot_id);
                        assert_eq!(
                            key(g.brightest_within(range, above)),
                            key(s.brightest_within(range, above))
                        );
                    }
                }
            }
        }
    }
    assert!(grid.targets_found() > 10, "found {}", grid.targets_found());
    assert_eq!(grid.targets_found(), scan.targets_found());
    // Placement again (between evaluations), in the crowded arena.
    grid.place_robots().unwrap();
    scan.place_robots().unwrap();
    assert_eq!((grid.x, grid.y), (scan.x, scan.y));
}

#[test]
fn brightest_neighbour_ties_go_to_the_lowest_index() {
    let (mut grid, mut scan) = pair(100, 0);
    for world in [&mut grid, &mut scan] {
        for (j, x_m) in [(0, 2.0), (40, 2.1), (12, 2.2), (77, 2.3)] {
            let pose = Pose2 {
                x_m,
                y_m: 2.0,
                heading_rad: 0.0,
            };
            world.set_pose(j, pose);
            if j != 0 {
                world.set_shared_intensity(j, Some(500.0));
            }
        }
        let brightest = world.robot(0).brightest_within(0.5, 0.0).unwrap();
        assert_eq!(brightest.robot_id, 12);
    }
}

#[test]
fn skipped_rays_miss() {
    // Robots crowded into a small arena (many touching, some overlapping before contacts
    // push them apart): the robot-ray hits after each step equal those of tracing every
    // ray of every robot at every other robot, which skips nothing.
    let config = WorldConfig {
        robots: 120,
        arena: epuck_interfaces::config::world::ArenaConfig {
            width_m: 1.5,
            height_m: 1.5,
        },
        ..WorldConfig::default()
    };
    let mut world = World::with_grid_min_points(config, 0, 10.0, 5, usize::MAX).unwrap();
    let g = world.config.geometry.clone();
    let range = world.config.proximity.range_m();
    let (w, h) = (world.config.arena.width_m, world.config.arena.height_m);
    let mut rng = Pcg64Mcg::seed_from_u64(9);
    let mut commands = vec![VelocityCommand::default(); 120];
    let mut robot_hits = 0;
    for step in 0..60 {
        if step % 10 == 0 {
            for c in &mut commands {
                *c = VelocityCommand {
                    linear_m_s: rng.random_range(-0.05..0.13),
                    angular_rad_s: rng.random_range(-2.0..2.0),
                };
            }
        }
        world.step(&commands).unwrap();
        for i in 0..120 {
            let (c, s) = world.heading_dir[i];
            for (k, &(lc, ls)) in world.sensor_dirs.iter().enumerate() {
                let (dx, dy) = (c * lc - s * ls, s * lc + c * ls);
                let ox = world.x[i] + dx * g.proximity_mount_radius_m;
                let oy = world.y[i] + dy * g.proximity_mount_radius_m;
                let mut best = f64::INFINITY;
                for j in (0..120).filter(|&j| j != i) {
                    let hit =
                        sensing::ray_disc(ox, oy, dx, dy, world.x[j], world.y[j], g.body_radius_m);
                    if let Some(t) = hit.filter(|&t| t <= range) {
                        best = best.min(t);
                    }
                }
                let traced = world.ray_hits[i][k];
                // A wall nearer than every robot is the only other thing a ray reports.
                let near_wall = ox < range || oy < range || ox > w - range || oy > h - range;
                if best.is_finite() {
                    robot_hits += 1;
                    assert!(
                        traced == best || (near_wall && traced < best),
                        "robot {i} sensor {k} step {step}: {traced} against {best}"
                    );
                } else {
                    assert!(traced.is_infinite() || near_wall, "robot {i} sensor {k}");
                }
            }
        }
    }
    assert!(
        robot_hits > 1000,
        "only {robot_hits} robot hits: not crowded enough"
    );
}

#[test]
fn repeated_commands_drive_as_computed_ones() {
    // The wheel speeds are kept from the last command while it repeats: they must be what
    // the kinematics give for every command, bit for bit (0.0 and -0.0 differ in sign),
    // and stopped wheels after the robots are placed again.
    let config = WorldConfig {
        robots: 3,
        ..WorldConfig::default()
    };
    let geometry = config.geometry.clone();
    let mut world = World::new(config, 1, 10.0, 11).unwrap();
    let bits = |w: WheelSpeeds| (w.left_rad_s.to_bits(), w.right_rad_s.to_bits());
    let command = |linear_m_s, angular_rad_s| VelocityCommand {
        linear_m_s,
        angular_rad_s,
    };
    let sequence = [
        command(0.1, 0.0),
        command(0.1, 0.0),
        command(0.0, 0.0),
        command(-0.0, 0.0),
        command(-0.0, 0.0),
        command(0.0, -0.0),
        command(0.0, 2.0),
        command(0.0, 2.0),
        command(f64::NAN, 1.0),
        command(f64::NAN, 1.0),
        command(0.5, 40.0),
    ];
    for (step, &c) in sequence.iter().enumerate() {
        world.step(&[c, sequence[0], c]).unwrap();
        for (i, expected) in [(0, c), (1, sequence[0]), (2, c)] {
            assert_eq!(
                bits(world.wheel_speeds(i)),
                bits(geometry.wheel_speeds(expected)),
                "robot {i} at step {step}, command {expected:?}"
            );
        }
    }
    world.step(&[sequence[0]; 3]).unwrap();
    world.place_robots().unwrap();
    let stopped = bits(geometry.wheel_speeds(VelocityCommand::STOP));
    for i in 0..3 {
        assert_eq!(
            bits(world.wheel_speeds(i)),
            stopped,
            "robot {i} placed again"
        );
    }
    // The command from before the placement, again: its wheel speeds, not the stopped ones.
    world.step(&[sequence[0]; 3]).unwrap();
    for i in 0..3 {
        assert_eq!(
            bits(world.wheel_speeds(i)),
            bits(geometry.wheel_speeds(sequence[0]))
        );
    }
}
