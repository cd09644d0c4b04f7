//! The simulator's DDS shell: one ros2-client node `/epuck_sim`, the endpoints of the topic
//! table in [`super`] ([`endpoints`]), and the stepping loop (here); what one step
//! publishes is [`publish`]. What is published is made by
//! [`convert`](super::core::convert); what a command does is decided by
//! [`CommandBoard`]; the world's clock is [`Session`]; who reads what is [`Links`].

use std::pin::Pin;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use epuck_interfaces::dds::{self as shared, DdsError, WarnCounter, dds};
use epuck_interfaces::msg::geometry_msgs::Twist;
use epuck_interfaces::proximity::IrInverse;
use futures::stream::{SelectAll, Stream, StreamExt};
use ros2_client::{Context, MessageInfo, NodeEvent, QosProfile, ReadResult};
use tokio::sync::watch;

use super::core::convert::{self, RobotFrames};
use super::core::links::{Links, OUT_TOPICS};
use super::core::lockstep::{CommandBoard, Received};
use super::core::session::{Session, StepEvents};
use super::core::{RealTimeFactor, Summary, is_answer};
use super::settings::{Mode, Settings};

mod endpoints;
mod publish;

use endpoints::{Endpoints, Tapped, endpoints, refresh_links};
use publish::report_timeout;

/// QoS of every topic the node writes: reliable, volatile, keep last 10 (rclpy's default
/// profile). A reliable writer matches both reliable (rclpy default) and best-effort
/// (`qos_profile_sensor_data`, rclcpp `ClockQoS`) readers. A full send window fails the
/// write at once (counted, logged) instead of stalling the simulation.
pub fn writer_qos() -> QosProfile {
    shared::reliable(10)
}

/// QoS of the `cmd_vel` subscriptions: reliable, volatile, keep last 10, as rclpy's and
/// the e-puck driver's defaults (best effort with `--best-effort-commands`).
pub fn reader_qos(best_effort: bool) -> QosProfile {
    shared::input_reader(best_effort, 10)
}

/// How often the discovery snapshot ([`Links`]) is taken while stepping.
const LINKS_PERIOD: Duration = Duration::from_millis(100);
/// Before step 0: how long the start wait takes commands between its checks, at least.
const START_POLL: Duration = Duration::from_millis(20);
/// The start wait's checks take at most 1 / (1 + this) of the node's thread: a check copies
/// every endpoint in the participant's discovery database, 25 000 of them in a 500-robot
/// one-process launch, and checking every [`START_POLL`] then kept the thread busy, taking
/// a core from the DDS threads that were matching the robots.
const START_CHECK_SHARE: u32 = 10;
/// Most samples read from one `cmd_vel` reader per step outside the wait (a flood cannot
/// stall the loop; the rest are read next step).
const MAX_DRAIN: usize = 64;
/// How long the writers are kept after the last step of a run that ends by itself.
const LINGER: Duration = Duration::from_millis(500);

