//! The launcher's own node (`/swarm_launch`): it listens to `/swarm/status`,
//! `/swarm/particle_states` and `/swarm/unresponsive_robots`, turns them into the rows of
//! `iterations.csv` ([`Monitor`]), shows progress and applies `--fail-robots` when due.

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::Result;
use epuck_interfaces::dds as shared;
use epuck_interfaces::msg::epuck::{ParticleState, SwarmStatus, UnresponsiveRobots};
use epuck_interfaces::ros_log::{LogSettings, NodeLog};
use futures::StreamExt;
use indicatif::ProgressBar;
use ros2_client::Context;
use serde::Serialize;

use super::faults::FaultPlan;
use super::monitor::Monitor;
use super::robots::RobotNodes;
use super::simulator::SimThread;
use crate::experiment::println_above;
use crate::experiment::{ExperimentConfig, IterationOutcome, IterationRow, RunRecorder, Summary};

/// After the simulator stops, how long to wait for the last particle states.
const GRACE: Duration = Duration::from_secs(10);

/// What the launcher's node saw, for `launch.json`.
pub(super) struct Watched {
    pub completed: u64,
    pub interrupted: bool,
    pub ignored: BTreeMap<&'static str, u64>,
    pub missing_robots: u64,
    pub exited_robots: Vec<ExitedRobot>,
}

/// A robot process that ended while the launch ran, without the launcher stopping it.
#[derive(Debug, Clone, Serialize)]
pub struct ExitedRobot {
    pub robot: usize,
    /// As the OS reported it (`exit status: 1`, `signal: 9 (SIGKILL)`).
    pub status: String,
    /// Wall seconds from the launch's start until the launcher noticed.
    pub after_s: f64,
}

/// Where the launcher's rows go: `iterations.csv`, `summary.json`, the terminal.
pub(super) struct Rows<'a> {
    pub config: &'a ExperimentConfig,
    pub recorder: &'a mut RunRecorder,
    pub summary: &'a mut Summary,
    pub bar: &'a ProgressBar,
    pub quiet: bool,
    /// When the launch started (the summary's wall time).
    pub started: Instant,
}

/// The launcher's node and what it has counted.
struct LauncherNode<'a> {
    monitor: Monitor,
    log: NodeLog,
    ignored: BTreeMap<&'static str, u64>,
    exited: Vec<ExitedRobot>,
    rows: Rows<'a>,
}

/// Run the launcher's node until every iteration is in, the simulator stopped (plus
/// [`GRACE`] for the last states), or the user interrupted.
pub(super) async fn watch_run(
    context: &Context,
    rows: Rows<'_>,
    sim: &SimThread,
    interrupted: &AtomicBool,
    robots: &mut RobotNodes<'_>,
    mut faults: Option<&mut FaultPlan>,
    log_settings: &LogSettings,
) -> Result<Watched> {
    let config = rows.config;
    let mut node = shared::node(context, "/", "swarm_launch")?;
    // To /rosout only: the launcher's own terminal lines (above the progress bar) stay as
    // they are.
    let log = NodeLog::new(
        &mut node,
        "swarm launch",
        &LogSettings {
            console: false,
            ..log_settings.clone()
        },
    )?;
    let qos = shared::reliable_reader(64);
    let status = shared::subscription::<SwarmStatus>(&mut node, "/swarm", "status", &qos)?;
    let (ns, base) = pso_adapter::node::NEIGHBOURHOOD_TOPIC;
    let states = shared::subscription::<ParticleState>(&mut node, ns, base, &qos)?;
    let (gone_ns, gone_base) = epuck_interfaces::naming::UNRESPONSIVE_TOPIC;
    let unresponsive = shared::subscription::<UnresponsiveRobots>(
        &mut node,
        gone_ns,
        gone_base,
        &shared::latched(),
    )?;
    shared::announce(&mut node);
    let mut status_stream = Box::pin(status.async_stream());
    let mut state_stream = Box::pin(states.async_stream());
    let mut unresponsive_stream = Box::pin(unresponsive.async_stream());
    let mut launcher = LauncherNode {
        monitor: Monitor::new(config.clone())?,
        log,
        ignored: BTreeMap::new(),
        exited: Vec::new(),
        rows,
    };
    let mut sim_done_at: Option<Instant> = None;
    let mut tick = tokio::time::interval(Duration::from_millis(100));
    let total = config.iterations as u64;
    loop {
        tokio::select! {
            item = status_stream.next() => match item {
                Some(Ok((s, _))) => {
                    launcher.monitor.on_status(&s);
                    if let Some(plan) = faults.as_deref_mut()
                        && let Some(action) = plan.due(s.sim_time_s, s.iteration)
                    {
                        println_above(launcher.rows.bar, format!(
                            "swarm launch: fault injection at sim {:.1} s (iteration {}): {action}",
                            s.sim_time_s, s.iteration
                        ));
                        robots.apply(&action)?;
                    }
                }
                Some(Err(_)) => launcher.undecodable(),
                None => break,
            },
            item = unresponsive_stream.next() => match item {
                Some(Ok((m, _))) => launcher.monitor.on_unresponsive(&m),
                Some(Err(_)) => launcher.undecodable(),
                None => break,
            },
            item = state_stream.next() => match item {
                Some(Ok((m, _))) => launcher.on_state(&m),
                Some(Err(_)) => launcher.undecodable(),
                None => break,
            },
            _ = tick.tick() => {
                if interrupted.load(Ordering::Relaxed) {
                    break;
                }
                if sim.is_finished() {
                    let since = *sim_done_at.get_or_insert_with(Instant::now);
                    if since.elapsed() >= GRACE {
                        break;
                    }
                }
                for (robot, status) in robots.exited() {
                    launcher.robot_exited(robot, status, &robots.log_path(robot));
                }
                launcher.show_progress();
            }
        }
        for outcome in launcher.monitor.take_ready() {
            launcher.record(&outcome)?;
        }
        if launcher.monitor.resolved() >= total {
            break;
        }
    }
    // Iterations some robots never reported (lost robots, a run cut short): written with
    // the robots that did.
    for outcome in launcher.monitor.take_remaining() {
        launcher.record(&outcome)?;
    }
    launcher.finish(interrupted.load(Ordering::Relaxed))
}

