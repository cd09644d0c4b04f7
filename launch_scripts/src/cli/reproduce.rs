//! `swarm reproduce` and `swarm aggregate`.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};
use clap::Args;
use epuck_interfaces::config::args::OwnKey;
use epuck_sim::Scenario;
use indicatif::ProgressBar;
use pso_adapter::Neighbourhood;

use crate::analysis::aggregate::{Evaluations, FINAL_WINDOW, aggregate};
use crate::analysis::files::write_outputs;
use crate::reproduction::grid::{BestFoundSpec, GridSpec, Job, Shard};
use crate::reproduction::runs::{GRID_JSON, Progress, RunRecord, load_all, run_grid};
use crate::study::baselines::{self, BaselinesSpec, ScenarioBaselines};

/// Options of the analysis step, shared by `reproduce` and `aggregate`.
#[derive(Debug, Args)]
pub struct AnalysisArgs {
    /// Iterations averaged for the final average group fitness (§4.2: 5).
    #[arg(long, default_value_t = FINAL_WINDOW)]
    final_window: usize,
    /// Which evaluations of each iteration the curves show: both, new or pbest.
    #[arg(long, default_value = "both", value_parser = parse_evaluations)]
    curves: Evaluations,
    /// Do not measure the baselines (fixed controllers: the initial population, the best
    /// fixed parameters from a landscape, a random walk); stored ones are still reported.
    #[arg(long)]
    no_baselines: bool,
    /// Evaluations of every baseline controller (the landscape that finds the best fixed
    /// parameters has 6⁴ points × 4 evaluations).
    #[arg(long, default_value_t = baselines::DEFAULT_EVALUATIONS)]
    baseline_evaluations: usize,
}

fn parse_evaluations(s: &str) -> Result<Evaluations, String> {
    match s {
        "both" => Ok(Evaluations::Both),
        "new" => Ok(Evaluations::NewPosition),
        "pbest" => Ok(Evaluations::PersonalBest),
        _ => Err(format!("expected both, new or pbest, got `{s}`")),
    }
}

/// Flags override the configuration file, which overrides the paper's defaults.
#[derive(Debug, Args)]
pub struct ReproduceArgs {
    /// Runs per cell (scenario × neighbourhood).
    #[arg(long, default_value_t = GridSpec::default().runs)]
    runs: usize,
    /// Scenarios, comma-separated: static, non-static.
    #[arg(long, value_delimiter = ',', default_value = "static,non-static")]
    scenarios: Vec<String>,
    /// Neighbourhoods, comma-separated: lbest, ibest, gbest, ring:K.
    #[arg(long, value_delimiter = ',', default_value = "lbest,ibest,gbest")]
    neighbourhoods: Vec<Neighbourhood>,
    /// Master seed: every run's seed is derived from it.
    #[arg(long, default_value_t = GridSpec::default().master_seed)]
    seed: u64,
    /// The base configuration of every run; its seed, scenario and neighbourhood are the
    /// grid's (--seed, --scenarios, --neighbourhoods).
    #[command(flatten)]
    run: epuck_interfaces::config::args::ExperimentFileArgs,
    /// Re-evaluations of every final personal best for the best-found selection (§4.2: 5).
    #[arg(long, default_value_t = GridSpec::default().best_found.reevaluations)]
    reevaluations: usize,
    /// Evaluations of the best-found solution on all robots, averaged.
    #[arg(long, default_value_t = GridSpec::default().best_found.group_evaluations)]
    group_evaluations: usize,
    /// Output directory; rerunning the same command there continues an interrupted grid.
    #[arg(long, default_value = "runs/reproduce", value_name = "DIR")]
    out: PathBuf,
    /// Worker threads (0: one per core). Results do not depend on it.
    #[arg(long, default_value_t = 0)]
    threads: usize,
    /// Run only slice K of N (1-based) of the grid, e.g. in a SLURM array job; all shards
    /// share --out, and `swarm aggregate` merges them.
    #[arg(long, value_name = "K/N")]
    shard: Option<Shard>,
    /// Only run; do not write tables, figures and the report (so the analysis' options
    /// are refused beside it).
    #[arg(
        long,
        conflicts_with_all = ["final_window", "curves", "no_baselines", "baseline_evaluations"]
    )]
    no_aggregate: bool,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
    #[command(flatten)]
    analysis: AnalysisArgs,
}

