//! What the simulator node runs: its flags, the experiment's part it derives (world,
//! scenario, seed, clock), how it steps ([`Options`]), and the checked [`Settings`], which
//! `swarm launch` builds as a value from the same configuration.

use std::time::Duration;

use clap::{Parser, ValueEnum};
use epuck_interfaces::config::args::ExperimentArgs;
use epuck_interfaces::config::{EvaluationOrder, ExperimentConfig, SharedIntensity};
use epuck_interfaces::naming;
use epuck_interfaces::node_settings::{NodeSettings, SettingsError};
use epuck_interfaces::ros_args::RosOptions;
use epuck_interfaces::ros_params::{self, ParameterTable, Range};
use epuck_interfaces::schedule::Schedule;
use serde::Serialize;

use super::core::links::{OutTopic, reader_requirement};
use super::core::outbox;
use crate::{BetweenEvaluations, Scenario, WorldConfig};

/// The simulator's node name (in the root namespace: `/epuck_sim`).
pub const NODE_NAME: &str = "epuck_sim";

/// Lockstep: wall milliseconds the simulator waits for one step's commands unless told
/// otherwise (`swarm launch` has the same flag and default).
pub const DEFAULT_LOCKSTEP_TIMEOUT_MS: u64 = 200;

/// Wall seconds without a new match after the robots are connected before step 0 unless
/// told otherwise (`swarm launch` has the same flag and default), or a tenth of the time
/// they took to connect if that is longer. In one process every endpoint is in the
/// discovery database as soon as it exists, so robots count as connected while their
/// participant is still matching their links (the adapters' all-to-all particle states;
/// adapter to search node): at 500 robots the first 3 to 5 steps timed out for it, and
/// none with this wait (`--no-parameter-services`; BENCHMARKS.md, "Over DDS at scale").
pub const DEFAULT_SETTLE_S: f64 = 1.0;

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

/// How long the node runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum RunFor {
    /// The experiment's `iterations` (what `swarm launch` runs).
    Experiment,
    /// This many control steps.
    Steps(u64),
    /// Until interrupted.
    Endless,
}

/// How the node steps and what it writes: everything that is not the experiment. Built
/// from the flags by the binary, as a value by `swarm launch`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Options {
    /// Robot `i` lives under `{namespace_prefix}_{i}`, starting with `/`.
    pub namespace_prefix: String,
    pub mode: Mode,
    /// Real-time mode: simulated seconds per wall second.
    pub rate: f64,
    /// Lockstep: wall time to wait for a step's commands (the first step's: up to
    /// `start_timeout`).
    pub lockstep_timeout: Duration,
    /// Lockstep: stop waiting for a robot that missed this many steps in a row.
    pub give_up_after_steps: u32,
    pub answers_by: AnswersBy,
    /// Before step 0, wait until this many robots are connected (at most `start_timeout`).
    pub wait_for_robots: usize,
    /// Per-robot topics that must have readers for a robot to count as connected, e.g.
    /// `observation:2` (two readers); empty: `odom` or `observation`.
    pub wait_for_readers: Vec<String>,
    pub start_timeout: Duration,
    /// Once the robots waited for are connected, wait until this node has seen no new
    /// match for this long (within `start_timeout`): see [`DEFAULT_SETTLE_S`].
    pub settle: Duration,
    /// After the start wait, this much longer before step 0 (for tools started beside the
    /// simulator to discover the topics).
    pub start_delay: Duration,
    pub run_for: RunFor,
    /// A progress line on stderr this often (`None`: never).
    pub progress_every: Option<Duration>,
    /// Write per-robot topics that have no reader.
    pub publish_unread: bool,
    /// `/swarm/markers` every this many steps (0: never).
    pub markers_every_steps: u64,
    /// Read `cmd_vel` best effort.
    pub best_effort_commands: bool,
    /// Print the summary as one JSON line on stdout at exit too.
    pub summary_json: bool,
    /// Offer the ROS parameter services (12 DDS endpoints and a `/parameter_events`
    /// writer).
    pub parameter_services: bool,
    /// Logging and `use_sim_time` from `--ros-args`.
    pub ros: RosOptions,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            namespace_prefix: format!("/{}", naming::DEFAULT_PREFIX),
            mode: Mode::Lockstep,
            rate: 1.0,
            lockstep_timeout: Duration::from_millis(DEFAULT_LOCKSTEP_TIMEOUT_MS),
            give_up_after_steps: 5,
            answers_by: AnswersBy::SourceTime,
            wait_for_robots: 0,
            wait_for_readers: Vec::new(),
            start_timeout: Duration::from_secs(30),
            settle: Duration::from_secs_f64(DEFAULT_SETTLE_S),
            start_delay: Duration::ZERO,
            run_for: RunFor::Experiment,
            progress_every: Some(Duration::from_secs(5)),
            publish_unread: false,
            markers_every_steps: outbox::MARKER_PERIOD_STEPS,
            best_effort_commands: false,
            summary_json: false,
            parameter_services: true,
            ros: RosOptions::default(),
        }
    }
}

