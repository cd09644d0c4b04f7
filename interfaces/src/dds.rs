//! What every node's DDS shell shares (cargo feature `ros`): QoS profiles, topic and
//! endpoint creation for our message types, the error type, rate-limited warnings, the
//! node with its log and parameters every shell starts from ([`NodeBase`]), and every node
//! binary's `main` ([`node_main`]: [`resolve_main`], then [`serve`]).

use std::rc::Rc;

use ros2_client::qos::{Durability, History, Liveliness, Reliability, WhenFull};
use ros2_client::{MessageTypeName, Name, Node, Publisher, QosProfile, Subscription};
use serde::Serialize;
use serde::de::DeserializeOwned;

use crate::msg::RosMessageType;
use crate::node_settings::NodeSettings;
use crate::ros_log::NodeLog;
use crate::ros_params::{NodeParameters, ServicesTask};

/// Why a node could not start or run. One rule for every node: what ros2-client or rustdds
/// refused is [`Self::Dds`]; what the node itself refused, its settings or its core, is
/// [`Self::Node`].
#[derive(Debug, thiserror::Error)]
pub enum DdsError {
    /// A DDS entity could not be made or used (participant, node, topic, endpoint).
    #[error("DDS: {0}")]
    Dds(String),
    /// The node's settings or its core refused to go on (a parameter table that cannot be
    /// made, a world that cannot be built or step, a controller or an adapter that cannot
    /// start or lost its state): a bug or a setting the checks missed, never a peer's
    /// message.
    #[error("{0}")]
    Node(String),
}

/// DDS participants one host can hold in one domain: RTPS's default port mapping (spec 2.5,
/// 9.6.2.3: ports 7400 + 250·domain + 10 + 2·participant id) leaves room for participant
/// ids 0 to 119 before the next domain's ports, and rustdds tries no more ("Could not find
/// free ParticipantId").
pub const MAX_PARTICIPANTS_PER_DOMAIN: usize = 120;

/// Wraps a ros2-client error with what was being done.
pub fn dds<E: std::fmt::Debug>(what: &str) -> impl FnOnce(E) -> DdsError + '_ {
    move |e| DdsError::Dds(format!("{what}: {e:?}"))
}

/// Reliable, volatile, keep last `depth`: rclpy's default profile (depth 10). A reliable
/// writer serves reliable and best-effort readers alike. A full send window fails the write
/// at once (the caller counts it) instead of blocking the node.
pub fn reliable(depth: usize) -> QosProfile {
    QosProfile {
        reliability: Reliability::Reliable {
            when_full: WhenFull::Fail,
        },
        durability: Durability::Volatile,
        history: History::KeepLast { depth },
        deadline: None,
        lifespan: None,
        liveliness: Liveliness::Automatic,
        liveliness_lease: None,
    }
}

/// [`reliable`] for readers: a full reader queue keeps the writer waiting briefly (the DDS
/// default) rather than dropping samples.
pub fn reliable_reader(depth: usize) -> QosProfile {
    QosProfile {
        reliability: Reliability::Reliable {
            when_full: WhenFull::DEFAULT,
        },
        ..reliable(depth)
    }
}

/// Reliable, transient local, keep last 1 (ROS's "latched" topics): a reader that matches
/// late still gets the last sample. For state that is published rarely and must not be
/// missed at start-up (an adapter's parameter assignment).
pub fn latched() -> QosProfile {
    QosProfile {
        durability: Durability::TransientLocal,
        history: History::KeepLast { depth: 1 },
        ..reliable_reader(1)
    }
}

/// Best effort, volatile, keep last `depth`: matches reliable and best-effort writers, and
/// sends no acknowledgements. Between endpoints of one participant (one process) nothing is
/// lost in practice and it cuts the DDS traffic of a lockstep step; across processes
/// samples sent before the reader has matched the writer are lost, so only the
/// one-process launch uses it (BENCHMARKS.md).
pub fn best_effort_reader(depth: usize) -> QosProfile {
    QosProfile {
        reliability: Reliability::BestEffort,
        ..reliable(depth)
    }
}

