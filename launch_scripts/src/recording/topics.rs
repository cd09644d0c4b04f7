//! The topics our launch publishes, with their types and the QoS their writers offer (one
//! list, built from the nodes' own names and QoS functions), and topic selection by
//! pattern.

use epuck_interfaces::bag::QosProfile;
use epuck_interfaces::dds as shared;
use epuck_interfaces::msg::RosMessageType;
use epuck_interfaces::msg::epuck::{
    Observation, ParticleState, RelativeLocalisation, SearchActivity, SearchParameters,
    SwarmStatus, UnresponsiveRobots,
};
use epuck_interfaces::msg::geometry_msgs::Twist;
use epuck_interfaces::msg::nav_msgs::Odometry;
use epuck_interfaces::msg::rosgraph_msgs::Clock;
use epuck_interfaces::msg::sensor_msgs::{Illuminance, Range};
use epuck_interfaces::msg::tf2_msgs::TFMessage;
use epuck_interfaces::msg::visualization_msgs::MarkerArray;
use epuck_interfaces::naming;
use epuck_sim::node::core::links::OutTopic;
use ros2_client::qos as policy;

/// The base name of the search node's activity topic (`<ns>/search_activity`).
pub const SEARCH_ACTIVITY: &str = "search_activity";

/// A topic of ours: name, type (`pkg/msg/Type`) and its writers' QoS.
#[derive(Debug, Clone, PartialEq)]
pub struct OurTopic {
    pub name: String,
    pub ros_type: String,
    pub qos: QosProfile,
}

/// `pkg/msg/Type` of `M`.
pub fn ros_type<M: RosMessageType>() -> String {
    format!("{}/msg/{}", M::PACKAGE, M::NAME)
}

/// A ros2-client QoS profile as rosbag2 stores it.
pub fn bag_qos(q: &ros2_client::QosProfile) -> QosProfile {
    let reliable = matches!(q.reliability, policy::Reliability::Reliable { .. });
    let transient_local = !matches!(q.durability, policy::Durability::Volatile);
    let depth = match q.history {
        policy::History::KeepLast { depth } => u32::try_from(depth.max(1)).unwrap_or(u32::MAX),
        policy::History::KeepAll => 0,
    };
    QosProfile::new(reliable, transient_local, depth)
}

/// Every topic the simulator node writes for `robots` robots under `prefix` (e.g.
/// `/epuck`), in its writing order.
pub fn simulator_topics(prefix: &str, robots: usize) -> Vec<OurTopic> {
    let qos = bag_qos(&epuck_sim::node::dds::writer_qos());
    let latched = bag_qos(&shared::latched());
    let t = |name: &str, ros_type: String, qos: QosProfile| OurTopic {
        name: name.to_string(),
        ros_type,
        qos,
    };
    let (gone_ns, gone_base) = naming::UNRESPONSIVE_TOPIC;
    let mut out = vec![
        t("/clock", ros_type::<Clock>(), qos),
        t("/tf", ros_type::<TFMessage>(), qos),
        t("/tf_static", ros_type::<TFMessage>(), latched),
        t("/swarm/status", ros_type::<SwarmStatus>(), qos),
        t(
            &format!("{gone_ns}/{gone_base}"),
            ros_type::<UnresponsiveRobots>(),
            latched,
        ),
        t("/swarm/markers", ros_type::<MarkerArray>(), qos),
    ];
    for i in 0..robots {
        let ns = naming::robot_namespace(prefix, i);
        for topic in OutTopic::all() {
            let ros_type = match topic {
                OutTopic::Odom => ros_type::<Odometry>(),
                OutTopic::Intensity => ros_type::<Illuminance>(),
                OutTopic::Ps(_) => ros_type::<Range>(),
                OutTopic::RelativeLocalisation => ros_type::<RelativeLocalisation>(),
                OutTopic::Observation => ros_type::<Observation>(),
            };
            out.push(t(&format!("{ns}/{}", topic.base_name()), ros_type, qos));
        }
    }
    out
}

/// Every topic the robots' search and PSO adapter nodes write.
pub fn robot_topics(prefix: &str, robots: usize) -> Vec<OurTopic> {
    let qos = bag_qos(&shared::reliable(10));
    let latched = bag_qos(&shared::latched());
    let (states_ns, states_base) = pso_adapter::node::settings::NEIGHBOURHOOD_TOPIC;
    let mut out = vec![OurTopic {
        name: format!("{states_ns}/{states_base}"),
        ros_type: ros_type::<ParticleState>(),
        qos,
    }];
    for i in 0..robots {
        let ns = naming::robot_namespace(prefix, i);
        out.push(OurTopic {
            name: format!("{ns}/cmd_vel"),
            ros_type: ros_type::<Twist>(),
            qos,
        });
        out.push(OurTopic {
            name: format!("{ns}/{SEARCH_ACTIVITY}"),
            ros_type: ros_type::<SearchActivity>(),
            qos,
        });
        out.push(OurTopic {
            name: format!("{ns}/search_parameters"),
            ros_type: ros_type::<SearchParameters>(),
            qos: latched,
        });
    }
    out
}

