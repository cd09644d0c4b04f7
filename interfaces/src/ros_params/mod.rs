//! ROS parameters for every node of the project (cargo feature `ros`): a node declares its
//! settings as a [`ParameterTable`] (each with a descriptor: description, read-only flag,
//! range) and [`NodeParameters::start`] serves rcl_interfaces' six parameter services
//! (`<node>/list_parameters`, `get_parameters`, `get_parameter_types`, `set_parameters`,
//! `set_parameters_atomically`, `describe_parameters`) and publishes `/parameter_events`,
//! as `ros2 param list|get|describe|set` and rclpy's parameter clients expect.
//!
//! Why our own services rather than ros2-client's: ros2-client 0.12.1 answers
//! `describe_parameters` with `ParameterDescriptor::from_value` (description "(description
//! missing, not implemented)", never read-only, no ranges; `third_party/ros2-client/src/
//! parameters.rs`), and it serves them only from its `Spinner`, which also creates a
//! `/clock` reader and a `ros_discovery_info` reader per node (every `/clock` sample of a
//! run would go to each of them). Everything needed is public API (`Node::create_server`,
//! the `rcl_interfaces` and `parameters::raw` types), so no change to the vendored crate
//! is needed (the house rule: vendored crates carry only patches that cannot be avoided).
//! One module serves all four node kinds, so they answer alike.
//!
//! The services run in a local task of their own ([`ServicesTask`]): it wakes only when a
//! request arrives, so a node's loop (woken every control step) never polls them. Values
//! the services accept are queued for the node ([`NodeParameters::take_changes`]); the node
//! applies them at a point of its own choosing and may write values back
//! ([`NodeParameters::reflect`], e.g. the search parameters an adapter assigned).

use std::collections::BTreeMap;

use ros2_client::ParameterValue;
use ros2_client::parameters::raw;
use ros2_client::rcl_interfaces as rcl;
use serde::Serialize;

mod services;
#[cfg(test)]
mod tests;

pub use services::{NodeParameters, ServicesTask};

/// A numeric range a parameter's value must lie in (rcl_interfaces' `FloatingPointRange` /
/// `IntegerRange`: inclusive bounds, `step` 0 for any value between them).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Range {
    None,
    Double { from: f64, to: f64, step: f64 },
    Integer { from: i64, to: i64, step: i64 },
}

impl Range {
    /// Any double in `[from, to]`.
    pub fn double(from: f64, to: f64) -> Self {
        Self::Double {
            from,
            to,
            step: 0.0,
        }
    }

    /// Any integer in `[from, to]`.
    pub fn integer(from: i64, to: i64) -> Self {
        Self::Integer { from, to, step: 0 }
    }

    /// Does `value` lie in the range, as rclcpp checks it (bounds inclusive; with a step,
    /// only `from + k * step` and `to`)? NaN never does.
    fn admits(&self, value: &ParameterValue) -> bool {
        match (self, value) {
            (Self::None, _) => true,
            (Self::Double { from, to, step }, ParameterValue::Double(v)) => {
                if !(*from <= *v && *v <= *to) {
                    return false;
                }
                if *step <= 0.0 || v == to {
                    return true;
                }
                let k = (v - from) / step;
                (k - k.round()).abs() <= 1e-9 * k.abs().max(1.0)
            }
            (Self::Integer { from, to, step }, ParameterValue::Integer(v)) => {
                *from <= *v && *v <= *to && (*step <= 0 || *v == *to || (v - from) % step == 0)
            }
            _ => false,
        }
    }

    fn describe(&self) -> String {
        match self {
            Self::None => String::new(),
            Self::Double { from, to, step } if *step > 0.0 => {
                format!("[{from}, {to}] in steps of {step}")
            }
            Self::Double { from, to, .. } => format!("[{from}, {to}]"),
            Self::Integer { from, to, step } if *step > 0 => {
                format!("[{from}, {to}] in steps of {step}")
            }
            Self::Integer { from, to, .. } => format!("[{from}, {to}]"),
        }
    }
}

/// One declared parameter: its value and its descriptor.
#[derive(Debug, Clone, PartialEq)]
pub struct Declared {
    pub name: String,
    pub value: ParameterValue,
    pub description: String,
    /// Plain-language constraints a range cannot say (e.g. "> 0").
    pub additional_constraints: String,
    /// The node does not support changing it while it runs.
    pub read_only: bool,
    pub range: Range,
}

