//! `swarm bench`: the wall time of one evaluation (50 robots, 120 simulated seconds, one
//! core), and, in the same command, a baseline: rapier2d's full `PhysicsPipeline` stepping
//! the same number of bodies for the same number of control steps, the design this
//! simulator avoids (see BENCHMARKS.md).

use std::time::{Duration, Instant};

use anyhow::Result;
use clap::Args;
use rapier2d::prelude::*;

use crate::experiment::{Adaptation, EvaluationProfile, ExperimentConfig};

#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Measured evaluations (after one warm-up evaluation).
    #[arg(long, default_value_t = 21)]
    evaluations: usize,
    /// Robots in the arena.
    #[arg(long, default_value_t = 50)]
    robots: usize,
    /// Master seed of the benchmark world and particles.
    #[arg(long, default_value_t = 1)]
    seed: u64,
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

pub fn run(args: &BenchArgs) -> Result<()> {
    anyhow::ensure!(args.evaluations >= 1, "--evaluations must be at least 1");
    let mut config = ExperimentConfig {
        seed: args.seed,
        ..ExperimentConfig::default()
    };
    config.world.robots = args.robots;
    let steps = config.steps_per_evaluation();
    let mut adaptation = Adaptation::new(config.clone())?;
    // The swarm's initial particles: a spread of step sizes, ranges and arcs.
    let params = adaptation.scale(&adaptation.evaluation_positions())?;
    adaptation.evaluate(&params)?;
    let (mut total, mut ctrl, mut world) = (vec![], vec![], vec![]);
    let mut found = 0;
    for _ in 0..args.evaluations {
        let mut profile = EvaluationProfile::default();
        let t = Instant::now();
        let e = adaptation.evaluate_profiled(&params, &mut profile)?;
        total.push(ms(t.elapsed()));
        ctrl.push(ms(profile.controllers));
        world.push(ms(profile.world));
        found += e.targets_found;
    }
    let eval_ms = median(total);
    let sim_s = steps as f64 * config.world.control_step_s;
    println!(
        "evaluation ({} robots, {} s = {} control steps, median of {}): {:.2} ms wall, \
         {:.0}x real time ({:.0} robot-steps/ms); controllers {:.2} ms, world step {:.2} ms; \
         {:.1} targets found per evaluation",
        args.robots,
        sim_s,
        steps,
        args.evaluations,
        eval_ms,
        sim_s * 1e3 / eval_ms,
        (steps as f64 * args.robots as f64) / eval_ms,
        median(ctrl),
        median(world),
        found as f64 / args.evaluations as f64,
    );
    if !args.no_baseline {
        let runs = args.evaluations.clamp(1, 7);
        let base: Vec<f64> = (0..runs)
            .map(|k| full_pipeline_baseline_ms(&config, steps, k as u64))
            .collect();
        let base_ms = median(base);
        println!(
            "baseline: rapier2d PhysicsPipeline::step alone, {} balls + 4 walls, {} steps of \
             {} s (median of {runs}): {:.2} ms; evaluation / baseline = {:.2}",
            args.robots,
            steps,
            config.world.control_step_s,
            base_ms,
            eval_ms / base_ms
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
