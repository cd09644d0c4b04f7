//! Who is on the other end: which robots have a controller, and which per-robot topics have
//! readers. A topic nobody reads is not written (50 robots have 600 of them, and writing
//! costs the loop even without readers). Pure: the DDS shell feeds it snapshots of the
//! participant's discovery database and of ros2-client's matching.

use std::collections::HashMap;

use epuck_interfaces::robot::PROXIMITY_SENSORS;

use super::lockstep::CommandBoard;

/// The per-robot topics the node writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum OutTopic {
    Odom,
    Intensity,
    Ps(usize),
    RelativeLocalisation,
    Observation,
}

/// Number of per-robot topics the node writes.
pub const OUT_TOPICS: usize = 4 + PROXIMITY_SENSORS;

impl OutTopic {
    /// Position in [`Self::all`].
    pub fn index(self) -> usize {
        match self {
            Self::Odom => 0,
            Self::Intensity => 1,
            Self::Ps(k) => 2 + k,
            Self::RelativeLocalisation => 2 + PROXIMITY_SENSORS,
            Self::Observation => 3 + PROXIMITY_SENSORS,
        }
    }

    pub fn all() -> impl Iterator<Item = Self> {
        [Self::Odom, Self::Intensity]
            .into_iter()
            .chain((0..PROXIMITY_SENSORS).map(Self::Ps))
            .chain([Self::RelativeLocalisation, Self::Observation])
    }

    /// The topic's name relative to the robot's namespace.
    pub fn base_name(self) -> String {
        match self {
            Self::Odom => "odom".into(),
            Self::Intensity => "intensity".into(),
            Self::Ps(k) => format!("ps{k}"),
            Self::RelativeLocalisation => "relative_localisation".into(),
            Self::Observation => "observation".into(),
        }
    }

    /// The topic called `base` (relative to a robot's namespace), if the node writes one.
    pub fn named(base: &str) -> Option<Self> {
        Self::all().find(|t| t.base_name() == base)
    }
}

/// The DDS name of `/tf`.
const TF_TOPIC: &str = "rt/tf";

/// A `--wait-for-readers` entry: `topic` (one reader) or `topic:N` (at least N, N ≥ 1).
pub fn reader_requirement(spec: &str) -> Option<(&str, usize)> {
    match spec.split_once(':') {
        None => Some((spec, 1)),
        Some((name, n)) => n.parse().ok().filter(|&n| n >= 1).map(|n| (name, n)),
    }
}

/// Which robots have a controller and which of their topics have readers, from the last
/// snapshot.
///
/// Snapshots combine two sources: the participant's discovery database (complete for
/// endpoints in other participants; rustdds's matched-endpoint *events*, which
/// ros2-client's counts are built on, are dropped in bursts: with 600 remote readers only
/// about half the robots showed up as matched) and ros2-client's own matching (which also
/// knows endpoints of this participant). A reader that appears is written to from the next
/// snapshot on.
#[derive(Debug, Clone)]
pub struct Links {
    /// DDS topic name → (robot, `None` for `cmd_vel`, or the topic written).
    topics: HashMap<String, (usize, Option<OutTopic>)>,
    cmd_writer: Vec<bool>,
    /// Readers per robot and topic (the larger of the two sources' counts).
    readers: Vec<[usize; OUT_TOPICS]>,
    /// Readers of `/tf`.
    tf_readers: usize,
    publish_unread: bool,
    /// Topics that must have (at least so many) readers for a robot to be connected
    /// (empty: odom or observation).
    start_readers: Vec<(OutTopic, usize)>,
}

impl Links {
    /// For robots `0..robots` with namespaces `namespace(i)`; `start_readers` as in
    /// [`reader_requirement`] (unknown entries are ignored: the settings checked them).
    pub fn new(
        robots: usize,
        namespace: impl Fn(usize) -> String,
        publish_unread: bool,
        start_readers: &[String],
    ) -> Self {
        let mut topics = HashMap::with_capacity((1 + OUT_TOPICS) * robots);
        for i in 0..robots {
            let ns = namespace(i);
            topics.insert(format!("rt{ns}/cmd_vel"), (i, None));
            for t in OutTopic::all() {
                topics.insert(format!("rt{ns}/{}", t.base_name()), (i, Some(t)));
            }
        }
        Self {
            topics,
            cmd_writer: vec![false; robots],
            readers: vec![[0; OUT_TOPICS]; robots],
            tf_readers: 0,
            publish_unread,
            start_readers: start_readers
                .iter()
                .filter_map(|spec| {
                    let (name, count) = reader_requirement(spec)?;
                    OutTopic::named(name).map(|t| (t, count))
                })
                .collect(),
        }
    }

