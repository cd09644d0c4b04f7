//! Our serde message types put exactly rclpy's bytes on the wire, for every message type of
//! `epuck_interfaces::msg` (the standard ones and ours).
//!
//! For each type: a sample with distinctive non-default values in every field is encoded
//! the way ros2-client publishes it (rustdds's `CDRSerializerAdapter`, little-endian CDR,
//! behind the 4-byte encapsulation header `00 01 00 00` of `SerializedPayload`), sent as JSON
//! to `tests/python/serialisation.py`, which fills the same rclpy message and returns
//! `rclpy.serialization.serialize_message` of it (and of a default-constructed message). The
//! test asserts equal bytes (same length, every data byte equal; see [`data_mask`] for the
//! alignment padding, which Fast CDR leaves uninitialised and readers ignore), decodes rclpy's
//! bytes with rustdds's
//! `CDRDeserializerAdapter` (what a ros2-client subscription does) back to the same value,
//! and checks the field names and types against rclpy's `get_fields_and_field_types()`
//! (bytes alone would not catch a renamed field) and the constants against rclpy's.
//!
//! Needs the ROS 2 Jazzy venv made by `tools/ros-venv` (`tools/test` makes it first) at
//! `$ROS_VENV` (default: `.venv-ros` at the workspace root). Fails, not skips, without it.

use std::fmt::Debug;
use std::io::Write;
use std::path::PathBuf;
use std::process::{Command, Stdio};

use bytes::Bytes;
use rustdds::no_key::{DeserializerAdapter, SerializerAdapter};
use rustdds::{CDRDeserializerAdapter, CDRSerializerAdapter, SerializedPayload};
use serde::{Serialize, de::DeserializeOwned};
use serde_json::{Value, json};

use epuck_interfaces::msg::builtin_interfaces::{Duration, Time};
use epuck_interfaces::msg::epuck::{
    NeighbourReading, Observation, ParticleState, RelativeLocalisation, SearchActivity,
    SearchParameters, SwarmStatus, UnresponsiveRobots,
};
use epuck_interfaces::msg::geometry_msgs::{
    Point, Pose, PoseWithCovariance, Quaternion, Transform, TransformStamped, Twist,
    TwistWithCovariance, Vector3,
};
use epuck_interfaces::msg::nav_msgs::Odometry;
use epuck_interfaces::msg::rosgraph_msgs::Clock;
use epuck_interfaces::msg::sensor_msgs::{CompressedImage, Illuminance, LaserScan, Range};
use epuck_interfaces::msg::std_msgs::{ColorRGBA, Header};
use epuck_interfaces::msg::tf2_msgs::TFMessage;
use epuck_interfaces::msg::visualization_msgs::{Marker, MarkerArray, MeshFile, UVCoordinate};
use epuck_interfaces::msg::{RosMessageType, TYPE_NAMES, layout};

/// A sample as ros2-client would publish it: encapsulation header + CDR body.
fn to_wire<T: Serialize>(value: &T) -> Vec<u8> {
    let body = CDRSerializerAdapter::<T>::to_bytes(value).expect("CDR serialisation");
    let payload =
        SerializedPayload::new_from_bytes(CDRSerializerAdapter::<T>::output_encoding(), body);
    Bytes::from(payload).to_vec()
}

/// A received sample decoded as a ros2-client subscription does.
fn from_wire<T: DeserializeOwned>(wire: &[u8]) -> Result<T, String> {
    let payload = SerializedPayload::from_bytes(&Bytes::copy_from_slice(wire))
        .map_err(|e| format!("payload: {e}"))?;
    let encoding = payload.representation_identifier;
    if !CDRDeserializerAdapter::<T>::supported_encodings().contains(&encoding) {
        return Err(format!("unsupported encoding {encoding:?}"));
    }
    <CDRDeserializerAdapter<T> as DeserializerAdapter<T>>::from_bytes(&payload.value, encoding)
        .map_err(|e| format!("CDR: {e}"))
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

fn unhex(s: &str) -> Vec<u8> {
    assert!(s.len().is_multiple_of(2), "odd hex length");
    (0..s.len())
        .step_by(2)
        .map(|i| u8::from_str_radix(&s[i..i + 2], 16).expect("hex"))
        .collect()
}

/// Which bytes of a CDR payload carry data (`true`) and which are alignment padding
/// (`false`), computed independently of cdr-encoding from the CDR rules ROS 2 uses
/// (XCDR1/"classic" CDR as Fast CDR writes it for ROS 2): the 4-byte encapsulation header,
/// then each primitive aligned to its own size (1, 2, 4, 8) counted from the start of the
/// body; strings as an aligned `u32` length (including the NUL), the bytes and the NUL;
/// sequences as an aligned `u32` count and the elements; fixed arrays and structs as their
/// elements, with no padding of their own.
///
/// rclpy (Fast CDR) does not clear padding bytes: they hold whatever was in its buffer, so
/// two serialisations of the same message by rclpy itself can differ there. Every reader
/// skips them, so the comparison is: same length, same data bytes, and our padding is zero.
fn data_mask<T: Serialize>(value: &T) -> Vec<bool> {
    let mut mask = MaskWriter { body: Vec::new() };
    value.serialize(&mut mask).expect("mask of a message value");
    let mut out = vec![true; 4];
    out.extend(mask.body);
    out
}

struct MaskWriter {
    body: Vec<bool>,
}

#[derive(Debug)]
struct MaskError(String);
impl std::fmt::Display for MaskError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}
impl std::error::Error for MaskError {}
impl serde::ser::Error for MaskError {
    fn custom<T: std::fmt::Display>(msg: T) -> Self {
        Self(msg.to_string())
    }
}