/// Command line of `epuck_sim_node`.
#[derive(Debug, Clone, Parser)]
#[command(
    name = "epuck_sim_node",
    about = "The e-puck swarm simulator as a ROS 2 node: owns the world and /clock, publishes \
             per-robot odom, intensity, ps0..ps7, relative_localisation and observation under \
             /<prefix>_<i> and the TF tree, and subscribes to each robot's cmd_vel.",
    after_help = "The experiment (world, scenario, seed, evaluation length, iterations) comes \
                  from --config and the flags that override it, as for `swarm launch`; the \
                  world's seed is derived from the master seed --seed as the in-process run \
                  derives it. ROS_DOMAIN_ID is read from the environment (default 0)."
)]
pub struct Args {
    #[command(flatten)]
    pub experiment: ExperimentArgs,
    /// Robot `i` lives under the namespace `<prefix>_<i>`; a leading `/` is implied.
    #[arg(long, default_value = naming::DEFAULT_PREFIX)]
    pub namespace_prefix: String,
    #[arg(long, value_enum, default_value_t = Options::default().mode)]
    pub mode: Mode,
    /// Real-time mode: simulated seconds per wall second (1.0 = real time).
    #[arg(long, default_value_t = Options::default().rate)]
    pub rate: f64,
    /// Lockstep: wall milliseconds to wait for the commands of one step before stepping
    /// with the last commands of the late robots (the first step waits up to the start
    /// timeout).
    #[arg(long, default_value_t = DEFAULT_LOCKSTEP_TIMEOUT_MS)]
    pub lockstep_timeout_ms: u64,
    /// Lockstep: stop waiting for a robot that missed this many steps in a row (its
    /// controller went away, or it only publishes now and then); its next command brings
    /// it back.
    #[arg(long, default_value_t = Options::default().give_up_after_steps)]
    pub give_up_after_steps: u32,
    /// Lockstep: what counts as the answer to a step.
    #[arg(long, value_enum, default_value_t = Options::default().answers_by)]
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
    #[arg(long, default_value_t = Options::default().start_timeout.as_secs_f64())]
    pub start_timeout_s: f64,
    /// With `--wait-for-robots`: once they are connected, wait until this many wall seconds
    /// (or a tenth of the time they took to connect, if longer) pass without a new match of
    /// DDS endpoints (within `--start-timeout-s`), so that every link of a robot is matched
    /// before the first step (0: start at once).
    #[arg(long, default_value_t = DEFAULT_SETTLE_S)]
    pub settle_s: f64,
    /// After the start wait, wait this many wall seconds more before the first step (for
    /// tools started beside the simulator to discover the topics).
    #[arg(long, default_value_t = 0.0)]
    pub start_after_s: f64,
    /// Stop after this many steps (default: after the experiment's iterations).
    #[arg(long, conflicts_with = "endless")]
    pub steps: Option<u64>,
    /// Run until interrupted instead of stopping after the experiment's iterations.
    #[arg(long)]
    pub endless: bool,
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
    /// Write `/swarm/markers` (RViz) every this many control steps of sim time (0: never);
    /// counted in steps, so a recording does not depend on how fast the run went.
    #[arg(long, default_value_t = Options::default().markers_every_steps)]
    pub markers_every_steps: u64,
    /// Read `cmd_vel` best effort (matches best-effort publishers too, sends no
    /// acknowledgements); default reliable, as rclpy and the e-puck driver publish.
    #[arg(long)]
    pub best_effort_commands: bool,
    /// Do not offer the ROS parameter services (`ros2 param`: the node's settings,
    /// read-only).
    #[arg(long)]
    pub no_parameter_services: bool,
}

