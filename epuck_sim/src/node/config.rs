//! What the simulator node runs: the world and scenario (from a TOML file or defaults) and
//! how it runs (from command-line flags).
//!
//! The file format is a subset of the in-process experiment's configuration
//! (`swarm run --config`): `seed`, `evaluation_s`, `between_evaluations`, `scenario` and
//! `[world]` mean the same here, so one file can drive both runs. Keys the simulator does
//! not use (`iterations`, `pso`, `param_ranges`, ...) are reported once and ignored.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Duration;

use clap::{Parser, ValueEnum};
use serde::{Deserialize, Serialize};

use crate::{Scenario, SimError, WorldConfig};

pub use crate::BetweenEvaluations;

/// A scenario given by name (`"static"`, `"non-static"`) or in full (name and phases).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum ScenarioSpec {
    Named(String),
    Full(Scenario),
}

impl ScenarioSpec {
    pub fn resolve(&self) -> Result<Scenario, SimError> {
        let scenario = match self {
            Self::Named(name) => Scenario::named(name)?,
            Self::Full(s) => s.clone(),
        };
        scenario.validate()?;
        Ok(scenario)
    }
}

/// The simulator's part of a configuration file. Every field has the paper's default.
/// Lockstep: wall milliseconds the simulator waits for one step's commands unless told
/// otherwise (`--lockstep-timeout-ms`; `swarm launch` has the same flag and default).
pub const DEFAULT_LOCKSTEP_TIMEOUT_MS: u64 = 200;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct SimFileConfig {
    /// World seed (`--seed` overrides it).
    pub seed: Option<u64>,
    /// Length of one evaluation in simulated seconds (§4.1: 120 s). The node counts
    /// evaluations and PSO iterations from it to switch scenario phases and to report them
    /// on `/swarm/status`.
    pub evaluation_s: f64,
    /// Evaluations per PSO iteration (noise-resistant PSO, §4.1: 2, the personal best's
    /// re-evaluation and the new position's evaluation).
    pub evaluations_per_iteration: u32,
    pub between_evaluations: BetweenEvaluations,
    pub scenario: ScenarioSpec,
    pub world: WorldConfig,
    /// Everything else in the file (the experiment's PSO settings and so on): not ours.
    #[serde(flatten)]
    pub ignored: BTreeMap<String, toml::Value>,
}

impl Default for SimFileConfig {
    fn default() -> Self {
        Self {
            seed: None,
            evaluation_s: 120.0,
            evaluations_per_iteration: 2,
            between_evaluations: BetweenEvaluations::Keep,
            scenario: ScenarioSpec::Named("static".into()),
            world: WorldConfig::default(),
            ignored: BTreeMap::new(),
        }
    }
}

impl SimFileConfig {
    pub fn from_toml(text: &str) -> Result<Self, ConfigError> {
        toml::from_str(text).map_err(|e| ConfigError::Parse(e.to_string()))
    }

    pub fn load(path: &Path) -> Result<Self, ConfigError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| ConfigError::Io(format!("{}: {e}", path.display())))?;
        Self::from_toml(&text).map_err(|e| match e {
            ConfigError::Parse(m) => ConfigError::Parse(format!("{}: {m}", path.display())),
            other => other,
        })
    }
}

/// How the node advances the world.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Mode {
    /// Publish step k, wait until every awaited robot has answered with a `cmd_vel` (or the
    /// lockstep timeout passes), then step. As fast as the controllers allow.
    Lockstep,
    /// Step every `control_step_s / rate` wall seconds with the latest commands.
    Realtime,
}

/// Lockstep: which command counts as a robot's answer to the current step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum AnswersBy {
    /// A command whose DDS source timestamp is not before this step's publish (an answer
    /// to the previous step still in flight does not count). Needs the controllers' clocks
    /// to agree with ours (same machine, or synchronised).
    SourceTime,
    /// Any command that arrives while the step waits (for controllers on machines whose
    /// clocks are not synchronised).
    Arrival,
}