/// [`best_effort_reader`] if `best_effort`, else [`reliable_reader`].
pub fn input_reader(best_effort: bool, depth: usize) -> QosProfile {
    if best_effort {
        best_effort_reader(depth)
    } else {
        reliable_reader(depth)
    }
}

pub fn type_name<M: RosMessageType>() -> MessageTypeName {
    MessageTypeName::new(M::PACKAGE, M::NAME)
}

/// A publisher of `M` on `<namespace>/<base>`.
pub fn publisher<M: RosMessageType + Serialize>(
    node: &mut Node,
    namespace: &str,
    base: &str,
    qos: &QosProfile,
) -> Result<Publisher<M>, DdsError> {
    let name = Name::new(namespace, base).map_err(dds("topic name"))?;
    let topic = node
        .create_topic(&name, type_name::<M>(), qos)
        .map_err(dds("create topic"))?;
    node.create_publisher(&topic, Some(qos.clone()))
        .map_err(dds("create publisher"))
}

/// A subscription to `M` on `<namespace>/<base>`.
pub fn subscription<M: RosMessageType + DeserializeOwned + 'static>(
    node: &mut Node,
    namespace: &str,
    base: &str,
    qos: &QosProfile,
) -> Result<Subscription<M>, DdsError> {
    let name = Name::new(namespace, base).map_err(dds("topic name"))?;
    let topic = node
        .create_topic(&name, type_name::<M>(), qos)
        .map_err(dds("create topic"))?;
    node.create_subscription(&topic, Some(qos.clone()))
        .map_err(dds("create subscription"))
}

/// A node of ours: ros2-client's own `/rosout` writer and parameter services off (ours are
/// [`crate::ros_log`] and [`crate::ros_params`]), and the graph's `ros_discovery_info` not
/// broadcast for every endpoint the node goes on to create: call [`announce`] once they
/// all exist. Each broadcast carries every node and endpoint of the participant, so one
/// per endpoint made a launch's start quadratic in its endpoints (BENCHMARKS.md,
/// "Parameter services and /rosout"; the ros2-client patch in
/// `third_party/ros2-client/PATCHED.md`).
pub fn node(context: &ros2_client::Context, namespace: &str, name: &str) -> Result<Node, DdsError> {
    let mut node = context
        .new_node(
            ros2_client::NodeName::new(namespace, name).map_err(dds("node name"))?,
            ros2_client::NodeOptions::new()
                .enable_rosout(false)
                .start_parameter_services(false),
        )
        .map_err(dds("create node"))?;
    node.suppress_node_info_updates(true);
    Ok(node)
}

/// Tell the ROS 2 graph about every endpoint `node` ([`node`]) has created so far, at once.
pub fn announce(node: &mut Node) {
    node.suppress_node_info_updates(false);
}

/// What every node's shell starts from, made in the same order for all four: the node
/// ([`node`], `settings`' namespace and name), its logger ([`NodeLog`]: console lines and
/// `/rosout` at the `--log-level` of its settings) and its ROS parameters
/// ([`NodeParameters`]: the settings' table, with the parameter services unless the
/// settings turn them off). The shell then makes its endpoints on [`Self::node`] and
/// calls [`announce`].
pub struct NodeBase {
    pub log: Rc<NodeLog>,
    /// The parameters the services and the node share ([`NodeParameters::take_changes`],
    /// [`NodeParameters::reflect`]).
    pub parameters: Rc<NodeParameters>,
    /// Serves the parameter services while the node runs.
    _services: ServicesTask,
    /// Last: dropped after everything made from it (a shell keeps its `NodeBase` as the
    /// last field of its endpoints, for the same reason).
    pub node: Node,
}

