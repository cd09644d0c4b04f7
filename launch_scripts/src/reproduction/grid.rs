//! What a reproduction grid is: {scenarios} × {neighbourhoods} × runs of one base
//! configuration, each run a complete adaptation plus the §4.2 best-found selection; its
//! jobs in canonical order, each job's seed (from the master seed and the run's cell and
//! index, so results do not depend on thread count, shard count or interruptions), and the
//! disjoint shards of a job array.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use epuck_interfaces::paper;
use epuck_sim::Scenario;
use pso_adapter::Neighbourhood;
use serde::{Deserialize, Serialize};

use crate::experiment::ExperimentConfig;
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
            reevaluations: paper::BEST_FOUND_REEVALUATIONS,
            group_evaluations: 5,
        }
    }
}

/// The grid's master seed when none is given (ours, not the paper's).
pub const DEFAULT_MASTER_SEED: u64 = 2007;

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
    pub base: ExperimentConfig,
    pub best_found: BestFoundSpec,
}

impl Default for GridSpec {
    fn default() -> Self {
        Self {
            master_seed: DEFAULT_MASTER_SEED,
            runs: paper::RUNS,
            scenarios: vec![Scenario::paper_static(), Scenario::paper_non_static()],
            neighbourhoods: vec![
                Neighbourhood::LBEST,
                Neighbourhood::IBEST,
                Neighbourhood::GBEST,
            ],
            base: ExperimentConfig::default(),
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

/// Runs per cell at most (checked before the grid's jobs are listed).
pub const MAX_RUNS: usize = 100_000;

/// FNV-1a, for stable seeds and digests (the std hasher may change between releases).
pub fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

impl GridSpec {
    pub fn validate(&self) -> Result<()> {
        if !(1..=MAX_RUNS).contains(&self.runs) {
            bail!("runs must be between 1 and {MAX_RUNS}, got {}", self.runs);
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
            s.validate()?;
        }
        let mut n = self.neighbourhoods.clone();
        n.sort_by_key(|n| n.to_string());
        n.dedup();
        if n.len() != self.neighbourhoods.len() {
            bail!("neighbourhoods must be unique");
        }
        for job in self.jobs() {
            crate::experiment::Adaptation::check(&self.config(job))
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

    pub fn config(&self, job: Job) -> ExperimentConfig {
        ExperimentConfig {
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
        (paper::EVALUATIONS_PER_ITERATION as usize * self.base.iterations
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
