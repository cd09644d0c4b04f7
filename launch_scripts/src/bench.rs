//! `swarm bench`: the wall time of one evaluation (50 robots, 120 simulated seconds, one
//! core), and, in the same command, a baseline: rapier2d's full `PhysicsPipeline` stepping
//! the same number of bodies for the same number of control steps, the design this
//! simulator avoids (see BENCHMARKS.md).

use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use clap::Args;
use epuck_interfaces::config::args::FixedExperimentArgs;
use epuck_interfaces::paper;
use rapier2d::prelude::*;

use crate::experiment::{Adaptation, EvaluationProfile, ExperimentConfig};

/// Measured evaluations of a swarm of the paper's size ([`paper::ROBOTS`]); other swarms
/// run about the same number of robot-steps ([`default_evaluations`]), at least
/// [`MIN_SCALED_EVALUATIONS`].
const DEFAULT_EVALUATIONS: usize = 21;
const MIN_SCALED_EVALUATIONS: usize = 3;

/// How many evaluations `robots` robots run when `--evaluations` is not given.
fn default_evaluations(robots: usize) -> usize {
    (DEFAULT_EVALUATIONS * paper::ROBOTS)
        .div_ceil(robots.max(1))
        .max(MIN_SCALED_EVALUATIONS)
}
/// The most swarm sizes one `--scale` takes.
const MAX_SIZES: usize = 16;

#[derive(Debug, Args)]
pub struct BenchArgs {
    /// The world evaluated (the configuration's swarm, arena and scenario; seed and
    /// particles as an adaptation's first evaluation).
    #[command(flatten)]
    experiment: FixedExperimentArgs,
    /// Measured evaluations, after one warm-up evaluation [default: 21 for 50 robots; for
    /// N robots about 21 × 50 / N, at least 3].
    #[arg(long, allow_negative_numbers = true)]
    evaluations: Option<usize>,
    /// Swarm sizes to run at the configuration's density, smallest first (e.g.
    /// 50,500,5000): arena sides scaled by √(N / robots) and every scenario phase's
    /// targets by N / robots. Prints one row per size: time per robot-step, real-time
    /// factor, peak memory.
    #[arg(
        long,
        value_name = "N,N,...",
        value_delimiter = ',',
        conflicts_with = "no_baseline"
    )]
    scale: Vec<usize>,
    /// Skip the rapier2d full-pipeline baseline.
    #[arg(long)]
    no_baseline: bool,
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

/// Medians of the measured evaluations of one swarm.
struct Measured {
    evaluations: usize,
    total_ms: f64,
    controllers_ms: f64,
    world_ms: f64,
    targets_found: f64,
}

/// One warm-up evaluation, then `evaluations` measured ones of the swarm's initial
/// particles (a spread of every parameter over its range).
fn measure(config: &ExperimentConfig, evaluations: usize) -> Result<Measured> {
    let mut adaptation = Adaptation::new(config.clone())?;
    let params = adaptation.scale(&adaptation.evaluation_positions())?;
    adaptation.evaluate(&params)?;
    let (mut total, mut ctrl, mut world) = (vec![], vec![], vec![]);
    let mut found = 0;
    for _ in 0..evaluations {
        let mut profile = EvaluationProfile::default();
        let t = Instant::now();
        let e = adaptation.evaluate_profiled(&params, &mut profile)?;
        total.push(ms(t.elapsed()));
        ctrl.push(ms(profile.controllers));
        world.push(ms(profile.world));
        found += e.targets_found;
    }
    Ok(Measured {
        evaluations,
        total_ms: median(total),
        controllers_ms: median(ctrl),
        world_ms: median(world),
        targets_found: found as f64 / evaluations as f64,
    })
}

pub fn run(args: &BenchArgs) -> Result<()> {
    let config = args.experiment.load()?;
    if let Some(n) = args.evaluations {
        anyhow::ensure!(n >= 1, "--evaluations must be at least 1, got {n}");
    }
    if !args.scale.is_empty() {
        return run_scaled(args, &config);
    }
    let evaluations = args
        .evaluations
        .unwrap_or_else(|| default_evaluations(config.world.robots));
    let steps = config.steps_per_evaluation();
    let robots = config.world.robots;
    let m = measure(&config, evaluations)?;
    let sim_s = steps as f64 * config.world.control_step_s;
    println!(
        "evaluation ({} robots, {} s = {} control steps, median of {}): {:.2} ms wall, \
         {:.0}x real time ({:.0} robot-steps/ms); controllers {:.2} ms, world step {:.2} ms; \
         {:.1} targets found per evaluation",
        robots,
        sim_s,
        steps,
        m.evaluations,
        m.total_ms,
        sim_s * 1e3 / m.total_ms,
        (steps as f64 * robots as f64) / m.total_ms,
        m.controllers_ms,
        m.world_ms,
        m.targets_found,
    );
    if !args.no_baseline {
        let runs = evaluations.clamp(1, 7);
        let base: Vec<f64> = (0..runs)
            .map(|k| full_pipeline_baseline_ms(&config, steps, k as u64))
            .collect();
        let base_ms = median(base);
        println!(
            "baseline: rapier2d PhysicsPipeline::step alone, {} balls + 4 walls, {} steps of \
             {} s (median of {runs}): {:.2} ms; evaluation / baseline = {:.2}",
            robots,
            steps,
            config.world.control_step_s,
            base_ms,
            m.total_ms / base_ms
        );
    }
    Ok(())
}

