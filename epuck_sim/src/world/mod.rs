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
//!
//! What each part of the world does lives in a module of its own: [`placement`] (robots at
//! random free places), [`targets`] (emitters, found and moved), [`contacts`] (penetration
//! removed), [`sensing`] (intensity and IR proximity), [`neighbours`] (the relative-
//! localisation board and what robots share over it).

mod contacts;
mod neighbours;
mod placement;
mod sensing;
mod targets;
#[cfg(test)]
mod tests;

pub use neighbours::RobotView;
pub use targets::Target;

use epuck_interfaces::robot::{
    EpuckGeometry, PROXIMITY_SENSORS, Pose2, ProximityReadings, ReportedBest, VelocityCommand,
    WheelSpeeds, wrap_angle,
};
use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;
use rapier2d::parry::{
    math::{Pose, Vector},
    shape::{Ball, HalfSpace},
};

use crate::grid::{CellGrid, GRID_MIN_POINTS};
use crate::{SimError, WorldConfig, broad_phase::SweepAndPrune};
use epuck_interfaces::config::ConfigError;

/// Extra reach of the broad phase, so that pairs found before contact projection still
/// cover robots moved by it.
const BROAD_PHASE_MARGIN_M: f64 = 0.02;

thread_local! {
    /// Scratch list of indices near a place, for the grid paths (taken and put back, so a
    /// nested query gets a fresh one).
    static NEAR: std::cell::Cell<Vec<u32>> = const { std::cell::Cell::new(Vec::new()) };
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
    /// Each robot's last command and the wheel speeds and twist it gave.
    drives: Vec<Drive>,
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
            drives: vec![Drive::stopped(&config.geometry); n],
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
        // Zipped rather than indexed: no bounds checks in the loop every robot runs every step.
        let poses = self.x.iter_mut().zip(&mut self.y).zip(&mut self.heading);
        let drives = commands
            .iter()
            .zip(&mut self.drives)
            .zip(&mut self.heading_dir);
        for (((x, y), heading), ((&cmd, drive), dir)) in poses.zip(drives) {
            drive.command(geometry, cmd);
            integrate(x, y, heading, dir, drive.twist, dt);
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
        self.drives[i].wheels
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
}

/// A robot's last command and what the kinematics made of it. Robots repeat their command
/// for most control steps (driving straight, turning at the turn speed), so the wheel
/// speeds and twist (three divisions) are computed only when it changes. The command is
/// compared bit for bit, so a repeated one gives exactly what computing again would (`-0.0`
/// and `0.0` are different commands here, as they give different wheel speeds' signs).
#[derive(Debug, Clone, Copy)]
struct Drive {
    command: VelocityCommand,
    wheels: WheelSpeeds,
    twist: VelocityCommand,
}

impl Drive {
    fn stopped(geometry: &EpuckGeometry) -> Self {
        let command = VelocityCommand::STOP;
        let wheels = geometry.wheel_speeds(command);
        Self {
            command,
            wheels,
            twist: geometry.twist(wheels),
        }
    }

    fn command(&mut self, geometry: &EpuckGeometry, command: VelocityCommand) {
        let same = |a: f64, b: f64| a.to_bits() == b.to_bits();
        if same(command.linear_m_s, self.command.linear_m_s)
            && same(command.angular_rad_s, self.command.angular_rad_s)
        {
            return;
        }
        self.command = command;
        self.wheels = geometry.wheel_speeds(command);
        self.twist = geometry.twist(self.wheels);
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
