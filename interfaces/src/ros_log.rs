//! Logging as ROS 2 nodes log (cargo feature `ros`): every record of a node goes to the
//! console (stderr, in the form our nodes always printed, `[who] warning: ...`) and to
//! `/rosout` as an `rcl_interfaces/msg/Log`, filtered by the severity level rcl's
//! `--ros-args --log-level [LOGGER:=]LEVEL` sets ([`LogSettings`], from
//! [`LogArgs`](crate::ros_args::LogArgs)).
//!
//! Why our own writer rather than ros2-client's (`NodeOptions::enable_rosout`): ros2-client
//! 0.12.1 writes `/rosout` with keep last **1** (`builtin_topics::rosout::QOS`), while Jazzy's
//! rcl uses reliable, transient local, keep last **1000**, lifespan 10 s
//! (`rmw_qos_profile_rosout_default`). With depth 1 a reliable reader that has not yet
//! acknowledged a record loses it to the next one (a burst of warnings arrives as its last
//! record), and a late joiner (`ros2 topic echo /rosout`, rqt_console) gets one record
//! instead of the last second's. [`rosout_qos`] is Jazzy's profile, which an rclpy
//! subscriber with that profile (or the default reliable one) matches; no vendored change
//! is needed for it.

use ros2_client::builtin_interfaces::Time;
use ros2_client::qos::{Durability, History};
use ros2_client::{Log, MessageTypeName, Name, Node, Publisher, QosProfile};
use serde::Serialize;

use crate::dds::{DdsError, dds};

/// rcutils' severities (the values of `rcl_interfaces/msg/Log`'s `level`). `Unset` is only
/// a threshold: a named logger set to it follows its parent, the default logger goes back
/// to `Info`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Severity {
    Unset = 0,
    Debug = 10,
    Info = 20,
    Warn = 30,
    Error = 40,
    Fatal = 50,
}

impl Severity {
    /// The names `--log-level` accepts, as rcutils spells them (case-insensitive).
    pub const NAMES: [&'static str; 6] = ["debug", "info", "warn", "error", "fatal", "unset"];

    /// The level called `name` (case-insensitive; `warning` is `warn`, as rcutils reads it).
    pub fn from_name(name: &str) -> Option<Self> {
        Some(match name.to_ascii_lowercase().as_str() {
            "unset" => Self::Unset,
            "debug" => Self::Debug,
            "info" => Self::Info,
            "warn" | "warning" => Self::Warn,
            "error" => Self::Error,
            "fatal" => Self::Fatal,
            _ => return None,
        })
    }

    /// How the console line marks a record of this level (info has no mark: our nodes'
    /// informational lines have always been `[who] text`).
    fn console_mark(self) -> &'static str {
        match self {
            Self::Unset | Self::Info => "",
            Self::Debug => "debug: ",
            Self::Warn => "warning: ",
            Self::Error => "error: ",
            Self::Fatal => "fatal: ",
        }
    }
}

/// What one node logs and where: its threshold and the two outputs. Part of every node's
/// settings, so `swarm launch` hands its own `--log-level` to the nodes it runs.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LogSettings {
    /// `--log-level` values in order (later ones win for the same logger).
    pub levels: Vec<(Option<String>, Severity)>,
    pub rosout: bool,
    pub console: bool,
}

impl Default for LogSettings {
    fn default() -> Self {
        Self::from(&crate::ros_args::LogArgs::default())
    }
}

impl From<&crate::ros_args::LogArgs> for LogSettings {
    fn from(a: &crate::ros_args::LogArgs) -> Self {
        Self {
            levels: a.levels.clone(),
            rosout: a.rosout,
            console: a.console,
        }
    }
}

impl LogSettings {
    /// Parse a list of `--log-level` values (`swarm launch --log-level`).
    pub fn with_levels(values: &[String]) -> Result<Self, String> {
        let levels = values
            .iter()
            .map(|v| crate::ros_args::LogArgs::parse_level(v))
            .collect::<Result<_, _>>()?;
        Ok(Self {
            levels,
            ..Self::default()
        })
    }

