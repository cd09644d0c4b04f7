//! The `swarm` binary end to end: files written, determinism of the CSV, clear errors.

use std::path::Path;
use std::process::{Command, Output};

fn swarm(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_swarm"))
        .args(args)
        .output()
        .expect("run swarm")
}

/// A small but complete adaptation: 12 robots, 3 iterations of 10-s evaluations.
fn small_run(out: &Path, seed: &str, extra: &[&str]) -> String {
    let out_s = out.to_str().unwrap();
    let mut args = vec![
        "adapt",
        "--robots",
        "12",
        "--iterations",
        "3",
        "--evaluation-s",
        "10",
        "--seed",
        seed,
        "--quiet",
        "--out",
        out_s,
    ];
    args.extend_from_slice(extra);
    let o = swarm(&args);
    assert!(
        o.status.success(),
        "swarm adapt failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    std::fs::read_to_string(out.join("iterations.csv")).unwrap()
}

/// `path` is a PNG of `size` pixels.
fn assert_png(path: &Path, size: (u32, u32)) {
    let file = std::fs::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let decoder = png::Decoder::new(std::io::BufReader::new(file));
    let reader = decoder.read_info().expect("a PNG");
    let info = reader.info();
    assert_eq!((info.width, info.height), size, "{}", path.display());
}

#[test]
fn adapt_writes_csv_summary_and_config() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let csv = small_run(&out, "7", &["--scenario", "non-static"]);
    let mut lines = csv.lines();
    let header = lines.next().unwrap();
    for col in [
        "iteration",
        "pbest_fitness_mean",
        "pbest_fitness_sem",
        "pbest_targets_found",
        "new_fitness_mean",
        "new_fitness_sem",
        "new_targets_found",
    ] {
        assert!(
            header.split(',').any(|c| c == col),
            "missing {col}: {header}"
        );
    }
    assert_eq!(lines.count(), 3);
    assert_png(&out.join("fitness.png"), (1000, 650));
    assert!(out.join("fitness.svg").is_file());
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["complete"], true);
    assert_eq!(summary["completed_iterations"], 3);
    assert_eq!(summary["config"]["seed"], 7);
    assert_eq!(summary["config"]["scenario"]["name"], "non-static");
    assert_eq!(summary["config"]["world"]["robots"], 12);
    // The written config reproduces the run.
    let again = dir.path().join("again");
    let config = out.join("config.toml");
    let csv2 = small_run(&again, "7", &["--config", config.to_str().unwrap()]);
    assert_eq!(csv, csv2);
}

#[test]
fn same_seed_identical_csv_different_seed_differs() {
    let dir = tempfile::tempdir().unwrap();
    let a = small_run(&dir.path().join("a"), "42", &[]);
    let b = small_run(&dir.path().join("b"), "42", &[]);
    let c = small_run(&dir.path().join("c"), "43", &[]);
    assert_eq!(a, b);
    assert_ne!(a, c);
    let r = small_run(
        &dir.path().join("r"),
        "42",
        &["--between-evaluations", "respawn"],
    );
    assert_ne!(a, r);
}

