//! The six rcl_interfaces parameter services of one node and its `/parameter_events`,
//! served from a [`ParameterTable`] in a local task of their own.

use std::cell::RefCell;
use std::collections::VecDeque;
use std::rc::Rc;

use futures::StreamExt;
use ros2_client::builtin_interfaces::Time;
use ros2_client::parameters::raw;
use ros2_client::qos::{Durability, History};
use ros2_client::rcl_interfaces as rcl;
use ros2_client::service::{Server, ServiceMapping};
use ros2_client::{Name, Node, ParameterValue, Publisher, QosProfile, ServiceTypeName};

use super::ParameterTable;
use crate::dds::{DdsError, WarnCounter, dds};
use crate::ros_log::NodeLog;

/// QoS of the service endpoints: rmw's `rmw_qos_profile_services_default` (reliable,
/// volatile, keep last 10), what rclpy's parameter clients use.
fn service_qos() -> QosProfile {
    crate::dds::reliable(10)
}

/// Jazzy's `/parameter_events` profile (`rmw_qos_profile_parameter_events`): reliable,
/// volatile, keep last 1000.
fn events_qos() -> QosProfile {
    QosProfile {
        durability: Durability::Volatile,
        history: History::KeepLast { depth: 1000 },
        ..crate::dds::reliable(1000)
    }
}

/// A node's parameters as its loop and its services share them (one thread: the node's
/// `LocalSet`).
pub struct NodeParameters {
    table: RefCell<ParameterTable>,
    /// `/parameter_events` (none when the services are off).
    events: Option<Publisher<raw::ParameterEvent>>,
    node: String,
    /// Values the services accepted, for the node to apply.
    changes: RefCell<VecDeque<(String, ParameterValue)>>,
}

type Srv<Q, A> = Server<Q, A>;

/// The six services of one node.
struct Servers {
    list: Srv<rcl::ListParametersRequest, rcl::ListParametersResponse>,
    get: Srv<rcl::GetParametersRequest, rcl::GetParametersResponse>,
    types: Srv<rcl::GetParameterTypesRequest, rcl::GetParameterTypesResponse>,
    set: Srv<rcl::SetParametersRequest, rcl::SetParametersResponse>,
    set_atomically: Srv<rcl::SetParametersRequest, rcl::SetParametersAtomicallyResponse>,
    describe: Srv<rcl::DescribeParametersRequest, rcl::DescribeParametersResponse>,
}

/// The local task serving a node's parameter services; it ends when this is dropped (the
/// node's run ended, or its task was aborted), so no service outlives its node.
pub struct ServicesTask(Option<tokio::task::JoinHandle<()>>);

impl Drop for ServicesTask {
    fn drop(&mut self) {
        if let Some(t) = self.0.take() {
            t.abort();
        }
    }
}

fn server<Q, A>(node: &mut Node, base: &str, type_base: &str) -> Result<Srv<Q, A>, DdsError>
where
    Q: ros2_client::Message + Clone + 'static,
    A: ros2_client::Message + 'static,
{
    let fqn = node.fully_qualified_name();
    node.create_server(
        ServiceMapping::Enhanced,
        &Name::new(&fqn, base).map_err(dds("service name"))?,
        &ServiceTypeName::new("rcl_interfaces", type_base),
        service_qos(),
        service_qos(),
    )
    .map_err(dds("create parameter service"))
}

