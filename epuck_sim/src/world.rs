//! The world's state and its control step.
//!
//! One [`World::step`] is one 64-ms control step (§4.1): wheels follow the commands, robots
//! move, contacts are resolved, targets within reach are found and moved, and every
//! sensor is sampled for the next observation.
//!
//! Contacts: rapier2d's geometry (its `parry` narrow phase) computes every robot–robot and
//! robot–wall contact; the pairs come from a sweep-and-prune broad phase; penetration is
//! removed by position projection. Stepping rapier's full physics pipeline every control
//! step measured ≈ 27 µs for 54 bodies here, i.e. ≈ 50 ms per 120-s evaluation, five times
//! the whole budget (BENCHMARKS.md), and e-pucks at ≤ 0.13 m/s need no dynamics: they are
//! kinematic discs that slide along each other and the walls. Headings are not changed by
//! contacts.

use epuck_interfaces::robot::{
    NeighbourReading, NeighbourSensor, Observation, PROXIMITY_SENSORS, Pose2, ProximityReadings,
    ReportedBest, VelocityCommand, WheelSpeeds, wrap_angle,
};
use rand::{RngExt, SeedableRng};
use rand_distr::StandardNormal;
use rand_pcg::Pcg64Mcg;
use rapier2d::parry::{
    math::{Pose, Vector},
    query,
    shape::{Ball, HalfSpace},
};
use serde::{Deserialize, Serialize};

use crate::grid::{CellGrid, GRID_MIN_POINTS};
use crate::{SimError, WorldConfig, broad_phase::SweepAndPrune};
use epuck_interfaces::config::{ConfigError, IntensityCap};

/// Placement attempts per robot before giving up.
const PLACEMENT_ATTEMPTS: usize = 10_000;
/// Extra reach of the broad phase, so that pairs found before contact projection still
/// cover robots moved by it.
const BROAD_PHASE_MARGIN_M: f64 = 0.02;

thread_local! {
    /// Scratch list of indices near a place, for the grid paths (taken and put back, so a
    /// nested query gets a fresh one).
    static NEAR: std::cell::Cell<Vec<u32>> = const { std::cell::Cell::new(Vec::new()) };
}

/// An emitting target.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Target {
    pub x_m: f64,
    pub y_m: f64,
    /// Emission power P_j.
    pub power: f64,
}

/// The world: arena, robots, targets and the random stream that drives them.
#[derive(Debug, Clone)]
pub struct World {
    config: WorldConfig,
    rng: Pcg64Mcg,
    x: Vec<f64>,
    y: Vec<f64>,
    heading: Vec<f64>,
    /// `(cos, sin)` of `heading`, kept in step with it: integration and the IR rays need
    /// them every step, and robots driving straight do not change them.
    heading_dir: Vec<(f64, f64)>,
    wheels: Vec<WheelSpeeds>,
    intensity: Vec<f64>,
    /// What each robot shares over relative localisation when its controller says
    /// ([`World::set_shared_intensity`]); `None`: its latest sensed intensity.
    shared: Vec<Option<f64>>,
    /// Where each robot sensed the highest intensity since its evaluation began
    /// ([`World::reset_best`]): what it reports over relative localisation. Kept by the
    /// world from the intensity it senses, as the shared intensity is, so the in-process
    /// run and the simulator node report the same without a topic from the robots.
    best: Vec<ReportedBest>,
    proximity: Vec<ProximityReadings>,
    /// Nearest hit per sensor this step (scratch).
    ray_hits: Vec<[f64; PROXIMITY_SENSORS]>,
    /// Which robots have a hit this step (scratch).
    sees_something: Vec<bool>,
    targets: Vec<Target>,
    targets_found: u64,
    steps: u64,
    broad_phase: SweepAndPrune,
    /// Point counts from which robots and targets are indexed in grids
    /// ([`GRID_MIN_POINTS`]).
    grid_min_points: usize,
    /// Robots binned by place, rebuilt whenever they move, for neighbour queries; `None`
    /// below [`GRID_MIN_POINTS`] robots, where a scan is faster (same answers).
    robot_grid: Option<CellGrid>,
    /// Targets binned by place, rebuilt whenever one moves, for finding them; `None` while
    /// there are fewer than [`GRID_MIN_POINTS`].
    target_grid: Option<CellGrid>,
    /// Sensor directions in the robot frame, (cos, sin).
    sensor_dirs: [(f64, f64); PROXIMITY_SENSORS],
    body: Ball,
    walls: [(Pose, HalfSpace); 4],
}

