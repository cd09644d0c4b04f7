//! `swarm launch` over DDS: the science check (the DDS run against the in-process run) and
//! rclpy echoing the adapters' neighbourhood topic. Starts DDS participants: run inside
//! `tools/netns-run` (as `tools/test` does).

use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};
use std::time::Duration;

use serde_json::Value;
use test_support::launch_run::{children_of, report, rows, swarm};
use test_support::ros_env::{require_private_netns, script, venv};

/// The `swarm` binary the helpers of `test_support::launch_run` run.
const SWARM: &str = env!("CARGO_BIN_EXE_swarm");

/// Welch's t-test from means and standard errors (two-sided p), for the fallback below.
fn welch_p(m1: f64, se1: f64, m2: f64, se2: f64, n: f64) -> f64 {
    use statrs::distribution::{ContinuousCDF, StudentsT};
    let s = (se1 * se1 + se2 * se2).sqrt();
    if s == 0.0 {
        return if m1 == m2 { 1.0 } else { 0.0 };
    }
    let t = (m1 - m2) / s;
    let df = s.powi(4) / (se1.powi(4) / (n - 1.0) + se2.powi(4) / (n - 1.0));
    let dist = StudentsT::new(0.0, 1.0, df).expect("t distribution");
    2.0 * (1.0 - dist.cdf(t.abs()))
}

/// The science check. Same configuration (8 robots, lbest so that particles move on their
/// neighbours' messages, 3 iterations of two 8-s evaluations), same seed: the DDS run
/// (simulator, 8 search and 8 adapter nodes in one participant, lockstep) and the
/// in-process run. The test: when no lockstep step timed out and no search node answered
/// without its parameters (launch.json), every value of iterations.csv must be *equal*
/// (the nodes run the same code on the same numbers in the same order; equality is
/// stricter than any statistical test). If the machine was too slow for that, the runs
/// legitimately differ and each iteration's mean fitness (both evaluations) must pass
/// Welch's t-test at p > 0.001 instead.
#[test]
fn a_dds_run_equals_the_in_process_run() {
    require_private_netns();
    let tmp = tempfile::tempdir().unwrap();
    let (dds, local) = (tmp.path().join("dds"), tmp.path().join("local"));
    let common = [
        "--robots",
        "8",
        "--iterations",
        "3",
        "--evaluation-s",
        "8",
        "--neighbourhood",
        "lbest",
        "--seed",
        "7",
        "--quiet",
    ];
    let mut a = vec!["launch", "--out", dds.to_str().unwrap()];
    a.extend_from_slice(&common);
    let launched = swarm(SWARM, &a, 32);
    // The summary line names the layout as it is typed.
    let line = String::from_utf8_lossy(&launched.stdout);
    assert!(line.contains("(17 nodes, --processes one)"), "{line}");
    let mut b = vec!["adapt", "--out", local.to_str().unwrap()];
    b.extend_from_slice(&common);
    swarm(SWARM, &b, 32);
    let (rd, rl) = (rows(&dds), rows(&local));
    assert_eq!(rd.len(), 3, "DDS rows");
    assert_eq!(rl.len(), 3, "in-process rows");
    let r = report(&dds);
    assert_eq!(r["completed_iterations"], 3);
    // launch.json and both summaries say which code ran: the same binary.
    let summary_tool = |dir: &std::path::Path| -> Value {
        serde_json::from_str::<Value>(&std::fs::read_to_string(dir.join("summary.json")).unwrap())
            .unwrap()["tool"]
            .clone()
    };
    assert_eq!(r["tool"]["name"], "swarm", "{}", r["tool"]);
    assert_eq!(summary_tool(&dds), r["tool"]);
    assert_eq!(summary_tool(&local), r["tool"]);
    // Both commands draw the run's fitness beside iterations.csv.
    for dir in [&dds, &local] {
        let png = std::fs::File::open(dir.join("fitness.png")).expect("fitness.png");
        let info = png::Decoder::new(std::io::BufReader::new(png))
            .read_info()
            .expect("fitness.png is a PNG")
            .info()
            .clone();
        assert_eq!((info.width, info.height), (1000, 650));
        assert!(dir.join("fitness.svg").is_file());
    }
    same_science(&r, &rd, &rl);
}

