//! What a search node runs: its flags, the experiment's part it derives (the controller
//! and the master seed), how it gets its parameters ([`Options`]), and the checked
//! [`Settings`], which `swarm launch` builds as a value from the same configuration.

use std::time::Duration;

use clap::Parser;
use epuck_interfaces::config::ExperimentConfig;
use epuck_interfaces::config::args::ExperimentArgs;
use epuck_interfaces::naming;
use epuck_interfaces::node_settings::{NodeSettings, SettingsError};
use epuck_interfaces::ros_args::{ParamValue, RobotArgs, RosOptions};
use epuck_interfaces::ros_params::{self, Declared, ParameterTable, Range};
use ros2_client::ParameterValue;
use serde::Serialize;

use super::core::ParameterSource;
use crate::strategy::RobotContext;
use crate::{ControllerConfig, SearchParams};
use epuck_interfaces::config::{StrategiesConfig, StrategyParams};

/// Name of every search node (in its robot's namespace: `/epuck_7/epuck_search`).
pub const NODE_NAME: &str = "epuck_search";

/// Wall seconds an answer waits for the adapter's next assignment by default: long enough
/// for a particle exchange on a loaded machine, short enough that a vanished adapter costs
/// little.
pub const DEFAULT_PARAMETER_WAIT_S: f64 = 1.0;

/// How the node gets its parameters and serves them: everything that is not the
/// experiment. Built from the flags by the binary, as a value by `swarm launch`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Options {
    /// Robots live under `{namespace_prefix}_{i}`, starting with `/`.
    pub namespace_prefix: String,
    pub source: ParameterSource,
    /// Parameters before the first assignment (with [`ParameterSource::Fixed`], until
    /// changed), by name; the strategy's others start at the centre of their ranges, as the
    /// in-process run starts ([`Settings::initial`]).
    pub initial: Vec<(String, f64)>,
    /// How long an answer waits for the adapter's next assignment.
    pub parameter_wait: Duration,
    /// Offer the ROS parameter services (13 DDS endpoints more per node).
    pub parameter_services: bool,
    /// Read `observation` best effort (for a simulator in the same participant).
    pub best_effort_inputs: bool,
    /// Logging and `use_sim_time` from `--ros-args`.
    pub ros: RosOptions,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            namespace_prefix: format!("/{}", naming::DEFAULT_PREFIX),
            source: ParameterSource::Adapter,
            initial: Vec::new(),
            parameter_wait: Duration::from_secs_f64(DEFAULT_PARAMETER_WAIT_S),
            parameter_services: true,
            best_effort_inputs: false,
            ros: RosOptions::default(),
        }
    }
}

/// Command line of `epuck_search_node`.
#[derive(Debug, Clone, Parser)]
#[command(
    name = "epuck_search_node",
    about = "One e-puck's search controller as a ROS 2 node (the chemotaxis of paper §3 or \
             another strategy, model.controller.strategy): reads <ns>/observation, writes \
             <ns>/cmd_vel, takes its parameters from <ns>/search_parameters (its PSO adapter) \
             or from ROS parameters.",
    after_help = "The controller's settings, its strategy and the master seed come from \
                  --config and the flags that override it, as for `swarm launch`. ROS \
                  parameters (double): the strategy's parameters (`swarm config` lists them; \
                  the chemotaxis': step_size_m, rl_range_m, cw_limit_rad, ccw_limit_rad); `ros2 \
                  param set` or an rclpy parameter client changes them at once (until the \
                  adapter's next assignment). ROS_DOMAIN_ID is read from the environment \
                  (default 0)."
)]
pub struct Args {
    #[command(flatten)]
    pub robot: RobotArgs,
    #[command(flatten)]
    pub experiment: ExperimentArgs,
    #[arg(long, value_enum, default_value_t = Options::default().source)]
    pub parameter_source: ParameterSource,
    /// Parameters before the first assignment (and, with `--parameter-source fixed`,
    /// until changed): STEP_SIZE in metres [default: the centre of the PSO's ranges] (the
    /// chemotaxis and the random walk).
    #[arg(long)]
    pub step_size_m: Option<f64>,
    /// RL_RANGE in metres.
    #[arg(long)]
    pub rl_range_m: Option<f64>,
    /// CW_LIMIT in radians.
    #[arg(long)]
    pub cw_limit_rad: Option<f64>,
    /// CCW_LIMIT in radians.
    #[arg(long)]
    pub ccw_limit_rad: Option<f64>,
    /// Any parameter of the strategy by name, e.g. `--param exponent=2.2` (repeatable).
    #[arg(long = "param", value_name = "NAME=VALUE", value_parser = parse_param)]
    pub params: Vec<(String, f64)>,
    /// Wall seconds an answer waits for the adapter's next parameters before it is given
    /// with the old ones.
    #[arg(long, default_value_t = DEFAULT_PARAMETER_WAIT_S)]
    pub parameter_wait_s: f64,
    /// Do not offer the ROS parameter services.
    #[arg(long)]
    pub no_parameter_services: bool,
    /// Read `observation` best effort instead of reliable (for a simulator in the same
    /// process: half the DDS traffic; across processes early samples would be lost).
    #[arg(long)]
    pub best_effort_inputs: bool,
}

