//! What a search node runs: flags, the optional configuration file, and the checked
//! [`Settings`] (which the launcher also builds directly).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Duration;

use clap::Parser;
use epuck_interfaces::naming;
use epuck_interfaces::robot::EpuckGeometry;
use epuck_interfaces::ros_args::RobotArgs;
use serde::Deserialize;

use super::core::ParameterSource;
use crate::{ControllerConfig, SearchParams};

/// Name of every search node (in its robot's namespace: `/epuck_7/epuck_search`).
pub const NODE_NAME: &str = "epuck_search";

/// Command line of `epuck_search_node`.
#[derive(Debug, Clone, Parser)]
#[command(
    name = "epuck_search_node",
    about = "One e-puck's chemotaxis search controller (paper §3) as a ROS 2 node: reads \
             <ns>/observation, writes <ns>/cmd_vel, takes its four parameters from \
             <ns>/search_parameters (its PSO adapter) or from ROS parameters.",
    after_help = "ROS parameters (double): step_size_m, rl_range_m, cw_limit_rad, \
                  ccw_limit_rad; `ros2 param set` or an rclpy parameter client changes them \
                  at once (until the adapter's next assignment). ROS_DOMAIN_ID is read from \
                  the environment (default 0)."
)]
pub struct Args {
    #[command(flatten)]
    pub robot: RobotArgs,
    /// Master seed of the run; the controller's random stream is derived from it and the
    /// robot id as in the in-process run.
    #[arg(long)]
    pub seed: Option<u64>,
    /// TOML file in the experiment's format (`swarm config`); only `seed`, `[controller]`,
    /// `world.geometry` and `world.control_step_s` are read.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    #[arg(long, value_enum, default_value_t = ParameterSource::Adapter)]
    pub parameter_source: ParameterSource,
    /// Parameters before the first assignment (and, with `--parameter-source fixed`,
    /// until changed): STEP_SIZE in metres.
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

/// Wall seconds an answer waits for the adapter's next assignment by default (the launcher
/// uses it too): long enough for a particle exchange on a loaded machine, short enough that
/// a vanished adapter costs little.
pub const DEFAULT_PARAMETER_WAIT_S: f64 = 1.0;

/// The part of the experiment's configuration file a search node reads.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(default)]
pub struct SearchFileConfig {
    pub seed: Option<u64>,
    pub controller: Option<ControllerConfig>,
    pub world: WorldPart,
    #[serde(flatten)]
    pub ignored: BTreeMap<String, toml::Value>,
}

/// The world settings the controller's defaults are derived from.
#[derive(Debug, Clone, Deserialize)]
#[serde(default)]
pub struct WorldPart {
    pub geometry: EpuckGeometry,
    pub control_step_s: f64,
    #[serde(flatten)]
    pub ignored: BTreeMap<String, toml::Value>,
}

impl Default for WorldPart {
    fn default() -> Self {
        Self {
            geometry: EpuckGeometry::default(),
            control_step_s: ControllerConfig::default().control_step_s,
            ignored: BTreeMap::new(),
        }
    }
}

impl SearchFileConfig {
    pub fn load(path: &Path) -> Result<Self, String> {
        let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
        toml::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))
    }

    /// The controller settings: explicit, or derived from the robot as the experiment does.
    pub fn controller_config(&self) -> ControllerConfig {
        self.controller.clone().unwrap_or_else(|| {
            let mut c = ControllerConfig::from_geometry(&self.world.geometry);
            c.control_step_s = self.world.control_step_s;
            c
        })
    }
}

/// Everything one search node needs, checked.
#[derive(Debug, Clone)]
pub struct Settings {
    pub robot_id: usize,
    /// e.g. `/epuck_7`.
    pub namespace: String,
    pub controller: ControllerConfig,
    pub initial: SearchParams,
    pub source: ParameterSource,
    /// Master seed (the controller's stream is `seeds::derive(seed, Controller, robot_id)`).
    pub seed: u64,
    pub parameter_wait: Duration,
    pub parameter_services: bool,
    /// `observation` is read best effort (`--best-effort-inputs`).
    pub best_effort_inputs: bool,
    pub domain_id: u16,
}

impl Settings {
    pub fn resolve(
        args: &Args,
        file: &SearchFileConfig,
        ros_domain_id: Option<&str>,
    ) -> Result<Self, String> {
        let controller = file.controller_config();
        controller.validate().map_err(|e| e.to_string())?;
        let d = SearchParams::default();
        let initial = SearchParams {
            step_size_m: args.step_size_m.unwrap_or(d.step_size_m),
            rl_range_m: args.rl_range_m.unwrap_or(d.rl_range_m),
            cw_limit_rad: args.cw_limit_rad.unwrap_or(d.cw_limit_rad),
            ccw_limit_rad: args.ccw_limit_rad.unwrap_or(d.ccw_limit_rad),
        };
        initial.validate().map_err(|e| e.to_string())?;
        let parameter_wait = Duration::try_from_secs_f64(args.parameter_wait_s)
            .ok()
            .filter(|d| *d <= Duration::from_secs(3600))
            .ok_or_else(|| {
                format!(
                    "--parameter-wait-s must be from 0 to 3600 s, got {}",
                    args.parameter_wait_s
                )
            })?;
        Ok(Self {
            robot_id: args.robot.robot_id,
            namespace: args.robot.namespace()?,
            controller,
            initial,
            source: args.parameter_source,
            seed: args.seed.or(file.seed).unwrap_or(1),
            parameter_wait,
            parameter_services: !args.no_parameter_services,
            best_effort_inputs: args.best_effort_inputs,
            domain_id: naming::domain_id_from(ros_domain_id)?,
        })
    }
}