/// `config` grown or shrunk to `robots` at the same density of robots and targets.
pub fn at_density(config: &ExperimentConfig, robots: usize) -> Result<ExperimentConfig> {
    let base = config.world.robots;
    anyhow::ensure!(base >= 1, "the configuration has no robots to scale from");
    let factor = robots as f64 / base as f64;
    let mut scaled = config.clone();
    scaled.world.robots = robots;
    scaled.world.arena.width_m *= factor.sqrt();
    scaled.world.arena.height_m *= factor.sqrt();
    for phase in &mut scaled.scenario.phases {
        phase.targets = (phase.targets as f64 * factor).round() as usize;
    }
    scaled
        .validate()
        .with_context(|| format!("the configuration scaled to {robots} robots"))?;
    Ok(scaled)
}

/// Peak and current resident memory of this process (`VmHWM`, `VmRSS`), in bytes, where
/// the system says (Linux).
fn memory_bytes() -> Option<(u64, u64)> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let field = |name: &str| {
        status
            .lines()
            .find_map(|l| l.strip_prefix(name))
            .and_then(|v| v.trim().strip_suffix("kB"))
            .and_then(|v| v.trim().parse::<u64>().ok())
            .map(|kb| kb * 1024)
    };
    Some((field("VmHWM:")?, field("VmRSS:")?))
}