impl Args {
    /// The flags' [`Options`], checked.
    pub fn options(&self) -> Result<Options, SettingsError> {
        let named = [
            ("step_size_m", self.step_size_m),
            ("rl_range_m", self.rl_range_m),
            ("cw_limit_rad", self.cw_limit_rad),
            ("ccw_limit_rad", self.ccw_limit_rad),
        ];
        let mut initial: Vec<(String, f64)> = named
            .into_iter()
            .filter_map(|(name, v)| v.map(|v| (name.to_string(), v)))
            .collect();
        for (name, value) in &self.params {
            if initial.iter().any(|(n, _)| n == name) {
                return Err(SettingsError::Invalid(format!(
                    "parameter {name} is given twice (--param and --{} or --param twice)",
                    name.replace('_', "-")
                )));
            }
            initial.push((name.clone(), *value));
        }
        let parameter_wait = Duration::try_from_secs_f64(self.parameter_wait_s)
            .ok()
            .filter(|d| *d <= Duration::from_secs(3600))
            .ok_or_else(|| {
                SettingsError::Invalid(format!(
                    "--parameter-wait-s must be from 0 to 3600 s, got {}",
                    self.parameter_wait_s
                ))
            })?;
        Ok(Options {
            namespace_prefix: naming::normalise_prefix(&self.robot.namespace_prefix)
                .map_err(SettingsError::Invalid)?,
            source: self.parameter_source,
            initial,
            parameter_wait,
            parameter_services: !self.no_parameter_services,
            best_effort_inputs: self.best_effort_inputs,
            ros: RosOptions::default(),
        })
    }
}

/// Everything one search node needs, checked.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Settings {
    pub robot_id: usize,
    /// e.g. `/epuck_7`.
    pub namespace: String,
    /// The experiment's controller ([`ExperimentConfig::controller_config`]); its
    /// `choices.strategy` is the strategy the node runs.
    pub controller: ControllerConfig,
    /// The strategies' fixed settings (`[strategies]`).
    pub strategies: StrategiesConfig,
    /// The parameters before the first assignment: the centre of the strategy's ranges,
    /// with the values of `options.initial`; checked.
    pub initial: StrategyParams,
    /// Which robot of which swarm in which arena (a strategy may depend on it: the sweep's
    /// strip); from the experiment.
    #[serde(skip)]
    pub robot: RobotContext,
    /// The experiment's master seed (the controller's stream is `seeds::derive(seed,
    /// Controller, robot_id)`, as in the in-process run).
    pub seed: u64,
    pub options: Options,
    pub domain_id: u16,
    /// A recorder in this process (`swarm launch --record`); not a setting, not serialised.
    #[serde(skip)]
    pub tap: Option<epuck_interfaces::dds::Tap>,
}

