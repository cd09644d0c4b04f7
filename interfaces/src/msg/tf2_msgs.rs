//! `tf2_msgs`: `TFMessage`, what `/tf` and `/tf_static` carry.

use serde::{Deserialize, Serialize};

use super::geometry_msgs::TransformStamped;
use super::ros_message_type;

/// `tf2_msgs/TFMessage`: a batch of transforms. On `/tf` (volatile) the moving frames, on
/// `/tf_static` (transient local, one message holding every static transform) the fixed
/// ones, as `tf2_ros` broadcasters publish them.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct TFMessage {
    pub transforms: Vec<TransformStamped>,
}

ros_message_type!(TFMessage => "tf2_msgs");