impl World {
    /// A world with robots placed at random without overlap and the given targets placed
    /// uniformly at random. Deterministic for `seed`.
    pub fn new(
        config: WorldConfig,
        targets: usize,
        power: f64,
        seed: u64,
    ) -> Result<Self, SimError> {
        Self::with_grid_min_points(config, targets, power, seed, GRID_MIN_POINTS)
    }

    /// [`Self::new`] indexing robots and targets in grids from `grid_min_points` on (tests
    /// compare the grid and scan paths with it).
    fn with_grid_min_points(
        config: WorldConfig,
        targets: usize,
        power: f64,
        seed: u64,
        grid_min_points: usize,
    ) -> Result<Self, SimError> {
        config.validate()?;
        let max_targets = epuck_interfaces::config::limits::MAX_TARGETS;
        if targets > max_targets {
            return Err(ConfigError::invalid(
                "scenario.phases.targets",
                format!("must be at most {max_targets}, got {targets}"),
            )
            .into());
        }
        if !(power.is_finite() && power >= 0.0) {
            return Err(ConfigError::invalid(
                "scenario.phases.power",
                format!("must be finite and >= 0, got {power}"),
            )
            .into());
        }
        let n = config.robots;
        let (w, h) = (config.arena.width_m as f32, config.arena.height_m as f32);
        let walls = [
            (
                Pose::translation(0.0, 0.0),
                HalfSpace::new(Vector::new(-1.0, 0.0)),
            ),
            (
                Pose::translation(w, 0.0),
                HalfSpace::new(Vector::new(1.0, 0.0)),
            ),
            (
                Pose::translation(0.0, 0.0),
                HalfSpace::new(Vector::new(0.0, -1.0)),
            ),
            (
                Pose::translation(0.0, h),
                HalfSpace::new(Vector::new(0.0, 1.0)),
            ),
        ];
        let mut sensor_dirs = [(0.0, 0.0); PROXIMITY_SENSORS];
        for (dir, angle) in sensor_dirs
            .iter_mut()
            .zip(config.geometry.proximity_angles_rad)
        {
            *dir = (angle.cos(), angle.sin());
        }
        let clear = config.proximity.clear_value();
        let mut world = Self {
            body: Ball::new(config.geometry.body_radius_m as f32),
            rng: Pcg64Mcg::seed_from_u64(seed),
            x: vec![0.0; n],
            y: vec![0.0; n],
            heading: vec![0.0; n],
            heading_dir: vec![(1.0, 0.0); n],
            wheels: vec![
                WheelSpeeds {
                    left_rad_s: 0.0,
                    right_rad_s: 0.0
                };
                n
            ],
            intensity: vec![0.0; n],
            shared: vec![None; n],
            best: vec![ReportedBest::NONE; n],
            proximity: vec![[clear; PROXIMITY_SENSORS]; n],
            ray_hits: vec![[f64::INFINITY; PROXIMITY_SENSORS]; n],
            sees_something: vec![false; n],
            targets: Vec::new(),
            targets_found: 0,
            steps: 0,
            broad_phase: SweepAndPrune::new(n),
            // Cells a quarter of the relative-localisation range: a query at half that range
            // covers 5 × 5 cells, not many more robots than are in range.
            grid_min_points,
            robot_grid: (n >= grid_min_points).then(|| {
                CellGrid::new(
                    config.arena.width_m,
                    config.arena.height_m,
                    0.25 * config.range_and_bearing.range_m,
                )
            }),
            target_grid: None,
            sensor_dirs,
            walls,
            config,
        };
        world.place_robots()?;
        world.set_targets(targets, power)?;
        world.sense();
        // The first evaluation begins here: every robot's best is where it stands.
        world.reset_bests();
        Ok(world)
    }