/// The keys of the base configuration that every run of the grid replaces, so `--set` may
/// not name them.
pub const OWN_KEYS: [OwnKey; 3] = [
    OwnKey {
        key: "seed",
        instead: "each run's seed derives from --seed, the grid's master seed",
    },
    OwnKey {
        key: "neighbourhood",
        instead: "the grid's neighbourhoods are --neighbourhoods",
    },
    OwnKey {
        key: "scenario",
        instead: "the grid's scenarios are --scenarios",
    },
];

impl ReproduceArgs {
    fn spec(&self) -> Result<GridSpec> {
        let base = self.run.read(&OWN_KEYS)?;
        let scenarios = self
            .scenarios
            .iter()
            .map(|s| Scenario::named(s.trim()))
            .collect::<Result<Vec<_>, _>>()?;
        let spec = GridSpec {
            master_seed: self.seed,
            runs: self.runs,
            scenarios,
            neighbourhoods: self.neighbourhoods.clone(),
            base,
            best_found: BestFoundSpec {
                reevaluations: self.reevaluations,
                group_evaluations: self.group_evaluations,
            },
        };
        spec.validate()?;
        Ok(spec)
    }
}

#[derive(Debug, Args)]
pub struct AggregateArgs {
    /// The directory a `swarm reproduce` (all its shards) wrote.
    #[arg(long, default_value = "runs/reproduce", value_name = "DIR")]
    out: PathBuf,
    /// Aggregate even if some runs are missing (the report shows the runs per cell).
    #[arg(long)]
    allow_incomplete: bool,
    /// No progress bar (while measuring the baselines, so refused with --no-baselines).
    #[arg(long, conflicts_with = "no_baselines")]
    quiet: bool,
    #[command(flatten)]
    analysis: AnalysisArgs,
}

/// How often a plain progress line is written when stderr is not a terminal (a batch
/// job's log, a redirect): often enough to show the job lives, rarely enough to read.
const LOG_INTERVAL: Duration = Duration::from_secs(30);

/// The progress bar: evaluations done of those pending, runs done, evaluations per second.
/// When stderr is not a terminal the bar is not drawn; a plain line is written every
/// [`LOG_INTERVAL`] instead. Also `swarm compare`'s, over all its grids and landscapes
/// (it calls [`Bar::begin`] once with the totals, and ignores each grid's start).
pub(crate) struct Bar {
    pub(crate) bar: ProgressBar,
    runs_total: AtomicUsize,
    runs_done: AtomicUsize,
    started: Mutex<Instant>,
    /// `Some(last line written)` when writing plain lines.
    log: Option<Mutex<Instant>>,
    evaluations_total: AtomicU64,
    evaluations_done: AtomicU64,
}

impl Bar {
    pub(crate) fn new(quiet: bool) -> Self {
        let plain = !quiet && !std::io::stderr().is_terminal();
        let bar = crate::experiment::progress::bar(
            0,
            quiet || plain,
            "{elapsed_precise} [{bar:30}] {msg}, {per_sec} evaluations, ETA {eta_precise}",
        );
        Self {
            bar,
            runs_total: AtomicUsize::new(0),
            runs_done: AtomicUsize::new(0),
            started: Mutex::new(Instant::now()),
            log: plain.then(|| Mutex::new(Instant::now())),
            evaluations_total: AtomicU64::new(0),
            evaluations_done: AtomicU64::new(0),
        }
    }

