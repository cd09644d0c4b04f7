//! What an adapter node runs: flags, the optional configuration file, and the checked
//! [`Settings`] (which the launcher also builds directly).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use clap::Parser;
use epuck_interfaces::naming;
use epuck_interfaces::ros_args::RobotArgs;
use epuck_search::{ControllerConfig, ParamRanges};
use serde::Deserialize;

use super::core::AdapterSetup;
use crate::{AdapterConfig, Neighbourhood, PsoParams};

/// Name of every adapter node (in its robot's namespace: `/epuck_7/pso_adapter`).
pub const NODE_NAME: &str = "pso_adapter";
/// The neighbourhood topic: every adapter publishes its particle state here after each
/// iteration and reads its neighbours' (§4.1).
pub const NEIGHBOURHOOD_TOPIC: (&str, &str) = ("/swarm", "particle_states");

/// Which topic the adapter measures its robot's intensity on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum FitnessFrom {
    /// `<ns>/intensity` (sensor_msgs/Illuminance), the standard topic: a real robot's
    /// intensity sensor.
    Intensity,
    /// The `intensity` field of `<ns>/observation` (the simulator's bundle, which the search
    /// node reads anyway): the same values with one message less per robot and step.
    Observation,
}

/// Command line of `pso_adapter_node`.
#[derive(Debug, Clone, Parser)]
#[command(
    name = "pso_adapter_node",
    about = "One e-puck's side of the distributed noise-resistant PSO (paper §4.1) as a ROS 2 \
             node: measures fitness from <ns>/intensity over sim-time evaluations, exchanges \
             particle states with its neighbours on /swarm/particle_states, and assigns its \
             search node's parameters on <ns>/search_parameters.",
    after_help = "ROS_DOMAIN_ID is read from the environment (default 0)."
)]
pub struct Args {
    /// The robot (and its particle's index).
    #[command(flatten)]
    pub robot: RobotArgs,
    /// Swarm size (overrides `world.robots` of the file; one of the two is needed).
    #[arg(long)]
    pub robots: Option<usize>,
    /// Master seed of the run; the particle's random stream is derived from it and the
    /// robot id as in the in-process run.
    #[arg(long)]
    pub seed: Option<u64>,
    /// TOML file in the experiment's format (`swarm config`): `seed`, `evaluation_s`,
    /// `neighbourhood`, `[pso]`, `[param_ranges]`, `world.robots`, `world.control_step_s`
    /// and `world.emission.max_intensity` are read.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// `lbest`, `ibest`, `gbest` or `ring:K` (overrides the file).
    #[arg(long)]
    pub neighbourhood: Option<Neighbourhood>,
    /// Evaluation length in sim seconds (overrides the file; §4.1: 120).
    #[arg(long)]
    pub evaluation_s: Option<f64>,
    /// Sim seconds to wait for the neighbours' states before moving with those that came.
    #[arg(long)]
    pub neighbour_timeout_s: Option<f64>,
    /// Where the robot's intensity samples come from.
    #[arg(long, value_enum, default_value_t = FitnessFrom::Intensity)]
    pub fitness_from: FitnessFrom,
    /// Read the samples best effort instead of reliable (for a simulator in the same
    /// process; across processes early samples would be lost).
    #[arg(long)]
    pub best_effort_inputs: bool,
}

/// The part of the experiment's configuration file an adapter node reads.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(default)]
pub struct AdapterFileConfig {
    pub seed: Option<u64>,
    pub evaluation_s: Option<f64>,
    pub neighbourhood: Option<Neighbourhood>,
    pub pso: PsoParams,
    pub param_ranges: ParamRanges,
    pub world: WorldPart,
    #[serde(flatten)]
    pub ignored: BTreeMap<String, toml::Value>,
}

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(default)]
pub struct WorldPart {
    pub robots: Option<usize>,
    pub control_step_s: Option<f64>,
    pub emission: EmissionPart,
    #[serde(flatten)]
    pub ignored: BTreeMap<String, toml::Value>,
}

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(default)]
pub struct EmissionPart {
    pub max_intensity: Option<f64>,
    #[serde(flatten)]
    pub ignored: BTreeMap<String, toml::Value>,
}

impl AdapterFileConfig {
    pub fn load(path: &Path) -> Result<Self, String> {
        let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
        toml::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))
    }
}

/// Everything one adapter node needs, checked.
#[derive(Debug, Clone)]
pub struct Settings {
    pub setup: AdapterSetup,
    /// e.g. `/epuck_7`.
    pub namespace: String,
    /// Master seed (the particle's stream is `seeds::derive(seed, Particle, robot_id)`).
    pub seed: u64,
    pub domain_id: u16,
    pub fitness_from: FitnessFrom,
    pub best_effort_inputs: bool,
}

