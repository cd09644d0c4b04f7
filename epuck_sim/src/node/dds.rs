//! The DDS shell: one ros2-client participant and node (`/epuck_sim`), the publishers and
//! subscriptions of the topic table in [`super`], and the stepping loop. Everything the loop
//! publishes is made by [`super::convert`]; what a command does is decided by
//! [`super::lockstep::CommandBoard`]; the world's clock is [`super::session::Session`].

use std::collections::HashMap;
use std::pin::Pin;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use futures::stream::{SelectAll, Stream, StreamExt};
use ros2_client::{
    Context, ContextOptions, MessageInfo, Name, Node, NodeName, NodeOptions, Publisher, QosProfile,
    ROSTime, ReadResult, Subscription,
};
use serde::Serialize;

use epuck_interfaces::msg::RosMessageType;
use epuck_interfaces::msg::epuck::{Observation, RelativeLocalisation, SwarmStatus};
use epuck_interfaces::msg::geometry_msgs::Twist;
use epuck_interfaces::msg::nav_msgs::Odometry;
use epuck_interfaces::msg::rosgraph_msgs::Clock;
use epuck_interfaces::msg::sensor_msgs::{Illuminance, Range};
use epuck_interfaces::msg::visualization_msgs::MarkerArray;
use epuck_interfaces::robot::PROXIMITY_SENSORS;

use super::config::{AnswersBy, Mode, Settings};
use super::convert::{self, IrInverse, RobotFrames};
use super::lockstep::{CommandBoard, Received};
use super::session::Session;

/// QoS of every topic the node writes: reliable, volatile, keep last 10 (rclpy's default
/// profile). A reliable writer matches both reliable (rclpy default) and best-effort
/// (`qos_profile_sensor_data`, rclcpp `ClockQoS`) readers. A full send window fails the
/// write at once (counted, logged) instead of stalling the simulation.
pub fn writer_qos() -> QosProfile {
    epuck_interfaces::dds::reliable(10)
}

/// QoS of the `cmd_vel` subscriptions: reliable, volatile, keep last 10, as rclpy's and
/// the e-puck driver's defaults. Reliable publishers (the ROS default) match; best-effort
/// publishers do not.
pub fn reader_qos() -> QosProfile {
    epuck_interfaces::dds::reliable_reader(10)
}

/// Wall period of `/swarm/markers`.
const MARKER_PERIOD: Duration = Duration::from_millis(100);
/// Wall window of the real-time factor reported on `/swarm/status`.
const RTF_WINDOW: Duration = Duration::from_secs(1);
/// Most samples read from one `cmd_vel` reader per step outside the wait (a flood cannot
/// stall the loop; the rest are read next step).
const MAX_DRAIN: usize = 64;
/// How long the writers are kept after the last step of a run with `--steps`.
const LINGER: Duration = Duration::from_millis(500);
/// How many of each kind of warning are printed before they are only counted.
const WARN_LIMIT: u64 = 10;

/// Why the node could not run.
#[derive(Debug, thiserror::Error)]
pub enum NodeError {
    #[error("DDS: {0}")]
    Dds(String),
    #[error(transparent)]
    Sim(#[from] crate::SimError),
    #[error("runtime: {0}")]
    Runtime(String),
}

fn dds<E: std::fmt::Debug>(what: &str) -> impl FnOnce(E) -> NodeError + '_ {
    move |e| NodeError::Dds(format!("{what}: {e:?}"))
}