impl NodeBase {
    /// The node of `settings` in `context`. Needs a tokio `LocalSet` (the services run in a
    /// local task). A parameter table that cannot be made is [`DdsError::Node`].
    pub fn start<S: NodeSettings>(
        context: &ros2_client::Context,
        settings: &S,
    ) -> Result<Self, DdsError> {
        let table = settings.ros_parameters().map_err(DdsError::Node)?;
        let namespace = settings.namespace();
        let mut node = node(context, namespace, S::NODE_NAME)?;
        let log = Rc::new(NodeLog::new(
            &mut node,
            &console_name(namespace, S::NODE_NAME),
            &settings.ros_options().log,
        )?);
        let (parameters, services) = NodeParameters::start(
            &mut node,
            table,
            settings.parameter_services(),
            Rc::clone(&log),
        )?;
        Ok(Self {
            log,
            parameters,
            _services: services,
            node,
        })
    }
}

/// How a node's console lines name it: `namespace/name` (`/epuck_7/epuck_search`), or the
/// bare name in the root namespace (`epuck_sim`).
pub fn console_name(namespace: &str, name: &str) -> String {
    if namespace.trim_matches('/').is_empty() {
        name.to_string()
    } else {
        format!("{namespace}/{name}")
    }
}

/// Rate-limited warnings (a stranger's flood must not flood the log): the first `LIMIT` of
/// a kind are logged, then every `EVERY`-th with the count so far; all are counted.
#[derive(Debug, Clone, Default)]
pub struct WarnCounter {
    pub count: u64,
}

impl WarnCounter {
    pub const LIMIT: u64 = 10;
    pub const EVERY: u64 = 1000;

    /// Is the `count`-th warning of a kind logged?
    pub fn logs(count: u64) -> bool {
        count <= Self::LIMIT || count.is_multiple_of(Self::EVERY)
    }

    pub fn warn(&mut self, log: &crate::ros_log::NodeLog, message: impl FnOnce() -> String) {
        self.count += 1;
        let n = self.count;
        if !Self::logs(n) {
            return;
        }
        log.warn(|| {
            let m = message();
            if n == Self::LIMIT {
                format!(
                    "{m} (from now on one in {} of this kind is logged)",
                    Self::EVERY
                )
            } else if n > Self::LIMIT {
                format!("{m} ({n} of this kind so far)")
            } else {
                m
            }
        });
    }
}

/// SIGINT / SIGTERM: the first calls `first` (stop cleanly), a second exits at once with
/// 130. A handler that cannot be installed is reported, not fatal. Every binary of the
/// project stops this way.
pub fn on_interrupt(exe: &str, first: impl Fn() + Send + 'static) {
    let armed = std::sync::atomic::AtomicBool::new(true);
    if let Err(e) = ctrlc::set_handler(move || {
        if !armed.swap(false, std::sync::atomic::Ordering::Relaxed) {
            std::process::exit(130);
        }
        first();
    }) {
        eprintln!("{exe}: cannot install the signal handler: {e}");
    }
}

/// CPU time (user + system, all threads) of this process so far, from `/proc/self/stat`
/// (Linux; assumes the usual 100 ticks per second). `None` elsewhere.
pub fn process_cpu_s() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // Fields after the parenthesised command name; utime and stime are fields 14 and 15.
    let rest = stat.get(stat.rfind(')')? + 2..)?;
    let fields: Vec<&str> = rest.split_whitespace().collect();
    let ticks: f64 = fields.get(11)?.parse::<f64>().ok()? + fields.get(12)?.parse::<f64>().ok()?;
    Some(ticks / 100.0)
}

/// Run `future` to completion on a single-threaded tokio runtime with a `LocalSet` (the
/// nodes spawn their spinners on it), on the calling thread.
pub fn block_on_local<F: std::future::Future>(future: F) -> Result<F::Output, DdsError> {
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_time()
        .build()
        .map_err(|e| DdsError::Node(format!("tokio runtime: {e}")))?;
    Ok(tokio::task::LocalSet::new().block_on(&runtime, future))
}