impl MaskWriter {
    fn primitive(&mut self, size: usize) -> Result<(), MaskError> {
        while !self.body.len().is_multiple_of(size) {
            self.body.push(false);
        }
        self.body.extend(std::iter::repeat_n(true, size));
        Ok(())
    }
}

macro_rules! mask_primitives {
    ($($method:ident: $ty:ty),*) => {
        $(fn $method(self, _: $ty) -> Result<(), MaskError> {
            self.primitive(std::mem::size_of::<$ty>())
        })*
    };
}

impl serde::ser::Serializer for &mut MaskWriter {
    type Ok = ();
    type Error = MaskError;
    type SerializeSeq = Self;
    type SerializeTuple = Self;
    type SerializeTupleStruct = serde::ser::Impossible<(), MaskError>;
    type SerializeTupleVariant = serde::ser::Impossible<(), MaskError>;
    type SerializeMap = serde::ser::Impossible<(), MaskError>;
    type SerializeStruct = Self;
    type SerializeStructVariant = serde::ser::Impossible<(), MaskError>;

    mask_primitives!(serialize_bool: bool, serialize_i8: i8, serialize_i16: i16,
        serialize_i32: i32, serialize_i64: i64, serialize_u8: u8, serialize_u16: u16,
        serialize_u32: u32, serialize_u64: u64, serialize_f32: f32, serialize_f64: f64);

    fn serialize_char(self, _: char) -> Result<(), MaskError> {
        Err(MaskError("char".into()))
    }
    fn serialize_str(self, v: &str) -> Result<(), MaskError> {
        self.primitive(4)?;
        self.body.extend(std::iter::repeat_n(true, v.len() + 1));
        Ok(())
    }
    fn serialize_bytes(self, v: &[u8]) -> Result<(), MaskError> {
        self.primitive(4)?;
        self.body.extend(std::iter::repeat_n(true, v.len()));
        Ok(())
    }
    fn serialize_none(self) -> Result<(), MaskError> {
        Err(MaskError("Option".into()))
    }
    fn serialize_some<T: Serialize + ?Sized>(self, _: &T) -> Result<(), MaskError> {
        Err(MaskError("Option".into()))
    }
    fn serialize_unit(self) -> Result<(), MaskError> {
        Err(MaskError("unit".into()))
    }
    fn serialize_unit_struct(self, _: &'static str) -> Result<(), MaskError> {
        Err(MaskError("unit struct".into()))
    }
    fn serialize_unit_variant(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
    ) -> Result<(), MaskError> {
        Err(MaskError("enum".into()))
    }
    fn serialize_newtype_struct<T: Serialize + ?Sized>(
        self,
        _: &'static str,
        v: &T,
    ) -> Result<(), MaskError> {
        v.serialize(self)
    }
    fn serialize_newtype_variant<T: Serialize + ?Sized>(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        _: &T,
    ) -> Result<(), MaskError> {
        Err(MaskError("enum".into()))
    }
    fn serialize_seq(self, _: Option<usize>) -> Result<Self, MaskError> {
        self.primitive(4)?;
        Ok(self)
    }
    fn serialize_tuple(self, _: usize) -> Result<Self, MaskError> {
        Ok(self)
    }
    fn serialize_tuple_struct(
        self,
        _: &'static str,
        _: usize,
    ) -> Result<Self::SerializeTupleStruct, MaskError> {
        Err(MaskError("tuple struct".into()))
    }
    fn serialize_tuple_variant(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        _: usize,
    ) -> Result<Self::SerializeTupleVariant, MaskError> {
        Err(MaskError("enum".into()))
    }
    fn serialize_map(self, _: Option<usize>) -> Result<Self::SerializeMap, MaskError> {
        Err(MaskError("map".into()))
    }
    fn serialize_struct(self, _: &'static str, _: usize) -> Result<Self, MaskError> {
        Ok(self)
    }
    fn serialize_struct_variant(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        _: usize,
    ) -> Result<Self::SerializeStructVariant, MaskError> {
        Err(MaskError("enum".into()))
    }
}

