//! `sensor_msgs`: `Range` (the e-puck driver's `ps0`..`ps7` IR sensors), `Illuminance`
//! (`ls0`..`ls7`; our perceived emission intensity), `LaserScan` (the driver's `scan`) and
//! `CompressedImage` (part of `visualization_msgs/Marker`). ROS 2 Jazzy definitions.

use serde::{Deserialize, Serialize};

use super::ros_message_type;
use super::std_msgs::Header;

/// `sensor_msgs/Range`: one distance reading of a single-beam ranger.
///
/// Jazzy's definition ends with `float32 variance` (older distributions lack it; the bytes
/// differ, so this type is Jazzy's).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Range {
    /// `stamp` is the time of the reading, `frame_id` the sensor's frame (e.g. `epuck_7/ps0`).
    pub header: Header,
    /// [`Range::ULTRASOUND`] or [`Range::INFRARED`] (the e-puck's proximity sensors are IR).
    pub radiation_type: u8,
    /// Size of the arc the reading is valid for, in radians.
    pub field_of_view: f32,
    /// Minimum range value, in metres.
    pub min_range: f32,
    /// Maximum range value, in metres.
    pub max_range: f32,
    /// The range, in metres (values outside `[min_range, max_range]` are to be discarded).
    pub range: f32,
    /// Variance of the reading, 0 = unknown.
    pub variance: f32,
}

impl Range {
    /// `radiation_type` of an ultrasonic ranger.
    pub const ULTRASOUND: u8 = 0;
    /// `radiation_type` of an infrared ranger.
    pub const INFRARED: u8 = 1;
}

/// `sensor_msgs/Illuminance`: a light (emission intensity) measurement.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Illuminance {
    /// `stamp` is the time of the measurement.
    pub header: Header,
    /// The measurement (lux for a light sensor; the paper's perceived intensity for ours).
    pub illuminance: f64,
    /// Variance, 0 = unknown.
    pub variance: f64,
}

/// `sensor_msgs/LaserScan`: one planar scan of ranges.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct LaserScan {
    /// `stamp` is the acquisition time of the first ray.
    pub header: Header,
    /// Start angle of the scan, radians.
    pub angle_min: f32,
    /// End angle of the scan, radians.
    pub angle_max: f32,
    /// Angle between two measurements, radians.
    pub angle_increment: f32,
    /// Time between two measurements, seconds.
    pub time_increment: f32,
    /// Time between two scans, seconds.
    pub scan_time: f32,
    /// Minimum range value, metres.
    pub range_min: f32,
    /// Maximum range value, metres.
    pub range_max: f32,
    /// Range data, metres (values outside `[range_min, range_max]` are to be discarded).
    pub ranges: Vec<f32>,
    /// Intensity data, device-specific units (may be empty).
    pub intensities: Vec<f32>,
}

/// `sensor_msgs/CompressedImage`: an image in a compressed format (`jpeg`, `png`, ...).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct CompressedImage {
    pub header: Header,
    /// The format, e.g. `"png"`.
    pub format: String,
    /// The compressed image.
    pub data: Vec<u8>,
}

ros_message_type!(
    Range => "sensor_msgs",
    Illuminance => "sensor_msgs",
    LaserScan => "sensor_msgs",
    CompressedImage => "sensor_msgs",
);
