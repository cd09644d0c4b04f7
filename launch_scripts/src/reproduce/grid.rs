//! The reproduction grid: {scenarios} × {neighbourhoods} × runs, each run a complete
//! adaptation plus the §4.2 best-found selection, stored as one JSON file as soon as it
//! ends. Parallel over runs (rayon), resumable, and split into disjoint shards for job
//! arrays. Every run's seed is derived from the master seed and the run's cell and index,
//! so the results do not depend on thread count, shard count or interruptions.

use std::fs;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use epuck_sim::Scenario;
use pso_adapter::Neighbourhood;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::experiment::record::write_atomic;
use crate::experiment::{Adaptation, AdaptationConfig, BestFound, IterationRow};
use crate::seeds::{Stream, derive};

/// How the §4.2 best-found solution is measured.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BestFoundSpec {
    /// Re-evaluations of every final personal best (§4.2: five).
    pub reevaluations: usize,
    /// Evaluations of the chosen solution on all robots whose targets found are averaged
    /// (the paper does not say; five).
    pub group_evaluations: usize,
}

impl Default for BestFoundSpec {
    fn default() -> Self {
        Self {
            reevaluations: 5,
            group_evaluations: 5,
        }
    }
}

/// Everything that defines a grid; stored as `grid.json` in the output directory, and a
/// resumed or sharded run must present the same one.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GridSpec {
    pub master_seed: u64,
    /// Runs per cell (§4.2: 250).
    pub runs: usize,
    pub scenarios: Vec<Scenario>,
    pub neighbourhoods: Vec<Neighbourhood>,
    /// The configuration of every run; its `seed`, `scenario` and `neighbourhood` are
    /// replaced per run.
    pub base: AdaptationConfig,
    pub best_found: BestFoundSpec,
}

impl Default for GridSpec {
    fn default() -> Self {
        Self {
            master_seed: 2007,
            runs: 250,
            scenarios: vec![Scenario::paper_static(), Scenario::paper_non_static()],
            neighbourhoods: vec![
                Neighbourhood::LBEST,
                Neighbourhood::IBEST,
                Neighbourhood::GBEST,
            ],
            base: AdaptationConfig::default(),
            best_found: BestFoundSpec::default(),
        }
    }
}

/// One run of the grid.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Job {
    pub scenario: usize,
    pub neighbourhood: usize,
    pub run: usize,
}

/// FNV-1a, for stable seeds and digests (the std hasher may change between releases).
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

impl GridSpec {
    pub fn validate(&self) -> Result<()> {
        if self.runs == 0 {
            bail!("runs must be at least 1");
        }
        if self.scenarios.is_empty() || self.neighbourhoods.is_empty() {
            bail!("the grid needs at least one scenario and one neighbourhood");
        }
        let mut names: Vec<&str> = self.scenarios.iter().map(|s| s.name.as_str()).collect();
        names.sort();
        names.dedup();
        if names.len() != self.scenarios.len() {
            bail!("scenario names must be unique");
        }
        for s in &self.scenarios {
            if s.name.is_empty()
                || !s
                    .name
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
            {
                bail!(
                    "scenario name {:?}: use letters, digits, '-' and '_' only",
                    s.name
                );
            }
        }
        let mut n = self.neighbourhoods.clone();
        n.sort_by_key(|n| n.to_string());
        n.dedup();
        if n.len() != self.neighbourhoods.len() {
            bail!("neighbourhoods must be unique");
        }
        for job in self.jobs() {
            self.config(job)
                .validate()
                .with_context(|| format!("configuration of {}", self.cell_name(job)))?;
        }
        Ok(())
    }

    /// Every job, in the grid's canonical order (scenario, neighbourhood, run).
    pub fn jobs(&self) -> Vec<Job> {
        let mut jobs =
            Vec::with_capacity(self.scenarios.len() * self.neighbourhoods.len() * self.runs);
        for scenario in 0..self.scenarios.len() {
            for neighbourhood in 0..self.neighbourhoods.len() {
                for run in 0..self.runs {
                    jobs.push(Job {
                        scenario,
                        neighbourhood,
                        run,
                    });
                }
            }
        }
        jobs
    }

    /// `static-ibest`, `non-static-ring_3`: the cell's name, also its directory.
    pub fn cell_name(&self, job: Job) -> String {
        format!(
            "{}-{}",
            self.scenarios[job.scenario].name,
            self.neighbourhoods[job.neighbourhood]
                .to_string()
                .replace(':', "_")
        )
    }

    /// The run's seed: from the master seed, the cell's name and the run index, so adding
    /// a cell or more runs to a grid leaves the existing runs unchanged.
    pub fn seed(&self, job: Job) -> u64 {
        let cell = fnv1a(self.cell_name(job).as_bytes());
        derive(
            derive(self.master_seed, Stream::Run, cell),
            Stream::Run,
            job.run as u64,
        )
    }

