//! One e-puck's search controller as a ROS 2 node (cargo feature `ros`, binary
//! `epuck_search_node`): the same [`ChemotaxisController`](crate::ChemotaxisController) as
//! the in-process run, fed from topics.
//!
//! # Topics (relative to the robot's namespace, e.g. `/epuck_7`)
//!
//! | topic | type | direction | content |
//! | --- | --- | --- | --- |
//! | `observation` | epuck_interfaces/Observation | in | pose, intensity, raw IR, neighbours: one per control step |
//! | `search_parameters` | epuck_interfaces/SearchParameters | in (`--parameter-source adapter`) | the four parameters for one evaluation, from the robot's PSO adapter |
//! | `cmd_vel` | geometry_msgs/Twist | out | one answer per observation (`linear.x`, `angular.z`) |
//!
//! ROS parameters `step_size_m`, `rl_range_m`, `cw_limit_rad`, `ccw_limit_rad` (doubles)
//! show the values in force and can be set with `ros2 param set` or an rclpy parameter
//! client: a change applies from the next observation (no controller reset) until the
//! adapter's next assignment. Invalid values (NaN, negative, a zero step) are refused by
//! the parameter service.
//!
//! Timing: the controller is reset and gets new parameters at the first observation
//! stamped at or after an assignment's `valid_from`. When an assignment has run out, the
//! answer to the next observation waits for the next one (at most `--parameter-wait-s` of
//! wall time): in lockstep the world waits meanwhile, so the particle exchange between
//! evaluations takes no simulated time, as in the paper's synchronous PSO ([`core`]).
//!
//! Input: observations and assignments that do not decode are dropped, assignments with
//! invalid values rejected; both are counted and the first ten logged.

pub mod core;
pub mod dds;
pub mod settings;

use std::process::ExitCode;

use clap::Parser;

pub use settings::{Args, NODE_NAME, SearchFileConfig, Settings};

/// The binary's entry point.
pub fn main() -> ExitCode {
    let (own, ros) = match epuck_interfaces::ros_args::split(std::env::args_os()) {
        Ok(x) => x,
        Err(e) => {
            eprintln!("epuck_search_node: {e}");
            return ExitCode::from(2);
        }
    };
    let args = Args::parse_from(own);
    let file = match &args.config {
        Some(path) => match SearchFileConfig::load(path) {
            Ok(f) => f,
            Err(e) => {
                eprintln!("epuck_search_node: {e}");
                return ExitCode::from(2);
            }
        },
        None => SearchFileConfig::default(),
    };
    let domain = std::env::var("ROS_DOMAIN_ID").ok();
    let settings = match Settings::resolve(&args, &file, domain.as_deref())
        .and_then(|s| s.with_ros_args(&ros))
    {
        Ok(s) => s,
        Err(e) => {
            eprintln!("epuck_search_node: {e}");
            return ExitCode::from(2);
        }
    };
    let context = match ros2_client::Context::with_options(
        ros2_client::ContextOptions::new().domain_id(settings.domain_id),
    ) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("epuck_search_node: create DDS participant: {e:?}");
            return ExitCode::FAILURE;
        }
    };
    let (stop_tx, stop) = tokio::sync::watch::channel(false);
    let first = std::sync::atomic::AtomicBool::new(true);
    if let Err(e) = ctrlc::set_handler(move || {
        if !first.swap(false, std::sync::atomic::Ordering::Relaxed) {
            std::process::exit(130);
        }
        let _ = stop_tx.send(true);
    }) {
        eprintln!("epuck_search_node: cannot install the signal handler: {e}");
    }
    let runtime = match tokio::runtime::Builder::new_current_thread()
        .enable_time()
        .build()
    {
        Ok(r) => r,
        Err(e) => {
            eprintln!("epuck_search_node: runtime: {e}");
            return ExitCode::FAILURE;
        }
    };
    let local = tokio::task::LocalSet::new();
    match local.block_on(&runtime, dds::run(context, settings, stop)) {
        Ok(summary) => {
            eprintln!(
                "[epuck_search] done: {}",
                serde_json::to_string(&summary).unwrap_or_default()
            );
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("epuck_search_node: {e}");
            ExitCode::FAILURE
        }
    }
}
