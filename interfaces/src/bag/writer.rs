//! Writing a rosbag2 bag in MCAP storage, with Foxglove's `mcap` crate for the container.

use std::collections::BTreeMap;
use std::fs::{self, File};
use std::io::{BufWriter, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use mcap::records::MessageHeader;

use super::metadata::{
    BagMetadata, FileInformation, METADATA_VERSION, MetadataFile, Nanoseconds,
    NanosecondsSinceEpoch, QosProfile, TopicMetadata, TopicWithCount,
};
use super::{BagError, METADATA_FILE, io_error};
use crate::msg::definition;

/// How chunks are compressed inside the MCAP files (transparent to rosbag2: its
/// `compression_mode` stays empty, as with `ros2 bag record -s mcap`'s own presets).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ChunkCompression {
    None,
    /// LZ4 frames: the cheapest on the CPU, about half the size of raw CDR for our topics.
    Lz4,
    /// Zstandard at the given level (1 fastest): smaller files, more CPU.
    Zstd {
        level: u32,
    },
}

/// How a bag is cut into files and compressed.
#[derive(Debug, Clone, PartialEq)]
pub struct BagOptions {
    /// Start a new file once the current one holds this many bytes of messages
    /// (uncompressed payloads); `None`: no limit.
    pub max_file_bytes: Option<u64>,
    /// Start a new file once the current one has been open this long (wall clock). A file
    /// is only listed in `metadata.yaml` once it is closed, so this bounds what a recorder
    /// killed without warning (SIGKILL, power loss) loses: the file open at the time.
    pub max_file_duration: Option<Duration>,
    pub compression: ChunkCompression,
    /// Uncompressed size of an MCAP chunk.
    pub chunk_bytes: u64,
    /// `custom_data` of `metadata.yaml`.
    pub custom_data: BTreeMap<String, String>,
}

impl Default for BagOptions {
    fn default() -> Self {
        Self {
            max_file_bytes: Some(256 << 20),
            max_file_duration: None,
            compression: ChunkCompression::Lz4,
            chunk_bytes: 1 << 20,
            custom_data: BTreeMap::new(),
        }
    }
}

/// A topic of a bag: its name, type (`pkg/msg/Type`) and the QoS of its writers.
#[derive(Debug, Clone, PartialEq)]
pub struct TopicInfo {
    pub name: String,
    pub ros_type: String,
    pub offered_qos: Vec<QosProfile>,
}

/// Index of a topic added to a [`BagWriter`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct TopicId(usize);

struct Topic {
    info: TopicInfo,
    schema: String,
    type_hash: &'static str,
    count: u64,
}

struct OpenFile {
    name: String,
    writer: mcap::Writer<Counted>,
    /// MCAP channel id of each topic, by [`TopicId`].
    channels: Vec<u16>,
    /// Messages of each topic in this file, by [`TopicId`].
    topic_counts: Vec<u64>,
    opened: Instant,
    bytes: u64,
    count: u64,
    first_ns: Option<u64>,
    last_ns: u64,
}

/// What a finished bag holds.
#[derive(Debug, Clone, PartialEq)]
pub struct BagSummary {
    pub dir: PathBuf,
    pub files: usize,
    pub messages: u64,
    /// Per topic name.
    pub counts: BTreeMap<String, u64>,
}

/// A rosbag2 bag being written: `metadata.yaml` plus `<name>_<k>.mcap` files in one
/// directory, profile `ros2`, one `ros2msg` schema per type (the full `.msg` text with its
/// dependencies, from [`definition`]), one `cdr` channel per topic with the QoS profiles in
/// its metadata, messages with log and publish time.
///
/// Crash safety: `metadata.yaml` is written when the bag is created and rewritten
/// (atomically: temporary file, fsync, rename) every time a file is closed, listing the
/// closed files only. A bag whose writer dies without [`finish`](Self::finish) therefore
/// opens in `rosbags` and `ros2 bag` with every closed file; what it loses is the file that
/// was open, which [`BagOptions::max_file_duration`] and `max_file_bytes` bound.
pub struct BagWriter {
    dir: PathBuf,
    name: String,
    options: BagOptions,
    topics: Vec<Topic>,
    open: Option<OpenFile>,
    closed: Vec<FileInformation>,
    next_index: usize,
}