/// Run the node in `context` until `settings.steps` steps are done or `stop` turns true.
/// Needs a tokio `LocalSet` ([`shared::block_on_local`]). `ready` is set once every DDS
/// entity of the node exists (a launcher starts the robots' nodes after that, so endpoints
/// are not all created at once).
///
/// Endpoints of the same participant are not in its discovery database, so controllers in
/// it count as attached once they have sent a command (or when ros2-client reports them
/// matched); `--wait-for-robots` then needs them to send a first command unprompted.
pub async fn run(
    context: Context,
    settings: Settings,
    stop: watch::Receiver<bool>,
    ready: Option<Arc<AtomicBool>>,
) -> Result<Summary, DdsError> {
    let started = Instant::now();
    let n = settings.robots();
    let o = &settings.options;
    let schedule = settings.schedule().map_err(DdsError::Node)?;
    let mut session = Session::new(settings.world.clone(), schedule, settings.world_seed)
        .map_err(|e| DdsError::Node(e.to_string()))?;
    let inverse = IrInverse::new(&session.world().config().proximity);
    let mut e = endpoints(&context, &settings)?;
    let frames: Vec<RobotFrames> = e.robots.iter().map(|r| r.frames.clone()).collect();
    start_node(&mut e, &settings, &frames, inverse.is_some())?;
    let setup_s = started.elapsed().as_secs_f64();
    if let Some(ready) = &ready {
        ready.store(true, Ordering::Release);
    }
    e.base.log.info(|| {
        format!(
            "{n} robots under {}_<i>, domain {}, {:?} mode, {} topics, ready after {setup_s:.2} s",
            o.namespace_prefix,
            context.domain_id(),
            o.mode,
            5 + n * (1 + OUT_TOPICS),
        )
    });
    let mut commands: SelectAll<CommandStream<'_>> = SelectAll::new();
    for (i, r) in e.robots.iter().enumerate() {
        commands.push(Box::pin(r.cmd_vel.async_stream().map(move |m| (i, m))));
    }
    let mut run = Run::new(&settings, &context, &e, started, setup_s);
    run.wait_for_robots(&mut commands, &stop).await;

    let loop_started = Instant::now();
    let mut pace = Pace::new(settings.world.control_step_s, settings.realtime_period);
    loop {
        // 1. Publish the observations of the current step.
        let t_publish = Instant::now();
        let published_at = now_ns();
        run.refresh_links_if_due();
        run.publish_step(&session, &frames, inverse.as_ref(), &mut pace);
        let interrupted = *stop.borrow();
        if settings.steps.is_some_and(|s| session.world().steps() >= s) || interrupted {
            run.summary.interrupted = interrupted;
            break;
        }
        // 2. Collect commands.
        let t_wait = Instant::now();
        run.summary.publish_s += (t_wait - t_publish).as_secs_f64();
        let awaited = match o.mode {
            Mode::Lockstep => {
                run.collect_lockstep(&mut commands, published_at, &session)
                    .await
            }
            Mode::Realtime => run.collect_realtime(&mut commands, &mut pace).await,
        };
        run.drain_commands(published_at);
        // 3. Step.
        let t_world = Instant::now();
        run.summary.wait_s += (t_world - t_wait).as_secs_f64();
        let events = session
            .step(run.board.commands())
            .map_err(|err| DdsError::Node(format!("world: {err}")))?;
        run.summary.world_s += t_world.elapsed().as_secs_f64();
        run.after_step(&session, events, awaited, &mut pace);
    }
    let wall = loop_started.elapsed().as_secs_f64();
    // Keep the writers a moment after the last step: dropping a reliable writer right after
    // its last write can lose that sample for readers in other processes (the last
    // intensity sample ends the adapters' last evaluation).
    if !run.summary.interrupted {
        tokio::time::sleep(LINGER).await;
    }
    drop(commands);
    Ok(run.finish(&session, wall))
}

/// What the node does once before its loop: warn when raw IR values have no distance,
/// publish the latched `/tf_static`, and start the spinner, which follows discovery and
/// matching (ros2-client's counts in [`Links`]).
fn start_node(
    e: &mut Endpoints,
    settings: &Settings,
    frames: &[RobotFrames],
    ir_inverse: bool,
) -> Result<(), DdsError> {
    if !ir_inverse {
        e.base.log.warn(|| {
            "the IR response table is not strictly decreasing, so raw values have no \
             distance: ps0..ps7 carry range = NaN"
                .into()
        });
    }
    let tf_static = convert::tf_static(&settings.world.geometry, frames);
    e.tapped.record(e.tapped.tf_static, 0, &tf_static);
    if let Err(err) = e.tf_static.publish(tf_static) {
        e.base
            .log
            .warn(|| format!("publishing /tf_static: {err:?}"));
    }
    let spinner = e.base.node.spinner().map_err(dds("spinner"))?;
    tokio::task::spawn_local(async move {
        if let Err(err) = spinner.spin().await {
            eprintln!("[epuck_sim] spinner stopped: {err:?}");
        }
    });
    Ok(())
}

type CommandStream<'a> =
    Pin<Box<dyn Stream<Item = (usize, ReadResult<(Twist, MessageInfo)>)> + 'a>>;

/// Wall-clock pacing of the loop: the real-time factor, when progress lines are due, and
/// the real-time mode's next tick.
struct Pace {
    rtf: RealTimeFactor,
    last_progress: Instant,
    next_tick: Instant,
    period: Duration,
}

impl Pace {
    fn new(control_step_s: f64, period: Duration) -> Self {
        let now = Instant::now();
        Self {
            rtf: RealTimeFactor::new(control_step_s, now),
            last_progress: now,
            next_tick: now + period,
            period,
        }
    }
}