/// What the run did, printed at exit (`--summary-json`).
#[derive(Debug, Clone, Default, Serialize)]
pub struct Summary {
    pub robots: usize,
    pub mode: Option<Mode>,
    pub domain_id: u16,
    pub steps: u64,
    pub sim_time_s: f64,
    /// Wall time of the stepping loop (after the start wait).
    pub wall_s: f64,
    pub steps_per_s: f64,
    pub real_time_factor: f64,
    /// Wall seconds from node start until DDS entities existed.
    pub setup_s: f64,
    /// Wall seconds from node start until every robot was connected (`cmd_vel` has a
    /// publisher or sent a command, and `odom` has a subscriber); absent if that never
    /// happened.
    pub all_connected_after_s: Option<f64>,
    /// Wall seconds spent in the start wait (`--wait-for-robots`).
    pub start_wait_s: f64,
    pub connected_at_start: usize,
    pub connected_at_end: usize,
    pub answers: u64,
    pub stale_commands: u64,
    pub rejected_commands: u64,
    pub malformed_messages: u64,
    pub timed_out_steps: u64,
    pub late_robot_steps: u64,
    /// Times a robot stopped being waited for (`--give-up-after-steps`).
    pub given_up: u64,
    pub write_errors: u64,
    /// Wall seconds spent making and writing messages, waiting for commands, and stepping
    /// the world.
    pub publish_s: f64,
    pub wait_s: f64,
    pub world_s: f64,
    /// CPU seconds (user + system, all threads) of this process over the whole run, from
    /// `/proc/self/stat` (Linux; assumes the usual 100 ticks per second).
    pub cpu_s: Option<f64>,
    pub targets_found: u64,
    pub iteration: u64,
    pub interrupted: bool,
}

/// CPU time of this process so far (Linux).
fn process_cpu_s() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // Fields after the parenthesised command name; utime and stime are fields 14 and 15.
    let rest = &stat[stat.rfind(')')? + 2..];
    let fields: Vec<&str> = rest.split_whitespace().collect();
    let ticks: f64 = fields.get(11)?.parse::<f64>().ok()? + fields.get(12)?.parse::<f64>().ok()?;
    Some(ticks / 100.0)
}

/// Rate-limited warnings on stderr.
#[derive(Default)]
struct Warnings {
    malformed: u64,
    rejected: u64,
    write: u64,
}

fn warn_limited(counter: &mut u64, message: impl FnOnce() -> String) {
    *counter += 1;
    if *counter <= WARN_LIMIT {
        eprintln!("[epuck_sim] warning: {}", message());
        if *counter == WARN_LIMIT {
            eprintln!("[epuck_sim] (further warnings of this kind are only counted)");
        }
    }
}

fn now_ros() -> ROSTime {
    let ns = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as i64);
    ROSTime::from_nanos(ns)
}

struct RobotIo {
    frames: RobotFrames,
    odom: Publisher<Odometry>,
    intensity: Publisher<Illuminance>,
    ps: Vec<Publisher<Range>>,
    relative_localisation: Publisher<RelativeLocalisation>,
    observation: Publisher<Observation>,
    cmd_vel: Subscription<Twist>,
}

/// The per-robot topics the node writes, in [`Links::readers`] order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum OutTopic {
    Odom,
    Intensity,
    Ps(usize),
    RelativeLocalisation,
    Observation,
}

const OUT_TOPICS: usize = 4 + PROXIMITY_SENSORS;

impl OutTopic {
    fn index(self) -> usize {
        match self {
            Self::Odom => 0,
            Self::Intensity => 1,
            Self::Ps(k) => 2 + k,
            Self::RelativeLocalisation => 2 + PROXIMITY_SENSORS,
            Self::Observation => 3 + PROXIMITY_SENSORS,
        }
    }

    fn all() -> impl Iterator<Item = Self> {
        [Self::Odom, Self::Intensity]
            .into_iter()
            .chain((0..PROXIMITY_SENSORS).map(Self::Ps))
            .chain([Self::RelativeLocalisation, Self::Observation])
    }

    fn base_name(self) -> String {
        match self {
            Self::Odom => "odom".into(),
            Self::Intensity => "intensity".into(),
            Self::Ps(k) => format!("ps{k}"),
            Self::RelativeLocalisation => "relative_localisation".into(),
            Self::Observation => "observation".into(),
        }
    }
}