impl BagWriter {
    /// Create the bag directory `dir` (which must not exist, or be empty).
    pub fn create(dir: &Path, options: BagOptions) -> Result<Self, BagError> {
        if dir.exists() {
            let empty = fs::read_dir(dir).map_err(io_error(dir))?.next().is_none();
            if !empty {
                return Err(BagError::Exists(dir.to_path_buf()));
            }
        }
        fs::create_dir_all(dir).map_err(io_error(dir))?;
        let name = dir
            .file_name()
            .and_then(|n| n.to_str())
            .filter(|n| !n.is_empty())
            .unwrap_or("bag")
            .to_string();
        let writer = Self {
            dir: dir.to_path_buf(),
            name,
            options,
            topics: Vec::new(),
            open: None,
            closed: Vec::new(),
            next_index: 0,
        };
        writer.write_metadata()?;
        Ok(writer)
    }

    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Add a topic. Its type must have an embedded definition ([`definition`]): a bag
    /// whose messages no reader could decode is refused here rather than written.
    pub fn add_topic(&mut self, info: TopicInfo) -> Result<TopicId, BagError> {
        if let Some(i) = self.topics.iter().position(|t| t.info.name == info.name) {
            let existing = &self.topics[i].info;
            if existing.ros_type != info.ros_type {
                return Err(BagError::TopicType {
                    topic: info.name,
                    first: existing.ros_type.clone(),
                    second: info.ros_type,
                });
            }
            return Ok(TopicId(i));
        }
        let def =
            definition::find_ros_type(&info.ros_type).ok_or_else(|| BagError::UnknownType {
                topic: info.name.clone(),
                ros_type: info.ros_type.clone(),
            })?;
        let schema = definition::ros2msg_schema(def.package, def.name)
            .map_err(|e| BagError::Schema(e.to_string()))?;
        self.topics.push(Topic {
            info,
            schema,
            type_hash: def.type_hash,
            count: 0,
        });
        let id = TopicId(self.topics.len() - 1);
        if let Some(open) = &mut self.open {
            let channel = register(&mut open.writer, &self.topics[id.0])?;
            open.channels.push(channel);
            open.topic_counts.push(0);
        }
        Ok(id)
    }

    /// The topic called `name`, if added.
    pub fn topic(&self, name: &str) -> Option<TopicId> {
        self.topics
            .iter()
            .position(|t| t.info.name == name)
            .map(TopicId)
    }

    /// Write one message: its CDR bytes as on the wire (encapsulation header included),
    /// received at `log_time_ns` and published at `publish_time_ns`.
    pub fn write(
        &mut self,
        topic: TopicId,
        log_time_ns: u64,
        publish_time_ns: u64,
        data: &[u8],
    ) -> Result<(), BagError> {
        if topic.0 >= self.topics.len() {
            return Err(BagError::Schema(format!("no topic {}", topic.0)));
        }
        if self.open.as_ref().is_some_and(|f| self.is_full(f)) {
            self.close_file()?;
        }
        if self.open.is_none() {
            self.open_file()?;
        }
        let Some(open) = self.open.as_mut() else {
            unreachable!("a file was opened above");
        };
        let t = &mut self.topics[topic.0];
        let header = MessageHeader {
            channel_id: open.channels[topic.0],
            sequence: u32::try_from(t.count).unwrap_or(u32::MAX),
            log_time: log_time_ns,
            publish_time: publish_time_ns,
        };
        open.writer
            .write_to_known_channel(&header, data)
            .map_err(mcap_error)?;
        t.count += 1;
        open.topic_counts[topic.0] += 1;
        open.count += 1;
        open.bytes += data.len() as u64;
        open.first_ns.get_or_insert(log_time_ns);
        open.last_ns = open.last_ns.max(log_time_ns);
        Ok(())
    }

