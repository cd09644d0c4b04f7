//! `swarm launch` (the whole system over DDS) and `swarm robot` (one robot's nodes in a
//! process of their own, what `--processes per-robot` starts).

use std::path::PathBuf;
use std::time::Duration;

use anyhow::{Context, Result};
use clap::{ArgGroup, Args, ValueEnum};
use epuck_interfaces::config::ExperimentConfig;
use epuck_interfaces::ros_log::LogSettings;

use super::adapt::AdaptArgs;
use crate::launch::plan::Stepping;
use crate::launch::{LaunchOptions, Processes, RobotOptions};

/// How the bag is cut and compressed means nothing without `--record`.
#[derive(Debug, Args)]
#[command(group(
    ArgGroup::new("bag_files")
        .args(["split_s", "max_file_mib", "compression"])
        .multiple(true)
        .requires("record")
))]
pub struct LaunchArgs {
    #[command(flatten)]
    common: AdaptArgs,
    /// Where the robots' nodes run: all in this process sharing one DDS participant, or a
    /// process (participant) per robot.
    #[arg(long, value_enum, default_value_t = Processes::One)]
    processes: Processes,
    /// Lockstep: wall milliseconds the simulator waits for a step's commands (for the first
    /// step's, up to --start-timeout-s).
    #[arg(long, default_value_t = epuck_sim::node::settings::DEFAULT_LOCKSTEP_TIMEOUT_MS)]
    lockstep_timeout_ms: u64,
    /// Longest wait, in wall seconds, for every robot to connect before the first step.
    #[arg(long, default_value_t = 60.0)]
    start_timeout_s: f64,
    /// Once every robot is connected, wait until this many wall seconds (or a tenth of the
    /// time they took to connect, if longer) pass without a new match of DDS endpoints, so
    /// that every robot's links (the adapters' particle states, adapter to search node) are
    /// matched before the first step (0: start at once).
    #[arg(long, default_value_t = epuck_sim::node::settings::DEFAULT_SETTLE_S)]
    settle_s: f64,
    /// Once every robot is connected, wait this many wall seconds more before the first
    /// step, so that tools started beside the launch (rclpy scripts, RViz) discover the
    /// topics and miss nothing.
    #[arg(long, default_value_t = 0.0)]
    start_after_s: f64,
    /// Do not let the nodes offer the ROS parameter services (`ros2 param list|get|
    /// describe|set`, rclpy parameter clients); on by default (BENCHMARKS.md has what they
    /// cost: 13 DDS endpoints per node).
    #[arg(long)]
    no_parameter_services: bool,
    /// Severity threshold of every node's log (console and `/rosout`), as rcl's
    /// `--ros-args --log-level`: `LEVEL` (debug, info, warn, error, fatal) or
    /// `LOGGER:=LEVEL` (e.g. `epuck_3.epuck_search:=debug`); repeatable.
    #[arg(long, value_name = "[LOGGER:=]LEVEL")]
    log_level: Vec<String>,
    /// Sim seconds a robot's PSO adapter waits for its neighbours' particle states before
    /// it moves with those that came (the paper's synchronous PSO, with a bound so that a
    /// missing neighbour never blocks the swarm). Default: the configuration's
    /// `robots.neighbour_timeout_s` (5 s unless the file says otherwise).
    #[arg(long, value_name = "SECONDS")]
    neighbour_timeout_s: Option<f64>,
    /// With --processes per-robot (refused without: one process pins nothing): do not pin
    /// each robot process to one CPU (round robin) nor run it under SCHED_BATCH. Both help
    /// when the robots are the machine's main load (BENCHMARKS.md), and can cost when a CPU
    /// is busy with something else.
    #[arg(long)]
    no_pinning: bool,
    /// Fault injection: kill COUNT robots (chosen from the seed; SIGKILL of their processes
    /// with --processes per-robot, their nodes ended in one process) in the middle of
    /// iteration K's first evaluation, and optionally restart them (fresh nodes and
    /// particles, joining at the next iteration boundary) in iteration M. launch.json says
    /// which robots, when, and what the simulator saw.
    #[arg(long, value_name = "COUNT@iteration:K[,restart@iteration:M]")]
    fail_robots: Option<crate::launch::faults::FailRobots>,
    /// Record the run as a rosbag2 bag (MCAP storage) in DIR: every topic the launch
    /// publishes (or --record-topics), CDR bytes as written, in simulated time. Nodes in
    /// this process hand their messages to the recorder; a robot process's are read over
    /// DDS. `--split-s`, `--max-file-mib` and `--compression` say how the bag is cut.
    #[arg(long, value_name = "DIR")]
    record: Option<PathBuf>,
    /// With --record: only the topics matching these patterns (`*`, `?`), comma-separated.
    #[arg(
        long,
        value_delimiter = ',',
        value_name = "PATTERNS",
        requires = "record"
    )]
    record_topics: Vec<String>,
    #[command(flatten)]
    bag: super::record::BagArgs,
}