fn run_scaled(args: &BenchArgs, config: &ExperimentConfig) -> Result<()> {
    let mut sizes = args.scale.clone();
    anyhow::ensure!(
        sizes.len() <= MAX_SIZES,
        "--scale takes at most {MAX_SIZES} sizes, got {}",
        sizes.len()
    );
    anyhow::ensure!(
        !sizes.contains(&0),
        "--scale: a swarm needs at least 1 robot"
    );
    sizes.sort_unstable();
    sizes.dedup();
    let configs = sizes
        .iter()
        .map(|&n| at_density(config, n))
        .collect::<Result<Vec<_>>>()?;
    let start_rss = memory_bytes().map(|(_, rss)| rss);
    println!(
        "constant density: {} robots and {} targets on {} m x {} m, scaled (one core; \
         medians; peak memory of this process so far, sizes run smallest first)",
        config.world.robots,
        config.scenario.phases[0].targets,
        config.world.arena.width_m,
        config.world.arena.height_m,
    );
    println!(
        "| robots | arena m | targets | evaluations | ms per evaluation | ns per robot-step \
         | of which controllers | real-time factor | peak memory MiB | KiB per robot | \
         per robot-step vs {} robots |",
        sizes[0]
    );
    println!("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    let mut first_ns = None;
    for (n, c) in sizes.iter().zip(&configs) {
        let evaluations = args.evaluations.unwrap_or_else(|| default_evaluations(*n));
        let m = measure(c, evaluations)?;
        let steps = c.steps_per_evaluation() as f64;
        let ns = m.total_ms * 1e6 / (steps * *n as f64);
        let ctrl_ns = m.controllers_ms * 1e6 / (steps * *n as f64);
        let first = *first_ns.get_or_insert(ns);
        let rtf = steps * c.world.control_step_s * 1e3 / m.total_ms;
        let (peak, per_robot) = match (memory_bytes(), start_rss) {
            (Some((peak, _)), Some(start)) => (
                format!("{:.1}", peak as f64 / (1 << 20) as f64),
                format!(
                    "{:.1}",
                    peak.saturating_sub(start) as f64 / 1024.0 / *n as f64
                ),
            ),
            _ => ("n/a".into(), "n/a".into()),
        };
        println!(
            "| {n} | {:.1} | {} | {} | {:.1} | {:.0} | {:.0} | {:.0}x | {peak} | {per_robot} | \
             {:.2} |",
            c.world.arena.width_m,
            c.scenario.phases[0].targets,
            m.evaluations,
            m.total_ms,
            ns,
            ctrl_ns,
            rtf,
            ns / first,
        );
    }
    Ok(())
}

/// Step rapier2d's full physics pipeline with one dynamic ball per robot inside four
/// fixed walls, velocities set every step like a wandering e-puck, for `steps` steps.
/// Returns wall milliseconds spent in `PhysicsPipeline::step` only.
fn full_pipeline_baseline_ms(config: &ExperimentConfig, steps: u64, salt: u64) -> f64 {
    let w = config.world.arena.width_m as f32;
    let h = config.world.arena.height_m as f32;
    let r = config.world.geometry.body_radius_m as f32;
    let speed = config.world.geometry.max_linear_speed_m_s() as f32;
    let mut bodies = RigidBodySet::new();
    let mut colliders = ColliderSet::new();
    let half = 0.05;
    for (x, y, hx, hy) in [
        (w / 2.0, -half, w / 2.0 + half, half),
        (w / 2.0, h + half, w / 2.0 + half, half),
        (-half, h / 2.0, half, h / 2.0 + half),
        (w + half, h / 2.0, half, h / 2.0 + half),
    ] {
        colliders.insert(ColliderBuilder::cuboid(hx, hy).translation(Vector::new(x, y)));
    }
    let cols = (config.world.robots as f32).sqrt().ceil() as usize;
    let mut handles = Vec::with_capacity(config.world.robots);
    for i in 0..config.world.robots {
        let (cx, cy) = ((i % cols) as f32 + 0.5, (i / cols) as f32 + 0.5);
        let pos = Vector::new(cx * w / cols as f32, cy * h / cols as f32);
        let body = bodies.insert(RigidBodyBuilder::dynamic().translation(pos));
        colliders.insert_with_parent(ColliderBuilder::ball(r), body, &mut bodies);
        handles.push(body);
    }
    let params = IntegrationParameters {
        dt: config.world.control_step_s as f32,
        ..IntegrationParameters::default()
    };
    let mut pipeline = PhysicsPipeline::new();
    let mut islands = IslandManager::new();
    let mut broad_phase = BroadPhaseBvh::new();
    let mut narrow_phase = NarrowPhase::new();
    let mut impulse_joints = ImpulseJointSet::new();
    let mut multibody_joints = MultibodyJointSet::new();
    let mut soft_bodies = SoftBodySet::new();
    let mut ccd = CCDSolver::new();
    let mut spent = Duration::ZERO;
    for step in 0..steps {
        for (i, &handle) in handles.iter().enumerate() {
            // A deterministic wander: the heading changes every ~3 s per robot.
            let a = ((step / 47 + i as u64 * 7 + salt) % 13) as f32 * 0.483;
            bodies[handle].set_linvel(Vector::new(a.cos() * speed, a.sin() * speed), true);
        }
        let t = Instant::now();
        pipeline.step(
            Vector::ZERO,
            &params,
            &mut islands,
            &mut broad_phase,
            &mut narrow_phase,
            &mut bodies,
            &mut colliders,
            &mut impulse_joints,
            &mut multibody_joints,
            &mut soft_bodies,
            &mut ccd,
            &(),
            &(),
        );
        spent += t.elapsed();
    }
    ms(spent)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_scaled_swarm_keeps_the_density_of_robots_and_targets() {
        let config = ExperimentConfig::default();
        let scaled = at_density(&config, 500).unwrap();
        assert_eq!(scaled.world.robots, 500);
        let side = config.world.arena.width_m * 10f64.sqrt();
        assert!((scaled.world.arena.width_m - side).abs() < 1e-12);
        assert!((scaled.world.arena.height_m - side).abs() < 1e-12);
        let targets = |c: &ExperimentConfig| {
            c.scenario
                .phases
                .iter()
                .map(|p| p.targets)
                .collect::<Vec<_>>()
        };
        let expected: Vec<usize> = targets(&config).iter().map(|t| t * 10).collect();
        assert_eq!(targets(&scaled), expected);
        // The size the configuration already has changes nothing.
        let same = at_density(&config, config.world.robots).unwrap();
        assert_eq!(same.world.arena.width_m, config.world.arena.width_m);
        assert_eq!(targets(&same), targets(&config));
    }

    #[test]
    fn larger_swarms_run_fewer_evaluations_but_at_least_three() {
        assert_eq!(default_evaluations(paper::ROBOTS), DEFAULT_EVALUATIONS);
        assert_eq!(default_evaluations(500), MIN_SCALED_EVALUATIONS);
        assert_eq!(default_evaluations(5), 210);
        assert_eq!(default_evaluations(0), DEFAULT_EVALUATIONS * paper::ROBOTS);
    }
}
