//! `swarm adapt`: one complete adaptation in process.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use anyhow::{Context, Result};
use clap::Args;
use epuck_interfaces::config::ExperimentConfig;
use epuck_interfaces::config::args::ExperimentArgs;

use crate::experiment::{Adaptation, BestParticle, IterationRow, RunRecorder, Summary};
use crate::recording::IterationSelection;
use crate::recording::in_process::BagWatcher;
use crate::recording::topics::TopicFilter;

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

/// `swarm adapt`: a run, and optionally a bag of some of its evaluations.
#[derive(Debug, Args)]
pub struct AdaptCommand {
    #[command(flatten)]
    pub run: AdaptArgs,
    #[command(flatten)]
    pub record: RecordIterationsArgs,
}

/// What of an in-process run to record as a rosbag2 bag.
#[derive(Debug, Args)]
pub struct RecordIterationsArgs {
    /// Record these PSO iterations' two evaluations as a rosbag2 bag (MCAP storage) in
    /// <out>/bag: `all`, or iterations and ranges such as `0,99` or `0-4`. The bag holds what
    /// the simulator and search nodes publish over DDS (the topics, types and CDR bytes of
    /// `swarm launch --record`), in simulated time. All topics of 50 robots are ~640
    /// messages per 64-ms step, ~1.2 million (~70 MB) per evaluation.
    #[arg(long, value_name = "ITERATIONS")]
    pub record: Option<String>,
    /// With --record: only the topics matching these patterns (`*` any characters, `?` one),
    /// e.g. `/clock,/tf,/swarm/*,/epuck_*/search_activity`.
    #[arg(
        long,
        value_delimiter = ',',
        value_name = "PATTERNS",
        requires = "record"
    )]
    pub record_topics: Vec<String>,
}

static STOP: AtomicBool = AtomicBool::new(false);

/// The bag an in-process run writes with `--record`, set as the run's watcher.
fn start_recording(
    record: &RecordIterationsArgs,
    config: &epuck_interfaces::config::ExperimentConfig,
    out: &Path,
    adaptation: &mut Adaptation,
) -> Result<()> {
    let Some(spec) = &record.record else {
        return Ok(());
    };
    let iterations =
        IterationSelection::parse(spec, config.iterations).map_err(anyhow::Error::msg)?;
    let filter = TopicFilter::parse(&record.record_topics).map_err(anyhow::Error::msg)?;
    let dir = out.join("bag");
    if dir.exists() {
        // The run directory was made anew (or --force given): an old bag in it goes too.
        std::fs::remove_dir_all(&dir).with_context(|| format!("removing {}", dir.display()))?;
    }
    let watcher = BagWatcher::create(&dir, config, iterations.clone(), &filter)
        .map_err(|e| anyhow::anyhow!("{}: {e}", dir.display()))?;
    eprintln!(
        "recording {} evaluations into {}",
        2 * iterations.count(config.iterations),
        dir.display()
    );
    adaptation.set_watcher(Box::new(watcher));
    Ok(())
}

/// Close the run's bag, if any, and say what it holds.
fn finish_recording(adaptation: &mut Adaptation) -> Result<()> {
    if let Some(mut w) = adaptation.take_watcher() {
        let line = w
            .finish()
            .map_err(|e| anyhow::anyhow!("closing the bag: {e}"))?;
        eprintln!("{line}");
    }
    Ok(())
}

pub fn adapt(command: &AdaptCommand) -> Result<()> {
    let args = &command.run;
    let config = args.configuration()?;
    let out = args.out_dir("adapt", &config);
    Adaptation::check(&config)?;
    if let Some(spec) = &command.record.record {
        // Refuse a bad selection before any directory is made.
        IterationSelection::parse(spec, config.iterations).map_err(anyhow::Error::msg)?;
        TopicFilter::parse(&command.record.record_topics).map_err(anyhow::Error::msg)?;
    }
    let mut recorder = RunRecorder::create(&out, &config, args.force)?;
    // Ctrl-C or SIGTERM: stop after the iteration in progress and say so in summary.json
    // (a second signal exits at once).
    epuck_interfaces::dds::on_interrupt("swarm adapt", || STOP.store(true, Ordering::SeqCst));
    let started = Instant::now();
    let mut adaptation = Adaptation::new(config.clone())?;
    start_recording(&command.record, &config, &out, &mut adaptation)?;
    let bar = crate::experiment::iterations_bar(config.iterations, args.quiet);
    let mut summary = Summary::started(&config);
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
            finish_recording(&mut adaptation)?;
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
                // What was recorded up to the failure is kept.
                if let Err(close) = finish_recording(&mut adaptation) {
                    eprintln!("{close:#}");
                }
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
    finish_recording(&mut adaptation)?;
    crate::analysis::run_plot::write_fitness_plot(recorder.dir(), &config)?;
    print_result(
        &config,
        &adaptation,
        last_row.as_ref(),
        started,
        recorder.dir(),
    );
    Ok(())
}

/// The run's last line (and, on own clocks, what the robots missed).
fn print_result(
    config: &ExperimentConfig,
    adaptation: &Adaptation,
    last_row: Option<&IterationRow>,
    started: Instant,
    dir: &Path,
) {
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
            dir.display()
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
}

fn best_particle(adaptation: &Adaptation) -> Result<BestParticle> {
    let (index, p) = adaptation.best_particle();
    let clamped = adaptation
        .config()
        .pso_params()
        .clamp_for_evaluation(p.personal_best());
    Ok(BestParticle {
        index,
        personal_best: p.personal_best().to_vec(),
        params: adaptation.config().search_space().scale(&clamped)?,
        fitness: p.personal_best_fitness(),
        evaluations: p.personal_best_evaluations(),
    })
}
