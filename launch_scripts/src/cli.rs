//! The `swarm` command line. Thin: parse flags, build a configuration, call the driver,
//! show progress, write files.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use clap::{Args, Parser, Subcommand};
use epuck_sim::Scenario;
use pso_adapter::Neighbourhood;

mod reproduce;

use crate::bench;
use crate::experiment::{
    Adaptation, AdaptationConfig, BestParticle, BetweenEvaluations, IterationRow, RunRecorder,
    Summary,
};
use crate::launch::plan::Stepping;
use crate::launch::{LaunchOptions, Processes};

/// Adaptive multi-robot search with distributed PSO (Pugh & Martinoli): simulator,
/// controller and PSO in one process.
#[derive(Debug, Parser)]
#[command(name = "swarm", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Run one complete adaptation (default: the paper's §4.1 set-up) and write
    /// iterations.csv, summary.json and config.toml into the output directory.
    Adapt(AdaptArgs),
    /// Print the default configuration as TOML (a starting point for --config).
    Config,
    /// Measure the wall time of one 50-robot, 120-s evaluation on one core.
    Bench(bench::BenchArgs),
    /// Reproduce the paper: {static, non-static} × {lbest, ibest, gbest} × 250 runs,
    /// in parallel, resumable, shardable; then tables, figures and REPORT.md.
    Reproduce(reproduce::ReproduceArgs),
    /// Merge the stored runs of a (sharded) reproduction and write tables, figures and
    /// REPORT.md.
    Aggregate(reproduce::AggregateArgs),
    /// Run one adaptation as a ROS 2 system over DDS: the simulator node, a search node and
    /// a PSO adapter node per robot (lockstep), writing the same iterations.csv as `adapt`
    /// plus launch.json (real-time factor, connection time, node counters).
    Launch(LaunchArgs),
    /// One robot's search and adapter nodes in a process of their own (started by
    /// `launch --processes per-robot`; runs until SIGINT or SIGTERM).
    #[command(hide = true)]
    Robot(RobotArgs),
}

#[derive(Debug, Args)]
struct LaunchArgs {
    #[command(flatten)]
    common: AdaptArgs,
    /// Where the robots' nodes run: all in this process sharing one DDS participant, or a
    /// process (participant) per robot.
    #[arg(long, value_enum, default_value_t = Processes::One)]
    processes: Processes,
    /// Lockstep: wall milliseconds the simulator waits for a step's commands.
    #[arg(long, default_value_t = epuck_sim::node::config::DEFAULT_LOCKSTEP_TIMEOUT_MS)]
    lockstep_timeout_ms: u64,
    /// Longest wait, in wall seconds, for every robot to connect before the first step.
    #[arg(long, default_value_t = 60.0)]
    start_timeout_s: f64,
    /// Once every robot is connected, wait this many wall seconds more before the first
    /// step, so that tools started beside the launch (rclpy scripts, RViz) discover the
    /// topics and miss nothing.
    #[arg(long, default_value_t = 0.0)]
    start_after_s: f64,
    /// Let the search nodes offer the ROS parameter services (`ros2 param`, rclpy
    /// parameter clients). Off by default: 13 more DDS endpoints per robot slow the run.
    #[arg(long)]
    parameter_services: bool,
    /// Sim seconds a robot's PSO adapter waits for its neighbours' particle states before
    /// it moves with those that came (the paper's synchronous PSO, with a bound so that a
    /// missing neighbour never blocks the swarm).
    #[arg(long, default_value_t = pso_adapter::AdapterConfig::default().neighbour_timeout_s)]
    neighbour_timeout_s: f64,
}

#[derive(Debug, Args)]
struct RobotArgs {
    /// The run's configuration (the launch writes it as config.toml).
    #[arg(long, value_name = "FILE")]
    config: PathBuf,
    #[arg(long)]
    robot_id: usize,
    #[arg(long)]
    parameter_services: bool,
    #[arg(long)]
    neighbour_timeout_s: f64,
}

/// The options every run of an adaptation shares (`adapt` and `reproduce`): flags override
/// the configuration file, which overrides the paper's defaults.
#[derive(Debug, Args)]
pub(crate) struct RunOptions {
    /// TOML configuration file (see `swarm config`); missing fields take the defaults.
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
    /// Number of robots (= swarm size).
    #[arg(long)]
    robots: Option<usize>,
    /// PSO iterations (two evaluations each).
    #[arg(long)]
    iterations: Option<usize>,
    /// Length of one evaluation in simulated seconds.
    #[arg(long, value_name = "SECONDS")]
    evaluation_s: Option<f64>,
    /// Between evaluations robots keep their places (keep) or are re-placed (respawn).
    #[arg(long, value_name = "MODE")]
    between_evaluations: Option<BetweenEvaluations>,
}

