//! The `swarm` command line. Thin: parse flags, build a configuration, call the driver,
//! show progress, write files.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result};
use clap::{Args, Parser, Subcommand};
use epuck_sim::Scenario;
use indicatif::{ProgressBar, ProgressStyle};
use pso_adapter::Neighbourhood;

mod reproduce;

use crate::bench;
use crate::experiment::{
    Adaptation, AdaptationConfig, BestParticle, BetweenEvaluations, IterationRow, RunRecorder,
    Summary,
};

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
    }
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
    let bar = if args.quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(config.iterations as u64)
    };
    bar.set_style(
        ProgressStyle::with_template(
            "{elapsed_precise} [{bar:30}] {pos}/{len} iterations, ETA {eta}  {msg}",
        )
        .expect("valid template")
        .progress_chars("=> "),
    );
    let mut summary = Summary {
        tool: format!("swarm {}", env!("CARGO_PKG_VERSION")),
        config: config.clone(),
        completed_iterations: 0,
        complete: false,
        wall_time_s: 0.0,
        best_particle: None,
        error: None,
    };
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
