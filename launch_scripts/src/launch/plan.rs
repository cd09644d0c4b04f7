//! Which nodes a launch starts and with what settings, all derived from one
//! [`AdaptationConfig`] (the same file `swarm adapt` runs), so the DDS run and the
//! in-process run are the same experiment. The ROS 2 launch files in `launch_scripts/launch`
//! describe the same nodes (a test checks them against [`plan`]).

use std::collections::BTreeMap;
use std::time::Duration;

use anyhow::{Context, Result};
use clap::Parser;
use epuck_interfaces::naming;
use epuck_interfaces::seeds::{Stream, derive};
use epuck_search::node::core::ParameterSource;
use epuck_search::{PARAM_NAMES, SearchParams};
use epuck_sim::node::config::ScenarioSpec;
use pso_adapter::node::core::AdapterSetup;
use serde::Serialize;

use crate::experiment::AdaptationConfig;

/// The namespace prefix of every robot (`/epuck_<i>`).
pub const NAMESPACE_PREFIX: &str = naming::DEFAULT_PREFIX;

/// How the launch runs the simulator's stepping.
#[derive(Debug, Clone, Copy)]
pub struct Stepping {
    /// Lockstep: wall time to wait for a step's commands.
    pub lockstep_timeout: Duration,
    /// Longest wait for every robot to be connected before step 0.
    pub start_timeout: Duration,
    /// Then wait this much longer (for external tools to discover the topics).
    pub start_delay: Duration,
}

/// The simulator node's settings for `config`: the world seed derived as the in-process
/// run derives it, the run's length in steps, and a start that waits for every robot's
/// search node and adapter (two readers on `observation`).
/// `one_process`: the robots' nodes share the simulator's participant, so commands and
/// observations are read best effort (nothing is lost within a participant; the science
/// test checks every sample arrived).
pub fn sim_settings(
    config: &AdaptationConfig,
    domain_id: u16,
    stepping: Stepping,
    one_process: bool,
) -> Result<epuck_sim::node::Settings> {
    use epuck_sim::node::{Args, SimFileConfig};
    let args = Args::try_parse_from(["epuck_sim_node"]).context("simulator defaults")?;
    let file = SimFileConfig {
        seed: Some(derive(config.seed, Stream::World, 0)),
        evaluation_s: config.evaluation_s,
        evaluations_per_iteration: pso_adapter::EVALUATIONS_PER_ITERATION,
        between_evaluations: config.between_evaluations,
        scenario: ScenarioSpec::Full(config.scenario.clone()),
        world: config.world.clone(),
        ignored: BTreeMap::new(),
    };
    let mut s = epuck_sim::node::Settings::resolve(&args, file, None)?;
    s.domain_id = domain_id;
    s.steps = Some(config.steps_per_iteration() * config.iterations as u64);
    s.wait_for_robots = config.world.robots;
    // The search node and the adapter both read `observation`.
    s.start_readers = vec!["observation:2".into()];
    s.start_timeout = stepping.start_timeout;
    s.lockstep_timeout = stepping.lockstep_timeout;
    s.start_delay = stepping.start_delay;
    s.best_effort_commands = one_process;
    s.progress_every = None;
    Ok(s)
}

fn namespace(i: usize) -> String {
    // The prefix is a constant that passes the check.
    naming::robot_namespace(&format!("/{NAMESPACE_PREFIX}"), i)
}

/// Search node `i`: the run's controller settings, parameters from its adapter.
/// `parameter_services`: offer the ROS parameter services (`ros2 param`); they add 13
/// DDS endpoints per node, which slows a one-participant launch (BENCHMARKS.md).
pub fn search_settings(
    config: &AdaptationConfig,
    i: usize,
    domain_id: u16,
    parameter_services: bool,
    one_process: bool,
) -> epuck_search::node::Settings {
    epuck_search::node::Settings {
        robot_id: i,
        namespace: namespace(i),
        controller: config.controller_config(),
        initial: SearchParams::default(),
        source: ParameterSource::Adapter,
        seed: config.seed,
        parameter_wait: Duration::from_secs_f64(
            epuck_search::node::settings::DEFAULT_PARAMETER_WAIT_S,
        ),
        parameter_services,
        best_effort_inputs: one_process,
        domain_id,
    }
}

