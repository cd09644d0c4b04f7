//! The recorder's DDS side: one raw reader per topic (found by discovery or named up
//! front), drained into the recorder as samples arrive.

use std::collections::{BTreeMap, HashMap, HashSet};
use std::sync::{Arc, Mutex};
use std::task::{Wake, Waker};
use std::time::{Duration, Instant};

use epuck_interfaces::bag::QosProfile;
use epuck_interfaces::msg::definition;
use epuck_interfaces::msg::rosgraph_msgs::Clock;
use ros2_client::dds::rustdds::{
    self, GUID, QosPolicyBuilder, RepresentationIdentifier, Subscriber, Timestamp, TopicKind,
    no_key, policy,
};

use super::{RecorderHandle, wall_ns};

/// A sample as it came off the wire: the CDR bytes with their encapsulation header.
pub struct RawSample(pub Vec<u8>);

/// rustdds adapter that keeps a sample's bytes (with the representation identifier the
/// sample came with; the two option bytes, zero for CDR, are not passed on by rustdds).
pub struct RawAdapter;

#[derive(Clone)]
pub struct RawDecoder;

impl no_key::DeserializerAdapter<RawSample> for RawAdapter {
    type Error = rustdds::serialization::Error;
    type Decoded = RawSample;

    fn supported_encodings() -> &'static [RepresentationIdentifier] {
        &[
            RepresentationIdentifier::CDR_LE,
            RepresentationIdentifier::CDR_BE,
        ]
    }

    fn transform_decoded(decoded: RawSample) -> RawSample {
        decoded
    }
}

impl no_key::DefaultDecoder<RawSample> for RawAdapter {
    type Decoder = RawDecoder;
    const DECODER: RawDecoder = RawDecoder;
}

impl<'de> no_key::Decode<'de, RawSample> for RawDecoder {
    type Error = rustdds::serialization::Error;

    fn decode_bytes(
        self,
        input: &'de [u8],
        encoding: RepresentationIdentifier,
    ) -> Result<RawSample, Self::Error> {
        let mut bytes = Vec::with_capacity(4 + input.len());
        bytes.extend_from_slice(&encoding.to_bytes());
        bytes.extend_from_slice(&[0, 0]);
        bytes.extend_from_slice(input);
        Ok(RawSample(bytes))
    }
}

type RawReader = no_key::SimpleDataReader<RawSample, RawAdapter>;

/// Which readers have something to take.
struct Ready {
    indices: Mutex<Vec<usize>>,
    notify: tokio::sync::Notify,
}

struct ReaderWake {
    index: usize,
    ready: Arc<Ready>,
}

impl Wake for ReaderWake {
    fn wake(self: Arc<Self>) {
        self.wake_by_ref();
    }

    fn wake_by_ref(self: &Arc<Self>) {
        if let Ok(mut v) = self.ready.indices.lock() {
            v.push(self.index);
        }
        self.ready.notify.notify_one();
    }
}

struct Reader {
    name: String,
    /// The recorder's topic id.
    topic: u32,
    reader: RawReader,
    waker: Waker,
    is_clock: bool,
    /// Last sequence number seen per writer (gaps are lost samples).
    last_seq: HashMap<GUID, i64>,
}

/// The recorder's DDS readers (module docs).
pub struct DdsReaders {
    participant: rustdds::DomainParticipant,
    subscriber: Subscriber,
    readers: Vec<Reader>,
    ready: Arc<Ready>,
    /// DDS topic names already decided on (subscribed or skipped).
    seen: HashSet<String>,
    pub(super) lost: BTreeMap<String, u64>,
    pub(super) skipped: BTreeMap<String, String>,
    depth: i32,
}

/// `rt/epuck_0/odom` → `/epuck_0/odom`; other DDS topics (services, ROS's own
/// `ros_discovery_info`) are not topics a bag holds.
fn ros_topic_name(dds_name: &str) -> Option<String> {
    dds_name.strip_prefix("rt/").map(|n| format!("/{n}"))
}

/// `pkg::msg::dds_::Type_` → `pkg/msg/Type`.
fn ros_type_name(dds_type: &str) -> Option<String> {
    let (pkg, rest) = dds_type.split_once("::msg::dds_::")?;
    let name = rest.strip_suffix('_')?;
    (!pkg.is_empty() && !name.is_empty()).then(|| format!("{pkg}/msg/{name}"))
}

impl DdsReaders {
    /// Readers in `context`'s participant, with histories of `depth` samples per writer.
    pub fn new(context: &ros2_client::Context, depth: i32) -> Result<Self, String> {
        let participant = context.domain_participant();
        let subscriber = participant
            .create_subscriber(&QosPolicyBuilder::new().build())
            .map_err(|e| format!("create subscriber: {e:?}"))?;
        Ok(Self {
            participant,
            subscriber,
            readers: Vec::new(),
            ready: Arc::new(Ready {
                indices: Mutex::new(Vec::new()),
                notify: tokio::sync::Notify::new(),
            }),
            seen: HashSet::new(),
            lost: BTreeMap::new(),
            skipped: BTreeMap::new(),
            depth: depth.max(1),
        })
    }

