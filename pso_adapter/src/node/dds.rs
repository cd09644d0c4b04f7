//! The adapter node's DDS shell: one ros2-client node `<ns>/pso_adapter` with its log and
//! (read-only) ROS parameters ([`NodeBase`]), its endpoints, and the loop that feeds
//! [`AdapterCore`].

use epuck_interfaces::dds::{self as shared, DdsError, NodeBase, WarnCounter};
use epuck_interfaces::msg::builtin_interfaces::Time;
use epuck_interfaces::msg::epuck::{
    Observation, ParticleState, SearchParameters, UnresponsiveRobots,
};
use epuck_interfaces::msg::sensor_msgs::Illuminance;
use epuck_interfaces::seeds::{Stream, derive};
use futures::StreamExt;
use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;
use ros2_client::{Context, Publisher, Subscription};
use tokio::sync::watch;

use super::core::{AdapterCore, Output, Summary};
use super::settings::{FitnessFrom, NEIGHBOURHOOD_TOPIC, Settings, UNRESPONSIVE_TOPIC};
use crate::Rejected;

/// Particle states of up to 50 neighbours may arrive at once: the depth of their reader
/// and of the channel from the task that reads them.
const STATES_DEPTH: usize = 64;

/// The node's endpoints (the topic table in [`super`]), and the node they are made on.
struct Endpoints {
    assign: Publisher<SearchParameters>,
    states_out: Publisher<ParticleState>,
    /// Read by a task of its own (see [`run`]), which takes it.
    states_in: Option<Subscription<ParticleState>>,
    unresponsive: Subscription<UnresponsiveRobots>,
    /// The samples' reader: one of the two, as `--fitness-from` says.
    intensity: Option<Subscription<Illuminance>>,
    observation: Option<Subscription<Observation>>,
    /// The node, its log and its (read-only) parameters; last, so it goes after its
    /// endpoints.
    base: NodeBase,
}

fn endpoints(context: &Context, settings: &Settings) -> Result<Endpoints, DdsError> {
    let mut base = NodeBase::start(context, settings)?;
    let node = &mut base.node;
    let ns = settings.namespace.as_str();
    let qos = shared::reliable(10);
    let reader_qos = shared::input_reader(settings.options.best_effort_inputs, 10);
    let states_qos = shared::reliable_reader(STATES_DEPTH);
    let assign = shared::publisher(node, ns, "search_parameters", &shared::latched())?;
    let (topic_ns, topic_base) = NEIGHBOURHOOD_TOPIC;
    let states_out = shared::publisher(node, topic_ns, topic_base, &qos)?;
    let states_in = shared::subscription(node, topic_ns, topic_base, &states_qos)?;
    let (gone_ns, gone_base) = UNRESPONSIVE_TOPIC;
    let unresponsive = shared::subscription(node, gone_ns, gone_base, &shared::latched())?;
    // The samples' reader last: a launch starts stepping once it exists, and then every
    // endpoint of the node does.
    let (intensity, observation) = match settings.options.fitness_from {
        FitnessFrom::Intensity => (
            Some(shared::subscription(node, ns, "intensity", &reader_qos)?),
            None,
        ),
        FitnessFrom::Observation => (
            None,
            Some(shared::subscription(node, ns, "observation", &reader_qos)?),
        ),
    };
    shared::announce(node);
    Ok(Endpoints {
        assign,
        states_out,
        states_in: Some(states_in),
        unresponsive,
        intensity,
        observation,
        base,
    })
}

/// The robot's particle, from the settings, with the robot's own particle stream of the
/// seed.
fn new_core(settings: &Settings) -> Result<AdapterCore<Pcg64Mcg>, DdsError> {
    let rng = Pcg64Mcg::seed_from_u64(derive(
        settings.seed,
        Stream::Particle,
        settings.setup.robot_id as u64,
    ));
    AdapterCore::new(settings.setup.clone(), rng).map_err(DdsError::Node)
}

/// What the node writes: the core's outputs published (and handed to a recorder in this
/// process, at the sim time of the sample they were decided on) and counted.
struct Outlet<'a> {
    setup: &'a crate::node::core::AdapterSetup,
    assign: &'a Publisher<SearchParameters>,
    states_out: &'a Publisher<ParticleState>,
    log: &'a epuck_interfaces::ros_log::NodeLog,
    tap: Option<&'a epuck_interfaces::dds::Tap>,
    tapped_assign: Option<epuck_interfaces::dds::TapTopic>,
    tapped_state: Option<epuck_interfaces::dds::TapTopic>,
    write: WarnCounter,
}

impl<'a> Outlet<'a> {
    fn new(settings: &'a Settings, e: &'a Endpoints) -> Self {
        let tap = settings.tap.as_ref();
        let ns = settings.namespace.as_str();
        let (topic_ns, topic_base) = NEIGHBOURHOOD_TOPIC;
        Self {
            setup: &settings.setup,
            assign: &e.assign,
            states_out: &e.states_out,
            log: &e.base.log,
            tap,
            tapped_assign: tap.and_then(|t| {
                t.topic::<SearchParameters>(ns, "search_parameters", &shared::latched())
            }),
            tapped_state: tap.and_then(|t| {
                t.topic::<ParticleState>(topic_ns, topic_base, &shared::reliable(10))
            }),
            write: WarnCounter::default(),
        }
    }
}

