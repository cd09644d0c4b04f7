//! The search node's DDS shell: one ros2-client node `<ns>/epuck_search` with its log and
//! ROS parameters ([`NodeBase`]; the table is [`Settings::ros_parameters`]), its endpoints,
//! and the loop that feeds [`SearchCore`].

use epuck_interfaces::dds::{self as shared, DdsError, NodeBase, WarnCounter};
use epuck_interfaces::msg::builtin_interfaces::Time;
use epuck_interfaces::msg::epuck::{Observation, SearchActivity, SearchParameters};
use epuck_interfaces::msg::geometry_msgs::Twist;
use epuck_interfaces::msg::std_msgs::Header;
use epuck_interfaces::robot::VelocityCommand;
use epuck_interfaces::seeds::{Stream, derive};
use futures::StreamExt;
use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;
use ros2_client::{Context, ParameterValue, Publisher, Subscription};
use tokio::sync::watch;

use super::core::{Outcome, ParameterSource, SearchCore, Summary};
use super::settings::Settings;
use epuck_interfaces::config::StrategyParams;

/// The ROS parameter value as a double (the table stores doubles for the strategy's).
fn as_f64(value: &ParameterValue) -> Option<f64> {
    match value {
        ParameterValue::Double(v) => Some(*v),
        _ => None,
    }
}

/// The base name of the activity topic.
pub const ACTIVITY_TOPIC: &str = "search_activity";

/// How often the node looks whether `search_activity` has readers.
const READERS_PERIOD: std::time::Duration = std::time::Duration::from_secs(1);

/// The DDS topic names with a reader in another participant, per participant of this
/// process (by GUID), taken from rustdds's discovery database at most once per
/// [`READERS_PERIOD`]. rustdds hands the database out as a copy of every reader; with the
/// parameter services that is thousands of entries, and one copy per search node every
/// 100 ms was 40 % of a one-process launch's robot thread (perf; BENCHMARKS.md,
/// "Recording a launch"). All search nodes of a participant share one copy.
fn external_reader_topics(context: &Context) -> std::sync::Arc<std::collections::HashSet<String>> {
    use ros2_client::dds::rustdds::{GUID, RTPSEntity};
    use std::collections::{HashMap, HashSet};
    use std::sync::{Arc, Mutex};
    type Cache = HashMap<GUID, (std::time::Instant, Arc<HashSet<String>>)>;
    static CACHE: Mutex<Option<Cache>> = Mutex::new(None);
    let participant = context.domain_participant();
    let key = participant.guid();
    let mut cache = CACHE.lock().unwrap_or_else(|e| e.into_inner());
    let cache = cache.get_or_insert_with(HashMap::new);
    if let Some((at, topics)) = cache.get(&key)
        && at.elapsed() < READERS_PERIOD
    {
        return Arc::clone(topics);
    }
    let topics: Arc<HashSet<String>> = Arc::new(
        participant
            .discovered_readers()
            .iter()
            .map(|r| r.subscription_topic_data.topic_name().clone())
            .collect(),
    );
    // Participants that stopped asking (closed contexts) are forgotten.
    cache.retain(|_, (at, _)| at.elapsed() < 10 * READERS_PERIOD);
    cache.insert(key, (std::time::Instant::now(), Arc::clone(&topics)));
    topics
}

/// Whether `search_activity` is written: while discovery shows a reader (in another
/// participant, or matched in ours), looked up every [`READERS_PERIOD`].
struct ActivityReaders {
    dds_topic: String,
    checked: Option<std::time::Instant>,
    wanted: bool,
}

impl ActivityReaders {
    fn wanted(
        &mut self,
        context: &Context,
        node: &ros2_client::Node,
        p: &Publisher<SearchActivity>,
    ) -> bool {
        if self.checked.is_none_or(|t| t.elapsed() >= READERS_PERIOD) {
            self.checked = Some(std::time::Instant::now());
            self.wanted = p.get_subscription_count(node) > 0
                || external_reader_topics(context).contains(&self.dds_topic);
        }
        self.wanted
    }
}