#[derive(Debug, Args)]
pub struct RobotArgs {
    /// The run's configuration (the launch writes it as config.toml).
    #[arg(long, value_name = "FILE")]
    config: PathBuf,
    #[arg(long)]
    robot_id: usize,
    #[arg(long)]
    no_parameter_services: bool,
    #[arg(long)]
    log_level: Vec<String>,
    #[arg(long)]
    neighbour_timeout_s: f64,
    #[arg(long)]
    no_pinning: bool,
}

/// A value as the user types it (`one`, `per-robot`), not its Rust name.
fn typed_name(v: &impl ValueEnum) -> String {
    v.to_possible_value()
        .map_or_else(String::new, |p| p.get_name().to_string())
}

pub fn launch(args: &LaunchArgs) -> Result<()> {
    if args.no_pinning && args.processes != Processes::PerRobot {
        anyhow::bail!(
            "--no-pinning applies to --processes per-robot only: with --processes {} no \
             process is pinned",
            typed_name(&args.processes)
        );
    }
    let config = args.common.configuration()?;
    // A participant per robot beside the launcher's, all on this host and domain.
    let most = epuck_interfaces::dds::MAX_PARTICIPANTS_PER_DOMAIN - 1;
    if args.processes == Processes::PerRobot && config.world.robots > most {
        anyhow::bail!(
            "--processes per-robot runs a DDS participant per robot beside the launcher's, and \
             one host holds at most {} participants in a domain (RTPS's port mapping), so at \
             most {most} robots (fewer if other DDS programs run here); got {} robots: use \
             --processes one",
            epuck_interfaces::dds::MAX_PARTICIPANTS_PER_DOMAIN,
            config.world.robots
        );
    }
    let out = args.common.out_dir("launch", &config);
    let seconds = |name: &str, v: f64| {
        Duration::try_from_secs_f64(v)
            .ok()
            .filter(|d| *d <= Duration::from_secs(3600))
            .with_context(|| format!("{name} must be from 0 to 3600 s, got {v}"))
    };
    if !(1..=3_600_000).contains(&args.lockstep_timeout_ms) {
        anyhow::bail!("--lockstep-timeout-ms must be from 1 to 3600000");
    }
    let neighbour_timeout_s = args
        .neighbour_timeout_s
        .unwrap_or(config.robots.neighbour_timeout_s);
    pso_adapter::AdapterConfig {
        neighbour_timeout_s,
        ..Default::default()
    }
    .validate()
    .context("--neighbour-timeout-s")?;
    if config.robots.disturbed() {
        // Over DDS the robots are real processes: they die when killed, not by a setting.
        anyhow::bail!(
            "robots.lost and robots.slowed are in-process settings (swarm adapt, reproduce); \
             over DDS kill robots with --fail-robots COUNT@iteration:K"
        );
    }
    let options = LaunchOptions {
        out: out.clone(),
        force: args.common.force,
        quiet: args.common.quiet,
        processes: args.processes,
        robot: RobotOptions {
            parameter_services: !args.no_parameter_services,
            log: LogSettings::with_levels(&args.log_level).map_err(anyhow::Error::msg)?,
            neighbour_timeout_s,
            pinned: !args.no_pinning,
        },
        fail_robots: args.fail_robots,
        record: match &args.record {
            Some(dir) => Some(
                args.bag.options(
                    dir.clone(),
                    crate::recording::topics::TopicFilter::parse(&args.record_topics)
                        .map_err(anyhow::Error::msg)?,
                )?,
            ),
            None => None,
        },
        stepping: Stepping {
            lockstep_timeout: Duration::from_millis(args.lockstep_timeout_ms),
            start_timeout: seconds("--start-timeout-s", args.start_timeout_s)?,
            settle: seconds("--settle-s", args.settle_s)?,
            start_delay: seconds("--start-after-s", args.start_after_s)?,
        },
    };
    let r = crate::launch::run(&config, &options)?;
    if r.completed_iterations > 0 {
        crate::analysis::run_plot::write_fitness_plot(&out, &config)?;
    }
    println!(
        "{} of {} iterations of {} robots over DDS ({} nodes, --processes {}) in {:.1} s wall; \
         all connected after {}; {:.1}x real time while stepping; results in {}",
        r.completed_iterations,
        config.iterations,
        r.robots,
        r.nodes,
        typed_name(&r.processes),
        r.wall_s,
        r.all_connected_after_s
            .map_or("never".to_string(), |s| format!("{s:.2} s")),
        r.real_time_factor,
        out.display()
    );
    if r.interrupted {
        std::process::exit(130);
    }
    if r.completed_iterations < config.iterations as u64 {
        anyhow::bail!(
            "only {} of {} iterations completed; see {}",
            r.completed_iterations,
            config.iterations,
            out.join("launch.json").display()
        );
    }
    Ok(())
}

/// `swarm robot`: the run's configuration file (the launch wrote it) and the robot.
pub fn robot(args: &RobotArgs) -> Result<()> {
    let config = ExperimentConfig::load(&args.config)?;
    crate::launch::run_robot(
        &config,
        args.robot_id,
        RobotOptions {
            parameter_services: !args.no_parameter_services,
            log: LogSettings::with_levels(&args.log_level).map_err(anyhow::Error::msg)?,
            neighbour_timeout_s: args.neighbour_timeout_s,
            pinned: !args.no_pinning,
        },
    )
}