/// The DDS rows `rd` equal the in-process rows `rl`, value for value, when the launch
/// (`report`, its launch.json) ran clean; otherwise each iteration's mean fitness (both
/// evaluations) passes Welch's t-test at p > 0.001.
fn same_science(report: &Value, rd: &[csv::StringRecord], rl: &[csv::StringRecord]) {
    let sim = &report["simulator"];
    let nodes = &report["nodes_total"];
    let clean = sim["timed_out_steps"] == 0
        && nodes["released_on_timeout"] == 0
        && nodes["short_evaluations"] == 0;
    if clean {
        assert_eq!(rd, rl, "DDS and in-process iterations.csv differ");
        assert_eq!(nodes["incomplete_moves"], 0);
    } else {
        eprintln!("lockstep fell back to timeouts ({sim}); comparing statistically");
        let col = |row: &csv::StringRecord, i: usize| row[i].parse::<f64>().unwrap();
        for (d, l) in rd.iter().zip(rl) {
            for (m, s) in [(5, 6), (8, 9)] {
                let p = welch_p(col(d, m), col(d, s), col(l, m), col(l, s), 8.0);
                assert!(p > 0.001, "iteration {}: p = {p}\n{d:?}\n{l:?}", &d[0]);
            }
        }
    }
}

/// Every other strategy over DDS (search nodes built by the same registry, parameters in
/// `search_parameters.values`, the adapters' particles of the strategy's dimension: 1 for
/// the random walk and the sweep, 2 for the Lévy walk, 5 for the PSO-inspired search,
/// whose robots hear their neighbours' best places in `relative_localisation`) gives the
/// in-process run's iterations.csv for the same seed, as the chemotaxis does above.
#[test]
fn every_strategy_runs_over_dds_as_in_process() {
    require_private_netns();
    let tmp = tempfile::tempdir().unwrap();
    for strategy in ["random_walk", "levy", "sweep", "pso_motion"] {
        let (dds, local) = (
            tmp.path().join(format!("{strategy}-dds")),
            tmp.path().join(format!("{strategy}-local")),
        );
        let set = format!("model.controller.strategy={strategy}");
        let common = [
            "--robots",
            "6",
            "--iterations",
            "3",
            "--evaluation-s",
            "8",
            "--neighbourhood",
            "lbest",
            "--seed",
            "5",
            "--set",
            set.as_str(),
            "--quiet",
        ];
        let mut a = vec!["launch", "--out", dds.to_str().unwrap()];
        a.extend_from_slice(&common);
        swarm(SWARM, &a, 35);
        let mut b = vec!["adapt", "--out", local.to_str().unwrap()];
        b.extend_from_slice(&common);
        swarm(SWARM, &b, 35);
        let (rd, rl) = (rows(&dds), rows(&local));
        assert_eq!((rd.len(), rl.len()), (3, 3), "{strategy}: rows");
        let r = report(&dds);
        assert_eq!(r["completed_iterations"], 3, "{strategy}");
        // The particles have the strategy's dimension: the header names its parameters.
        let header = std::fs::read_to_string(dds.join("iterations.csv")).unwrap();
        let header = header.lines().next().unwrap().to_string();
        let expected = match strategy {
            "levy" => "exponent_mean,scale_m_mean",
            "sweep" => "lane_spacing_m_mean",
            "pso_motion" => {
                "inertia_mean,own_weight_mean,neighbour_weight_mean,range_m_mean,max_leg_m_mean"
            }
            _ => "step_size_m_mean",
        };
        assert!(header.contains(expected), "{strategy}: {header}");
        assert!(!header.contains("rl_range_m"), "{strategy}: {header}");
        same_science(&r, &rd, &rl);
        println!(
            "{strategy}: DDS and in-process iterations.csv agree ({})",
            rd.len()
        );
    }
}