impl LauncherNode<'_> {
    fn undecodable(&mut self) {
        *self.ignored.entry("undecodable").or_default() += 1;
    }

    /// A particle state for the monitor; one it refuses is counted, the first ten shown,
    /// and logged at a falling rate.
    fn on_state(&mut self, state: &ParticleState) {
        if let Err(e) = self.monitor.on_state(state) {
            *self.ignored.entry(e.kind()).or_default() += 1;
            let n = self.ignored.values().sum::<u64>();
            if n <= 10 {
                println_above(
                    self.rows.bar,
                    format!("swarm launch: particle state ignored: {e}"),
                );
            }
            if shared::WarnCounter::logs(n) {
                self.log
                    .warn(|| format!("particle state ignored ({n} so far): {e}"));
            }
        }
    }

    /// Say at once that robot `robot`'s process has ended (above the progress bar, even
    /// with `--quiet`, and to /rosout), and keep it for `launch.json`. The launch goes on:
    /// the simulator treats the robot as lost once its lockstep timeout passes.
    fn robot_exited(&mut self, robot: usize, status: std::process::ExitStatus, log: &Path) {
        let after_s = self.rows.started.elapsed().as_secs_f64();
        let line = format!(
            "swarm launch: robot {robot}'s process ended on its own after {after_s:.1} s ({status}); its output is in {}",
            log.display()
        );
        self.log.warn(|| line.clone());
        println_above(self.rows.bar, line);
        self.exited.push(ExitedRobot {
            robot,
            status: status.to_string(),
            after_s,
        });
    }

    fn show_progress(&self) {
        if let Some(s) = self.monitor.last_status() {
            self.rows.bar.set_message(format!(
                "iteration {}, sim {:.0} s, {:.1}x real time, states {}/{}",
                s.iteration,
                s.sim_time_s,
                s.real_time_factor,
                self.monitor.states_for_next(),
                self.rows.config.world.robots
            ));
        }
    }

    /// Append one row to `iterations.csv`, update the summary and show it.
    fn record(&mut self, outcome: &IterationOutcome) -> Result<()> {
        let rows = &mut self.rows;
        let config = rows.config;
        let row = IterationRow::new(outcome, config);
        rows.recorder.append(&row)?;
        self.log.info(|| {
            format!(
                "iteration {} recorded: fitness {:.4} (pbest {:.4}), targets found {} / {}, {} of {} robots",
                row.iteration,
                row.new_fitness_mean,
                row.pbest_fitness_mean,
                row.new_targets_found,
                row.pbest_targets_found,
                row.robots,
                config.world.robots
            )
        });
        rows.summary.completed_iterations += 1;
        rows.summary.complete = rows.summary.completed_iterations == config.iterations;
        rows.summary.wall_time_s = rows.started.elapsed().as_secs_f64();
        rows.recorder.write_summary(rows.summary)?;
        rows.bar.inc(1);
        if !rows.quiet {
            let of = if row.robots < config.world.robots {
                format!(", {} of {} robots", row.robots, config.world.robots)
            } else {
                String::new()
            };
            println_above(
                rows.bar,
                format!(
                    "iteration {:>3}: fitness {:.4} (pbest {:.4}), targets found {} / {}, {:.1}x real time{of}",
                    row.iteration,
                    row.new_fitness_mean,
                    row.pbest_fitness_mean,
                    row.new_targets_found,
                    row.pbest_targets_found,
                    self.monitor
                        .last_status()
                        .map_or(0.0, |s| s.real_time_factor)
                ),
            );
        }
        Ok(())
    }

    /// The summary's last word (why the run is incomplete, if it is) and what was seen.
    fn finish(self, interrupted: bool) -> Result<Watched> {
        let Rows {
            config,
            recorder,
            summary,
            started,
            ..
        } = self.rows;
        summary.wall_time_s = started.elapsed().as_secs_f64();
        if !summary.complete {
            summary.error = Some(if interrupted {
                "interrupted".into()
            } else {
                format!(
                    "the run ended after {} of {} iterations (see launch.json)",
                    self.monitor.completed(),
                    config.iterations
                )
            });
        }
        recorder.write_summary(summary)?;
        Ok(Watched {
            completed: self.monitor.completed(),
            interrupted,
            ignored: self.ignored,
            missing_robots: self.monitor.rows_missing_robots(),
            exited_robots: self.exited,
        })
    }
}