/// Topic selection: comma-separated patterns where `*` matches any run of characters
/// (`/` included) and `?` one character, e.g. `/clock,/tf,/epuck_*/odom,/swarm/*`. An
/// empty selection selects everything.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct TopicFilter {
    patterns: Vec<String>,
}

impl TopicFilter {
    /// Every topic.
    pub fn all() -> Self {
        Self::default()
    }

    /// Patterns as given on the command line; each must be an absolute topic name or
    /// pattern (start with `/`, or be `*`).
    pub fn parse(patterns: &[String]) -> Result<Self, String> {
        let mut out = Vec::new();
        for p in patterns.iter().map(|p| p.trim()).filter(|p| !p.is_empty()) {
            if !(p.starts_with('/') || p.starts_with('*')) {
                return Err(format!(
                    "topic pattern {p:?} must be an absolute name such as /epuck_*/odom"
                ));
            }
            out.push(p.to_string());
        }
        Ok(Self { patterns: out })
    }

    pub fn matches(&self, topic: &str) -> bool {
        self.patterns.is_empty() || self.patterns.iter().any(|p| wildcard(p, topic))
    }

    /// Patterns that match none of `topics` (to warn about a typo).
    pub fn unmatched<'a>(&'a self, topics: &[&str]) -> Vec<&'a str> {
        self.patterns
            .iter()
            .filter(|p| !topics.iter().any(|t| wildcard(p, t)))
            .map(String::as_str)
            .collect()
    }
}

/// `*` and `?` glob matching over bytes (topic names are ASCII).
fn wildcard(pattern: &str, text: &str) -> bool {
    let (p, t) = (pattern.as_bytes(), text.as_bytes());
    let (mut pi, mut ti) = (0, 0);
    let mut star: Option<(usize, usize)> = None;
    while ti < t.len() {
        if pi < p.len() && (p[pi] == b'?' || p[pi] == t[ti]) {
            pi += 1;
            ti += 1;
        } else if pi < p.len() && p[pi] == b'*' {
            star = Some((pi, ti));
            pi += 1;
        } else if let Some((sp, st)) = star {
            pi = sp + 1;
            ti = st + 1;
            star = Some((sp, st + 1));
        } else {
            return false;
        }
    }
    p[pi..].iter().all(|&c| c == b'*')
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_catalogue_names_every_topic_once() {
        let sim = simulator_topics("/epuck", 3);
        assert_eq!(sim.len(), 6 + 3 * 12);
        assert_eq!(sim[0].name, "/clock");
        assert!(sim.iter().any(|t| t.name == "/epuck_2/ps7"
            && t.ros_type == "sensor_msgs/msg/Range"
            && t.qos.is_reliable()));
        let tf_static = sim.iter().find(|t| t.name == "/tf_static").unwrap();
        assert!(tf_static.qos.is_transient_local());
        let robots = robot_topics("/epuck", 3);
        let mut names: Vec<&str> = sim.iter().chain(&robots).map(|t| t.name.as_str()).collect();
        let n = names.len();
        names.sort();
        names.dedup();
        assert_eq!(names.len(), n, "a topic is listed twice");
        for t in sim.iter().chain(&robots) {
            assert!(
                epuck_interfaces::msg::definition::find_ros_type(&t.ros_type).is_some(),
                "{} has no definition",
                t.ros_type
            );
        }
    }

    #[test]
    fn patterns_select_topics() {
        let f = TopicFilter::parse(&["/epuck_*/odom".into(), "/swarm/*".into()]).unwrap();
        assert!(f.matches("/epuck_12/odom"));
        assert!(f.matches("/swarm/status"));
        assert!(!f.matches("/epuck_1/ps0"));
        assert!(!f.matches("/clock"));
        assert!(TopicFilter::all().matches("/anything"));
        assert!(TopicFilter::parse(&["odom".into()]).is_err());
        let q = TopicFilter::parse(&["/epuck_?/ps*".into()]).unwrap();
        assert!(q.matches("/epuck_3/ps0") && !q.matches("/epuck_13/ps0"));
        assert_eq!(
            f.unmatched(&["/epuck_0/odom"]),
            vec!["/swarm/*"],
            "a pattern that matches nothing is reported"
        );
        assert!(wildcard("*", "") && wildcard("a*b*c", "aXbYc") && !wildcard("a*b", "ac"));
    }
}