/// At most a year: longer waits are surely mistakes, and `Instant + Duration` must not
/// overflow.
const LONGEST: Duration = Duration::from_secs(366 * 86_400);

/// `v` seconds as a duration from 0 to a year, or an error naming `flag`.
fn seconds(flag: &str, v: f64) -> Result<Duration, SettingsError> {
    Duration::try_from_secs_f64(v)
        .ok()
        .filter(|d| *d <= LONGEST)
        .ok_or_else(|| {
            SettingsError::Invalid(format!(
                "{flag} must be a duration from 0 s to a year, got {v}"
            ))
        })
}

impl Args {
    /// The flags' [`Options`], checked.
    pub fn options(&self) -> Result<Options, SettingsError> {
        if !(1..=3_600_000).contains(&self.lockstep_timeout_ms) {
            return Err(SettingsError::invalid(
                "--lockstep-timeout-ms must be from 1 to 3600000 (an hour)",
            ));
        }
        let progress = seconds("--progress-s", self.progress_s)?;
        Ok(Options {
            namespace_prefix: naming::normalise_prefix(&self.namespace_prefix)
                .map_err(SettingsError::Invalid)?,
            mode: self.mode,
            rate: self.rate,
            lockstep_timeout: Duration::from_millis(self.lockstep_timeout_ms),
            give_up_after_steps: self.give_up_after_steps,
            answers_by: self.answers_by,
            wait_for_robots: self.wait_for_robots,
            wait_for_readers: self.wait_for_readers.clone(),
            start_timeout: seconds("--start-timeout-s", self.start_timeout_s)?,
            settle: seconds("--settle-s", self.settle_s)?,
            start_delay: seconds("--start-after-s", self.start_after_s)?,
            run_for: match (self.steps, self.endless) {
                (Some(n), _) => RunFor::Steps(n),
                (None, true) => RunFor::Endless,
                (None, false) => RunFor::Experiment,
            },
            progress_every: (!progress.is_zero()).then_some(progress),
            publish_unread: self.publish_unread,
            markers_every_steps: self.markers_every_steps,
            best_effort_commands: self.best_effort_commands,
            summary_json: self.summary_json,
            parameter_services: !self.no_parameter_services,
            ros: RosOptions::default(),
        })
    }
}

/// Everything the node needs, checked.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Settings {
    /// The experiment's world (`world.robots` robots).
    pub world: WorldConfig,
    pub scenario: Scenario,
    /// The world's seed, derived from the master seed ([`ExperimentConfig::world_seed`]).
    pub world_seed: u64,
    /// Control steps per evaluation (as the in-process run rounds them).
    pub steps_per_evaluation: u64,
    pub between_evaluations: BetweenEvaluations,
    /// The experiment's PSO iterations and the order of their two evaluations: with the
    /// three fields above, the experiment's [`Schedule`] ([`Settings::schedule`]).
    pub iterations: usize,
    pub evaluation_order: EvaluationOrder,
    /// Stop after this many steps (`None`: when interrupted).
    pub steps: Option<u64>,
    pub options: Options,
    /// Real-time mode: wall time per step, `control_step_s / rate`.
    pub realtime_period: Duration,
    pub domain_id: u16,
    /// A recorder in this process (`swarm launch --record`), handed every message of the
    /// topics it records; not a setting of the node, so not serialised.
    #[serde(skip)]
    pub tap: Option<epuck_interfaces::dds::Tap>,
}

