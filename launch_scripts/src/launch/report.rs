//! `launch.json`: how a DDS run went (the simulator's summary, the robots' nodes' totals,
//! the monitor's ignored messages, faults, the recording).

use std::collections::BTreeMap;
use std::time::Instant;

use serde::Serialize;

use super::faults::{FailRobots, FaultEvent, FaultPlan};
use super::options::Processes;
use super::watch::{ExitedRobot, Watched};
use crate::recording::dds::RecordSummary;

/// Totals over the robots' nodes (one-process launches; per-robot processes log their own).
#[derive(Debug, Clone, Default, Serialize)]
pub struct NodeTotals {
    pub observations: u64,
    pub commands: u64,
    /// Answers that waited for the adapter's next parameters.
    pub held: u64,
    /// ... and were given with the old ones after the wait ran out.
    pub released_on_timeout: u64,
    /// `search_parameters` messages the search nodes refused (out of range, non-finite).
    pub rejected_assignments: u64,
    pub samples: u64,
    pub evaluations: u64,
    pub incomplete_moves: u64,
    /// Evaluations that missed a sample (0: fitness exactly as in the in-process run).
    pub short_evaluations: u64,
    pub rejected_neighbour_states: u64,
    /// The adapters' rejected states by kind (`pso_adapter::Rejected::kind`).
    pub rejected_neighbour_states_by_kind: BTreeMap<&'static str, u64>,
    pub malformed_messages: u64,
    pub write_errors: u64,
}

impl NodeTotals {
    /// Add one search node's figures.
    pub fn add_search(&mut self, s: &epuck_search::node::Summary) {
        self.observations += s.counters.observations;
        self.commands += s.counters.commands;
        self.held += s.counters.held;
        self.released_on_timeout += s.counters.released_on_timeout;
        self.rejected_assignments += s.counters.rejected_assignments;
        self.malformed_messages += s.malformed_messages;
        self.write_errors += s.write_errors;
    }

    /// Add one adapter node's figures.
    pub fn add_adapter(&mut self, s: &pso_adapter::node::Summary) {
        self.samples += s.samples;
        self.evaluations += s.evaluations;
        self.incomplete_moves += s.incomplete_moves;
        self.short_evaluations += s.short_evaluations;
        self.rejected_neighbour_states += s.rejected_neighbour_states;
        for (k, v) in &s.rejected_by_kind {
            *self
                .rejected_neighbour_states_by_kind
                .entry(*k)
                .or_default() += *v;
        }
        self.malformed_messages += s.malformed_messages;
        self.write_errors += s.write_errors;
    }
}

/// `launch.json`: how the DDS run went.
#[derive(Debug, Clone, Serialize)]
pub struct LaunchReport {
    /// The code that ran ([`crate::provenance`]).
    pub tool: crate::provenance::Tool,
    pub processes: Processes,
    pub robots: usize,
    pub nodes: usize,
    pub domain_id: u16,
    pub wall_s: f64,
    /// Wall seconds from the launch until every robot's search node and adapter were
    /// matched with the simulator (as the simulator's discovery saw it).
    pub all_connected_after_s: Option<f64>,
    /// Simulated seconds per wall second over the stepping loop.
    pub real_time_factor: f64,
    pub completed_iterations: u64,
    pub interrupted: bool,
    pub simulator: Option<epuck_sim::node::Summary>,
    pub nodes_total: Option<NodeTotals>,
    pub ignored_monitor_messages: u64,
    /// The ignored messages by kind (`undecodable` and the monitor's
    /// [`Ignored::kind`](super::monitor::Ignored::kind)s).
    pub ignored_by_kind: BTreeMap<&'static str, u64>,
    /// Robots the simulator stopped waiting for, and when (a robot killed, hung, or held
    /// too long at an iteration boundary); the same list is in `simulator`.
    pub robots_lost: Vec<epuck_sim::node::RobotEvent>,
    /// Robots that sent commands again after being lost, and when.
    pub robots_rejoined: Vec<epuck_sim::node::RobotEvent>,
    /// Rows of `iterations.csv` with fewer robots than the swarm (its `robots` column).
    pub iterations_missing_robots: u64,
    /// Robot processes that ended while the launch ran without the launcher stopping them
    /// (per-robot launches; `--fail-robots`' kills are in `fault_injection`).
    pub robot_processes_exited: Vec<ExitedRobot>,
    /// What `--fail-robots` did.
    pub fault_injection: Option<FaultReport>,
    /// What `--record` recorded.
    pub recording: Option<RecordSummary>,
}

impl LaunchReport {
    /// The report of a launch that started at `started` and has ended.
    #[allow(clippy::too_many_arguments)] // one argument per part of the report
    pub(super) fn new(
        processes: Processes,
        robots: usize,
        domain_id: u16,
        started: Instant,
        simulator: Option<epuck_sim::node::Summary>,
        nodes_total: Option<NodeTotals>,
        watched: Watched,
        faults: Option<FaultPlan>,
        recording: Option<RecordSummary>,
    ) -> Self {
        let (robots_lost, robots_rejoined) =
            simulator.as_ref().map_or_else(Default::default, |s| {
                (s.robots_lost.clone(), s.robots_returned.clone())
            });
        Self {
            tool: crate::provenance::Tool::this_build(),
            processes,
            robots,
            nodes: 1 + 2 * robots,
            domain_id,
            wall_s: started.elapsed().as_secs_f64(),
            all_connected_after_s: simulator.as_ref().and_then(|s| s.all_connected_after_s),
            real_time_factor: simulator.as_ref().map_or(0.0, |s| s.real_time_factor),
            completed_iterations: watched.completed,
            interrupted: watched.interrupted,
            simulator,
            nodes_total,
            ignored_monitor_messages: watched.ignored.values().sum(),
            ignored_by_kind: watched.ignored,
            robots_lost,
            robots_rejoined,
            iterations_missing_robots: watched.missing_robots,
            robot_processes_exited: watched.exited_robots,
            fault_injection: faults.map(|p| FaultReport {
                spec: p.spec(),
                robots: p.robots().to_vec(),
                events: p.events,
            }),
            recording,
        }
    }
}

/// `--fail-robots` in `launch.json`.
#[derive(Debug, Clone, Serialize)]
pub struct FaultReport {
    pub spec: FailRobots,
    pub robots: Vec<usize>,
    pub events: Vec<FaultEvent>,
}
