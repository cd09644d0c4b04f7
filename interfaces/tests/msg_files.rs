//! The `.msg` files of the ROS interface package (`interfaces/msg/*.msg`) and the Rust structs
//! in `epuck_interfaces::msg::epuck` agree field by field: same names, same ROS types, same
//! order. The Rust side is read from serde (`msg::layout`, i.e. what goes on the wire), so
//! a renamed, retyped, reordered, added or removed field on either side fails.

use std::collections::BTreeSet;
use std::fs;
use std::path::{Path, PathBuf};

use epuck_interfaces::msg::builtin_interfaces::Time;
use epuck_interfaces::msg::epuck::{
    NeighbourReading, Observation, ParticleState, RelativeLocalisation, SearchActivity,
    SearchParameters, SwarmStatus, UnresponsiveRobots,
};
use epuck_interfaces::msg::layout::{self, Field};
use epuck_interfaces::msg::std_msgs::Header;
use epuck_interfaces::msg::{RosMessageType, TYPE_NAMES};

const PACKAGE: &str = "epuck_interfaces";

/// One line of a `.msg` file that is not a comment.
#[derive(Debug, Clone, PartialEq)]
enum Item {
    Field {
        ros_type: String,
        name: String,
        /// A comment on the line itself or on the line(s) just above.
        commented: bool,
    },
    Constant {
        ros_type: String,
        name: String,
        value: String,
    },
}

const PRIMITIVES: &[&str] = &[
    "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16", "int32",
    "uint32", "int64", "uint64", "string", "wstring",
];

/// The type in `pkg/Type` form (`own_package` for unqualified message types), keeping the
/// array suffix (`[]`, `[N]`, `[<=N]`).
fn qualify(ros_type: &str, own_package: &str) -> Result<String, String> {
    let (base, suffix) = match ros_type.find('[') {
        Some(i) => ros_type.split_at(i),
        None => (ros_type, ""),
    };
    if !suffix.is_empty() {
        let inner = suffix
            .strip_prefix('[')
            .and_then(|s| s.strip_suffix(']'))
            .ok_or_else(|| format!("bad array suffix in {ros_type}"))?;
        let n = inner.strip_prefix("<=").unwrap_or(inner);
        if !(n.is_empty() || n.chars().all(|c| c.is_ascii_digit())) {
            return Err(format!("bad array size in {ros_type}"));
        }
    }
    let bounded_string = base.starts_with("string<=") || base.starts_with("wstring<=");
    let valid_ident = |s: &str| {
        !s.is_empty()
            && s.chars().next().is_some_and(|c| c.is_ascii_alphabetic())
            && s.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
    };
    let base = if PRIMITIVES.contains(&base) || bounded_string {
        base.to_string()
    } else if let Some((pkg, name)) = base.split_once('/') {
        if !valid_ident(pkg) || !valid_ident(name) {
            return Err(format!("bad type {ros_type}"));
        }
        base.to_string()
    } else if valid_ident(base) && base.starts_with(|c: char| c.is_ascii_uppercase()) {
        format!("{own_package}/{base}")
    } else {
        return Err(format!("unknown type {ros_type}"));
    };
    Ok(format!("{base}{suffix}"))
}

/// A simple `.msg` parser: `type name [default]` fields, `type NAME=value` constants, `#`
/// comments (whole-line or trailing), blank lines.
fn parse_msg(text: &str, own_package: &str) -> Result<Vec<Item>, String> {
    let mut items = Vec::new();
    // Whether the line above is a whole-line comment.
    let mut comment_above = false;
    for (no, raw) in text.lines().enumerate() {
        let at = |e: String| format!("line {}: {e}: {raw:?}", no + 1);
        let trimmed = raw.trim();
        if trimmed.starts_with('#') || trimmed.is_empty() {
            comment_above = !trimmed.is_empty();
            continue;
        }
        let (code, comment) = match raw.find('#') {
            Some(i) => (raw[..i].trim(), raw[i + 1..].trim()),
            None => (trimmed, ""),
        };
        let (ros_type, rest) = code
            .split_once(char::is_whitespace)
            .ok_or_else(|| at("expected `type name`".into()))?;
        let ros_type = qualify(ros_type, own_package).map_err(at)?;
        let rest = rest.trim();
        if let Some((name, value)) = rest.split_once('=') {
            let name = name.trim();
            if name.is_empty()
                || !name
                    .chars()
                    .all(|c| c.is_ascii_uppercase() || c.is_ascii_digit() || c == '_')
            {
                return Err(at(format!("bad constant name {name:?}")));
            }
            items.push(Item::Constant {
                ros_type,
                name: name.to_string(),
                value: value.trim().to_string(),
            });
        } else {
            let name = rest.split_whitespace().next().unwrap_or_default();
            let valid = name.starts_with(|c: char| c.is_ascii_lowercase())
                && name
                    .chars()
                    .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_');
            if !valid {
                return Err(at(format!("bad field name {name:?}")));
            }
            items.push(Item::Field {
                ros_type,
                name: name.to_string(),
                commented: comment_above || !comment.is_empty(),
            });
        }
        comment_above = false;
    }
    Ok(items)
}

