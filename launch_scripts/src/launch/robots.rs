//! The robots' nodes as a launch runs them: in the launcher's process (tasks on its
//! `LocalSet`, sharing the simulator's participant) or one process per robot (`swarm
//! robot`), started, killed and restarted ([`super::faults`]) and stopped in one place.

use std::path::Path;
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

use anyhow::{Context as _, Result};
use epuck_interfaces::dds as shared;
use ros2_client::Context;
use tokio::sync::watch;

use super::faults::FaultAction;
use super::options::{LaunchOptions, Processes, RobotOptions};
use super::plan;
use super::report::NodeTotals;
use crate::experiment::{ExperimentConfig, RunRecorder};

/// Robot `i`'s search node and adapter as the launch runs them: the plan's settings with
/// the launch's parameter services and logging. `one_process`: in the simulator's
/// participant.
pub(super) fn robot_settings(
    config: &ExperimentConfig,
    i: usize,
    domain_id: u16,
    robot: &RobotOptions,
    one_process: bool,
) -> Result<(epuck_search::node::Settings, pso_adapter::node::Settings)> {
    let mut s = plan::search_settings(config, i, domain_id, robot.parameter_services, one_process)?;
    s.options.ros.log = robot.log.clone();
    let mut a =
        plan::adapter_settings(config, i, domain_id, one_process, robot.neighbour_timeout_s)?;
    a.options.parameter_services = robot.parameter_services;
    a.options.ros.log = robot.log.clone();
    Ok((s, a))
}

type NodeTask<S> = tokio::task::JoinHandle<Result<S, shared::DdsError>>;

/// The robots' nodes, wherever they run, so that faults can kill and restart them.
pub(super) struct RobotNodes<'a> {
    config: &'a ExperimentConfig,
    domain_id: u16,
    options: &'a LaunchOptions,
    /// The recording's tap (`--record`), handed to nodes started in this process.
    tap: Option<shared::Tap>,
    context: Context,
    stop: watch::Receiver<bool>,
    /// One process: every search and adapter task ever started (killed ones end cancelled).
    search_tasks: Vec<NodeTask<epuck_search::node::Summary>>,
    adapter_tasks: Vec<NodeTask<pso_adapter::node::Summary>>,
    /// One process: robot i's running tasks.
    running: Vec<Option<(tokio::task::AbortHandle, tokio::task::AbortHandle)>>,
    /// Per robot: robot i's process.
    children: Vec<Option<Child>>,
}

impl<'a> RobotNodes<'a> {
    /// No robot started yet; `tap`: the recording's, handed to nodes in this process.
    pub(super) fn new(
        config: &'a ExperimentConfig,
        domain_id: u16,
        options: &'a LaunchOptions,
        tap: Option<shared::Tap>,
        context: Context,
        stop: watch::Receiver<bool>,
    ) -> Self {
        let n = config.world.robots;
        Self {
            config,
            domain_id,
            options,
            tap,
            context,
            stop,
            search_tasks: Vec::new(),
            adapter_tasks: Vec::new(),
            running: vec![None; n],
            children: (0..n).map(|_| None).collect(),
        }
    }

    /// Start robot `i`'s nodes (inside the launcher's `LocalSet` in one-process mode).
    pub(super) fn start(&mut self, i: usize) -> Result<()> {
        let o = self.options;
        match o.processes {
            Processes::One => {
                let (mut s, mut a) =
                    robot_settings(self.config, i, self.domain_id, &o.robot, true)?;
                s.tap.clone_from(&self.tap);
                a.tap.clone_from(&self.tap);
                let search = tokio::task::spawn_local(epuck_search::node::dds::run(
                    self.context.clone(),
                    s,
                    self.stop.clone(),
                ));
                let adapter = tokio::task::spawn_local(pso_adapter::node::dds::run(
                    self.context.clone(),
                    a,
                    self.stop.clone(),
                ));
                self.running[i] = Some((search.abort_handle(), adapter.abort_handle()));
                self.search_tasks.push(search);
                self.adapter_tasks.push(adapter);
            }
            Processes::PerRobot => {
                let exe = std::env::current_exe().context("locating the swarm executable")?;
                let config_file = o.out.join(RunRecorder::CONFIG_TOML);
                let logs = o.out.join("logs");
                self.children[i] = Some(spawn_robot(&exe, &config_file, i, &logs, &o.robot)?);
            }
        }
        Ok(())
    }

    /// Kill robot `i` without warning: SIGKILL of its process, or its nodes' tasks ended
    /// (their DDS endpoints go with them, as a crashed node's would).
    fn kill(&mut self, i: usize) {
        if let Some((search, adapter)) = self.running[i].take() {
            search.abort();
            adapter.abort();
        }
        if let Some(mut c) = self.children[i].take() {
            let _ = c.kill();
            let _ = c.wait();
        }
    }