impl NodeParameters {
    /// `node`'s parameters `table`; with `serve`, its six parameter services (12 DDS
    /// endpoints) and, if any parameter is writable, a `/parameter_events` writer, served by
    /// the returned task until it is dropped. Needs a tokio `LocalSet`. `log` names the node in the services'
    /// warnings (requests that do not decode, answers that cannot be written).
    pub fn start(
        node: &mut Node,
        table: ParameterTable,
        serve: bool,
        log: Rc<NodeLog>,
    ) -> Result<(Rc<Self>, ServicesTask), DdsError> {
        let fqn = node.fully_qualified_name();
        if !serve {
            let me = Rc::new(Self {
                table: RefCell::new(table),
                events: None,
                node: fqn,
                changes: RefCell::default(),
            });
            return Ok((me, ServicesTask(None)));
        }
        // A node whose parameters are all read-only never changes one, so it has no events
        // to publish and needs no writer for them (one endpoint less).
        let events = if table.entries.values().any(|d| !d.read_only) {
            let topic = node
                .create_topic(
                    &Name::new("/", "parameter_events").map_err(dds("topic name"))?,
                    ros2_client::MessageTypeName::new("rcl_interfaces", "ParameterEvent"),
                    &events_qos(),
                )
                .map_err(dds("create /parameter_events topic"))?;
            Some(
                node.create_publisher(&topic, Some(events_qos()))
                    .map_err(dds("create /parameter_events writer"))?,
            )
        } else {
            None
        };
        let servers = Servers {
            list: server(node, "list_parameters", "ListParameters")?,
            get: server(node, "get_parameters", "GetParameters")?,
            types: server(node, "get_parameter_types", "GetParameterTypes")?,
            set: server(node, "set_parameters", "SetParameters")?,
            set_atomically: server(node, "set_parameters_atomically", "SetParametersAtomically")?,
            describe: server(node, "describe_parameters", "DescribeParameters")?,
        };
        let me = Rc::new(Self {
            table: RefCell::new(table),
            events,
            node: fqn,
            changes: RefCell::default(),
        });
        let task = tokio::task::spawn_local(serve_requests(Rc::clone(&me), servers, log));
        Ok((me, ServicesTask(Some(task))))
    }

    /// The current value of `name`.
    pub fn get(&self, name: &str) -> Option<ParameterValue> {
        self.table.borrow().value(name).cloned()
    }

    /// The values the services accepted since the last call, oldest first, for the node to
    /// apply.
    pub fn take_changes(&self) -> Vec<(String, ParameterValue)> {
        self.changes.borrow_mut().drain(..).collect()
    }

    /// The node itself sets `name` (e.g. to the value in force), bypassing the rules for
    /// outside changes; published on `/parameter_events` if it changed.
    pub fn reflect(&self, name: &str, value: ParameterValue) {
        let before = self.table.borrow_mut().store(name, value.clone());
        if before.is_some_and(|b| b != value) {
            self.publish_changed(vec![(name.to_string(), value)]);
        }
    }

    /// `set_parameters`: each parameter on its own.
    fn set(&self, params: Vec<raw::Parameter>) -> Vec<raw::SetParametersResult> {
        let mut results = Vec::with_capacity(params.len());
        let mut changed = Vec::new();
        for p in params {
            let name = p.name.clone();
            let checked = self.table.borrow().check(&name, p.value.into());
            results.push(match checked {
                Ok(v) => {
                    self.table.borrow_mut().store(&name, v.clone());
                    self.changes
                        .borrow_mut()
                        .push_back((name.clone(), v.clone()));
                    changed.push((name, v));
                    raw::SetParametersResult {
                        successful: true,
                        reason: String::new(),
                    }
                }
                Err(reason) => raw::SetParametersResult {
                    successful: false,
                    reason,
                },
            });
        }
        self.publish_changed(changed);
        results
    }

    /// `set_parameters_atomically`: all or none.
    fn set_atomically(&self, params: Vec<raw::Parameter>) -> raw::SetParametersResult {
        let checked: Result<Vec<(String, ParameterValue)>, String> = {
            let t = self.table.borrow();
            params
                .into_iter()
                .map(|p| t.check(&p.name, p.value.into()).map(|v| (p.name, v)))
                .collect()
        };
        match checked {
            Ok(values) => {
                for (n, v) in &values {
                    self.table.borrow_mut().store(n, v.clone());
                    self.changes.borrow_mut().push_back((n.clone(), v.clone()));
                }
                self.publish_changed(values);
                raw::SetParametersResult {
                    successful: true,
                    reason: String::new(),
                }
            }
            Err(reason) => raw::SetParametersResult {
                successful: false,
                reason,
            },
        }
    }