    /// Put every robot at a uniformly random free place with a random heading.
    pub fn place_robots(&mut self) -> Result<(), SimError> {
        let r = self.config.geometry.body_radius_m;
        let gap = self.config.placement_clearance_m;
        let (w, h) = (self.config.arena.width_m, self.config.arena.height_m);
        let lo = r + gap;
        if w - lo <= lo || h - lo <= lo {
            return Err(SimError::Placement {
                robots: self.robot_count(),
                attempts: 0,
            });
        }
        let min_d = 2.0 * r + gap;
        let min_d2 = min_d.powi(2);
        // Large swarms check a new place against the robots placed in nearby cells only;
        // the answer is the same as against all of them.
        let mut placed_grid = (self.robot_count() >= self.grid_min_points)
            .then(|| PlacementGrid::new(w, h, min_d, self.robot_count()));
        for i in 0..self.robot_count() {
            let mut placed = false;
            for _ in 0..PLACEMENT_ATTEMPTS {
                let x = self.rng.random_range(lo..w - lo);
                let y = self.rng.random_range(lo..h - lo);
                let clear_of =
                    |j: usize| (self.x[j] - x).powi(2) + (self.y[j] - y).powi(2) >= min_d2;
                let free = match &placed_grid {
                    Some(grid) => grid.all_near(x, y, clear_of),
                    None => (0..i).all(clear_of),
                };
                if free {
                    self.x[i] = x;
                    self.y[i] = y;
                    if let Some(grid) = &mut placed_grid {
                        grid.insert(i, x, y);
                    }
                    self.heading[i] = self
                        .rng
                        .random_range(-std::f64::consts::PI..std::f64::consts::PI);
                    self.heading_dir[i] = (self.heading[i].cos(), self.heading[i].sin());
                    placed = true;
                    break;
                }
            }
            if !placed {
                return Err(SimError::Placement {
                    robots: self.robot_count(),
                    attempts: PLACEMENT_ATTEMPTS,
                });
            }
        }
        self.wheels.fill(WheelSpeeds {
            left_rad_s: 0.0,
            right_rad_s: 0.0,
        });
        self.sense();
        Ok(())
    }

    /// Replace all targets by `count` targets of power `power` at uniformly random places
    /// (a scenario phase change, §5).
    pub fn set_targets(&mut self, count: usize, power: f64) -> Result<(), SimError> {
        if !(power.is_finite() && power >= 0.0) {
            return Err(ConfigError::invalid(
                "scenario.phases.power",
                format!("must be finite and >= 0, got {power}"),
            )
            .into());
        }
        self.targets.clear();
        for _ in 0..count {
            let (x_m, y_m) = self.random_target_place();
            self.targets.push(Target { x_m, y_m, power });
        }
        self.rebuild_target_grid();
        self.sense();
        Ok(())
    }

    fn random_target_place(&mut self) -> (f64, f64) {
        let x = self.rng.random::<f64>() * self.config.arena.width_m;
        let y = self.rng.random::<f64>() * self.config.arena.height_m;
        (x, y)
    }

    /// Advance one control step with one command per robot.
    pub fn step(&mut self, commands: &[VelocityCommand]) -> Result<(), SimError> {
        if commands.len() != self.robot_count() {
            return Err(SimError::CommandCount {
                expected: self.robot_count(),
                got: commands.len(),
            });
        }
        let geometry = &self.config.geometry;
        let dt = self.config.control_step_s;
        for (i, &cmd) in commands.iter().enumerate() {
            let wheels = geometry.wheel_speeds(cmd);
            self.wheels[i] = wheels;
            let twist = geometry.twist(wheels);
            integrate(
                &mut self.x[i],
                &mut self.y[i],
                &mut self.heading[i],
                &mut self.heading_dir[i],
                twist,
                dt,
            );
        }
        let reach = self.sensor_reach_m() + BROAD_PHASE_MARGIN_M;
        self.broad_phase.update(&self.x, &self.y, reach);
        self.resolve_contacts();
        self.find_targets();
        self.steps += 1;
        self.sense();
        Ok(())
    }

    /// Distance between two robot centres below which one may see the other with its IR
    /// sensors.
    fn sensor_reach_m(&self) -> f64 {
        let g = &self.config.geometry;
        (g.proximity_mount_radius_m + self.config.proximity.range_m()).max(g.body_radius_m)
            + g.body_radius_m
    }

    fn resolve_contacts(&mut self) {
        let r = self.config.geometry.body_radius_m;
        let touch2 = (2.0 * r + BROAD_PHASE_MARGIN_M).powi(2);
        let tolerance = self.config.contacts.tolerance_m;
        for _ in 0..self.config.contacts.max_iterations.max(1) {
            let mut worst = 0.0f64;
            for &(a, b) in self.broad_phase.pairs() {
                let (a, b) = (a as usize, b as usize);
                let (dx, dy) = (self.x[b] - self.x[a], self.y[b] - self.y[a]);
                if dx * dx + dy * dy >= touch2 {
                    continue;
                }
                // Relative pose of b seen from a, in f32 around a, so precision does not
                // depend on where in the arena the pair is.
                let pos12 = Pose::translation(dx as f32, dy as f32);
                let Some(contact) =
                    query::contact::contact_ball_ball(&pos12, &self.body, &self.body, 0.0)
                else {
                    continue;
                };
                let depth = -(contact.dist as f64);
                if depth <= 0.0 {
                    continue;
                }
                worst = worst.max(depth);
                let (nx, ny) = (contact.normal1.x as f64, contact.normal1.y as f64);
                let half = 0.5 * depth;
                self.x[a] -= nx * half;
                self.y[a] -= ny * half;
                self.x[b] += nx * half;
                self.y[b] += ny * half;
            }
            worst = worst.max(self.resolve_walls());
            if worst <= tolerance {
                break;
            }
        }
    }