impl RobotIo {
    fn subscription_count(&self, node: &Node, topic: OutTopic) -> usize {
        match topic {
            OutTopic::Odom => self.odom.get_subscription_count(node),
            OutTopic::Intensity => self.intensity.get_subscription_count(node),
            OutTopic::Ps(k) => self.ps[k].get_subscription_count(node),
            OutTopic::RelativeLocalisation => {
                self.relative_localisation.get_subscription_count(node)
            }
            OutTopic::Observation => self.observation.get_subscription_count(node),
        }
    }
}

/// Which robots have a controller on the other end, and which per-robot topics have
/// readers (a topic nobody reads is not written: 50 robots have 600 of them, and writing
/// costs the loop even without readers). From the participant's discovery database (a
/// complete snapshot; rustdds's matched-endpoint *events*, which ros2-client's
/// `get_publisher_count` is built on, are dropped in bursts: with 600 remote readers only
/// about half the robots showed up as matched), or'ed with ros2-client's matching (which
/// also knows endpoints of this participant). A reader that appears is written to from the
/// next refresh on, at most [`LINKS_PERIOD`] later.
struct Links {
    /// DDS topic name → (robot, `None` for `cmd_vel`, or the topic written).
    topics: HashMap<String, (usize, Option<OutTopic>)>,
    twist_type: String,
    cmd_writer: Vec<bool>,
    /// Readers per robot and topic (the larger of ros2-client's count and the discovery
    /// snapshot's).
    readers: Vec<[usize; OUT_TOPICS]>,
    /// Write every topic whether or not it has readers (`--publish-unread`).
    publish_unread: bool,
    /// Topics that must have (at least so many) readers for a robot to be connected
    /// (empty: odom or observation).
    start_readers: Vec<(OutTopic, usize)>,
    refreshed: Option<Instant>,
}

/// How often the discovery snapshot is taken while stepping.
const LINKS_PERIOD: Duration = Duration::from_millis(100);

impl Links {
    fn new(settings: &Settings) -> Self {
        let n = settings.world.robots;
        let mut topics = HashMap::with_capacity((1 + OUT_TOPICS) * n);
        for i in 0..n {
            let ns = settings.namespace(i);
            topics.insert(format!("rt{ns}/cmd_vel"), (i, None));
            for t in OutTopic::all() {
                topics.insert(format!("rt{ns}/{}", t.base_name()), (i, Some(t)));
            }
        }
        Self {
            topics,
            twist_type: epuck_interfaces::dds::type_name::<Twist>().dds_msg_type(),
            cmd_writer: vec![false; n],
            readers: vec![[0; OUT_TOPICS]; n],
            publish_unread: settings.publish_unread,
            start_readers: settings
                .start_readers
                .iter()
                .filter_map(|spec| {
                    let (name, count) = super::config::reader_requirement(spec)?;
                    OutTopic::all()
                        .find(|t| t.base_name() == name)
                        .map(|t| (t, count))
                })
                .collect(),
            refreshed: None,
        }
    }

    fn refresh(&mut self, context: &Context, node: &Node, robots: &[RobotIo]) {
        use ros2_client::dds::rustdds::policy::Reliability as DdsReliability;
        let dp = context.domain_participant();
        for (i, r) in robots.iter().enumerate() {
            self.cmd_writer[i] = r.cmd_vel.get_publisher_count(node) > 0;
            for t in OutTopic::all() {
                self.readers[i][t.index()] = r.subscription_count(node, t);
            }
        }
        for w in dp.discovered_writers() {
            let t = &w.publication_topic_data;
            // Only writers our reliable reader can match: reliable, of type Twist.
            let reliable = matches!(t.reliability, Some(DdsReliability::Reliable { .. }));
            if let Some(&(i, None)) = self.topics.get(&t.topic_name)
                && reliable
                && t.type_name == self.twist_type
            {
                self.cmd_writer[i] = true;
            }
        }
        let mut discovered = vec![[0usize; OUT_TOPICS]; self.readers.len()];
        for r in dp.discovered_readers() {
            if let Some(&(i, Some(t))) = self.topics.get(r.subscription_topic_data.topic_name()) {
                discovered[i][t.index()] += 1;
            }
        }
        for (mine, seen) in self.readers.iter_mut().zip(discovered) {
            for (m, s) in mine.iter_mut().zip(seen) {
                *m = (*m).max(s);
            }
        }
        self.refreshed = Some(Instant::now());
    }

