//! DDS Security between ros2-client participants (docs/security.md): a participant built on
//! an SROS2 enclave directory (`tools/make-keystore`), a `std_msgs/String` chatter, and
//! helpers to listen for a while.
//!
//! A secured participant is `ContextOptions::enable_security(enclave_dir, password)`, which
//! is `DomainParticipantBuilder::builtin_security(
//! DomainParticipantSecurityConfigFiles::with_ros_default_names(enclave_dir, password))`:
//! the SROS2 file names `identity_ca.cert.pem`, `cert.pem`, `key.pem`,
//! `permissions_ca.cert.pem`, `governance.p7s`, `permissions.p7s` in that directory.

use std::path::Path;
use std::time::{Duration, Instant};

use ros2_client::{
    Context, ContextOptions, MessageTypeName, Name, Node, NodeName, NodeOptions, Publisher,
    QosProfile, Subscription,
};
use serde::{Deserialize, Serialize};

/// `std_msgs/msg/String` (DDS type `std_msgs::msg::dds_::String_`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StringMsg {
    pub data: String,
}

/// The ROS topic of the experiment (DDS topic `rt/secure_chatter`).
pub const TOPIC: &str = "secure_chatter";

/// Reliable, volatile, keep-last 10 on both sides (rclpy's default for depth 10).
pub fn qos() -> QosProfile {
    QosProfile::publisher_default()
}

/// A participant on `domain_id`, secured with the enclave directory `enclave` (SROS2 file
/// names, unencrypted private key) or plain with `None`.
pub fn context(domain_id: u16, enclave: Option<&Path>) -> Result<Context, String> {
    let mut options = ContextOptions::new().domain_id(domain_id);
    if let Some(dir) = enclave {
        options = options.enable_security(dir, String::new());
    }
    Context::with_options(options).map_err(|e| format!("{e:?}"))
}

pub fn node(context: &Context, name: &str) -> Result<Node, String> {
    context
        .new_node(
            NodeName::new("/", name).map_err(|e| format!("{e:?}"))?,
            NodeOptions::new().enable_rosout(false),
        )
        .map_err(|e| format!("{e:?}"))
}

fn topic(node: &Node) -> Result<rustdds::Topic, String> {
    node.create_topic(
        &Name::new("/", TOPIC).map_err(|e| format!("{e:?}"))?,
        MessageTypeName::new("std_msgs", "String"),
        &qos(),
    )
    .map_err(|e| format!("{e:?}"))
}

pub fn publisher(node: &mut Node) -> Result<Publisher<StringMsg>, String> {
    let t = topic(node)?;
    node.create_publisher(&t, Some(qos()))
        .map_err(|e| format!("{e:?}"))
}

pub fn subscription(node: &mut Node) -> Result<Subscription<StringMsg>, String> {
    let t = topic(node)?;
    node.create_subscription(&t, Some(qos()))
        .map_err(|e| format!("{e:?}"))
}

/// Every sample `sub` has now (non-blocking).
pub fn drain(sub: &Subscription<StringMsg>) -> Vec<String> {
    let mut out = Vec::new();
    while let Ok(Some((m, _))) = sub.take() {
        out.push(m.data);
    }
    out
}

/// Poll `sub` every 10 ms until `until` says stop (given everything received so far) or
/// `timeout` passes; returns everything received.
pub fn listen(
    sub: &Subscription<StringMsg>,
    timeout: Duration,
    mut until: impl FnMut(&[String]) -> bool,
) -> Vec<String> {
    let deadline = Instant::now() + timeout;
    let mut got = Vec::new();
    loop {
        got.extend(drain(sub));
        if until(&got) || Instant::now() >= deadline {
            return got;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// A minimal stderr logger for rustdds's `log` records, at the level named by the
/// environment variable `DDS_SECURITY_LOG` (error, warn, info, debug, trace; default off:
/// the rejected unauthenticated traffic is logged as rustdds ERRORs).
pub fn init_log() {
    struct Stderr;
    impl log::Log for Stderr {
        fn enabled(&self, m: &log::Metadata) -> bool {
            m.level() <= log::max_level()
        }
        fn log(&self, r: &log::Record) {
            if self.enabled(r.metadata()) {
                eprintln!("[{} {}] {}", r.level(), r.target(), r.args());
            }
        }
        fn flush(&self) {}
    }
    static LOGGER: Stderr = Stderr;
    let level = std::env::var("DDS_SECURITY_LOG")
        .ok()
        .and_then(|l| l.parse().ok())
        .unwrap_or(log::LevelFilter::Off);
    if log::set_logger(&LOGGER).is_ok() {
        log::set_max_level(level);
    }
}
