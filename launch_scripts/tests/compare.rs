//! `swarm compare` end to end: the outputs of a tiny comparison, byte-identical whatever
//! the thread count, after a SIGKILL and a resume, or from two shards merged; bad input is
//! a clear error naming what is wrong.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

fn swarm(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_swarm"))
        .args(args)
        .output()
        .expect("run swarm")
}

/// Every strategy, both scenarios, ibest and gbest, 2 runs of 6 robots (so a fifth is one
/// robot), small landscapes (at most 32 points: 2 levels of the PSO-inspired search's 5
/// parameters), 4 evaluations per fixed controller.
const TINY: [&str; 19] = [
    "--robots",
    "6",
    "--iterations",
    "4",
    "--evaluation-s",
    "6",
    "--runs",
    "2",
    "--landscape-points",
    "32",
    "--landscape-evaluations",
    "1",
    "--fixed-evaluations",
    "4",
    "--reevaluations",
    "2",
    "--group-evaluations",
    "2",
    "--quiet",
];

/// `swarm compare --out OUT` with [`TINY`]'s flags, those `extra` names replaced by its.
fn args<'a>(out: &'a Path, extra: &[&'a str]) -> Vec<&'a str> {
    let mut args = vec!["compare", "--out", out.to_str().unwrap()];
    let mut tiny = TINY.iter().copied().peekable();
    while let Some(flag) = tiny.next() {
        let takes_value = tiny.peek().is_some_and(|v| !v.starts_with("--"));
        let value = if takes_value { tiny.next() } else { None };
        if !extra.contains(&flag) {
            args.push(flag);
            args.extend(value);
        }
    }
    args.extend_from_slice(extra);
    args
}

fn compare(out: &Path, extra: &[&str]) -> Output {
    swarm(&args(out, extra))
}

fn ok(o: &Output) -> String {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn err(o: &Output) -> String {
    assert!(!o.status.success(), "expected a failure");
    let e = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(!e.contains("panicked"), "{e}");
    e
}

/// The tables, the report and every figure's SVG, by name.
fn outputs(out: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut files: Vec<PathBuf> = ["comparison.csv", "curves.csv", "COMPARISON.md"]
        .iter()
        .map(PathBuf::from)
        .collect();
    let mut svgs: Vec<PathBuf> = std::fs::read_dir(out.join("figures"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "svg"))
        .map(|p| Path::new("figures").join(p.file_name().unwrap()))
        .collect();
    svgs.sort();
    files.extend(svgs);
    files
        .into_iter()
        .map(|f| {
            let bytes = std::fs::read(out.join(&f)).unwrap_or_else(|e| panic!("{f:?}: {e}"));
            (f, bytes)
        })
        .collect()
}

#[test]
fn compare_tiny_end_to_end_threads_and_shards() {
    let dir = tempfile::tempdir().unwrap();
    let one = dir.path().join("one");
    let stdout = ok(&compare(&one, &["--threads", "1"]));
    assert!(stdout.contains("compared 5 strategies"), "{stdout}");
    let reference = outputs(&one);
    // 2 scenarios × 5 strategies × 2 conditions × (3 fixed + 2 × 2 adapted) controllers.
    let csv = String::from_utf8(reference[0].1.clone()).unwrap();
    assert_eq!(csv.lines().count(), 1 + 2 * 5 * 2 * 7, "{csv}");
    for needle in [
        "static,chemotaxis,false,all-robots,initial random population,10,",
        "non-static,sweep,true,fifth-lost,\"adapted gbest, best found\",2,",
        "static,levy,false,all-robots,best fixed (for group fitness),4,",
        "static,pso_motion,true,all-robots,best fixed (for individual fitness),4,",
    ] {
        assert!(csv.contains(needle), "{needle} not in {csv}");
    }
    // curves: 5 strategies × 2 conditions × 2 scenarios × 2 neighbourhoods × 4 iterations.
    let curves = String::from_utf8(reference[1].1.clone()).unwrap();
    assert_eq!(curves.lines().count(), 1 + 5 * 2 * 2 * 2 * 4);
    let md = String::from_utf8(reference[2].1.clone()).unwrap();
    let first = md.split("\n\n").nth(1).unwrap();
    assert!(
        first.starts_with("**Is the bio-inspired search competitive?** ")
            && first.contains("**Does distributed adaptation help every strategy?** "),
        "{first}"
    );
    for needle in [
        "## Scenario `static`",
        "## Scenario `non-static`",
        "### With a fifth of the robots lost",
        "| sweep (global frame) |",
        "| pso_motion (global frame) |",
        "![final group fitness per strategy, static scenario",
    ] {
        assert!(md.contains(needle), "COMPARISON.md lacks {needle:?}");
    }
    // 5 figures per scenario, PNG and SVG.
    assert_eq!(reference.len() - 3, 2 * 5);
    for (f, _) in &reference[3..] {
        let png = one.join(f).with_extension("png");
        assert!(png.metadata().unwrap().len() > 1000, "{}", png.display());
    }
    // Both cores: the same bytes.
    let two = dir.path().join("two");
    ok(&compare(&two, &["--threads", "2"]));
    assert_eq!(outputs(&two), reference, "2 threads");
    // Two shards, then the same command without --shard merges them, running nothing.
    let sharded = dir.path().join("sharded");
    let first = ok(&compare(&sharded, &["--shard", "1/2"]));
    assert!(first.contains("not stored yet"), "{first}");
    assert!(!sharded.join("COMPARISON.md").exists());
    ok(&compare(&sharded, &["--shard", "2/2"]));
    let merged = ok(&compare(&sharded, &[]));
    assert!(merged.starts_with("0 runs and "), "{merged}");
    assert_eq!(outputs(&sharded), reference, "2 shards");
}

#[test]
fn compare_killed_and_resumed_equals_uninterrupted() {
    let dir = tempfile::tempdir().unwrap();
    // Longer runs than TINY's, so the kill lands mid-comparison.
    let longer = ["--iterations", "8", "--evaluation-s", "8", "--threads", "2"];
    let reference_dir = dir.path().join("reference");
    ok(&compare(&reference_dir, &longer));
    let reference = outputs(&reference_dir);

    let killed = dir.path().join("killed");
    let mut child = Command::new(env!("CARGO_BIN_EXE_swarm"))
        .args(args(&killed, &longer))
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let stored = || {
        walk(&killed.join("cells"))
            .iter()
            .filter(|p| p.extension().is_some_and(|e| e == "json"))
            .filter(|p| p.file_name().unwrap().to_string_lossy().starts_with("run-"))
            .count()
    };
    let deadline = Instant::now() + Duration::from_secs(120);
    while stored() < 5 {
        assert!(Instant::now() < deadline, "no runs stored");
        assert!(
            child.try_wait().unwrap().is_none(),
            "finished before the kill"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().unwrap(); // SIGKILL
    let status = child.wait().unwrap();
    assert_eq!(status.code(), None, "killed by a signal");
    assert!(!killed.join("COMPARISON.md").exists());
    let before = stored();
    let resumed = ok(&compare(&killed, &longer));
    // The stored runs were kept: only the others ran.
    let pending: usize = resumed.split(' ').next().unwrap().parse().unwrap();
    // 2 scenarios × 5 strategies × 2 conditions × 2 neighbourhoods × 2 runs.
    assert_eq!(pending, 2 * 5 * 2 * 2 * 2 - before, "{resumed}");
    assert_eq!(outputs(&killed), reference, "resumed after SIGKILL");
}

fn walk(dir: &Path) -> Vec<PathBuf> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut out = Vec::new();
    for e in entries.flatten() {
        let p = e.path();
        if p.is_dir() {
            out.extend(walk(&p));
        } else {
            out.push(p);
        }
    }
    out
}

#[test]
fn compare_bad_input_names_what_is_wrong() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("c");
    let e = err(&compare(&out, &["--strategies", "chemotaxis,colour"]));
    assert!(
        e.contains("unknown strategy `colour`") && e.contains("chemotaxis, random_walk, levy"),
        "{e}"
    );
    let e = err(&compare(&out, &["--strategies", "levy,levy"]));
    assert!(e.contains("strategy levy is listed twice"), "{e}");
    let e = err(&compare(&out, &["--shard", "3/2"]));
    assert!(e.contains("--shard") && e.contains("3/2"), "{e}");
    let e = err(&compare(&out, &["--set", "model.controller.strategy=levy"]));
    assert!(e.contains("model.controller.strategy"), "{e}");
    let e = err(&compare(&out, &["--set", "robots.lost=2"]));
    assert!(e.contains("robots.lost"), "{e}");
    let e = err(&compare(&out, &["--robots", "4"]));
    assert!(e.contains("at least 5 robots"), "{e}");
    let e = err(&compare(&out, &["--evaluation-s", "nan"]));
    assert!(e.contains("evaluation_s"), "{e}");
    let e = err(&compare(&out, &["--runs", "1000000"]));
    assert!(e.contains("runs must be between 1 and"), "{e}");
    let e = err(&compare(&out, &["--landscape-points", "8"]));
    assert!(
        e.contains("too few for strategy chemotaxis") && e.contains("at least 16"),
        "{e}"
    );
    let e = err(&compare(&out, &["--landscape-points", "16"]));
    assert!(
        e.contains("too few for strategy pso_motion") && e.contains("at least 32"),
        "{e}"
    );
    let e = err(&compare(&out, &["--scenarios", "windy"]));
    assert!(e.contains("windy"), "{e}");
    assert!(!out.exists(), "nothing written for refused input");
    // A directory of another comparison: refused, not mixed.
    ok(&compare(
        &out,
        &["--strategies", "random_walk", "--runs", "1"],
    ));
    let e = err(&compare(
        &out,
        &["--strategies", "random_walk", "--runs", "2"],
    ));
    assert!(e.contains("holds a different comparison"), "{e}");
}