    fn refresh_if_due(&mut self, context: &Context, node: &Node, robots: &[RobotIo]) {
        if self.refreshed.is_none_or(|t| t.elapsed() >= LINKS_PERIOD) {
            self.refresh(context, node, robots);
        }
    }

    /// Whether robot `i`'s `topic` is to be written this step.
    fn wanted(&self, i: usize, topic: OutTopic) -> bool {
        self.publish_unread || self.readers[i][topic.index()] > 0
    }

    /// A controller is attached: `cmd_vel` has a writer, or it has sent a command, and
    /// every topic of `start_readers` (default: `odom` or `observation`) has a reader.
    fn connected(&self, board: &CommandBoard) -> usize {
        (0..self.cmd_writer.len())
            .filter(|&i| {
                let r = &self.readers[i];
                let read = if self.start_readers.is_empty() {
                    r[OutTopic::Odom.index()] > 0 || r[OutTopic::Observation.index()] > 0
                } else {
                    self.start_readers.iter().all(|(t, k)| r[t.index()] >= *k)
                };
                (self.cmd_writer[i] || board.heard(i)) && read
            })
            .count()
    }
}

fn publisher<M: RosMessageType + Serialize>(
    node: &mut Node,
    namespace: &str,
    base: &str,
) -> Result<Publisher<M>, NodeError> {
    epuck_interfaces::dds::publisher(node, namespace, base, &writer_qos())
        .map_err(|e| NodeError::Dds(e.to_string()))
}

type CommandStream<'a> =
    Pin<Box<dyn Stream<Item = (usize, ReadResult<(Twist, MessageInfo)>)> + 'a>>;

/// Run the node until `settings.steps` steps are done or `stop` is set, in a DDS
/// participant of its own on `settings.domain_id`. Blocks the calling thread.
pub fn run(settings: Settings, stop: Arc<AtomicBool>) -> Result<Summary, NodeError> {
    let started = Instant::now();
    let context = Context::with_options(ContextOptions::new().domain_id(settings.domain_id))
        .map_err(dds("create DDS participant"))?;
    block_on(run_async(context, settings, stop, started))
}

/// [`run`] in an existing participant (e.g. one shared with the controllers of a launcher
/// that puts every node in one process; `settings.domain_id` is then not used). Blocks the
/// calling thread (it runs its own single-threaded tokio runtime), so give it a thread.
///
/// Endpoints of the same participant are not in its discovery database, so controllers in
/// it count as attached once they have sent a command (or when ros2-client reports them
/// matched); `--wait-for-robots` then needs them to send a first command unprompted.
pub fn run_with_context(
    context: Context,
    settings: Settings,
    stop: Arc<AtomicBool>,
) -> Result<Summary, NodeError> {
    block_on(run_async(context, settings, stop, Instant::now()))
}

fn block_on(
    run: impl std::future::Future<Output = Result<Summary, NodeError>>,
) -> Result<Summary, NodeError> {
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_time()
        .build()
        .map_err(|e| NodeError::Runtime(e.to_string()))?;
    let local = tokio::task::LocalSet::new();
    local.block_on(&runtime, run)
}