impl Declared {
    /// A parameter the node does not let anyone change while it runs.
    pub fn read_only(name: &str, value: ParameterValue, description: &str) -> Self {
        Self {
            name: name.to_string(),
            value,
            description: description.to_string(),
            additional_constraints: String::new(),
            read_only: true,
            range: Range::None,
        }
    }

    /// A parameter `set_parameters` may change.
    pub fn writable(name: &str, value: ParameterValue, description: &str) -> Self {
        Self {
            read_only: false,
            ..Self::read_only(name, value, description)
        }
    }

    pub fn with_range(mut self, range: Range) -> Self {
        self.range = range;
        self
    }

    pub fn with_constraints(mut self, text: &str) -> Self {
        self.additional_constraints = text.to_string();
        self
    }

    fn descriptor(&self) -> raw::ParameterDescriptor {
        let (floating_point_range, integer_range) = match self.range {
            Range::None => (vec![], vec![]),
            Range::Double { from, to, step } => (
                vec![raw::FloatingPointRange {
                    from_value: from,
                    to_value: to,
                    step,
                }],
                vec![],
            ),
            Range::Integer { from, to, step } => (
                vec![],
                vec![raw::IntegerRange {
                    from_value: from,
                    to_value: to,
                    step,
                }],
            ),
        };
        raw::ParameterDescriptor {
            name: self.name.clone(),
            r#type: ParameterValue::to_parameter_type_raw(&self.value),
            description: self.description.clone(),
            additional_constraints: self.additional_constraints.clone(),
            read_only: self.read_only,
            dynamic_typing: false,
            floating_point_range,
            integer_range,
        }
    }
}

/// A node's own check of a new value (beyond type, range and read-only), e.g. the search
/// parameters' [`SearchParams::validate`](crate::config::SearchParams::validate).
pub type Validator = Box<dyn Fn(&str, &ParameterValue) -> Result<(), String>>;

/// A node's parameters and the rules for changing them; pure (no DDS), so the rules are
/// unit-tested here and every node answers alike.
pub struct ParameterTable {
    entries: BTreeMap<String, Declared>,
    validator: Option<Validator>,
}

impl std::fmt::Debug for ParameterTable {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ParameterTable")
            .field("entries", &self.entries)
            .finish_non_exhaustive()
    }
}

/// rcl's parameter name rule, as `ros2 param` uses names: dot-separated tokens of letters,
/// digits and underscores, not starting with a digit.
fn valid_name(name: &str) -> bool {
    !name.is_empty()
        && name.split('.').all(|t| {
            !t.is_empty()
                && !t.starts_with(|c: char| c.is_ascii_digit())
                && t.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
        })
}

fn type_name(v: &ParameterValue) -> &'static str {
    match v {
        ParameterValue::NotSet => "not set",
        ParameterValue::Boolean(_) => "a bool",
        ParameterValue::Integer(_) => "an integer",
        ParameterValue::Double(_) => "a double",
        ParameterValue::String(_) => "a string",
        ParameterValue::ByteArray(_) => "a byte array",
        ParameterValue::BooleanArray(_) => "a bool array",
        ParameterValue::IntegerArray(_) => "an integer array",
        ParameterValue::DoubleArray(_) => "a double array",
        ParameterValue::StringArray(_) => "a string array",
    }
}

impl ParameterTable {
    /// The table of `declared`. Refused: a name declared twice, a name `ros2 param` cannot
    /// address, a value outside its own range (a bug in the node's declaration).
    pub fn new(declared: Vec<Declared>) -> Result<Self, String> {
        let mut entries = BTreeMap::new();
        for d in declared {
            if !valid_name(&d.name) {
                return Err(format!("{:?} is not a valid ROS parameter name", d.name));
            }
            if !d.range.admits(&d.value) && d.range != Range::None {
                return Err(format!(
                    "parameter {}: its value {:?} is outside its range {}",
                    d.name,
                    d.value,
                    d.range.describe()
                ));
            }
            if entries.contains_key(&d.name) {
                return Err(format!("parameter {} declared twice", d.name));
            }
            entries.insert(d.name.clone(), d);
        }
        Ok(Self {
            entries,
            validator: None,
        })
    }

    /// The node's own check of new values of its writable parameters.
    pub fn with_validator(mut self, validator: Validator) -> Self {
        self.validator = Some(validator);
        self
    }