/// Command line of `epuck_sim_node`.
#[derive(Debug, Clone, Parser)]
#[command(
    name = "epuck_sim_node",
    about = "The e-puck swarm simulator as a ROS 2 node: owns the world and /clock, publishes \
             per-robot odom, intensity, ps0..ps7 and relative_localisation under /<prefix>_<i>, \
             and subscribes to each robot's cmd_vel.",
    after_help = "ROS_DOMAIN_ID is read from the environment (default 0)."
)]
pub struct Args {
    /// TOML file with the world, scenario and evaluation length (the in-process
    /// experiment's format; unknown keys are ignored). Default: the paper's values.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Number of robots (overrides `world.robots`; default 50).
    #[arg(long)]
    pub robots: Option<usize>,
    /// World seed (overrides the file's `seed`; default 1).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Scenario by name, `static` or `non-static` (overrides the file's `scenario`).
    #[arg(long)]
    pub scenario: Option<String>,
    /// Robot `i` lives under the namespace `<prefix>_<i>`; a leading `/` is implied.
    #[arg(long, default_value = epuck_interfaces::naming::DEFAULT_PREFIX)]
    pub namespace_prefix: String,
    #[arg(long, value_enum, default_value_t = Mode::Lockstep)]
    pub mode: Mode,
    /// Real-time mode: simulated seconds per wall second (1.0 = real time).
    #[arg(long, default_value_t = 1.0)]
    pub rate: f64,
    /// Lockstep: wall milliseconds to wait for the commands of one step before stepping
    /// with the last commands of the late robots.
    #[arg(long, default_value_t = DEFAULT_LOCKSTEP_TIMEOUT_MS)]
    pub lockstep_timeout_ms: u64,
    /// Lockstep: stop waiting for a robot that missed this many steps in a row (its
    /// controller went away, or it only publishes now and then); its next command brings
    /// it back.
    #[arg(long, default_value_t = 5)]
    pub give_up_after_steps: u32,
    /// Lockstep: what counts as the answer to a step.
    #[arg(long, value_enum, default_value_t = AnswersBy::SourceTime)]
    pub answers_by: AnswersBy,
    /// Before the first step, wait until this many robots are connected (their `cmd_vel`
    /// has a publisher, or sent a command, and their `odom` a subscriber), at most
    /// `--start-timeout-s`.
    #[arg(long, default_value_t = 0)]
    pub wait_for_robots: usize,
    /// With `--wait-for-robots`: per-robot topics that must have a reader for a robot to
    /// count as connected, e.g. `observation,intensity` (a search node and an adapter), or
    /// `observation:2` (two readers); default: `odom` or `observation`.
    #[arg(long, value_delimiter = ',', value_name = "TOPICS")]
    pub wait_for_readers: Vec<String>,
    /// Longest wait for `--wait-for-robots`, in wall seconds.
    #[arg(long, default_value_t = 30.0)]
    pub start_timeout_s: f64,
    /// Stop after this many steps (default: run until interrupted).
    #[arg(long, conflicts_with = "iterations")]
    pub steps: Option<u64>,
    /// Stop after this many PSO iterations (`iterations × evaluations_per_iteration ×
    /// steps per evaluation` steps), as `swarm launch --iterations` does.
    #[arg(long)]
    pub iterations: Option<u64>,
    /// The run's master seed: the world seed is derived from it as the in-process run and
    /// `swarm launch` derive it (instead of `--seed`, which is the world seed itself).
    #[arg(long, conflicts_with = "seed")]
    pub master_seed: Option<u64>,
    /// Print a progress line to stderr every this many wall seconds (0: never).
    #[arg(long, default_value_t = 5.0)]
    pub progress_s: f64,
    /// Print the run summary as one JSON line on stdout at exit.
    #[arg(long)]
    pub summary_json: bool,
    /// Write every per-robot topic each step even when discovery shows no reader for it
    /// (by default a topic is written only while it has one: 50 robots have 600 topics).
    #[arg(long)]
    pub publish_unread: bool,
    /// Read `cmd_vel` best effort (matches best-effort publishers too, sends no
    /// acknowledgements); default reliable, as rclpy and the e-puck driver publish.
    #[arg(long)]
    pub best_effort_commands: bool,
}