    /// The threshold of logger `logger` (e.g. `epuck_0.epuck_search`), as rcutils decides
    /// it: the level set for the logger itself, else for its nearest ancestor
    /// (`epuck_0`), else the default level, else `Info`. `Unset` on a named logger defers
    /// to its ancestors.
    pub fn threshold(&self, logger: &str) -> Severity {
        let mut best: Option<(usize, Severity)> = None;
        let mut default = None;
        for (name, level) in &self.levels {
            match name {
                None => default = Some(*level),
                Some(n) => {
                    let applies = logger == n
                        || logger
                            .strip_prefix(n.as_str())
                            .is_some_and(|rest| rest.starts_with('.'));
                    if applies && *level != Severity::Unset {
                        let depth = n.split('.').count();
                        if best.is_none_or(|(d, _)| depth >= d) {
                            best = Some((depth, *level));
                        }
                    }
                }
            }
        }
        match (best, default) {
            (Some((_, level)), _) => level,
            (None, Some(level)) if level != Severity::Unset => level,
            _ => Severity::Info,
        }
    }

    /// The `--log-level` values again (for a child process's command line).
    pub fn to_args(&self) -> Vec<String> {
        let name = |s: Severity| {
            Severity::NAMES
                .iter()
                .find(|n| Severity::from_name(n) == Some(s))
                .copied()
                .unwrap_or("info")
        };
        self.levels
            .iter()
            .map(|(logger, level)| match logger {
                Some(l) => format!("{l}:={}", name(*level)),
                None => name(*level).to_string(),
            })
            .collect()
    }
}

/// rcl's logger name of node `name` in `namespace`: the namespace's parts and the name
/// joined by dots (`/epuck_0` + `epuck_search` → `epuck_0.epuck_search`).
pub fn logger_name(namespace: &str, name: &str) -> String {
    namespace
        .split('/')
        .filter(|p| !p.is_empty())
        .chain(std::iter::once(name))
        .collect::<Vec<_>>()
        .join(".")
}

/// Jazzy's `/rosout` profile (`rmw_qos_profile_rosout_default`): reliable, transient
/// local, keep last 1000, lifespan 10 s. A full history drops the oldest record, it never
/// blocks the node.
pub fn rosout_qos() -> QosProfile {
    QosProfile {
        durability: Durability::TransientLocal,
        history: History::KeepLast { depth: 1000 },
        lifespan: Some(std::time::Duration::from_secs(10)),
        ..crate::dds::reliable(1000)
    }
}

/// One node's logger: console lines and `/rosout` records at or above its threshold.
pub struct NodeLog {
    /// The logger name (`epuck_0.epuck_search`), the `name` of its `/rosout` records.
    name: String,
    /// How console lines name the node (`/epuck_0/epuck_search`, `epuck_sim`).
    who: String,
    threshold: Severity,
    console: bool,
    rosout: Option<Publisher<Log>>,
    /// Records that could not be written to `/rosout` (counted, never logged: that could
    /// only loop).
    failed: std::cell::Cell<u64>,
}

impl NodeLog {
    /// The logger of `node`, writing console lines as `[who] ...`. Creates the node's
    /// `/rosout` writer when `settings.rosout`.
    pub fn new(node: &mut Node, who: &str, settings: &LogSettings) -> Result<Self, DdsError> {
        let fqn = node.fully_qualified_name();
        let (namespace, base) = fqn.rsplit_once('/').unwrap_or(("", &fqn));
        let name = logger_name(namespace, base);
        let rosout = if settings.rosout {
            let qos = rosout_qos();
            let topic = node
                .create_topic(
                    &Name::new("/", "rosout").map_err(dds("topic name"))?,
                    MessageTypeName::new("rcl_interfaces", "Log"),
                    &qos,
                )
                .map_err(dds("create /rosout topic"))?;
            Some(
                node.create_publisher(&topic, Some(qos))
                    .map_err(dds("create /rosout writer"))?,
            )
        } else {
            None
        };
        Ok(Self {
            threshold: settings.threshold(&name),
            name,
            who: who.to_string(),
            console: settings.console,
            rosout,
            failed: std::cell::Cell::new(0),
        })
    }

    /// A logger that writes only to the console (no node, or before it exists).
    pub fn console_only(who: &str, logger: &str, settings: &LogSettings) -> Self {
        Self {
            threshold: settings.threshold(logger),
            name: logger.to_string(),
            who: who.to_string(),
            console: settings.console,
            rosout: None,
            failed: std::cell::Cell::new(0),
        }
    }

    pub fn logger_name(&self) -> &str {
        &self.name
    }

