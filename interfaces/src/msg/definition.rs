//! The `.msg` definitions of every message type our nodes publish, embedded, so that a file
//! we write describes its own types: a rosbag2 bag in MCAP storage stores one `ros2msg`
//! schema per type (the type's `.msg` text, then every type it uses, each after a line of
//! 80 `=` and a line `MSG: pkg/Type`), and a reader without our packages installed
//! (`rosbags`, Foxglove, `ros2 bag` on another machine) decodes `epuck_interfaces`
//! messages from it.
//!
//! The texts are the files themselves: ours are `interfaces/msg/*.msg` (the ROS interface
//! package), the standard ones are copies of ROS 2 Jazzy's, byte for byte
//! (`interfaces/definitions/<package>/<Type>.msg`, taken from the Jazzy wheels' `share/`;
//! a test compares them with the installed ones when a ROS 2 environment is at hand). Each
//! definition also carries the type's RIHS01 hash as rosidl computes it (Jazzy's rosbag2
//! stores it in `metadata.yaml`; `rosbags` checks a stored hash against the definition),
//! copied from rosidl's `<Type>.json` and checked by the same test.

use std::fmt;

/// One message type's `.msg` text and type hash.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Definition {
    /// ROS package, e.g. `nav_msgs`.
    pub package: &'static str,
    /// Type name in the package's `msg` namespace, e.g. `Odometry`.
    pub name: &'static str,
    /// The `.msg` file's text, comments included.
    pub text: &'static str,
    /// `RIHS01_<sha256>`, rosidl's hash of the type description.
    pub type_hash: &'static str,
}

impl Definition {
    /// `pkg/msg/Type`, the form rosbag2 and rclpy name a type by.
    pub fn ros_type(&self) -> String {
        format!("{}/msg/{}", self.package, self.name)
    }
}

macro_rules! definitions {
    ($($package:literal / $name:literal from $path:literal, $hash:literal;)*) => {
        /// Every embedded definition.
        pub const DEFINITIONS: &[Definition] = &[$(Definition {
            package: $package,
            name: $name,
            text: include_str!($path),
            type_hash: $hash,
        }),*];
    };
}