/// The node's endpoints (the topic table in [`super`]), and the node they are made on.
struct Endpoints {
    cmd_vel: Publisher<Twist>,
    /// `<ns>/search_activity`, written only while something reads it (or a tap records it).
    activity: Publisher<SearchActivity>,
    observation: Subscription<Observation>,
    assignments: Option<Subscription<SearchParameters>>,
    /// The node, its log and its parameters; last, so it goes after its endpoints.
    base: NodeBase,
}

fn endpoints(context: &Context, settings: &Settings) -> Result<Endpoints, DdsError> {
    let mut base = NodeBase::start(context, settings)?;
    let node = &mut base.node;
    let ns = &settings.namespace;
    let qos = shared::reliable(10);
    let cmd_vel = shared::publisher(node, ns, "cmd_vel", &qos)?;
    let activity = shared::publisher(node, ns, ACTIVITY_TOPIC, &qos)?;
    let assignments = match settings.options.source {
        ParameterSource::Adapter => Some(shared::subscription(
            node,
            ns,
            "search_parameters",
            &shared::latched(),
        )?),
        ParameterSource::Fixed => None,
    };
    // `observation` last: a launch starts stepping once it has its readers, and then every
    // endpoint of the node exists.
    let observation = shared::subscription(
        node,
        ns,
        "observation",
        &shared::input_reader(settings.options.best_effort_inputs, 10),
    )?;
    shared::announce(node);
    Ok(Endpoints {
        cmd_vel,
        activity,
        assignments,
        observation,
        base,
    })
}

/// The robot's controller and strategy, from the settings, with the robot's own controller
/// stream of the seed.
fn new_core(settings: &Settings) -> Result<SearchCore<Pcg64Mcg>, DdsError> {
    let rng = Pcg64Mcg::seed_from_u64(derive(
        settings.seed,
        Stream::Controller,
        settings.robot_id as u64,
    ));
    SearchCore::new(
        settings.controller.clone(),
        settings.strategies,
        settings.robot,
        settings.initial.clone(),
        settings.options.source,
        rng,
    )
    .map_err(|err| DdsError::Node(format!("controller: {err}")))
}

/// What the node writes: each command, and what the controller is doing, stamped with
/// the observation answered, published (and handed to a recorder in this process) and
/// counted.
struct Outlet<'a> {
    context: &'a Context,
    e: &'a Endpoints,
    tap: Option<&'a epuck_interfaces::dds::Tap>,
    tapped_cmd: Option<epuck_interfaces::dds::TapTopic>,
    tapped_activity: Option<epuck_interfaces::dds::TapTopic>,
    frame: String,
    activity_readers: ActivityReaders,
    write: WarnCounter,
}

impl<'a> Outlet<'a> {
    fn new(context: &'a Context, e: &'a Endpoints, settings: &'a Settings) -> Self {
        let tap = settings.tap.as_ref();
        let qos = shared::reliable(10);
        let ns = &settings.namespace;
        Self {
            context,
            e,
            tap,
            tapped_cmd: tap.and_then(|t| t.topic::<Twist>(ns, "cmd_vel", &qos)),
            tapped_activity: tap.and_then(|t| t.topic::<SearchActivity>(ns, ACTIVITY_TOPIC, &qos)),
            frame: format!("{}/base_link", ns.trim_start_matches('/')),
            activity_readers: ActivityReaders {
                dds_topic: format!("rt{ns}/{ACTIVITY_TOPIC}"),
                checked: None,
                wanted: false,
            },
            write: WarnCounter::default(),
        }
    }
}