    /// How console lines name the node.
    pub fn who(&self) -> &str {
        &self.who
    }

    /// Would a record of `level` be written anywhere?
    pub fn enabled(&self, level: Severity) -> bool {
        level != Severity::Unset
            && level >= self.threshold
            && (self.console || self.rosout.is_some())
    }

    /// `/rosout` records that could not be written so far.
    pub fn failed_records(&self) -> u64 {
        self.failed.get()
    }

    /// Log `message` at `level`; the text is made only if the record is written.
    #[track_caller]
    pub fn log(&self, level: Severity, message: impl FnOnce() -> String) {
        if !self.enabled(level) {
            return;
        }
        let text = message();
        if self.console {
            eprintln!("[{}] {}{text}", self.who, level.console_mark());
        }
        if let Some(w) = &self.rosout {
            let at = std::panic::Location::caller();
            let record = Log {
                stamp: Time::now(),
                level: level as u8,
                name: self.name.clone(),
                msg: text,
                file: at.file().to_string(),
                function: String::new(),
                line: at.line(),
            };
            if w.publish(record).is_err() {
                self.failed.set(self.failed.get() + 1);
            }
        }
    }

    #[track_caller]
    pub fn debug(&self, message: impl FnOnce() -> String) {
        self.log(Severity::Debug, message);
    }

    #[track_caller]
    pub fn info(&self, message: impl FnOnce() -> String) {
        self.log(Severity::Info, message);
    }

    #[track_caller]
    pub fn warn(&self, message: impl FnOnce() -> String) {
        self.log(Severity::Warn, message);
    }

    #[track_caller]
    pub fn error(&self, message: impl FnOnce() -> String) {
        self.log(Severity::Error, message);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ros_args::LogArgs;

    fn settings(levels: &[&str]) -> LogSettings {
        LogSettings::with_levels(&levels.iter().map(|s| s.to_string()).collect::<Vec<_>>()).unwrap()
    }

    #[test]
    fn thresholds_follow_rcutils() {
        assert_eq!(settings(&[]).threshold("epuck_sim"), Severity::Info);
        assert_eq!(settings(&["WARN"]).threshold("epuck_sim"), Severity::Warn);
        let s = settings(&["error", "epuck_0:=debug", "epuck_0.pso_adapter:=warn"]);
        assert_eq!(s.threshold("epuck_0.epuck_search"), Severity::Debug);
        assert_eq!(s.threshold("epuck_0.pso_adapter"), Severity::Warn);
        assert_eq!(s.threshold("epuck_01.epuck_search"), Severity::Error);
        assert_eq!(s.threshold("epuck_sim"), Severity::Error);
        // A named logger set to unset follows its parent; the default unset is info.
        let s = settings(&["epuck_0:=error", "epuck_0.epuck_search:=unset"]);
        assert_eq!(s.threshold("epuck_0.epuck_search"), Severity::Error);
        assert_eq!(settings(&["unset"]).threshold("x"), Severity::Info);
        // Later values win.
        assert_eq!(
            settings(&["debug", "fatal"]).threshold("x"),
            Severity::Fatal
        );
        assert_eq!(
            settings(&["epuck_0:=debug", "fatal"]).to_args(),
            ["epuck_0:=debug", "fatal"]
        );
    }

    #[test]
    fn unknown_levels_and_logger_names_are_errors_naming_them() {
        let e = LogArgs::parse_level("verbose").unwrap_err();
        assert!(e.contains("\"verbose\""), "{e}");
        let e = LogArgs::parse_level("epuck_0.epuck_search:=loud").unwrap_err();
        assert!(e.contains("\"loud\""), "{e}");
        assert!(LogArgs::parse_level("a..b:=info").is_err());
        assert!(LogArgs::parse_level(":=info").is_err());
        assert_eq!(
            LogArgs::parse_level("epuck_3.epuck_search:=Debug").unwrap(),
            (Some("epuck_3.epuck_search".into()), Severity::Debug)
        );
    }

    #[test]
    fn logger_names_are_rcls() {
        assert_eq!(
            logger_name("/epuck_0", "epuck_search"),
            "epuck_0.epuck_search"
        );
        assert_eq!(logger_name("/", "epuck_sim"), "epuck_sim");
        assert_eq!(logger_name("/a/b/", "n"), "a.b.n");
    }
}
