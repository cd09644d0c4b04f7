//! `swarm sensitivity`: one factor at a time over the open modelling choices
//! ([`crate::study::sensitivity`]); its tables, figures and `SENSITIVITY.md` are written
//! by [`crate::analysis::sensitivity`].

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::Instant;

use anyhow::{Context, Result};
use clap::Args;
use epuck_interfaces::config::args::{OwnKey, StudyExperimentArgs};
use indicatif::ProgressBar;
use pso_adapter::Neighbourhood;

use crate::analysis::sensitivity::{SENSITIVITY_CSV, SENSITIVITY_MD, replot, tornado, write_study};
use crate::atomic::write_atomic;
use crate::reproduction::grid::{BestFoundSpec, DEFAULT_MASTER_SEED, Shard};
use crate::reproduction::runs::{Progress, load_all, prepare_dir, run_grid};
use crate::study::sensitivity::{DEFAULT_RUNS, SensitivitySpec, all_factors, study_rows};

#[derive(Debug, Args)]
pub struct SensitivityArgs {
    /// The base configuration of every cell; each run's seed comes from --master-seed and
    /// its neighbourhood from --neighbourhoods (so there is no --seed or --neighbourhood).
    #[command(flatten)]
    pub experiment: StudyExperimentArgs,
    /// Runs per level and neighbourhood (each a full adaptation plus best-found selection).
    #[arg(long, default_value_t = DEFAULT_RUNS)]
    pub runs: usize,
    /// Neighbourhoods of every level.
    #[arg(long, value_delimiter = ',', default_value = "ibest,gbest")]
    pub neighbourhoods: Vec<Neighbourhood>,
    /// Factors to vary (comma-separated) [default: all]; `--list-factors` shows them.
    #[arg(long, value_delimiter = ',')]
    pub factors: Option<Vec<String>>,
    /// Also combine these factors' non-default levels pairwise (e.g. the two or three that
    /// matter most).
    #[arg(long, value_delimiter = ',')]
    pub combine: Vec<String>,
    /// Only redraw the tornado chart and SENSITIVITY.md from the directory's sensitivity.csv
    /// (curves.csv, PAIRS.md and the curve figures need the runs: rerun the study's
    /// command, which runs only what is not stored). Takes only --out: what defines or
    /// runs the study is refused beside it.
    #[arg(long, conflicts_with_all = REPLOT_IGNORES)]
    pub replot: bool,
    /// Print every factor with its levels and key, then exit (alone: nothing else is used).
    #[arg(long, exclusive = true)]
    pub list_factors: bool,
    /// Master seed of the runs' seeds (the same in every level).
    #[arg(long, default_value_t = DEFAULT_MASTER_SEED)]
    pub master_seed: u64,
    /// Output directory (resumable: rerun the same command to continue).
    #[arg(long, default_value = "runs/sensitivity", value_name = "DIR")]
    pub out: PathBuf,
    /// Worker threads (0: one per core). Results do not depend on it.
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Run only shard K of N of every level's runs.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<Shard>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

/// What `--replot` does not read: everything but `--out`.
const REPLOT_IGNORES: [&str; 15] = [
    "config",
    "set",
    "robots",
    "iterations",
    "evaluation_s",
    "between_evaluations",
    "scenario",
    "runs",
    "neighbourhoods",
    "factors",
    "combine",
    "master_seed",
    "threads",
    "shard",
    "quiet",
];

/// The keys of the base configuration that every cell replaces, so `--set` may not name
/// them.
pub const OWN_KEYS: [OwnKey; 2] = [
    OwnKey {
        key: "seed",
        instead: "each run's seed derives from --master-seed",
    },
    OwnKey {
        key: "neighbourhood",
        instead: "the cells' neighbourhoods are --neighbourhoods",
    },
];

static STOP: AtomicBool = AtomicBool::new(false);

/// Progress over every cell of the study: the total is known up front.
struct Bar {
    bar: ProgressBar,
    runs_done: AtomicUsize,
    runs_total: usize,
}

impl Progress for Bar {
    fn start(&self, _pending_runs: usize, _pending_evaluations: u64) {}
    fn evaluations(&self, n: u64) {
        self.bar.inc(n);
    }
    fn run_done(&self) {
        let done = self.runs_done.fetch_add(1, Ordering::Relaxed) + 1;
        self.bar
            .set_message(format!("{done}/{} runs", self.runs_total));
    }
    fn rejected(&self, reason: &str) {
        crate::experiment::println_above(&self.bar, format!("warning: {reason}"));
    }
}

fn list_factors() {
    for f in all_factors() {
        let levels: Vec<&str> = f.levels.iter().map(|l| l.name.as_str()).collect();
        println!(
            "{:22} {:42} {} (default first)",
            f.name,
            f.key,
            levels.join(" | ")
        );
    }
}

pub fn sensitivity(args: &SensitivityArgs) -> Result<()> {
    if args.list_factors {
        list_factors();
        return Ok(());
    }
    if args.replot {
        let levels = replot(&args.out)?;
        print_written(levels, &args.out);
        return Ok(());
    }
    let base = args.experiment.load(&OWN_KEYS)?;
    let spec = SensitivitySpec {
        master_seed: args.master_seed,
        runs: args.runs,
        scenario: base.scenario.clone(),
        neighbourhoods: args.neighbourhoods.clone(),
        factors: args
            .factors
            .clone()
            .unwrap_or_else(|| all_factors().iter().map(|f| f.name.to_string()).collect()),
        combine: args.combine.clone(),
        base,
        best_found: BestFoundSpec::default(),
    };
    spec.validate()?;
    let cells = spec.cells(&args.out);
    let shard = args.shard.unwrap_or_default();
    let mut pending_runs = 0;
    let mut pending_evaluations = 0;
    for cell in &cells {
        cell.grid.validate()?;
        prepare_dir(&cell.dir, &cell.grid)?;
        let missing = load_all(&cell.dir, &cell.grid).missing;
        let all = cell.grid.jobs();
        let mine = shard.select(all.clone());
        let n = missing.iter().filter(|j| mine.contains(j)).count();
        pending_runs += n;
        pending_evaluations += n as u64 * cell.grid.evaluations_per_run();
    }
    write_atomic(
        &args.out.join("sensitivity-spec.json"),
        &crate::provenance::json_with_tool(&spec)?,
    )?;
    epuck_interfaces::dds::on_interrupt("swarm sensitivity", || {
        STOP.store(true, Ordering::SeqCst);
        eprintln!("\nstopping: finished runs are stored; rerun the same command to continue");
    });
    let bar = Bar {
        bar: crate::experiment::progress::bar(
            pending_evaluations,
            args.quiet,
            "{elapsed_precise} [{bar:30}] {msg}, {per_sec} evaluations, ETA {eta_precise}",
        ),
        runs_done: AtomicUsize::new(0),
        runs_total: pending_runs,
    };
    let started = Instant::now();
    for cell in &cells {
        run_grid(&cell.dir, &cell.grid, shard, args.threads, &STOP, &bar)
            .with_context(|| format!("level {} of {}", cell.level, cell.factor))?;
        if STOP.load(Ordering::SeqCst) {
            break;
        }
    }
    bar.bar.finish_and_clear();
    println!(
        "{} runs of {} levels completed now in {:.1} s",
        bar.runs_done.load(Ordering::Relaxed),
        cells.len(),
        started.elapsed().as_secs_f64()
    );
    if STOP.load(Ordering::SeqCst) {
        eprintln!("interrupted; rerun the same command to continue");
        std::process::exit(130);
    }
    let Some(rows) = study_rows(&cells) else {
        println!(
            "runs of other shards are not stored yet; rerun without --shard when every shard is done"
        );
        return Ok(());
    };
    let levels = write_study(&args.out, &spec, &cells, &rows)?;
    print_written(levels, &args.out);
    Ok(())
}

fn print_written(levels: usize, out: &Path) {
    println!(
        "{levels} levels: {SENSITIVITY_CSV}, {SENSITIVITY_MD} and figures/{}.png in {}",
        tornado::TORNADO_STEM,
        out.display()
    );
}
