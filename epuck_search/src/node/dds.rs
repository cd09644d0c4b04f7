//! The search node's DDS shell: one ros2-client node `<ns>/epuck_search`, its endpoints,
//! its ROS parameters ([`Settings::ros_parameters`], served by
//! [`epuck_interfaces::ros_params`]), its log, and the loop that feeds [`SearchCore`].

use std::rc::Rc;

use epuck_interfaces::dds::{self as shared, DdsError, WarnCounter};
use epuck_interfaces::msg::epuck::{Observation, SearchParameters};
use epuck_interfaces::msg::geometry_msgs::Twist;
use epuck_interfaces::robot::VelocityCommand;
use epuck_interfaces::ros_log::NodeLog;
use epuck_interfaces::ros_params::{NodeParameters, ServicesTask};
use epuck_interfaces::seeds::{Stream, derive};
use futures::StreamExt;
use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;
use ros2_client::{Context, ParameterValue, Publisher};
use serde::Serialize;
use tokio::sync::watch;

use super::core::{Counters, Outcome, ParameterSource, SearchCore};
use super::settings::{NODE_NAME, Settings};
use crate::{PARAM_NAMES, SearchParams};

/// What a search node did, printed at exit.
#[derive(Debug, Clone, Default, Serialize)]
pub struct Summary {
    pub robot_id: usize,
    #[serde(flatten)]
    pub counters: Counters,
    pub malformed_messages: u64,
    pub rejected_assignments: u64,
    pub write_errors: u64,
    pub ros_parameter_changes: u64,
}

/// The ROS parameter value as a double (the table stores doubles for these four).
fn as_f64(value: &ParameterValue) -> Option<f64> {
    match value {
        ParameterValue::Double(v) => Some(*v),
        _ => None,
    }
}

/// `params` with the parameter called `name` set to `value`.
fn with_param(params: SearchParams, name: &str, value: f64) -> SearchParams {
    let mut a = params.to_array();
    if let Some(k) = PARAM_NAMES.iter().position(|n| *n == name) {
        a[k] = value;
    }
    SearchParams::from_array(a)
}

/// The node, its endpoints, its parameters and its log.
struct Endpoints {
    cmd_vel: Publisher<Twist>,
    observation: ros2_client::Subscription<Observation>,
    assignments: Option<ros2_client::Subscription<SearchParameters>>,
    parameters: Rc<NodeParameters>,
    /// Serves the parameter services while the node runs.
    _services: ServicesTask,
    log: Rc<NodeLog>,
    /// Last: its endpoints go after everything made from it.
    _node: ros2_client::Node,
}

fn endpoints(context: &Context, settings: &Settings) -> Result<Endpoints, DdsError> {
    let who = format!("{}/{NODE_NAME}", settings.namespace);
    let table = settings.ros_parameters().map_err(DdsError::Node)?;
    let mut node = shared::node(context, &settings.namespace, NODE_NAME)?;
    let log = Rc::new(NodeLog::new(&mut node, &who, &settings.options.ros.log)?);
    let (parameters, services) = NodeParameters::start(
        &mut node,
        table,
        settings.options.parameter_services,
        Rc::clone(&log),
    )?;
    let ns = &settings.namespace;
    let qos = shared::reliable(10);
    let cmd_vel = shared::publisher(&mut node, ns, "cmd_vel", &qos)?;
    let assignments = match settings.options.source {
        ParameterSource::Adapter => Some(shared::subscription(
            &mut node,
            ns,
            "search_parameters",
            &shared::latched(),
        )?),
        ParameterSource::Fixed => None,
    };
    // `observation` last: a launch starts stepping once it has its readers, and then every
    // endpoint of the node exists.
    let observation = shared::subscription(
        &mut node,
        ns,
        "observation",
        &shared::input_reader(settings.options.best_effort_inputs, 10),
    )?;
    shared::announce(&mut node);
    Ok(Endpoints {
        cmd_vel,
        assignments,
        observation,
        parameters,
        _services: services,
        log,
        _node: node,
    })
}