    /// Push robots out of the walls; returns the deepest penetration found.
    fn resolve_walls(&mut self) -> f64 {
        let r = self.config.geometry.body_radius_m;
        let (w, h) = (self.config.arena.width_m, self.config.arena.height_m);
        let mut worst = 0.0f64;
        for i in 0..self.robot_count() {
            let (x, y) = (self.x[i], self.y[i]);
            if x > r && x < w - r && y > r && y < h - r {
                continue;
            }
            let ball_pose = Pose::translation(x as f32, y as f32);
            for (wall_pose, wall) in &self.walls {
                let Ok(Some(contact)) =
                    query::contact(&ball_pose, &self.body, wall_pose, wall, 0.0)
                else {
                    continue;
                };
                let depth = -(contact.dist as f64);
                if depth > 0.0 {
                    worst = worst.max(depth);
                    self.x[i] -= contact.normal1.x as f64 * depth;
                    self.y[i] -= contact.normal1.y as f64 * depth;
                }
            }
            // parry works in f32: make the wall exact in f64.
            self.x[i] = self.x[i].clamp(r, w - r);
            self.y[i] = self.y[i].clamp(r, h - r);
        }
        worst
    }

    /// A target is found when a robot comes within the found radius (of its centre or its
    /// edge, `found_measured_from`); it is counted and moved to a uniformly random new place
    /// (§4.1).
    fn find_targets(&mut self) {
        let found2 = self
            .config
            .emission
            .found_distance_m(self.config.geometry.body_radius_m)
            .powi(2);
        if self.target_grid.is_some() {
            return self.find_targets_in_grid(found2);
        }
        for i in 0..self.robot_count() {
            for t in 0..self.targets.len() {
                self.find_target(i, t, found2);
            }
        }
    }

    /// Robot `i` finds target `t` if it is within the found distance (`found2`, squared):
    /// counted, and moved at once, so the next robot sees it in its new place.
    fn find_target(&mut self, i: usize, t: usize, found2: f64) -> bool {
        let target = self.targets[t];
        let found = (self.x[i] - target.x_m).powi(2) + (self.y[i] - target.y_m).powi(2) < found2;
        if found {
            self.targets_found += 1;
            let (x_m, y_m) = self.random_target_place();
            self.targets[t] = Target { x_m, y_m, ..target };
        }
        found
    }

    /// [`Self::find_targets`] with the targets near each robot taken from the grid, in
    /// ascending index as the scan takes them, so the same robots find the same targets
    /// and the random stream is drawn in the same order.
    fn find_targets_in_grid(&mut self, found2: f64) {
        let reach = found2.sqrt();
        let mut near = NEAR.take();
        for i in 0..self.robot_count() {
            near.clear();
            if let Some(grid) = &self.target_grid {
                grid.for_each_near(self.x[i], self.y[i], reach, |t| near.push(t as u32));
            }
            near.sort_unstable();
            for &t in &near {
                if self.find_target(i, t as usize, found2) {
                    self.rebuild_target_grid();
                }
            }
        }
        NEAR.set(near);
    }

    /// Index the targets in a grid when there are enough of them to pay for it, and always
    /// with a sensing range (whose sum then runs in the grid's order, whatever the count).
    fn rebuild_target_grid(&mut self) {
        let range = self.config.emission.sensing_range_m;
        if self.targets.len() < self.grid_min_points && range.is_none() {
            self.target_grid = None;
            return;
        }
        let (w, h) = (self.config.arena.width_m, self.config.arena.height_m);
        // Cells of at least twice the found distance, at most 64 a side: finding covers 2 × 2
        // cells, and a rebuild (after every find) clears at most 4096 cells. With a sensing
        // range, half the range: its sum covers 5 × 5 cells.
        let found = self
            .config
            .emission
            .found_distance_m(self.config.geometry.body_radius_m);
        let cell_m = match range {
            Some(range) => (0.5 * range).max(2.0 * found),
            None => (2.0 * found).max(w.max(h) / 64.0),
        };
        let grid = self
            .target_grid
            .get_or_insert_with(|| CellGrid::new(w, h, cell_m));
        let targets = &self.targets;
        grid.rebuild(targets.len(), |t| (targets[t].x_m, targets[t].y_m));
    }

