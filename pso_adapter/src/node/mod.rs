//! One robot's side of the distributed PSO as a ROS 2 node (cargo feature `ros`, binary
//! `pso_adapter_node`): [`RobotAdapter`](crate::RobotAdapter) fed from topics.
//!
//! # Topics
//!
//! | topic | type | direction | content |
//! | --- | --- | --- | --- |
//! | `<ns>/intensity` | sensor_msgs/Illuminance | in | the robot's perceived intensity, one sample per control step, stamped with sim time (or the `intensity` of `<ns>/observation` with `--fitness-from observation`, as `swarm launch` does) |
//! | `<ns>/search_parameters` | epuck_interfaces/SearchParameters | out | the four parameters for the next evaluation, from the first sample of it on (reliable, transient local, depth 1: a late search node still gets the current one) |
//! | `/swarm/particle_states` | epuck_interfaces/ParticleState | in and out | the neighbourhood topic: every adapter's state after each iteration; each reads its neighbours' (ring or global, §4.1) |
//!
//! Evaluations last `evaluation_s` of the samples' stamps (sim time): the adapter's clock
//! starts at its first sample. After an iteration's two evaluations the adapter publishes
//! its state and moves once every neighbour's state for that iteration is in, or
//! `neighbour_timeout_s` (sim time) after its own, with those that came ([`core`]).
//! Messages from non-neighbours are ignored; states for other iterations, of the wrong
//! dimension or with non-finite values are rejected, counted and logged.

pub mod core;
pub mod dds;
pub mod settings;

use std::process::ExitCode;

use clap::Parser;

pub use settings::{AdapterFileConfig, Args, NEIGHBOURHOOD_TOPIC, NODE_NAME, Settings};

/// The binary's entry point.
pub fn main() -> ExitCode {
    let (own, ros) = match epuck_interfaces::ros_args::split(std::env::args_os()) {
        Ok(x) => x,
        Err(e) => {
            eprintln!("pso_adapter_node: {e}");
            return ExitCode::from(2);
        }
    };
    let args = Args::parse_from(own);
    let file = match &args.config {
        Some(path) => match AdapterFileConfig::load(path) {
            Ok(f) => f,
            Err(e) => {
                eprintln!("pso_adapter_node: {e}");
                return ExitCode::from(2);
            }
        },
        None => AdapterFileConfig::default(),
    };
    let domain = std::env::var("ROS_DOMAIN_ID").ok();
    let settings = match Settings::resolve(&args, &file, domain.as_deref())
        .and_then(|s| s.with_ros_args(&ros))
    {
        Ok(s) => s,
        Err(e) => {
            eprintln!("pso_adapter_node: {e}");
            return ExitCode::from(2);
        }
    };
    let context = match ros2_client::Context::with_options(
        ros2_client::ContextOptions::new().domain_id(settings.domain_id),
    ) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("pso_adapter_node: create DDS participant: {e:?}");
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
        eprintln!("pso_adapter_node: cannot install the signal handler: {e}");
    }
    let runtime = match tokio::runtime::Builder::new_current_thread()
        .enable_time()
        .build()
    {
        Ok(r) => r,
        Err(e) => {
            eprintln!("pso_adapter_node: runtime: {e}");
            return ExitCode::FAILURE;
        }
    };
    let local = tokio::task::LocalSet::new();
    match local.block_on(&runtime, dds::run(context, settings, stop)) {
        Ok(summary) => {
            eprintln!(
                "[pso_adapter] done: {}",
                serde_json::to_string(&summary).unwrap_or_default()
            );
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("pso_adapter_node: {e}");
            ExitCode::FAILURE
        }
    }
}