fn fields_of(items: &[Item]) -> Vec<(String, String)> {
    items
        .iter()
        .filter_map(|i| match i {
            Item::Field { ros_type, name, .. } => Some((name.clone(), ros_type.clone())),
            Item::Constant { .. } => None,
        })
        .collect()
}

fn rust_fields(fields: &[Field]) -> Vec<(String, String)> {
    fields
        .iter()
        .map(|f| (f.name.to_string(), f.ros_type.clone()))
        .collect()
}

/// Compare a `.msg` definition with the Rust layout, explaining the first difference.
fn compare(msg: &[(String, String)], rust: &[(String, String)]) -> Result<(), String> {
    for (i, (m, r)) in msg.iter().zip(rust).enumerate() {
        if m != r {
            return Err(format!(
                "field {i}: .msg has `{} {}`, Rust has `{} {}`",
                m.1, m.0, r.1, r.0
            ));
        }
    }
    if msg.len() != rust.len() {
        return Err(format!(
            ".msg has {} fields, Rust has {}: {msg:?} vs {rust:?}",
            msg.len(),
            rust.len()
        ));
    }
    Ok(())
}

/// A sample of every message of ours, with an element in every sequence (so the element
/// type can be read), keyed by type name.
fn samples() -> Vec<(&'static str, Vec<Field>)> {
    fn entry<T: RosMessageType + serde::Serialize>(sample: T) -> (&'static str, Vec<Field>) {
        assert_eq!(T::PACKAGE, PACKAGE);
        let fields =
            layout::fields(&sample).unwrap_or_else(|e| panic!("layout of {}: {e}", T::NAME));
        (T::NAME, fields)
    }
    let reading = NeighbourReading {
        robot_id: 3,
        range_m: 0.5,
        bearing_rad: 1.0,
        intensity: 12.0,
        best_x_m: 1.5,
        best_y_m: 2.5,
        best_intensity: 30.0,
    };
    vec![
        entry(ParticleState {
            personal_best: vec![0.1, 0.2, 0.3, 0.4],
            evaluated_position: vec![0.5; 4],
            ..Default::default()
        }),
        entry(reading),
        entry(Observation {
            header: Header::new(Time::new(1, 2), "epuck_0/base_link"),
            neighbours: vec![reading],
            ..Default::default()
        }),
        entry(RelativeLocalisation {
            header: Header::new(Time::new(1, 2), "epuck_0/base_link"),
            neighbours: vec![reading],
        }),
        entry(SearchParameters {
            values: vec![0.5],
            ..Default::default()
        }),
        entry(SearchActivity::default()),
        entry(SwarmStatus::default()),
        entry(UnresponsiveRobots {
            robots: vec![3, 7],
            ..Default::default()
        }),
    ]
}

