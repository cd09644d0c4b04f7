//! `swarm record` and `swarm launch --record`: a recorder of the DDS graph.
//!
//! The bag is written by [`Recorder`], on a thread of its own fed through a bounded queue
//! (a full queue makes the sender wait: the run slows down rather than lose a message).
//! Messages reach it two ways:
//!
//! - **over DDS** ([`DdsReaders`]): one raw reader per topic (rustdds, with an adapter that
//!   keeps the sample's CDR bytes and re-attaches its encapsulation header), topics found
//!   by discovery (`swarm record`) or named up front (a launch's robot processes). QoS as
//!   rosbag2 chooses it: reliable if every writer is, transient local if every writer is.
//!   Samples a reader's history dropped show as gaps in their writer's sequence numbers
//!   and are counted (`lost`);
//! - **through a [`Tap`]** from nodes in the recorder's own process (`swarm launch
//!   --record`): the simulator, and in a one-process launch every node, hand over what they
//!   write (same bytes), so the 600 per-robot topics of 50 robots cost a serialisation
//!   each, not a DDS write each (BENCHMARKS.md, "Recording a launch").
//!
//! Times are simulated time. A message's log time is the sim time of the latest `/clock`
//! received before it (by the reception timestamps of the two samples), its publish time
//! the sim time of the latest `/clock` published before it (by source timestamps); a
//! tapped message carries its writer's sim time as both. Before the first `/clock` both are
//! 0.

use std::collections::{BTreeMap, VecDeque};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{Receiver, SyncSender, sync_channel};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use epuck_interfaces::bag::{self, BagOptions, BagSummary, BagWriter, QosProfile, TopicInfo};
use epuck_interfaces::dds::{Tap, TapSink, TapTopic};
use ros2_client::dds::rustdds::Timestamp;
use serde::Serialize;

use super::topics::{TopicFilter, bag_qos};

mod readers;

pub use readers::{DdsReaders, RawAdapter, RawSample, StopWhen, read_until};

/// How a recorder runs.
#[derive(Debug, Clone)]
pub struct RecorderOptions {
    /// The bag directory (must not exist, or be empty).
    pub dir: PathBuf,
    pub filter: TopicFilter,
    pub bag: BagOptions,
    /// Batches ([`Batch::MAX_BYTES`], [`Batch::MAX_MESSAGES`]) the queue to the writer
    /// thread holds before senders wait.
    pub queue_batches: usize,
}

impl RecorderOptions {
    /// Defaults: a new file every 10 s of wall time or 256 MiB (what a recorder killed
    /// without warning loses: the file open at the time), LZ4 chunks, a queue of 16
    /// batches (≤ 16 MiB; ≈ 30 steps of a fully recorded 50-robot launch).
    pub fn new(dir: PathBuf, filter: TopicFilter) -> Self {
        Self {
            dir,
            filter,
            bag: BagOptions {
                max_file_duration: Some(Duration::from_secs(10)),
                ..BagOptions::default()
            },
            queue_batches: 16,
        }
    }
}

/// What was recorded, in `record.json` and on stderr.
#[derive(Debug, Clone, Default, Serialize)]
pub struct RecordSummary {
    pub dir: PathBuf,
    pub files: usize,
    pub messages: u64,
    /// Messages per topic.
    pub topics: BTreeMap<String, u64>,
    /// Samples that DDS reader histories dropped before the recorder took them (gaps in
    /// writers' sequence numbers), per topic; empty when nothing was lost.
    pub lost: BTreeMap<String, u64>,
    /// Topics seen but not recorded, with why (e.g. a type with no embedded definition).
    pub skipped: BTreeMap<String, String>,
    /// Wall seconds the recorder ran.
    pub wall_s: f64,
    /// Messages that waited for room in the queue to the writer thread.
    pub waits_for_writer: u64,
}

enum Item {
    /// The end: the writer closes the bag (later messages are not recorded).
    Finish,
    Topic(TopicInfo),
    Messages(Batch),
}

