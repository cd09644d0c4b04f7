//! What the launch tests of `launch_scripts` share: run the `swarm` binary on a domain and
//! read what a launch wrote.

use std::path::Path;
use std::process::Command;

use serde_json::Value;

/// `swarm ARGS` with `ROS_DOMAIN_ID = domain`; fails the test with its output unless it
/// succeeds. `exe` is the `swarm` binary, `env!("CARGO_BIN_EXE_swarm")` in a test of
/// `launch_scripts`.
pub fn swarm(exe: &str, args: &[&str], domain: u16) -> std::process::Output {
    let out = Command::new(exe)
        .args(args)
        .env("ROS_DOMAIN_ID", domain.to_string())
        .output()
        .expect("run swarm");
    assert!(
        out.status.success(),
        "swarm {args:?} failed ({})\n{}\n{}",
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// The rows of `dir/iterations.csv`.
pub fn rows(dir: &Path) -> Vec<csv::StringRecord> {
    let mut r = csv::Reader::from_path(dir.join("iterations.csv")).expect("iterations.csv");
    r.records().map(|x| x.expect("csv row")).collect()
}

/// The index of column `name` of `dir/iterations.csv`.
pub fn column(dir: &Path, name: &str) -> usize {
    let mut r = csv::Reader::from_path(dir.join("iterations.csv")).expect("iterations.csv");
    r.headers()
        .expect("header")
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name}"))
}

/// `dir/launch.json`.
pub fn report(dir: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("launch.json")).expect("launch.json"))
        .expect("launch.json is JSON")
}

/// The processes whose parent is `pid` (from `/proc`): a per-robot launcher's robots.
pub fn children_of(pid: u32) -> Vec<u32> {
    std::fs::read_dir("/proc")
        .unwrap()
        .filter_map(|e| e.ok()?.file_name().to_str()?.parse::<u32>().ok())
        .filter(|&p| {
            std::fs::read_to_string(format!("/proc/{p}/stat")).is_ok_and(|stat| {
                stat.rsplit_once(')').and_then(|(_, rest)| {
                    rest.split_whitespace()
                        .nth(1)
                        .map(|ppid| ppid == pid.to_string())
                }) == Some(true)
            })
        })
        .collect()
}
