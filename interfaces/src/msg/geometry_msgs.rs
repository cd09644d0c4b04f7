//! `geometry_msgs`: `Vector3`, `Twist`, `Point`, `Quaternion`, `Pose`, `PoseWithCovariance`,
//! `TwistWithCovariance`, `Transform`, `TransformStamped`, and their conversions to the
//! e-puck control interface.

use serde::{Deserialize, Serialize};
use serde_big_array::BigArray;

use super::ros_message_type;
use super::std_msgs::Header;
use crate::robot::{VelocityCommand, wrap_angle};

/// `geometry_msgs/Vector3`: a free vector.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Vector3 {
    pub x: f64,
    pub y: f64,
    pub z: f64,
}

impl Vector3 {
    pub const fn new(x: f64, y: f64, z: f64) -> Self {
        Self { x, y, z }
    }
}

/// `geometry_msgs/Twist`: linear (m/s) and angular (rad/s) velocity, in the body frame for
/// `cmd_vel`. A differential-drive robot such as the e-puck uses `linear.x` (forward) and
/// `angular.z` (counter-clockwise) only; the cyberbotics e-puck driver reads just these two.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Twist {
    pub linear: Vector3,
    pub angular: Vector3,
}

impl From<VelocityCommand> for Twist {
    fn from(cmd: VelocityCommand) -> Self {
        Self {
            linear: Vector3::new(cmd.linear_m_s, 0.0, 0.0),
            angular: Vector3::new(0.0, 0.0, cmd.angular_rad_s),
        }
    }
}

impl From<&Twist> for VelocityCommand {
    /// `linear.x` and `angular.z`; the other components cannot be driven and are ignored.
    /// Non-finite values are passed on: `EpuckGeometry::wheel_speeds` stops the robot on them.
    fn from(t: &Twist) -> Self {
        Self {
            linear_m_s: t.linear.x,
            angular_rad_s: t.angular.z,
        }
    }
}

impl From<Twist> for VelocityCommand {
    fn from(t: Twist) -> Self {
        Self::from(&t)
    }
}

/// `geometry_msgs/Point`: a position.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Point {
    pub x: f64,
    pub y: f64,
    pub z: f64,
}

impl Point {
    pub const fn new(x: f64, y: f64, z: f64) -> Self {
        Self { x, y, z }
    }
}

/// `geometry_msgs/Quaternion`: an orientation. The default is the identity (`w = 1`), as in
/// the `.msg` definition (`float64 w 1`) and rclpy.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Quaternion {
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub w: f64,
}

impl Default for Quaternion {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl Quaternion {
    pub const IDENTITY: Self = Self {
        x: 0.0,
        y: 0.0,
        z: 0.0,
        w: 1.0,
    };

    /// The rotation by `yaw_rad` about +z (counter-clockwise seen from above). A non-finite
    /// yaw gives non-finite components, which [`Self::yaw`] rejects.
    pub fn from_yaw(yaw_rad: f64) -> Self {
        let (s, c) = (0.5 * yaw_rad).sin_cos();
        Self {
            x: 0.0,
            y: 0.0,
            z: s,
            w: c,
        }
    }

    /// The heading of this orientation about +z, in (−π, π]: the z-y-x Euler yaw, so a
    /// robot tilted a little still gets its heading. Need not be normalised. `None` if a
    /// component is not finite or the quaternion is (nearly) zero, so a malformed message
    /// never turns into a NaN heading.
    pub fn yaw(&self) -> Option<f64> {
        let Self { x, y, z, w } = *self;
        let norm2 = x * x + y * y + z * z + w * w;
        if !norm2.is_finite() || norm2 < 1e-12 {
            return None;
        }
        // atan2(2(wz + xy), 1 − 2(y² + z²)) for a unit quaternion; scaled by the norm² it
        // holds for any non-zero quaternion.
        let yaw = (2.0 * (w * z + x * y)).atan2(norm2 - 2.0 * (y * y + z * z));
        yaw.is_finite().then(|| wrap_angle(yaw))
    }
}

/// `geometry_msgs/Pose`: position and orientation.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Pose {
    pub position: Point,
    pub orientation: Quaternion,
}

