//! `swarm adapt`: one complete adaptation in process.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use anyhow::{Context, Result};
use clap::Args;
use epuck_interfaces::config::ExperimentConfig;
use epuck_interfaces::config::args::ExperimentArgs;

use crate::experiment::{Adaptation, BestParticle, IterationRow, RunRecorder, Summary};

/// One run: the experiment (file and flags), where to write it, and how to show it.
#[derive(Debug, Args)]
pub struct AdaptArgs {
    #[command(flatten)]
    pub experiment: ExperimentArgs,
    /// Output directory [default: runs/<command>-<scenario>-<neighbourhood>-seed<seed>].
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Overwrite an existing run in the output directory.
    #[arg(long)]
    pub force: bool,
    /// No progress bar, only the final line.
    #[arg(long)]
    pub quiet: bool,
}

impl AdaptArgs {
    /// The configuration this run uses: the file (or the paper's defaults) with the flags
    /// applied, validated.
    pub fn configuration(&self) -> Result<ExperimentConfig> {
        Ok(self.experiment.load()?)
    }

    /// `--out`, or `runs/<command>-<scenario>-<neighbourhood>-seed<seed>`.
    pub fn out_dir(&self, command: &str, config: &ExperimentConfig) -> PathBuf {
        self.out.clone().unwrap_or_else(|| {
            Path::new("runs").join(format!(
                "{command}-{}-{}-seed{}",
                config.scenario.name, config.neighbourhood, config.seed
            ))
        })
    }
}

static STOP: AtomicBool = AtomicBool::new(false);

pub fn adapt(args: &AdaptArgs) -> Result<()> {
    let config = args.configuration()?;
    let out = args.out_dir("adapt", &config);
    Adaptation::check(&config)?;
    let mut recorder = RunRecorder::create(&out, &config, args.force)?;
    // Ctrl-C or SIGTERM: stop after the iteration in progress and say so in summary.json
    // (a second signal exits at once).
    epuck_interfaces::dds::on_interrupt("swarm adapt", || STOP.store(true, Ordering::SeqCst));
    let started = Instant::now();
    let mut adaptation = Adaptation::new(config.clone())?;
    let bar = crate::experiment::iterations_bar(config.iterations, args.quiet);
    let mut summary = Summary::started(format!("swarm {}", env!("CARGO_PKG_VERSION")), &config);
    let mut last_row = None;
    while !adaptation.is_done() {
        if STOP.load(Ordering::SeqCst) {
            bar.abandon();
            summary.error = Some(format!(
                "interrupted by a signal after {} of {} iterations",
                adaptation.iteration(),
                config.iterations
            ));
            summary.wall_time_s = started.elapsed().as_secs_f64();
            recorder.write_summary(&summary)?;
            eprintln!(
                "interrupted after {} iterations; they are in {}",
                adaptation.iteration(),
                out.display()
            );
            // 128 + SIGINT, as shells report an interrupted command.
            std::process::exit(130);
        }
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
    crate::analysis::run_plot::write_fitness_plot(recorder.dir(), &config)?;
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
    if let Some((missing, refused)) = adaptation.own_clock_counts() {
        println!(
            "robots on their own clocks: {missing} particle moves without some neighbour's \
             state, {refused} neighbour states refused (late or repeated); lost {:?}, slowed {:?}",
            adaptation.lost_robots(),
            adaptation.slowed_robots()
        );
    }
    Ok(())
}

fn best_particle(adaptation: &Adaptation) -> Result<BestParticle> {
    let (index, p) = adaptation.best_particle();
    let clamped = adaptation
        .config()
        .pso
        .clamp_for_evaluation(p.personal_best());
    Ok(BestParticle {
        index,
        personal_best: p.personal_best().to_vec(),
        params: adaptation.config().param_ranges.scale(&clamped)?,
        fitness: p.personal_best_fitness(),
        evaluations: p.personal_best_evaluations(),
    })
}