impl Settings {
    /// The simulator for `experiment` (validated), stepping as `options` say, on DDS domain
    /// `domain_id`.
    pub fn new(
        experiment: &ExperimentConfig,
        options: Options,
        domain_id: u16,
    ) -> Result<Self, SettingsError> {
        experiment.validate()?;
        let shared = match experiment.model.controller.shared_intensity {
            SharedIntensity::LatestSample => None,
            SharedIntensity::StepEnd => Some("step_end"),
            SharedIntensity::StepMean => Some("step_mean"),
        };
        if let Some(shared) = shared {
            // The search node would have to publish what it shares, and the lockstep to
            // order it before the next step's relative localisation: not built yet.
            return Err(SettingsError::Invalid(format!(
                "model.controller.shared_intensity = {shared} runs in process only (swarm \
                 adapt, evaluate, reproduce, sensitivity); the simulator node's relative \
                 localisation shares every robot's latest sample (latest_sample)"
            )));
        }
        let o = &options;
        if !(o.rate.is_finite() && o.rate > 0.0) {
            return Err(SettingsError::Invalid(format!(
                "--rate must be finite and > 0, got {}",
                o.rate
            )));
        }
        if o.give_up_after_steps == 0 {
            return Err(SettingsError::invalid(
                "--give-up-after-steps must be at least 1",
            ));
        }
        let robots = experiment.world.robots;
        if o.wait_for_robots > robots {
            return Err(SettingsError::Invalid(format!(
                "--wait-for-robots {} exceeds the {robots} robots",
                o.wait_for_robots
            )));
        }
        if let Some(bad) = o
            .wait_for_readers
            .iter()
            .find(|t| reader_requirement(t).is_none_or(|(name, _)| OutTopic::named(name).is_none()))
        {
            return Err(SettingsError::Invalid(format!(
                "--wait-for-readers: {bad:?} is not a per-robot topic of the simulator ({})",
                OutTopic::all()
                    .map(OutTopic::base_name)
                    .collect::<Vec<_>>()
                    .join(", ")
            )));
        }
        let realtime_period = seconds(
            "control_step_s / --rate",
            experiment.world.control_step_s / o.rate,
        )?;
        let steps = match o.run_for {
            RunFor::Experiment => Some(
                (experiment.iterations as u64)
                    .checked_mul(experiment.steps_per_iteration())
                    .ok_or_else(|| {
                        SettingsError::invalid("the experiment's iterations are too many steps")
                    })?,
            ),
            RunFor::Steps(n) => Some(n),
            RunFor::Endless => None,
        };
        Ok(Self {
            world: experiment.world.clone(),
            scenario: experiment.scenario.clone(),
            world_seed: experiment.world_seed(),
            steps_per_evaluation: experiment.steps_per_evaluation(),
            between_evaluations: experiment.between_evaluations,
            iterations: experiment.iterations,
            evaluation_order: experiment.pso.evaluation_order,
            steps,
            options,
            realtime_period,
            domain_id,
            tap: None,
        })
    }

    pub fn robots(&self) -> usize {
        self.world.robots
    }

    /// The experiment's clock, the one the in-process drivers follow too.
    pub fn schedule(&self) -> Result<Schedule, String> {
        Schedule::new(
            self.steps_per_evaluation,
            self.iterations,
            self.evaluation_order,
            self.between_evaluations,
            self.scenario.clone(),
        )
        .map_err(|e| e.to_string())
    }

    /// Namespace of robot `i`, e.g. `/epuck_7`.
    pub fn robot_namespace(&self, i: usize) -> String {
        naming::robot_namespace(&self.options.namespace_prefix, i)
    }
}

/// The binary's settings ([`NodeSettings::from_args`]): the flags, the experiment they name,
/// `ROS_DOMAIN_ID`, and what `--ros-args` may say to the simulator: it is `/epuck_sim` in the
/// root namespace and takes no ROS parameter (`use_sim_time` is accepted and changes
/// nothing).
impl NodeSettings for Settings {
    type Args = Args;
    const EXE: &'static str = "epuck_sim_node";
    const NODE_NAME: &'static str = NODE_NAME;

    fn experiment_args(args: &Args) -> &ExperimentArgs {
        &args.experiment
    }