/// `swarm adapt` with robots lost and the asynchronous PSO: the rows say how many robots
/// took part, the final line which robots were lost and how often a particle moved without
/// some neighbour's state.
#[test]
fn adapt_with_lost_robots_and_asynchronous_pso() {
    let dir = tempfile::tempdir().unwrap();
    let config = dir.path().join("lost.toml");
    std::fs::write(
        &config,
        "[pso]\nsynchrony = \"asynchronous\"\n[robots]\nlost = 3\nlost_at_iteration = 1\n",
    )
    .unwrap();
    let out = dir.path().join("run");
    let o = swarm(&[
        "adapt",
        "--config",
        config.to_str().unwrap(),
        "--robots",
        "12",
        "--iterations",
        "3",
        "--evaluation-s",
        "10",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // The robots `swarm launch --fail-robots 3@iteration:1` would kill (seed 1).
    let lost = launch_scripts::experiment::adaptation::chosen_robots(1, 0, 12, 3);
    assert!(
        stdout.contains("robots on their own clocks:")
            && stdout.contains(&format!("lost {lost:?}, slowed []")),
        "{stdout}"
    );
    let csv = std::fs::read_to_string(out.join("iterations.csv")).unwrap();
    let robots: Vec<&str> = csv
        .lines()
        .skip(1)
        .map(|l| l.rsplit(',').next().unwrap())
        .collect();
    assert_eq!(robots, ["12", "9", "9"], "{csv}");
}

#[test]
fn existing_output_is_refused_without_force() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    small_run(&out, "1", &[]);
    let o = swarm(&["adapt", "--iterations", "1", "--out", out.to_str().unwrap()]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("--force"));
    small_run(&out, "1", &["--force"]);
}

#[test]
fn bad_input_is_a_clear_error_not_a_panic() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, "iterations = \"many\"\n").unwrap();
    let targets = dir.path().join("targets.toml");
    std::fs::write(
        &targets,
        "scenario = { name = \"x\", phases = [{ from_iteration = 0, targets = 1000000000000, power = 10.0 }] }\n",
    )
    .unwrap();
    let escape = dir.path().join("escape.toml");
    std::fs::write(
        &escape,
        "scenario = { name = \"../../x\", phases = [{ from_iteration = 0, targets = 3, power = 10.0 }] }\n",
    )
    .unwrap();
    let shared = dir.path().join("shared.toml");
    std::fs::write(
        &shared,
        "[model.controller]\nshared_intensity = \"step_mean\"\n",
    )
    .unwrap();
    let asynchronous = dir.path().join("async.toml");
    std::fs::write(
        &asynchronous,
        "between_evaluations = \"respawn\"\n[pso]\nsynchrony = \"asynchronous\"\n",
    )
    .unwrap();
    let lost = dir.path().join("lost.toml");
    std::fs::write(&lost, "[robots]\nlost = 10\nlost_at_iteration = 20\n").unwrap();
    let all_lost = dir.path().join("all_lost.toml");
    std::fs::write(&all_lost, "[robots]\nlost = 50\n").unwrap();
    let long = dir.path().join("long.toml");
    std::fs::write(&long, "[param_ranges]\nstep_size_m = [0.1, 0.5, 1.0]\n").unwrap();
    let out = dir.path().join("x");
    let out = out.to_str().unwrap();
    for (args, needle) in [
        (
            vec!["adapt", "--neighbourhood", "best", "--out", out],
            "neighbourhood",
        ),
        (
            vec!["adapt", "--scenario", "windy", "--out", out],
            "scenario",
        ),
        (
            vec!["adapt", "--evaluation-s", "nan", "--out", out],
            "evaluation_s",
        ),
        (vec!["adapt", "--robots", "0", "--out", out], "robots"),
        (
            vec!["adapt", "--config", bad.to_str().unwrap(), "--out", out],
            "bad.toml",
        ),
        (
            vec!["adapt", "--config", "/no/such/file.toml", "--out", out],
            "/no/such/file.toml: cannot read",
        ),
        // Sizes are bounded before anything is allocated (issue #10).
        (
            vec!["adapt", "--robots", "18446744073709551615", "--out", out],
            "world.robots: must be between 1 and 10000, got 18446744073709551615",
        ),
        (
            vec!["adapt", "--iterations", "1000000000000", "--out", out],
            "iterations: must be between 1 and 100000",
        ),
        (
            vec!["adapt", "--evaluation-s", "1e12", "--out", out],
            "evaluation_s: must be between one control step (0.064 s) and 86400 s",
        ),
        (
            vec!["adapt", "--config", targets.to_str().unwrap(), "--out", out],
            "scenario.phases.targets: must be at most 10000, got 1000000000000",
        ),
        (
            vec!["adapt", "--config", long.to_str().unwrap(), "--out", out],
            "invalid length 3, expected a list of exactly 2 numbers",
        ),
        (
            vec!["adapt", "--config", escape.to_str().unwrap(), "--out", out],
            "scenario.name: \"../../x\": use letters, digits",
        ),
        (
            vec!["launch", "--config", shared.to_str().unwrap(), "--out", out],
            "model.controller.shared_intensity = step_mean runs in process only",
        ),
        (
            vec![
                "adapt",
                "--config",
                asynchronous.to_str().unwrap(),
                "--out",
                out,
            ],
            "between_evaluations: respawn needs an evaluation boundary all robots share",
        ),
        (
            vec!["launch", "--config", lost.to_str().unwrap(), "--out", out],
            "robots.lost and robots.slowed are in-process settings",
        ),
        (
            vec![
                "adapt",
                "--config",
                all_lost.to_str().unwrap(),
                "--out",
                out,
            ],
            "robots.lost: 50 lost and 0 slowed of 50 robots: at least one must survive",
        ),
        (
            vec![
                "launch",
                "--robots",
                "6",
                "--fail-robots",
                "7@iteration:1",
                "--out",
                out,
            ],
            "cannot kill 7 of 6 robots",
        ),
        (
            vec![
                "launch",
                "--iterations",
                "4",
                "--fail-robots",
                "2@iteration:1,restart@iteration:9",
                "--out",
                out,
            ],
            "iteration 9 is not in a run of 4 iterations",
        ),
        (
            vec!["reproduce", "--runs", "1000000000000", "--out", out],
            "runs must be between 1 and 100000",
        ),
        (
            vec!["reproduce", "--iterations", "1000000000000", "--out", out],
            "iterations: must be between 1 and 100000",
        ),
    ] {
        let o = swarm(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(
            o.status.code(),
            Some(if args[1] == "--neighbourhood" { 2 } else { 1 }),
            "{args:?}: {err}"
        );
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert!(!Path::new(out).exists(), "{args:?} left {out}");
    }
}

#[test]
fn config_prints_a_valid_default_toml() {
    let o = swarm(&["config"]);
    assert!(o.status.success());
    let text = String::from_utf8(o.stdout).unwrap();
    let c = launch_scripts::experiment::ExperimentConfig::from_toml(&text).unwrap();
    assert_eq!(c, launch_scripts::experiment::ExperimentConfig::default());
}

#[test]
fn reproduce_tiny_grid_end_to_end_with_shards_and_aggregate() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("grid");
    let out_s = out.to_str().unwrap();
    let common = [
        "reproduce",
        "--runs",
        "2",
        "--robots",
        "5",
        "--iterations",
        "3",
        "--evaluation-s",
        "4",
        "--reevaluations",
        "1",
        "--group-evaluations",
        "1",
        "--baseline-evaluations",
        "10",
        "--quiet",
        "--out",
        out_s,
    ];
    let mut first = common.to_vec();
    first.extend(["--shard", "1/2"]);
    let o = swarm(&first);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stdout).contains("swarm aggregate"));
    // Aggregating half a grid is refused unless asked for.
    let o = swarm(&["aggregate", "--out", out_s]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("missing"));
    let mut second = common.to_vec();
    second.extend(["--shard", "2/2"]);
    let o = swarm(&second);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stdout).contains("baselines of 2 scenarios"));
    let report = std::fs::read_to_string(out.join("REPORT.md")).unwrap();
    assert_eq!(
        report
            .matches("### Baselines: adaptation against fixed controllers")
            .count(),
        2,
        "{report}"
    );
    assert!(report.contains("Is adaptation better than the best fixed controller?"));
    for f in [
        "baselines.csv",
        "baselines/static/baselines.json",
        "baselines/non-static/landscape/landscape-spec.json",
        "REPORT.md",
        "curves.csv",
        "final.csv",
        "significance.csv",
        "runs.csv",
        "best_found.csv",
        "figures/fig2a-individual-static.png",
        "figures/fig2b-group-static.svg",
        "figures/fig3-final-vs-best-static.png",
        "figures/fig4a-individual-non-static.svg",
        "figures/fig4b-group-non-static.png",
    ] {
        assert!(out.join(f).exists(), "{f} missing");
    }
    // Re-running the complete grid finds nothing to do and the same options are required.
    let o = swarm(&common);
    assert!(o.status.success());
    assert!(String::from_utf8_lossy(&o.stdout).contains("0 runs completed now"));
    // ... and the stored baselines are reported again, not measured again.
    assert!(!String::from_utf8_lossy(&o.stdout).contains("baselines of"));
    assert_eq!(
        std::fs::read_to_string(out.join("REPORT.md")).unwrap(),
        report
    );
    let mut other = common.to_vec();
    other[2] = "3";
    let o = swarm(&other);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("different grid"));
    for bad in [
        vec!["reproduce", "--shard", "3/2"],
        vec!["reproduce", "--runs", "0", "--out", out_s],
        vec!["reproduce", "--scenarios", "windy"],
    ] {
        let o = swarm(&bad);
        assert!(!o.status.success(), "{bad:?}");
        assert!(!String::from_utf8_lossy(&o.stderr).contains("panicked"));
    }
}