/// The loop's state besides the world: the endpoints, who answered and who reads, and the
/// figures of the summary.
struct Run<'a> {
    settings: &'a Settings,
    context: &'a Context,
    e: &'a Endpoints,
    board: CommandBoard,
    links: Links,
    links_at: Option<Instant>,
    summary: Summary,
    malformed: WarnCounter,
    rejected: WarnCounter,
    write: WarnCounter,
    /// When the node started (the summary's times count from it).
    started: Instant,
}

impl<'a> Run<'a> {
    /// A run that has seen no robot yet; `setup_s`: how long the node took to start.
    fn new(
        settings: &'a Settings,
        context: &'a Context,
        e: &'a Endpoints,
        started: Instant,
        setup_s: f64,
    ) -> Self {
        let (n, o) = (settings.robots(), &settings.options);
        Self {
            settings,
            context,
            e,
            board: CommandBoard::new(n, o.give_up_after_steps),
            links: Links::new(
                n,
                |i| settings.robot_namespace(i),
                o.publish_unread,
                &o.wait_for_readers,
            ),
            links_at: None,
            summary: Summary {
                robots: n,
                mode: Some(o.mode),
                domain_id: context.domain_id(),
                setup_s,
                ..Summary::default()
            },
            malformed: WarnCounter::default(),
            rejected: WarnCounter::default(),
            write: WarnCounter::default(),
            started,
        }
    }
}