    /// Sample every robot's intensity and proximity sensors.
    fn sense(&mut self) {
        if let Some(grid) = &mut self.robot_grid {
            let (x, y) = (&self.x, &self.y);
            grid.rebuild(x.len(), |i| (x[i], y[i]));
        }
        let emission = &self.config.emission;
        for i in 0..self.x.len() {
            let noise: f64 = self.rng.sample(StandardNormal);
            let mut sum = (noise * emission.noise_sigma).abs();
            match (emission.sensing_range_m, &self.target_grid) {
                // Only the targets within range, from the grid's cells around the robot.
                (Some(range), Some(grid)) => {
                    let (x, y, targets) = (self.x[i], self.y[i], &self.targets);
                    grid.for_each_near(x, y, range, |t| {
                        let target = &targets[t];
                        let d2 = (x - target.x_m).powi(2) + (y - target.y_m).powi(2);
                        if d2 <= range * range {
                            sum += target.power / d2.max(f64::MIN_POSITIVE);
                        }
                    });
                }
                // §4.1: every target, in index order.
                _ => {
                    for target in &self.targets {
                        let d2 =
                            (self.x[i] - target.x_m).powi(2) + (self.y[i] - target.y_m).powi(2);
                        sum += target.power / d2.max(f64::MIN_POSITIVE);
                    }
                }
            }
            let sensed = match emission.cap_applies_to {
                IntensityCap::SensingAndFitness => sum.min(emission.max_intensity),
                // The fitness meter caps its samples itself.
                IntensityCap::FitnessOnly => sum,
            };
            self.intensity[i] = sensed;
            if sensed > self.best[i].intensity {
                self.best[i] = ReportedBest {
                    x_m: self.x[i],
                    y_m: self.y[i],
                    intensity: sensed,
                };
            }
        }
        self.sense_proximity();
    }

    /// IR proximity: a ray per sensor against walls and nearby robots; the nearest hit goes
    /// through the response table, with the table's relative Gaussian noise. A sensor that
    /// sees nothing reads the table's far value without noise (the e-puck's ambient level),
    /// which spares the noise draws of the ≈ 95 % of sensor readings that see nothing.
    fn sense_proximity(&mut self) {
        let g = &self.config.geometry;
        let range = self.config.proximity.range_m();
        let wall_reach = g.proximity_mount_radius_m + range;
        let (w, h) = (self.config.arena.width_m, self.config.arena.height_m);
        let r = g.body_radius_m;
        self.ray_hits.fill([f64::INFINITY; PROXIMITY_SENSORS]);
        let mut any = std::mem::take(&mut self.sees_something);
        any.clear();
        any.resize(self.x.len(), false);
        // Walls.
        #[allow(clippy::needless_range_loop)] // indexes five parallel arrays
        for i in 0..self.x.len() {
            let (x, y) = (self.x[i], self.y[i]);
            if x > wall_reach && x < w - wall_reach && y > wall_reach && y < h - wall_reach {
                continue;
            }
            let (c, s) = self.heading_dir[i];
            for (k, &(lc, ls)) in self.sensor_dirs.iter().enumerate() {
                let (dx, dy) = (c * lc - s * ls, s * lc + c * ls);
                let (ox, oy) = (
                    x + dx * g.proximity_mount_radius_m,
                    y + dy * g.proximity_mount_radius_m,
                );
                let mut t = f64::INFINITY;
                if dx < 0.0 {
                    t = t.min(-ox / dx);
                } else if dx > 0.0 {
                    t = t.min((w - ox) / dx);
                }
                if dy < 0.0 {
                    t = t.min(-oy / dy);
                } else if dy > 0.0 {
                    t = t.min((h - oy) / dy);
                }
                let t = t.max(0.0);
                if t <= range && t < self.ray_hits[i][k] {
                    self.ray_hits[i][k] = t;
                    any[i] = true;
                }
            }
        }
        // Other robots, from the broad phase's pairs.
        for &(a, b) in self.broad_phase.pairs() {
            let (a, b) = (a as usize, b as usize);
            for (me, other) in [(a, b), (b, a)] {
                let (c, s) = self.heading_dir[me];
                for (k, &(lc, ls)) in self.sensor_dirs.iter().enumerate() {
                    let (dx, dy) = (c * lc - s * ls, s * lc + c * ls);
                    let ox = self.x[me] + dx * g.proximity_mount_radius_m;
                    let oy = self.y[me] + dy * g.proximity_mount_radius_m;
                    if let Some(t) = ray_disc(ox, oy, dx, dy, self.x[other], self.y[other], r)
                        && t <= range
                        && t < self.ray_hits[me][k]
                    {
                        self.ray_hits[me][k] = t;
                        any[me] = true;
                    }
                }
            }
        }
        let clear = self.config.proximity.clear_value();
        #[allow(clippy::needless_range_loop)] // indexes three parallel arrays
        for i in 0..self.x.len() {
            if !any[i] {
                self.proximity[i] = [clear; PROXIMITY_SENSORS];
                continue;
            }
            for k in 0..PROXIMITY_SENSORS {
                let t = self.ray_hits[i][k];
                self.proximity[i][k] = if t.is_finite() {
                    let (value, rel_noise) = self.config.proximity.response_at(t);
                    let z: f64 = self.rng.sample(StandardNormal);
                    (value * (1.0 + rel_noise * z)).max(0.0)
                } else {
                    clear
                };
            }
        }
        self.sees_something = any;
    }

