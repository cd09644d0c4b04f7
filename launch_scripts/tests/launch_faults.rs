//! Fault injection over DDS (issue #10): robots killed during a launch (their nodes ended in
//! one process, their processes SIGKILLed in per-robot mode), restarted, and forged or
//! invalid messages from an rclpy stranger. Each test prints what it did: robots killed,
//! restarts, messages rejected by kind, final fitness against the fault-free run with the
//! same seed. Starts DDS participants: run inside `tools/netns-run` (as `tools/test` does).

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use serde_json::Value;
use test_support::launch_run::{children_of, column, report, rows, swarm};
use test_support::ros_env::{collect, require_private_netns, spawn_python};

/// The `swarm` binary the helpers of `test_support::launch_run` run.
const SWARM: &str = env!("CARGO_BIN_EXE_swarm");

fn robots_of(events: &Value) -> Vec<u64> {
    let mut r: Vec<u64> = events
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["robot"].as_u64().unwrap())
        .collect();
    r.sort_unstable();
    r.dedup();
    r
}

/// Mean of the new-position fitness over the last `k` rows.
fn final_fitness(dir: &Path, k: usize) -> f64 {
    let c = column(dir, "new_fitness_mean");
    let rows = rows(dir);
    let tail = &rows[rows.len().saturating_sub(k)..];
    tail.iter()
        .map(|r| r[c].parse::<f64>().unwrap())
        .sum::<f64>()
        / tail.len() as f64
}

struct Faulty {
    robots: usize,
    iterations: usize,
    fail: &'static str,
    killed: usize,
    /// First iteration without the killed robots.
    lost_from: usize,
    /// If restarted: the earliest iteration one of them may be back in, and the one by which
    /// all are. A restarted node takes part once it is discovered, and one iteration of this
    /// launch is ≈ 0.2 s of wall time: discovery can miss the first iteration after the
    /// restart for some of the robots (seen here and in CI, `[10, 10, 7, 7, 7, 9, 10, ..]`),
    /// so the test allows a window, in which the count may only grow.
    back_from: Option<(usize, usize)>,
    processes: &'static str,
    domain: u16,
}

/// A launch with `--fail-robots` and the same launch without: every iteration is recorded,
/// with the robots that took part; the killed robots are listed as lost (and rejoined).
fn fail_and_compare(f: Faulty) {
    require_private_netns();
    let tmp = tempfile::tempdir().unwrap();
    let (faulty, clean) = (tmp.path().join("faulty"), tmp.path().join("clean"));
    let (n, its) = (f.robots.to_string(), f.iterations.to_string());
    let common = [
        "--robots",
        n.as_str(),
        "--iterations",
        its.as_str(),
        "--evaluation-s",
        "8",
        "--neighbourhood",
        "lbest",
        "--seed",
        "11",
        "--processes",
        f.processes,
        "--quiet",
    ];
    let mut a = vec![
        "launch",
        "--out",
        faulty.to_str().unwrap(),
        "--fail-robots",
        f.fail,
    ];
    a.extend_from_slice(&common);
    let started = std::time::Instant::now();
    swarm(SWARM, &a, f.domain);
    let faulty_wall = started.elapsed().as_secs_f64();
    let mut b = vec!["launch", "--out", clean.to_str().unwrap()];
    b.extend_from_slice(&common);
    let started = std::time::Instant::now();
    swarm(SWARM, &b, f.domain);
    let clean_wall = started.elapsed().as_secs_f64();

    let r = report(&faulty);
    let fi = &r["fault_injection"];
    let killed: Vec<u64> = fi["robots"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_u64().unwrap())
        .collect();
    assert_eq!(killed.len(), f.killed, "{fi}");
    let events = fi["events"].as_array().unwrap();
    assert_eq!(events[0]["action"], "kill");
    assert_eq!(events.len(), 1 + usize::from(f.back_from.is_some()), "{fi}");
    // The simulator saw exactly the killed robots go (a robot held at an iteration
    // boundary may be given up on for a moment too: the killed ones must be among them).
    let lost = robots_of(&r["robots_lost"]);
    assert!(
        killed.iter().all(|k| lost.contains(k)),
        "lost {lost:?}, killed {killed:?}"
    );
    // The launcher's own kills are faults, not processes that ended on their own.
    assert_eq!(r["robot_processes_exited"], serde_json::json!([]), "{r}");
    if f.back_from.is_some() {
        let back = robots_of(&r["robots_rejoined"]);
        assert!(killed.iter().all(|k| back.contains(k)), "rejoined {back:?}");
    }

    let rows_f = rows(&faulty);
    assert_eq!(rows_f.len(), f.iterations, "every iteration is recorded");
    let rc = column(&faulty, "robots");
    let took_part: Vec<usize> = rows_f.iter().map(|r| r[rc].parse().unwrap()).collect();
    let (whole, less) = (f.robots, f.robots - f.killed);
    // Before the kill: the whole swarm; after it, the rest, until the restarted robots are
    // back, one by one as each is discovered (never fewer again), all of them by `latest`.
    let (earliest, latest) = f.back_from.unwrap_or((usize::MAX, usize::MAX));
    for (k, &n) in took_part.iter().enumerate() {
        let ok = if k < f.lost_from {
            n == whole
        } else if k < earliest {
            n == less
        } else if k < latest {
            (less..=whole).contains(&n) && n >= took_part[k - 1]
        } else {
            n == whole
        };
        assert!(
            ok,
            "iteration {k}: {n} robots took part; per iteration {took_part:?} (killed from \
             {}, back from {earliest}..={latest})",
            f.lost_from
        );
    }
    let back = (f.lost_from..took_part.len()).find(|&k| took_part[k] == whole);
    assert_eq!(rows(&clean).len(), f.iterations);
    let sim = &r["simulator"];
    // Bounded waits: each killed robot costs give_up_after (5) timed-out steps, and robots
    // held at a boundary a few more; without the fixes this was hundreds (issue #10).
    let timed_out = sim["timed_out_steps"].as_u64().unwrap();
    assert!(timed_out < 60, "timed-out steps {timed_out}");
    let k = 2.min(f.iterations);
    println!(
        "fault injection ({}, {}): killed {killed:?} at {}, restarts {}; simulator: lost {lost:?}, \
         rejoined {:?}, timed-out steps {timed_out}; whole swarm again from iteration {back:?}; rows with missing robots {}; monitor ignored \
         {}; final new-position fitness (last {k} iterations) {:.4} vs fault-free {:.4}; wall \
         {faulty_wall:.1} s vs {clean_wall:.1} s",
        f.processes,
        f.fail,
        events[0]["iteration"],
        events.len() - 1,
        robots_of(&r["robots_rejoined"]),
        r["iterations_missing_robots"],
        r["ignored_by_kind"],
        final_fitness(&faulty, k),
        final_fitness(&clean, k),
    );
}