impl RunOptions {
    /// The configuration file (or the defaults) with the flags applied; not yet validated.
    pub(crate) fn load(&self) -> Result<AdaptationConfig> {
        let mut c = match &self.config {
            Some(path) => {
                let text = std::fs::read_to_string(path)
                    .with_context(|| format!("reading {}", path.display()))?;
                AdaptationConfig::from_toml(&text)
                    .with_context(|| format!("in {}", path.display()))?
            }
            None => AdaptationConfig::default(),
        };
        if let Some(r) = self.robots {
            c.world.robots = r;
        }
        if let Some(i) = self.iterations {
            c.iterations = i;
        }
        if let Some(e) = self.evaluation_s {
            c.evaluation_s = e;
        }
        if let Some(b) = self.between_evaluations {
            c.between_evaluations = b;
        }
        Ok(c)
    }
}

#[derive(Debug, Args)]
struct AdaptArgs {
    #[command(flatten)]
    run: RunOptions,
    /// Particle neighbourhood: lbest, ibest, gbest or ring:K.
    #[arg(long, value_name = "NAME")]
    neighbourhood: Option<Neighbourhood>,
    /// Scenario: static (3 targets, P = 10) or non-static (§5).
    #[arg(long, value_name = "NAME")]
    scenario: Option<String>,
    /// Master seed.
    #[arg(long)]
    seed: Option<u64>,
    /// Output directory [default: runs/adapt-<scenario>-<neighbourhood>-seed<seed>].
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Overwrite an existing run in the output directory.
    #[arg(long)]
    force: bool,
    /// No progress bar, only the final line.
    #[arg(long)]
    quiet: bool,
}

impl AdaptArgs {
    fn configuration(&self) -> Result<AdaptationConfig> {
        let mut c = self.run.load()?;
        if let Some(n) = self.neighbourhood {
            c.neighbourhood = n;
        }
        if let Some(s) = &self.scenario {
            c.scenario = Scenario::named(s)?;
        }
        if let Some(s) = self.seed {
            c.seed = s;
        }
        c.validate()?;
        Ok(c)
    }
}

/// Entry point of the `swarm` binary.
pub fn main() -> Result<()> {
    let cli = Cli::parse();
    match cli.command {
        Command::Adapt(args) => adapt(&args),
        Command::Config => {
            print!("{}", AdaptationConfig::default().to_toml());
            Ok(())
        }
        Command::Bench(args) => bench::run(&args),
        Command::Reproduce(args) => reproduce::reproduce(&args),
        Command::Aggregate(args) => reproduce::aggregate_cmd(&args),
        Command::Launch(args) => launch(&args),
        Command::Robot(args) => {
            let text = std::fs::read_to_string(&args.config)
                .with_context(|| format!("reading {}", args.config.display()))?;
            let config = AdaptationConfig::from_toml(&text)
                .with_context(|| format!("in {}", args.config.display()))?;
            crate::launch::run_robot(
                &config,
                args.robot_id,
                args.parameter_services,
                args.neighbour_timeout_s,
            )
        }
    }
}