    /// Readers for every topic discovery shows (in other participants) that the recorder
    /// selects and has not decided on yet.
    pub fn discover(&mut self, context: &ros2_client::Context, recorder: &RecorderHandle) {
        let mut by_topic: BTreeMap<String, (String, bool, bool)> = BTreeMap::new();
        for w in context.domain_participant().discovered_writers() {
            let t = &w.publication_topic_data;
            if self.seen.contains(&t.topic_name) {
                continue;
            }
            let reliable = matches!(t.reliability, Some(policy::Reliability::Reliable { .. }));
            let transient = matches!(
                t.durability,
                Some(policy::Durability::TransientLocal | policy::Durability::Transient)
            );
            let e =
                by_topic
                    .entry(t.topic_name.clone())
                    .or_insert((t.type_name.clone(), true, true));
            e.1 &= reliable;
            e.2 &= transient;
        }
        for (dds_name, (dds_type, reliable, transient)) in by_topic {
            self.seen.insert(dds_name.clone());
            let Some(name) = ros_topic_name(&dds_name) else {
                continue;
            };
            if !recorder.0.filter.matches(&name) {
                continue;
            }
            let Some(ros_type) = ros_type_name(&dds_type) else {
                self.skipped
                    .insert(name, format!("DDS type {dds_type} is not a ROS 2 message"));
                continue;
            };
            if let Err(e) = self.subscribe(&name, &ros_type, reliable, transient, recorder) {
                self.skipped.insert(name, e);
            }
        }
    }

    /// A reader of topic `name` (ROS name) of `ros_type`.
    pub fn subscribe(
        &mut self,
        name: &str,
        ros_type: &str,
        reliable: bool,
        transient_local: bool,
        recorder: &RecorderHandle,
    ) -> Result<(), String> {
        let dds_name = format!("rt{name}");
        self.seen.insert(dds_name.clone());
        if definition::find_ros_type(ros_type).is_none() {
            return Err(format!(
                "type {ros_type} has no embedded definition (a bag of it could not be decoded)"
            ));
        }
        let (pkg, type_base) = ros_type
            .split_once("/msg/")
            .ok_or_else(|| format!("{ros_type} is not pkg/msg/Type"))?;
        let qos = QosPolicyBuilder::new()
            .reliability(if reliable {
                policy::Reliability::Reliable {
                    max_blocking_time: rustdds::Duration::from_millis(100),
                }
            } else {
                policy::Reliability::BestEffort
            })
            .durability(if transient_local {
                policy::Durability::TransientLocal
            } else {
                policy::Durability::Volatile
            })
            .history(policy::History::KeepLast { depth: self.depth })
            .build();
        let topic = self
            .participant
            .create_topic(
                dds_name,
                format!("{pkg}::msg::dds_::{type_base}_"),
                &qos,
                TopicKind::NoKey,
            )
            .map_err(|e| format!("create topic: {e:?}"))?;
        // rustdds hands a new reader to its event loop through a bounded channel: made in a
        // burst (a launch's 200 robot topics), a creation can find it full; it is retried
        // while the loop catches up (seen here: "sending on a full channel").
        let mut attempts = 0;
        let reader: RawReader = loop {
            match self
                .subscriber
                .create_simple_datareader_no_key::<RawSample, RawAdapter>(&topic, Some(qos.clone()))
            {
                Ok(r) => break r,
                Err(e) if attempts < 500 => {
                    attempts += 1;
                    let _ = e;
                    std::thread::sleep(Duration::from_millis(10));
                }
                Err(e) => return Err(format!("create reader (after {attempts} tries): {e:?}")),
            }
        };
        // History unknown for a discovered writer (rmw says so too): rosbag2's UNKNOWN, 3.
        let mut offered = QosProfile::new(reliable, transient_local, 0);
        offered.history = 3;
        let Some(id) = recorder.0.register(name, ros_type, offered) else {
            return Err("not selected".into());
        };
        let index = self.readers.len();
        let waker = Waker::from(Arc::new(ReaderWake {
            index,
            ready: Arc::clone(&self.ready),
        }));
        reader.set_waker(Some(waker.clone()));
        self.readers.push(Reader {
            name: name.to_string(),
            topic: id,
            reader,
            waker,
            is_clock: name == "/clock",
            last_seq: HashMap::new(),
        });
        // Samples may have arrived before the waker was set.
        if let Ok(mut v) = self.ready.indices.lock() {
            v.push(index);
        }
        self.ready.notify.notify_one();
        Ok(())
    }