/// Messages on their way to the writer thread, their bytes in one buffer: a 50-robot
/// launch records ≈ 200 000 messages a second, and one allocation and one channel hand-off
/// (with a futex wake of the writer) per message was most of what the tap cost the nodes
/// (BENCHMARKS.md, "Recording a launch").
#[derive(Default)]
struct Batch {
    /// (topic, log time, publish time, end of its bytes in `bytes`), in arrival order.
    messages: Vec<(u32, u64, u64, usize)>,
    bytes: Vec<u8>,
}

impl Batch {
    /// A batch is handed to the writer once it holds this many bytes...
    const MAX_BYTES: usize = 1 << 20;
    /// ... or this many messages ...
    const MAX_MESSAGES: usize = 4096;
    /// ... or when the writer has had nothing else for this long (a quiet topic's message
    /// is not held back).
    const MAX_IDLE: Duration = Duration::from_millis(50);

    fn push(&mut self, topic: u32, log_ns: u64, publish_ns: u64, data: &[u8]) {
        self.bytes.extend_from_slice(data);
        self.messages
            .push((topic, log_ns, publish_ns, self.bytes.len()));
    }

    fn is_full(&self) -> bool {
        self.bytes.len() >= Self::MAX_BYTES || self.messages.len() >= Self::MAX_MESSAGES
    }

    /// The messages, each with its bytes.
    fn iter(&self) -> impl Iterator<Item = (u32, u64, u64, &[u8])> {
        let mut start = 0;
        self.messages
            .iter()
            .map(move |&(topic, log, publish, end)| {
                let data = &self.bytes[start..end];
                start = end;
                (topic, log, publish, data)
            })
    }
}

/// Sim time by wall time, from `/clock` samples: the last few minutes of (wall, sim) pairs.
#[derive(Debug, Default)]
struct ClockHistory {
    by_reception: VecDeque<(u64, u64)>,
    by_source: VecDeque<(u64, u64)>,
}

impl ClockHistory {
    /// Pairs kept: minutes of a fast lockstep run (600 steps per second).
    const KEEP: usize = 1 << 17;

    fn push(&mut self, received_ns: u64, sent_ns: u64, sim_ns: u64) {
        for (q, wall) in [
            (&mut self.by_reception, received_ns),
            (&mut self.by_source, sent_ns),
        ] {
            if q.back().is_none_or(|&(w, _)| w <= wall) {
                q.push_back((wall, sim_ns));
            }
            while q.len() > Self::KEEP {
                q.pop_front();
            }
        }
    }

    fn at(q: &VecDeque<(u64, u64)>, wall_ns: u64) -> u64 {
        let i = q.partition_point(|&(w, _)| w <= wall_ns);
        if i == 0 { 0 } else { q[i - 1].1 }
    }

    fn log_ns(&self, received_ns: u64) -> u64 {
        Self::at(&self.by_reception, received_ns)
    }

    fn publish_ns(&self, sent_ns: u64) -> u64 {
        Self::at(&self.by_source, sent_ns)
    }
}

/// State the tap, the DDS readers and the recorder share.
struct Shared {
    filter: TopicFilter,
    /// Registered topics (name, type) by id; the id is the index.
    topics: Mutex<Vec<(String, String)>>,
    tx: SyncSender<Item>,
    /// Messages not yet handed to the writer. Handed over under this lock, so batches
    /// reach the writer in the order their messages came.
    batch: Mutex<Batch>,
    clock: Mutex<ClockHistory>,
    /// The tap's id of `/clock`, once registered (`u64::MAX`: none).
    tapped_clock: AtomicU64,
    waits: AtomicU64,
}

impl Shared {
    /// The id of topic `name`, registering it (and telling the writer) the first time.
    /// `None` if the filter does not select it.
    fn register(&self, name: &str, ros_type: &str, qos: QosProfile) -> Option<u32> {
        if !self.filter.matches(name) {
            return None;
        }
        let mut topics = self.topics.lock().ok()?;
        if let Some(i) = topics.iter().position(|(n, _)| n == name) {
            return u32::try_from(i).ok();
        }
        let id = u32::try_from(topics.len()).ok()?;
        topics.push((name.to_string(), ros_type.to_string()));
        // Under the lock, so the writer hears of a topic before any message on it.
        self.send(Item::Topic(TopicInfo {
            name: name.to_string(),
            ros_type: ros_type.to_string(),
            offered_qos: vec![qos],
        }));
        Some(id)
    }