#[test]
fn a_closed_stdout_pipe_is_not_a_panic() {
    use std::process::Stdio;
    let mut child = Command::new(env!("CARGO_BIN_EXE_swarm"))
        .args([
            "bench",
            "--evaluations",
            "1",
            "--robots",
            "5",
            "--no-baseline",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take()); // the reader goes away before anything is printed
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn evaluate_fixed_parameters_end_to_end() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("ev");
    let out_s = out.to_str().unwrap();
    let small = [
        "--robots",
        "6",
        "--evaluation-s",
        "8",
        "--evaluations",
        "3",
        "--quiet",
    ];
    let run = |extra: &[&str]| {
        let mut args = vec!["evaluate"];
        args.extend_from_slice(&small);
        args.extend_from_slice(extra);
        swarm(&args)
    };
    let o = run(&["--params", "0.5,1.0,1.57,1.57", "--out", out_s]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("individual fitness"), "{stdout}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["evaluations"], 3);
    let rows = std::fs::read_to_string(out.join("evaluations.csv")).unwrap();
    assert_eq!(rows.lines().count(), 4, "{rows}");
    let params = std::fs::read_to_string(out.join("params.csv")).unwrap();
    assert_eq!(params.lines().count(), 7, "{params}");

    // The per-robot file it wrote, read back, gives the same numbers.
    let again = dir.path().join("again");
    let o = run(&[
        "--params-file",
        out.join("params.csv").to_str().unwrap(),
        "--out",
        again.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(
        std::fs::read_to_string(again.join("evaluations.csv")).unwrap(),
        rows
    );

    // Clear errors: no parameters, a wrong count, a bad value, a short file.
    let err = |o: Output| {
        assert!(!o.status.success());
        let e = String::from_utf8_lossy(&o.stderr).to_string();
        assert!(!e.contains("panicked"), "{e}");
        e
    };
    let e = err(run(&["--out", out_s, "--force"]));
    assert!(e.contains("--params"), "{e}");
    let e = err(run(&[
        "--params",
        "0.5,1.0,1.57",
        "--out",
        out_s,
        "--force",
    ]));
    assert!(e.contains("4 parameters, got 3"), "{e}");
    let e = err(run(&[
        "--params",
        "0.5,nan,1.57,1.57",
        "--out",
        out_s,
        "--force",
    ]));
    assert!(e.contains("rl_range_m"), "{e}");
    let e = err(run(&["--params", "0,1,1,1", "--out", out_s, "--force"]));
    assert!(e.contains("step"), "{e}");
    let short = dir.path().join("short.csv");
    std::fs::write(
        &short,
        "step_size_m,rl_range_m,cw_limit_rad,ccw_limit_rad\n0.5,1,1,1\n",
    )
    .unwrap();
    let e = err(run(&[
        "--params-file",
        short.to_str().unwrap(),
        "--out",
        out_s,
        "--force",
    ]));
    assert!(e.contains("short.csv") && e.contains("1 rows"), "{e}");
    let e = err(swarm(&[
        "evaluate",
        "--params",
        "0.5,1,1,1",
        "--evaluations",
        "0",
        "--out",
        out_s,
        "--force",
    ]));
    assert!(e.contains("--evaluations must be between 1"), "{e}");
}

#[test]
fn landscape_tiny_end_to_end_threads_shards_and_resume() {
    let dir = tempfile::tempdir().unwrap();
    let tiny = [
        "--robots",
        "4",
        "--evaluation-s",
        "4",
        "--levels",
        "2",
        "--evaluations",
        "2",
        "--quiet",
    ];
    let run = |out: &Path, extra: &[&str]| {
        let mut args = vec!["landscape", "--out", out.to_str().unwrap()];
        args.extend_from_slice(&tiny);
        args.extend_from_slice(extra);
        let o = swarm(&args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8_lossy(&o.stdout).to_string()
    };
    let outputs = |out: &Path| {
        (
            std::fs::read_to_string(out.join("landscape.csv")).unwrap(),
            std::fs::read_to_string(out.join("landscape.json")).unwrap(),
        )
    };
    let one = dir.path().join("one");
    let stdout = run(&one, &["--threads", "1"]);
    assert!(stdout.contains("rank correlation"), "{stdout}");
    let reference = outputs(&one);
    assert_eq!(reference.0.lines().count(), 1 + 16);
    for f in [
        "landscape-individual-max.png",
        "landscape-individual-max.svg",
        "landscape-group-max.png",
        "landscape-group-max.svg",
    ] {
        assert!(
            one.join("figures").join(f).metadata().unwrap().len() > 0,
            "{f}"
        );
    }

    let two = dir.path().join("two");
    run(&two, &["--threads", "2"]);
    assert_eq!(outputs(&two), reference, "2 threads");

    let sharded = dir.path().join("sharded");
    let first = run(&sharded, &["--shard", "1/2"]);
    assert!(first.contains("not stored yet"), "{first}");
    assert!(!sharded.join("landscape.csv").exists());
    run(&sharded, &["--shard", "2/2"]);
    assert_eq!(outputs(&sharded), reference, "2 shards");

    // Interrupted: one chunk never written, another cut off mid-write. The rerun
    // evaluates exactly those again.
    std::fs::remove_file(one.join("points/chunk-0001.json")).unwrap();
    std::fs::write(one.join("points/chunk-0002.json"), b"{\"digest\": 1").unwrap();
    std::fs::remove_file(one.join("landscape.csv")).unwrap();
    let resumed = run(&one, &[]);
    assert!(resumed.starts_with("2 chunks"), "{resumed}");
    assert!(resumed.contains("2 were already stored"), "{resumed}");
    assert_eq!(outputs(&one), reference, "resumed");

    // Another landscape in the same directory is refused; bounds are clear errors.
    let o = swarm(&[
        "landscape",
        "--out",
        one.to_str().unwrap(),
        "--levels",
        "3",
        "--quiet",
    ]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("different landscape"));
    let o = swarm(&[
        "landscape",
        "--out",
        one.to_str().unwrap(),
        "--levels",
        "100",
    ]);
    let e = String::from_utf8_lossy(&o.stderr).to_string();
    assert!(
        !o.status.success() && e.contains("levels must be between"),
        "{e}"
    );
}

#[test]
fn sensitivity_tiny_end_to_end_threads_shards_and_resume() {
    let dir = tempfile::tempdir().unwrap();
    let tiny = [
        "--robots",
        "4",
        "--evaluation-s",
        "4",
        "--iterations",
        "6",
        "--runs",
        "2",
        "--factors",
        "turn,found_radius",
        "--quiet",
    ];
    let run = |out: &Path, extra: &[&str]| {
        let mut args = vec!["sensitivity", "--out", out.to_str().unwrap()];
        args.extend_from_slice(&tiny);
        args.extend_from_slice(extra);
        let o = swarm(&args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8_lossy(&o.stdout).to_string()
    };
    let outputs = |out: &Path| {
        (
            std::fs::read_to_string(out.join("sensitivity.csv")).unwrap(),
            std::fs::read_to_string(out.join("SENSITIVITY.md")).unwrap(),
            std::fs::read_to_string(out.join("curves.csv")).unwrap(),
            std::fs::read_to_string(out.join("pairs.csv")).unwrap(),
        )
    };
    let one = dir.path().join("one");
    let stdout = run(&one, &["--threads", "1"]);
    assert!(stdout.contains("4 levels: sensitivity.csv"), "{stdout}");
    let reference = outputs(&one);
    // The study's spec and every cell's grid say which code made them.
    let tool = |p: &Path| -> serde_json::Value {
        serde_json::from_str::<serde_json::Value>(&std::fs::read_to_string(p).unwrap()).unwrap()
            ["tool"]
            .clone()
    };
    let spec_tool = tool(&one.join("sensitivity-spec.json"));
    assert_eq!(spec_tool["name"], "swarm", "{spec_tool}");
    assert_eq!(tool(&one.join("cells/turn=overshoot/grid.json")), spec_tool);
    // default + turn=overshoot + found_radius half and double, two neighbourhoods each.
    assert_eq!(reference.0.lines().count(), 1 + 4 * 2, "{}", reference.0);
    assert!(
        reference.1.contains("| turn | overshoot | ibest |"),
        "{}",
        reference.1
    );
    // 4 cells × 2 neighbourhoods × 6 iterations of curves; 3 cells against the default.
    assert_eq!(
        reference.2.lines().count(),
        1 + 4 * 2 * 6,
        "{}",
        reference.2
    );
    assert_eq!(reference.3.lines().count(), 1 + 3 * 2, "{}", reference.3);
    assert!(
        reference.3.contains("overshoot,default,ibest,2,"),
        "{}",
        reference.3
    );
    for f in [
        "tornado-group-change.png",
        "tornado-group-change.svg",
        "curves-group-ibest.png",
        "curves-group-gbest.svg",
    ] {
        assert!(one.join("figures").join(f).metadata().unwrap().len() > 0);
    }
    // The tornado chart names its bars by factor and level (no key needed).
    let svg = std::fs::read_to_string(one.join("figures/tornado-group-change.svg")).unwrap();
    for label in [
        "turn: overshoot",
        "found_radius: half",
        "found_radius: double",
    ] {
        assert!(svg.contains(label), "{label} not in the tornado chart");
    }
    let two = dir.path().join("two");
    run(&two, &["--threads", "2"]);
    assert_eq!(outputs(&two), reference, "2 threads");
    let sharded = dir.path().join("sharded");
    let first = run(&sharded, &["--shard", "1/2"]);
    assert!(first.contains("not stored yet"), "{first}");
    run(&sharded, &["--shard", "2/2"]);
    assert_eq!(outputs(&sharded), reference, "2 shards");
    // Interrupted: a run never stored and one cut off mid-write are run again.
    let runs = one.join("cells/turn=overshoot/runs/static-ibest");
    std::fs::remove_file(runs.join("run-0000.json")).unwrap();
    std::fs::write(runs.join("run-0001.json"), b"{\"scenario\":").unwrap();
    let resumed = run(&one, &[]);
    assert!(resumed.starts_with("2 runs of 4 levels"), "{resumed}");
    assert_eq!(outputs(&one), reference, "resumed");
    // Redrawn from the table alone: the same effects as the figure draws.
    let replot = swarm(&["sensitivity", "--replot", "--out", one.to_str().unwrap()]);
    assert!(
        replot.status.success(),
        "{}",
        String::from_utf8_lossy(&replot.stderr)
    );
    let md = std::fs::read_to_string(one.join("SENSITIVITY.md")).unwrap();
    let key = |m: &str| m[m.find("Effects drawn in").unwrap()..].to_string();
    assert_eq!(key(&md), key(&reference.1));
    // Unknown factors are refused by name.
    let o = swarm(&[
        "sensitivity",
        "--factors",
        "colour",
        "--out",
        one.to_str().unwrap(),
    ]);
    let e = String::from_utf8_lossy(&o.stderr).to_string();
    assert!(!o.status.success() && e.contains("colour"), "{e}");
}

/// `swarm adapt` stopped by SIGINT finishes the iteration in progress, says so in
/// summary.json and exits with 130; the iterations done are complete rows.
#[test]
fn adapt_stopped_by_a_signal_says_so() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let child = Command::new(env!("CARGO_BIN_EXE_swarm"))
        .args([
            "adapt",
            "--robots",
            "8",
            "--iterations",
            "100000",
            "--evaluation-s",
            "2",
        ])
        .args(["--quiet", "--out", out.to_str().unwrap()])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let csv = out.join("iterations.csv");
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(60);
    while std::fs::read_to_string(&csv).map_or(true, |t| t.lines().count() < 3) {
        assert!(std::time::Instant::now() < deadline, "no iteration written");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let kill = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let o = child.wait_with_output().unwrap();
    assert_eq!(
        o.status.code(),
        Some(130),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let done = summary["completed_iterations"].as_u64().unwrap();
    let error = summary["error"].as_str().unwrap();
    assert!(
        error.contains(&format!(
            "interrupted by a signal after {done} of 100000 iterations"
        )),
        "{error}"
    );
    assert_eq!(summary["complete"], false);
    let rows = std::fs::read_to_string(&csv).unwrap().lines().count() as u64;
    assert_eq!(rows, done + 1, "header + one row per completed iteration");
}

/// With stderr not a terminal (a batch job's log), `swarm reproduce` writes plain progress
/// lines instead of a bar: at the start, every 30 s, and at the end (issue #10).
#[test]
fn reproduce_logs_plain_progress_lines_when_stderr_is_not_a_terminal() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("grid");
    let o = swarm(&[
        "reproduce",
        "--runs",
        "2",
        "--robots",
        "4",
        "--iterations",
        "2",
        "--evaluation-s",
        "4",
        "--scenarios",
        "static",
        "--neighbourhoods",
        "ibest",
        "--no-baselines",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let err = String::from_utf8_lossy(&o.stderr);
    let lines: Vec<&str> = err
        .lines()
        .filter(|l| l.starts_with("progress: "))
        .collect();
    assert_eq!(lines.len(), 2, "{err}");
    assert!(
        lines[0].starts_with("progress: 0/2 runs done and stored, 0/"),
        "{err}"
    );
    assert!(
        lines[1].starts_with("progress: 2/2 runs done and stored"),
        "{err}"
    );
    assert!(lines[1].contains("evaluations/s, ETA 0:00:00"), "{err}");
    assert!(!err.contains('\r'), "no bar drawn: {err:?}");
}

/// `swarm render` replays a small run and writes a GIF and its PNG frames: frames of the
/// chosen evaluation (10 s, 156 steps, every 8th: 20 frames), decoded back; bad flags are
/// clear errors that name the flag.
#[test]
fn render_writes_a_gif_and_png_frames_and_refuses_bad_flags() {
    let dir = tempfile::tempdir().unwrap();
    let gif = dir.path().join("eval.gif");
    let frames = dir.path().join("frames");
    let run = [
        "--robots",
        "12",
        "--iterations",
        "2",
        "--evaluation-s",
        "10",
        "--seed",
        "3",
    ];
    let mut args = vec![
        "render",
        "--iteration",
        "1",
        "--evaluation",
        "1",
        "--size",
        "260",
    ];
    args.extend_from_slice(&run);
    let mut with_out = args.clone();
    with_out.extend_from_slice(&[
        "--quiet",
        "--out",
        gif.to_str().unwrap(),
        "--frames-dir",
        frames.to_str().unwrap(),
    ]);
    let o = swarm(&with_out);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(stdout.contains("20 frames"), "{stdout}");
    let mut options = gif::DecodeOptions::new();
    options.set_color_output(gif::ColorOutput::RGBA);
    let mut decoder = options
        .read_info(std::fs::File::open(&gif).unwrap())
        .unwrap();
    let size = (u32::from(decoder.width()), u32::from(decoder.height()));
    assert_eq!(size.0, 260);
    let mut count = 0;
    while decoder.read_next_frame().unwrap().is_some() {
        count += 1;
    }
    assert_eq!(count, 20);
    let mut pngs: Vec<_> = std::fs::read_dir(&frames)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    pngs.sort();
    assert_eq!(pngs.len(), 20);
    assert!(pngs[0].ends_with("frame-00000.png"));
    assert_png(&pngs[19], size);
    // The same again is refused without --force, and identical with it.
    let before = std::fs::read(&gif).unwrap();
    let o = swarm(&with_out);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("--force"));
    with_out.push("--force");
    assert!(swarm(&with_out).status.success());
    assert_eq!(std::fs::read(&gif).unwrap(), before, "same seed, same GIF");

    let out = dir.path().join("bad.gif");
    let out = out.to_str().unwrap();
    for (extra, needle) in [
        (vec!["--fps", "0", "--out", out], "--fps"),
        (vec!["--size", "50", "--out", out], "--size"),
        (vec!["--every-steps", "0", "--out", out], "--every-steps"),
        (vec!["--trail-s", "NaN", "--out", out], "--trail-s"),
        (
            vec!["--iteration", "2", "--out", out],
            "--iteration 2 is beyond the run",
        ),
        (vec!["--evaluation", "2", "--out", out], "--evaluation"),
        (vec!["--out", "x.png"], "--out must name a .gif file"),
        (vec![], "nothing to write"),
        (
            vec!["--size", "2000", "--every-steps", "1", "--out", out],
            "more than the",
        ),
    ] {
        let mut a = vec!["render"];
        // The run's flags, but not --iteration/--evaluation twice.
        a.extend_from_slice(&run);
        a.extend_from_slice(&extra);
        let o = swarm(&a);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{a:?}");
        assert!(err.contains(needle), "{a:?}: {err}");
        assert!(!err.contains("panicked"), "{a:?}: {err}");
        assert!(!Path::new(out).exists(), "{a:?} wrote {out}");
    }
    let o = swarm(&["render", "--bag", "/no/such/bag", "--out", out]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("/no/such/bag"), "{err}");
    let o = swarm(&[
        "render",
        "--bag",
        "/no/such/bag",
        "--seed",
        "3",
        "--out",
        out,
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("--seed") && err.contains("--bag"), "{err}");
}

/// A flag a command would ignore is refused, naming it, before anything is written (issue
/// 18): not offered at all where the command never uses it (clap's "unexpected argument",
/// exit 2), refused beside the flag that makes it pointless, or refused by the command's
/// own check (exit 1). A `--set` of a key the command sets itself is refused the same way.
#[test]
fn flags_a_command_would_ignore_are_refused_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x");
    let out = out.to_str().unwrap();
    let params = "0.5,1.0,1.57,1.57";
    for (args, code, needles) in [
        // Runs whose seeds and neighbourhoods the study sets itself.
        (
            vec!["sensitivity", "--neighbourhood", "lbest", "--out", out],
            2,
            vec!["unexpected argument '--neighbourhood'"],
        ),
        (
            vec!["sensitivity", "--seed", "99", "--out", out],
            2,
            vec!["unexpected argument '--seed'"],
        ),
        (
            vec!["sensitivity", "--set", "seed=99", "--out", out],
            1,
            vec!["--set seed=99", "--master-seed"],
        ),
        (
            vec!["sensitivity", "--set", "neighbourhood=lbest", "--out", out],
            1,
            vec!["--set neighbourhood=lbest", "--neighbourhoods"],
        ),
        (
            vec!["sensitivity", "--replot", "--runs", "3", "--out", out],
            2,
            vec!["cannot be used with", "--replot", "--runs"],
        ),
        (
            vec![
                "sensitivity",
                "--replot",
                "--set",
                "pso.inertia=0.5",
                "--out",
                out,
            ],
            2,
            vec!["cannot be used with", "--replot", "--set"],
        ),
        (
            vec!["sensitivity", "--list-factors", "--robots", "4"],
            2,
            vec!["cannot be used with", "--list-factors"],
        ),
        (
            vec!["reproduce", "--neighbourhood", "gbest", "--out", out],
            2,
            vec!["unexpected argument '--neighbourhood'"],
        ),
        (
            vec!["reproduce", "--set", "neighbourhood=gbest", "--out", out],
            1,
            vec!["--set neighbourhood=gbest", "--neighbourhoods"],
        ),
        (
            vec!["reproduce", "--set", "scenario.name=x", "--out", out],
            1,
            vec!["--set scenario.name=x", "--scenarios"],
        ),
        (
            vec!["reproduce", "--set", "seed=4", "--out", out],
            1,
            vec!["--set seed=4", "master seed"],
        ),
        (
            vec![
                "reproduce",
                "--no-aggregate",
                "--final-window",
                "3",
                "--out",
                out,
            ],
            2,
            vec!["cannot be used with", "--no-aggregate", "--final-window"],
        ),
        (
            vec!["aggregate", "--no-baselines", "--quiet", "--out", out],
            2,
            vec!["cannot be used with", "--quiet", "--no-baselines"],
        ),
        // Fixed parameters: no PSO, so no iterations and no neighbourhood.
        (
            vec![
                "evaluate",
                "--iterations",
                "77",
                "--params",
                params,
                "--out",
                out,
            ],
            2,
            vec!["unexpected argument '--iterations'"],
        ),
        (
            vec![
                "evaluate",
                "--neighbourhood",
                "gbest",
                "--params",
                params,
                "--out",
                out,
            ],
            2,
            vec!["unexpected argument '--neighbourhood'"],
        ),
        (
            vec![
                "evaluate",
                "--set",
                "iterations=77",
                "--params",
                params,
                "--out",
                out,
            ],
            1,
            vec!["--set iterations=77", "does not use"],
        ),
        (
            vec!["landscape", "--iterations", "3", "--out", out],
            2,
            vec!["unexpected argument '--iterations'"],
        ),
        (
            vec!["landscape", "--set", "neighbourhood=gbest", "--out", out],
            1,
            vec!["--set neighbourhood=gbest", "does not use"],
        ),
        // What only matters with another flag.
        (
            vec!["launch", "--split-s", "5", "--out", out],
            2,
            vec!["--record <DIR>"],
        ),
        (
            vec!["launch", "--compression", "zstd", "--out", out],
            2,
            vec!["--record <DIR>"],
        ),
        (
            vec!["launch", "--no-pinning", "--out", out],
            1,
            vec!["--no-pinning applies to --processes per-robot only"],
        ),
        (
            vec![
                "launch",
                "--processes",
                "per-robot",
                "--robots",
                "120",
                "--out",
                out,
            ],
            1,
            vec!["at most 119 robots", "got 120 robots", "--processes one"],
        ),
        (
            vec!["replay", out, "--start-timeout-s", "5"],
            1,
            vec!["--start-timeout-s bounds the wait of --wait-for-readers"],
        ),
        (
            vec!["render", "--bag", out, "--set", "seed=1", "--out", "x.gif"],
            2,
            vec!["cannot be used with", "--bag", "--set"],
        ),
    ] {
        let o = swarm(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(code), "{args:?}: {err}");
        for n in needles {
            assert!(err.contains(n), "{args:?}: {n:?} not in {err}");
        }
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert!(!Path::new(out).exists(), "{args:?} left {out}");
    }
    // Alone, --list-factors still lists (the options with defaults do not count).
    let o = swarm(&["sensitivity", "--list-factors"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stdout).contains("found_radius"));
}

/// A negative number is a value, refused by the option's own check (not "unexpected
/// argument '-5'"); a ring wider than the swarm is refused, from a flag or from the file.
#[test]
fn negative_numbers_and_rings_wider_than_the_swarm_are_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x");
    let out = out.to_str().unwrap();
    let ring = dir.path().join("ring.toml");
    std::fs::write(&ring, "neighbourhood = \"ring:100\"\n[world]\nrobots = 5\n").unwrap();
    for (args, code, needle) in [
        (
            vec!["adapt", "--evaluation-s", "-5", "--out", out],
            1,
            "evaluation_s: must be between one control step (0.064 s) and 86400 s, got -5",
        ),
        (
            vec!["adapt", "--robots", "-5", "--out", out],
            2,
            "invalid value '-5' for '--robots <ROBOTS>'",
        ),
        (
            vec!["adapt", "--seed", "-1", "--out", out],
            2,
            "invalid value '-1' for '--seed <SEED>'",
        ),
        (
            vec!["launch", "--neighbour-timeout-s", "-1", "--out", out],
            1,
            "--neighbour-timeout-s",
        ),
        (
            vec!["launch", "--start-after-s", "-2", "--out", out],
            1,
            "--start-after-s must be from 0 to 3600 s, got -2",
        ),
        (
            vec!["render", "--trail-s", "-1", "--out", "x.gif"],
            1,
            "--trail-s",
        ),
        (
            vec!["evaluate", "--params", "-0.5,1,1,1", "--out", out],
            1,
            "step",
        ),
        (
            vec!["replay", out, "--rate", "-1"],
            1,
            "--rate must be more than 0",
        ),
        (
            vec!["record", "--out", out, "--duration-s", "-3"],
            1,
            "--duration-s must be more than 0 s",
        ),
        (
            vec![
                "adapt",
                "--robots",
                "5",
                "--neighbourhood",
                "ring:100",
                "--out",
                out,
            ],
            1,
            "neighbourhood: ring:100 has 201 members but the swarm has 5 robots",
        ),
        (
            vec!["adapt", "--config", ring.to_str().unwrap(), "--out", out],
            1,
            "ring.toml: neighbourhood: ring:100 has 201 members",
        ),
        (
            vec![
                "reproduce",
                "--robots",
                "5",
                "--neighbourhoods",
                "ibest,ring:3",
                "--out",
                out,
            ],
            1,
            "neighbourhood: ring:3 has 7 members but the swarm has 5 robots",
        ),
    ] {
        let o = swarm(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(code), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {needle:?} not in {err}");
        assert!(!err.contains("unexpected argument"), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert!(!Path::new(out).exists(), "{args:?} left {out}");
    }
}

/// `--set KEY=VALUE` is the file's key from the command line: the same run as a file that
/// says it, applied after --config and before the dedicated flags; unknown keys and wrong
/// types are errors naming the --set.
#[test]
fn set_overrides_any_key_as_the_file_would() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("e.toml");
    std::fs::write(
        &file,
        "seed = 3\n[pso]\ninertia = 0.5\n[world.emission]\nnoise_sigma = 4.0\n",
    )
    .unwrap();
    let by_file = small_run(
        &dir.path().join("file"),
        "3",
        &["--config", file.to_str().unwrap()],
    );
    let by_set = small_run(
        &dir.path().join("set"),
        "3",
        &[
            "--set",
            "pso.inertia=0.5",
            "--set",
            "world.emission.noise_sigma=4.0",
            // The dedicated flag --robots 12 of small_run comes after: it wins.
            "--set",
            "world.robots=20",
        ],
    );
    assert_eq!(by_set, by_file);
    let summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("set/summary.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(summary["config"]["pso"]["inertia"], 0.5);
    assert_eq!(summary["config"]["world"]["robots"], 12);
    // On top of a file, and names as bare words.
    let o = swarm(&[
        "evaluate",
        "--config",
        file.to_str().unwrap(),
        "--set",
        "between_evaluations=respawn",
        "--robots",
        "5",
        "--evaluation-s",
        "4",
        "--evaluations",
        "1",
        "--params",
        "0.5,1.0,1.57,1.57",
        "--quiet",
        "--out",
        dir.path().join("ev").to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("ev/summary.json")).unwrap())
            .unwrap();
    assert_eq!(summary["config"]["between_evaluations"], "respawn");
    assert_eq!(summary["config"]["seed"], 3);
    assert_eq!(summary["config"]["pso"]["inertia"], 0.5);

    let out = dir.path().join("x");
    let out = out.to_str().unwrap();
    for (args, code, needle) in [
        (
            vec!["adapt", "--set", "pso.inertai=0.5", "--out", out],
            1,
            "--set pso.inertai=0.5: unknown field `inertai`",
        ),
        (
            vec!["launch", "--set", "world.robotz=3", "--out", out],
            1,
            "--set world.robotz=3: unknown field `robotz`",
        ),
        (
            vec!["reproduce", "--set", "iteratons=3", "--out", out],
            1,
            "--set iteratons=3: unknown field `iteratons`",
        ),
        (
            vec!["sensitivity", "--set", "world.robots=many", "--out", out],
            1,
            "--set world.robots=many",
        ),
        (
            vec!["landscape", "--set", "world.robots=0", "--out", out],
            1,
            "world.robots: must be between 1 and 10000, got 0",
        ),
        (
            vec!["render", "--set", "pso=1", "--out", "x.gif"],
            1,
            "--set pso=1",
        ),
        (
            vec!["adapt", "--set", "pso.inertia", "--out", out],
            2,
            "expected KEY=VALUE",
        ),
        (
            vec!["adapt", "--set", "pso.inertia=[0.5,", "--out", out],
            2,
            "is not a TOML value",
        ),
    ] {
        let o = swarm(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(code), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {needle:?} not in {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert!(!Path::new(out).exists(), "{args:?} left {out}");
    }
}

/// The record of the code, `tool`, in every output that records a configuration; the
/// config.toml with its record stays a configuration `--config` reads.
#[test]
fn outputs_say_which_code_made_them() {
    let dir = tempfile::tempdir().unwrap();
    let json = |p: &Path| -> serde_json::Value {
        serde_json::from_str(
            &std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display())),
        )
        .unwrap()
    };
    let run = dir.path().join("run");
    small_run(&run, "5", &[]);
    let tool = json(&run.join("summary.json"))["tool"].clone();
    assert_eq!(tool["name"], "swarm");
    assert_eq!(tool["version"], env!("CARGO_PKG_VERSION"));
    let commit = tool["commit"].as_str().unwrap();
    assert!(
        commit == "unknown"
            || (commit.len() == 40 && commit.bytes().all(|b| b.is_ascii_hexdigit())),
        "{commit}"
    );
    assert!(
        tool["modified"].is_boolean() || tool["modified"].is_null(),
        "{tool}"
    );
    let config = std::fs::read_to_string(run.join("config.toml")).unwrap();
    let first = config.lines().next().unwrap();
    assert!(
        first.starts_with("# tool = { name = \"swarm\"") && first.contains(commit),
        "{first}"
    );
    // The version and commit as `swarm --version` says them.
    let o = swarm(&["--version"]);
    assert!(
        String::from_utf8_lossy(&o.stdout).contains(&format!("(commit {commit}")),
        "{}",
        String::from_utf8_lossy(&o.stdout)
    );

    let ev = dir.path().join("ev");
    let o = swarm(&[
        "evaluate",
        "--robots",
        "4",
        "--evaluation-s",
        "4",
        "--evaluations",
        "1",
        "--params",
        "0.5,1.0,1.57,1.57",
        "--quiet",
        "--out",
        ev.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(json(&ev.join("summary.json"))["tool"], tool);
    assert!(
        std::fs::read_to_string(ev.join("config.toml"))
            .unwrap()
            .starts_with(first)
    );

    let grid = dir.path().join("grid");
    let o = swarm(&[
        "reproduce",
        "--runs",
        "1",
        "--robots",
        "4",
        "--iterations",
        "1",
        "--evaluation-s",
        "4",
        "--scenarios",
        "static",
        "--neighbourhoods",
        "gbest",
        "--no-aggregate",
        "--quiet",
        "--out",
        grid.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let g = json(&grid.join("grid.json"));
    assert_eq!(g["tool"], tool);
    assert_eq!(g["runs"], 1);

    let land = dir.path().join("land");
    let o = swarm(&[
        "landscape",
        "--robots",
        "4",
        "--evaluation-s",
        "4",
        "--levels",
        "2",
        "--evaluations",
        "1",
        "--quiet",
        "--out",
        land.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(json(&land.join("landscape-spec.json"))["tool"], tool);
    assert_eq!(json(&land.join("landscape.json"))["tool"], tool);
}

/// The Lévy walk end to end: `swarm adapt` names its parameters in `iterations.csv` and
/// `summary.json`, `swarm evaluate` takes its two parameters and writes them under their
/// names; a missing parameter, one it cannot run and an unknown strategy are errors naming
/// them (every strategy over DDS: `launch_dds.rs`).
#[test]
fn a_strategy_with_other_parameters_runs_end_to_end() {
    let dir = tempfile::tempdir().unwrap();
    let levy = ["--set", "model.controller.strategy=levy"];
    let csv = small_run(&dir.path().join("adapt"), "5", &levy);
    let header = csv.lines().next().unwrap();
    assert!(
        header.contains(",best_particle,exponent_mean,scale_m_mean,rejected_samples,"),
        "{header}"
    );
    assert_eq!(csv.lines().count(), 4, "{csv}");
    let summary = std::fs::read_to_string(dir.path().join("adapt/summary.json")).unwrap();
    assert!(
        summary.contains("\"exponent\"") && summary.contains("\"scale_m\""),
        "{summary}"
    );
    // The run's config.toml repeats it.
    let again = small_run(
        &dir.path().join("again"),
        "5",
        &[
            "--config",
            dir.path().join("adapt/config.toml").to_str().unwrap(),
        ],
    );
    assert_eq!(again, csv);

    let out = dir.path().join("eval");
    let evaluate = |extra: &[&str]| {
        let mut args = vec![
            "evaluate",
            "--robots",
            "6",
            "--evaluation-s",
            "10",
            "--evaluations",
            "2",
            "--quiet",
            "--force",
            "--out",
            out.to_str().unwrap(),
        ];
        args.extend_from_slice(&levy);
        args.extend_from_slice(extra);
        swarm(&args)
    };
    let o = evaluate(&["--params", "2.0,0.3"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let params = std::fs::read_to_string(out.join("params.csv")).unwrap();
    assert!(
        params.starts_with("exponent,scale_m\n2.0,0.3\n"),
        "{params}"
    );
    let err = |o: Output| {
        assert!(!o.status.success());
        let e = String::from_utf8_lossy(&o.stderr).into_owned();
        assert!(!e.contains("panicked"), "{e}");
        e
    };
    let e = err(evaluate(&["--params", "2.0"]));
    assert!(
        e.contains("levy") && e.contains("exponent,scale_m") && e.contains("got 1"),
        "{e}"
    );
    let e = err(evaluate(&["--params", "0.5,0.3"]));
    assert!(e.contains("exponent") && e.contains("0.5"), "{e}");
    let e = err(swarm(&[
        "adapt",
        "--set",
        "model.controller.strategy=spiral",
        "--out",
        dir.path().join("spiral").to_str().unwrap(),
    ]));
    assert!(e.contains("spiral") && e.contains("chemotaxis"), "{e}");
}