definitions! {
    "builtin_interfaces" / "Time" from "../../definitions/builtin_interfaces/Time.msg",
        "RIHS01_b106235e25a4c5ed35098aa0a61a3ee9c9b18d197f398b0e4206cea9acf9c197";
    "builtin_interfaces" / "Duration" from "../../definitions/builtin_interfaces/Duration.msg",
        "RIHS01_e8d009f659816f758b75334ee1a9ca5b5c0b859843261f14c7f937349599d93b";
    "std_msgs" / "Header" from "../../definitions/std_msgs/Header.msg",
        "RIHS01_f49fb3ae2cf070f793645ff749683ac6b06203e41c891e17701b1cb597ce6a01";
    "std_msgs" / "ColorRGBA" from "../../definitions/std_msgs/ColorRGBA.msg",
        "RIHS01_77a7a5b9ae477306097665106e0413ba74440245b1f3d0c6d6405fe5c7813fe8";
    "rosgraph_msgs" / "Clock" from "../../definitions/rosgraph_msgs/Clock.msg",
        "RIHS01_692f7a66e93a3c83e71765d033b60349ba68023a8c689a79e48078bcb5c58564";
    "geometry_msgs" / "Vector3" from "../../definitions/geometry_msgs/Vector3.msg",
        "RIHS01_cc12fe83e4c02719f1ce8070bfd14aecd40f75a96696a67a2a1f37f7dbb0765d";
    "geometry_msgs" / "Twist" from "../../definitions/geometry_msgs/Twist.msg",
        "RIHS01_9c45bf16fe0983d80e3cfe750d6835843d265a9a6c46bd2e609fcddde6fb8d2a";
    "geometry_msgs" / "Point" from "../../definitions/geometry_msgs/Point.msg",
        "RIHS01_6963084842a9b04494d6b2941d11444708d892da2f4b09843b9c43f42a7f6881";
    "geometry_msgs" / "Quaternion" from "../../definitions/geometry_msgs/Quaternion.msg",
        "RIHS01_8a765f66778c8ff7c8ab94afcc590a2ed5325a1d9a076ffff38fbce36f458684";
    "geometry_msgs" / "Pose" from "../../definitions/geometry_msgs/Pose.msg",
        "RIHS01_d501954e9476cea2996984e812054b68026ae0bfae789d9a10b23daf35cc90fa";
    "geometry_msgs" / "PoseWithCovariance"
        from "../../definitions/geometry_msgs/PoseWithCovariance.msg",
        "RIHS01_9a7c0fd234b7f45c6098745ecccd773ca1085670e64107135397aee31c02e1bb";
    "geometry_msgs" / "TwistWithCovariance"
        from "../../definitions/geometry_msgs/TwistWithCovariance.msg",
        "RIHS01_49f574f033f095d8b6cd1beaca5ca7925e296e84af1716d16c89d38b059c8c18";
    "geometry_msgs" / "Transform" from "../../definitions/geometry_msgs/Transform.msg",
        "RIHS01_beb83fbe698636351461f6f35d1abb20010c43d55374d81bd041f1ba2581fddc";
    "geometry_msgs" / "TransformStamped"
        from "../../definitions/geometry_msgs/TransformStamped.msg",
        "RIHS01_0a241f87d04668d94099cbb5ba11691d5ad32c2f29682e4eb5653424bd275206";
    "tf2_msgs" / "TFMessage" from "../../definitions/tf2_msgs/TFMessage.msg",
        "RIHS01_e369d0f05a23ae52508854b66f6aa0437f3449d652e8cbf22d5abe85d020f087";
    "nav_msgs" / "Odometry" from "../../definitions/nav_msgs/Odometry.msg",
        "RIHS01_3cc97dc7fb7502f8714462c526d369e35b603cfc34d946e3f2eda2766dfec6e0";
    "sensor_msgs" / "Range" from "../../definitions/sensor_msgs/Range.msg",
        "RIHS01_b42b62562e93cbfe9d42b82fe5994dfa3d63d7d5c90a317981703f7388adff3a";
    "sensor_msgs" / "Illuminance" from "../../definitions/sensor_msgs/Illuminance.msg",
        "RIHS01_b954b25f452fcf81a91c9c2a7e3b3fd85c4c873d452aecb3cfd8fd1da732a22d";
    "sensor_msgs" / "LaserScan" from "../../definitions/sensor_msgs/LaserScan.msg",
        "RIHS01_64c191398013af96509d518dac71d5164f9382553fce5c1f8cca5be7924bd828";
    "sensor_msgs" / "CompressedImage" from "../../definitions/sensor_msgs/CompressedImage.msg",
        "RIHS01_15640771531571185e2efc8a100baf923961a4d15d5569652e6cb6691e8e371a";
    "visualization_msgs" / "UVCoordinate"
        from "../../definitions/visualization_msgs/UVCoordinate.msg",
        "RIHS01_f27f7ed21fe360c6066944f856b801a0c0d1e94e815b6886444b42d90b196a26";
    "visualization_msgs" / "MeshFile" from "../../definitions/visualization_msgs/MeshFile.msg",
        "RIHS01_7710ece15a148fb7c9b546364cfb215bb06098087bd6394fe5b73a493508f8c4";
    "visualization_msgs" / "Marker" from "../../definitions/visualization_msgs/Marker.msg",
        "RIHS01_45b13ccf791f225962bf74e746f9644518855d783a6f42ba0cc14fde2b4f3ce0";
    "visualization_msgs" / "MarkerArray"
        from "../../definitions/visualization_msgs/MarkerArray.msg",
        "RIHS01_86cb8800b6fb05b5eff1abd7a56f62a5641d3ae9a1c29e78e67e704f1d067dcf";
    "rcl_interfaces" / "Log" from "../../definitions/rcl_interfaces/Log.msg",
        "RIHS01_e28ce254ca8abc06abf92773b74602cdbf116ed34fbaf294fb9f81da9f318eac";
    "rcl_interfaces" / "ParameterEvent"
        from "../../definitions/rcl_interfaces/ParameterEvent.msg",
        "RIHS01_043e627780fcad87a22d225bc2a037361dba713fca6a6b9f4b869a5aa0393204";
    "rcl_interfaces" / "Parameter" from "../../definitions/rcl_interfaces/Parameter.msg",
        "RIHS01_ddfe6442cffc462317adb5c92536a7b6dd55858c5c3e1e328165a6b73c2831af";
    "rcl_interfaces" / "ParameterValue"
        from "../../definitions/rcl_interfaces/ParameterValue.msg",
        "RIHS01_115fc089a387e23c7ecd3525c9189c379109119d6ab82e8dfbde0fdf6a7f9b68";
    "epuck_interfaces" / "NeighbourReading" from "../../msg/NeighbourReading.msg",
        "RIHS01_e0e61afae76b7c18940e073ff407d11f16a949f5e26f6d5c1c762b9b1db76f1b";
    "epuck_interfaces" / "Observation" from "../../msg/Observation.msg",
        "RIHS01_0059852fa1fbe3c6fd7b5805987fb1a9763511290703238cca69498eff570c64";
    "epuck_interfaces" / "ParticleState" from "../../msg/ParticleState.msg",
        "RIHS01_9fb03c8c3a2b6e1401a9f1953babbb08577f46a82bbc329b10c646b42711a3af";
    "epuck_interfaces" / "RelativeLocalisation" from "../../msg/RelativeLocalisation.msg",
        "RIHS01_defe076a1e3800de3676cea3fde3b0e946875a4b2eb183a9c1328fb247903e56";
    "epuck_interfaces" / "SearchActivity" from "../../msg/SearchActivity.msg",
        "RIHS01_2e67ce2e8771ad30cf9b0bcee47cd7773586d78c8e5e1b0c7cf1e1a8396e6356";
    "epuck_interfaces" / "SearchParameters" from "../../msg/SearchParameters.msg",
        "RIHS01_7ac592fcc9f9ae5436d89f330bb575ec740802d95e3ed3f4a4454cfd2bbc2aee";
    "epuck_interfaces" / "SwarmStatus" from "../../msg/SwarmStatus.msg",
        "RIHS01_ca491e0662008b7b5a41498c3864ab13a356f25932ea3263d9a97a3c4ede46a4";
    "epuck_interfaces" / "UnresponsiveRobots" from "../../msg/UnresponsiveRobots.msg",
        "RIHS01_354a4798eca192e3d5362bad5fc4f944e03604bd1faa661eb2f9e21f96338eb9";
}