impl serde::ser::SerializeSeq for &mut MaskWriter {
    type Ok = ();
    type Error = MaskError;
    fn serialize_element<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), MaskError> {
        v.serialize(&mut **self)
    }
    fn end(self) -> Result<(), MaskError> {
        Ok(())
    }
}

impl serde::ser::SerializeTuple for &mut MaskWriter {
    type Ok = ();
    type Error = MaskError;
    fn serialize_element<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), MaskError> {
        v.serialize(&mut **self)
    }
    fn end(self) -> Result<(), MaskError> {
        Ok(())
    }
}

impl serde::ser::SerializeStruct for &mut MaskWriter {
    type Ok = ();
    type Error = MaskError;
    fn serialize_field<T: Serialize + ?Sized>(
        &mut self,
        _: &'static str,
        v: &T,
    ) -> Result<(), MaskError> {
        v.serialize(&mut **self)
    }
    fn end(self) -> Result<(), MaskError> {
        Ok(())
    }
}

/// `Ok` if `ours` and `rclpy` are the same payload: same length, equal at every data byte of
/// `mask`, and our padding zero. Otherwise explains the first difference.
fn same_payload(ours: &[u8], rclpy: &[u8], mask: &[bool]) -> Result<(), String> {
    let show = || format!("\n  Rust  {}\n  rclpy {}", hex(ours), hex(rclpy));
    if mask.len() != ours.len() {
        return Err(format!(
            "the CDR model says {} bytes, cdr-encoding wrote {}{}",
            mask.len(),
            ours.len(),
            show()
        ));
    }
    if ours.len() != rclpy.len() {
        return Err(format!(
            "lengths differ: Rust {}, rclpy {}{}",
            ours.len(),
            rclpy.len(),
            show()
        ));
    }
    for (i, ((a, b), data)) in ours.iter().zip(rclpy).zip(mask).enumerate() {
        if *data && a != b {
            return Err(format!(
                "data byte {i} differs: Rust {a:02x}, rclpy {b:02x}{}",
                show()
            ));
        }
        if !*data && *a != 0 {
            return Err(format!("our padding byte {i} is {a:02x}, not 0{}", show()));
        }
    }
    Ok(())
}

type Check = Box<dyn Fn(&[u8], &[u8]) -> Result<(), String>>;