impl Settings {
    /// Robot `robot_id`'s search node in `experiment` (validated).
    pub fn for_robot(
        experiment: &ExperimentConfig,
        robot_id: usize,
        options: Options,
        domain_id: u16,
    ) -> Result<Self, SettingsError> {
        experiment.validate()?;
        if robot_id >= experiment.world.robots {
            return Err(SettingsError::Invalid(format!(
                "robot id {robot_id} is not in a swarm of {} (world.robots)",
                experiment.world.robots
            )));
        }
        let controller = experiment.controller_config();
        let initial = initial_params(experiment, &options.initial)?;
        Ok(Self {
            robot_id,
            namespace: naming::robot_namespace(&options.namespace_prefix, robot_id),
            controller,
            strategies: experiment.strategies,
            initial,
            robot: RobotContext::of(experiment, robot_id),
            seed: experiment.seed,
            options,
            domain_id,
            tap: None,
        })
    }
}

/// The binary's settings ([`NodeSettings::from_args`]): the flags, the experiment they name,
/// `ROS_DOMAIN_ID`, then what `ros2 launch` / `ros2 run` passed: the namespace (`__ns`) and
/// the strategy's parameters from parameter files and `-p` (`use_sim_time` is accepted and
/// has no effect: observations carry their own stamps). Other parameter names are errors.
impl NodeSettings for Settings {
    type Args = Args;
    const EXE: &'static str = "epuck_search_node";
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
        let mut s = Self::for_robot(experiment, args.robot.robot_id, args.options()?, domain_id)?;
        if let Some(ns) = namespace {
            s.namespace = ns.to_string();
        }
        Ok(s)
    }

    fn namespace(&self) -> &str {
        &self.namespace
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

    /// The node's ROS parameters: the strategy's parameters in force (writable, from the
    /// next observation on, until the adapter's next assignment; their range is what
    /// [`StrategyParams::validate`] accepts), `use_sim_time`, and every other setting,
    /// read-only (a controller, seed or namespace cannot change under a running node).
    fn ros_parameters(&self) -> Result<ParameterTable, String> {
        let mut declared = ros_params::settings_parameters(
            self,
            &["options.initial", "initial", "options.ros"],
            Self::EXE,
        )?;
        let specs = self.initial.strategy().params();
        for (spec, &value) in specs.iter().zip(self.initial.values()) {
            declared.push(
                Declared::writable(
                    spec.name,
                    ParameterValue::Double(value),
                    &format!(
                        "{} ({}); the value in force (the adapter's assignment or the last \
                         set), a set applies from the next observation until the adapter's \
                         next assignment",
                        spec.about, spec.unit
                    ),
                )
                .with_range(Range::double(SearchParams::MIN_VALUE, f64::INFINITY))
                .with_constraints(spec.valid),
            );
        }
        declared.push(ros_params::use_sim_time(self.options.ros.use_sim_time));
        let (initial, strategies) = (self.initial.clone(), self.strategies);
        Ok(
            ParameterTable::new(declared)?.with_validator(Box::new(move |name, value| {
                check_param(&initial, &strategies, name, value)
            })),
        )
    }

    /// One of the strategy's parameters, the initial value (checked with the others once
    /// all are in); the other settings are read-only.
    fn set_ros_parameter(&mut self, name: &str, value: &ParamValue) -> Result<(), SettingsError> {
        let names = param_names(&self.initial);
        let Some(k) = names.iter().position(|n| *n == name) else {
            let declared = self
                .ros_parameters()
                .map_err(SettingsError::Invalid)?
                .declared(name)
                .is_some();
            let why = if declared {
                "it is read-only: it mirrors the node's flags and --config, use those"
            } else {
                "this node has no such parameter"
            };
            return Err(SettingsError::RosArgs(format!(
                "ROS parameter {name:?} cannot be set: {why} (writable: {})",
                names.join(", ")
            )));
        };
        let v = value.as_f64().ok_or_else(|| {
            SettingsError::RosArgs(format!(
                "ROS parameter {name} must be a number, got {value:?}"
            ))
        })?;
        self.initial = self
            .initial
            .with_value(k, v)
            .map_err(SettingsError::invalid)?;
        Ok(())
    }

    fn check(&self) -> Result<(), SettingsError> {
        self.initial
            .validate(&self.strategies)
            .map_err(SettingsError::invalid)
    }
}

fn param_names(p: &StrategyParams) -> Vec<&'static str> {
    p.strategy().params().iter().map(|s| s.name).collect()
}