impl Settings {
    pub fn resolve(
        args: &Args,
        file: &AdapterFileConfig,
        ros_domain_id: Option<&str>,
    ) -> Result<Self, String> {
        let defaults = AdapterConfig::default();
        let swarm_size = args
            .robots
            .or(file.world.robots)
            .ok_or("the swarm size is needed: --robots N, or world.robots in the --config file")?;
        let setup = AdapterSetup {
            robot_id: args.robot.robot_id,
            swarm_size,
            neighbourhood: args
                .neighbourhood
                .or(file.neighbourhood)
                .unwrap_or_default(),
            pso: file.pso.clone(),
            ranges: file.param_ranges,
            evaluation_s: args
                .evaluation_s
                .or(file.evaluation_s)
                .unwrap_or(defaults.evaluation_s),
            sample_period_s: file
                .world
                .control_step_s
                .unwrap_or(ControllerConfig::default().control_step_s),
            max_intensity: file
                .world
                .emission
                .max_intensity
                .unwrap_or(defaults.max_intensity),
            neighbour_timeout_s: args
                .neighbour_timeout_s
                .unwrap_or(defaults.neighbour_timeout_s),
        };
        setup.validate()?;
        Ok(Self {
            namespace: args.robot.namespace()?,
            setup,
            seed: args.seed.or(file.seed).unwrap_or(1),
            domain_id: naming::domain_id_from(ros_domain_id)?,
            fitness_from: args.fitness_from,
            best_effort_inputs: args.best_effort_inputs,
        })
    }
}

impl Settings {
    /// Apply what `ros2 launch` / `ros2 run` passed: the namespace (`__ns`). The node has no
    /// ROS parameters (its settings are flags and the configuration file); any parameter
    /// but `use_sim_time` is an error rather than silently ignored.
    pub fn with_ros_args(
        mut self,
        ros: &epuck_interfaces::ros_args::RosArgs,
    ) -> Result<Self, String> {
        ros.check_node_name(NODE_NAME)?;
        self.namespace = ros.namespace_or(&self.namespace);
        for (name, _) in ros.parameters(&self.namespace, NODE_NAME)? {
            if name != "use_sim_time" {
                return Err(format!(
                    "pso_adapter_node has no ROS parameter {name:?}: use its flags or --config"
                ));
            }
        }
        Ok(self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn resolve(argv: &[&str], file: &str) -> Result<Settings, String> {
        let mut all = vec!["pso_adapter_node"];
        all.extend_from_slice(argv);
        let a = Args::try_parse_from(all).map_err(|e| e.to_string())?;
        let f: AdapterFileConfig = toml::from_str(file).map_err(|e| e.to_string())?;
        Settings::resolve(&a, &f, None)
    }

    #[test]
    fn flags_and_file_and_bad_values() {
        let s = resolve(&["--robot-id", "7", "--robots", "50"], "").unwrap();
        assert_eq!(s.namespace, "/epuck_7");
        assert_eq!(s.setup.neighbourhood, Neighbourhood::IBEST);
        assert_eq!(s.setup.evaluation_s, 120.0);
        assert_eq!(s.setup.effective_evaluation_s(), 120.0);
        let s = resolve(
            &["--robot-id", "1", "--neighbourhood", "lbest"],
            "seed = 4\nevaluation_s = 10.0\n[world]\nrobots = 3\ncontrol_step_s = 0.064\n[world.emission]\nmax_intensity = 100.0\n",
        )
        .unwrap();
        assert_eq!(s.setup.swarm_size, 3);
        assert_eq!(s.seed, 4);
        assert_eq!(s.setup.max_intensity, 100.0);
        assert!((s.setup.effective_evaluation_s() - 156.0 * 0.064).abs() < 1e-12);
        assert!(
            resolve(&["--robot-id", "1"], "")
                .unwrap_err()
                .contains("swarm size")
        );
        assert!(
            resolve(&["--robot-id", "5", "--robots", "5"], "")
                .unwrap_err()
                .contains("robot id")
        );
        assert!(
            resolve(
                &["--robot-id", "0", "--robots", "5", "--evaluation-s", "nan"],
                ""
            )
            .is_err()
        );
        assert!(
            resolve(
                &[
                    "--robot-id",
                    "0",
                    "--robots",
                    "5",
                    "--neighbourhood",
                    "ring:x"
                ],
                ""
            )
            .is_err()
        );
        assert!(
            resolve(
                &[
                    "--robot-id",
                    "0",
                    "--robots",
                    "5",
                    "--neighbour-timeout-s",
                    "-1"
                ],
                ""
            )
            .is_err()
        );
    }
}
