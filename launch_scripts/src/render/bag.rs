//! The bag source: scenes from a recorded rosbag2 bag (the simulator's topics, logged in
//! sim time). What it reads:
//!
//! - `/tf` (tf2_msgs/TFMessage, every step): every robot's `odom → <ns>_<i>/base_link`,
//!   the poses; required;
//! - `/swarm/markers` (visualization_msgs/MarkerArray, every few steps): namespace
//!   `targets`, one cylinder per target; a target that jumps has been found;
//! - `/swarm/status` (epuck_interfaces/SwarmStatus): iteration, evaluation and targets
//!   found in it, to pick the evaluation; without it the whole bag is one evaluation;
//! - `/<ns>_<i>/search_activity` (epuck_interfaces/SearchActivity), when recorded: what
//!   each controller is doing; without it robots are drawn in a neutral colour;
//! - `metadata.yaml`'s `custom_data.experiment_config`: the experiment's TOML, for the
//!   arena, the emission model and the targets' power (the defaults, with a warning, when
//!   it is absent).
//!
//! Messages of one step share a log time; a step is complete when a later log time
//! arrives, so a step's status (written after its `/tf`) applies to its poses.

use std::path::Path;

use anyhow::{Context, Result, bail};
use epuck_interfaces::bag::{BagMessage, BagReader, cdr};
use epuck_interfaces::config::ExperimentConfig;
use epuck_interfaces::config::limits::MAX_ROBOTS;
use epuck_interfaces::msg::epuck::{SearchActivity, SwarmStatus};
use epuck_interfaces::msg::tf2_msgs::TFMessage;
use epuck_interfaces::msg::visualization_msgs::{Marker, MarkerArray};
use epuck_interfaces::robot::{Activity, Pose2};

use super::scene::{Caption, Scene, SceneBuilder, Stage, TargetMark, evaluation_purpose};

/// The `custom_data` key of `metadata.yaml` holding the experiment's TOML.
pub const CONFIG_KEY: &str = "experiment_config";
pub const TF_TOPIC: &str = "/tf";
pub const MARKERS_TOPIC: &str = "/swarm/markers";
pub const STATUS_TOPIC: &str = "/swarm/status";
/// The per-robot topic's last name: `/<ns>_<i>/search_activity`.
pub const ACTIVITY_NAME: &str = "search_activity";
/// The marker namespace of the targets (`epuck_sim::node::core::convert::markers`).
const TARGETS_NS: &str = "targets";

/// Which evaluation of the bag: `None` for the first one in it.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct BagSelection {
    pub iteration: Option<u64>,
    pub evaluation: Option<u32>,
}

/// An opened bag and what it holds.
pub struct BagSource {
    reader: BagReader,
    config: ExperimentConfig,
    config_from_bag: bool,
    warnings: Vec<String>,
    tf_messages: u64,
    has_status: bool,
    has_activity: bool,
}

/// What rendering a bag found.
#[derive(Debug, Clone, PartialEq)]
pub struct BagRendered {
    pub frames: u64,
    pub iteration: Option<u64>,
    pub evaluation: Option<u32>,
    /// Sim seconds from the evaluation's first step to its last in the bag.
    pub duration_s: f64,
}

/// The robot index of a name `<prefix>_<i>` (`epuck_7` → 7), bounded by the robots a
/// configuration may have.
fn robot_index(ns: &str) -> Option<usize> {
    let (_, digits) = ns.rsplit_once('_')?;
    if digits.is_empty() || !digits.bytes().all(|b| b.is_ascii_digit()) || digits.len() > 6 {
        return None;
    }
    digits.parse().ok().filter(|&i| i < MAX_ROBOTS)
}

/// `/<ns>_<i>/search_activity` → `i`.
fn activity_robot(topic: &str) -> Option<usize> {
    let ns = topic.strip_suffix(ACTIVITY_NAME)?.strip_suffix('/')?;
    robot_index(ns.trim_start_matches('/'))
}

