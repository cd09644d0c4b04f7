//! `std_msgs`: `Header`, `ColorRGBA`.

use serde::{Deserialize, Serialize};

use super::builtin_interfaces::Time;
use super::ros_message_type;

/// `std_msgs/Header`: when and in which frame a stamped message's data was taken.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Header {
    /// Time of the data (sim time when `use_sim_time`).
    pub stamp: Time,
    /// Coordinate frame of the data, e.g. `epuck_7/base_link` or `odom`.
    pub frame_id: String,
}

impl Header {
    pub fn new(stamp: Time, frame_id: impl Into<String>) -> Self {
        Self {
            stamp,
            frame_id: frame_id.into(),
        }
    }
}

/// `std_msgs/ColorRGBA`: a colour, each component in `[0, 1]`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct ColorRGBA {
    pub r: f32,
    pub g: f32,
    pub b: f32,
    /// Opacity: 0 transparent (RViz does not draw it), 1 opaque.
    pub a: f32,
}

impl ColorRGBA {
    pub const fn new(r: f32, g: f32, b: f32, a: f32) -> Self {
        Self { r, g, b, a }
    }
}

ros_message_type!(Header => "std_msgs", ColorRGBA => "std_msgs");
