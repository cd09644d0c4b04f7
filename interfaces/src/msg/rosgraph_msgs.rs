//! `rosgraph_msgs`: `Clock`, the message of the `/clock` topic.

use serde::{Deserialize, Serialize};

use super::builtin_interfaces::Time;
use super::ros_message_type;

/// `rosgraph_msgs/Clock`: the simulation time, published on `/clock` by the simulator and
/// followed by every node with `use_sim_time`. Same bytes as a bare `builtin_interfaces/Time`,
/// but DDS matches by type name, so `/clock` must be published as this type for rclpy (Fast
/// DDS) subscribers to match.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Clock {
    pub clock: Time,
}

impl Clock {
    pub fn from_secs_f64(secs: f64) -> Self {
        Self {
            clock: Time::from_secs_f64(secs),
        }
    }
}

ros_message_type!(Clock => "rosgraph_msgs");
