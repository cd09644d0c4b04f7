//! Running and storing the grid's jobs: one JSON file per finished run, written atomically
//! as soon as it ends; parallel over runs (rayon), resumable after an interruption or a
//! crash (stored runs are checked and kept, missing or foreign ones are run again), one
//! shard at a time or all of them.

use std::fs;
use std::path::Path;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::Instant;

use anyhow::{Context, Result};
use epuck_interfaces::paper;
use pso_adapter::Neighbourhood;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::grid::{GridSpec, Job, Shard};
use crate::atomic::write_atomic;
use crate::experiment::{Adaptation, BestFound, IterationRow};

/// What one finished run stores.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    pub scenario: String,
    pub neighbourhood: Neighbourhood,
    pub run: usize,
    pub seed: u64,
    pub config_digest: u64,
    pub iterations: Vec<IterationRow>,
    pub best_found: BestFound,
    /// Wall time of this run (informative only: never part of the aggregated results).
    pub wall_time_s: f64,
}

/// Run one job to the end, or return `Ok(None)` if `stop` was raised meanwhile.
pub fn run_job(
    spec: &GridSpec,
    job: Job,
    stop: &AtomicBool,
    on_evaluations: &dyn Fn(u64),
) -> Result<Option<RunRecord>> {
    let started = Instant::now();
    let config = spec.config(job);
    let mut adaptation = Adaptation::new(config.clone())?;
    let mut iterations = Vec::with_capacity(config.iterations);
    while !adaptation.is_done() {
        if stop.load(Ordering::Relaxed) {
            return Ok(None);
        }
        let outcome = adaptation.run_iteration()?;
        iterations.push(IterationRow::new(&outcome, &config));
        on_evaluations(u64::from(paper::EVALUATIONS_PER_ITERATION));
    }
    if stop.load(Ordering::Relaxed) {
        return Ok(None);
    }
    let best_found = adaptation.best_found(
        spec.best_found.reevaluations,
        spec.best_found.group_evaluations,
    )?;
    on_evaluations(
        (spec.best_found.reevaluations.max(1) + spec.best_found.group_evaluations.max(1)) as u64,
    );
    Ok(Some(RunRecord {
        scenario: config.scenario.name.clone(),
        neighbourhood: config.neighbourhood,
        run: job.run,
        seed: config.seed,
        config_digest: spec.config_digest(job),
        iterations,
        best_found,
        wall_time_s: started.elapsed().as_secs_f64(),
    }))
}

/// Why a stored run file was not accepted.
#[derive(Debug)]
pub enum StoredRun {
    Missing,
    Valid(Box<RunRecord>),
    /// Unreadable, or from another grid; the reason.
    Invalid(String),
}

/// Read and check a stored run.
pub fn load_run(spec: &GridSpec, dir: &Path, job: Job) -> StoredRun {
    let path = spec.run_path(dir, job);
    let bytes = match fs::read(&path) {
        Ok(b) => b,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return StoredRun::Missing,
        Err(e) => return StoredRun::Invalid(format!("{}: {e}", path.display())),
    };
    let record: RunRecord = match serde_json::from_slice(&bytes) {
        Ok(r) => r,
        Err(e) => return StoredRun::Invalid(format!("{}: {e}", path.display())),
    };
    if record.config_digest != spec.config_digest(job)
        || record.run != job.run
        || record.seed != spec.seed(job)
    {
        return StoredRun::Invalid(format!(
            "{}: stored by a different grid configuration",
            path.display()
        ));
    }
    if record.iterations.len() != spec.base.iterations {
        return StoredRun::Invalid(format!(
            "{}: holds {} iterations, expected {}",
            path.display(),
            record.iterations.len(),
            spec.base.iterations
        ));
    }
    StoredRun::Valid(Box::new(record))
}

pub const GRID_JSON: &str = "grid.json";

/// Write `grid.json`, or check that the directory's grid is this one.
pub fn prepare_dir(dir: &Path, spec: &GridSpec) -> Result<()> {
    crate::provenance::store_or_check_spec(
        dir,
        GRID_JSON,
        spec,
        "grid",
        "grid (other runs, seed, scenarios, neighbourhoods or configuration); use another \
         --out, or the same options as the run that created it",
    )
}

/// How a call to [`run_grid`] ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GridProgress {
    /// Jobs of this shard already stored before the call.
    pub already_stored: usize,
    /// Jobs completed and stored by this call.
    pub completed: usize,
    /// Jobs of this shard still missing (non-zero only when interrupted).
    pub remaining: usize,
}

/// Observer of the work in progress (a progress bar, or nothing).
pub trait Progress: Sync {
    fn start(&self, pending_runs: usize, pending_evaluations: u64);
    fn evaluations(&self, n: u64);
    fn run_done(&self);
    fn rejected(&self, reason: &str);
}

/// Run every missing job of `shard` with `threads` worker threads (0: one per core).
pub fn run_grid(
    dir: &Path,
    spec: &GridSpec,
    shard: Shard,
    threads: usize,
    stop: &AtomicBool,
    progress: &dyn Progress,
) -> Result<GridProgress> {
    spec.validate()?;
    prepare_dir(dir, spec)?;
    let mine = shard.select(spec.jobs());
    let mut pending = Vec::new();
    for &job in &mine {
        match load_run(spec, dir, job) {
            StoredRun::Valid(_) => {}
            StoredRun::Missing => pending.push(job),
            StoredRun::Invalid(reason) => {
                progress.rejected(&format!("{reason}; running it again"));
                pending.push(job);
            }
        }
    }
    let already_stored = mine.len() - pending.len();
    progress.start(
        pending.len(),
        pending.len() as u64 * spec.evaluations_per_run(),
    );
    let completed = AtomicU64::new(0);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .context("starting worker threads")?;
    pool.install(|| {
        pending.par_iter().try_for_each(|&job| -> Result<()> {
            if stop.load(Ordering::Relaxed) {
                return Ok(());
            }
            let record = run_job(spec, job, stop, &|n| progress.evaluations(n))
                .with_context(|| format!("{} run {}", spec.cell_name(job), job.run))?;
            if let Some(record) = record {
                let path = spec.run_path(dir, job);
                if let Some(parent) = path.parent() {
                    fs::create_dir_all(parent)
                        .with_context(|| format!("creating {}", parent.display()))?;
                }
                write_atomic(&path, &serde_json::to_vec(&record)?)?;
                completed.fetch_add(1, Ordering::Relaxed);
                progress.run_done();
            }
            Ok(())
        })
    })?;
    let completed = completed.into_inner() as usize;
    Ok(GridProgress {
        already_stored,
        completed,
        remaining: pending.len() - completed,
    })
}

/// The stored runs of a grid in canonical order, the jobs still missing, and the files
/// that were rejected (with the reason).
pub struct Loaded {
    pub records: Vec<(Job, RunRecord)>,
    pub missing: Vec<Job>,
    pub invalid: Vec<String>,
}

/// Read every stored run of `spec` from `dir` (all shards).
pub fn load_all(dir: &Path, spec: &GridSpec) -> Loaded {
    let mut loaded = Loaded {
        records: Vec::new(),
        missing: Vec::new(),
        invalid: Vec::new(),
    };
    for job in spec.jobs() {
        match load_run(spec, dir, job) {
            StoredRun::Valid(r) => loaded.records.push((job, *r)),
            StoredRun::Missing => loaded.missing.push(job),
            StoredRun::Invalid(reason) => {
                loaded.invalid.push(reason);
                loaded.missing.push(job);
            }
        }
    }
    loaded
}