    /// Robot processes that have ended on their own since the last call (a crash, a start
    /// refused, a kill from outside), taken out of the launch as a killed robot is; the
    /// robots `--fail-robots` kills are not among them. One-process nodes never are: a
    /// node's error ends its task and is reported at the end.
    pub(super) fn exited(&mut self) -> Vec<(usize, ExitStatus)> {
        let mut ended = Vec::new();
        for (i, slot) in self.children.iter_mut().enumerate() {
            if let Some(c) = slot
                && let Ok(Some(status)) = c.try_wait()
            {
                *slot = None;
                ended.push((i, status));
            }
        }
        ended
    }

    /// Where robot `i`'s process writes its output (per-robot launches).
    pub(super) fn log_path(&self, i: usize) -> std::path::PathBuf {
        robot_log(&self.options.out.join("logs"), i)
    }

    pub(super) fn apply(&mut self, action: &FaultAction) -> Result<()> {
        match action {
            FaultAction::Kill(robots) => robots.iter().for_each(|&i| self.kill(i)),
            FaultAction::Restart(robots) => {
                for &i in robots {
                    self.start(i)?;
                }
            }
        }
        Ok(())
    }
    /// Stop every child process and collect the one-process nodes' figures (of the nodes
    /// that were not killed) and their errors. The nodes must have been told to stop.
    pub(super) async fn finish(&mut self) -> (NodeTotals, Vec<String>) {
        let mut totals = NodeTotals::default();
        let mut errors = Vec::new();
        for t in std::mem::take(&mut self.search_tasks) {
            match t.await {
                Ok(Ok(s)) => totals.add_search(&s),
                Ok(Err(e)) => errors.push(format!("search node: {e}")),
                Err(e) if e.is_cancelled() => {}
                Err(e) => errors.push(format!("search node task: {e}")),
            }
        }
        for t in std::mem::take(&mut self.adapter_tasks) {
            match t.await {
                Ok(Ok(s)) => totals.add_adapter(&s),
                Ok(Err(e)) => errors.push(format!("adapter node: {e}")),
                Err(e) if e.is_cancelled() => {}
                Err(e) => errors.push(format!("adapter node task: {e}")),
            }
        }
        for c in self.children.iter_mut().flatten() {
            stop_child(c);
        }
        (totals, errors)
    }
}

fn spawn_robot(
    exe: &Path,
    config: &Path,
    i: usize,
    logs: &Path,
    robot: &RobotOptions,
) -> Result<Child> {
    let log = robot_log(logs, i);
    // Appended to: a robot restarted by fault injection continues its log (`--force`
    // removes old logs, so a new run starts with none).
    let file = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(&log)
        .with_context(|| format!("opening {}", log.display()))?;
    let err = file.try_clone()?;
    let mut command = Command::new(exe);
    command
        .arg("robot")
        .arg("--config")
        .arg(config)
        .arg("--robot-id")
        .arg(i.to_string())
        .arg("--neighbour-timeout-s")
        .arg(robot.neighbour_timeout_s.to_string());
    if !robot.parameter_services {
        command.arg("--no-parameter-services");
    }
    for level in robot.log.to_args() {
        command.arg("--log-level").arg(level);
    }
    if !robot.pinned {
        command.arg("--no-pinning");
    }
    die_with_parent(&mut command);
    command
        .stdin(Stdio::null())
        .stdout(file)
        .stderr(err)
        .spawn()
        .with_context(|| format!("starting robot {i}'s process"))
}

fn robot_log(logs: &Path, i: usize) -> std::path::PathBuf {
    logs.join(format!("robot_{i}.log"))
}

/// The child gets SIGKILL when the launcher dies, however it dies (`kill -9` included):
/// no robot process outlives its launcher. Linux `PR_SET_PDEATHSIG`; the launcher spawns
/// from its main thread, whose exit is the process's. If the launcher is already gone
/// when the child starts, the child exits at once.
fn die_with_parent(command: &mut Command) {
    use std::os::unix::process::CommandExt;
    let parent = std::process::id();
    // SAFETY: the closure runs between fork and exec and calls only async-signal-safe
    // functions (prctl, getppid, _exit).
    unsafe {
        command.pre_exec(move || {
            if libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGKILL) != 0 {
                return Err(std::io::Error::last_os_error());
            }
            if libc::getppid() as u32 != parent {
                libc::_exit(1);
            }
            Ok(())
        });
    }
}

/// SIGTERM, then wait up to 5 s, then SIGKILL.
fn stop_child(c: &mut Child) {
    // SAFETY: kill(2) on a child we started and have not reaped.
    unsafe {
        libc::kill(c.id() as libc::pid_t, libc::SIGTERM);
    }
    let deadline = Instant::now() + Duration::from_secs(5);
    while Instant::now() < deadline {
        if let Ok(Some(_)) = c.try_wait() {
            return;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    let _ = c.kill();
    let _ = c.wait();
}