/// `geometry_msgs/PoseWithCovariance`: a pose with its 6×6 row-major covariance over
/// (x, y, z, rotation about x, about y, about z).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PoseWithCovariance {
    pub pose: Pose,
    #[serde(with = "BigArray")]
    pub covariance: [f64; 36],
}

impl Default for PoseWithCovariance {
    fn default() -> Self {
        Self {
            pose: Pose::default(),
            covariance: [0.0; 36],
        }
    }
}

/// `geometry_msgs/TwistWithCovariance`: a twist with its 6×6 row-major covariance.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TwistWithCovariance {
    pub twist: Twist,
    #[serde(with = "BigArray")]
    pub covariance: [f64; 36],
}

impl Default for TwistWithCovariance {
    fn default() -> Self {
        Self {
            twist: Twist::default(),
            covariance: [0.0; 36],
        }
    }
}

/// `geometry_msgs/Transform`: the pose of a child frame in its parent frame.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Transform {
    pub translation: Vector3,
    pub rotation: Quaternion,
}

impl Transform {
    /// A planar transform: `(x_m, y_m)` and a rotation of `yaw_rad` about +z.
    pub fn planar(x_m: f64, y_m: f64, yaw_rad: f64) -> Self {
        Self {
            translation: Vector3::new(x_m, y_m, 0.0),
            rotation: Quaternion::from_yaw(yaw_rad),
        }
    }
}

/// `geometry_msgs/TransformStamped`: `transform` is the pose of `child_frame_id` in
/// `header.frame_id` at `header.stamp` (what `/tf` and `/tf_static` carry).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct TransformStamped {
    pub header: Header,
    pub child_frame_id: String,
    pub transform: Transform,
}

ros_message_type!(
    Transform => "geometry_msgs",
    TransformStamped => "geometry_msgs",
);

ros_message_type!(
    Vector3 => "geometry_msgs",
    Twist => "geometry_msgs",
    Point => "geometry_msgs",
    Quaternion => "geometry_msgs",
    Pose => "geometry_msgs",
    PoseWithCovariance => "geometry_msgs",
    TwistWithCovariance => "geometry_msgs",
);

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn twist_carries_linear_x_and_angular_z() {
        let cmd = VelocityCommand {
            linear_m_s: 0.1,
            angular_rad_s: -2.5,
        };
        let t = Twist::from(cmd);
        assert_eq!((t.linear.x, t.linear.y, t.linear.z), (0.1, 0.0, 0.0));
        assert_eq!((t.angular.x, t.angular.y, t.angular.z), (0.0, 0.0, -2.5));
        assert_eq!(VelocityCommand::from(&t), cmd);
        let mut other = t;
        other.linear.y = 9.0;
        other.angular.x = 9.0;
        assert_eq!(VelocityCommand::from(other), cmd);
    }

    #[test]
    fn yaw_round_trips_through_quaternion() {
        for k in -12..=12 {
            let yaw = wrap_angle(k as f64 * 0.29);
            let q = Quaternion::from_yaw(yaw);
            assert!((q.yaw().unwrap() - yaw).abs() < 1e-12, "{yaw}");
            let scaled = Quaternion {
                z: 3.0 * q.z,
                w: 3.0 * q.w,
                ..q
            };
            assert!((scaled.yaw().unwrap() - yaw).abs() < 1e-12);
        }
        let half_turn = Quaternion::from_yaw(PI).yaw().unwrap();
        assert!((half_turn - PI).abs() < 1e-12 && half_turn <= PI);
        assert_eq!(Quaternion::default().yaw(), Some(0.0));
    }

    #[test]
    fn yaw_rejects_malformed_quaternions() {
        let nan = Quaternion {
            x: f64::NAN,
            ..Quaternion::IDENTITY
        };
        assert_eq!(nan.yaw(), None);
        let inf = Quaternion {
            w: f64::INFINITY,
            ..Quaternion::IDENTITY
        };
        assert_eq!(inf.yaw(), None);
        let zero = Quaternion {
            w: 0.0,
            ..Quaternion::IDENTITY
        };
        assert_eq!(zero.yaw(), None);
        assert_eq!(Quaternion::from_yaw(f64::NAN).yaw(), None);
        let huge = Quaternion {
            w: 1e200,
            ..Quaternion::IDENTITY
        };
        assert_eq!(huge.yaw(), None);
    }
}