/// Everything the node needs, checked.
#[derive(Debug, Clone)]
pub struct Settings {
    pub world: WorldConfig,
    pub scenario: Scenario,
    pub seed: u64,
    pub steps_per_evaluation: u64,
    pub evaluations_per_iteration: u32,
    pub between_evaluations: BetweenEvaluations,
    /// Namespace of robot `i` is `{namespace_prefix}_{i}`, starting with `/`.
    pub namespace_prefix: String,
    pub mode: Mode,
    pub rate: f64,
    /// Real-time mode: wall time per step, `control_step_s / rate`.
    pub realtime_period: Duration,
    pub lockstep_timeout: Duration,
    pub give_up_after_steps: u32,
    pub answers_by: AnswersBy,
    pub wait_for_robots: usize,
    pub start_timeout: Duration,
    pub steps: Option<u64>,
    pub progress_every: Option<Duration>,
    pub summary_json: bool,
    /// Write per-robot topics that have no reader (`--publish-unread`).
    pub publish_unread: bool,
    /// Read `cmd_vel` best effort (`--best-effort-commands`).
    pub best_effort_commands: bool,
    /// Per-robot topics (base names, e.g. `observation`, `intensity`, or `observation:2` for
    /// two readers) that must have readers for the robot to count as connected
    /// (`--wait-for-robots`). Empty: `odom` or `observation`.
    pub start_readers: Vec<String>,
    /// Set to `true` once every DDS entity of the node exists (a launcher starts the
    /// robots' nodes after that, so endpoints are not all created at once).
    pub ready: Option<std::sync::Arc<std::sync::atomic::AtomicBool>>,
    /// After the start wait, wait this much longer before step 0 (time for external tools,
    /// e.g. an rclpy echo, to discover the topics).
    pub start_delay: Duration,
    pub domain_id: u16,
    /// Keys of the configuration file that the simulator ignored.
    pub ignored_keys: Vec<String>,
}

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ConfigError {
    #[error("{0}")]
    Io(String),
    #[error("invalid configuration file {0}")]
    Parse(String),
    #[error(transparent)]
    Sim(#[from] SimError),
    #[error("{0}")]
    Invalid(String),
}

/// Steps in one evaluation, rounded as the in-process run rounds them.
pub fn steps_per_evaluation(evaluation_s: f64, control_step_s: f64) -> Result<u64, ConfigError> {
    let steps = epuck_interfaces::robot::control_steps(evaluation_s, control_step_s);
    if !(evaluation_s.is_finite() && evaluation_s > 0.0 && (1.0..1e15).contains(&steps)) {
        return Err(ConfigError::Invalid(format!(
            "evaluation_s must be finite and at least one control step ({control_step_s} s), got {evaluation_s}"
        )));
    }
    Ok(steps as u64)
}

/// A `--wait-for-readers` entry: `topic` (one reader) or `topic:N` (at least N, N ≥ 1).
pub fn reader_requirement(spec: &str) -> Option<(&str, usize)> {
    match spec.split_once(':') {
        None => Some((spec, 1)),
        Some((name, n)) => n.parse().ok().filter(|&n| n >= 1).map(|n| (name, n)),
    }
}

/// `ROS_DOMAIN_ID` as ROS 2 reads it ([`epuck_interfaces::naming::domain_id_from`]).
pub fn domain_id_from(value: Option<&str>) -> Result<u16, ConfigError> {
    epuck_interfaces::naming::domain_id_from(value).map_err(ConfigError::Invalid)
}

/// The namespace prefix with one leading `/` ([`epuck_interfaces::naming::normalise_prefix`]).
pub fn normalise_prefix(prefix: &str) -> Result<String, ConfigError> {
    epuck_interfaces::naming::normalise_prefix(prefix).map_err(ConfigError::Invalid)
}

impl Settings {
    /// Combine the file (or defaults), the flags and `ROS_DOMAIN_ID`.
    pub fn resolve(
        args: &Args,
        file: SimFileConfig,
        ros_domain_id: Option<&str>,
    ) -> Result<Self, ConfigError> {
        let mut world = file.world;
        if let Some(n) = args.robots {
            world.robots = n;
        }
        if world.robots == 0 {
            return Err(ConfigError::Invalid("at least one robot is needed".into()));
        }
        world.validate()?;
        let scenario = match &args.scenario {
            Some(name) => ScenarioSpec::Named(name.clone()),
            None => file.scenario,
        }
        .resolve()?;
        if file.evaluations_per_iteration == 0 {
            return Err(ConfigError::Invalid(
                "evaluations_per_iteration must be at least 1".into(),
            ));
        }
        let steps_per_evaluation = steps_per_evaluation(file.evaluation_s, world.control_step_s)?;
        if !(args.rate.is_finite() && args.rate > 0.0) {
            return Err(ConfigError::Invalid(format!(
                "--rate must be finite and > 0, got {}",
                args.rate
            )));
        }
        if !(1..=3_600_000).contains(&args.lockstep_timeout_ms) {
            return Err(ConfigError::Invalid(
                "--lockstep-timeout-ms must be from 1 to 3600000 (an hour)".into(),
            ));
        }
        if args.give_up_after_steps == 0 {
            return Err(ConfigError::Invalid(
                "--give-up-after-steps must be at least 1".into(),
            ));
        }
        // At most a year: longer waits are surely mistakes, and `Instant + Duration` must
        // not overflow.
        const LONGEST: Duration = Duration::from_secs(366 * 86_400);
        let seconds = |name: &str, v: f64| {
            Duration::try_from_secs_f64(v)
                .ok()
                .filter(|d| *d <= LONGEST)
                .ok_or_else(|| {
                    ConfigError::Invalid(format!(
                        "{name} must be a duration from 0 s to a year, got {v}"
                    ))
                })
        };
        let start_timeout = seconds("--start-timeout-s", args.start_timeout_s)?;
        let progress = seconds("--progress-s", args.progress_s)?;
        let realtime_period = seconds("control_step_s / --rate", world.control_step_s / args.rate)?;
        if args.wait_for_robots > world.robots {
            return Err(ConfigError::Invalid(format!(
                "--wait-for-robots {} exceeds the {} robots",
                args.wait_for_robots, world.robots
            )));
        }
        Ok(Self {
            seed: match args.master_seed {
                Some(m) => {
                    epuck_interfaces::seeds::derive(m, epuck_interfaces::seeds::Stream::World, 0)
                }
                None => args.seed.or(file.seed).unwrap_or(1),
            },
            steps_per_evaluation,
            evaluations_per_iteration: file.evaluations_per_iteration,
            between_evaluations: file.between_evaluations,
            namespace_prefix: normalise_prefix(&args.namespace_prefix)?,
            mode: args.mode,
            rate: args.rate,
            realtime_period,
            lockstep_timeout: Duration::from_millis(args.lockstep_timeout_ms),
            give_up_after_steps: args.give_up_after_steps,
            answers_by: args.answers_by,
            wait_for_robots: args.wait_for_robots,
            start_timeout,
            steps: match args.iterations {
                Some(k) => Some(
                    k.checked_mul(u64::from(file.evaluations_per_iteration) * steps_per_evaluation)
                        .ok_or_else(|| ConfigError::Invalid("--iterations is too large".into()))?,
                ),
                None => args.steps,
            },
            progress_every: (!progress.is_zero()).then_some(progress),
            summary_json: args.summary_json,
            publish_unread: args.publish_unread,
            best_effort_commands: args.best_effort_commands,
            start_readers: {
                const KNOWN: [&str; 12] = [
                    "odom",
                    "intensity",
                    "ps0",
                    "ps1",
                    "ps2",
                    "ps3",
                    "ps4",
                    "ps5",
                    "ps6",
                    "ps7",
                    "relative_localisation",
                    "observation",
                ];
                if let Some(bad) = args
                    .wait_for_readers
                    .iter()
                    .find(|t| reader_requirement(t).is_none_or(|(name, _)| !KNOWN.contains(&name)))
                {
                    return Err(ConfigError::Invalid(format!(
                        "--wait-for-readers: {bad:?} is not a per-robot topic of the simulator ({})",
                        KNOWN.join(", ")
                    )));
                }
                args.wait_for_readers.clone()
            },
            ready: None,
            start_delay: Duration::ZERO,
            domain_id: domain_id_from(ros_domain_id)?,
            ignored_keys: file.ignored.keys().cloned().collect(),
            world,
            scenario,
        })
    }

    /// Namespace of robot `i`, e.g. `/epuck_7`.
    pub fn namespace(&self, i: usize) -> String {
        epuck_interfaces::naming::robot_namespace(&self.namespace_prefix, i)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(extra: &[&str]) -> Args {
        Args::try_parse_from(std::iter::once("epuck_sim_node").chain(extra.iter().copied()))
            .unwrap()
    }

    #[test]
    fn defaults_are_the_papers() {
        let s = Settings::resolve(&args(&[]), SimFileConfig::default(), None).unwrap();
        assert_eq!(s.world.robots, 50);
        assert_eq!(s.steps_per_evaluation, 1875);
        assert_eq!(s.evaluations_per_iteration, 2);
        assert_eq!(s.scenario, Scenario::paper_static());
        assert_eq!(s.mode, Mode::Lockstep);
        assert_eq!(s.lockstep_timeout, Duration::from_millis(200));
        assert_eq!(s.answers_by, AnswersBy::SourceTime);
        assert_eq!(s.namespace(7), "/epuck_7");
        assert_eq!(s.domain_id, 0);
        assert_eq!(s.seed, 1);
    }

    #[test]
    fn the_experiment_file_format_is_read_and_foreign_keys_are_reported() {
        let text = r#"
            seed = 9
            iterations = 100
            evaluation_s = 60.0
            between_evaluations = "respawn"
            [scenario]
            name = "two"
            phases = [{ from_iteration = 0, targets = 2, power = 5.0 },
                      { from_iteration = 3, targets = 4, power = 1.0 }]
            [world]
            robots = 12
            [pso]
            w = 0.6
        "#;
        let file = SimFileConfig::from_toml(text).unwrap();
        let s = Settings::resolve(&args(&["--robots", "5"]), file, Some("17")).unwrap();
        assert_eq!(s.seed, 9);
        assert_eq!(s.world.robots, 5, "the flag wins over the file");
        assert_eq!(s.steps_per_evaluation, 938); // 60 / 0.064 = 937.5, rounded
        assert_eq!(s.between_evaluations, BetweenEvaluations::Respawn);
        assert_eq!(s.scenario.phases.len(), 2);
        assert_eq!(
            s.ignored_keys,
            vec!["iterations".to_string(), "pso".to_string()]
        );
        assert_eq!(s.domain_id, 17);
    }

    #[test]
    fn scenario_by_name_in_file_and_flag() {
        let file = SimFileConfig::from_toml(r#"scenario = "non-static""#).unwrap();
        let s = Settings::resolve(&args(&[]), file.clone(), None).unwrap();
        assert_eq!(s.scenario, Scenario::paper_non_static());
        let s = Settings::resolve(&args(&["--scenario", "static"]), file, None).unwrap();
        assert_eq!(s.scenario, Scenario::paper_static());
        assert!(
            Settings::resolve(
                &args(&["--scenario", "wobbly"]),
                SimFileConfig::default(),
                None
            )
            .is_err()
        );
    }

    #[test]
    fn bad_values_are_rejected_with_their_name() {
        let bad = |a: &[&str], env: Option<&str>| {
            Settings::resolve(&args(a), SimFileConfig::default(), env)
                .unwrap_err()
                .to_string()
        };
        assert!(bad(&["--rate", "0"], None).contains("--rate"));
        assert!(bad(&["--rate", "NaN"], None).contains("--rate"));
        assert!(bad(&["--robots", "0"], None).contains("robot"));
        assert!(bad(&["--wait-for-robots", "51"], None).contains("--wait-for-robots"));
        assert!(bad(&["--lockstep-timeout-ms", "0"], None).contains("timeout"));
        assert!(bad(&["--lockstep-timeout-ms", "18446744073709551615"], None).contains("timeout"));
        assert!(bad(&["--give-up-after-steps", "0"], None).contains("give-up"));
        assert!(bad(&["--start-timeout-s", "1e300"], None).contains("--start-timeout-s"));
        assert!(bad(&["--progress-s=-1"], None).contains("--progress-s"));
        assert!(bad(&["--rate", "1e-300"], None).contains("--rate"));
        assert!(bad(&[], Some("300")).contains("ROS_DOMAIN_ID"));
        assert!(bad(&[], Some("x")).contains("ROS_DOMAIN_ID"));
        assert!(bad(&["--namespace-prefix", "9lives"], None).contains("namespace"));
        assert!(SimFileConfig::from_toml("evaluation_s = \"long\"").is_err());
        assert!(
            SimFileConfig::from_toml("[world]\nrobotz = 3").is_err(),
            "world keys stay strict"
        );
        let file = SimFileConfig::from_toml("evaluation_s = 0.0").unwrap();
        assert!(Settings::resolve(&args(&[]), file, None).is_err());
    }

    #[test]
    fn prefixes_are_normalised() {
        assert_eq!(normalise_prefix("epuck").unwrap(), "/epuck");
        assert_eq!(normalise_prefix("/swarm/epuck").unwrap(), "/swarm/epuck");
        for bad in ["", "/", "a//b", "a__b", "a/", "a_", "é", "a b"] {
            assert!(normalise_prefix(bad).is_err(), "{bad:?}");
        }
        assert_eq!(domain_id_from(Some("")).unwrap(), 0);
        assert_eq!(domain_id_from(Some(" 42 ")).unwrap(), 42);
    }
}