struct Case {
    package: &'static str,
    name: &'static str,
    value: Value,
    constants: Vec<(&'static str, i64)>,
    fields: Vec<(String, String)>,
    sample_wire: Vec<u8>,
    /// The sample as `epuck_interfaces::bag::cdr` writes it (bags made without DDS).
    bag_wire: Vec<u8>,
    sample_mask: Vec<bool>,
    default_wire: Vec<u8>,
    default_mask: Vec<bool>,
    /// Decodes rclpy's (sample, default) bytes and compares with the Rust values.
    decode: Check,
}

fn case<T>(sample: T, constants: &[(&'static str, i64)]) -> Case
where
    T: RosMessageType + Serialize + DeserializeOwned + Default + PartialEq + Debug + 'static,
{
    assert_ne!(
        sample,
        T::default(),
        "{}: the sample must not be the default",
        T::NAME
    );
    let fields = layout::fields(&sample)
        .unwrap_or_else(|e| panic!("layout of {}: {e}", T::NAME))
        .into_iter()
        .map(|f| (f.name.to_string(), f.ros_type))
        .collect();
    let value = serde_json::to_value(&sample).expect("JSON");
    let sample_wire = to_wire(&sample);
    let bag_wire = epuck_interfaces::bag::cdr::serialize(&sample).expect("bag CDR");
    let default_wire = to_wire(&T::default());
    let sample_mask = data_mask(&sample);
    let default_mask = data_mask(&T::default());
    let decode: Check = Box::new(move |rclpy_sample, rclpy_default| {
        let got: T = from_wire(rclpy_sample)?;
        if got != sample {
            return Err(format!("decoded {got:?}, expected {sample:?}"));
        }
        let got: T = from_wire(rclpy_default)?;
        if got != T::default() {
            return Err(format!(
                "decoded default {got:?}, expected {:?}",
                T::default()
            ));
        }
        Ok(())
    });
    Case {
        package: T::PACKAGE,
        name: T::NAME,
        value,
        constants: constants.to_vec(),
        fields,
        sample_wire,
        bag_wire,
        sample_mask,
        default_wire,
        default_mask,
        decode,
    }
}

fn header(sec: i32, nanosec: u32, frame_id: &str) -> Header {
    Header::new(Time::new(sec, nanosec), frame_id)
}

fn covariance(offset: f64) -> [f64; 36] {
    std::array::from_fn(|i| offset + i as f64 * 0.5 - 3.0)
}

fn marker(id: i32) -> Marker {
    Marker {
        header: header(5, 6, "odom"),
        ns: "robots".into(),
        id,
        r#type: Marker::CYLINDER,
        action: Marker::DELETE,
        pose: Pose {
            position: Point::new(1.0, 2.0, 0.025),
            orientation: Quaternion::from_yaw(0.5 * id as f64),
        },
        scale: Vector3::new(0.074, 0.074, 0.05),
        color: ColorRGBA::new(0.125, 0.25, 0.5, 0.75),
        lifetime: Duration::new(2, 500_000_000),
        frame_locked: true,
        points: vec![Point::new(-2.0, -2.0, 0.0), Point::new(2.0, 2.0, 0.0)],
        colors: vec![ColorRGBA::new(1.0, 0.0, 0.5, 1.0)],
        texture_resource: "tex".into(),
        texture: CompressedImage {
            header: header(7, 8, "cam"),
            format: "png".into(),
            data: vec![137, 80, 78],
        },
        uv_coordinates: vec![UVCoordinate { u: 0.25, v: 0.75 }],
        text: format!("epuck_{id}"),
        mesh_resource: "package://x/y.dae".into(),
        mesh_file: MeshFile {
            filename: "y.dae".into(),
            data: vec![1, 2, 3, 4, 5],
        },
        mesh_use_embedded_materials: true,
    }
}

fn cases() -> Vec<Case> {
    let twist = Twist {
        linear: Vector3::new(0.126, -0.01, 0.02),
        angular: Vector3::new(0.3, -0.4, 4.84),
    };
    let pose = Pose {
        position: Point::new(4.0, -0.5, 0.001),
        orientation: Quaternion {
            x: 0.1,
            y: -0.2,
            z: 0.3,
            w: 0.9,
        },
    };
    let reading = NeighbourReading {
        robot_id: 7,
        range_m: 1.25,
        bearing_rad: -2.5,
        intensity: 123.5,
        best_x_m: 2.75,
        best_y_m: -0.125,
        best_intensity: 201.5,
    };
    vec![
        case(Time::new(1_700_000_123, 987_654_321), &[]),
        case(Duration::new(-7, 250_000_000), &[]),
        case(header(12, 345, "epuck_12/base_link"), &[]),
        case(ColorRGBA::new(0.25, 0.5, 0.75, 0.875), &[]),
        case(Clock::from_secs_f64(3600.064), &[]),
        case(Vector3::new(1.5, -2.25, 3.125), &[]),
        case(twist, &[]),
        case(Point::new(4.0, -0.5, 0.001), &[]),
        case(pose.orientation, &[]),
        case(pose, &[]),
        case(
            PoseWithCovariance {
                pose,
                covariance: covariance(0.0),
            },
            &[],
        ),
        case(
            TwistWithCovariance {
                twist,
                covariance: covariance(100.0),
            },
            &[],
        ),
        case(Transform::planar(1.25, -0.5, 2.5), &[]),
        case(
            TransformStamped {
                header: header(99, 64_000_000, "odom"),
                child_frame_id: "epuck_7/base_link".into(),
                transform: Transform::planar(3.5, 0.25, -1.0),
            },
            &[],
        ),
        case(
            TFMessage {
                transforms: (0..3)
                    .map(|i| TransformStamped {
                        header: header(7, 128_000_000, "epuck_3/base_link"),
                        child_frame_id: format!("epuck_3/ps{i}"),
                        transform: Transform::planar(0.035, -0.01 * i as f64, 0.26 * i as f64),
                    })
                    .collect(),
            },
            &[],
        ),
        case(
            Odometry {
                header: header(99, 64_000_000, "odom"),
                child_frame_id: "epuck_7/base_link".into(),
                pose: PoseWithCovariance {
                    pose,
                    covariance: covariance(1.0),
                },
                twist: TwistWithCovariance {
                    twist,
                    covariance: covariance(2.0),
                },
            },
            &[],
        ),
        case(
            Range {
                header: header(1, 2, "epuck_3/ps5"),
                radiation_type: Range::INFRARED,
                field_of_view: 0.26,
                min_range: 0.005,
                max_range: 0.07,
                range: 0.0425,
                variance: 1e-4,
            },
            &[("ULTRASOUND", 0), ("INFRARED", 1)],
        ),
        case(
            Illuminance {
                header: header(3, 4, "epuck_3/base_link"),
                illuminance: 187.25,
                variance: 0.5,
            },
            &[],
        ),
        case(
            LaserScan {
                header: header(5, 6, "epuck_3/laser"),
                angle_min: -2.618,
                angle_max: 2.618,
                angle_increment: 0.2618,
                time_increment: 0.001,
                scan_time: 0.064,
                range_min: 0.005,
                range_max: 0.07,
                ranges: vec![0.05, 0.07, 0.125],
                intensities: vec![1.0, 2.0],
            },
            &[],
        ),
        case(
            CompressedImage {
                header: header(7, 8, "cam"),
                format: "jpeg".into(),
                data: vec![0, 1, 254, 255, 7],
            },
            &[],
        ),
        case(UVCoordinate { u: 0.125, v: -0.5 }, &[]),
        case(
            MeshFile {
                filename: "arena.stl".into(),
                data: vec![9, 8, 7],
            },
            &[],
        ),
        case(
            marker(3),
            &[
                ("ARROW", 0),
                ("CUBE", 1),
                ("SPHERE", 2),
                ("CYLINDER", 3),
                ("LINE_STRIP", 4),
                ("LINE_LIST", 5),
                ("CUBE_LIST", 6),
                ("SPHERE_LIST", 7),
                ("POINTS", 8),
                ("TEXT_VIEW_FACING", 9),
                ("MESH_RESOURCE", 10),
                ("TRIANGLE_LIST", 11),
                ("ARROW_STRIP", 12),
                ("ADD", 0),
                ("MODIFY", 0),
                ("DELETE", 2),
                ("DELETEALL", 3),
            ],
        ),
        case(
            MarkerArray {
                markers: vec![marker(1), marker(2)],
            },
            &[],
        ),
        case(
            ParticleState {
                robot_id: 41,
                iteration: 99,
                personal_best: vec![0.12, -0.3, 1.7, 0.5],
                personal_best_fitness: 0.4375,
                personal_best_evaluations: 3,
                personal_best_evaluation_fitness: 0.40625,
                position_fitness: 0.21875,
                evaluated_position: vec![0.12, 0.0, 1.0, 0.5],
                rejected_samples: 2,
            },
            &[],
        ),
        case(reading, &[]),
        case(
            Observation {
                header: header(7, 64_000_000, "epuck_41/base_link"),
                x_m: 1.25,
                y_m: -0.5,
                heading_rad: -2.75,
                intensity: 137.5,
                proximity: [4095.0, 67.1875, 0.0, 12.5, 300.25, 1.0, 2.0, 3.0],
                neighbours: vec![reading],
            },
            &[],
        ),
        case(
            RelativeLocalisation {
                header: header(10, 11, "epuck_41/base_link"),
                neighbours: vec![
                    reading,
                    NeighbourReading {
                        robot_id: 8,
                        range_m: 3.5,
                        bearing_rad: 0.75,
                        intensity: 17.0,
                        best_x_m: 0.5,
                        best_y_m: 3.25,
                        best_intensity: 19.0,
                    },
                ],
            },
            &[],
        ),
        case(
            SearchParameters {
                valid_from: Time::new(240, 0),
                duration_s: 120.0,
                iteration: 1,
                evaluation: 0,
                step_size_m: 0.55,
                rl_range_m: 1.95,
                cw_limit_rad: 1.2,
                ccw_limit_rad: 0.8,
                values: vec![0.55, 1.95, 1.2, 0.8],
            },
            &[],
        ),
        case(
            SearchActivity {
                header: header(77, 5, "epuck_3/base_link"),
                phase: SearchActivity::AVOIDING,
                following: true,
                followed_robot_id: 41,
            },
            &[("FORWARD", 0), ("TURNING", 1), ("AVOIDING", 2)],
        ),
        case(
            SwarmStatus {
                stamp: Time::new(2904, 64_000_000),
                iteration: 12,
                evaluation: 1,
                targets_found: 1234,
                targets_found_in_evaluation: 17,
                sim_time_s: 2904.064,
                real_time_factor: 37.5,
            },
            &[],
        ),
        case(
            UnresponsiveRobots {
                stamp: Time::new(61, 440_000_000),
                step: 960,
                robots: vec![2, 17, 49],
            },
            &[],
        ),
    ]
}

fn ros_venv() -> PathBuf {
    let workspace = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("workspace root")
        .to_path_buf();
    match std::env::var_os("ROS_VENV") {
        Some(v) if !v.is_empty() => {
            let v = PathBuf::from(v);
            if v.is_absolute() {
                v
            } else {
                workspace.join(v)
            }
        }
        _ => workspace.join(".venv-ros"),
    }
}

/// Runs the rclpy script on the request and returns its `results`.
fn rclpy_reference(request: &Value) -> Vec<Value> {
    let venv = ros_venv();
    let ros_env = venv.join("bin/ros-env");
    assert!(
        ros_env.is_file(),
        "the ROS 2 venv is missing: no {} (ROS_VENV={}). Create it with tools/ros-venv \
         (tools/test does so before the cargo tests) or point ROS_VENV at one.",
        ros_env.display(),
        venv.display()
    );
    let script = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("python/serialisation.py");
    let mut child = Command::new(&ros_env)
        .arg("python")
        .arg(&script)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("start {}: {e}", ros_env.display()));
    child
        .stdin
        .take()
        .expect("stdin")
        .write_all(request.to_string().as_bytes())
        .expect("write request");
    let out = child.wait_with_output().expect("wait for python");
    assert!(
        out.status.success(),
        "{} failed ({}):\n{}",
        script.display(),
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    let answer: Value = serde_json::from_slice(&out.stdout).unwrap_or_else(|e| {
        panic!(
            "bad JSON from python ({e}): {}",
            String::from_utf8_lossy(&out.stdout)
        )
    });
    answer["results"].as_array().expect("results").clone()
}

#[test]
fn our_cdr_bytes_equal_rclpys_for_every_message_type() {
    let cases = cases();
    // Every type of the crate is covered, once.
    let mut covered: Vec<_> = cases.iter().map(|c| (c.package, c.name)).collect();
    covered.sort();
    let mut all = TYPE_NAMES.to_vec();
    all.sort();
    assert_eq!(covered, all, "cases vs epuck_interfaces::msg::TYPE_NAMES");

    let request = json!({
        "messages": cases.iter().map(|c| json!({
            "package": c.package,
            "name": c.name,
            "value": c.value,
            "constants": c.constants.iter().map(|(n, _)| *n).collect::<Vec<_>>(),
        })).collect::<Vec<_>>()
    });
    let results = rclpy_reference(&request);
    assert_eq!(results.len(), cases.len());

    let mut failures = Vec::new();
    for (c, r) in cases.iter().zip(&results) {
        let ty = format!("{}/{}", c.package, c.name);
        assert_eq!(r["name"], c.name);
        let mut fail = |what: String| failures.push(format!("{ty}: {what}"));

        let rclpy_fields: Vec<(String, String)> = r["fields"]
            .as_array()
            .expect("fields")
            .iter()
            .map(|f| {
                (
                    f[0].as_str().expect("name").to_string(),
                    f[1].as_str().expect("type").to_string(),
                )
            })
            .collect();
        if rclpy_fields != c.fields {
            fail(format!(
                "fields: rclpy {rclpy_fields:?}, Rust {:?}",
                c.fields
            ));
        }
        for (name, value) in &c.constants {
            if r["constants"][name].as_i64() != Some(*value) {
                fail(format!(
                    "constant {name}: rclpy {}, Rust {value}",
                    r["constants"][name]
                ));
            }
        }

        let rclpy_sample = unhex(r["sample_cdr"].as_str().expect("sample_cdr"));
        let rclpy_default = unhex(r["default_cdr"].as_str().expect("default_cdr"));
        if !rclpy_sample.starts_with(&[0x00, 0x01, 0x00, 0x00]) {
            fail(format!(
                "rclpy's encapsulation header is {:02x?}",
                &rclpy_sample[..4]
            ));
        }
        if let Err(e) = same_payload(&c.sample_wire, &rclpy_sample, &c.sample_mask) {
            fail(format!("sample: {e}"));
        }
        if let Err(e) = same_payload(&c.default_wire, &rclpy_default, &c.default_mask) {
            fail(format!("default: {e}"));
        }
        if let Err(e) = (c.decode)(&rclpy_sample, &rclpy_default) {
            fail(format!("decoding rclpy's bytes: {e}"));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// The comparison is sharp: a struct that differs from Jazzy's Range only by the missing
/// last field (`variance`, absent before Jazzy) produces different bytes.
#[test]
fn a_wrong_layout_is_caught() {
    #[derive(Serialize)]
    struct RangeWithoutVariance {
        header: Header,
        radiation_type: u8,
        field_of_view: f32,
        min_range: f32,
        max_range: f32,
        range: f32,
    }
    let request = json!({"messages": [{
        "package": "sensor_msgs", "name": "Range",
        "value": {"header": {"stamp": {"sec": 1, "nanosec": 2}, "frame_id": "ps0"},
                  "radiation_type": 1, "field_of_view": 0.5, "min_range": 0.25,
                  "max_range": 0.75, "range": 0.5, "variance": 0.0},
        "constants": []
    }]});
    let results = rclpy_reference(&request);
    let rclpy = unhex(results[0]["sample_cdr"].as_str().unwrap());
    let old = to_wire(&RangeWithoutVariance {
        header: header(1, 2, "ps0"),
        radiation_type: 1,
        field_of_view: 0.5,
        min_range: 0.25,
        max_range: 0.75,
        range: 0.5,
    });
    assert_ne!(old, rclpy);
    assert_eq!(rclpy.len(), old.len() + 4, "only the variance differs");
    let range = Range {
        header: header(1, 2, "ps0"),
        radiation_type: 1,
        field_of_view: 0.5,
        min_range: 0.25,
        max_range: 0.75,
        range: 0.5,
        variance: 0.0,
    };
    let jazzy = to_wire(&range);
    let mask = data_mask(&range);
    assert_eq!(same_payload(&jazzy, &rclpy, &mask), Ok(()));
    // body: stamp 0..8, frame_id length 8..12 and "ps0\0" 12..16, radiation_type 16, padding
    // 17..20, five float32 20..40.
    let padding: Vec<usize> = (0..mask.len()).filter(|&i| !mask[i]).collect();
    assert_eq!(padding, [4 + 17, 4 + 18, 4 + 19]);
    // A changed data byte is caught wherever it is; a changed padding byte is not a change.
    for i in 0..rclpy.len() {
        let mut other = rclpy.clone();
        other[i] ^= 0x40;
        assert_eq!(
            same_payload(&jazzy, &other, &mask).is_ok(),
            !mask[i],
            "byte {i}"
        );
    }
    assert!(same_payload(&jazzy, &rclpy[..rclpy.len() - 1], &mask).is_err());
}

/// Malformed input never panics: truncated and garbage payloads are errors.
#[test]
fn malformed_payloads_are_errors() {
    let good = to_wire(&RelativeLocalisation {
        header: header(1, 2, "epuck_0/base_link"),
        neighbours: vec![NeighbourReading::default(); 3],
    });
    for len in 0..good.len() {
        assert!(
            from_wire::<RelativeLocalisation>(&good[..len]).is_err(),
            "a payload truncated to {len} bytes was accepted"
        );
    }
    // A sequence count far beyond the payload.
    let mut huge = good.clone();
    let count_at = 4 + 8 + 4 + "epuck_0/base_link\0".len();
    let count_at = count_at.next_multiple_of(4);
    huge[count_at..count_at + 4].copy_from_slice(&u32::MAX.to_le_bytes());
    assert!(from_wire::<RelativeLocalisation>(&huge).is_err());
    // A string that is not UTF-8.
    let mut bad = to_wire(&header(1, 2, "ab"));
    bad[4 + 8 + 4] = 0xff;
    assert!(from_wire::<Header>(&bad).is_err());
    assert!(from_wire::<Odometry>(&[0x00, 0x01, 0x00, 0x00, 0xde, 0xad]).is_err());
}

/// `a` and `b` are the same JSON values, floats within 1e-6 relative (a `float32` field
/// comes back from Python as the nearest `float64` of its `f32`); `Err` names the path.
fn json_close(a: &Value, b: &Value, path: &str) -> Result<(), String> {
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            let (mut kx, mut ky): (Vec<_>, Vec<_>) = (x.keys().collect(), y.keys().collect());
            kx.sort();
            ky.sort();
            if kx != ky {
                return Err(format!("{path}: fields {kx:?} vs {ky:?}"));
            }
            x.iter()
                .try_for_each(|(k, v)| json_close(v, &y[k], &format!("{path}.{k}")))
        }
        (Value::Array(x), Value::Array(y)) if x.len() == y.len() => x
            .iter()
            .zip(y)
            .enumerate()
            .try_for_each(|(i, (u, v))| json_close(u, v, &format!("{path}[{i}]"))),
        (Value::Number(x), Value::Number(y)) => {
            let (x, y) = (
                x.as_f64().unwrap_or(f64::NAN),
                y.as_f64().unwrap_or(f64::NAN),
            );
            if x == y || (x - y).abs() <= 1e-6 * x.abs().max(y.abs()) {
                Ok(())
            } else {
                Err(format!("{path}: {x} vs {y}"))
            }
        }
        _ if a == b => Ok(()),
        _ => Err(format!("{path}: {a} vs {b}")),
    }
}

/// A bag holding one sample of every message type is read by two readers that know
/// nothing of our packages (`tests/python/bag_check.py`, plain venv Python without our
/// colcon install): `rosbags` builds every type from the `ros2msg` schemas stored in the bag
/// (checking the stored RIHS01 hashes) and decodes each sample to exactly its values;
/// `mcap` reads the file with CRC checks. The bag's CDR is also rustdds's, byte for byte.
#[test]
fn every_message_type_in_a_bag_decodes_from_the_bags_own_schemas() {
    use epuck_interfaces::bag::{BagOptions, BagWriter, QosProfile, TopicInfo};
    let cases = cases();
    let dir = tempfile::tempdir().expect("temp dir");
    let bag = dir.path().join("every_type");
    let mut w = BagWriter::create(&bag, BagOptions::default()).expect("bag");
    for (k, c) in cases.iter().enumerate() {
        let topic = w
            .add_topic(TopicInfo {
                name: format!("/sample/{}/{}", c.package, c.name),
                ros_type: format!("{}/msg/{}", c.package, c.name),
                offered_qos: vec![QosProfile::new(true, false, 10)],
            })
            .expect("topic");
        let t = k as u64 * 1_000_000;
        w.write(topic, t, t, &c.sample_wire).expect("write");
    }
    w.finish().expect("finish");

    let python = ros_venv().join("bin/python");
    let script = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("python/bag_check.py");
    let out = Command::new(&python)
        .arg(&script)
        .arg(&bag)
        .arg("--dump-first")
        .output()
        .unwrap_or_else(|e| panic!("start {}: {e}", python.display()));
    let report: Value = serde_json::from_slice(&out.stdout).unwrap_or_else(|e| {
        panic!(
            "bag_check.py gave no JSON ({e}):\n{}\n{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        )
    });
    assert!(out.status.success(), "readers failed: {}", report["errors"]);
    assert_eq!(report["mcap"]["profile"], json!(["ros2"]));
    assert_eq!(report["mcap"]["schema_encodings"], json!(["ros2msg"]));
    assert_eq!(report["mcap"]["message_encodings"], json!(["cdr"]));
    let mut failures = Vec::new();
    for c in &cases {
        let topic = format!("/sample/{}/{}", c.package, c.name);
        let t = &report["rosbags"]["topics"][&topic];
        if t["count"] != 1 || report["mcap"]["topics"][&topic] != 1 {
            failures.push(format!(
                "{topic}: counts {t} / {}",
                report["mcap"]["topics"][&topic]
            ));
            continue;
        }
        if !t["digest"]
            .as_str()
            .is_some_and(|d| d.starts_with("RIHS01_"))
        {
            failures.push(format!("{topic}: no type hash stored ({})", t["digest"]));
        }
        if let Err(e) = json_close(&report["rosbags"]["first"][&topic], &c.value, &topic) {
            failures.push(e);
        }
        // Our bag serializer (used without DDS) writes rustdds's bytes.
        if c.bag_wire != c.sample_wire {
            failures.push(format!("{topic}: bag::cdr and rustdds differ"));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// The `.msg` texts embedded for bag schemas (`epuck_interfaces::msg::definition`) are the
/// installed ROS 2 Jazzy files byte for byte (ours and `tf2_msgs` as `tools/ros-venv`'s
/// colcon build installed them), and each stored RIHS01 hash is the one rosidl computed
/// (`<Type>.json`). A changed `.msg` file fails here with the new hash to copy.
#[test]
fn embedded_definitions_are_the_installed_ones() {
    use epuck_interfaces::msg::definition::DEFINITIONS;
    let venv = ros_venv();
    let mut failures = Vec::new();
    for d in DEFINITIONS {
        let candidates = [
            venv.join(format!("share/{}/msg", d.package)),
            venv.join(format!("colcon/install/{0}/share/{0}/msg", d.package)),
        ];
        let Some(dir) = candidates
            .iter()
            .find(|c| c.join(format!("{}.msg", d.name)).is_file())
        else {
            failures.push(format!(
                "{}/{}: not installed in {}",
                d.package,
                d.name,
                venv.display()
            ));
            continue;
        };
        let text = std::fs::read_to_string(dir.join(format!("{}.msg", d.name))).expect("msg");
        if text != d.text {
            failures.push(format!(
                "{}/{}: text differs from {}",
                d.package,
                d.name,
                dir.display()
            ));
        }
        let json: Value = serde_json::from_str(
            &std::fs::read_to_string(dir.join(format!("{}.json", d.name))).expect("json"),
        )
        .expect("rosidl JSON");
        let hash = &json["type_hashes"][0]["hash_string"];
        if hash.as_str() != Some(d.type_hash) {
            failures.push(format!(
                "{}/{}: type hash is {hash}, embedded {}",
                d.package, d.name, d.type_hash
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