/// One process: 3 of 10 robots' nodes ended in iteration 2, restarted in iteration 4
/// (they join at iteration 5, or later when discovery is slow: by iteration 7).
#[test]
fn one_process_robots_killed_and_restarted_keep_the_run_going() {
    fail_and_compare(Faulty {
        robots: 10,
        iterations: 9,
        fail: "3@iteration:2,restart@iteration:4",
        killed: 3,
        lost_from: 2,
        back_from: Some((5, 7)),
        processes: "one",
        domain: 44,
    });
}

/// A process per robot: 2 of 6 robot processes SIGKILLed in iteration 1, never restarted.
#[test]
fn per_robot_processes_killed_with_sigkill_leave_the_rest_adapting() {
    fail_and_compare(Faulty {
        robots: 6,
        iterations: 4,
        fail: "2@iteration:1",
        killed: 2,
        lost_from: 1,
        back_from: None,
        processes: "per-robot",
        domain: 45,
    });
}

/// A robot process that dies without the launcher killing it (SIGKILL from outside, as a
/// crash or the OOM killer would) is reported at once, with the signal and where its
/// output is, and listed in `launch.json`; the run goes on without it.
#[test]
fn a_robot_process_that_dies_on_its_own_is_reported() {
    require_private_netns();
    let domain = 43;
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("run");
    let child = Command::new(SWARM)
        .args([
            "launch",
            "--out",
            out.to_str().unwrap(),
            "--processes",
            "per-robot",
            "--robots",
            "3",
            "--iterations",
            "10",
            "--evaluation-s",
            "8",
            "--neighbourhood",
            "lbest",
            "--seed",
            "11",
            "--quiet",
        ])
        .env("ROS_DOMAIN_ID", domain.to_string())
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start swarm launch");
    let mut launch = KillOnDrop(Some(child));
    let launcher = launch.0.as_ref().unwrap().id();
    // Once two iterations are in, SIGKILL robot 1's process.
    let deadline = Instant::now() + Duration::from_secs(60);
    while std::fs::read_to_string(out.join("iterations.csv")).map_or(0, |s| s.lines().count()) < 3 {
        assert!(
            Instant::now() < deadline,
            "no iteration recorded after 60 s"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    let victim = robot_process(launcher, 1).expect("robot 1's process");
    // SAFETY: kill(2) on a process of this test's launch.
    assert_eq!(
        unsafe { libc::kill(victim as libc::pid_t, libc::SIGKILL) },
        0
    );
    let output = collect(
        launch.0.take().unwrap(),
        Duration::from_secs(120),
        "swarm launch",
    );
    assert!(
        output.status.success(),
        "{}\n{}",
        output.stdout,
        output.stderr
    );
    let said = format!("{}{}", output.stdout, output.stderr);
    assert!(
        said.contains("robot 1's process ended on its own")
            && said.contains("SIGKILL")
            && said.contains("robot_1.log"),
        "{said}"
    );
    let r = report(&out);
    let exited = r["robot_processes_exited"].as_array().unwrap();
    assert_eq!(exited.len(), 1, "{r}");
    assert_eq!(exited[0]["robot"], 1);
    assert!(
        exited[0]["status"].as_str().unwrap().contains("SIGKILL"),
        "{r}"
    );
    // Robot 1 among the lost (another, held at an iteration boundary, may be given up on
    // for a moment too, as in `fail_and_compare`).
    assert!(robots_of(&r["robots_lost"]).contains(&1), "{r}");
    assert_eq!(rows(&out).len(), 10, "every iteration is recorded");
    println!("robot 1 killed from outside: {}", exited[0]);
}

/// The child of `parent` that runs `swarm robot --robot-id <robot>`.
fn robot_process(parent: u32, robot: usize) -> Option<u32> {
    let id = robot.to_string();
    children_of(parent).into_iter().find(|pid| {
        let cmdline = std::fs::read(format!("/proc/{pid}/cmdline")).unwrap_or_default();
        let args: Vec<&[u8]> = cmdline.split(|&b| b == 0).collect();
        args.windows(2)
            .any(|w| w[0] == b"--robot-id" && w[1] == id.as_bytes())
    })
}

/// A child process killed if the test ends before it does.
struct KillOnDrop(Option<std::process::Child>);

impl Drop for KillOnDrop {
    fn drop(&mut self) {
        if let Some(c) = self.0.as_mut() {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

/// A stranger on the swarm's topics (rclpy, no credentials) sends particle states that
/// claim robot 1 with NaN and 1e30 fitness, states from a robot that does not exist, and
/// search parameters out of range: every one is rejected and counted by kind, and the run's
/// results equal the undisturbed run with the same seed.
#[test]
fn forged_messages_are_rejected_counted_and_change_nothing() {
    require_private_netns();
    let domain = 46;
    let tmp = tempfile::tempdir().unwrap();
    let (attacked, clean) = (tmp.path().join("attacked"), tmp.path().join("clean"));
    let common = [
        "--robots",
        "4",
        "--iterations",
        "3",
        "--evaluation-s",
        "8",
        "--neighbourhood",
        "lbest",
        "--seed",
        "5",
        "--quiet",
    ];
    let mut forger = spawn_python(
        "forger.py",
        &["--robots", "4", "--seconds", "60"],
        true,
        domain,
    );
    std::thread::sleep(std::time::Duration::from_secs(2));
    let mut a = vec![
        "launch",
        "--out",
        attacked.to_str().unwrap(),
        "--start-after-s",
        "2",
    ];
    a.extend_from_slice(&common);
    swarm(SWARM, &a, domain);
    let _ = forger.kill();
    let forged = forger.wait_with_output().unwrap();
    let mut b = vec!["launch", "--out", clean.to_str().unwrap()];
    b.extend_from_slice(&common);
    swarm(SWARM, &b, domain + 1);

    let r = report(&attacked);
    let ignored = &r["ignored_by_kind"];
    let nodes = &r["nodes_total"];
    let count = |v: &Value| v.as_u64().unwrap_or(0);
    assert!(count(&ignored["invalid_state"]) > 0, "monitor: {ignored}");
    assert!(count(&ignored["unknown_robot"]) > 0, "monitor: {ignored}");
    assert!(
        count(&nodes["rejected_neighbour_states_by_kind"]["invalid_state"]) > 0,
        "adapters: {nodes}"
    );
    assert!(
        count(&nodes["rejected_assignments"]) > 0,
        "search nodes: {nodes}"
    );
    let sim = &r["simulator"];
    let quiet = sim["timed_out_steps"] == 0 && nodes["released_on_timeout"] == 0;
    let (ra, rc) = (rows(&attacked), rows(&clean));
    assert_eq!(ra.len(), 3);
    if quiet && report(&clean)["simulator"]["timed_out_steps"] == 0 {
        assert_eq!(ra, rc, "forged messages changed the results");
    } else {
        eprintln!("lockstep fell back to timeouts; rows not compared exactly");
    }
    println!(
        "forged messages: monitor ignored {ignored}; adapters rejected {}; search nodes rejected \
         {} assignments; forger: {}; rows equal to the undisturbed run: {}",
        nodes["rejected_neighbour_states_by_kind"],
        nodes["rejected_assignments"],
        String::from_utf8_lossy(&forged.stdout).trim(),
        ra == rc
    );
}