    /// Wait until a reader has something, or `timeout`.
    pub async fn wait(&self, timeout: Duration) {
        let _ = tokio::time::timeout(timeout, self.ready.notify.notified()).await;
    }

    /// Take everything the woken readers hold and hand it to the recorder with its sim
    /// times. `/clock` is taken last, so every clock sample received before the other
    /// samples is known when their times are looked up.
    pub fn drain(&mut self, recorder: &RecorderHandle) {
        let mut woken = match self.ready.indices.lock() {
            Ok(mut v) => std::mem::take(&mut *v),
            Err(_) => return,
        };
        woken.sort_unstable();
        woken.dedup();
        let (clocks, others): (Vec<usize>, Vec<usize>) =
            woken.into_iter().partition(|&i| self.readers[i].is_clock);
        let mut batch: Vec<(u32, u64, u64, Vec<u8>)> = Vec::new();
        for i in others.into_iter().chain(clocks) {
            let r = &mut self.readers[i];
            r.reader.set_waker(Some(r.waker.clone()));
            loop {
                let dcc = match r.reader.try_take_one() {
                    Ok(Some(dcc)) => dcc,
                    Ok(None) => break,
                    Err(_) => continue,
                };
                let seq = i64::from(dcc.sequence_number);
                if let Some(last) = r.last_seq.insert(dcc.writer_guid, seq)
                    && seq > last + 1
                {
                    *self.lost.entry(r.name.clone()).or_default() += (seq - last - 1) as u64;
                }
                let received = wall_ns(dcc.receive_instant);
                let sent = dcc
                    .write_options
                    .source_timestamp()
                    .map_or(received, wall_ns);
                let data = dcc.sample.0;
                if r.is_clock
                    && let Ok(c) = epuck_interfaces::cdr::deserialize::<Clock>(&data)
                    && let Ok(mut h) = recorder.0.clock.lock()
                {
                    h.push(received, sent, epuck_interfaces::dds::time_ns(c.clock));
                }
                batch.push((r.topic, received, sent, data));
            }
            r.reader.drain_read_notifications();
        }
        let Ok(h) = recorder.0.clock.lock() else {
            return;
        };
        let timed: Vec<_> = batch
            .into_iter()
            .map(|(topic, received, sent, data)| {
                (topic, h.log_ns(received), h.publish_ns(sent), data)
            })
            .collect();
        drop(h);
        for (topic, log_ns, publish_ns, data) in timed {
            recorder.0.put(topic, log_ns, publish_ns, &data);
        }
    }

    /// Number of topics read.
    pub fn len(&self) -> usize {
        self.readers.len()
    }

    pub fn is_empty(&self) -> bool {
        self.readers.is_empty()
    }
}

impl RecorderHandle {
    /// Wall time (ns since the epoch) of the latest `/clock` heard, if any.
    pub fn last_clock_wall_ns(&self) -> Option<u64> {
        self.0
            .clock
            .lock()
            .ok()
            .and_then(|c| c.by_reception.back().map(|&(w, _)| w))
    }
}

/// When [`read_until`] stops by itself.
#[derive(Debug, Clone, Copy, Default)]
pub struct StopWhen {
    /// After this much wall time.
    pub after: Option<Duration>,
    /// Once `/clock` has been heard and then not for this long.
    pub clock_idle: Option<Duration>,
}

/// Feed the recorder from `readers` until `stop` turns true (or a [`StopWhen`] holds):
/// take what every woken reader holds, and every 100 ms, with `discover`, subscribe to new
/// topics. Needs a tokio runtime.
pub async fn read_until(
    context: &ros2_client::Context,
    readers: &mut DdsReaders,
    recorder: &RecorderHandle,
    discover: bool,
    when: StopWhen,
    mut stop: tokio::sync::watch::Receiver<bool>,
) {
    const DISCOVERY: Duration = Duration::from_millis(100);
    let started = Instant::now();
    let mut discovered_at: Option<Instant> = None;
    loop {
        if *stop.borrow() {
            break;
        }
        if discover && discovered_at.is_none_or(|t| t.elapsed() >= DISCOVERY) {
            readers.discover(context, recorder);
            discovered_at = Some(Instant::now());
        }
        tokio::select! {
            _ = readers.wait(DISCOVERY) => {}
            _ = stop.changed() => {}
        }
        readers.drain(recorder);
        if when.after.is_some_and(|d| started.elapsed() >= d) {
            break;
        }
        if let (Some(idle), Some(last)) = (when.clock_idle, recorder.last_clock_wall_ns()) {
            let now = wall_ns(Timestamp::now());
            if now.saturating_sub(last) >= idle.as_nanos() as u64 {
                break;
            }
        }
    }
    // What arrived up to the stop.
    readers.drain(recorder);
}
