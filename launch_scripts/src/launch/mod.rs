//! `swarm launch`: the whole system over DDS. The simulator node, one search node and one
//! PSO adapter node per robot (101 nodes for 50 robots), all in one process sharing one
//! DDS participant (default), or one process per robot (`--processes per-robot`, 51
//! participants). The launcher's own node (`/swarm_launch`) listens to `/swarm/status` and
//! `/swarm/particle_states`, shows progress, and writes the same `iterations.csv` as
//! `swarm adapt` ([`monitor`]); everything is derived from one configuration ([`plan`]).

pub mod faults;
pub mod monitor;
mod options;
pub mod plan;
mod recording;
mod report;
pub mod robot_process;
mod robots;
mod simulator;
mod watch;

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use anyhow::{Context as _, Result, bail};
use epuck_interfaces::dds as shared;
use tokio::sync::watch as stop_channel;

use crate::experiment::{ExperimentConfig, RunRecorder, Summary};
use faults::FaultPlan;
pub use options::{LaunchOptions, Processes, RobotOptions};
pub use report::{FaultReport, LaunchReport, NodeTotals};
pub use robot_process::run_robot;
use robots::RobotNodes;
use watch::Rows;

/// Run one launch of `config`. Returns the report; the run's files are in `options.out`.
///
/// In order: everything that can refuse the run (before the output directory is made, so
/// a refused start leaves nothing behind); the simulator on its thread; the recorder's
/// readers; the robots; the launcher's node until the run ends; then every node stopped
/// with one signal and their figures collected into `launch.json`. It is long because it
/// is that one sequence; each step is a call into the submodule that holds it.
pub fn run(config: &ExperimentConfig, options: &LaunchOptions) -> Result<LaunchReport> {
    config.validate()?;
    let domain_id =
        epuck_interfaces::naming::domain_id_from(std::env::var("ROS_DOMAIN_ID").ok().as_deref())
            .map_err(anyhow::Error::msg)?;
    let started = Instant::now();
    let one_process = options.processes == Processes::One;
    let mut sim_settings = plan::sim_settings(config, domain_id, options.stepping, one_process)?;
    recording::refuse_existing(options)?;
    let mut fault_plan = fault_plan(config, options)?;
    sim_settings.options.parameter_services = options.robot.parameter_services;
    sim_settings.options.ros.log = options.robot.log.clone();
    let context = epuck_interfaces::dds::new_context(domain_id)?;
    let mut recorder = RunRecorder::create(&options.out, config, options.force)?;
    let n = config.world.robots;
    let bag = recording::start(options, config)?;
    sim_settings.tap = bag.as_ref().map(|b| b.tap());

    let interrupted = interrupt_flag();
    // One stop for every node.
    let (stop_tx, stop_rx) = stop_channel::channel(false);
    let sim = simulator::start(&context, sim_settings, stop_rx.clone())?;

    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_time()
        .build()
        .context("tokio runtime")?;
    let local = tokio::task::LocalSet::new();
    let mut robots = RobotNodes::new(
        config,
        domain_id,
        options,
        bag.as_ref().map(|b| b.tap()),
        context.clone(),
        stop_rx.clone(),
    );
    if options.processes == Processes::PerRobot {
        let logs = options.out.join("logs");
        std::fs::create_dir_all(&logs).with_context(|| format!("creating {}", logs.display()))?;
    }
    let bag_readers = bag
        .as_ref()
        .map(|b| recording::spawn_readers(b, &context, options.processes, n, stop_rx, &local))
        .transpose()?;
    local.block_on(&runtime, async { (0..n).try_for_each(|i| robots.start(i)) })?;

    let bar = crate::experiment::iterations_bar(config.iterations, options.quiet);
    bar.set_message("waiting for every robot to connect");
    let mut summary = Summary::started(config);
    let rows = Rows {
        config,
        recorder: &mut recorder,
        summary: &mut summary,
        bar: &bar,
        quiet: options.quiet,
        started,
    };
    let watched = local.block_on(
        &runtime,
        watch::watch_run(
            &context,
            rows,
            &sim,
            &interrupted,
            &mut robots,
            fault_plan.as_mut(),
            &options.robot.log,
        ),
    );
    bar.finish_and_clear();

    // Stop everything and collect the nodes' figures (of the nodes that were not killed).
    let _ = stop_tx.send(true);
    let (totals, mut node_errors) = local.block_on(&runtime, robots.finish());
    let sim_summary = simulator::join(sim).map_err(|e| node_errors.push(e)).ok();
    let recording = bag
        .map(|bag| {
            let readers = bag_readers.and_then(|task| local.block_on(&runtime, task).ok());
            recording::finish(bag, readers, options.quiet)
        })
        .transpose()?;
    let watched = watched?;
    let report = LaunchReport::new(
        options.processes,
        n,
        domain_id,
        started,
        sim_summary,
        (options.processes == Processes::One).then_some(totals),
        watched,
        fault_plan,
        recording,
    );
    crate::atomic::write_atomic(
        &options.out.join("launch.json"),
        &serde_json::to_vec_pretty(&report)?,
    )?;
    if !node_errors.is_empty() {
        summary.error = Some(node_errors.join("; "));
        recorder.write_summary(&summary)?;
        bail!("{}", node_errors.join("; "));
    }
    Ok(report)
}

/// The robots `--fail-robots` kills (and restarts), and when, for this run's seed.
fn fault_plan(config: &ExperimentConfig, options: &LaunchOptions) -> Result<Option<FaultPlan>> {
    options
        .fail_robots
        .map(|spec| {
            FaultPlan::new(
                spec,
                config.world.robots,
                config.iterations as u64,
                config.steps_per_iteration() as f64 * config.world.control_step_s,
                config.seed,
            )
            .map_err(anyhow::Error::msg)
        })
        .transpose()
}

/// A flag Ctrl-C or SIGTERM sets (the run then stops cleanly).
fn interrupt_flag() -> Arc<AtomicBool> {
    let interrupted = Arc::new(AtomicBool::new(false));
    let flag = Arc::clone(&interrupted);
    shared::on_interrupt("swarm launch", move || flag.store(true, Ordering::Relaxed));
    interrupted
}