fn interfaces_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn msg_files() -> Vec<(String, PathBuf)> {
    let dir = interfaces_dir().join("msg");
    let mut files: Vec<_> = fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("read {}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "msg"))
        .map(|p| (p.file_stem().unwrap().to_string_lossy().into_owned(), p))
        .collect();
    files.sort();
    files
}

fn read(path: &Path) -> String {
    fs::read_to_string(path).unwrap_or_else(|e| panic!("read {}: {e}", path.display()))
}

#[test]
fn every_msg_file_matches_its_rust_struct() {
    let samples = samples();
    let files = msg_files();
    assert!(!files.is_empty(), "no .msg files found");
    for (name, path) in &files {
        let items = parse_msg(&read(path), PACKAGE).unwrap_or_else(|e| panic!("{name}.msg: {e}"));
        let (_, rust) = samples
            .iter()
            .find(|(n, _)| n == name)
            .unwrap_or_else(|| panic!("{name}.msg has no Rust struct in msg::epuck"));
        compare(&fields_of(&items), &rust_fields(rust))
            .unwrap_or_else(|e| panic!("{name}.msg and epuck_interfaces::msg::epuck::{name}: {e}"));
        for item in &items {
            if let Item::Field {
                name: field,
                commented,
                ..
            } = item
            {
                assert!(commented, "{name}.msg: field {field} has no comment");
            }
        }
    }
}

#[test]
fn msg_files_rust_types_and_cmake_list_the_same_messages() {
    let files: BTreeSet<String> = msg_files().into_iter().map(|(n, _)| n).collect();
    let rust: BTreeSet<String> = TYPE_NAMES
        .iter()
        .filter(|(pkg, _)| *pkg == PACKAGE)
        .map(|(_, n)| n.to_string())
        .collect();
    assert_eq!(files, rust, ".msg files vs Rust types of package {PACKAGE}");
    let sampled: BTreeSet<String> = samples().into_iter().map(|(n, _)| n.to_string()).collect();
    assert_eq!(sampled, rust, "this test's samples vs the Rust types");

    let cmake = read(&interfaces_dir().join("CMakeLists.txt"));
    let listed: BTreeSet<String> = cmake
        .split('"')
        .filter_map(|s| s.strip_prefix("msg/")?.strip_suffix(".msg"))
        .map(str::to_string)
        .collect();
    assert_eq!(
        listed, files,
        "CMakeLists.txt rosidl_generate_interfaces vs msg/"
    );
    assert!(cmake.contains("rosidl_generate_interfaces(${PROJECT_NAME}"));
    assert!(cmake.contains("project(epuck_interfaces"));
}

#[test]
fn package_xml_declares_an_interface_package() {
    let xml = read(&interfaces_dir().join("package.xml"));
    for needle in [
        "<package format=\"3\">",
        "<name>epuck_interfaces</name>",
        "<buildtool_depend>ament_cmake</buildtool_depend>",
        "<buildtool_depend>rosidl_default_generators</buildtool_depend>",
        "<exec_depend>rosidl_default_runtime</exec_depend>",
        "<member_of_group>rosidl_interface_packages</member_of_group>",
        "<depend>std_msgs</depend>",
        "<depend>builtin_interfaces</depend>",
        "<build_type>ament_cmake</build_type>",
    ] {
        assert!(xml.contains(needle), "package.xml lacks {needle}");
    }
    // Every package a .msg file refers to is a dependency.
    for (name, path) in msg_files() {
        for item in parse_msg(&read(&path), PACKAGE).unwrap() {
            if let Item::Field { ros_type, .. } = item
                && let Some((pkg, _)) = ros_type.split_once('/')
                && pkg != PACKAGE
            {
                assert!(
                    xml.contains(&format!("<depend>{pkg}</depend>")),
                    "{name}.msg uses {pkg}, which package.xml does not depend on"
                );
            }
        }
    }
}

#[test]
fn the_parser_and_comparison_catch_differences() {
    let text = "\
# A header comment.

uint8 INFRARED=1  # a constant
# the stamp
std_msgs/Header header
float64[36] covariance  # trailing comment
NeighbourReading[] neighbours
string<=8 label \"x\"
float32 uncommented
";
    let items = parse_msg(text, PACKAGE).unwrap();
    assert_eq!(
        items[0],
        Item::Constant {
            ros_type: "uint8".into(),
            name: "INFRARED".into(),
            value: "1".into()
        }
    );
    assert_eq!(
        fields_of(&items),
        [
            ("header", "std_msgs/Header"),
            ("covariance", "float64[36]"),
            ("neighbours", "epuck_interfaces/NeighbourReading[]"),
            ("label", "string<=8"),
            ("uncommented", "float32"),
        ]
        .map(|(a, b)| (a.to_string(), b.to_string()))
    );
    let commented: Vec<bool> = items
        .iter()
        .filter_map(|i| match i {
            Item::Field { commented, .. } => Some(*commented),
            _ => None,
        })
        .collect();
    assert_eq!(commented, [true, true, false, false, false]);
    assert!(parse_msg("float64 BadName", PACKAGE).is_err());
    assert!(parse_msg("float65 x", PACKAGE).is_err());
    assert!(parse_msg("float64[x] x", PACKAGE).is_err());
    assert!(parse_msg("lonely", PACKAGE).is_err());

    // Against the real SearchParameters: reorder, rename, retype, drop a field.
    let sample = SearchParameters {
        values: vec![0.5],
        ..Default::default()
    };
    let rust = rust_fields(&layout::fields(&sample).unwrap());
    let head = "builtin_interfaces/Time valid_from\nfloat64 duration_s\nuint64 iteration\nuint32 evaluation\nfloat64[] values\n";
    let good = format!(
        "{head}float64 step_size_m\nfloat64 rl_range_m\nfloat64 cw_limit_rad\nfloat64 ccw_limit_rad\n"
    );
    assert_eq!(
        compare(&fields_of(&parse_msg(&good, PACKAGE).unwrap()), &rust),
        Ok(())
    );
    for bad in [
        "float64 rl_range_m\nfloat64 step_size_m\nfloat64 cw_limit_rad\nfloat64 ccw_limit_rad\n",
        "float64 step_size\nfloat64 rl_range_m\nfloat64 cw_limit_rad\nfloat64 ccw_limit_rad\n",
        "float32 step_size_m\nfloat64 rl_range_m\nfloat64 cw_limit_rad\nfloat64 ccw_limit_rad\n",
        "float64 step_size_m\nfloat64 rl_range_m\nfloat64 cw_limit_rad\n",
        "float64 step_size_m\nfloat64 rl_range_m\nfloat64 cw_limit_rad\nfloat64 ccw_limit_rad\nfloat64[] values\n",
    ] {
        let bad = format!("{head}{bad}");
        assert!(
            compare(&fields_of(&parse_msg(&bad, PACKAGE).unwrap()), &rust).is_err(),
            "not caught: {bad}"
        );
    }
}