    pub fn config(&self) -> &WorldConfig {
        &self.config
    }

    pub fn robot_count(&self) -> usize {
        self.x.len()
    }

    /// Simulated time since the world was made.
    pub fn time_s(&self) -> f64 {
        self.steps as f64 * self.config.control_step_s
    }

    pub fn steps(&self) -> u64 {
        self.steps
    }

    pub fn targets(&self) -> &[Target] {
        &self.targets
    }

    /// Targets found since the world was made (group fitness is the difference over an
    /// evaluation).
    pub fn targets_found(&self) -> u64 {
        self.targets_found
    }

    pub fn pose(&self, i: usize) -> Pose2 {
        Pose2 {
            x_m: self.x[i],
            y_m: self.y[i],
            heading_rad: self.heading[i],
        }
    }

    pub fn intensity(&self, i: usize) -> f64 {
        self.intensity[i]
    }

    pub fn proximity(&self, i: usize) -> ProximityReadings {
        self.proximity[i]
    }

    pub fn wheel_speeds(&self, i: usize) -> WheelSpeeds {
        self.wheels[i]
    }

    /// Move a robot (tests, scripted set-ups). The position is clamped into the arena.
    pub fn set_pose(&mut self, i: usize, pose: Pose2) {
        let r = self.config.geometry.body_radius_m;
        self.x[i] = pose.x_m.clamp(r, self.config.arena.width_m - r);
        self.y[i] = pose.y_m.clamp(r, self.config.arena.height_m - r);
        self.heading[i] = wrap_angle(pose.heading_rad);
        self.heading_dir[i] = (self.heading[i].cos(), self.heading[i].sin());
        self.broad_phase.update(
            &self.x,
            &self.y,
            self.sensor_reach_m() + BROAD_PHASE_MARGIN_M,
        );
        self.sense();
    }

    /// Move a target (tests, scripted set-ups).
    pub fn set_target(&mut self, t: usize, target: Target) {
        self.targets[t] = target;
        self.rebuild_target_grid();
        self.sense();
    }