/// `started`: when the node started (the figures in [`Summary`] count from it).
async fn run_async(
    context: Context,
    settings: Settings,
    stop: Arc<AtomicBool>,
    started: Instant,
) -> Result<Summary, NodeError> {
    let n = settings.world.robots;
    let mut session = Session::new(&settings)?;
    let inverse = IrInverse::new(&session.world().config().proximity);
    if inverse.is_none() {
        eprintln!(
            "[epuck_sim] warning: the IR response table is not strictly decreasing, so raw \
             values have no distance: ps0..ps7 carry range = NaN"
        );
    }
    for key in &settings.ignored_keys {
        eprintln!(
            "[epuck_sim] note: configuration key `{key}` is not a simulator setting; ignored"
        );
    }

    let mut node = context
        .new_node(
            NodeName::new("/", "epuck_sim").map_err(dds("node name"))?,
            NodeOptions::new().enable_rosout(false),
        )
        .map_err(dds("create node"))?;
    let spinner = node.spinner().map_err(dds("spinner"))?;
    tokio::task::spawn_local(async move {
        if let Err(e) = spinner.spin().await {
            eprintln!("[epuck_sim] spinner stopped: {e:?}");
        }
    });

    let clock_pub = publisher::<Clock>(&mut node, "/", "clock")?;
    let status_pub = publisher::<SwarmStatus>(&mut node, "/swarm", "status")?;
    let markers_pub = publisher::<MarkerArray>(&mut node, "/swarm", "markers")?;
    let mut robots = Vec::with_capacity(n);
    for i in 0..n {
        let ns = settings.namespace(i);
        let cmd_qos = epuck_interfaces::dds::input_reader(settings.best_effort_commands, 10);
        let cmd_topic = node
            .create_topic(
                &Name::new(&ns, "cmd_vel").map_err(dds("topic name"))?,
                epuck_interfaces::dds::type_name::<Twist>(),
                &cmd_qos,
            )
            .map_err(dds("create topic"))?;
        robots.push(RobotIo {
            frames: RobotFrames::new(&ns),
            odom: publisher(&mut node, &ns, "odom")?,
            intensity: publisher(&mut node, &ns, "intensity")?,
            ps: (0..PROXIMITY_SENSORS)
                .map(|k| publisher(&mut node, &ns, &format!("ps{k}")))
                .collect::<Result<_, _>>()?,
            relative_localisation: publisher(&mut node, &ns, "relative_localisation")?,
            observation: publisher(&mut node, &ns, "observation")?,
            cmd_vel: node
                .create_subscription(&cmd_topic, Some(cmd_qos))
                .map_err(dds("create subscription"))?,
        });
    }
    let setup_s = started.elapsed().as_secs_f64();
    if let Some(ready) = &settings.ready {
        ready.store(true, Ordering::Release);
    }
    eprintln!(
        "[epuck_sim] {n} robots under {}_<i>, domain {}, {:?} mode, {} topics, ready after {:.2} s",
        settings.namespace_prefix,
        context.domain_id(),
        settings.mode,
        3 + n * (1 + OUT_TOPICS),
        setup_s
    );

    let mut commands: SelectAll<CommandStream<'_>> = SelectAll::new();
    for (i, r) in robots.iter().enumerate() {
        commands.push(Box::pin(r.cmd_vel.async_stream().map(move |m| (i, m))));
    }

    let mut board = CommandBoard::new(n, settings.give_up_after_steps);
    let mut links = Links::new(&settings);
    let mut warnings = Warnings::default();
    let mut summary = Summary {
        robots: n,
        mode: Some(settings.mode),
        domain_id: context.domain_id(),
        setup_s,
        ..Summary::default()
    };

    // Start wait: until enough robots are connected. Commands arriving meanwhile are kept.
    let wait_started = Instant::now();
    if settings.wait_for_robots > 0 {
        let deadline = wait_started + settings.start_timeout;
        loop {
            links.refresh(&context, &node, &robots);
            let c = links.connected(&board);
            if c >= settings.wait_for_robots {
                break;
            }
            if Instant::now() >= deadline || stop.load(Ordering::Relaxed) {
                eprintln!(
                    "[epuck_sim] warning: only {c} of the {} robots waited for are connected after {:.1} s; starting anyway",
                    settings.wait_for_robots,
                    settings.start_timeout.as_secs_f64()
                );
                break;
            }
            let tick = tokio::time::sleep(Duration::from_millis(20));
            tokio::pin!(tick);
            loop {
                tokio::select! {
                    item = commands.next() => match item {
                        Some(item) => handle(item, &mut board, None, &mut summary, &mut warnings, &settings),
                        None => break,
                    },
                    _ = &mut tick => break,
                }
            }
        }
    }
    if !settings.start_delay.is_zero() {
        tokio::time::sleep(settings.start_delay).await;
    }
    summary.start_wait_s = wait_started.elapsed().as_secs_f64();
    links.refresh(&context, &node, &robots);
    summary.connected_at_start = links.connected(&board);
    if summary.connected_at_start == n {
        summary.all_connected_after_s = Some(started.elapsed().as_secs_f64());
    }
    eprintln!(
        "[epuck_sim] starting with {} of {n} robots connected after {:.2} s",
        summary.connected_at_start,
        started.elapsed().as_secs_f64()
    );

    let loop_started = Instant::now();
    let mut rtf = 0.0;
    let mut rtf_window = (Instant::now(), 0u64);
    let mut last_markers: Option<Instant> = None;
    let mut last_progress = Instant::now();
    let step_period = settings.realtime_period;
    let mut next_tick = Instant::now() + step_period;
    loop {
        // 1. Publish the observations of the current step.
        let t_publish = Instant::now();
        let published_at = now_ros();
        links.refresh_if_due(&context, &node, &robots);
        publish_step(
            &session,
            &robots,
            &links,
            inverse.as_ref(),
            &clock_pub,
            &status_pub,
            rtf,
            &mut summary,
            &mut warnings,
        );
        if last_markers.is_none_or(|t| t.elapsed() >= MARKER_PERIOD) {
            if let Err(e) = markers_pub.publish(convert::markers(session.world())) {
                warn_limited(&mut warnings.write, || format!("/swarm/markers: {e:?}"));
                summary.write_errors += 1;
            }
            last_markers = Some(Instant::now());
        }
        if settings.steps.is_some_and(|s| session.world().steps() >= s)
            || stop.load(Ordering::Relaxed)
        {
            summary.interrupted = stop.load(Ordering::Relaxed);
            break;
        }

        // 2. Collect commands.
        let t_wait = Instant::now();
        summary.publish_s += (t_wait - t_publish).as_secs_f64();
        let mut awaited = 0;
        match settings.mode {
            Mode::Lockstep => {
                links.refresh_if_due(&context, &node, &robots);
                board.begin_step(|i| links.cmd_writer[i]);
                awaited = board.outstanding();
                let deadline = tokio::time::Instant::now() + settings.lockstep_timeout;
                while !board.complete() {
                    tokio::select! {
                        item = commands.next() => match item {
                            Some(item) => handle(item, &mut board, Some(published_at), &mut summary, &mut warnings, &settings),
                            None => break,
                        },
                        _ = tokio::time::sleep_until(deadline) => {
                            let mut gone = Vec::new();
                            let late = board.time_out_reporting(&mut gone);
                            for i in gone {
                                eprintln!(
                                    "[epuck_sim] {}: no command for {} steps in a row; no longer waited for until it sends one",
                                    settings.namespace(i),
                                    settings.give_up_after_steps
                                );
                            }
                            if board.counters().timed_out_steps <= WARN_LIMIT || board.counters().timed_out_steps.is_multiple_of(1000) {
                                eprintln!(
                                    "[epuck_sim] step {}: {late} of {awaited} robots late after {} ms; they keep their last command (timed-out steps so far: {})",
                                    session.world().steps(),
                                    settings.lockstep_timeout.as_millis(),
                                    board.counters().timed_out_steps
                                );
                            }
                            break;
                        }
                    }
                }
                // Let the spinner (discovery, matching) and DDS run even when nobody is
                // awaited.
                tokio::task::yield_now().await;
            }
            Mode::Realtime => {
                board.begin_step(|_| false);
                let tick = tokio::time::sleep_until(next_tick.into());
                tokio::pin!(tick);
                loop {
                    tokio::select! {
                        item = commands.next() => match item {
                            Some(item) => handle(item, &mut board, None, &mut summary, &mut warnings, &settings),
                            None => break,
                        },
                        _ = &mut tick => break,
                    }
                }
                next_tick += step_period;
                // Fell far behind (suspended, overloaded): do not race to catch up.
                let now = Instant::now();
                if next_tick + 10 * step_period < now {
                    next_tick = now + step_period;
                }
            }
        }
        // Anything already received counts for this step too. Read every reader directly:
        // the merged stream only looks at readers whose waker fired, and this must not
        // depend on wake-ups.
        for (i, r) in robots.iter().enumerate() {
            for _ in 0..MAX_DRAIN {
                let item = match r.cmd_vel.take() {
                    Ok(Some(m)) => Ok(m),
                    Ok(None) => break,
                    Err(e) => Err(e),
                };
                handle(
                    (i, item),
                    &mut board,
                    Some(published_at),
                    &mut summary,
                    &mut warnings,
                    &settings,
                );
            }
        }

        // 3. Step.
        let t_world = Instant::now();
        summary.wait_s += (t_world - t_wait).as_secs_f64();
        let events = session.step(board.commands())?;
        summary.world_s += t_world.elapsed().as_secs_f64();
        if events.phase_changed {
            eprintln!(
                "[epuck_sim] iteration {}: scenario phase {} ({} targets of power {})",
                session.iteration(),
                session.phase(),
                session.world().targets().len(),
                session.world().targets().first().map_or(0.0, |t| t.power)
            );
        }
        if summary.all_connected_after_s.is_none() && {
            links.refresh_if_due(&context, &node, &robots);
            links.connected(&board) == n
        } {
            summary.all_connected_after_s = Some(started.elapsed().as_secs_f64());
            eprintln!(
                "[epuck_sim] all {n} robots connected after {:.2} s",
                started.elapsed().as_secs_f64()
            );
        }
        let steps = session.world().steps();
        if rtf_window.0.elapsed() >= RTF_WINDOW {
            let wall = rtf_window.0.elapsed().as_secs_f64();
            rtf = (steps - rtf_window.1) as f64 * settings.world.control_step_s / wall;
            rtf_window = (Instant::now(), steps);
        } else if steps < 64 {
            let wall = loop_started.elapsed().as_secs_f64().max(1e-9);
            rtf = steps as f64 * settings.world.control_step_s / wall;
        }
        if let Some(every) = settings.progress_every
            && last_progress.elapsed() >= every
        {
            last_progress = Instant::now();
            let c = board.counters();
            eprintln!(
                "[epuck_sim] step {steps}, sim {:.1} s, iteration {}, {:.0} steps/s ({:.1}x real time), awaited {awaited}, timed-out steps {}, rejected {}, targets found {}",
                session.world().time_s(),
                session.iteration(),
                rtf / settings.world.control_step_s,
                rtf,
                c.timed_out_steps,
                c.rejected,
                session.world().targets_found()
            );
        }
    }

    let wall = loop_started.elapsed().as_secs_f64();
    // Keep the writers a moment after the last step: dropping a reliable writer right after
    // its last write can lose that sample for readers in other processes (the last
    // intensity sample ends the adapters' last evaluation).
    if !summary.interrupted {
        tokio::time::sleep(LINGER).await;
    }
    let c = board.counters();
    summary.steps = session.world().steps();
    summary.sim_time_s = session.world().time_s();
    summary.wall_s = wall;
    summary.steps_per_s = summary.steps as f64 / wall.max(1e-9);
    summary.real_time_factor = summary.sim_time_s / wall.max(1e-9);
    summary.answers = c.answers;
    summary.stale_commands = c.stale;
    summary.rejected_commands = c.rejected;
    summary.timed_out_steps = c.timed_out_steps;
    summary.late_robot_steps = c.late_robot_steps;
    summary.targets_found = session.world().targets_found();
    summary.iteration = session.iteration();
    links.refresh(&context, &node, &robots);
    summary.connected_at_end = links.connected(&board);
    summary.given_up = c.given_up;
    summary.cpu_s = process_cpu_s();
    drop(commands);
    Ok(summary)
}