    /// Take a new snapshot. `local_writer(i)` / `local_readers(i, topic)`: what ros2-client
    /// reports matched for robot `i`'s `cmd_vel` reader and output topics, `local_tf` for
    /// `/tf`; `discovered_cmd_writers`: DDS topic names of the discovered writers a reliable
    /// Twist reader can match; `discovered_readers`: DDS topic names of every discovered
    /// reader.
    pub fn refresh<'a>(
        &mut self,
        local_writer: impl Fn(usize) -> bool,
        local_readers: impl Fn(usize, OutTopic) -> usize,
        local_tf: usize,
        discovered_cmd_writers: impl IntoIterator<Item = &'a str>,
        discovered_readers: impl IntoIterator<Item = &'a str>,
    ) {
        for i in 0..self.cmd_writer.len() {
            self.cmd_writer[i] = local_writer(i);
            for t in OutTopic::all() {
                self.readers[i][t.index()] = local_readers(i, t);
            }
        }
        for name in discovered_cmd_writers {
            if let Some(&(i, None)) = self.topics.get(name) {
                self.cmd_writer[i] = true;
            }
        }
        let mut discovered = vec![[0usize; OUT_TOPICS]; self.readers.len()];
        let mut tf = 0;
        for name in discovered_readers {
            if let Some(&(i, Some(t))) = self.topics.get(name) {
                discovered[i][t.index()] += 1;
            } else if name == TF_TOPIC {
                tf += 1;
            }
        }
        self.tf_readers = tf.max(local_tf);
        for (mine, seen) in self.readers.iter_mut().zip(discovered) {
            for (m, s) in mine.iter_mut().zip(seen) {
                *m = (*m).max(s);
            }
        }
    }

    /// Does robot `i`'s `cmd_vel` have a writer?
    pub fn has_controller(&self, i: usize) -> bool {
        self.cmd_writer[i]
    }

    /// Whether `/tf` is to be written this step.
    pub fn tf_wanted(&self) -> bool {
        self.publish_unread || self.tf_readers > 0
    }

    /// Whether robot `i`'s `topic` is to be written this step.
    pub fn wanted(&self, i: usize, topic: OutTopic) -> bool {
        self.publish_unread || self.readers[i][topic.index()] > 0
    }

    /// Robots with a controller attached: `cmd_vel` has a writer, or it has sent a command,
    /// and every topic of `start_readers` (default: `odom` or `observation`) has a reader.
    pub fn connected(&self, board: &CommandBoard) -> usize {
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

#[cfg(test)]
mod tests {
    use super::*;

    fn ns(i: usize) -> String {
        format!("/epuck_{i}")
    }

    #[test]
    fn topics_are_written_only_while_read_and_robots_connect_on_their_readers() {
        let mut l = Links::new(3, ns, false, &["observation:2".into()]);
        let board = CommandBoard::new(3, 5);
        l.refresh(
            |i| i == 0,
            |_, _| 0,
            0,
            ["rt/epuck_1/cmd_vel", "rt/other/cmd_vel"],
            [
                "rt/epuck_0/observation",
                "rt/epuck_0/observation",
                "rt/epuck_1/observation",
                "rt/epuck_2/ps3",
                "rt/tf",
            ],
        );
        assert!(l.tf_wanted());
        assert!(l.has_controller(0) && l.has_controller(1) && !l.has_controller(2));
        assert!(l.wanted(0, OutTopic::Observation) && !l.wanted(0, OutTopic::Odom));
        assert!(l.wanted(2, OutTopic::Ps(3)) && !l.wanted(2, OutTopic::Ps(2)));
        // Robot 0 has two observation readers and a controller; robot 1 only one reader.
        assert_eq!(l.connected(&board), 1);
        // ros2-client's count of local readers counts too.
        l.refresh(
            |_| true,
            |i, t| usize::from(i == 1 && t == OutTopic::Observation) * 2,
            0,
            [],
            [],
        );
        assert!(!l.tf_wanted());
        assert_eq!(l.connected(&board), 1);
        assert!(
            !l.wanted(0, OutTopic::Observation),
            "a new snapshot replaces the old"
        );
        let all = Links::new(2, ns, true, &[]);
        assert!(all.wanted(1, OutTopic::Intensity));
        assert_eq!(reader_requirement("odom"), Some(("odom", 1)));
        assert_eq!(
            reader_requirement("observation:2"),
            Some(("observation", 2))
        );
        assert_eq!(reader_requirement("observation:0"), None);
        assert_eq!(OutTopic::named("ps7"), Some(OutTopic::Ps(7)));
        assert_eq!(OutTopic::all().count(), OUT_TOPICS);
    }
}