/// rclpy (colcon-built epuck_interfaces) echoes /swarm/particle_states, an adapter's
/// search_parameters and a search node's observation during a launch, and what it sees
/// is what the launcher recorded.
#[test]
fn rclpy_echoes_the_particle_states_of_a_launch() {
    require_private_netns();
    let domain = 33;
    let (robots, iterations) = (4usize, 2usize);
    let venv = venv();
    let mut echo = Command::new(venv.join("bin/ros-env"))
        .arg(venv.join("bin/python"))
        .arg(script("particle_echo.py"))
        .args([
            "--states",
            &(robots * iterations).to_string(),
            "--timeout",
            "120",
        ])
        .env("ROS_DOMAIN_ID", domain.to_string())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start particle_echo.py");
    let mut lines = BufReader::new(echo.stdout.take().unwrap()).lines();
    let first = lines.next().and_then(Result::ok).unwrap_or_default();
    assert_eq!(first, "ready", "particle_echo.py did not start");
    // Let discovery pair the script with the launch's endpoints as they appear.
    std::thread::sleep(Duration::from_millis(500));
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("run");
    swarm(
        SWARM,
        &[
            "launch",
            "--out",
            out.to_str().unwrap(),
            "--robots",
            &robots.to_string(),
            "--iterations",
            &iterations.to_string(),
            "--evaluation-s",
            "4",
            "--start-after-s",
            "4",
            "--quiet",
        ],
        domain,
    );
    let last = lines.last().and_then(Result::ok).unwrap_or_default();
    let status = echo.wait().unwrap();
    assert!(status.success(), "particle_echo.py: {status}, {last}");
    let j: Value = serde_json::from_str(&last).expect("JSON from particle_echo.py");
    let states = j["states"].as_array().unwrap();
    assert_eq!(states.len(), robots * iterations, "{j}");
    let csv = rows(&out);
    for (it, row) in csv.iter().enumerate() {
        let of_it: Vec<&Value> = states.iter().filter(|s| s["iteration"] == it).collect();
        let mut ids: Vec<u64> = of_it
            .iter()
            .map(|s| s["robot_id"].as_u64().unwrap())
            .collect();
        ids.sort();
        assert_eq!(
            ids,
            (0..robots as u64).collect::<Vec<_>>(),
            "iteration {it}"
        );
        for s in &of_it {
            assert_eq!(s["personal_best"].as_array().unwrap().len(), 4);
            let f = s["position_fitness"].as_f64().unwrap();
            assert!((0.0..=1.0).contains(&f), "{s}");
        }
        // The launcher's row is the mean of what rclpy saw.
        let mean = of_it
            .iter()
            .map(|s| s["personal_best_evaluation_fitness"].as_f64().unwrap())
            .sum::<f64>()
            / robots as f64;
        let recorded: f64 = row[5].parse().unwrap();
        assert!((mean - recorded).abs() < 1e-12, "{mean} vs {recorded}");
    }
    // Robot 0's adapter assigned one parameter set per evaluation, back to back, and its
    // search node's observations were readable.
    let assignments = j["assignments"].as_array().unwrap();
    assert!(assignments.len() >= 2 * iterations, "{assignments:?}");
    // 4 s is not a whole number of 64-ms steps: an evaluation is round(4 / 0.064) = 63
    // steps = 4.032 s, as in the in-process run.
    let evaluation_s = 63.0 * 0.064;
    for (k, a) in assignments.iter().enumerate() {
        assert!(
            (a["duration_s"].as_f64().unwrap() - evaluation_s).abs() < 1e-12,
            "{a}"
        );
        let from = a["valid_from_s"].as_f64().unwrap();
        assert!((from - evaluation_s * k as f64).abs() < 1e-9, "{a}");
    }
    assert!(j["observations"].as_u64().unwrap() > 100, "{j}");
}

/// One process per robot: 4 robot processes and the launcher, 5 participants.
#[test]
fn a_launch_with_a_process_per_robot_completes() {
    require_private_netns();
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("run");
    swarm(
        SWARM,
        &[
            "launch",
            "--processes",
            "per-robot",
            "--out",
            out.to_str().unwrap(),
            "--robots",
            "4",
            "--iterations",
            "2",
            "--evaluation-s",
            "4",
            "--quiet",
        ],
        34,
    );
    assert_eq!(rows(&out).len(), 2);
    let r = report(&out);
    assert_eq!(r["processes"], "per-robot");
    assert_eq!(r["completed_iterations"], 2);
    for i in 0..4 {
        let log = std::fs::read_to_string(out.join(format!("logs/robot_{i}.log"))).unwrap();
        assert!(log.contains("\"samples\""), "robot {i}: {log}");
    }
}

/// Whether process `pid` is gone (or a zombie waiting for its reaper).
fn gone(pid: u32) -> bool {
    std::fs::read_to_string(format!("/proc/{pid}/stat")).map_or(true, |stat| {
        stat.rsplit_once(')')
            .is_some_and(|(_, rest)| rest.trim_start().starts_with('Z'))
    })
}

/// `kill -9` of a per-robot launcher leaves no robot process behind (issue #10).
#[test]
fn robot_processes_die_with_a_killed_launcher() {
    require_private_netns();
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("run");
    let mut launcher = Command::new(env!("CARGO_BIN_EXE_swarm"))
        .args(["launch", "--processes", "per-robot", "--robots", "3"])
        .args(["--iterations", "1000", "--evaluation-s", "60", "--quiet"])
        .arg("--out")
        .arg(&out)
        .env("ROS_DOMAIN_ID", "37")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let deadline = std::time::Instant::now() + Duration::from_secs(60);
    let robots = loop {
        let c = children_of(launcher.id());
        if c.len() >= 3 {
            break c;
        }
        assert!(
            std::time::Instant::now() < deadline,
            "robots not started: {c:?}"
        );
        std::thread::sleep(Duration::from_millis(50));
    };
    launcher.kill().unwrap(); // SIGKILL
    launcher.wait().unwrap();
    let deadline = std::time::Instant::now() + Duration::from_secs(10);
    while !robots.iter().all(|&p| gone(p)) {
        assert!(
            std::time::Instant::now() < deadline,
            "robot processes outlived the launcher: {:?}",
            robots.iter().filter(|&&p| !gone(p)).collect::<Vec<_>>()
        );
        std::thread::sleep(Duration::from_millis(50));
    }
}