    /// Close the open file and write the final `metadata.yaml`.
    pub fn finish(mut self) -> Result<BagSummary, BagError> {
        self.close_file()?;
        self.write_metadata()?;
        Ok(BagSummary {
            dir: self.dir.clone(),
            files: self.closed.len(),
            messages: self.closed.iter().map(|f| f.message_count).sum(),
            counts: self
                .topics
                .iter()
                .map(|t| (t.info.name.clone(), t.count))
                .collect(),
        })
    }

    fn is_full(&self, f: &OpenFile) -> bool {
        self.options.max_file_bytes.is_some_and(|m| f.bytes >= m)
            || self
                .options
                .max_file_duration
                .is_some_and(|d| f.opened.elapsed() >= d)
    }

    fn open_file(&mut self) -> Result<(), BagError> {
        let name = format!("{}_{}.mcap", self.name, self.next_index);
        self.next_index += 1;
        let path = self.dir.join(&name);
        let file = File::create(&path).map_err(io_error(&path))?;
        let (compression, level) = match self.options.compression {
            ChunkCompression::None => (None, 0),
            ChunkCompression::Lz4 => (Some(mcap::Compression::Lz4), 0),
            ChunkCompression::Zstd { level } => (Some(mcap::Compression::Zstd), level),
        };
        let mut writer = mcap::WriteOptions::new()
            .profile("ros2")
            .library(concat!("epuck_interfaces ", env!("CARGO_PKG_VERSION")))
            .compression(compression)
            .compression_level(level)
            // One thread: the recorder shares the machine with the system it records.
            .compression_threads(0)
            .chunk_size(Some(self.options.chunk_bytes))
            // Each chunk is built in memory and written once, instead of seeking back to
            // fill in its header.
            .disable_seeking(true)
            .create(Counted::new(file))
            .map_err(mcap_error)?;
        let channels = self
            .topics
            .iter()
            .map(|t| register(&mut writer, t))
            .collect::<Result<_, _>>()?;
        self.open = Some(OpenFile {
            name,
            writer,
            topic_counts: vec![0; self.topics.len()],
            channels,
            opened: Instant::now(),
            bytes: 0,
            count: 0,
            first_ns: None,
            last_ns: 0,
        });
        Ok(())
    }

    fn close_file(&mut self) -> Result<(), BagError> {
        let Some(mut open) = self.open.take() else {
            return Ok(());
        };
        open.writer.finish().map_err(mcap_error)?;
        let path = self.dir.join(&open.name);
        let file = open
            .writer
            .into_inner()
            .inner
            .into_inner()
            .map_err(|e| io_error(&path)(e.into_error()))?;
        file.sync_all().map_err(io_error(&path))?;
        let first = open.first_ns.unwrap_or(0);
        self.closed.push(FileInformation {
            path: open.name,
            starting_time: NanosecondsSinceEpoch {
                nanoseconds_since_epoch: first,
            },
            duration: Nanoseconds {
                nanoseconds: open.last_ns.saturating_sub(first),
            },
            message_count: open.count,
        });
        self.write_metadata()
    }