    pub fn len(&self) -> usize {
        self.entries.len()
    }

    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    pub fn value(&self, name: &str) -> Option<&ParameterValue> {
        self.entries.get(name).map(|d| &d.value)
    }

    pub fn declared(&self, name: &str) -> Option<&Declared> {
        self.entries.get(name)
    }

    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.entries.keys().map(String::as_str)
    }

    /// `list_parameters` as rclcpp answers it: with no prefixes, the names with fewer than
    /// `depth` separators (`depth` 0: all); otherwise the names equal to a prefix or under
    /// `prefix.` within `depth` more levels. `prefixes` of the result: the namespaces (up to
    /// the last `.`) of the names listed.
    pub fn list(&self, prefixes: &[String], depth: u64) -> rcl::ListParametersResult {
        let within = |rest: &str| depth == 0 || (rest.matches('.').count() as u64) < depth;
        let mut result = rcl::ListParametersResult {
            names: vec![],
            prefixes: vec![],
        };
        for name in self.entries.keys() {
            let listed = if prefixes.is_empty() {
                within(name)
            } else {
                prefixes.iter().any(|p| {
                    name == p
                        || name
                            .strip_prefix(p.as_str())
                            .and_then(|r| r.strip_prefix('.'))
                            .is_some_and(within)
                })
            };
            if listed {
                result.names.push(name.clone());
                if let Some((ns, _)) = name.rsplit_once('.')
                    && !result.prefixes.iter().any(|p| p == ns)
                {
                    result.prefixes.push(ns.to_string());
                }
            }
        }
        result
    }

    /// `get_parameters`: the values of `names`, `NOT_SET` for names not declared.
    pub fn get(&self, names: &[String]) -> Vec<raw::ParameterValue> {
        names
            .iter()
            .map(|n| {
                self.value(n)
                    .cloned()
                    .unwrap_or(ParameterValue::NotSet)
                    .into()
            })
            .collect()
    }

    /// `get_parameter_types`: `ParameterType` codes, `NOT_SET` (0) for names not declared.
    pub fn types(&self, names: &[String]) -> Vec<u8> {
        names
            .iter()
            .map(|n| {
                self.value(n)
                    .map_or(0, ParameterValue::to_parameter_type_raw)
            })
            .collect()
    }

    /// `describe_parameters`: every descriptor; a name not declared gets one with type
    /// `NOT_SET` that says so.
    pub fn describe(&self, names: &[String]) -> Vec<raw::ParameterDescriptor> {
        names
            .iter()
            .map(|n| match self.entries.get(n) {
                Some(d) => d.descriptor(),
                None => raw::ParameterDescriptor {
                    name: n.clone(),
                    r#type: 0,
                    description: "not declared by this node".into(),
                    additional_constraints: String::new(),
                    read_only: true,
                    dynamic_typing: false,
                    floating_point_range: vec![],
                    integer_range: vec![],
                },
            })
            .collect()
    }

    /// The value `set_parameters` would store for `name`, or why it refuses: not declared,
    /// read-only, another type, outside the range, or refused by the node's validator. An
    /// integer for a double parameter is taken as that double (`ros2 param set x 1` sends
    /// an integer; rclcpp would refuse it).
    pub fn check(&self, name: &str, value: ParameterValue) -> Result<ParameterValue, String> {
        let d = self
            .entries
            .get(name)
            .ok_or_else(|| format!("parameter {name:?} is not declared by this node"))?;
        if d.read_only {
            return Err(format!(
                "parameter {name} is read-only: this node cannot change it while it runs \
                 (set it with the node's flags or --config at start-up)"
            ));
        }
        let value = match (&d.value, value) {
            (ParameterValue::Double(_), ParameterValue::Integer(i)) => {
                ParameterValue::Double(i as f64)
            }
            (_, v) => v,
        };
        if std::mem::discriminant(&d.value) != std::mem::discriminant(&value) {
            return Err(format!(
                "parameter {name} is {}, not {}",
                type_name(&d.value),
                type_name(&value)
            ));
        }
        if let ParameterValue::Double(v) = value
            && !v.is_finite()
        {
            return Err(format!("parameter {name} must be a finite number, got {v}"));
        }
        if !d.range.admits(&value) {
            return Err(format!(
                "parameter {name} must be in {}, got {value:?}",
                d.range.describe()
            ));
        }
        if let Some(check) = &self.validator {
            check(name, &value)?;
        }
        Ok(value)
    }

    /// Store a value [`Self::check`] returned. Returns the value before.
    fn store(&mut self, name: &str, value: ParameterValue) -> Option<ParameterValue> {
        self.entries
            .get_mut(name)
            .map(|d| std::mem::replace(&mut d.value, value))
    }
}

