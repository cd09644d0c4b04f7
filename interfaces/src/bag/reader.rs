//! Reading a rosbag2 bag in MCAP storage (ours, or any Jazzy `ros2 bag record -s mcap`
//! bag): `metadata.yaml`, then the files it lists, message by message with bounded memory.

use std::fs::{self, File};
use std::io::BufReader;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use mcap::sans_io::LinearReaderOptions;

use super::metadata::{BagMetadata, MetadataFile};
use super::{BagError, METADATA_FILE, io_error};

/// Largest MCAP record read (a chunk, or a message outside chunks): larger ones are
/// refused instead of allocated.
pub const MAX_RECORD_BYTES: usize = 256 << 20;

/// One recorded message.
#[derive(Debug, Clone, PartialEq)]
pub struct BagMessage {
    pub topic: Arc<str>,
    /// `pkg/msg/Type` (the channel's schema name).
    pub ros_type: Arc<str>,
    pub log_time_ns: u64,
    pub publish_time_ns: u64,
    /// CDR bytes with their encapsulation header.
    pub data: Vec<u8>,
}

/// An opened bag.
#[derive(Debug, Clone)]
pub struct BagReader {
    dir: PathBuf,
    metadata: BagMetadata,
}

impl BagReader {
    /// Open the bag directory `dir` (the one holding `metadata.yaml`).
    pub fn open(dir: &Path) -> Result<Self, BagError> {
        if !dir.is_dir() {
            return Err(BagError::NotABag {
                path: dir.to_path_buf(),
                why: "not a directory (a rosbag2 bag is a directory with metadata.yaml)".into(),
            });
        }
        let path = dir.join(METADATA_FILE);
        let text = fs::read_to_string(&path).map_err(io_error(&path))?;
        let metadata = MetadataFile::from_yaml(&text)
            .map_err(|why| BagError::NotABag {
                path: path.clone(),
                why,
            })?
            .rosbag2_bagfile_information;
        if metadata.storage_identifier != "mcap" {
            return Err(BagError::NotABag {
                path,
                why: format!(
                    "storage '{}': only MCAP bags are read",
                    metadata.storage_identifier
                ),
            });
        }
        if !metadata.compression_mode.is_empty() {
            return Err(BagError::NotABag {
                path,
                why: format!(
                    "compression mode '{}': only bags without rosbag2 file or message \
                     compression are read (MCAP chunk compression is fine)",
                    metadata.compression_mode
                ),
            });
        }
        for f in &metadata.relative_file_paths {
            let p = dir.join(f);
            if Path::new(f).components().count() != 1 || !p.is_file() {
                return Err(BagError::NotABag {
                    path: p,
                    why: "listed in metadata.yaml but missing (or not a plain file name)".into(),
                });
            }
        }
        Ok(Self {
            dir: dir.to_path_buf(),
            metadata,
        })
    }

    pub fn dir(&self) -> &Path {
        &self.dir
    }

    pub fn metadata(&self) -> &BagMetadata {
        &self.metadata
    }

    /// Every message of every file, files in the order `metadata.yaml` lists them and
    /// messages in file order (which is log-time order for bags written by one recorder).
    /// CRCs are checked; a damaged or truncated file ends the iteration with an error.
    pub fn messages(&self) -> impl Iterator<Item = Result<BagMessage, BagError>> + '_ {
        self.metadata
            .relative_file_paths
            .iter()
            .flat_map(move |f| FileMessages::open(&self.dir.join(f)))
    }
}

/// The messages of one MCAP file.
enum FileMessages {
    Failed(Option<BagError>),
    Reading {
        path: PathBuf,
        reader: Box<mcap::io::MessageReader<BufReader<File>>>,
    },
}

impl FileMessages {
    fn open(path: &Path) -> Self {
        match File::open(path) {
            Err(e) => Self::Failed(Some(io_error(path)(e))),
            Ok(f) => {
                let options = LinearReaderOptions::default()
                    .with_validate_chunk_crcs(true)
                    .with_record_length_limit(MAX_RECORD_BYTES);
                Self::Reading {
                    path: path.to_path_buf(),
                    reader: Box::new(mcap::io::MessageReader::new_with_options(
                        BufReader::with_capacity(1 << 16, f),
                        options,
                    )),
                }
            }
        }
    }
}

impl Iterator for FileMessages {
    type Item = Result<BagMessage, BagError>;

    fn next(&mut self) -> Option<Self::Item> {
        match self {
            Self::Failed(e) => e.take().map(Err),
            Self::Reading { path, reader } => match reader.next()? {
                Err(e) => {
                    let err = BagError::Mcap(format!("{}: {e}", path.display()));
                    *self = Self::Failed(None);
                    Some(Err(err))
                }
                Ok(m) => {
                    let ros_type: Arc<str> = m
                        .channel
                        .schema
                        .as_ref()
                        .map_or_else(|| Arc::from(""), |s| Arc::from(s.name.as_str()));
                    Some(Ok(BagMessage {
                        topic: Arc::from(m.channel.topic.as_str()),
                        ros_type,
                        log_time_ns: m.log_time,
                        publish_time_ns: m.publish_time,
                        data: m.data.into_owned(),
                    }))
                }
            },
        }
    }
}