/// The SROS2 enclave directory a participant authenticates with, from ROS 2's environment
/// variables: `None` unless `ROS_SECURITY_ENABLE` is `true`; then the directory
/// `$ROS_SECURITY_KEYSTORE/enclaves/$ROS_SECURITY_ENCLAVE_OVERRIDE` (one enclave for every
/// participant of a process; rclpy takes it from `--ros-args --enclave` or the same
/// variable). Pure: the caller passes the variables.
pub fn security_enclave(
    enable: Option<&str>,
    keystore: Option<&str>,
    enclave: Option<&str>,
) -> Result<Option<std::path::PathBuf>, String> {
    match enable {
        None | Some("") | Some("false") => return Ok(None),
        Some("true") => {}
        Some(other) => {
            return Err(format!(
                "ROS_SECURITY_ENABLE must be true or false, got {other:?}"
            ));
        }
    }
    let keystore = keystore
        .filter(|k| !k.is_empty())
        .ok_or("ROS_SECURITY_ENABLE=true needs ROS_SECURITY_KEYSTORE (a keystore directory)")?;
    let enclave = enclave.filter(|e| !e.is_empty()).ok_or(
        "ROS_SECURITY_ENABLE=true needs ROS_SECURITY_ENCLAVE_OVERRIDE (the enclave, e.g. /swarm)",
    )?;
    let relative = enclave
        .strip_prefix('/')
        .filter(|r| {
            !r.split('/')
                .any(|part| part.is_empty() || part == ".." || part == ".")
        })
        .ok_or_else(|| {
            format!("ROS_SECURITY_ENCLAVE_OVERRIDE: {enclave:?} is not an enclave name like /swarm")
        })?;
    let dir = std::path::Path::new(keystore)
        .join("enclaves")
        .join(relative);
    if !dir.join("cert.pem").is_file() {
        return Err(format!(
            "{}: no enclave there (expected cert.pem, key.pem, governance.p7s, permissions.p7s; \
             tools/make-keystore makes them)",
            dir.display()
        ));
    }
    Ok(Some(dir))
}

/// A DDS participant on `domain_id`, secured when ROS 2's security variables say so
/// ([`security_enclave`]) and looking for peers as far as ROS 2's discovery variables say
/// ([`crate::discovery`]; a value rustdds cannot honour is an error naming it, and rcl's
/// notes are printed). Every participant of our nodes and of the launcher is made here.
pub fn new_context(domain_id: u16) -> Result<ros2_client::Context, DdsError> {
    use ros2_client::dds::rustdds::DomainParticipantBuilder;
    let var = |name| std::env::var(name).ok();
    let enclave = security_enclave(
        var("ROS_SECURITY_ENABLE").as_deref(),
        var("ROS_SECURITY_KEYSTORE").as_deref(),
        var("ROS_SECURITY_ENCLAVE_OVERRIDE").as_deref(),
    )
    .map_err(DdsError::Dds)?;
    let discovery = crate::discovery::from_environment().map_err(DdsError::Dds)?;
    for note in &discovery.notes {
        eprintln!("[dds] {note}");
    }
    #[allow(unused_mut)]
    let mut builder = DomainParticipantBuilder::new(domain_id);
    if discovery.range == crate::discovery::Range::Localhost {
        builder =
            builder.with_only_networks([std::net::IpAddr::from(std::net::Ipv4Addr::LOCALHOST)]);
    }
    if let Some(dir) = enclave {
        #[cfg(feature = "security")]
        {
            // What ros2-client's `ContextOptions::enable_security` does.
            builder = builder.builtin_security(
                ros2_client::dds::rustdds::DomainParticipantSecurityConfigFiles::with_ros_default_names(
                    dir,
                    String::new(),
                ),
            );
        }
        #[cfg(not(feature = "security"))]
        {
            return Err(DdsError::Dds(format!(
                "ROS_SECURITY_ENABLE=true (enclave {}), but this build has no DDS Security: \
                 build with --features security",
                dir.display()
            )));
        }
    }
    let participant = builder.build().map_err(dds("create DDS participant"))?;
    ros2_client::Context::from_domain_participant(participant)
        .map_err(dds("create DDS participant"))
}

