//! The reproduction grid: resumable, thread-count independent, shardable, and producing
//! every table, figure and the report.

use std::path::Path;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use launch_scripts::analysis::aggregate::{Evaluations, aggregate};
use launch_scripts::analysis::files::{output_files, write_outputs};
use launch_scripts::reproduction::grid::{GridSpec, Shard};
use launch_scripts::reproduction::runs::{Progress, load_all, run_grid};

/// A grid small enough for CI: both scenarios × three neighbourhoods × 3 runs of 6 robots,
/// 4 iterations of 6-s evaluations, the scenario switch moved to iteration 2.
fn tiny() -> GridSpec {
    let mut spec = GridSpec {
        runs: 3,
        master_seed: 11,
        ..GridSpec::default()
    };
    spec.base.world.robots = 6;
    spec.base.iterations = 4;
    spec.base.evaluation_s = 6.0;
    spec.best_found.reevaluations = 2;
    spec.best_found.group_evaluations = 2;
    spec.scenarios[1].phases[1].from_iteration = 2;
    spec
}

struct Quiet;
impl Progress for Quiet {
    fn start(&self, _: usize, _: u64) {}
    fn evaluations(&self, _: u64) {}
    fn run_done(&self) {}
    fn rejected(&self, _: &str) {}
}

/// Raises the stop flag after `after` finished runs, like a Ctrl-C.
struct StopAfter<'a> {
    after: usize,
    done: AtomicUsize,
    stop: &'a AtomicBool,
}
impl Progress for StopAfter<'_> {
    fn start(&self, _: usize, _: u64) {}
    fn evaluations(&self, _: u64) {}
    fn run_done(&self) {
        if self.done.fetch_add(1, Ordering::SeqCst) + 1 >= self.after {
            self.stop.store(true, Ordering::SeqCst);
        }
    }
    fn rejected(&self, _: &str) {}
}

fn analyse(dir: &Path, spec: &GridSpec) {
    let loaded = load_all(dir, spec);
    assert!(
        loaded.missing.is_empty(),
        "{} missing",
        loaded.missing.len()
    );
    let agg = aggregate(spec, &loaded.records, 2);
    write_outputs(dir, spec, &loaded.records, &agg, Evaluations::Both, &[]).unwrap();
}

/// The byte content of every aggregated output file except the figures (whose bytes may
/// depend on nothing but the data too, but are checked for existence only).
fn tables(dir: &Path, spec: &GridSpec) -> Vec<(String, Vec<u8>)> {
    output_files(spec)
        .into_iter()
        .filter(|f| f.extension().is_some_and(|e| e == "csv" || e == "md"))
        .map(|f| {
            (
                f.display().to_string(),
                std::fs::read(dir.join(&f)).unwrap(),
            )
        })
        .collect()
}

fn full_run(dir: &Path, spec: &GridSpec, threads: usize) {
    let stop = AtomicBool::new(false);
    let p = run_grid(dir, spec, Shard::default(), threads, &stop, &Quiet).unwrap();
    assert_eq!(p.remaining, 0);
    analyse(dir, spec);
}

#[test]
fn interrupted_and_resumed_equals_uninterrupted_and_thread_count_does_not_matter() {
    let spec = tiny();
    let tmp = tempfile::tempdir().unwrap();
    let (a, b, c) = (
        tmp.path().join("a"),
        tmp.path().join("b"),
        tmp.path().join("c"),
    );
    full_run(&a, &spec, 1);

    // Interrupted after 4 runs (Ctrl-C), then a crash leaves a torn temporary file and a
    // corrupt run file behind (as a kill -9 during a non-atomic write would).
    let stop = AtomicBool::new(false);
    let progress = StopAfter {
        after: 4,
        done: AtomicUsize::new(0),
        stop: &stop,
    };
    let p = run_grid(&b, &spec, Shard::default(), 2, &stop, &progress).unwrap();
    assert!(p.completed >= 4 && p.remaining > 0, "{p:?}");
    let jobs = spec.jobs();
    let corrupt = spec.run_path(&b, jobs[jobs.len() - 1]);
    std::fs::create_dir_all(corrupt.parent().unwrap()).unwrap();
    std::fs::write(&corrupt, b"{\"scenario\": \"stat").unwrap();
    std::fs::write(corrupt.with_extension("json.tmp"), b"garbage").unwrap();
    // Resume with a different thread count.
    let stop = AtomicBool::new(false);
    let p2 = run_grid(&b, &spec, Shard::default(), 1, &stop, &Quiet).unwrap();
    assert_eq!(p2.remaining, 0);
    assert_eq!(p2.already_stored, p.completed);
    analyse(&b, &spec);

    full_run(&c, &spec, 2);
    let ta = tables(&a, &spec);
    assert_eq!(ta, tables(&b, &spec), "resumed run differs");
    assert_eq!(ta, tables(&c, &spec), "2 threads differ from 1");
}

#[test]
fn shards_merge_into_the_single_machine_result_and_every_output_exists() {
    let spec = tiny();
    let tmp = tempfile::tempdir().unwrap();
    let (single, sharded) = (tmp.path().join("single"), tmp.path().join("sharded"));
    full_run(&single, &spec, 2);
    for k in 1..=3 {
        let stop = AtomicBool::new(false);
        let shard: Shard = format!("{k}/3").parse().unwrap();
        run_grid(&sharded, &spec, shard, 1, &stop, &Quiet).unwrap();
        if k < 3 {
            assert!(!load_all(&sharded, &spec).missing.is_empty());
        }
    }
    analyse(&sharded, &spec);
    assert_eq!(tables(&single, &spec), tables(&sharded, &spec));
    for f in output_files(&spec) {
        let path = single.join(&f);
        let len = std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0);
        assert!(len > 100, "{} missing or empty", path.display());
    }
    let report = std::fs::read_to_string(single.join("REPORT.md")).unwrap();
    for needle in [
        "## Scenario `static`",
        "## Scenario `non-static`",
        "one-way ANOVA",
        "Which evaluation the curves use",
        "after the switch",
    ] {
        assert!(report.contains(needle), "REPORT.md lacks {needle:?}");
    }
}

#[test]
fn a_directory_of_another_grid_is_refused() {
    let spec = tiny();
    let tmp = tempfile::tempdir().unwrap();
    let stop = AtomicBool::new(false);
    let one = GridSpec {
        runs: 1,
        ..spec.clone()
    };
    run_grid(tmp.path(), &one, Shard::default(), 1, &stop, &Quiet).unwrap();
    let err = run_grid(tmp.path(), &spec, Shard::default(), 1, &stop, &Quiet).unwrap_err();
    assert!(err.to_string().contains("different grid"), "{err}");
}
