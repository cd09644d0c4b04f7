//! Which nodes a launch starts and with what settings, all derived from one
//! [`ExperimentConfig`] (the same file `swarm adapt` runs), so the DDS run and the
//! in-process run are the same experiment. The ROS 2 launch files in `launch_scripts/launch`
//! describe the same nodes (a test checks them against [`plan`]).

use std::collections::BTreeMap;
use std::time::Duration;

use anyhow::Result;
use epuck_interfaces::config::ExperimentConfig;
use epuck_interfaces::naming;
use epuck_sim::node::settings::RunFor;
use pso_adapter::node::settings::FitnessFrom;
use serde::Serialize;

/// The namespace prefix of every robot (`/epuck_<i>`).
pub const NAMESPACE_PREFIX: &str = naming::DEFAULT_PREFIX;

/// How the launch runs the simulator's stepping.
#[derive(Debug, Clone, Copy)]
pub struct Stepping {
    /// Lockstep: wall time to wait for a step's commands.
    pub lockstep_timeout: Duration,
    /// Longest wait for every robot to be connected before step 0.
    pub start_timeout: Duration,
    /// Then until no new match was seen for this long (within `start_timeout`).
    pub settle: Duration,
    /// Then wait this much longer (for external tools to discover the topics).
    pub start_delay: Duration,
}

/// The simulator node's settings for `config`: the world, scenario and seed as the
/// in-process run derives them, the experiment's length, and a start that waits for every
/// robot's search node and adapter (two readers on `observation`).
/// `one_process`: the robots' nodes share the simulator's participant, so commands are
/// read best effort (nothing is lost within a participant; the science test checks every
/// sample arrived).
pub fn sim_settings(
    config: &ExperimentConfig,
    domain_id: u16,
    stepping: Stepping,
    one_process: bool,
) -> Result<epuck_sim::node::Settings> {
    let options = epuck_sim::node::Options {
        wait_for_robots: config.world.robots,
        // The search node and the adapter both read `observation`.
        wait_for_readers: vec!["observation:2".into()],
        start_timeout: stepping.start_timeout,
        settle: stepping.settle,
        lockstep_timeout: stepping.lockstep_timeout,
        start_delay: stepping.start_delay,
        run_for: RunFor::Experiment,
        best_effort_commands: one_process,
        progress_every: None,
        ..Default::default()
    };
    epuck_sim::node::Settings::new(config, options, domain_id).map_err(anyhow::Error::msg)
}

/// Search node `i`: the run's controller settings, parameters from its adapter.
/// `parameter_services`: offer the ROS parameter services (`ros2 param`); they add 13
/// DDS endpoints per node, which slows a one-participant launch (BENCHMARKS.md).
pub fn search_settings(
    config: &ExperimentConfig,
    i: usize,
    domain_id: u16,
    parameter_services: bool,
    one_process: bool,
) -> Result<epuck_search::node::Settings> {
    let options = epuck_search::node::Options {
        parameter_services,
        best_effort_inputs: one_process,
        ..Default::default()
    };
    epuck_search::node::Settings::for_robot(config, i, options, domain_id)
        .map_err(anyhow::Error::msg)
}

/// Adapter node `i`: the run's PSO, ranges, evaluation length and neighbourhood; it takes
/// its intensity samples from `observation` (same values as `intensity`, and one message
/// less per robot and step: BENCHMARKS.md). `neighbour_timeout_s`: sim seconds a particle
/// waits for its neighbours' states (the in-process swarm has no such wait).
pub fn adapter_settings(
    config: &ExperimentConfig,
    i: usize,
    domain_id: u16,
    one_process: bool,
    neighbour_timeout_s: f64,
) -> Result<pso_adapter::node::Settings> {
    let options = pso_adapter::node::Options {
        neighbour_timeout_s,
        fitness_from: FitnessFrom::Observation,
        best_effort_inputs: one_process,
        ..Default::default()
    };
    pso_adapter::node::Settings::for_robot(config, i, options, domain_id)
        .map_err(anyhow::Error::msg)
}

fn namespace(i: usize) -> String {
    // The prefix is a constant that passes the check.
    naming::robot_namespace(&format!("/{NAMESPACE_PREFIX}"), i)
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
pub fn plan(config: &ExperimentConfig) -> Vec<NodePlan> {
    let mut nodes = vec![NodePlan {
        package: "epuck_sim",
        executable: "epuck_sim_node",
        name: "epuck_sim",
        namespace: "/".into(),
        parameters: BTreeMap::new(),
    }];
    // The search node's writable parameters: its strategy's, from the centre of their
    // ranges (where a node starts before its adapter's first assignment). Scaling the
    // centre, finite and in [0, 1], cannot fail.
    let space = config.search_space();
    let initial: BTreeMap<&'static str, f64> = match space.scale(&vec![0.5; space.len()]) {
        Ok(p) => space.names().zip(p.values().iter().copied()).collect(),
        Err(_) => BTreeMap::new(),
    };
    for i in 0..config.world.robots {
        nodes.push(NodePlan {
            package: "epuck_search",
            executable: "epuck_search_node",
            name: epuck_search::node::NODE_NAME,
            namespace: namespace(i),
            parameters: initial.clone(),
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
        let mut c = ExperimentConfig {
            iterations: 3,
            evaluation_s: 8.0,
            ..ExperimentConfig::default()
        };
        c.world.robots = 4;
        let stepping = Stepping {
            lockstep_timeout: Duration::from_millis(200),
            start_timeout: Duration::from_secs(30),
            settle: Duration::from_secs(1),
            start_delay: Duration::ZERO,
        };
        let s = sim_settings(&c, 3, stepping, true).unwrap();
        assert_eq!(s.steps, Some(125 * 2 * 3));
        assert_eq!(s.world_seed, c.world_seed());
        assert_eq!(s.options.wait_for_robots, 4);
        assert_eq!(s.domain_id, 3);
        let a = adapter_settings(&c, 2, 0, false, 5.0).unwrap();
        assert_eq!(a.namespace, "/epuck_2");
        assert_eq!(a.setup.swarm_size, 4);
        assert_eq!(
            search_settings(&c, 2, 0, false, false).unwrap().controller,
            c.controller_config()
        );
        let p = plan(&c);
        assert_eq!(p.len(), 1 + 2 * 4);
        assert_eq!(p[1].namespace, "/epuck_0");
        assert_eq!(p[1].parameters.len(), 4);
    }
}