/// The settings `settings` as parameters, one per scalar field, named by their path
/// (`world.robots`, `options.lockstep_timeout_s`), all read-only: a node's settings are
/// its flags and the experiment's file, fixed at start-up. Fields under `skip` (paths) are
/// left out (the node declares them itself). Durations (`{secs, nanos}`) become doubles
/// named `<field>_s`; seeds (unsigned 64-bit, fields ending in `seed`) and other numbers
/// beyond a signed 64-bit integer become text, so a parameter's type never depends on its
/// value; arrays of one scalar type become that array type, other arrays (tables, phases)
/// their JSON text; absent options are left out.
pub fn settings_parameters(
    settings: &impl Serialize,
    skip: &[&str],
    exe: &str,
) -> Result<Vec<Declared>, String> {
    let json = serde_json::to_value(settings).map_err(|e| format!("settings: {e}"))?;
    let mut out = Vec::new();
    let description =
        format!("{exe}'s setting, from its flags and the experiment file at start-up");
    flatten("", &json, skip, &mut |name, value| {
        out.push(Declared::read_only(&name, value, &description));
    });
    Ok(out)
}

/// ROS 2's `use_sim_time`, declared by every node with the value it was given: read-only,
/// since it changes nothing (our nodes run on the stamps of the messages they read, sim
/// time in a launch).
pub fn use_sim_time(value: bool) -> Declared {
    Declared::read_only(
        "use_sim_time",
        ParameterValue::Boolean(value),
        "as given at start-up (-p use_sim_time:=...); changes nothing: this node runs on the \
         stamps of the messages it reads (sim time in a launch)",
    )
}

fn flatten(
    path: &str,
    v: &serde_json::Value,
    skip: &[&str],
    out: &mut dyn FnMut(String, ParameterValue),
) {
    use serde_json::Value;
    if skip.contains(&path) {
        return;
    }
    let leaf = path.rsplit('.').next().unwrap_or(path);
    match v {
        Value::Null => {}
        Value::Object(m) if m.len() == 2 && m.contains_key("secs") && m.contains_key("nanos") => {
            let s = m["secs"].as_f64().unwrap_or(0.0) + m["nanos"].as_f64().unwrap_or(0.0) / 1e9;
            out(format!("{path}_s"), ParameterValue::Double(s));
        }
        Value::Object(m) => {
            for (k, child) in m {
                let p = if path.is_empty() {
                    k.clone()
                } else {
                    format!("{path}.{k}")
                };
                flatten(&p, child, skip, out);
            }
        }
        Value::Bool(b) => out(path.to_string(), ParameterValue::Boolean(*b)),
        Value::Number(n) if leaf.ends_with("seed") => {
            out(path.to_string(), ParameterValue::String(n.to_string()))
        }
        Value::Number(n) => out(
            path.to_string(),
            if let Some(i) = n.as_i64() {
                ParameterValue::Integer(i)
            } else if n.is_f64() {
                ParameterValue::Double(n.as_f64().unwrap_or(f64::NAN))
            } else {
                ParameterValue::String(n.to_string())
            },
        ),
        Value::String(s) => out(path.to_string(), ParameterValue::String(s.clone())),
        Value::Array(a) => {
            let value = if a.iter().all(Value::is_boolean) && !a.is_empty() {
                ParameterValue::BooleanArray(a.iter().filter_map(Value::as_bool).collect())
            } else if a.iter().all(Value::is_i64) && !a.is_empty() {
                ParameterValue::IntegerArray(a.iter().filter_map(Value::as_i64).collect())
            } else if a.iter().all(Value::is_number) && !a.is_empty() {
                ParameterValue::DoubleArray(a.iter().filter_map(Value::as_f64).collect())
            } else if a.iter().all(Value::is_string) {
                ParameterValue::StringArray(
                    a.iter()
                        .filter_map(|s| s.as_str().map(str::to_string))
                        .collect(),
                )
            } else {
                ParameterValue::String(v.to_string())
            };
            out(path.to_string(), value);
        }
    }
}