    /// `metadata.yaml` for the closed files (atomically replaced).
    fn write_metadata(&self) -> Result<(), BagError> {
        let mut counts: BTreeMap<&str, u64> = BTreeMap::new();
        let closed_messages: u64 = self.closed.iter().map(|f| f.message_count).sum();
        // Per-topic counts of the closed files: the open file's messages are not listed.
        let open_counts = self.open_counts();
        for (t, open) in self.topics.iter().zip(open_counts) {
            counts.insert(&t.info.name, t.count - open);
        }
        let start = self
            .closed
            .iter()
            .map(|f| f.starting_time.nanoseconds_since_epoch)
            .min()
            .unwrap_or(0);
        let end = self
            .closed
            .iter()
            .map(|f| f.starting_time.nanoseconds_since_epoch + f.duration.nanoseconds)
            .max()
            .unwrap_or(0);
        let meta = MetadataFile {
            rosbag2_bagfile_information: BagMetadata {
                version: METADATA_VERSION,
                storage_identifier: "mcap".into(),
                duration: Nanoseconds {
                    nanoseconds: end.saturating_sub(start),
                },
                starting_time: NanosecondsSinceEpoch {
                    nanoseconds_since_epoch: start,
                },
                message_count: closed_messages,
                topics_with_message_count: self
                    .topics
                    .iter()
                    .map(|t| TopicWithCount {
                        topic_metadata: TopicMetadata {
                            name: t.info.name.clone(),
                            ros_type: t.info.ros_type.clone(),
                            serialization_format: "cdr".into(),
                            offered_qos_profiles: t.info.offered_qos.clone(),
                            type_description_hash: t.type_hash.into(),
                        },
                        message_count: counts[t.info.name.as_str()],
                    })
                    .collect(),
                compression_format: String::new(),
                compression_mode: String::new(),
                relative_file_paths: self.closed.iter().map(|f| f.path.clone()).collect(),
                files: self.closed.clone(),
                custom_data: (!self.options.custom_data.is_empty())
                    .then(|| self.options.custom_data.clone()),
                ros_distro: "jazzy".into(),
            },
        };
        let yaml = meta.to_yaml().map_err(BagError::Schema)?;
        write_atomic(&self.dir.join(METADATA_FILE), yaml.as_bytes())
    }

    /// Messages of each topic in the open file (per [`TopicId`]).
    fn open_counts(&self) -> Vec<u64> {
        match &self.open {
            None => vec![0; self.topics.len()],
            Some(open) => open.topic_counts.clone(),
        }
    }
}

fn register(writer: &mut mcap::Writer<Counted>, t: &Topic) -> Result<u16, BagError> {
    let schema = writer
        .add_schema(&t.info.ros_type, "ros2msg", t.schema.as_bytes())
        .map_err(mcap_error)?;
    let qos = serde_saphyr::to_string(&t.info.offered_qos)
        .map_err(|e| BagError::Schema(e.to_string()))?;
    let mut metadata = BTreeMap::new();
    metadata.insert("offered_qos_profiles".to_string(), qos);
    metadata.insert("topic_type_hash".to_string(), t.type_hash.to_string());
    writer
        .add_channel(schema, &t.info.name, "cdr", &metadata)
        .map_err(mcap_error)
}

fn mcap_error(e: mcap::McapError) -> BagError {
    BagError::Mcap(e.to_string())
}

/// Replace `path` with `bytes` so that a reader never sees a half-written file.
pub(crate) fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), BagError> {
    let tmp = path.with_extension(format!("tmp-{}", std::process::id()));
    let mut f = File::create(&tmp).map_err(io_error(&tmp))?;
    f.write_all(bytes).map_err(io_error(&tmp))?;
    f.sync_all().map_err(io_error(&tmp))?;
    fs::rename(&tmp, path).map_err(io_error(path))
}

/// A buffered file that knows its position: the mcap writer asks for it before every
/// record of a chunk's message index (one per topic with messages in the chunk: ≈ 700 per
/// chunk in a 50-robot launch), and `BufWriter`'s answer flushes the buffer and asks the
/// kernel. That was a 79-byte write and an lseek per index record, most of what recording
/// cost a launch (strace and perf; BENCHMARKS.md, "Recording a launch").
struct Counted {
    inner: BufWriter<File>,
    position: u64,
}

impl Counted {
    fn new(file: File) -> Self {
        Self {
            inner: BufWriter::with_capacity(1 << 16, file),
            position: 0,
        }
    }
}

impl Write for Counted {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let n = self.inner.write(buf)?;
        self.position += n as u64;
        Ok(n)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.inner.flush()
    }
}

impl Seek for Counted {
    fn seek(&mut self, pos: SeekFrom) -> std::io::Result<u64> {
        if pos == SeekFrom::Current(0) {
            return Ok(self.position);
        }
        self.position = self.inner.seek(pos)?;
        Ok(self.position)
    }

    fn stream_position(&mut self) -> std::io::Result<u64> {
        Ok(self.position)
    }
}