    pub fn config(&self, job: Job) -> AdaptationConfig {
        AdaptationConfig {
            seed: self.seed(job),
            scenario: self.scenarios[job.scenario].clone(),
            neighbourhood: self.neighbourhoods[job.neighbourhood],
            ..self.base.clone()
        }
    }

    pub fn run_path(&self, dir: &Path, job: Job) -> PathBuf {
        dir.join("runs")
            .join(self.cell_name(job))
            .join(format!("run-{:04}.json", job.run))
    }

    /// Evaluations one run performs (adaptation plus best-found selection).
    pub fn evaluations_per_run(&self) -> u64 {
        (2 * self.base.iterations
            + self.best_found.reevaluations.max(1)
            + self.best_found.group_evaluations.max(1)) as u64
    }

    /// A digest of a run's configuration, stored in its record so a file from another
    /// grid is never mistaken for this one's.
    pub fn config_digest(&self, job: Job) -> u64 {
        let json = serde_json::to_vec(&(self.config(job), self.best_found))
            .expect("configurations serialise");
        fnv1a(&json)
    }
}

/// `--shard K/N`: the jobs whose canonical position p has p mod N = K − 1.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// 0-based.
    pub index: usize,
    pub count: usize,
}

impl Default for Shard {
    fn default() -> Self {
        Self { index: 0, count: 1 }
    }
}

impl std::str::FromStr for Shard {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let err = || format!("expected K/N with 1 <= K <= N (e.g. 3/8), got `{s}`");
        let (k, n) = s.split_once('/').ok_or_else(err)?;
        let (k, n): (usize, usize) = (
            k.trim().parse().map_err(|_| err())?,
            n.trim().parse().map_err(|_| err())?,
        );
        if n == 0 || k == 0 || k > n {
            return Err(err());
        }
        Ok(Self {
            index: k - 1,
            count: n,
        })
    }
}

impl Shard {
    pub fn select(&self, jobs: Vec<Job>) -> Vec<Job> {
        jobs.into_iter()
            .enumerate()
            .filter(|(p, _)| p % self.count == self.index)
            .map(|(_, j)| j)
            .collect()
    }
}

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
        on_evaluations(2);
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
    let path = dir.join(GRID_JSON);
    if path.exists() {
        let text =
            fs::read_to_string(&path).with_context(|| format!("reading {}", path.display()))?;
        let stored: GridSpec = serde_json::from_str(&text)
            .with_context(|| format!("{} is not a grid description", path.display()))?;
        if stored != *spec {
            bail!(
                "{} holds a different grid (other runs, seed, scenarios, neighbourhoods or configuration); \
                 use another --out, or the same options as the run that created it",
                dir.display()
            );
        }
        return Ok(());
    }
    fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    write_atomic(&path, &serde_json::to_vec_pretty(spec)?)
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_are_disjoint_and_cover_the_grid() {
        let spec = GridSpec {
            runs: 7,
            ..GridSpec::default()
        };
        let all = spec.jobs();
        let mut seen = Vec::new();
        for k in 1..=4 {
            let shard: Shard = format!("{k}/4").parse().unwrap();
            seen.extend(shard.select(all.clone()));
        }
        seen.sort();
        let mut sorted = all.clone();
        sorted.sort();
        assert_eq!(seen, sorted);
        for bad in ["0/4", "5/4", "1/0", "x", "1/2/3", ""] {
            assert!(bad.parse::<Shard>().is_err(), "{bad}");
        }
    }

    #[test]
    fn seeds_are_distinct_and_stable_when_the_grid_grows() {
        let small = GridSpec {
            runs: 3,
            ..GridSpec::default()
        };
        let big = GridSpec {
            runs: 10,
            neighbourhoods: vec![
                Neighbourhood::Ring { per_side: 2 },
                Neighbourhood::LBEST,
                Neighbourhood::IBEST,
                Neighbourhood::GBEST,
            ],
            ..GridSpec::default()
        };
        let mut seeds: Vec<u64> = big.jobs().iter().map(|&j| big.seed(j)).collect();
        seeds.sort();
        seeds.dedup();
        assert_eq!(seeds.len(), big.jobs().len());
        // static-lbest run 2 keeps its seed in the bigger grid.
        let j_small = Job {
            scenario: 0,
            neighbourhood: 0,
            run: 2,
        };
        let j_big = Job {
            scenario: 0,
            neighbourhood: 1,
            run: 2,
        };
        assert_eq!(small.cell_name(j_small), big.cell_name(j_big));
        assert_eq!(small.seed(j_small), big.seed(j_big));
    }

    #[test]
    fn bad_grids_are_rejected() {
        let mut spec = GridSpec {
            runs: 0,
            ..GridSpec::default()
        };
        assert!(spec.validate().is_err());
        spec.runs = 1;
        spec.neighbourhoods.push(Neighbourhood::LBEST);
        assert!(spec.validate().unwrap_err().to_string().contains("unique"));
        spec.neighbourhoods.pop();
        spec.scenarios[0].name = "a/b".into();
        assert!(spec.validate().is_err());
    }
}