fn handle(
    (robot, item): (usize, ReadResult<(Twist, MessageInfo)>),
    board: &mut CommandBoard,
    published_at: Option<ROSTime>,
    summary: &mut Summary,
    warnings: &mut Warnings,
    settings: &Settings,
) {
    match item {
        Ok((twist, info)) => {
            // Sent after this step's observations? Without a source timestamp (or outside
            // lockstep) a command counts when it arrives.
            let fresh = match (settings.answers_by, published_at, info.source_timestamp()) {
                (AnswersBy::SourceTime, Some(p), Some(sent)) => sent >= p,
                _ => true,
            };
            let result = convert::command_from_twist(&twist);
            if let Received::Rejected(e) = board.offer(robot, result, fresh) {
                warn_limited(&mut warnings.rejected, || {
                    format!(
                        "{}/cmd_vel rejected ({e}): linear.x = {}, angular.z = {}; the robot keeps its last command",
                        settings.namespace(robot),
                        twist.linear.x,
                        twist.angular.z
                    )
                });
            }
        }
        Err(e) => {
            summary.malformed_messages += 1;
            warn_limited(&mut warnings.malformed, || {
                format!(
                    "{}/cmd_vel: unreadable message dropped: {e}",
                    settings.namespace(robot)
                )
            });
        }
    }
}

