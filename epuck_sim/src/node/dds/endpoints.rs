//! Every endpoint of the simulator's topic table (per robot and swarm-wide), what a
//! [`Tap`] records of them, and who reads and commands ([`Links`]).

use epuck_interfaces::dds::{self as shared, DdsError, NodeBase, Tap, TapTopic};
use epuck_interfaces::msg::epuck::{
    Observation, RelativeLocalisation, SwarmStatus, UnresponsiveRobots,
};
use epuck_interfaces::msg::geometry_msgs::Twist;
use epuck_interfaces::msg::nav_msgs::Odometry;
use epuck_interfaces::msg::rosgraph_msgs::Clock;
use epuck_interfaces::msg::sensor_msgs::{Illuminance, Range};
use epuck_interfaces::msg::tf2_msgs::TFMessage;
use epuck_interfaces::msg::visualization_msgs::MarkerArray;
use epuck_interfaces::robot::PROXIMITY_SENSORS;
use ros2_client::{Context, Node, Publisher, Subscription};

use super::{reader_qos, writer_qos};
use crate::node::core::convert::RobotFrames;
use crate::node::core::links::{Links, OUT_TOPICS, OutTopic};
use crate::node::core::outbox::StepTopic;
use crate::node::settings::Settings;

pub(super) struct RobotIo {
    pub(super) frames: RobotFrames,
    pub(super) odom: Publisher<Odometry>,
    pub(super) intensity: Publisher<Illuminance>,
    pub(super) ps: Vec<Publisher<Range>>,
    pub(super) relative_localisation: Publisher<RelativeLocalisation>,
    pub(super) observation: Publisher<Observation>,
    pub(super) cmd_vel: Subscription<Twist>,
}