    fn send(&self, item: Item) {
        match self.tx.try_send(item) {
            Ok(()) => {}
            Err(std::sync::mpsc::TrySendError::Full(item)) => {
                self.waits.fetch_add(1, Ordering::Relaxed);
                // Wait for room: the run slows down instead of losing the message.
                let _ = self.tx.send(item);
            }
            // The writer thread has stopped (it failed; `finish` reports why).
            Err(std::sync::mpsc::TrySendError::Disconnected(_)) => {}
        }
    }

    fn put(&self, topic: u32, log_ns: u64, publish_ns: u64, data: &[u8]) {
        let Ok(mut batch) = self.batch.lock() else {
            return;
        };
        batch.push(topic, log_ns, publish_ns, data);
        if batch.is_full() {
            let full = std::mem::take(&mut *batch);
            self.send(Item::Messages(full));
        }
    }

    /// Hand over what the batch holds (at the end, and when the writer is idle).
    fn flush(&self) {
        let Ok(mut batch) = self.batch.lock() else {
            return;
        };
        if !batch.messages.is_empty() {
            let pending = std::mem::take(&mut *batch);
            self.send(Item::Messages(pending));
        }
    }
}

impl TapSink for Shared {
    fn topic(&self, name: &str, ros_type: &str, qos: &ros2_client::QosProfile) -> Option<TapTopic> {
        let id = self.register(name, ros_type, bag_qos(qos))?;
        if name == "/clock" {
            self.tapped_clock.store(u64::from(id), Ordering::Relaxed);
        }
        Some(TapTopic(id))
    }

    fn put(&self, topic: TapTopic, sim_ns: u64, payload: &[u8]) {
        if u64::from(topic.0) == self.tapped_clock.load(Ordering::Relaxed)
            && let Ok(mut c) = self.clock.lock()
        {
            // A tapped /clock is published now: DDS samples received from here on belong
            // to this step.
            let now = wall_ns(Timestamp::now());
            c.push(now, now, sim_ns);
        }
        Shared::put(self, topic.0, sim_ns, sim_ns, payload);
    }
}

/// A handle DDS readers feed a [`Recorder`] through.
#[derive(Clone)]
pub struct RecorderHandle(Arc<Shared>);

/// A running recorder: the bag writer on its thread, and the handles that feed it.
pub struct Recorder {
    shared: Arc<Shared>,
    thread: Option<std::thread::JoinHandle<Result<BagSummary, bag::BagError>>>,
    started: Instant,
    dir: PathBuf,
}

impl Recorder {
    /// Create the bag and start its writer thread.
    pub fn start(options: RecorderOptions) -> Result<Self, bag::BagError> {
        let writer = BagWriter::create(&options.dir, options.bag.clone())?;
        let (tx, rx) = sync_channel(options.queue_batches.max(1));
        let shared = Arc::new(Shared {
            filter: options.filter,
            topics: Mutex::new(Vec::new()),
            tx,
            batch: Mutex::new(Batch::default()),
            clock: Mutex::new(ClockHistory::default()),
            tapped_clock: AtomicU64::new(u64::MAX),
            waits: AtomicU64::new(0),
        });
        // The writer holds the shared state weakly: dropping the last handle (the
        // recorder's, the taps', the readers') still ends its queue.
        let weak = Arc::downgrade(&shared);
        let thread = std::thread::Builder::new()
            .name("bag_writer".into())
            .spawn(move || write_bag(writer, rx, weak))
            .map_err(|e| bag::BagError::Io {
                path: options.dir.clone(),
                source: e,
            })?;
        Ok(Self {
            shared,
            thread: Some(thread),
            started: Instant::now(),
            dir: options.dir,
        })
    }

    /// A tap for nodes in this process.
    pub fn tap(&self) -> Tap {
        Tap::new(Arc::clone(&self.shared) as Arc<dyn TapSink>)
    }