/// The shared end of a node binary's `main`, once its settings are resolved: a DDS
/// participant on `domain_id`, SIGINT/SIGTERM turning `stop` true (a second signal exits at
/// once with 130), [`block_on_local`] running `run`, and the node's summary as one JSON line
/// on stderr (`[exe] done: {...}`) and, with `summary_on_stdout`, alone on stdout. `exe`
/// names the binary in messages.
pub fn serve<S, Fut>(
    exe: &str,
    domain_id: u16,
    summary_on_stdout: bool,
    run: impl FnOnce(ros2_client::Context, tokio::sync::watch::Receiver<bool>) -> Fut,
) -> std::process::ExitCode
where
    S: Serialize,
    Fut: std::future::Future<Output = Result<S, DdsError>>,
{
    use std::process::ExitCode;
    let context = match new_context(domain_id) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("{exe}: {e}");
            return ExitCode::FAILURE;
        }
    };
    let (stop_tx, stop) = tokio::sync::watch::channel(false);
    on_interrupt(exe, move || {
        let _ = stop_tx.send(true);
    });
    match block_on_local(run(context, stop)).and_then(|r| r) {
        Ok(summary) => {
            match serde_json::to_string(&summary) {
                Ok(line) => {
                    eprintln!("[{exe}] done: {line}");
                    if summary_on_stdout {
                        println!("{line}");
                    }
                }
                Err(e) => eprintln!("[{exe}] done (summary: {e})"),
            }
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("{exe}: {e}");
            ExitCode::FAILURE
        }
    }
}

/// The shared start of a node binary's `main`: split off `--ros-args`, parse the flags, and
/// make the settings with them, the ROS arguments and `ROS_DOMAIN_ID`
/// ([`NodeSettings::from_args`]). Errors are printed; `Err` carries the exit code (2).
pub fn resolve_main<S: NodeSettings>() -> Result<S, std::process::ExitCode> {
    let fail = |e: &dyn std::fmt::Display| {
        eprintln!("{}: {e}", S::EXE);
        std::process::ExitCode::from(2)
    };
    let (own, ros) = crate::ros_args::split(std::env::args_os()).map_err(|e| fail(&e))?;
    let args = <S::Args as clap::Parser>::parse_from(own);
    let domain = std::env::var("ROS_DOMAIN_ID").ok();
    S::from_args(&args, &ros, domain.as_deref()).map_err(|e| fail(&e))
}

/// A node binary's whole `main`: its settings ([`resolve_main`]), then [`serve`] running
/// `run` with them on their domain.
pub fn node_main<S, R, Fut>(
    run: impl FnOnce(ros2_client::Context, S, tokio::sync::watch::Receiver<bool>) -> Fut,
) -> std::process::ExitCode
where
    S: NodeSettings,
    R: Serialize,
    Fut: std::future::Future<Output = Result<R, DdsError>>,
{
    let settings = match resolve_main::<S>() {
        Ok(s) => s,
        Err(code) => return code,
    };
    serve(
        S::EXE,
        settings.domain_id(),
        settings.summary_on_stdout(),
        |context, stop| run(context, settings, stop),
    )
}

#[cfg(test)]
mod console_name_tests {
    use super::console_name;

    /// The names console lines have always carried: the simulator's bare, a robot's node
    /// with its namespace.
    #[test]
    fn console_lines_name_the_node_as_they_always_did() {
        assert_eq!(console_name("/", "epuck_sim"), "epuck_sim");
        assert_eq!(
            console_name("/epuck_7", "epuck_search"),
            "/epuck_7/epuck_search"
        );
        assert_eq!(
            console_name("/lab/epuck_2", "observation_relay"),
            "/lab/epuck_2/observation_relay"
        );
    }
}

#[cfg(test)]
mod security_tests {
    use super::security_enclave;

