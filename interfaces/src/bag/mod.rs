//! rosbag2 bags in MCAP storage (cargo feature `bag`): what `swarm record`, `swarm launch
//! --record` and `swarm adapt --record` write and `swarm replay` and `swarm render` read.
//!
//! A bag is a directory holding `metadata.yaml` (rosbag2 format 9, ROS 2 Jazzy:
//! [`metadata`]) and MCAP files `<dir name>_<k>.mcap` with the profile `ros2`: one schema
//! per message type in `ros2msg` encoding (the `.msg` text with its dependencies, embedded
//! in [`crate::msg::definition`], so a reader needs none of our packages), one channel per
//! topic with encoding `cdr` and the writers' QoS profiles, and each message's CDR bytes
//! with their encapsulation header, as on the wire. `ros2 bag info`/`play`, `rosbags`,
//! Foxglove and the `mcap` CLI read it. Times are nanoseconds of whatever clock the writer
//! says: ours record in simulated time (`/clock`), so a bag starts near 0.
//!
//! No DDS here: the recorder and replay nodes are in `launch_scripts`.

pub use crate::cdr;
pub mod metadata;
mod reader;
mod writer;

use std::path::{Path, PathBuf};

pub use metadata::{QosProfile, QosTime};
pub use reader::{BagMessage, BagReader, MAX_RECORD_BYTES};
pub use writer::{BagOptions, BagSummary, BagWriter, ChunkCompression, TopicId, TopicInfo};

/// The metadata file of a bag directory.
pub const METADATA_FILE: &str = "metadata.yaml";

/// What went wrong writing or reading a bag.
#[derive(Debug, thiserror::Error)]
pub enum BagError {
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{}: not a bag we can read: {why}", path.display())]
    NotABag { path: PathBuf, why: String },
    #[error("{}: exists and is not empty (choose another directory, or remove it)", .0.display())]
    Exists(PathBuf),
    #[error(
        "topic {topic}: type {ros_type} has no embedded message definition, so no reader could \
         decode it (known: the types of epuck_interfaces and the standard ones our nodes use)"
    )]
    UnknownType { topic: String, ros_type: String },
    #[error("topic {topic} has two types, {first} and {second}")]
    TopicType {
        topic: String,
        first: String,
        second: String,
    },
    #[error("MCAP: {0}")]
    Mcap(String),
    #[error("schema: {0}")]
    Schema(String),
    #[error(transparent)]
    Cdr(#[from] crate::cdr::CdrError),
}

pub(crate) fn io_error(path: &Path) -> impl FnOnce(std::io::Error) -> BagError + '_ {
    move |source| BagError::Io {
        path: path.to_path_buf(),
        source,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::msg::geometry_msgs::Twist;

    fn cdr_of_twist(x: f64) -> Vec<u8> {
        // Encapsulation header (CDR little-endian) and six float64.
        let mut v = vec![0, 1, 0, 0];
        for f in [x, 0.0, 0.0, 0.0, 0.0, 0.5] {
            v.extend_from_slice(&f.to_le_bytes());
        }
        v
    }

    fn twist_topic(name: &str) -> TopicInfo {
        TopicInfo {
            name: name.into(),
            ros_type: format!("{}/msg/{}", Twist::PACKAGE, Twist::NAME),
            offered_qos: vec![QosProfile::new(true, false, 10)],
        }
    }

    #[test]
    fn a_bag_reads_back_what_was_written_across_files() {
        let dir = std::env::temp_dir().join(format!("bag-rt-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let options = BagOptions {
            max_file_bytes: Some(5 * 52),
            ..BagOptions::default()
        };
        let mut w = BagWriter::create(&dir, options).unwrap();
        let a = w.add_topic(twist_topic("/a/cmd_vel")).unwrap();
        for k in 0..12u64 {
            w.write(a, k * 64_000_000, k * 64_000_000, &cdr_of_twist(k as f64))
                .unwrap();
            if k == 5 {
                // A topic added while a file is open is in that file and the next.
                let b = w.add_topic(twist_topic("/b/cmd_vel")).unwrap();
                w.write(b, k * 64_000_000, 1, &cdr_of_twist(-1.0)).unwrap();
            }
        }
        let summary = w.finish().unwrap();
        assert_eq!(summary.messages, 13);
        assert_eq!(summary.files, 3, "5 + 5 + 3 messages per file");
        let r = BagReader::open(&dir).unwrap();
        let m = r.metadata();
        assert_eq!(m.message_count, 13);
        assert_eq!(m.relative_file_paths.len(), 3);
        assert_eq!(m.topics_with_message_count[0].message_count, 12);
        assert_eq!(m.topics_with_message_count[1].message_count, 1);
        assert_eq!(m.duration.nanoseconds, 11 * 64_000_000);
        let msgs: Vec<BagMessage> = r.messages().collect::<Result<_, _>>().unwrap();
        assert_eq!(msgs.len(), 13);
        assert_eq!(&*msgs[0].topic, "/a/cmd_vel");
        assert_eq!(&*msgs[0].ros_type, "geometry_msgs/msg/Twist");
        assert_eq!(msgs[3].data, cdr_of_twist(3.0));
        assert_eq!(&*msgs[6].topic, "/b/cmd_vel");
        assert_eq!(msgs[6].publish_time_ns, 1);
        // An existing bag is not overwritten; an unknown type is refused by name.
        assert!(matches!(
            BagWriter::create(&dir, BagOptions::default()),
            Err(BagError::Exists(_))
        ));
        let other = dir.with_extension("b");
        let _ = std::fs::remove_dir_all(&other);
        let mut w = BagWriter::create(&other, BagOptions::default()).unwrap();
        let err = w
            .add_topic(TopicInfo {
                name: "/chatter".into(),
                ros_type: "std_msgs/msg/String".into(),
                offered_qos: vec![],
            })
            .unwrap_err();
        assert!(err.to_string().contains("std_msgs/msg/String"), "{err}");
        std::fs::remove_dir_all(&dir).unwrap();
        std::fs::remove_dir_all(&other).unwrap();
    }

    #[test]
    fn an_unfinished_bag_lists_its_closed_files_only() {
        let dir = std::env::temp_dir().join(format!("bag-kill-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let options = BagOptions {
            max_file_bytes: Some(2 * 52),
            ..BagOptions::default()
        };
        let mut w = BagWriter::create(&dir, options).unwrap();
        // Before any file is closed the bag opens, empty.
        assert_eq!(BagReader::open(&dir).unwrap().metadata().message_count, 0);
        let a = w.add_topic(twist_topic("/a/cmd_vel")).unwrap();
        for k in 0..5 {
            w.write(a, k, k, &cdr_of_twist(1.0)).unwrap();
        }
        // Dropped without finish (as if killed): files 0 and 1 are closed, file 2 is open.
        std::mem::forget(w);
        let r = BagReader::open(&dir).unwrap();
        assert_eq!(r.metadata().relative_file_paths.len(), 2);
        assert_eq!(r.metadata().message_count, 4);
        assert_eq!(r.messages().count(), 4);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