impl BagSource {
    /// Open the bag in `dir` and read its metadata.
    pub fn open(dir: &Path) -> Result<Self> {
        let reader = BagReader::open(dir)?;
        let meta = reader.metadata();
        let mut warnings = Vec::new();
        let text = meta
            .custom_data
            .as_ref()
            .and_then(|c| c.get(CONFIG_KEY).cloned());
        let (config, config_from_bag) = match text {
            Some(t) => (
                ExperimentConfig::from_toml(&t).with_context(|| {
                    format!(
                        "{}: custom_data.{CONFIG_KEY} of metadata.yaml is not a valid \
                         experiment configuration",
                        dir.display()
                    )
                })?,
                true,
            ),
            None => {
                warnings.push(format!(
                    "warning: {} has no custom_data.{CONFIG_KEY} in metadata.yaml: drawing \
                     with the default arena, emission model and target power",
                    dir.display()
                ));
                (ExperimentConfig::default(), false)
            }
        };
        let topic = |name: &str| {
            meta.topics_with_message_count
                .iter()
                .find(|t| t.topic_metadata.name == name)
        };
        let Some(tf) = topic(TF_TOPIC) else {
            bail!(
                "{}: the bag has no {TF_TOPIC} topic, where the robots' poses come from \
                 (record the simulator's /tf)",
                dir.display()
            );
        };
        let expect_type = |name: &str, want: &str| -> Result<()> {
            if let Some(t) = topic(name)
                && t.topic_metadata.ros_type != want
            {
                bail!(
                    "{}: topic {name} has type {}, expected {want}",
                    dir.display(),
                    t.topic_metadata.ros_type
                );
            }
            Ok(())
        };
        expect_type(TF_TOPIC, "tf2_msgs/msg/TFMessage")?;
        expect_type(MARKERS_TOPIC, "visualization_msgs/msg/MarkerArray")?;
        expect_type(STATUS_TOPIC, "epuck_interfaces/msg/SwarmStatus")?;
        if topic(MARKERS_TOPIC).is_none() {
            warnings.push(format!(
                "warning: {} has no {MARKERS_TOPIC}: no targets are drawn",
                dir.display()
            ));
        }
        let has_activity = meta.topics_with_message_count.iter().any(|t| {
            activity_robot(&t.topic_metadata.name).is_some()
                && t.topic_metadata.ros_type == "epuck_interfaces/msg/SearchActivity"
        });
        if !has_activity {
            warnings.push(format!(
                "warning: {} has no */{ACTIVITY_NAME} topics: robots are drawn in one \
                 neutral colour (what their controllers do is not recorded)",
                dir.display()
            ));
        }
        Ok(Self {
            tf_messages: tf.message_count,
            has_status: topic(STATUS_TOPIC).is_some(),
            has_activity,
            config,
            config_from_bag,
            warnings,
            reader,
        })
    }

    pub fn config(&self) -> &ExperimentConfig {
        &self.config
    }

    /// What the reader should know about the bag (missing configuration or topics).
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    pub fn has_activity(&self) -> bool {
        self.has_activity
    }

    /// At most this many frames come out of [`Self::scenes`] with `every_steps`: one per
    /// `/tf` message sampled, and no more than an evaluation's when the bag says how long
    /// one is.
    pub fn frame_bound(&self, every_steps: u64) -> u64 {
        let steps = if self.config_from_bag && self.has_status {
            self.tf_messages.min(self.config.steps_per_evaluation())
        } else {
            self.tf_messages
        };
        steps.div_ceil(every_steps.max(1))
    }

    /// Hand every `every_steps`-th step of the selected evaluation to `put` as a scene.
    pub fn scenes(
        &self,
        selection: BagSelection,
        every_steps: u64,
        trail_s: f64,
        mut put: impl FnMut(Scene) -> Result<()>,
    ) -> Result<BagRendered> {
        if !self.has_status && (selection.iteration.is_some() || selection.evaluation.is_some()) {
            bail!(
                "{}: the bag has no {STATUS_TOPIC}, so --iteration and --evaluation cannot \
                 be found in it (without them the whole bag is rendered)",
                self.reader.dir().display()
            );
        }
        let mut state = Timeline {
            source: self,
            selection,
            every_steps: every_steps.max(1),
            builder: SceneBuilder::new(Stage::of(&self.config), trail_s),
            poses: Vec::new(),
            activities: Vec::new(),
            status: None,
            chosen: None,
            seen: None,
            first_ns: None,
            last_ns: 0,
            next_frame_s: 0.0,
            frames: 0,
            step_ns: None,
            step_had_tf: false,
            finished: false,
            markers: None,
        };
        for message in self.reader.messages() {
            let m = message?;
            if state.step_ns.is_some_and(|t| m.log_time_ns > t) {
                state.close_step(&mut put)?;
                if state.finished {
                    break;
                }
            }
            if state.step_ns.is_none_or(|t| m.log_time_ns > t) {
                state.step_ns = Some(m.log_time_ns);
            }
            state.read(&m)?;
        }
        if !state.finished && state.step_ns.is_some() {
            state.close_step(&mut put)?;
        }
        if state.frames == 0 {
            let dir = self.reader.dir().display();
            return Err(match (selection.iteration, state.seen) {
                (Some(k), Some((lo, hi))) => anyhow::anyhow!(
                    "{dir}: no step of iteration {k}, evaluation {} in the bag (its \
                     {STATUS_TOPIC} shows iterations {lo} to {hi})",
                    selection.evaluation.unwrap_or(0)
                ),
                _ => anyhow::anyhow!(
                    "{dir}: no step to draw (no {TF_TOPIC} message{})",
                    if self.has_status {
                        format!(" in the selected evaluation after a {STATUS_TOPIC}")
                    } else {
                        String::new()
                    }
                ),
            });
        }
        let (iteration, evaluation) = state
            .chosen
            .map_or((None, None), |(i, e)| (Some(i), Some(e)));
        Ok(BagRendered {
            frames: state.frames,
            iteration,
            evaluation,
            duration_s: state
                .first_ns
                .map_or(0.0, |t0| state.last_ns.saturating_sub(t0) as f64 * 1e-9),
        })
    }
}