#[allow(clippy::too_many_arguments)]
fn publish_step(
    session: &Session,
    robots: &[RobotIo],
    links: &Links,
    inverse: Option<&IrInverse>,
    clock_pub: &Publisher<Clock>,
    status_pub: &Publisher<SwarmStatus>,
    rtf: f64,
    summary: &mut Summary,
    warnings: &mut Warnings,
) {
    let world = session.world();
    let mut failed = |what: &str, e: &dyn std::fmt::Debug, summary: &mut Summary| {
        summary.write_errors += 1;
        warn_limited(&mut warnings.write, || format!("publishing {what}: {e:?}"));
    };
    if let Err(e) = clock_pub.publish(convert::clock(world)) {
        failed("/clock", &e, summary);
    }
    for (i, r) in robots.iter().enumerate() {
        if links.wanted(i, OutTopic::Odom)
            && let Err(e) = r.odom.publish(convert::odometry(world, i, &r.frames))
        {
            failed("odom", &e, summary);
        }
        if links.wanted(i, OutTopic::Intensity)
            && let Err(e) = r
                .intensity
                .publish(convert::illuminance(world, i, &r.frames))
        {
            failed("intensity", &e, summary);
        }
        if (0..PROXIMITY_SENSORS).any(|k| links.wanted(i, OutTopic::Ps(k))) {
            let ranges = convert::proximity_ranges(world, i, inverse, &r.frames);
            for (k, (p, m)) in r.ps.iter().zip(ranges).enumerate() {
                if links.wanted(i, OutTopic::Ps(k))
                    && let Err(e) = p.publish(m)
                {
                    failed("ps", &e, summary);
                }
            }
        }
        if links.wanted(i, OutTopic::RelativeLocalisation)
            && let Err(e) = r
                .relative_localisation
                .publish(convert::relative_localisation(world, i, &r.frames))
        {
            failed("relative_localisation", &e, summary);
        }
        if links.wanted(i, OutTopic::Observation)
            && let Err(e) = r
                .observation
                .publish(convert::observation(world, i, &r.frames))
        {
            failed("observation", &e, summary);
        }
    }
    if let Err(e) = status_pub.publish(convert::swarm_status(session, rtf)) {
        failed("/swarm/status", &e, summary);
    }
}