    fn publish_changed(&self, changed: Vec<(String, ParameterValue)>) {
        let Some(w) = &self.events else { return };
        if changed.is_empty() {
            return;
        }
        let event = raw::ParameterEvent {
            stamp: Time::now(),
            node: self.node.clone(),
            new_parameters: vec![],
            changed_parameters: changed
                .into_iter()
                .map(|(name, value)| raw::Parameter {
                    name,
                    value: value.into(),
                })
                .collect(),
            deleted_parameters: vec![],
        };
        // A full send window drops the event; the value is set all the same.
        let _ = w.publish(event);
    }
}

/// Answer `servers`' requests from `params` until the task is aborted.
async fn serve_requests(params: Rc<NodeParameters>, s: Servers, log: Rc<NodeLog>) {
    let mut bad = WarnCounter::default();
    let mut failed = WarnCounter::default();
    let mut list = s.list.receive_request_stream();
    let mut get = s.get.receive_request_stream();
    let mut types = s.types.receive_request_stream();
    let mut set = s.set.receive_request_stream();
    let mut atomic = s.set_atomically.receive_request_stream();
    let mut describe = s.describe.receive_request_stream();
    macro_rules! answer {
        ($server:expr, $id:expr, $response:expr, $what:literal) => {
            if let Err(e) = $server.async_send_response($id, $response).await {
                failed.warn(&log, || format!("{} answer not sent: {e:?}", $what));
            }
        };
    }
    loop {
        tokio::select! {
            Some(r) = list.next() => match r {
                Ok((id, q)) => {
                    let result = params.table.borrow().list(&q.prefixes, q.depth);
                    answer!(s.list, id, rcl::ListParametersResponse { result }, "list_parameters");
                }
                Err(e) => bad.warn(&log, || format!("list_parameters request dropped: {e}")),
            },
            Some(r) = get.next() => match r {
                Ok((id, q)) => {
                    let values = params.table.borrow().get(&q.names);
                    answer!(s.get, id, rcl::GetParametersResponse { values }, "get_parameters");
                }
                Err(e) => bad.warn(&log, || format!("get_parameters request dropped: {e}")),
            },
            Some(r) = types.next() => match r {
                Ok((id, q)) => {
                    let values = params.table.borrow().types(&q.names);
                    answer!(s.types, id, rcl::GetParameterTypesResponse { values }, "get_parameter_types");
                }
                Err(e) => bad.warn(&log, || format!("get_parameter_types request dropped: {e}")),
            },
            Some(r) = set.next() => match r {
                Ok((id, q)) => {
                    let results = params.set(q.parameter.clone());
                    for (p, r) in q.parameter.iter().zip(&results) {
                        if r.successful {
                            log.info(|| format!("parameter {} set", p.name));
                        } else {
                            log.warn(|| format!("set_parameters refused: {}", r.reason));
                        }
                    }
                    answer!(s.set, id, rcl::SetParametersResponse { results }, "set_parameters");
                }
                Err(e) => bad.warn(&log, || format!("set_parameters request dropped: {e}")),
            },
            Some(r) = atomic.next() => match r {
                Ok((id, q)) => {
                    let result = params.set_atomically(q.parameter);
                    if !result.successful {
                        log.warn(|| format!("set_parameters_atomically refused: {}", result.reason));
                    }
                    answer!(s.set_atomically, id, rcl::SetParametersAtomicallyResponse { result }, "set_parameters_atomically");
                }
                Err(e) => bad.warn(&log, || format!("set_parameters_atomically request dropped: {e}")),
            },
            Some(r) = describe.next() => match r {
                Ok((id, q)) => {
                    let values = params.table.borrow().describe(&q.names);
                    answer!(s.describe, id, rcl::DescribeParametersResponse { values }, "describe_parameters");
                }
                Err(e) => bad.warn(&log, || format!("describe_parameters request dropped: {e}")),
            },
            else => break,
        }
    }
}
