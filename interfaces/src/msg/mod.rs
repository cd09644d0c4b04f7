//! ROS 2 message types as plain serde structs, usable directly as ros2-client 0.12 topic
//! messages (`Node::create_publisher::<T>` needs only `Serialize`, `create_subscription::<T>`
//! only `DeserializeOwned`; ros2-client's `Message` marker trait is needed for services and
//! actions only, so this crate does not depend on ros2-client).
//!
//! # Wire format
//!
//! rustdds writes a topic sample as the 4-byte encapsulation header `00 01 00 00` (CDR,
//! little-endian) followed by the serde value in CDR (crate `cdr-encoding`): fields in
//! declaration order, each primitive aligned to its size from the start of the body, strings
//! as a `u32` length including the NUL plus the bytes and the NUL, sequences (`Vec`) as a
//! `u32` count plus the elements, fixed arrays (`[T; N]`) as just the elements. So every
//! struct here declares its fields in exactly the `.msg` order with the `.msg` primitive
//! types: `float64` = `f64`, `float32` = `f32`, `uint8` = `u8`, `uint32` = `u32`,
//! `int32` = `i32`, `uint64` = `u64`, `bool` = `bool`, `string` = `String`, `T[]` =
//! `Vec<T>`, `T[N]` = `[T; N]` (over 32 elements with `serde_big_array::BigArray`).
//! The tests compare the bytes with rclpy's for every type (`tests/tests/ros_serialisation.rs`)
//! and the fields with `interfaces/msg/*.msg` (`interfaces/tests/msg_files.rs`).
//!
//! # Type names
//!
//! Every message type has two inherent constants, `PACKAGE` and `NAME`, also available
//! through the trait [`RosMessageType`] for generic code, so node code builds the DDS type
//! name as
//!
//! ```text
//! use epuck_interfaces::msg::geometry_msgs::Twist;
//! let type_name = ros2_client::MessageTypeName::new(Twist::PACKAGE, Twist::NAME);
//! // or generically: MessageTypeName::new(M::PACKAGE, M::NAME) with M: RosMessageType
//! ```
//!
//! which ros2-client turns into the DDS type `geometry_msgs::msg::dds_::Twist_`.
//! [`TYPE_NAMES`] lists every type of this module as `(package, name)`.
//!
//! # Layout
//!
//! The Rust struct names are the ROS names; modules are the ROS packages: [`builtin_interfaces`],
//! [`std_msgs`], [`rosgraph_msgs`], [`geometry_msgs`], [`nav_msgs`], [`sensor_msgs`],
//! [`tf2_msgs`], [`visualization_msgs`] (standard, ROS 2 Jazzy definitions) and [`epuck`] (ours, ROS
//! package `epuck_interfaces`, defined in `interfaces/msg/*.msg`). [`layout`] describes any of
//! them as ROS field names and types (used by the tests; usable for run-time checks).

pub mod builtin_interfaces;
pub mod definition;
pub mod epuck;
pub mod geometry_msgs;
pub mod layout;
pub mod nav_msgs;
pub mod rosgraph_msgs;
pub mod sensor_msgs;
pub mod std_msgs;
pub mod tf2_msgs;
pub mod visualization_msgs;

/// The ROS package and type name of a message type, for ros2-client's
/// `MessageTypeName::new(PACKAGE, NAME)`. Every type also has the same two constants as
/// inherent constants (`Twist::PACKAGE`), so no import is needed for the common case.
pub trait RosMessageType {
    /// ROS package, e.g. `"geometry_msgs"`.
    const PACKAGE: &'static str;
    /// Type name inside the package's `msg` namespace, e.g. `"Twist"`.
    const NAME: &'static str;
}

/// Gives a message type its `PACKAGE` / `NAME` inherent constants and its
/// [`RosMessageType`] implementation.
macro_rules! ros_message_type {
    ($($ty:ident => $package:literal),* $(,)?) => {
        $(
            impl $ty {
                /// ROS package of this message type.
                pub const PACKAGE: &'static str = $package;
                /// ROS type name of this message type.
                pub const NAME: &'static str = stringify!($ty);
            }
            impl $crate::msg::RosMessageType for $ty {
                const PACKAGE: &'static str = $package;
                const NAME: &'static str = stringify!($ty);
            }
        )*
    };
}
pub(crate) use ros_message_type;

/// Every message type of this module as `(package, type name)`, e.g.
/// `("geometry_msgs", "Twist")`. Type names are unique across the table, so a name alone
/// identifies a type (what [`layout`] relies on).
pub const TYPE_NAMES: &[(&str, &str)] = {
    use builtin_interfaces::{Duration, Time};
    use epuck::{
        NeighbourReading, Observation, ParticleState, RelativeLocalisation, SearchActivity,
        SearchParameters, SwarmStatus, UnresponsiveRobots,
    };
    use geometry_msgs::{
        Point, Pose, PoseWithCovariance, Quaternion, Transform, TransformStamped, Twist,
        TwistWithCovariance, Vector3,
    };
    use nav_msgs::Odometry;
    use rosgraph_msgs::Clock;
    use sensor_msgs::{CompressedImage, Illuminance, LaserScan, Range};
    use std_msgs::{ColorRGBA, Header};
    use tf2_msgs::TFMessage;
    use visualization_msgs::{Marker, MarkerArray, MeshFile, UVCoordinate};
    macro_rules! names {
        ($($ty:ident),* $(,)?) => { &[$(($ty::PACKAGE, $ty::NAME)),*] };
    }
    names![
        Time,
        Duration,
        Header,
        ColorRGBA,
        Clock,
        Vector3,
        Twist,
        Point,
        Quaternion,
        Pose,
        PoseWithCovariance,
        TwistWithCovariance,
        Transform,
        TransformStamped,
        TFMessage,
        Odometry,
        Range,
        Illuminance,
        LaserScan,
        CompressedImage,
        UVCoordinate,
        MeshFile,
        Marker,
        MarkerArray,
        ParticleState,
        NeighbourReading,
        Observation,
        RelativeLocalisation,
        SearchParameters,
        SearchActivity,
        SwarmStatus,
        UnresponsiveRobots,
    ]
};

/// The `(package, name)` of the type called `name` in [`TYPE_NAMES`], if any.
pub fn find_type(name: &str) -> Option<(&'static str, &'static str)> {
    TYPE_NAMES.iter().copied().find(|(_, n)| *n == name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn type_names_are_unique_and_consistent() {
        for (i, (pkg, name)) in TYPE_NAMES.iter().enumerate() {
            assert!(!pkg.is_empty() && !name.is_empty());
            assert!(
                TYPE_NAMES[i + 1..].iter().all(|(_, n)| n != name),
                "duplicate type name {name}"
            );
        }
        assert_eq!(geometry_msgs::Twist::PACKAGE, "geometry_msgs");
        assert_eq!(geometry_msgs::Twist::NAME, "Twist");
        assert_eq!(
            <epuck::ParticleState as RosMessageType>::PACKAGE,
            "epuck_interfaces"
        );
        assert_eq!(find_type("Odometry"), Some(("nav_msgs", "Odometry")));
        assert_eq!(find_type("Nope"), None);
    }
}