    /// What the DDS readers feed (they may run in a task of their own).
    pub fn handle(&self) -> RecorderHandle {
        RecorderHandle(Arc::clone(&self.shared))
    }

    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Close the bag: wait for the writer to drain the queue and write the final
    /// `metadata.yaml`. `readers` adds what the DDS side saw.
    pub fn finish(mut self, readers: Option<&DdsReaders>) -> Result<RecordSummary, bag::BagError> {
        let waits = self.shared.waits.load(Ordering::Relaxed);
        // Everything queued before this is written; a tap still held somewhere writes
        // into a closed queue and is ignored.
        self.shared.flush();
        self.shared.send(Item::Finish);
        let Self {
            thread,
            started,
            dir,
            ..
        } = &mut self;
        let summary = match thread.take().map(std::thread::JoinHandle::join) {
            Some(Ok(r)) => r?,
            Some(Err(_)) => {
                return Err(bag::BagError::Mcap("the bag writer thread panicked".into()));
            }
            None => {
                return Err(bag::BagError::Mcap(
                    "the recorder was finished twice".into(),
                ));
            }
        };
        let mut out = RecordSummary {
            dir: dir.clone(),
            files: summary.files,
            messages: summary.messages,
            topics: summary.counts,
            wall_s: started.elapsed().as_secs_f64(),
            waits_for_writer: waits,
            ..RecordSummary::default()
        };
        if let Some(r) = readers {
            out.lost = r
                .lost
                .iter()
                .filter(|(_, n)| **n > 0)
                .map(|(k, v)| (k.clone(), *v))
                .collect();
            out.skipped = r.skipped.clone();
        }
        Ok(out)
    }
}

/// The writer thread: topics and messages from the queue into the bag, until every sender
/// is gone. A write that fails ends the recording with that error (the files closed so far
/// stay readable).
fn write_bag(
    mut writer: BagWriter,
    rx: Receiver<Item>,
    shared: std::sync::Weak<Shared>,
) -> Result<BagSummary, bag::BagError> {
    use std::sync::mpsc::RecvTimeoutError;
    let mut ids = Vec::new();
    let mut failed = None;
    let mut idle_items = Vec::new();
    let mut write = |item: Item, writer: &mut BagWriter| -> Result<bool, bag::BagError> {
        match item {
            Item::Finish => return Ok(false),
            Item::Topic(info) => ids.push(writer.add_topic(info)?),
            Item::Messages(batch) => {
                for (topic, log, publish, data) in batch.iter() {
                    match ids.get(topic as usize) {
                        Some(&id) => writer.write(id, log, publish, data)?,
                        None => {
                            return Err(bag::BagError::Schema(format!(
                                "message on unknown topic {topic}"
                            )));
                        }
                    }
                }
            }
        }
        Ok(true)
    };
    'run: loop {
        match rx.recv_timeout(Batch::MAX_IDLE) {
            Ok(item) => idle_items.push(item),
            Err(RecvTimeoutError::Disconnected) => break,
            Err(RecvTimeoutError::Timeout) => {
                // Idle: take what waits in the batch ourselves (never through the queue,
                // which may be full). Senders hand batches over under the batch's lock, so
                // what the queue holds once we have the lock is older: it goes first. Only
                // if the lock is free: a sender holding it may be waiting for room in the
                // queue, which only this thread makes.
                let Some(s) = shared.upgrade() else { break };
                let Ok(mut batch) = s.batch.try_lock() else {
                    continue;
                };
                idle_items.extend(rx.try_iter());
                if !batch.messages.is_empty() {
                    idle_items.push(Item::Messages(std::mem::take(&mut *batch)));
                }
            }
        }
        for item in idle_items.drain(..) {
            if failed.is_some() {
                if matches!(item, Item::Finish) {
                    break 'run;
                }
                continue; // drain, so no sender waits forever
            }
            match write(item, &mut writer) {
                Ok(true) => {}
                Ok(false) => break 'run,
                Err(e) => failed = Some(e),
            }
        }
    }
    let summary = writer.finish();
    match failed {
        Some(e) => Err(e),
        None => summary,
    }
}

/// Nanoseconds since the epoch of a DDS timestamp.
fn wall_ns(t: Timestamp) -> u64 {
    let ticks = t.to_ticks();
    let secs = ticks >> 32;
    let frac = ticks & 0xFFFF_FFFF;
    secs * 1_000_000_000 + ((frac * 1_000_000_000) >> 32)
}