    fn from_flags(
        args: &Args,
        experiment: &ExperimentConfig,
        namespace: Option<&str>,
        domain_id: u16,
    ) -> Result<Self, SettingsError> {
        if namespace.is_some_and(|ns| ns != "/") {
            return Err(SettingsError::RosArgs(
                "the simulator runs in the root namespace (robots are /<prefix>_<i>: \
                 --namespace-prefix)"
                    .into(),
            ));
        }
        Self::new(experiment, args.options()?, domain_id)
    }

    /// The simulator is `/epuck_sim`; its robots live in namespaces of their own.
    fn namespace(&self) -> &str {
        "/"
    }

    fn domain_id(&self) -> u16 {
        self.domain_id
    }

    fn ros_options(&self) -> &RosOptions {
        &self.options.ros
    }

    fn ros_options_mut(&mut self) -> &mut RosOptions {
        &mut self.options.ros
    }

    fn parameter_services(&self) -> bool {
        self.options.parameter_services
    }

    /// The node's ROS parameters: every setting (world, scenario, seed, stepping), all
    /// read-only: a world, a clock or a stepping protocol that changed under the running
    /// swarm would no longer be the experiment its `launch.json` and `iterations.csv`
    /// describe; and `use_sim_time`.
    fn ros_parameters(&self) -> Result<ParameterTable, String> {
        let mut declared = ros_params::settings_parameters(self, &["options.ros"], Self::EXE)?;
        let max_robots = i64::try_from(epuck_interfaces::config::limits::MAX_ROBOTS)
            .map_err(|e| e.to_string())?;
        for d in &mut declared {
            match d.name.as_str() {
                "world.robots" => d.range = Range::integer(1, max_robots),
                "options.give_up_after_steps" => d.range = Range::integer(1, u32::MAX.into()),
                _ => {}
            }
        }
        declared.push(ros_params::use_sim_time(self.options.ros.use_sim_time));
        ParameterTable::new(declared)
    }

