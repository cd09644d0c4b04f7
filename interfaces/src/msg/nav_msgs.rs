//! `nav_msgs`: `Odometry`, and its conversion from and to the e-puck's planar pose.

use std::fmt;

use serde::{Deserialize, Serialize};

use super::geometry_msgs::{
    Point, Pose, PoseWithCovariance, Quaternion, Twist, TwistWithCovariance,
};
use super::ros_message_type;
use super::std_msgs::Header;
use crate::robot::{Pose2, VelocityCommand};

/// `nav_msgs/Odometry`: the pose in `header.frame_id` (e.g. `odom`) and the twist in
/// `child_frame_id` (the body, e.g. `epuck_7/base_link`), as the e-puck driver publishes on
/// `odom`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Odometry {
    pub header: Header,
    pub child_frame_id: String,
    pub pose: PoseWithCovariance,
    pub twist: TwistWithCovariance,
}

impl Odometry {
    /// The odometry of a planar robot at `pose` moving with body-frame `velocity`
    /// (`linear.x`, `angular.z`); heading becomes a rotation about z. Covariances are zero
    /// (unknown), as the e-puck driver sends them.
    pub fn from_pose2(
        header: Header,
        child_frame_id: impl Into<String>,
        pose: Pose2,
        velocity: VelocityCommand,
    ) -> Self {
        Self {
            header,
            child_frame_id: child_frame_id.into(),
            pose: PoseWithCovariance {
                pose: Pose {
                    position: Point::new(pose.x_m, pose.y_m, 0.0),
                    orientation: Quaternion::from_yaw(pose.heading_rad),
                },
                ..Default::default()
            },
            twist: TwistWithCovariance {
                twist: Twist::from(velocity),
                ..Default::default()
            },
        }
    }

    /// The planar pose (x, y and the yaw of the orientation); see [`Pose2::try_from`].
    pub fn pose2(&self) -> Result<Pose2, InvalidOdometry> {
        Pose2::try_from(self)
    }

    /// The body-frame velocity (`linear.x`, `angular.z`).
    pub fn velocity(&self) -> VelocityCommand {
        VelocityCommand::from(&self.twist.twist)
    }
}

/// Why an [`Odometry`] has no usable planar pose.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InvalidOdometry {
    /// `pose.pose.position.x` or `.y` is NaN or infinite.
    NonFinitePosition,
    /// The orientation quaternion has a non-finite component or is zero.
    InvalidOrientation,
}

impl fmt::Display for InvalidOdometry {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::NonFinitePosition => "odometry position is not finite",
            Self::InvalidOrientation => "odometry orientation is not a valid quaternion",
        })
    }
}

impl std::error::Error for InvalidOdometry {}

impl TryFrom<&Odometry> for Pose2 {
    type Error = InvalidOdometry;

    /// x, y and the heading (yaw, in (−π, π]) of the odometry pose. Fails instead of
    /// producing NaN, so a node can drop a malformed message rather than feed it to a
    /// controller.
    fn try_from(odom: &Odometry) -> Result<Self, InvalidOdometry> {
        let p = &odom.pose.pose;
        if !p.position.x.is_finite() || !p.position.y.is_finite() {
            return Err(InvalidOdometry::NonFinitePosition);
        }
        let heading_rad = p
            .orientation
            .yaw()
            .ok_or(InvalidOdometry::InvalidOrientation)?;
        Ok(Pose2 {
            x_m: p.position.x,
            y_m: p.position.y,
            heading_rad,
        })
    }
}

ros_message_type!(Odometry => "nav_msgs");

#[cfg(test)]
mod tests {
    use super::*;
    use crate::msg::builtin_interfaces::Time;

    #[test]
    fn pose2_round_trips_through_odometry() {
        let pose = Pose2 {
            x_m: 1.25,
            y_m: -0.5,
            heading_rad: -2.0,
        };
        let vel = VelocityCommand {
            linear_m_s: 0.12,
            angular_rad_s: 0.7,
        };
        let odom = Odometry::from_pose2(
            Header::new(Time::new(3, 4), "odom"),
            "epuck_3/base_link",
            pose,
            vel,
        );
        assert_eq!(odom.header.frame_id, "odom");
        assert_eq!(odom.child_frame_id, "epuck_3/base_link");
        assert_eq!(odom.velocity(), vel);
        let back = odom.pose2().unwrap();
        assert_eq!((back.x_m, back.y_m), (1.25, -0.5));
        assert!((back.heading_rad - -2.0).abs() < 1e-12);
    }

    #[test]
    fn malformed_odometry_is_rejected() {
        let mut odom = Odometry::default();
        assert_eq!(odom.pose2().map(|p| p.heading_rad), Ok(0.0));
        odom.pose.pose.position.y = f64::NAN;
        assert_eq!(odom.pose2(), Err(InvalidOdometry::NonFinitePosition));
        odom.pose.pose.position.y = 0.0;
        odom.pose.pose.orientation.w = 0.0;
        assert_eq!(odom.pose2(), Err(InvalidOdometry::InvalidOrientation));
        odom.pose.pose.orientation.z = f64::NAN;
        assert_eq!(odom.pose2(), Err(InvalidOdometry::InvalidOrientation));
        assert!(!InvalidOdometry::InvalidOrientation.to_string().is_empty());
    }
}
