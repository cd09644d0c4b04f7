//! `swarm reproduce`: the paper's experiment grid (§4.2, §5), its storage, and the
//! analyses and figures made from it.
//!
//! - [`grid`]: what the grid is, seeds, shards, one stored JSON file per finished run;
//! - [`aggregate`]: curves, final average vs best found, significance tests;
//! - [`significance`]: one-way ANOVA and two-sample t-tests;
//! - `plots`, `output`, `report`: figures (plotters), CSV tables and `REPORT.md`.

pub mod aggregate;
pub mod grid;
pub mod output;
pub mod plots;
pub mod report;
pub mod significance;

use std::path::Path;

use grid::{GridSpec, Job, RunRecord, StoredRun, load_run};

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