    fn summary_on_stdout(&self) -> bool {
        self.options.summary_json
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use epuck_interfaces::paper;
    use epuck_interfaces::ros_args::RosArgs;

    fn settings(extra: &[&str]) -> Result<Settings, String> {
        let args =
            Args::try_parse_from(std::iter::once("epuck_sim_node").chain(extra.iter().copied()))
                .map_err(|e| e.to_string())?;
        Settings::from_args(&args, &RosArgs::default(), None).map_err(|e| e.to_string())
    }

    #[test]
    fn defaults_are_the_papers() {
        let s = settings(&[]).unwrap();
        let e = ExperimentConfig::default();
        assert_eq!(s.robots(), paper::ROBOTS);
        assert_eq!(s.steps_per_evaluation, 1875);
        assert_eq!(s.scenario, Scenario::paper_static());
        assert_eq!(s.world_seed, e.world_seed());
        assert_eq!(s.steps, Some(100 * 2 * 1875));
        assert_eq!(s.options, Options::default());
        assert_eq!(s.robot_namespace(7), "/epuck_7");
        assert_eq!(s.domain_id, 0);
        assert_eq!(Settings::new(&e, Options::default(), 0).unwrap(), s);
    }

    #[test]
    fn flags_override_the_experiment_and_say_how_long() {
        let s = settings(&["--robots", "5", "--seed", "9", "--scenario", "non-static"]).unwrap();
        assert_eq!(s.robots(), 5);
        assert_eq!(
            s.world_seed,
            ExperimentConfig {
                seed: 9,
                ..ExperimentConfig::default()
            }
            .world_seed()
        );
        assert_eq!(s.scenario, Scenario::paper_non_static());
        assert_eq!(settings(&["--steps", "75"]).unwrap().steps, Some(75));
        assert_eq!(settings(&["--endless"]).unwrap().steps, None);
        assert_eq!(
            settings(&["--iterations", "3", "--evaluation-s", "60"])
                .unwrap()
                .steps,
            Some(3 * 2 * 938) // 60 / 0.064 = 937.5, rounded
        );
    }

    /// Every setting is a read-only ROS parameter holding the value in force; ranges come
    /// from the settings' limits.
    #[test]
    fn ros_parameters_mirror_the_settings_read_only() {
        use ros2_client::ParameterValue;
        let s = settings(&["--robots", "5", "--lockstep-timeout-ms", "300"]).unwrap();
        let t = s.ros_parameters().unwrap();
        assert_eq!(t.value("world.robots"), Some(&ParameterValue::Integer(5)));
        assert_eq!(
            t.value("options.lockstep_timeout_s"),
            Some(&ParameterValue::Double(0.3))
        );
        assert_eq!(
            t.value("world_seed"),
            Some(&ParameterValue::String(s.world_seed.to_string()))
        );
        assert_eq!(
            t.declared("world.robots").unwrap().range,
            Range::integer(1, epuck_interfaces::config::limits::MAX_ROBOTS as i64)
        );
        assert!(t.names().all(|n| t.declared(n).unwrap().read_only));
        assert!(
            t.check("world.robots", ParameterValue::Integer(6))
                .unwrap_err()
                .contains("read-only")
        );
    }

    #[test]
    fn choices_the_node_does_not_implement_are_refused() {
        let mut e = ExperimentConfig::default();
        e.model.controller.shared_intensity = SharedIntensity::StepMean;
        let err = Settings::new(&e, Options::default(), 0).unwrap_err();
        assert!(matches!(err, SettingsError::Invalid(_)), "{err}");
        let err = err.to_string();
        assert!(err.contains("shared_intensity = step_mean"), "{err}");
        assert!(err.contains("in process only"), "{err}");
    }

    #[test]
    fn bad_values_are_rejected_with_their_name() {
        let bad = |a: &[&str]| settings(a).unwrap_err();
        assert!(bad(&["--rate", "0"]).contains("--rate"));
        assert!(bad(&["--rate", "NaN"]).contains("--rate"));
        assert!(bad(&["--rate", "1e-300"]).contains("--rate"));
        assert!(bad(&["--robots", "0"]).contains("world.robots"));
        assert!(bad(&["--wait-for-robots", "51"]).contains("--wait-for-robots"));
        assert!(bad(&["--wait-for-readers", "odometry"]).contains("--wait-for-readers"));
        assert!(bad(&["--lockstep-timeout-ms", "0"]).contains("timeout"));
        assert!(bad(&["--lockstep-timeout-ms", "18446744073709551615"]).contains("timeout"));
        assert!(bad(&["--give-up-after-steps", "0"]).contains("give-up"));
        assert!(bad(&["--start-timeout-s", "1e300"]).contains("--start-timeout-s"));
        assert!(bad(&["--progress-s=-1"]).contains("--progress-s"));
        assert!(bad(&["--namespace-prefix", "9lives"]).contains("namespace"));
        assert!(bad(&["--scenario", "wobbly"]).contains("scenario"));
        assert!(bad(&["--evaluation-s", "0"]).contains("evaluation_s"));
        let args = Args::try_parse_from(["x"]).unwrap();
        let e = Settings::from_args(&args, &RosArgs::default(), Some("300")).unwrap_err();
        assert!(matches!(e, SettingsError::DomainId(_)), "{e}");
        assert!(e.to_string().contains("ROS_DOMAIN_ID"));
        let (_, ros) = epuck_interfaces::ros_args::split(
            ["x", "--ros-args", "-p", "gain:=1"].map(std::ffi::OsString::from),
        )
        .unwrap();
        let e = Settings::from_args(&args, &ros, None).unwrap_err();
        assert!(matches!(e, SettingsError::RosArgs(_)), "{e}");
        assert!(e.to_string().contains("gain"));
        let (_, ros) = epuck_interfaces::ros_args::split(
            ["x", "--ros-args", "-r", "__ns:=/lab"].map(std::ffi::OsString::from),
        )
        .unwrap();
        let e = Settings::from_args(&args, &ros, None).unwrap_err();
        assert!(matches!(e, SettingsError::RosArgs(_)), "{e}");
        assert!(e.to_string().contains("root namespace"));
        let (_, ros) = epuck_interfaces::ros_args::split(
            ["x", "--ros-args", "-r", "__ns:=/"].map(std::ffi::OsString::from),
        )
        .unwrap();
        assert!(
            Settings::from_args(&args, &ros, None).is_ok(),
            "the root is fine"
        );
    }
}