/// Adapter node `i`: the run's PSO, ranges, evaluation length and neighbourhood; it takes
/// its intensity samples from `observation` (same values as `intensity`, and one message
/// less per robot and step: BENCHMARKS.md). `neighbour_timeout_s`: sim seconds a particle
/// waits for its neighbours' states (the in-process swarm has no such wait).
pub fn adapter_settings(
    config: &AdaptationConfig,
    i: usize,
    domain_id: u16,
    one_process: bool,
    neighbour_timeout_s: f64,
) -> Result<pso_adapter::node::Settings> {
    let setup = AdapterSetup {
        robot_id: i,
        swarm_size: config.world.robots,
        neighbourhood: config.neighbourhood,
        pso: config.pso.clone(),
        ranges: config.param_ranges,
        evaluation_s: config.evaluation_s,
        sample_period_s: config.world.control_step_s,
        max_intensity: config.world.emission.max_intensity,
        neighbour_timeout_s,
    };
    setup.validate().map_err(anyhow::Error::msg)?;
    Ok(pso_adapter::node::Settings {
        setup,
        namespace: namespace(i),
        seed: config.seed,
        domain_id,
        fitness_from: pso_adapter::node::settings::FitnessFrom::Observation,
        best_effort_inputs: one_process,
    })
}

/// One node of the launch, as a ROS 2 launch file names it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NodePlan {
    pub package: &'static str,
    pub executable: &'static str,
    pub name: &'static str,
    pub namespace: String,
    /// ROS parameters the node declares (name → default).
    pub parameters: BTreeMap<&'static str, f64>,
}

/// Every node of a launch of `config`, in start order.
pub fn plan(config: &AdaptationConfig) -> Vec<NodePlan> {
    let mut nodes = vec![NodePlan {
        package: "epuck_sim",
        executable: "epuck_sim_node",
        name: "epuck_sim",
        namespace: "/".into(),
        parameters: BTreeMap::new(),
    }];
    let initial = SearchParams::default().to_array();
    for i in 0..config.world.robots {
        nodes.push(NodePlan {
            package: "epuck_search",
            executable: "epuck_search_node",
            name: epuck_search::node::NODE_NAME,
            namespace: namespace(i),
            parameters: PARAM_NAMES.into_iter().zip(initial).collect(),
        });
        nodes.push(NodePlan {
            package: "pso_adapter",
            executable: "pso_adapter_node",
            name: pso_adapter::node::NODE_NAME,
            namespace: namespace(i),
            parameters: BTreeMap::new(),
        });
    }
    nodes
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn settings_follow_the_configuration() {
        let mut c = AdaptationConfig {
            iterations: 3,
            evaluation_s: 8.0,
            ..AdaptationConfig::default()
        };
        c.world.robots = 4;
        let stepping = Stepping {
            lockstep_timeout: Duration::from_millis(200),
            start_timeout: Duration::from_secs(30),
            start_delay: Duration::ZERO,
        };
        let s = sim_settings(&c, 3, stepping, true).unwrap();
        assert_eq!(s.steps, Some(125 * 2 * 3));
        assert_eq!(s.seed, derive(c.seed, Stream::World, 0));
        assert_eq!(s.wait_for_robots, 4);
        assert_eq!(s.domain_id, 3);
        let a = adapter_settings(&c, 2, 0, false, 5.0).unwrap();
        assert_eq!(a.namespace, "/epuck_2");
        assert_eq!(a.setup.swarm_size, 4);
        assert_eq!(
            search_settings(&c, 2, 0, false, false).controller,
            c.controller_config()
        );
        let p = plan(&c);
        assert_eq!(p.len(), 1 + 2 * 4);
        assert_eq!(p[1].namespace, "/epuck_0");
        assert_eq!(p[1].parameters.len(), 4);
    }
}