/// The parameters a node of `experiment` starts with: the centre of its strategy's ranges
/// (where the in-process run starts its controllers), with `overrides` by name; checked.
fn initial_params(
    experiment: &ExperimentConfig,
    overrides: &[(String, f64)],
) -> Result<StrategyParams, SettingsError> {
    let space = experiment.search_space();
    let mut p = space
        .scale(&vec![0.5; space.len()])
        .map_err(SettingsError::invalid)?;
    let names = param_names(&p);
    for (name, value) in overrides {
        let k = names.iter().position(|n| n == name).ok_or_else(|| {
            SettingsError::Invalid(format!(
                "strategy {} has no parameter {name} (its parameters: {})",
                p.strategy().name(),
                names.join(", ")
            ))
        })?;
        p = p.with_value(k, *value).map_err(SettingsError::invalid)?;
    }
    p.validate(&experiment.strategies)
        .map_err(SettingsError::invalid)?;
    Ok(p)
}

/// `NAME=VALUE` of `--param`.
fn parse_param(s: &str) -> Result<(String, f64), String> {
    let (name, value) = s
        .split_once('=')
        .ok_or_else(|| format!("expected NAME=VALUE, got {s:?}"))?;
    let value: f64 = value
        .trim()
        .parse()
        .map_err(|e| format!("{name}: {value:?} is not a number ({e})"))?;
    Ok((name.trim().to_string(), value))
}