impl Outlet<'_> {
    fn carry(&mut self, outs: Vec<Output>, now_ns: u64, summary: &mut Summary) {
        let log = self.log;
        for o in outs {
            summary.record(&o, self.setup);
            match o {
                Output::Assign(a) => {
                    if let Some(tap) = self.tap {
                        tap.record(self.tapped_assign, now_ns, &a);
                    }
                    if let Err(e) = self.assign.publish(a) {
                        self.write.warn(log, || format!("search_parameters: {e:?}"));
                    }
                }
                Output::Broadcast(b) => {
                    if let Some(tap) = self.tap {
                        tap.record(self.tapped_state, now_ns, &b);
                    }
                    if let Err(e) = self.states_out.publish(b) {
                        self.write.warn(log, || format!("particle state: {e:?}"));
                    }
                }
                Output::Evaluated { .. } => {}
                Output::MovedWithout { iteration, missing } => {
                    log.warn(|| format!(
                        "iteration {iteration}: moved without the states of robots {missing:?} (unresponsive or neighbour timeout)"
                    ));
                }
                Output::CannotScale {
                    iteration,
                    candidate,
                    error,
                } => log.error(|| {
                    format!("iteration {iteration}: cannot scale {candidate:?}: {error}")
                }),
            }
        }
    }
}

/// The fitness samples, `(stamp, value)`, from whichever reader `--fitness-from` made.
type Samples<'a> = std::pin::Pin<Box<dyn futures::Stream<Item = Result<(Time, f64), String>> + 'a>>;

fn samples(e: &Endpoints) -> Samples<'_> {
    match (&e.intensity, &e.observation) {
        (Some(s), _) => Box::pin(s.async_stream().map(|r| {
            r.map(|(m, _)| (m.header.stamp, m.illuminance))
                .map_err(|e| e.to_string())
        })),
        (_, Some(s)) => Box::pin(s.async_stream().map(|r| {
            r.map(|(m, _)| (m.header.stamp, m.intensity))
                .map_err(|e| e.to_string())
        })),
        (None, None) => Box::pin(futures::stream::pending()),
    }
}

/// The neighbours' states are read by a task of their own: `select!` polls every branch
/// whenever the loop wakes (once per control step, for the intensity sample), and each
/// poll of a reliable DDS stream walks the sequence numbers of every writer on the topic
/// (50 adapters). Profiled in the one-process launch, that walk was the adapters' largest
/// cost from iteration 1 on (BENCHMARKS.md, "Neighbours' states in a task of their own").
/// The task wakes only when a state arrives; the bounded channel keeps the reader's
/// back-pressure.
fn forward_states(
    states_in: Option<Subscription<ParticleState>>,
) -> (
    tokio::sync::mpsc::Receiver<Result<ParticleState, String>>,
    tokio::task::JoinHandle<()>,
) {
    let (states_tx, states) = tokio::sync::mpsc::channel(STATES_DEPTH);
    let task = tokio::task::spawn_local(async move {
        let Some(states_in) = states_in else { return };
        let mut stream = Box::pin(states_in.async_stream());
        while let Some(item) = stream.next().await {
            let item = item.map(|(m, _info)| m).map_err(|e| e.to_string());
            if states_tx.send(item).await.is_err() {
                break;
            }
        }
    });
    (states, task)
}

/// Run the node in `context` until `stop` turns true (or its sender is dropped). Needs a
/// tokio `LocalSet` (the neighbours' states are read by a local task).
pub async fn run(
    context: Context,
    settings: Settings,
    mut stop: watch::Receiver<bool>,
) -> Result<Summary, DdsError> {
    let mut e = endpoints(&context, &settings)?;
    let log = &*e.base.log;
    let mut core = new_core(&settings)?;
    let mut summary = Summary {
        robot_id: settings.setup.robot_id,
        ..Summary::default()
    };
    let mut malformed = WarnCounter::default();
    let mut rejected = WarnCounter::default();
    let (mut states, forward) = forward_states(e.states_in.take());
    let mut unresponsive_stream = Box::pin(e.unresponsive.async_stream());
    let mut samples = samples(&e);
    let mut out = Outlet::new(&settings, &e);
    let mut now_ns = 0u64;
    let mut failure = None;
    while !*stop.borrow() {
        tokio::select! {
            changed = stop.changed() => {
                if changed.is_err() {
                    break;
                }
            }
            item = samples.next() => {
                let Some(item) = item else { break };
                match item {
                    Ok((stamp, value)) => {
                        summary.samples += 1;
                        now_ns = shared::time_ns(stamp);
                        match core.on_sample(stamp, value) {
                            Ok(outs) => out.carry(outs, now_ns, &mut summary),
                            Err(e) => {
                                failure = Some(DdsError::Node(format!("adapter: {e}")));
                                break;
                            }
                        }
                    }
                    Err(e) => malformed.warn(log, || format!("intensity dropped: {e}")),
                }
            }
            item = states.recv() => {
                let Some(item) = item else { break };
                match item {
                    Ok(m) => match core.on_neighbour(&m) {
                        Ok(outs) => {
                            summary.neighbour_states_used += 1;
                            out.carry(outs, now_ns, &mut summary);
                        }
                        Err(Rejected::NotANeighbour(_)) => {}
                        Err(e) => {
                            summary.record_rejected(&e);
                            rejected.warn(log, || format!(
                                "particle state of robot {} (iteration {}) rejected: {e}",
                                m.robot_id, m.iteration
                            ));
                        }
                    },
                    Err(e) => malformed.warn(log, || format!("particle state dropped: {e}")),
                }
            }
            item = unresponsive_stream.next() => {
                let Some(item) = item else { break };
                match item {
                    Ok((m, _)) => {
                        summary.unresponsive_updates += 1;
                        let outs = core.on_unresponsive(&m.robots);
                        out.carry(outs, now_ns, &mut summary);
                    }
                    Err(e) => malformed.warn(log, || format!("unresponsive robots dropped: {e}")),
                }
            }
        }
    }
    forward.abort();
    if let Some(e) = failure {
        return Err(e);
    }
    summary.malformed_messages = malformed.count;
    summary.write_errors = out.write.count;
    Ok(summary)
}