    /// The plain progress line, if one is due (or `force`d).
    pub(crate) fn log_line(&self, force: bool) {
        let Some(last) = &self.log else { return };
        let mut last = last.lock().expect("not poisoned");
        if !force && last.elapsed() < LOG_INTERVAL {
            return;
        }
        *last = Instant::now();
        let elapsed = self
            .started
            .lock()
            .expect("not poisoned")
            .elapsed()
            .as_secs_f64();
        let (done, total) = (
            self.evaluations_done.load(Ordering::Relaxed),
            self.evaluations_total.load(Ordering::Relaxed),
        );
        let rate = done as f64 / elapsed.max(1e-9);
        let eta = if rate > 0.0 {
            let s = (total.saturating_sub(done) as f64 / rate) as u64;
            format!("{}:{:02}:{:02}", s / 3600, s / 60 % 60, s % 60)
        } else {
            "unknown".into()
        };
        eprintln!(
            "progress: {}/{} runs done and stored, {done}/{total} evaluations, {rate:.0} evaluations/s, ETA {eta}",
            self.runs_done.load(Ordering::Relaxed),
            self.runs_total.load(Ordering::Relaxed),
        );
    }

    fn message(&self) {
        self.bar.set_message(format!(
            "{}/{} runs",
            self.runs_done.load(Ordering::Relaxed),
            self.runs_total.load(Ordering::Relaxed)
        ));
    }
}

impl Bar {
    /// Work to do from now: `pending_runs` runs of `pending_evaluations` evaluations in all.
    pub(crate) fn begin(&self, pending_runs: usize, pending_evaluations: u64) {
        self.runs_total.store(pending_runs, Ordering::Relaxed);
        *self.started.lock().expect("not poisoned") = Instant::now();
        self.bar.set_length(pending_evaluations);
        self.evaluations_total
            .store(pending_evaluations, Ordering::Relaxed);
        self.message();
        self.log_line(true);
    }
}

impl Progress for Bar {
    fn start(&self, pending_runs: usize, pending_evaluations: u64) {
        self.begin(pending_runs, pending_evaluations);
    }
    fn evaluations(&self, n: u64) {
        self.bar.inc(n);
        self.evaluations_done.fetch_add(n, Ordering::Relaxed);
        self.log_line(false);
    }
    fn run_done(&self) {
        self.runs_done.fetch_add(1, Ordering::Relaxed);
        self.message();
        self.log_line(false);
    }
    fn rejected(&self, reason: &str) {
        crate::experiment::println_above(&self.bar, format!("warning: {reason}"));
    }
}

static STOP: AtomicBool = AtomicBool::new(false);

/// Ctrl-C (and SIGTERM): the first stops cleanly (runs in progress are dropped, finished
/// ones are stored), the second exits at once.
fn install_stop_handler() {
    epuck_interfaces::dds::on_interrupt("swarm reproduce", || {
        STOP.store(true, Ordering::SeqCst);
        eprintln!(
            "\nstopping: finished runs are stored; rerun the same command to continue (Ctrl-C again to quit now)"
        );
    });
}

pub fn reproduce(args: &ReproduceArgs) -> Result<()> {
    let spec = args.spec()?;
    let shard = args.shard.unwrap_or_default();
    install_stop_handler();
    let bar = Bar::new(args.quiet);
    let started = Instant::now();
    let done = run_grid(&args.out, &spec, shard, args.threads, &STOP, &bar)?;
    bar.bar.finish_and_clear();
    bar.log_line(true);
    let evaluations = done.completed as u64 * spec.evaluations_per_run();
    let wall = started.elapsed().as_secs_f64();
    println!(
        "{} runs completed now ({} evaluations in {:.1} s, {:.0} evaluations/s), {} were already stored, {} left in \
         this shard{}",
        done.completed,
        evaluations,
        wall,
        evaluations as f64 / wall.max(1e-9),
        done.already_stored,
        done.remaining,
        if shard.count > 1 {
            format!(" ({}/{})", shard.index + 1, shard.count)
        } else {
            String::new()
        }
    );
    if STOP.load(Ordering::SeqCst) && done.remaining > 0 {
        eprintln!("interrupted; rerun the same command to continue");
        // 128 + SIGINT, as shells report an interrupted command.
        std::process::exit(130);
    }
    if args.no_aggregate {
        return Ok(());
    }
    let loaded = load_all(&args.out, &spec);
    if !loaded.missing.is_empty() {
        println!(
            "{} runs of other shards are not stored yet; when every shard is done run: swarm aggregate --out {}",
            loaded.missing.len(),
            args.out.display()
        );
        return Ok(());
    }
    analyse(
        &args.out,
        &spec,
        &loaded.records,
        &args.analysis,
        args.threads,
        args.quiet,
    )
}