/// Why no schema could be made.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DefinitionError(String);

impl fmt::Display for DefinitionError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for DefinitionError {}

/// The definition of `package/name`, if embedded.
pub fn find(package: &str, name: &str) -> Option<&'static Definition> {
    DEFINITIONS
        .iter()
        .find(|d| d.package == package && d.name == name)
}

/// The definition of a type named as rosbag2 and DDS discovery name it, `pkg/msg/Type` (or
/// `pkg/Type`).
pub fn find_ros_type(ros_type: &str) -> Option<&'static Definition> {
    let (package, rest) = ros_type.split_once('/')?;
    let name = rest.strip_prefix("msg/").unwrap_or(rest);
    find(package, name)
}

const PRIMITIVES: &[&str] = &[
    "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16", "int32",
    "uint32", "int64", "uint64", "string", "wstring",
];

/// The message types a `.msg` text's fields use, as `(package, name)` in order of first
/// use. Constants and primitive fields are skipped; an unqualified type is of `package`.
pub fn field_types<'a>(package: &'a str, text: &'a str) -> Vec<(&'a str, &'a str)> {
    let mut used = Vec::new();
    for line in text.lines() {
        let line = line.split('#').next().unwrap_or("").trim();
        let Some(ty) = line.split_whitespace().next() else {
            continue;
        };
        // A constant (`uint8 ARROW=0`) has its `=` in the second word; its type is primitive.
        let base = ty.split('[').next().unwrap_or(ty);
        let base = base.split("<=").next().unwrap_or(base);
        if PRIMITIVES.contains(&base) {
            continue;
        }
        let (pkg, name) = base.split_once('/').unwrap_or((package, base));
        let name = name.strip_prefix("msg/").unwrap_or(name);
        if !used.contains(&(pkg, name)) {
            used.push((pkg, name));
        }
    }
    used
}