/// Run the node in `context` until `stop` turns true (or its value's sender is dropped).
/// Needs a tokio `LocalSet` (the parameter services run in a local task).
pub async fn run(
    context: Context,
    settings: Settings,
    mut stop: watch::Receiver<bool>,
) -> Result<Summary, DdsError> {
    let e = endpoints(&context, &settings)?;
    let log = &*e.log;
    let rng = Pcg64Mcg::seed_from_u64(derive(
        settings.seed,
        Stream::Controller,
        settings.robot_id as u64,
    ));
    let mut core = SearchCore::new(
        settings.controller.clone(),
        settings.options.initial,
        settings.options.source,
        rng,
    )
    .map_err(|err| DdsError::Dds(format!("controller: {err}")))?;
    let mut summary = Summary {
        robot_id: settings.robot_id,
        ..Summary::default()
    };
    let mut malformed = WarnCounter::default();
    let mut rejected = WarnCounter::default();
    let mut write = WarnCounter::default();
    let mut late = WarnCounter::default();
    let mut held_since: Option<tokio::time::Instant> = None;
    let mut observations = Box::pin(e.observation.async_stream());
    let mut assignments = e.assignments.as_ref().map(|s| Box::pin(s.async_stream()));
    let publish = |cmd: VelocityCommand, write: &mut WarnCounter| {
        if let Err(err) = e.cmd_vel.publish(Twist::from(cmd)) {
            write.warn(log, || format!("cmd_vel: {err:?}"));
        }
    };
    // The parameters in force as ROS parameters, so `ros2 param get` shows them.
    let reflect = |params: &SearchParams| {
        for (name, value) in PARAM_NAMES.iter().zip(params.to_array()) {
            e.parameters.reflect(name, ParameterValue::Double(value));
        }
    };
    if *stop.borrow() {
        return Ok(summary);
    }
    loop {
        let hold_deadline = held_since.map(|t| t + settings.options.parameter_wait);
        tokio::select! {
            changed = stop.changed() => {
                if changed.is_err() || *stop.borrow() {
                    break;
                }
            }
            item = observations.next() => {
                let Some(item) = item else { break };
                // User changes of the ROS parameters first: they apply to this observation.
                for (name, value) in e.parameters.take_changes() {
                    let Some(value) = as_f64(&value) else { continue };
                    summary.ros_parameter_changes += 1;
                    let p = with_param(*core.params(), &name, value);
                    match core.set_params(p) {
                        Ok(()) => log.info(|| format!("{name} = {value} from a parameter client, from this observation on")),
                        Err(err) => rejected.warn(log, || format!("parameter {name} = {value}: {err}")),
                    }
                }
                match item {
                    Ok((obs, _info)) => match core.on_observation(obs) {
                        Outcome::Command(cmd) => {
                            held_since = None;
                            publish(cmd, &mut write);
                        }
                        Outcome::Held => {
                            held_since.get_or_insert_with(tokio::time::Instant::now);
                        }
                        Outcome::Stale => {}
                    },
                    Err(err) => malformed.warn(log, || format!("observation dropped: {err}")),
                }
            }
            item = async {
                match assignments.as_mut() {
                    Some(s) => s.next().await,
                    None => std::future::pending().await,
                }
            } => {
                let Some(item) = item else { break };
                match item {
                    Ok((msg, _info)) => {
                        let before = core.current().copied();
                        match core.on_assignment(&msg) {
                            Ok(answer) => {
                                if let Some(cmd) = answer {
                                    held_since = None;
                                    publish(cmd, &mut write);
                                }
                                if core.current().copied() != before {
                                    reflect(core.params());
                                }
                            }
                            Err(err) => rejected.warn(log, || {
                                format!("search_parameters rejected ({err}): {msg:?}")
                            }),
                        }
                    }
                    Err(err) => malformed.warn(log, || format!("search_parameters dropped: {err}")),
                }
            }
            _ = async {
                match hold_deadline {
                    Some(d) => tokio::time::sleep_until(d).await,
                    None => std::future::pending().await,
                }
            } => {
                held_since = None;
                if let Some(cmd) = core.release_held() {
                    late.warn(log, || format!(
                        "no new search parameters within {:.1} s; answering with the old ones",
                        settings.options.parameter_wait.as_secs_f64()
                    ));
                    publish(cmd, &mut write);
                }
            }
        }
    }
    summary.counters = core.counters();
    summary.malformed_messages = malformed.count;
    summary.rejected_assignments = core.counters().rejected_assignments;
    summary.write_errors = write.count;
    Ok(summary)
}