/// The baselines of the grid: measured where missing (unless `--no-baselines`), else the
/// stored ones.
fn baselines_of(
    dir: &Path,
    spec: &GridSpec,
    analysis: &AnalysisArgs,
    threads: usize,
    quiet: bool,
) -> Result<Vec<ScenarioBaselines>> {
    let bspec = BaselinesSpec {
        evaluations: analysis.baseline_evaluations,
        ..BaselinesSpec::default()
    };
    if analysis.no_baselines {
        return Ok(baselines::load(dir, spec, bspec));
    }
    let stored = baselines::load(dir, spec, bspec);
    if stored.len() == spec.scenarios.len() {
        return Ok(stored);
    }
    let points = (bspec.levels.pow(4) * (spec.scenarios.len() - stored.len())) as u64;
    let bar = crate::experiment::progress::bar(
        points,
        quiet,
        "baselines {elapsed_precise} [{bar:30}] {pos}/{len} landscape points, ETA {eta_precise}",
    );
    let started = Instant::now();
    let found = baselines::ensure(dir, spec, bspec, threads, &STOP, &|| bar.inc(1))?;
    bar.finish_and_clear();
    match found {
        Some(b) => {
            println!(
                "baselines of {} scenarios in {}/ ({:.1} s)",
                b.len(),
                dir.join(baselines::BASELINES_DIR).display(),
                started.elapsed().as_secs_f64()
            );
            Ok(b)
        }
        None => {
            eprintln!("interrupted; rerun the same command to continue");
            std::process::exit(130);
        }
    }
}

fn analyse(
    dir: &Path,
    spec: &GridSpec,
    records: &[(Job, RunRecord)],
    analysis: &AnalysisArgs,
    threads: usize,
    quiet: bool,
) -> Result<()> {
    let baselines = baselines_of(dir, spec, analysis, threads, quiet)?;
    let agg = aggregate(spec, records, analysis.final_window);
    write_outputs(dir, spec, records, &agg, analysis.curves, &baselines)?;
    println!(
        "analysed {} runs: tables, figures/ and REPORT.md in {}",
        records.len(),
        dir.display()
    );
    Ok(())
}

pub fn aggregate_cmd(args: &AggregateArgs) -> Result<()> {
    let path = args.out.join(GRID_JSON);
    let text = std::fs::read_to_string(&path).with_context(|| {
        format!(
            "reading {} (is {} a `swarm reproduce` output?)",
            path.display(),
            args.out.display()
        )
    })?;
    let spec: GridSpec = crate::provenance::from_json_with_tool(&text)
        .with_context(|| format!("{} is not a grid description", path.display()))?;
    spec.validate()?;
    let loaded = load_all(&args.out, &spec);
    for reason in &loaded.invalid {
        eprintln!("warning: ignoring {reason}");
    }
    if !loaded.missing.is_empty() && !args.allow_incomplete {
        bail!(
            "{} of {} runs are missing or invalid in {}; finish them (rerun the same `swarm reproduce`, or its \
             missing shards) or pass --allow-incomplete",
            loaded.missing.len(),
            spec.jobs().len(),
            args.out.display()
        );
    }
    if loaded.records.is_empty() {
        bail!("no stored runs in {}", args.out.display());
    }
    install_stop_handler();
    analyse(
        &args.out,
        &spec,
        &loaded.records,
        &args.analysis,
        0,
        args.quiet,
    )
}