    #[test]
    fn the_enclave_comes_from_ros_2s_variables() {
        assert_eq!(security_enclave(None, None, None), Ok(None));
        assert_eq!(security_enclave(Some("false"), Some("/k"), None), Ok(None));
        let e = security_enclave(Some("yes"), None, None).unwrap_err();
        assert!(e.contains("true or false"), "{e}");
        let e = security_enclave(Some("true"), None, Some("/swarm")).unwrap_err();
        assert!(e.contains("ROS_SECURITY_KEYSTORE"), "{e}");
        let e = security_enclave(Some("true"), Some("/k"), None).unwrap_err();
        assert!(e.contains("ROS_SECURITY_ENCLAVE_OVERRIDE"), "{e}");
        for bad in ["swarm", "/../x", "/a//b", "/"] {
            let e = security_enclave(Some("true"), Some("/k"), Some(bad)).unwrap_err();
            assert!(e.contains("not an enclave name"), "{bad}: {e}");
        }
        let dir = std::env::temp_dir().join(format!("enclave-test-{}", std::process::id()));
        let enclave = dir.join("enclaves/a/b");
        std::fs::create_dir_all(&enclave).unwrap();
        let e = security_enclave(Some("true"), dir.to_str(), Some("/a/b")).unwrap_err();
        assert!(e.contains("no enclave there"), "{e}");
        std::fs::write(enclave.join("cert.pem"), "x").unwrap();
        assert_eq!(
            security_enclave(Some("true"), dir.to_str(), Some("/a/b")),
            Ok(Some(enclave))
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

/// A recorder in the node's own process (`swarm launch --record`): a node hands it every
/// message it writes on a recorded topic, as CDR bytes exactly as on the wire
/// ([`crate::cdr`]), with the sim time of the write. A node writes a topic over DDS only
/// while it has readers; recording through a tap needs no reader, so recording the 600
/// per-robot topics of a 50-robot simulator costs the serialisation, not 600 DDS writes per
/// step.
#[derive(Clone)]
pub struct Tap(std::sync::Arc<dyn TapSink>);

/// What a [`Tap`] is connected to.
pub trait TapSink: Send + Sync {
    /// The recorder's handle of `topic` (`pkg/msg/Type`, written with `qos`), or `None` if
    /// it does not record it. Asked once per topic, when the node makes its endpoints.
    fn topic(&self, name: &str, ros_type: &str, qos: &QosProfile) -> Option<TapTopic>;
    /// One message written on `topic` at sim time `sim_ns`.
    fn put(&self, topic: TapTopic, sim_ns: u64, payload: &[u8]);
}

/// A topic a [`Tap`] records.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct TapTopic(pub u32);

impl Tap {
    pub fn new(sink: std::sync::Arc<dyn TapSink>) -> Self {
        Self(sink)
    }

    /// The handle of the topic `<namespace>/<base>` of type `M`, if recorded.
    pub fn topic<M: RosMessageType>(
        &self,
        namespace: &str,
        base: &str,
        qos: &QosProfile,
    ) -> Option<TapTopic> {
        let name = if namespace.ends_with('/') {
            format!("{namespace}{base}")
        } else {
            format!("{namespace}/{base}")
        };
        let ros_type = format!("{}/msg/{}", M::PACKAGE, M::NAME);
        self.0.topic(&name, &ros_type, qos)
    }

    /// Record `message` on `topic` (nothing if `None`) at `sim_ns`.
    pub fn record<M: Serialize>(&self, topic: Option<TapTopic>, sim_ns: u64, message: &M) {
        let Some(topic) = topic else {
            return;
        };
        thread_local! {
            static BUFFER: std::cell::RefCell<Vec<u8>> = const { std::cell::RefCell::new(Vec::new()) };
        }
        BUFFER.with_borrow_mut(|buffer| match crate::cdr::serialize_into(message, buffer) {
            Ok(()) => self.0.put(topic, sim_ns, buffer),
            // Our own message types always serialise; say so loudly if one does not.
            Err(e) => eprintln!("[tap] cannot serialise a message for the recording: {e}"),
        });
    }
}

impl std::fmt::Debug for Tap {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Tap")
    }
}

impl PartialEq for Tap {
    /// The same recorder.
    fn eq(&self, other: &Self) -> bool {
        std::sync::Arc::ptr_eq(&self.0, &other.0)
    }
}

/// Nanoseconds of a message stamp (0 for a negative one).
pub fn time_ns(t: crate::msg::builtin_interfaces::Time) -> u64 {
    u64::try_from(t.sec).unwrap_or(0) * 1_000_000_000 + u64::from(t.nanosec)
}