/// Checks one of the strategy's parameters on its own, with the others as in `current`, as
/// [`StrategyParams::validate`] would (the set as a whole is checked again on use); other
/// names pass (the table's own rules apply to them).
pub fn check_param(
    current: &StrategyParams,
    settings: &StrategiesConfig,
    name: &str,
    value: &ParameterValue,
) -> Result<(), String> {
    let Some(k) = param_names(current).iter().position(|n| *n == name) else {
        return Ok(());
    };
    let ParameterValue::Double(v) = value else {
        return Err(format!("{name} must be a double"));
    };
    current
        .with_value(k, *v)
        .and_then(|p| p.validate(settings))
        .map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::PARAM_NAMES;

    fn settings(extra: &[&str], ros: &[&str]) -> Result<Settings, String> {
        let mut argv = vec!["epuck_search_node", "--robot-id", "3"];
        argv.extend_from_slice(extra);
        let a = Args::try_parse_from(argv).map_err(|e| e.to_string())?;
        let (_, ros) = epuck_interfaces::ros_args::split(
            std::iter::once("x")
                .chain(ros.iter().copied())
                .map(std::ffi::OsString::from),
        )?;
        Settings::from_args(&a, &ros, None).map_err(|e| e.to_string())
    }

    #[test]
    fn defaults_and_bad_values() {
        let s = settings(&[], &[]).unwrap();
        assert_eq!(s.namespace, "/epuck_3");
        assert_eq!(s.options, Options::default());
        assert_eq!(s.controller, ControllerConfig::default());
        assert_eq!(s.seed, ExperimentConfig::default().seed);
        assert_eq!(
            s,
            Settings::for_robot(&ExperimentConfig::default(), 3, Options::default(), 0).unwrap()
        );
        assert!(
            settings(&["--step-size-m", "0"], &[])
                .unwrap_err()
                .contains("step_size_m")
        );
        assert!(
            settings(&["--rl-range-m", "nan"], &[])
                .unwrap_err()
                .contains("rl_range_m")
        );
        assert!(settings(&["--parameter-wait-s", "-1"], &[]).is_err());
        assert!(
            settings(&["--namespace-prefix", "9x"], &[])
                .unwrap_err()
                .contains("namespace")
        );
        assert!(
            settings(&["--robots", "3"], &[])
                .unwrap_err()
                .contains("robot id 3")
        );
    }

    #[test]
    fn ros_arguments_set_namespace_and_parameters() {
        let s = settings(
            &[],
            &[
                "--ros-args",
                "-r",
                "__ns:=/lab_3",
                "-p",
                "step_size_m:=0.2",
                "-p",
                "use_sim_time:=true",
            ],
        )
        .unwrap();
        assert_eq!(s.namespace, "/lab_3");
        assert_eq!(s.initial.get("step_size_m"), Some(0.2));
        assert!(
            settings(&[], &["--ros-args", "-p", "gain:=2"])
                .unwrap_err()
                .contains("gain")
        );
        assert!(settings(&[], &["--ros-args", "-p", "rl_range_m:=-1.0"]).is_err());
    }

    /// The four search parameters are writable, with the range `SearchParams::validate`
    /// accepts; every other setting is read-only, and cannot be given with `-p` either.
    #[test]
    fn ros_parameters_four_writable_the_rest_read_only() {
        let s = settings(&["--step-size-m", "0.3"], &[]).unwrap();
        let t = s.ros_parameters().unwrap();
        for name in PARAM_NAMES {
            let d = t.declared(name).unwrap();
            assert!(!d.read_only, "{name}");
            assert_eq!(
                d.range,
                Range::double(SearchParams::MIN_VALUE, f64::INFINITY)
            );
        }
        assert_eq!(t.value("step_size_m"), Some(&ParameterValue::Double(0.3)));
        assert_eq!(t.value("robot_id"), Some(&ParameterValue::Integer(3)));
        assert_eq!(t.value("seed"), Some(&ParameterValue::String("1".into())));
        assert!(t.declared("controller.control_step_s").unwrap().read_only);
        assert!(t.declared("options.initial.step_size_m").is_none());
        let e = t
            .check("step_size_m", ParameterValue::Double(0.0))
            .unwrap_err();
        assert!(e.contains("step_size_m"), "{e}");
        assert!(
            t.check("seed", ParameterValue::String("2".into()))
                .unwrap_err()
                .contains("read-only")
        );
        let e = settings(&[], &["--ros-args", "-p", "controller.control_step_s:=0.1"]).unwrap_err();
        assert!(e.contains("read-only"), "{e}");
    }

    #[test]
    fn the_experiment_file_gives_seed_and_controller() {
        let dir = std::env::temp_dir().join(format!("search_settings_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let f = dir.join("e.toml");
        std::fs::write(
            &f,
            "seed = 9\niterations = 3\n[world]\ncontrol_step_s = 0.032\nrobots = 5\n",
        )
        .unwrap();
        let s = settings(&["--config", f.to_str().unwrap()], &[]).unwrap();
        assert_eq!(s.controller.control_step_s, 0.032);
        assert_eq!(s.seed, 9);
        std::fs::write(&f, "[controller]\nspeed = 1.0\n").unwrap();
        assert!(
            settings(&["--config", f.to_str().unwrap()], &[])
                .unwrap_err()
                .contains("speed")
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// A node of another strategy (`--set model.controller.strategy=levy`): its parameters
    /// by name, the chemotaxis' flags refused naming the parameter, its ROS parameters the
    /// strategy's own.
    #[test]
    fn a_levy_node_takes_its_own_parameters_by_name() {
        let levy = ["--set", "model.controller.strategy=levy"];
        let s = settings(&[&levy[..], &["--param", "exponent=2.5"]].concat(), &[]).unwrap();
        assert_eq!(
            s.initial.strategy(),
            epuck_interfaces::config::Strategy::Levy
        );
        assert_eq!(s.initial.get("exponent"), Some(2.5));
        let t = s.ros_parameters().unwrap();
        for name in ["exponent", "scale_m"] {
            assert!(!t.declared(name).unwrap().read_only, "{name}");
        }
        assert!(t.declared("step_size_m").is_none());
        let e = t
            .check("exponent", ParameterValue::Double(0.5))
            .unwrap_err();
        assert!(e.contains("exponent must be >= 1"), "{e}");
        for (extra, why) in [
            (
                &["--step-size-m", "0.3"][..],
                "has no parameter step_size_m",
            ),
            (&["--param", "exponent=nan"], "exponent is not finite"),
            (&["--param", "exponent"], "NAME=VALUE"),
            (
                &["--param", "exponent=2", "--param", "exponent=3"],
                "given twice",
            ),
        ] {
            let e = settings(&[&levy[..], extra].concat(), &[]).unwrap_err();
            assert!(e.contains(why), "{extra:?}: {e}");
        }
        let e = settings(&levy, &["--ros-args", "-p", "scale_m:=9.0"]).unwrap_err();
        assert!(e.contains("scale_m"), "{e}");
        let s = settings(&levy, &["--ros-args", "-p", "scale_m:=0.2"]).unwrap();
        assert_eq!(s.initial.get("scale_m"), Some(0.2));
    }
}