    /// The view of one robot: what its sensors read.
    pub fn robot(&self, i: usize) -> RobotView<'_> {
        RobotView {
            world: self,
            index: i,
        }
    }

    /// Visit every other robot within `max_range_m` (and the board's hardware range) of
    /// robot `i`, with range, bearing relative to `i`'s heading, and its last intensity.
    pub fn for_each_neighbour(
        &self,
        i: usize,
        max_range_m: f64,
        visit: &mut dyn FnMut(NeighbourReading),
    ) {
        let range = max_range_m.min(self.config.range_and_bearing.range_m);
        if range.is_nan() || range < 0.0 {
            return;
        }
        let range2 = range * range;
        let (x, y) = (self.x[i], self.y[i]);
        let within = |j: usize| {
            let (dx, dy) = (self.x[j] - x, self.y[j] - y);
            let d2 = dx * dx + dy * dy;
            (j != i && d2 <= range2).then_some((dx, dy, d2))
        };
        let Some(grid) = &self.robot_grid else {
            for j in 0..self.x.len() {
                if let Some((dx, dy, d2)) = within(j) {
                    visit(self.reading(i, j, dx, dy, d2));
                }
            }
            return;
        };
        // The grid's candidates, visited in ascending index as the scan visits them.
        let mut near = NEAR.take();
        near.clear();
        grid.for_each_near(x, y, range, |j| {
            if within(j).is_some() {
                near.push(j as u32);
            }
        });
        near.sort_unstable();
        for &j in &near {
            if let Some((dx, dy, d2)) = within(j as usize) {
                visit(self.reading(i, j as usize, dx, dy, d2));
            }
        }
        NEAR.set(near);
    }

    /// [`NeighbourSensor::brightest_within`] for robot `i`, with the same choice as the
    /// trait's default (strictly highest intensity above `above_intensity`, first index on
    /// ties) but a bearing computed only for the winner.
    pub fn brightest_neighbour(
        &self,
        i: usize,
        max_range_m: f64,
        above_intensity: f64,
    ) -> Option<NeighbourReading> {
        let range = max_range_m.min(self.config.range_and_bearing.range_m);
        if range.is_nan() || range < 0.0 {
            return None;
        }
        let range2 = range * range;
        let (x, y) = (self.x[i], self.y[i]);
        let mut best: Option<(usize, f64)> = None;
        // Strictly brighter than the best so far, or as bright with a lower index: the
        // first of the brightest in index order, whatever order the candidates come in.
        let consider = |j: usize| {
            let shared = self.shared_intensity(j);
            let better = match best {
                None => shared > above_intensity,
                Some((k, b)) => shared > b || (shared == b && j < k),
            };
            if j != i && better {
                let (dx, dy) = (self.x[j] - x, self.y[j] - y);
                if dx * dx + dy * dy <= range2 {
                    best = Some((j, shared));
                }
            }
        };
        match &self.robot_grid {
            Some(grid) => grid.for_each_near(x, y, range, consider),
            None => (0..self.x.len()).for_each(consider),
        }
        best.map(|(j, _)| {
            let (dx, dy) = (self.x[j] - x, self.y[j] - y);
            self.reading(i, j, dx, dy, dx * dx + dy * dy)
        })
    }

    fn reading(&self, i: usize, j: usize, dx: f64, dy: f64, d2: f64) -> NeighbourReading {
        NeighbourReading {
            robot_id: j as u32,
            range_m: d2.sqrt(),
            bearing_rad: wrap_angle(dy.atan2(dx) - self.heading[i]),
            intensity: self.shared_intensity(j),
            best: self.best[j],
        }
    }

    /// What robot `i` reports as its best place since its evaluation began.
    pub fn reported_best(&self, i: usize) -> ReportedBest {
        self.best[i]
    }

    /// Robot `i`'s evaluation begins: its best place is where it is now, with the
    /// intensity it sensed last (what its controller sees at its first step). An index out
    /// of range is ignored.
    pub fn reset_best(&mut self, i: usize) {
        if let Some(best) = self.best.get_mut(i) {
            *best = ReportedBest {
                x_m: self.x[i],
                y_m: self.y[i],
                intensity: self.intensity[i],
            };
        }
    }

    /// Every robot's evaluation begins ([`Self::reset_best`] for each).
    pub fn reset_bests(&mut self) {
        for i in 0..self.best.len() {
            self.reset_best(i);
        }
    }

    /// What robot `j` shares over relative localisation: the value its controller set, or
    /// its latest sensed intensity (§3's "most recent perceived emission intensity").
    pub fn shared_intensity(&self, j: usize) -> f64 {
        self.shared[j].unwrap_or(self.intensity[j])
    }

    /// Set what robot `i` shares from now on (`None`, or a non-finite value: its latest
    /// sensed intensity). For controllers that share something else
    /// (`model.controller.shared_intensity`); an index out of range is ignored.
    pub fn set_shared_intensity(&mut self, i: usize, value: Option<f64>) {
        if let Some(slot) = self.shared.get_mut(i) {
            *slot = value.filter(|v| v.is_finite());
        }
    }
}

/// Robots placed so far, binned into cells at least as wide as the distance two robots must
/// keep at placement, so a new place is checked against the 3 × 3 cells around it.
/// Cells are linked lists (`head` per cell, `next` per robot), filled as robots are placed.
struct PlacementGrid {
    inv_cell_m: f64,
    cols: usize,
    rows: usize,
    head: Vec<u32>,
    next: Vec<u32>,
}

impl PlacementGrid {
    const EMPTY: u32 = u32::MAX;
    /// At most this many cells along a side (a larger cell only means more candidates).
    const MAX_CELLS_PER_SIDE: usize = 256;