fn launch(args: &LaunchArgs) -> Result<()> {
    let config = args.common.configuration()?;
    let out = args.common.out.clone().unwrap_or_else(|| {
        Path::new("runs").join(format!(
            "launch-{}-{}-seed{}",
            config.scenario.name, config.neighbourhood, config.seed
        ))
    });
    let seconds = |name: &str, v: f64| {
        Duration::try_from_secs_f64(v)
            .ok()
            .filter(|d| *d <= Duration::from_secs(3600))
            .with_context(|| format!("{name} must be from 0 to 3600 s, got {v}"))
    };
    if !(1..=3_600_000).contains(&args.lockstep_timeout_ms) {
        anyhow::bail!("--lockstep-timeout-ms must be from 1 to 3600000");
    }
    pso_adapter::AdapterConfig {
        neighbour_timeout_s: args.neighbour_timeout_s,
        ..Default::default()
    }
    .validate()
    .context("--neighbour-timeout-s")?;
    let options = LaunchOptions {
        out: out.clone(),
        force: args.common.force,
        quiet: args.common.quiet,
        processes: args.processes,
        parameter_services: args.parameter_services,
        neighbour_timeout_s: args.neighbour_timeout_s,
        stepping: Stepping {
            lockstep_timeout: Duration::from_millis(args.lockstep_timeout_ms),
            start_timeout: seconds("--start-timeout-s", args.start_timeout_s)?,
            start_delay: seconds("--start-after-s", args.start_after_s)?,
        },
    };
    let r = crate::launch::run(&config, &options)?;
    println!(
        "{} of {} iterations of {} robots over DDS ({} nodes, {:?}) in {:.1} s wall; all \
         connected after {}; {:.1}x real time while stepping; results in {}",
        r.completed_iterations,
        config.iterations,
        r.robots,
        r.nodes,
        r.processes,
        r.wall_s,
        r.all_connected_after_s
            .map_or("never".to_string(), |s| format!("{s:.2} s")),
        r.real_time_factor,
        out.display()
    );
    if r.interrupted {
        std::process::exit(130);
    }
    if r.completed_iterations < config.iterations as u64 {
        anyhow::bail!(
            "only {} of {} iterations completed; see {}",
            r.completed_iterations,
            config.iterations,
            out.join("launch.json").display()
        );
    }
    Ok(())
}

fn adapt(args: &AdaptArgs) -> Result<()> {
    let config = args.configuration()?;
    let out = args.out.clone().unwrap_or_else(|| {
        Path::new("runs").join(format!(
            "adapt-{}-{}-seed{}",
            config.scenario.name, config.neighbourhood, config.seed
        ))
    });
    let mut recorder = RunRecorder::create(&out, &config, args.force)?;
    let started = Instant::now();
    let mut adaptation = Adaptation::new(config.clone())?;
    let bar = crate::experiment::iterations_bar(config.iterations, args.quiet);
    let mut summary = Summary::started(format!("swarm {}", env!("CARGO_PKG_VERSION")), &config);
    let mut last_row = None;
    while !adaptation.is_done() {
        let outcome = match adaptation.run_iteration() {
            Ok(o) => o,
            Err(e) => {
                summary.error = Some(e.to_string());
                summary.wall_time_s = started.elapsed().as_secs_f64();
                recorder.write_summary(&summary)?;
                bar.abandon();
                return Err(e).context(format!(
                    "iteration {} failed; completed iterations are in {}",
                    adaptation.iteration(),
                    out.display()
                ));
            }
        };
        let row = IterationRow::new(&outcome, &config);
        recorder.append(&row)?;
        summary.completed_iterations = adaptation.iteration();
        summary.complete = adaptation.is_done();
        summary.wall_time_s = started.elapsed().as_secs_f64();
        summary.best_particle = Some(best_particle(&adaptation)?);
        recorder.write_summary(&summary)?;
        bar.set_message(format!(
            "fitness {:.4} (pbest {:.4}), targets found {} / {}",
            row.new_fitness_mean,
            row.pbest_fitness_mean,
            row.new_targets_found,
            row.pbest_targets_found
        ));
        bar.inc(1);
        last_row = Some(row);
    }
    bar.finish_and_clear();
    let sim_s = adaptation.world().time_s();
    let wall_s = started.elapsed().as_secs_f64();
    if let Some(row) = last_row {
        println!(
            "{} iterations of {} robots ({}, {}) in {:.1} s wall = {:.0}x real time; last \
             iteration: fitness {:.4}, targets found {}; results in {}",
            config.iterations,
            config.world.robots,
            config.scenario.name,
            config.neighbourhood,
            wall_s,
            sim_s / wall_s,
            row.new_fitness_mean,
            row.new_targets_found,
            recorder.dir().display()
        );
    }
    Ok(())
}

fn best_particle(adaptation: &Adaptation) -> Result<BestParticle> {
    let (index, p) = adaptation.swarm().best_particle();
    let clamped = adaptation
        .swarm()
        .params()
        .clamp_for_evaluation(p.personal_best());
    Ok(BestParticle {
        index,
        personal_best: p.personal_best().to_vec(),
        params: adaptation.config().param_ranges.scale(&clamped)?,
        fitness: p.personal_best_fitness(),
        evaluations: p.personal_best_evaluations(),
    })
}