impl RobotIo {
    pub(super) fn subscription_count(&self, node: &Node, topic: OutTopic) -> usize {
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

/// The handles of the topics a [`Tap`] records (module docs of [`shared::Tap`]).
#[derive(Default)]
pub(super) struct Tapped {
    pub(super) tap: Option<Tap>,
    pub(super) clock: Option<TapTopic>,
    pub(super) tf: Option<TapTopic>,
    pub(super) tf_static: Option<TapTopic>,
    pub(super) status: Option<TapTopic>,
    pub(super) unresponsive: Option<TapTopic>,
    pub(super) markers: Option<TapTopic>,
    /// Per robot, per [`OutTopic::index`].
    pub(super) robots: Vec<[Option<TapTopic>; OUT_TOPICS]>,
}

impl Tapped {
    pub(super) fn new(tap: Option<&Tap>, settings: &Settings) -> Self {
        let Some(tap) = tap else {
            return Self::default();
        };
        let qos = writer_qos();
        let latched = shared::latched();
        let (gone_ns, gone_base) = epuck_interfaces::naming::UNRESPONSIVE_TOPIC;
        let robots = (0..settings.robots())
            .map(|i| {
                let ns = settings.robot_namespace(i);
                let mut ids = [None; OUT_TOPICS];
                for t in OutTopic::all() {
                    let base = t.base_name();
                    ids[t.index()] = match t {
                        OutTopic::Odom => tap.topic::<Odometry>(&ns, &base, &qos),
                        OutTopic::Intensity => tap.topic::<Illuminance>(&ns, &base, &qos),
                        OutTopic::Ps(_) => tap.topic::<Range>(&ns, &base, &qos),
                        OutTopic::RelativeLocalisation => {
                            tap.topic::<RelativeLocalisation>(&ns, &base, &qos)
                        }
                        OutTopic::Observation => tap.topic::<Observation>(&ns, &base, &qos),
                    };
                }
                ids
            })
            .collect();
        Self {
            clock: tap.topic::<Clock>("/", "clock", &qos),
            tf: tap.topic::<TFMessage>("/", "tf", &qos),
            tf_static: tap.topic::<TFMessage>("/", "tf_static", &latched),
            status: tap.topic::<SwarmStatus>("/swarm", "status", &qos),
            unresponsive: tap.topic::<UnresponsiveRobots>(gone_ns, gone_base, &latched),
            markers: tap.topic::<MarkerArray>("/swarm", "markers", &qos),
            robots,
            tap: Some(tap.clone()),
        }
    }

    pub(super) fn of(&self, topic: StepTopic) -> Option<TapTopic> {
        match topic {
            StepTopic::Clock => self.clock,
            StepTopic::Tf => self.tf,
            StepTopic::Status => self.status,
            StepTopic::Markers => self.markers,
            StepTopic::Robot(i, t) => self.robots.get(i).and_then(|r| r[t.index()]),
        }
    }

    pub(super) fn record<M: serde::Serialize>(
        &self,
        topic: Option<TapTopic>,
        sim_ns: u64,
        message: &M,
    ) {
        if let Some(tap) = &self.tap {
            tap.record(topic, sim_ns, message);
        }
    }
}

/// Every endpoint of the topic table, and the node they are made on.
pub(super) struct Endpoints {
    pub(super) clock: Publisher<Clock>,
    pub(super) status: Publisher<SwarmStatus>,
    /// Latched: a node that starts late gets the current set.
    pub(super) unresponsive: Publisher<UnresponsiveRobots>,
    pub(super) markers: Publisher<MarkerArray>,
    pub(super) tf: Publisher<TFMessage>,
    /// Written once; latched (transient local), so it must live as long as the node.
    pub(super) tf_static: Publisher<TFMessage>,
    pub(super) robots: Vec<RobotIo>,
    pub(super) tapped: Tapped,
    /// The node, its log and its (read-only) parameters; last, so it goes after its
    /// endpoints.
    pub(super) base: NodeBase,
}

pub(super) fn endpoints(context: &Context, settings: &Settings) -> Result<Endpoints, DdsError> {
    let mut base = NodeBase::start(context, settings)?;
    let node = &mut base.node;
    let qos = writer_qos();
    let cmd_qos = reader_qos(settings.options.best_effort_commands);
    let clock = shared::publisher(node, "/", "clock", &qos)?;
    let status = shared::publisher(node, "/swarm", "status", &qos)?;
    let (gone_ns, gone_base) = epuck_interfaces::naming::UNRESPONSIVE_TOPIC;
    let unresponsive = shared::publisher(node, gone_ns, gone_base, &shared::latched())?;
    let markers = shared::publisher(node, "/swarm", "markers", &qos)?;
    let tf = shared::publisher(node, "/", "tf", &qos)?;
    let tf_static = shared::publisher(node, "/", "tf_static", &shared::latched())?;
    let mut robots = Vec::with_capacity(settings.robots());
    for i in 0..settings.robots() {
        let ns = settings.robot_namespace(i);
        robots.push(RobotIo {
            frames: RobotFrames::new(&ns),
            odom: shared::publisher(node, &ns, "odom", &qos)?,
            intensity: shared::publisher(node, &ns, "intensity", &qos)?,
            ps: (0..PROXIMITY_SENSORS)
                .map(|k| shared::publisher(node, &ns, &format!("ps{k}"), &qos))
                .collect::<Result<_, _>>()?,
            relative_localisation: shared::publisher(node, &ns, "relative_localisation", &qos)?,
            observation: shared::publisher(node, &ns, "observation", &qos)?,
            cmd_vel: shared::subscription(node, &ns, "cmd_vel", &cmd_qos)?,
        });
    }
    shared::announce(node);
    Ok(Endpoints {
        clock,
        status,
        unresponsive,
        markers,
        tf,
        tf_static,
        robots,
        tapped: Tapped::new(settings.tap.as_ref(), settings),
        base,
    })
}

/// Snapshot of who reads and who commands, from the participant's discovery database and
/// ros2-client's matching.
pub(super) fn refresh_links(links: &mut Links, context: &Context, e: &Endpoints) {
    use ros2_client::dds::rustdds::policy::Reliability;
    let dp = context.domain_participant();
    let twist = shared::type_name::<Twist>().dds_msg_type();
    let writers = dp.discovered_writers();
    let readers = dp.discovered_readers();
    links.refresh(
        |i| e.robots[i].cmd_vel.get_publisher_count(&e.base.node) > 0,
        |i, t| e.robots[i].subscription_count(&e.base.node, t),
        e.tf.get_subscription_count(&e.base.node),
        writers
            .iter()
            .map(|w| &w.publication_topic_data)
            // Only writers our reliable reader can match: reliable, of type Twist.
            .filter(|t| {
                matches!(t.reliability, Some(Reliability::Reliable { .. })) && t.type_name == twist
            })
            .map(|t| t.topic_name.as_str()),
        readers
            .iter()
            .map(|r| r.subscription_topic_data.topic_name().as_str()),
    );
}
