//! rosbag2's `metadata.yaml` (format version 9, ROS 2 Jazzy), as serde structs: what a bag
//! holds (topics with type, serialisation format, QoS profiles, type hash and message
//! count; files; start time and duration), read by `ros2 bag info`, `rosbags` and our
//! [`super::BagReader`].

use serde::{Deserialize, Serialize};

/// The metadata format version Jazzy's rosbag2 writes (and the newest `rosbags` reads).
pub const METADATA_VERSION: u32 = 9;

/// The whole file: one top-level key.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MetadataFile {
    pub rosbag2_bagfile_information: BagMetadata,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BagMetadata {
    pub version: u32,
    pub storage_identifier: String,
    pub duration: Nanoseconds,
    pub starting_time: NanosecondsSinceEpoch,
    pub message_count: u64,
    pub topics_with_message_count: Vec<TopicWithCount>,
    #[serde(default)]
    pub compression_format: String,
    #[serde(default)]
    pub compression_mode: String,
    pub relative_file_paths: Vec<String>,
    #[serde(default)]
    pub files: Vec<FileInformation>,
    /// Free key-value pairs; ours: the tool that wrote the bag and the run it recorded.
    #[serde(default)]
    pub custom_data: Option<std::collections::BTreeMap<String, String>>,
    #[serde(default)]
    pub ros_distro: String,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Nanoseconds {
    pub nanoseconds: u64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct NanosecondsSinceEpoch {
    pub nanoseconds_since_epoch: u64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TopicWithCount {
    pub topic_metadata: TopicMetadata,
    pub message_count: u64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TopicMetadata {
    pub name: String,
    /// `pkg/msg/Type`.
    #[serde(rename = "type")]
    pub ros_type: String,
    pub serialization_format: String,
    #[serde(default)]
    pub offered_qos_profiles: Vec<QosProfile>,
    #[serde(default)]
    pub type_description_hash: String,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FileInformation {
    pub path: String,
    pub starting_time: NanosecondsSinceEpoch,
    pub duration: Nanoseconds,
    pub message_count: u64,
}

/// A duration in rmw's `{sec, nsec}` form; `0, 0` is "the middleware's default".
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct QosTime {
    pub sec: u64,
    pub nsec: u64,
}

/// One writer's QoS as rosbag2 stores it (rmw's enum values: history 1 = keep last,
/// 2 = keep all; reliability 1 = reliable, 2 = best effort; durability 1 = transient local,
/// 2 = volatile; liveliness 1 = automatic, 3 = manual by topic). `ros2 bag play` and
/// [`super::replay_qos`] offer the same profile again.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct QosProfile {
    pub history: u8,
    pub depth: u32,
    pub reliability: u8,
    pub durability: u8,
    pub deadline: QosTime,
    pub lifespan: QosTime,
    pub liveliness: u8,
    pub liveliness_lease_duration: QosTime,
    pub avoid_ros_namespace_conventions: bool,
}

impl QosProfile {
    pub const HISTORY_KEEP_LAST: u8 = 1;
    pub const HISTORY_KEEP_ALL: u8 = 2;
    pub const RELIABILITY_RELIABLE: u8 = 1;
    pub const RELIABILITY_BEST_EFFORT: u8 = 2;
    pub const DURABILITY_TRANSIENT_LOCAL: u8 = 1;
    pub const DURABILITY_VOLATILE: u8 = 2;
    pub const LIVELINESS_AUTOMATIC: u8 = 1;

    /// Reliable or best effort, transient local or volatile, keep last `depth` (0 = keep all).
    pub fn new(reliable: bool, transient_local: bool, depth: u32) -> Self {
        Self {
            history: if depth == 0 {
                Self::HISTORY_KEEP_ALL
            } else {
                Self::HISTORY_KEEP_LAST
            },
            depth,
            reliability: if reliable {
                Self::RELIABILITY_RELIABLE
            } else {
                Self::RELIABILITY_BEST_EFFORT
            },
            durability: if transient_local {
                Self::DURABILITY_TRANSIENT_LOCAL
            } else {
                Self::DURABILITY_VOLATILE
            },
            deadline: QosTime::default(),
            lifespan: QosTime::default(),
            liveliness: Self::LIVELINESS_AUTOMATIC,
            liveliness_lease_duration: QosTime::default(),
            avoid_ros_namespace_conventions: false,
        }
    }

    pub fn is_reliable(&self) -> bool {
        self.reliability == Self::RELIABILITY_RELIABLE
    }

    pub fn is_transient_local(&self) -> bool {
        self.durability == Self::DURABILITY_TRANSIENT_LOCAL
    }
}

impl MetadataFile {
    pub fn to_yaml(&self) -> Result<String, String> {
        serde_saphyr::to_string(self).map_err(|e| e.to_string())
    }

    /// Parse a `metadata.yaml`. rosbag2 before format 9 wrote the QoS profiles as one YAML
    /// string; such files (and versions above 9) are refused with the version named.
    pub fn from_yaml(text: &str) -> Result<Self, String> {
        #[derive(Deserialize)]
        struct Probe {
            rosbag2_bagfile_information: VersionOnly,
        }
        #[derive(Deserialize)]
        struct VersionOnly {
            version: u32,
        }
        let probe: Probe = serde_saphyr::from_str(text).map_err(|e| e.to_string())?;
        let version = probe.rosbag2_bagfile_information.version;
        if version != METADATA_VERSION {
            return Err(format!(
                "metadata version {version}: only version {METADATA_VERSION} (ROS 2 Jazzy) is read"
            ));
        }
        serde_saphyr::from_str(text).map_err(|e| e.to_string())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> MetadataFile {
        MetadataFile {
            rosbag2_bagfile_information: BagMetadata {
                version: METADATA_VERSION,
                storage_identifier: "mcap".into(),
                duration: Nanoseconds { nanoseconds: 5 },
                starting_time: NanosecondsSinceEpoch {
                    nanoseconds_since_epoch: 64_000_000,
                },
                message_count: 2,
                topics_with_message_count: vec![TopicWithCount {
                    topic_metadata: TopicMetadata {
                        name: "/clock".into(),
                        ros_type: "rosgraph_msgs/msg/Clock".into(),
                        serialization_format: "cdr".into(),
                        offered_qos_profiles: vec![QosProfile::new(true, false, 10)],
                        type_description_hash: "RIHS01_00".into(),
                    },
                    message_count: 2,
                }],
                compression_format: String::new(),
                compression_mode: String::new(),
                relative_file_paths: vec!["b_0.mcap".into()],
                files: vec![FileInformation {
                    path: "b_0.mcap".into(),
                    starting_time: NanosecondsSinceEpoch {
                        nanoseconds_since_epoch: 64_000_000,
                    },
                    duration: Nanoseconds { nanoseconds: 5 },
                    message_count: 2,
                }],
                custom_data: None,
                ros_distro: "jazzy".into(),
            },
        }
    }

    #[test]
    fn metadata_round_trips_through_yaml() {
        let m = sample();
        let yaml = m.to_yaml().unwrap();
        assert!(yaml.contains("rosbag2_bagfile_information:"), "{yaml}");
        assert!(yaml.contains("type: rosgraph_msgs/msg/Clock"), "{yaml}");
        assert_eq!(MetadataFile::from_yaml(&yaml).unwrap(), m);
    }

    #[test]
    fn other_versions_are_refused_by_name() {
        let yaml = sample()
            .to_yaml()
            .unwrap()
            .replace("version: 9", "version: 5");
        let err = MetadataFile::from_yaml(&yaml).unwrap_err();
        assert!(err.contains("version 5"), "{err}");
        assert!(MetadataFile::from_yaml("not: [yaml").is_err());
    }
}