impl Run<'_> {
    fn refresh_links(&mut self) {
        refresh_links(&mut self.links, self.context, self.e);
        self.links_at = Some(Instant::now());
    }

    fn refresh_links_if_due(&mut self) {
        if self.links_at.is_none_or(|t| t.elapsed() >= LINKS_PERIOD) {
            self.refresh_links();
        }
    }

    /// Before step 0: until `--wait-for-robots` robots are connected (at most the start
    /// timeout), then the start delay. Commands arriving meanwhile are kept.
    async fn wait_for_robots(
        &mut self,
        commands: &mut SelectAll<CommandStream<'_>>,
        stop: &watch::Receiver<bool>,
    ) {
        let o = &self.settings.options;
        let wait_started = Instant::now();
        if o.wait_for_robots > 0 {
            let deadline = wait_started + o.start_timeout;
            loop {
                let checked = Instant::now();
                self.refresh_links();
                let check_cost = checked.elapsed();
                let c = self.links.connected(&self.board);
                if c >= o.wait_for_robots {
                    break;
                }
                if Instant::now() >= deadline || *stop.borrow() {
                    self.e.base.log.warn(|| format!(
                        "only {c} of the {} robots waited for are connected after {:.1} s; starting anyway",
                        o.wait_for_robots,
                        o.start_timeout.as_secs_f64()
                    ));
                    break;
                }
                let pause = START_POLL.max(check_cost * START_CHECK_SHARE);
                self.take_commands_until(commands, Instant::now() + pause)
                    .await;
            }
            if !o.settle.is_zero() {
                let settling = Instant::now();
                self.settle(commands, stop, deadline).await;
                self.summary.settle_s = settling.elapsed().as_secs_f64();
            }
        }
        if !o.start_delay.is_zero() {
            tokio::time::sleep(o.start_delay).await;
        }
        self.summary.start_wait_s = wait_started.elapsed().as_secs_f64();
        self.refresh_links();
        self.summary.connected_at_start = self.links.connected(&self.board);
        if self.summary.connected_at_start == self.settings.robots() {
            self.summary.all_connected_after_s = Some(self.started.elapsed().as_secs_f64());
        }
        self.e.base.log.info(|| {
            format!(
                "starting with {} of {} robots connected after {:.2} s",
                self.summary.connected_at_start,
                self.settings.robots(),
                self.started.elapsed().as_secs_f64()
            )
        });
    }

    /// Until this node's spinner has reported no new match of DDS endpoints for `settle`,
    /// or for a tenth of the time the robots took to connect if that is longer (or the
    /// start deadline, or a stop). In one process the robots count as connected as soon as
    /// their endpoints exist, while the participant may still be matching them
    /// ([`super::settings::DEFAULT_SETTLE_S`]). What still runs after the last match
    /// (probably the first HEARTBEAT and ACKNACK of each pair; not measured) grows with the
    /// swarm as the connection time does: at 500 robots a quiet second still left step 0
    /// late, five did not.
    async fn settle(
        &mut self,
        commands: &mut SelectAll<CommandStream<'_>>,
        stop: &watch::Receiver<bool>,
        deadline: Instant,
    ) {
        let Some(events) = self.e.base.node.status_receiver() else {
            return;
        };
        let settle = self
            .settings
            .options
            .settle
            .max(self.started.elapsed() / 10);
        let mut quiet_since = Instant::now();
        loop {
            while let Ok(event) = events.try_recv() {
                if matches!(event, NodeEvent::Graph(_)) {
                    quiet_since = Instant::now();
                }
            }
            if quiet_since.elapsed() >= settle || Instant::now() >= deadline || *stop.borrow() {
                break;
            }
            self.take_commands_until(commands, Instant::now() + START_POLL)
                .await;
        }
    }

    /// Lockstep: wait until every awaited robot answered the step published at
    /// `published_at`, or the lockstep timeout. Returns how many robots were awaited.
    ///
    /// The first step of a run waits up to the start timeout instead: it is where what the
    /// start has not finished shows. In a 500-robot one-process launch every search node
    /// held its first observation for its adapter's first (latched) assignment and answered
    /// after its 1-s parameter wait, and with the lockstep timeout step 0 was then late for
    /// 477 robots in one of two runs; later steps are answered in milliseconds.
    async fn collect_lockstep(
        &mut self,
        commands: &mut SelectAll<CommandStream<'_>>,
        published_at: i64,
        session: &Session,
    ) -> usize {
        self.refresh_links_if_due();
        let links = &self.links;
        self.board.begin_step(|i| links.has_controller(i));
        let awaited = self.board.outstanding();
        let o = &self.settings.options;
        let wait = if session.world().steps() == 0 {
            o.lockstep_timeout.max(o.start_timeout)
        } else {
            o.lockstep_timeout
        };
        let deadline = tokio::time::Instant::now() + wait;
        while !self.board.complete() {
            tokio::select! {
                item = commands.next() => match item {
                    Some(item) => self.on_command(item, Some(published_at)),
                    None => break,
                },
                _ = tokio::time::sleep_until(deadline) => {
                    report_timeout(self, session, awaited, wait);
                    break;
                }
            }
        }
        // Let the spinner (discovery, matching) and DDS run even when nobody is awaited.
        tokio::task::yield_now().await;
        awaited
    }

    /// Take every command that arrives until `deadline` (or until the streams end).
    async fn take_commands_until(
        &mut self,
        commands: &mut SelectAll<CommandStream<'_>>,
        deadline: Instant,
    ) {
        let tick = tokio::time::sleep_until(deadline.into());
        tokio::pin!(tick);
        loop {
            tokio::select! {
                item = commands.next() => match item {
                    Some(item) => self.on_command(item, None),
                    None => break,
                },
                _ = &mut tick => break,
            }
        }
    }

    /// Real time: take commands until the next tick. Awaits nobody.
    async fn collect_realtime(
        &mut self,
        commands: &mut SelectAll<CommandStream<'_>>,
        pace: &mut Pace,
    ) -> usize {
        self.board.begin_step(|_| false);
        self.take_commands_until(commands, pace.next_tick).await;
        pace.next_tick += pace.period;
        // Fell far behind (suspended, overloaded): do not race to catch up.
        let now = Instant::now();
        if pace.next_tick + 10 * pace.period < now {
            pace.next_tick = now + pace.period;
        }
        0
    }

    /// Anything already received counts for this step too. Every reader is read directly:
    /// the merged stream only looks at readers whose waker fired, and this must not depend
    /// on wake-ups.
    fn drain_commands(&mut self, published_at: i64) {
        let e = self.e;
        for (i, r) in e.robots.iter().enumerate() {
            for _ in 0..MAX_DRAIN {
                let item = match r.cmd_vel.take() {
                    Ok(Some(m)) => Ok(m),
                    Ok(None) => break,
                    Err(err) => Err(err),
                };
                self.on_command((i, item), Some(published_at));
            }
        }
    }

    /// After a step: phase switches, the first time every robot is connected, the real-time
    /// factor and the progress line.
    fn after_step(
        &mut self,
        session: &Session,
        events: StepEvents,
        awaited: usize,
        pace: &mut Pace,
    ) {
        let n = self.settings.robots();
        self.publish_unresponsive_if_changed(session);
        if events.phase_changed {
            self.e.base.log.info(|| {
                format!(
                    "iteration {}: scenario phase {} ({} targets of power {})",
                    session.iteration(),
                    session.phase(),
                    session.world().targets().len(),
                    session.world().targets().first().map_or(0.0, |t| t.power)
                )
            });
        }
        if self.summary.all_connected_after_s.is_none() && {
            self.refresh_links_if_due();
            self.links.connected(&self.board) == n
        } {
            self.summary.all_connected_after_s = Some(self.started.elapsed().as_secs_f64());
            self.e.base.log.info(|| {
                format!(
                    "all {n} robots connected after {:.2} s",
                    self.started.elapsed().as_secs_f64()
                )
            });
        }
        let steps = session.world().steps();
        pace.rtf.update(steps, Instant::now());
        if let Some(every) = self.settings.options.progress_every
            && pace.last_progress.elapsed() >= every
        {
            pace.last_progress = Instant::now();
            let c = self.board.counters();
            let rtf = pace.rtf.value();
            self.e.base.log.info(|| format!(
                "step {steps}, sim {:.1} s, iteration {}, {:.0} steps/s ({rtf:.1}x real time), awaited {awaited}, timed-out steps {}, rejected {}, targets found {}",
                session.world().time_s(),
                session.iteration(),
                rtf / self.settings.world.control_step_s,
                c.timed_out_steps,
                c.rejected,
                session.world().targets_found()
            ));
        }
    }

    /// The summary of a run whose stepping loop took `wall` seconds.
    fn finish(mut self, session: &Session, wall: f64) -> Summary {
        self.refresh_links();
        let c = self.board.counters();
        let mut s = self.summary;
        s.steps = session.world().steps();
        s.sim_time_s = session.world().time_s();
        s.wall_s = wall;
        s.steps_per_s = s.steps as f64 / wall.max(1e-9);
        s.real_time_factor = s.sim_time_s / wall.max(1e-9);
        s.answers = c.answers;
        s.stale_commands = c.stale;
        s.rejected_commands = c.rejected;
        s.timed_out_steps = c.timed_out_steps;
        s.late_robot_steps = c.late_robot_steps;
        s.given_up = c.given_up;
        s.malformed_messages = self.malformed.count;
        s.write_errors = self.write.count;
        s.targets_found = session.world().targets_found();
        s.iteration = session.iteration();
        s.connected_at_end = self.links.connected(&self.board);
        s.cpu_s = shared::process_cpu_s();
        s
    }

    /// One received `cmd_vel` sample of robot `i`.
    fn on_command(
        &mut self,
        (i, item): (usize, ReadResult<(Twist, MessageInfo)>),
        published_at: Option<i64>,
    ) {
        let log = &*self.e.base.log;
        match item {
            Ok((twist, info)) => {
                let sent = info.source_timestamp().map(|t| t.to_nanos());
                let fresh = is_answer(self.settings.options.answers_by, published_at, sent);
                let result = convert::command_from_twist(&twist);
                if let Received::Rejected(e) = self.board.offer(i, result, fresh) {
                    let ns = self.settings.robot_namespace(i);
                    self.rejected.warn(log, || {
                        format!(
                            "{ns}/cmd_vel rejected ({e}): linear.x = {}, angular.z = {}; the \
                             robot keeps its last command",
                            twist.linear.x, twist.angular.z
                        )
                    });
                }
            }
            Err(e) => {
                let ns = self.settings.robot_namespace(i);
                self.malformed.warn(log, || {
                    format!("{ns}/cmd_vel: unreadable message dropped: {e}")
                });
            }
        }
    }

    fn failed_write(&mut self, what: &str, e: &dyn std::fmt::Debug) {
        self.write
            .warn(&self.e.base.log, || format!("publishing {what}: {e:?}"));
    }
}

/// Wall clock as ns since the epoch, the unit of DDS source timestamps.
fn now_ns() -> i64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| i64::try_from(d.as_nanos()).unwrap_or(i64::MAX))
}