/// The state of reading a bag step by step.
struct Timeline<'a> {
    source: &'a BagSource,
    selection: BagSelection,
    every_steps: u64,
    builder: SceneBuilder,
    poses: Vec<Option<Pose2>>,
    activities: Vec<Option<Activity>>,
    status: Option<SwarmStatus>,
    /// The (iteration, evaluation) being drawn, once found.
    chosen: Option<(u64, u32)>,
    /// The lowest and highest iteration seen, for the error when the choice is absent.
    seen: Option<(u64, u64)>,
    first_ns: Option<u64>,
    last_ns: u64,
    next_frame_s: f64,
    frames: u64,
    /// Log time of the step being read.
    step_ns: Option<u64>,
    step_had_tf: bool,
    finished: bool,
    /// Targets of the latest markers, not yet handed to the builder.
    markers: Option<Vec<TargetMark>>,
}

impl Timeline<'_> {
    fn read(&mut self, m: &BagMessage) -> Result<()> {
        let at = || format!("{} at {:.3} s", m.topic, m.log_time_ns as f64 * 1e-9);
        match &*m.topic {
            TF_TOPIC => {
                let tf: TFMessage = cdr::deserialize(&m.data).with_context(at)?;
                for t in &tf.transforms {
                    let Some(ns) = t.child_frame_id.strip_suffix("/base_link") else {
                        continue;
                    };
                    let Some(i) = robot_index(ns) else {
                        bail!(
                            "{}: frame {:?} is not <namespace>_<robot index>/base_link (or \
                             the index is {MAX_ROBOTS} or more)",
                            at(),
                            t.child_frame_id
                        );
                    };
                    let tr = &t.transform.translation;
                    let heading = t.transform.rotation.yaw();
                    let (Some(heading_rad), true) = (heading, tr.x.is_finite() && tr.y.is_finite())
                    else {
                        bail!(
                            "{}: the pose of {} is not finite (x {}, y {}, rotation {:?})",
                            at(),
                            t.child_frame_id,
                            tr.x,
                            tr.y,
                            t.transform.rotation
                        );
                    };
                    if self.poses.len() <= i {
                        self.poses.resize(i + 1, None);
                    }
                    self.poses[i] = Some(Pose2 {
                        x_m: tr.x,
                        y_m: tr.y,
                        heading_rad,
                    });
                }
                self.step_had_tf = true;
            }
            MARKERS_TOPIC => {
                let array: MarkerArray = cdr::deserialize(&m.data).with_context(at)?;
                let mut targets: Vec<(i32, TargetMark)> = Vec::new();
                for marker in &array.markers {
                    if marker.ns != TARGETS_NS || marker.action != Marker::ADD {
                        continue;
                    }
                    let p = &marker.pose.position;
                    if !(p.x.is_finite() && p.y.is_finite()) {
                        bail!(
                            "{}: target marker {} is at a non-finite place ({}, {})",
                            at(),
                            marker.id,
                            p.x,
                            p.y
                        );
                    }
                    targets.push((
                        marker.id,
                        TargetMark {
                            x_m: p.x,
                            y_m: p.y,
                            power: self.target_power(),
                        },
                    ));
                }
                targets.sort_by_key(|&(id, _)| id);
                self.markers = Some(targets.into_iter().map(|(_, t)| t).collect());
            }
            STATUS_TOPIC => {
                let s: SwarmStatus = cdr::deserialize(&m.data).with_context(at)?;
                self.seen = Some(match self.seen {
                    None => (s.iteration, s.iteration),
                    Some((lo, hi)) => (lo.min(s.iteration), hi.max(s.iteration)),
                });
                self.status = Some(s);
            }
            topic => {
                if let Some(i) = activity_robot(topic) {
                    let a: SearchActivity = cdr::deserialize(&m.data).with_context(at)?;
                    let Some(activity) = a.activity() else {
                        bail!("{}: unknown phase code {}", at(), a.phase);
                    };
                    if self.activities.len() <= i {
                        self.activities.resize(i + 1, None);
                    }
                    self.activities[i] = Some(activity);
                }
            }
        }
        Ok(())
    }

    /// The power of the targets in the phase the status says (markers do not carry it).
    fn target_power(&self) -> f64 {
        let scenario = &self.source.config.scenario;
        let iteration = self.status.map_or(0, |s| s.iteration);
        let phase = scenario.phase_index_at(usize::try_from(iteration).unwrap_or(usize::MAX));
        scenario.phases[phase].power
    }

    /// Is the step just read part of the evaluation to draw? Also decides which one that
    /// is, at the first step that can say.
    fn selected(&mut self) -> bool {
        if !self.source.has_status {
            return true;
        }
        let Some(s) = self.status else {
            return false;
        };
        let here = (s.iteration, s.evaluation);
        match self.chosen {
            Some(c) => here == c,
            None => {
                let wanted = match (self.selection.iteration, self.selection.evaluation) {
                    (Some(k), e) => here == (k, e.unwrap_or(0)),
                    (None, Some(e)) => s.evaluation == e,
                    (None, None) => true,
                };
                if wanted {
                    self.chosen = Some(here);
                }
                wanted
            }
        }
    }

    fn close_step(&mut self, put: &mut impl FnMut(Scene) -> Result<()>) -> Result<()> {
        let Some(t_ns) = self.step_ns else {
            return Ok(());
        };
        let had_tf = std::mem::take(&mut self.step_had_tf);
        if !self.selected() {
            if self.first_ns.is_some() {
                // The chosen evaluation is over.
                self.finished = true;
            }
            // Targets seen before the evaluation are where it starts.
            if let Some(t) = self.markers.take() {
                self.builder.set_targets(0.0, &[]);
                self.builder.set_targets(0.0, &t);
            }
            return Ok(());
        }
        let t0 = *self.first_ns.get_or_insert(t_ns);
        self.last_ns = t_ns;
        let time_s = t_ns.saturating_sub(t0) as f64 * 1e-9;
        if let Some(t) = self.markers.take() {
            self.builder.set_targets(time_s, &t);
        }
        if !had_tf {
            return Ok(());
        }
        self.builder.step(time_s, &self.poses);
        let step_s = self.source.config.world.control_step_s;
        if time_s + 0.5 * step_s < self.next_frame_s {
            return Ok(());
        }
        self.next_frame_s += self.every_steps as f64 * step_s;
        let config = &self.source.config;
        let caption = Caption {
            iteration: self.status.map(|s| s.iteration),
            evaluation: self.status.map(|s| s.evaluation),
            purpose: self
                .status
                .filter(|_| self.source.config_from_bag)
                .map(|s| evaluation_purpose(config, s.evaluation).to_string()),
            time_s,
            evaluation_s: (self.source.config_from_bag && self.source.has_status)
                .then_some(config.evaluation_s),
            targets_found: self
                .status
                .map_or(self.builder.jumps(), |s| s.targets_found_in_evaluation),
        };
        let activities = self.source.has_activity.then_some(&self.activities[..]);
        let scene = self.builder.scene(activities, caption);
        self.frames += 1;
        put(scene)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn robot_names() {
        assert_eq!(robot_index("epuck_7"), Some(7));
        assert_eq!(robot_index("lab/epuck_12"), Some(12));
        assert_eq!(robot_index("epuck_"), None);
        assert_eq!(robot_index("epuck_x"), None);
        assert_eq!(robot_index("epuck_99999999999"), None);
        assert_eq!(activity_robot("/epuck_3/search_activity"), Some(3));
        assert_eq!(activity_robot("/epuck_3/cmd_vel"), None);
    }
}
