//! The search node's DDS shell: one ros2-client node `<ns>/epuck_search`, its endpoints,
//! its ROS parameters, and the loop that feeds [`SearchCore`].

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, mpsc};

use epuck_interfaces::dds::{self as shared, DdsError, WarnCounter, dds};
use epuck_interfaces::msg::builtin_interfaces::Time;
use epuck_interfaces::msg::epuck::{Observation, SearchActivity, SearchParameters};
use epuck_interfaces::msg::geometry_msgs::Twist;
use epuck_interfaces::msg::std_msgs::Header;
use epuck_interfaces::robot::VelocityCommand;
use epuck_interfaces::seeds::{Stream, derive};
use futures::StreamExt;
use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;
use ros2_client::{Context, Node, NodeName, NodeOptions, ParameterValue, Publisher};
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

/// The ROS parameter value as a double (`ros2 param set x 1` sends an integer).
fn as_f64(value: &ParameterValue) -> Option<f64> {
    match value {
        ParameterValue::Double(v) => Some(*v),
        ParameterValue::Integer(v) => Some(*v as f64),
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

/// Checks one parameter value on its own (the set as a whole is checked again on use).
fn check_param(name: &str, value: &ParameterValue) -> Result<(), String> {
    if !PARAM_NAMES.contains(&name) {
        return Ok(());
    }
    let v = as_f64(value).ok_or_else(|| format!("{name} must be a double"))?;
    with_param(SearchParams::default(), name, v)
        .validate()
        .map_err(|e| e.to_string())
}

/// The base name of the activity topic.
pub const ACTIVITY_TOPIC: &str = "search_activity";

/// How often the node looks whether `search_activity` has readers.
const READERS_PERIOD: std::time::Duration = std::time::Duration::from_millis(100);

/// Whether `search_activity` is written: while discovery shows a reader (in another
/// participant, or matched in ours), looked up every [`READERS_PERIOD`].
struct ActivityReaders {
    dds_topic: String,
    checked: Option<std::time::Instant>,
    wanted: bool,
}

impl ActivityReaders {
    fn wanted(&mut self, context: &Context, node: &Node, p: &Publisher<SearchActivity>) -> bool {
        if self.checked.is_none_or(|t| t.elapsed() >= READERS_PERIOD) {
            self.checked = Some(std::time::Instant::now());
            self.wanted = p.get_subscription_count(node) > 0
                || context
                    .domain_participant()
                    .discovered_readers()
                    .iter()
                    .any(|r| r.subscription_topic_data.topic_name() == &self.dds_topic);
        }
        self.wanted
    }
}

/// The node, its endpoints and the channel its parameter changes arrive on.
struct Endpoints {
    node: Node,
    cmd_vel: Publisher<Twist>,
    /// `<ns>/search_activity`, written only while something reads it (or a tap records it).
    activity: Publisher<SearchActivity>,
    observation: ros2_client::Subscription<Observation>,
    assignments: Option<ros2_client::Subscription<SearchParameters>>,
    changes: mpsc::Receiver<(String, f64)>,
    /// Set while the node itself writes its parameters (they are not user changes then).
    reflecting: Arc<AtomicBool>,
}

fn endpoints(context: &Context, settings: &Settings) -> Result<Endpoints, DdsError> {
    let (tx, changes) = mpsc::channel();
    let reflecting = Arc::new(AtomicBool::new(false));
    let mut options = NodeOptions::new()
        .enable_rosout(false)
        .start_parameter_services(settings.options.parameter_services);
    for (name, value) in PARAM_NAMES.iter().zip(settings.options.initial.to_array()) {
        options = options.declare_parameter(name, ParameterValue::Double(value));
    }
    let tx = std::sync::Mutex::new(tx);
    let echo = Arc::clone(&reflecting);
    options = options
        .parameter_validator(Box::new(check_param))
        .parameter_set_action(Box::new(move |name, value| {
            if PARAM_NAMES.contains(&name)
                && !echo.load(Ordering::Relaxed)
                && let Some(v) = as_f64(value)
                && let Ok(tx) = tx.lock()
            {
                // The receiver lives as long as the node; a failed send means it is gone.
                let _ = tx.send((name.to_string(), v));
            }
            Ok(())
        }));
    let mut node = context
        .new_node(
            NodeName::new(&settings.namespace, NODE_NAME).map_err(dds("node name"))?,
            options,
        )
        .map_err(dds("create node"))?;
    let ns = &settings.namespace;
    let qos = shared::reliable(10);
    Ok(Endpoints {
        cmd_vel: shared::publisher(&mut node, ns, "cmd_vel", &qos)?,
        activity: shared::publisher(&mut node, ns, ACTIVITY_TOPIC, &qos)?,
        observation: shared::subscription(
            &mut node,
            ns,
            "observation",
            &shared::input_reader(settings.options.best_effort_inputs, 10),
        )?,
        assignments: match settings.options.source {
            ParameterSource::Adapter => Some(shared::subscription(
                &mut node,
                ns,
                "search_parameters",
                &shared::latched(),
            )?),
            ParameterSource::Fixed => None,
        },
        node,
        changes,
        reflecting,
    })
}

/// Run the node in `context` until `stop` turns true (or its value's sender is dropped).
/// Needs a tokio `LocalSet` (the node's spinner is spawned on it).
pub async fn run(
    context: Context,
    settings: Settings,
    mut stop: watch::Receiver<bool>,
) -> Result<Summary, DdsError> {
    let who = format!("{}/{NODE_NAME}", settings.namespace);
    let mut e = endpoints(&context, &settings)?;
    // The spinner serves the parameter services (and follows /clock, which this node does
    // not use: observations carry their own stamps). Without the services it is not run:
    // its readers would cost every participant's event loop on every /clock sample.
    if settings.options.parameter_services {
        let spinner = e.node.spinner().map_err(dds("spinner"))?;
        let spinner_who = who.clone();
        tokio::task::spawn_local(async move {
            if let Err(err) = spinner.spin().await {
                eprintln!("[{spinner_who}] spinner stopped: {err:?}");
            }
        });
    }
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
    let tap = settings.tap.as_ref();
    let qos = shared::reliable(10);
    let ns = &settings.namespace;
    let tapped_cmd = tap.and_then(|t| t.topic::<Twist>(ns, "cmd_vel", &qos));
    let tapped_activity = tap.and_then(|t| t.topic::<SearchActivity>(ns, ACTIVITY_TOPIC, &qos));
    let frame = format!("{}/base_link", ns.trim_start_matches('/'));
    let mut activity_readers = ActivityReaders {
        dds_topic: format!("rt{ns}/{ACTIVITY_TOPIC}"),
        checked: None,
        wanted: false,
    };
    // The command, and what the controller is doing, stamped with the observation answered.
    let mut publish =
        |cmd: VelocityCommand, core: &SearchCore<Pcg64Mcg>, write: &mut WarnCounter| {
            let stamp_ns = core.last_answered_ns().unwrap_or(0);
            // The activity first: the simulator steps once it has every command, so a reader
            // beside it receives the activity before the next step begins.
            let on_dds = activity_readers.wanted(&context, &e.node, &e.activity);
            if on_dds || tapped_activity.is_some() {
                let header = Header::new(Time::from_nanos(stamp_ns), frame.clone());
                let m = SearchActivity::new(header, core.controller().activity());
                if let Some(tap) = tap {
                    tap.record(tapped_activity, u64::try_from(stamp_ns).unwrap_or(0), &m);
                }
                if on_dds && let Err(err) = e.activity.publish(m) {
                    write.warn(&who, || format!("{ACTIVITY_TOPIC}: {err:?}"));
                }
            }
            let twist = Twist::from(cmd);
            if let Some(tap) = tap {
                tap.record(tapped_cmd, u64::try_from(stamp_ns).unwrap_or(0), &twist);
            }
            if let Err(err) = e.cmd_vel.publish(twist) {
                write.warn(&who, || format!("cmd_vel: {err:?}"));
            }
        };
    // The parameters in force as ROS parameters, so `ros2 param get` shows them.
    let reflect = |params: &SearchParams| {
        if !settings.options.parameter_services {
            return;
        }
        e.reflecting.store(true, Ordering::Relaxed);
        for (name, value) in PARAM_NAMES.iter().zip(params.to_array()) {
            if e.node.get_parameter(name) != Some(ParameterValue::Double(value)) {
                let _ = e.node.set_parameter(name, ParameterValue::Double(value));
            }
        }
        e.reflecting.store(false, Ordering::Relaxed);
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
                while let Ok((name, value)) = e.changes.try_recv() {
                    summary.ros_parameter_changes += 1;
                    let p = with_param(*core.params(), &name, value);
                    if let Err(err) = core.set_params(p) {
                        rejected.warn(&who, || format!("parameter {name} = {value}: {err}"));
                    }
                }
                match item {
                    Ok((obs, _info)) => match core.on_observation(obs) {
                        Outcome::Command(cmd) => {
                            held_since = None;
                            publish(cmd, &core, &mut write);
                        }
                        Outcome::Held => {
                            held_since.get_or_insert_with(tokio::time::Instant::now);
                        }
                        Outcome::Stale => {}
                    },
                    Err(err) => malformed.warn(&who, || format!("observation dropped: {err}")),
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
                                    publish(cmd, &core, &mut write);
                                }
                                if core.current().copied() != before {
                                    reflect(core.params());
                                }
                            }
                            Err(err) => rejected.warn(&who, || {
                                format!("search_parameters rejected ({err}): {msg:?}")
                            }),
                        }
                    }
                    Err(err) => malformed.warn(&who, || format!("search_parameters dropped: {err}")),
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
                    late.warn(&who, || format!(
                        "no new search parameters within {:.1} s; answering with the old ones",
                        settings.options.parameter_wait.as_secs_f64()
                    ));
                    publish(cmd, &core, &mut write);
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