impl Settings {
    /// Apply what `ros2 launch` / `ros2 run` passed: the namespace (`__ns`) and the four
    /// search parameters from parameter files and `-p` (`use_sim_time` is accepted and has
    /// no effect: observations carry their own stamps). Other parameter names are errors.
    pub fn with_ros_args(
        mut self,
        ros: &epuck_interfaces::ros_args::RosArgs,
    ) -> Result<Self, String> {
        ros.check_node_name(NODE_NAME)?;
        self.namespace = ros.namespace_or(&self.namespace);
        let mut p = self.initial.to_array();
        for (name, value) in ros.parameters(&self.namespace, NODE_NAME)? {
            if name == "use_sim_time" {
                continue;
            }
            let k = crate::PARAM_NAMES
                .iter()
                .position(|n| *n == name)
                .ok_or_else(|| {
                    format!(
                        "unknown ROS parameter {name:?} (this node has {})",
                        crate::PARAM_NAMES.join(", ")
                    )
                })?;
            p[k] = value
                .as_f64()
                .ok_or_else(|| format!("ROS parameter {name} must be a number, got {value:?}"))?;
        }
        self.initial = SearchParams::from_array(p);
        self.initial.validate().map_err(|e| e.to_string())?;
        Ok(self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(extra: &[&str]) -> Result<Settings, String> {
        let mut argv = vec!["epuck_search_node", "--robot-id", "3"];
        argv.extend_from_slice(extra);
        let a = Args::try_parse_from(argv).map_err(|e| e.to_string())?;
        Settings::resolve(&a, &SearchFileConfig::default(), None)
    }

    #[test]
    fn defaults_and_bad_values() {
        let s = args(&[]).unwrap();
        assert_eq!(s.namespace, "/epuck_3");
        assert_eq!(s.source, ParameterSource::Adapter);
        assert_eq!(s.initial, SearchParams::default());
        assert_eq!(s.controller, ControllerConfig::default());
        assert!(
            args(&["--step-size-m", "0"])
                .unwrap_err()
                .contains("step_size_m")
        );
        assert!(
            args(&["--rl-range-m", "nan"])
                .unwrap_err()
                .contains("rl_range_m")
        );
        assert!(args(&["--parameter-wait-s", "-1"]).is_err());
        assert!(
            args(&["--namespace-prefix", "9x"])
                .unwrap_err()
                .contains("namespace")
        );
    }

    #[test]
    fn ros_arguments_set_namespace_and_parameters() {
        let (own, ros) = epuck_interfaces::ros_args::split(
            [
                "n",
                "--robot-id",
                "3",
                "--ros-args",
                "-r",
                "__ns:=/lab_3",
                "-p",
                "step_size_m:=0.2",
                "-p",
                "use_sim_time:=true",
            ]
            .map(std::ffi::OsString::from),
        )
        .unwrap();
        let a = Args::try_parse_from(own).unwrap();
        let s = Settings::resolve(&a, &SearchFileConfig::default(), None)
            .unwrap()
            .with_ros_args(&ros)
            .unwrap();
        assert_eq!(s.namespace, "/lab_3");
        assert_eq!(s.initial.step_size_m, 0.2);
        let (_, bad) = epuck_interfaces::ros_args::split(
            ["n", "--ros-args", "-p", "gain:=2"].map(std::ffi::OsString::from),
        )
        .unwrap();
        let s = Settings::resolve(&a, &SearchFileConfig::default(), None).unwrap();
        assert!(s.clone().with_ros_args(&bad).unwrap_err().contains("gain"));
        let (_, nan) = epuck_interfaces::ros_args::split(
            ["n", "--ros-args", "-p", "rl_range_m:=-1.0"].map(std::ffi::OsString::from),
        )
        .unwrap();
        assert!(s.with_ros_args(&nan).is_err());
    }

    #[test]
    fn the_experiment_file_gives_seed_and_controller() {
        let f: SearchFileConfig = toml::from_str(
            "seed = 9\niterations = 3\n[world]\ncontrol_step_s = 0.032\nrobots = 5\n",
        )
        .unwrap();
        assert_eq!(f.controller_config().control_step_s, 0.032);
        let a = Args::try_parse_from(["x", "--robot-id", "0"]).unwrap();
        assert_eq!(Settings::resolve(&a, &f, None).unwrap().seed, 9);
    }
}