/// The line that opens a dependency's text in a `ros2msg` schema.
const DELIMITER: &str =
    "================================================================================";

/// The `ros2msg` schema of `package/name` as rosbag2 stores it in MCAP: the type's text,
/// then each type it uses (depth first, each once), after the delimiter and `MSG: pkg/Type`.
/// Fails if the type or a type it uses is not embedded.
pub fn ros2msg_schema(package: &str, name: &str) -> Result<String, DefinitionError> {
    let root = find(package, name)
        .ok_or_else(|| DefinitionError(format!("no definition of {package}/msg/{name}")))?;
    let mut out = root.text.trim_end().to_string();
    let mut seen = vec![(root.package, root.name)];
    append_dependencies(root, &mut seen, &mut out)?;
    out.push('\n');
    Ok(out)
}

fn append_dependencies(
    def: &Definition,
    seen: &mut Vec<(&'static str, &'static str)>,
    out: &mut String,
) -> Result<(), DefinitionError> {
    for (pkg, name) in field_types(def.package, def.text) {
        if seen.iter().any(|&(p, n)| p == pkg && n == name) {
            continue;
        }
        let dep = find(pkg, name).ok_or_else(|| {
            DefinitionError(format!(
                "{}/msg/{} uses {pkg}/msg/{name}, which has no definition",
                def.package, def.name
            ))
        })?;
        seen.push((dep.package, dep.name));
        out.push('\n');
        out.push_str(DELIMITER);
        out.push_str("\nMSG: ");
        out.push_str(dep.package);
        out.push('/');
        out.push_str(dep.name);
        out.push('\n');
        out.push_str(dep.text.trim_end());
        append_dependencies(dep, seen, out)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_type_of_ours_and_every_type_they_use_has_a_schema() {
        for (package, name) in super::super::TYPE_NAMES {
            let schema = ros2msg_schema(package, name).unwrap();
            assert!(!schema.is_empty());
        }
        for d in DEFINITIONS {
            ros2msg_schema(d.package, d.name).unwrap();
            assert!(d.type_hash.starts_with("RIHS01_") && d.type_hash.len() == 7 + 64);
            assert!(
                DEFINITIONS[..]
                    .iter()
                    .filter(|e| e.package == d.package && e.name == d.name)
                    .count()
                    == 1
            );
        }
    }

    #[test]
    fn a_schema_holds_each_dependency_once_depth_first() {
        let s = ros2msg_schema("nav_msgs", "Odometry").unwrap();
        let deps: Vec<&str> = s.lines().filter_map(|l| l.strip_prefix("MSG: ")).collect();
        assert_eq!(
            deps,
            [
                "std_msgs/Header",
                "builtin_interfaces/Time",
                "geometry_msgs/PoseWithCovariance",
                "geometry_msgs/Pose",
                "geometry_msgs/Point",
                "geometry_msgs/Quaternion",
                "geometry_msgs/TwistWithCovariance",
                "geometry_msgs/Twist",
                "geometry_msgs/Vector3",
            ]
        );
        assert_eq!(s.matches(DELIMITER).count(), deps.len());
        // Our own package's unqualified field type (`NeighbourReading[] neighbours`).
        let o = ros2msg_schema("epuck_interfaces", "Observation").unwrap();
        assert!(o.contains("\nMSG: epuck_interfaces/NeighbourReading\n"));
        assert!(o.contains("\nMSG: std_msgs/Header\n"));
    }

    #[test]
    fn lookups_and_refusals() {
        assert_eq!(
            find_ros_type("geometry_msgs/msg/Twist").map(|d| d.name),
            Some("Twist")
        );
        assert_eq!(
            find_ros_type("geometry_msgs/Twist").map(|d| d.name),
            Some("Twist")
        );
        assert!(find_ros_type("nope").is_none());
        let err = ros2msg_schema("std_msgs", "String").unwrap_err();
        assert!(err.to_string().contains("std_msgs/msg/String"), "{err}");
        assert_eq!(
            field_types(
                "visualization_msgs",
                "uint8 ARROW=0\nint32 id # x\nMeshFile mesh_file\n"
            ),
            [("visualization_msgs", "MeshFile")]
        );
    }
}