impl Outlet<'_> {
    fn publish(&mut self, cmd: VelocityCommand, core: &SearchCore<Pcg64Mcg>) {
        let log = &*self.e.base.log;
        let stamp_ns = core.last_answered_ns().unwrap_or(0);
        let sim_ns = u64::try_from(stamp_ns).unwrap_or(0);
        // The activity first: the simulator steps once it has every command, so a reader
        // beside it receives the activity before the next step begins.
        let on_dds =
            self.activity_readers
                .wanted(self.context, &self.e.base.node, &self.e.activity);
        if on_dds || self.tapped_activity.is_some() {
            let header = Header::new(Time::from_nanos(stamp_ns), self.frame.clone());
            let m = SearchActivity::new(header, core.controller().activity());
            if let Some(tap) = self.tap {
                tap.record(self.tapped_activity, sim_ns, &m);
            }
            if on_dds && let Err(err) = self.e.activity.publish(m) {
                self.write
                    .warn(log, || format!("{ACTIVITY_TOPIC}: {err:?}"));
            }
        }
        let twist = Twist::from(cmd);
        if let Some(tap) = self.tap {
            tap.record(self.tapped_cmd, sim_ns, &twist);
        }
        if let Err(err) = self.e.cmd_vel.publish(twist) {
            self.write.warn(log, || format!("cmd_vel: {err:?}"));
        }
    }

    /// The parameters in force as ROS parameters, so `ros2 param get` shows them.
    fn reflect(&self, params: &StrategyParams) {
        for (spec, &value) in params.strategy().params().iter().zip(params.values()) {
            self.e
                .base
                .parameters
                .reflect(spec.name, ParameterValue::Double(value));
        }
    }
}

/// User changes of the ROS parameters, applied to `core` from the next observation on.
fn apply_parameter_changes(
    e: &Endpoints,
    core: &mut SearchCore<Pcg64Mcg>,
    summary: &mut Summary,
    rejected: &mut WarnCounter,
) {
    let log = &*e.base.log;
    for (name, value) in e.base.parameters.take_changes() {
        let Some(value) = as_f64(&value) else {
            continue;
        };
        summary.ros_parameter_changes += 1;
        let result = core
            .params()
            .index_of(&name)
            .and_then(|k| core.params().with_value(k, value).ok())
            .ok_or_else(|| "not a finite value of one of the strategy's parameters".to_string())
            .and_then(|p| core.set_params(p).map_err(|e| e.to_string()));
        match result {
            Ok(()) => log.info(|| {
                format!("{name} = {value} from a parameter client, from this observation on")
            }),
            Err(err) => rejected.warn(log, || format!("parameter {name} = {value}: {err}")),
        }
    }
}

/// Run the node in `context` until `stop` turns true (or its value's sender is dropped).
/// Needs a tokio `LocalSet` (the parameter services run in a local task).
pub async fn run(
    context: Context,
    settings: Settings,
    mut stop: watch::Receiver<bool>,
) -> Result<Summary, DdsError> {
    let e = endpoints(&context, &settings)?;
    let log = &*e.base.log;
    let mut core = new_core(&settings)?;
    let mut summary = Summary {
        robot_id: settings.robot_id,
        ..Summary::default()
    };
    let mut malformed = WarnCounter::default();
    let mut rejected = WarnCounter::default();
    let mut late = WarnCounter::default();
    let mut held_since: Option<tokio::time::Instant> = None;
    let mut observations = Box::pin(e.observation.async_stream());
    let mut assignments = e.assignments.as_ref().map(|s| Box::pin(s.async_stream()));
    let mut out = Outlet::new(&context, &e, &settings);
    while !*stop.borrow() {
        let hold_deadline = held_since.map(|t| t + settings.options.parameter_wait);
        tokio::select! {
            changed = stop.changed() => {
                if changed.is_err() {
                    break;
                }
            }
            item = observations.next() => {
                let Some(item) = item else { break };
                // User changes of the ROS parameters first: they apply to this observation.
                apply_parameter_changes(&e, &mut core, &mut summary, &mut rejected);
                match item {
                    Ok((obs, _info)) => match core.on_observation(obs) {
                        Outcome::Command(cmd) => {
                            held_since = None;
                            out.publish(cmd, &core);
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
                        let before = core.current().cloned();
                        match core.on_assignment(&msg) {
                            Ok(answer) => {
                                if let Some(cmd) = answer {
                                    held_since = None;
                                    out.publish(cmd, &core);
                                }
                                if core.current() != before.as_ref() {
                                    out.reflect(core.params());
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
                    out.publish(cmd, &core);
                }
            }
        }
    }
    summary.counters = core.counters();
    summary.malformed_messages = malformed.count;
    summary.rejected_assignments = core.counters().rejected_assignments;
    summary.write_errors = out.write.count;
    Ok(summary)
}