    fn new(width_m: f64, height_m: f64, min_distance_m: f64, robots: usize) -> Self {
        let cell_m = min_distance_m.max(width_m.max(height_m) / Self::MAX_CELLS_PER_SIDE as f64);
        let count = |len: f64| ((len / cell_m).ceil() as usize).clamp(1, Self::MAX_CELLS_PER_SIDE);
        let (cols, rows) = (count(width_m), count(height_m));
        Self {
            inv_cell_m: 1.0 / cell_m,
            cols,
            rows,
            head: vec![Self::EMPTY; cols * rows],
            next: vec![Self::EMPTY; robots],
        }
    }

    fn cell(&self, x: f64, y: f64) -> (usize, usize) {
        (
            ((x * self.inv_cell_m) as usize).min(self.cols - 1),
            ((y * self.inv_cell_m) as usize).min(self.rows - 1),
        )
    }

    fn insert(&mut self, i: usize, x: f64, y: f64) {
        let (c, r) = self.cell(x, y);
        let cell = r * self.cols + c;
        self.next[i] = self.head[cell];
        self.head[cell] = i as u32;
    }

    /// Whether `clear_of(j)` holds for every placed robot `j` in the 3 × 3 cells around
    /// `(x, y)` (every robot that could be closer than a cell).
    fn all_near(&self, x: f64, y: f64, mut clear_of: impl FnMut(usize) -> bool) -> bool {
        let (c, r) = self.cell(x, y);
        for row in r.saturating_sub(1)..=(r + 1).min(self.rows - 1) {
            for col in c.saturating_sub(1)..=(c + 1).min(self.cols - 1) {
                let mut j = self.head[row * self.cols + col];
                while j != Self::EMPTY {
                    if !clear_of(j as usize) {
                        return false;
                    }
                    j = self.next[j as usize];
                }
            }
        }
        true
    }
}

/// Exact differential-drive motion over `dt` at constant twist (an arc, or a line).
fn integrate(
    x: &mut f64,
    y: &mut f64,
    heading: &mut f64,
    dir: &mut (f64, f64),
    twist: VelocityCommand,
    dt: f64,
) {
    let (v, w) = (twist.linear_m_s, twist.angular_rad_s);
    let (c0, s0) = *dir;
    if w.abs() < 1e-9 {
        *x += v * c0 * dt;
        *y += v * s0 * dt;
        if w == 0.0 {
            return;
        }
    }
    let h1 = wrap_angle(*heading + w * dt);
    let (s1, c1) = h1.sin_cos();
    if w.abs() >= 1e-9 {
        *x += v / w * (s1 - s0);
        *y -= v / w * (c1 - c0);
    }
    *heading = h1;
    *dir = (c1, s1);
}

/// Distance along a unit ray from (ox, oy) to a disc, if it hits within the ray's forward
/// half; 0 when the origin is inside the disc.
fn ray_disc(ox: f64, oy: f64, dx: f64, dy: f64, cx: f64, cy: f64, r: f64) -> Option<f64> {
    let (fx, fy) = (ox - cx, oy - cy);
    let c = fx * fx + fy * fy - r * r;
    if c <= 0.0 {
        return Some(0.0);
    }
    let b = fx * dx + fy * dy;
    if b >= 0.0 {
        return None;
    }
    let disc = b * b - c;
    if disc < 0.0 {
        return None;
    }
    Some(-b - disc.sqrt())
}

/// One robot of the world, seen through its sensors. Its relative-localisation board is a
/// [`NeighbourSensor`] answered lazily from the world.
#[derive(Clone, Copy)]
pub struct RobotView<'w> {
    world: &'w World,
    index: usize,
}

impl RobotView<'_> {
    pub fn index(&self) -> usize {
        self.index
    }

    /// Everything the robot's controller sees this step.
    pub fn observe(&self) -> Observation<'_> {
        Observation {
            pose: self.world.pose(self.index),
            intensity: self.world.intensity[self.index],
            proximity: self.world.proximity[self.index],
            neighbours: self,
        }
    }
}

impl NeighbourSensor for RobotView<'_> {
    fn for_each_within(&self, max_range_m: f64, visit: &mut dyn FnMut(NeighbourReading)) {
        self.world
            .for_each_neighbour(self.index, max_range_m, visit);
    }

    fn brightest_within(&self, max_range_m: f64, above_intensity: f64) -> Option<NeighbourReading> {
        self.world
            .brightest_neighbour(self.index, max_range_m, above_intensity)
    }
}

#[cfg(test)]
mod grid_tests {
    //! The grid paths give the scan paths' answers, bit for bit: a crowded world stepped
    //! with and without grids stays identical, and so do its neighbour queries.

    use super::*;
    use epuck_interfaces::robot::NeighbourSensor;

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
}
