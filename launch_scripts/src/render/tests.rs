//! The animation end to end: scenes from a replayed run and from a bag written here with
//! the simulator's own messages, drawn, encoded and decoded back.

use std::cell::RefCell;
use std::collections::BTreeMap;
use std::path::Path;
use std::rc::Rc;
use std::sync::{Arc, Mutex};

use epuck_interfaces::bag::{BagOptions, BagWriter, TopicId, TopicInfo, cdr};
use epuck_interfaces::config::ExperimentConfig;
use epuck_interfaces::msg::epuck::{SearchActivity, SwarmStatus};
use epuck_interfaces::msg::std_msgs::Header;
use epuck_interfaces::msg::tf2_msgs::TFMessage;
use epuck_interfaces::msg::visualization_msgs::MarkerArray;
use epuck_interfaces::robot::{Activity, VelocityCommand};
use epuck_sim::World;
use epuck_sim::node::core::convert::{RobotFrames, StatusFields, sim_time};
use epuck_sim::node::core::outbox::{
    MARKER_PERIOD_STEPS, StepInputs, StepMessage, StepTopic, step_messages,
};

use super::bag::{BagSelection, BagSource, CONFIG_KEY};
use super::draw::{AVOIDING, FORWARD, Layout, NEUTRAL, TURNING};
use super::gif::decode;
use super::replay::{EvaluationChoice, SceneWatcher, frame_count, replay};
use super::scene::{Scene, Stage};
use super::{RenderSettings, Renderer};
use crate::experiment::Evaluation;
use crate::experiment::watch::{EvaluationSpan, WatchError, Watcher};

/// A small run: 12 robots, 2 iterations of 10-s evaluations (157 control steps each).
fn small_config(seed: u64) -> ExperimentConfig {
    let mut c = ExperimentConfig {
        seed,
        iterations: 2,
        evaluation_s: 10.0,
        ..ExperimentConfig::default()
    };
    c.world.robots = 12;
    c
}

fn settings() -> RenderSettings {
    RenderSettings {
        size_px: 240,
        fps: 10,
        every_steps: 5,
        trail_s: 2.0,
    }
}

/// The scenes of `choice`, replayed in process.
fn replayed_scenes(config: &ExperimentConfig, choice: EvaluationChoice) -> Vec<Scene> {
    let scenes = Arc::new(Mutex::new(Vec::new()));
    let into = scenes.clone();
    let s = settings();
    let watcher = SceneWatcher::new(
        config,
        choice,
        s.every_steps,
        s.trail_s,
        Box::new(move |scene| {
            into.lock().unwrap().push(scene);
            Ok(())
        }),
    );
    replay(config, choice, watcher, |_| {}).unwrap();
    Arc::try_unwrap(scenes).unwrap().into_inner().unwrap()
}

fn gif_of(stage: &Stage, scenes: &[Scene]) -> Vec<u8> {
    let mut r = Renderer::new(stage, &settings(), scenes.len() as u64, true).unwrap();
    for s in scenes {
        r.push(s).unwrap();
    }
    r.finish().unwrap().unwrap()
}

fn rgba(frame: &[u8], width_px: u32, (x, y): (i32, i32)) -> [u8; 3] {
    let at = (y as usize * width_px as usize + x as usize) * 4;
    [frame[at], frame[at + 1], frame[at + 2]]
}

fn is_robot_colour(c: [u8; 3]) -> bool {
    [FORWARD, TURNING, AVOIDING, NEUTRAL]
        .iter()
        .any(|r| c == [r.0, r.1, r.2])
}

#[test]
fn the_animation_decodes_back_with_its_frames_size_and_moving_robots() {
    let config = small_config(7);
    let choice = EvaluationChoice::checked(&config, 1, 1).unwrap();
    let scenes = replayed_scenes(&config, choice);
    let steps = config.steps_per_evaluation();
    assert_eq!(steps, 156);
    assert_eq!(scenes.len() as u64, frame_count(steps, 5));
    assert_eq!(scenes.len(), 32);
    let stage = Stage::of(&config);
    let bytes = gif_of(&stage, &scenes);
    let layout = Layout::new(240, &stage).unwrap();
    let d = decode(&bytes).unwrap();
    assert_eq!(d.frames.len(), scenes.len());
    assert_eq!(
        (d.width_px, d.height_px),
        (layout.width_px, layout.height_px)
    );
    assert!(
        d.delays_cs[..d.delays_cs.len() - 1]
            .iter()
            .all(|&c| c == 10)
    );

    // Every robot is where its scene says, in its phase's colour: the pixel just behind
    // its centre (its heading stroke points forward), in most robots (others may cover
    // one in a crowd).
    for (k, (scene, frame)) in scenes.iter().zip(&d.frames).enumerate() {
        let robots: Vec<_> = scene.robots.iter().flatten().collect();
        assert_eq!(robots.len(), 12);
        let shown = robots
            .iter()
            .filter(|r| {
                let (s, c) = r.pose.heading_rad.sin_cos();
                let behind = (r.pose.x_m - 0.02 * c, r.pose.y_m - 0.02 * s);
                is_robot_colour(rgba(frame, d.width_px, layout.to_px(behind.0, behind.1)))
            })
            .count();
        assert!(shown >= 10, "frame {k}: {shown} of 12 robots seen");
    }
    // The robots' pixels move: the pixels in robot colours differ between the first and
    // the last frame, and between consecutive frames.
    let robot_pixels = |f: &Vec<u8>| -> Vec<usize> {
        f.chunks(4)
            .enumerate()
            .filter(|(_, c)| is_robot_colour([c[0], c[1], c[2]]))
            .map(|(i, _)| i)
            .collect()
    };
    let first = robot_pixels(&d.frames[0]);
    let last = robot_pixels(&d.frames[d.frames.len() - 1]);
    assert!(first.len() > 12 * 20, "{} robot pixels", first.len());
    let kept = first
        .iter()
        .filter(|p| last.binary_search(p).is_ok())
        .count();
    assert!(
        kept < first.len() / 2,
        "{kept} of {} pixels unchanged",
        first.len()
    );
    let changed = d
        .frames
        .windows(2)
        .filter(|w| robot_pixels(&w[0]) != robot_pixels(&w[1]))
        .count();
    assert!(changed >= d.frames.len() - 3, "{changed} frames changed");
}

#[test]
fn the_same_seed_gives_the_same_animation() {
    let choice = EvaluationChoice {
        iteration: 0,
        index_in_iteration: 0,
    };
    let config = small_config(3);
    let stage = Stage::of(&config);
    let a = gif_of(&stage, &replayed_scenes(&config, choice));
    let b = gif_of(&stage, &replayed_scenes(&config, choice));
    assert_eq!(a, b);
    let other = gif_of(&stage, &replayed_scenes(&small_config(4), choice));
    assert_ne!(a, other);
}

#[test]
fn choices_beyond_the_run_and_oversized_renders_are_refused() {
    let config = small_config(1);
    let err = EvaluationChoice::checked(&config, 2, 0).unwrap_err();
    assert!(
        err.contains("--iteration 2") && err.contains("2 iterations"),
        "{err}"
    );
    assert!(EvaluationChoice::checked(&config, 1, 2).is_err());
    let stage = Stage::of(&config);
    for (bad, flag) in [
        (
            RenderSettings {
                size_px: 50,
                ..settings()
            },
            "--size",
        ),
        (
            RenderSettings {
                fps: 0,
                ..settings()
            },
            "--fps",
        ),
        (
            RenderSettings {
                fps: 500,
                ..settings()
            },
            "--fps",
        ),
        (
            RenderSettings {
                every_steps: 0,
                ..settings()
            },
            "--every-steps",
        ),
        (
            RenderSettings {
                trail_s: f64::NAN,
                ..settings()
            },
            "--trail-s",
        ),
        (
            RenderSettings {
                trail_s: -1.0,
                ..settings()
            },
            "--trail-s",
        ),
    ] {
        let err = bad.check().unwrap_err();
        assert!(err.contains(flag), "{err}");
    }
    // 10⁶ frames of 2000 px are refused before anything is allocated.
    let big = RenderSettings {
        size_px: 2000,
        every_steps: 1,
        ..settings()
    };
    let err = Renderer::new(&stage, &big, 1_000_000, true).err().unwrap();
    assert!(err.to_string().contains("--every-steps"), "{err}");
}

// ---------------------------------------------------------------------------------------
// Bags

/// Records every evaluation of a run as the simulator would: `/clock`, `/tf`,
/// `/swarm/status`, `/swarm/markers` (every 5 steps) and, if `activity`, each robot's
/// `search_activity`, at sim-time log times.
struct BagRecorder {
    writer: Rc<RefCell<Option<BagWriter>>>,
    frames: Vec<RobotFrames>,
    topics: BTreeMap<&'static str, TopicId>,
    activity: Vec<TopicId>,
    span: Option<EvaluationSpan>,
    found_before: u64,
    /// Poison the poses of this step (a NaN in the bag).
    poison_at_step: Option<u64>,
}

fn topic<T: epuck_interfaces::msg::RosMessageType>(name: &str) -> TopicInfo {
    TopicInfo {
        name: name.into(),
        ros_type: format!("{}/msg/{}", T::PACKAGE, T::NAME),
        offered_qos: vec![],
    }
}

impl BagRecorder {
    fn create(
        dir: &Path,
        config: &ExperimentConfig,
        with_config: bool,
        activity: bool,
    ) -> (Self, Rc<RefCell<Option<BagWriter>>>) {
        let mut custom_data = BTreeMap::new();
        if with_config {
            custom_data.insert(CONFIG_KEY.to_string(), config.to_toml());
        }
        let mut w = BagWriter::create(
            dir,
            BagOptions {
                custom_data,
                ..BagOptions::default()
            },
        )
        .unwrap();
        let mut topics = BTreeMap::new();
        use epuck_interfaces::msg::rosgraph_msgs::Clock;
        topics.insert("/clock", w.add_topic(topic::<Clock>("/clock")).unwrap());
        topics.insert("/tf", w.add_topic(topic::<TFMessage>("/tf")).unwrap());
        topics.insert(
            "/swarm/status",
            w.add_topic(topic::<SwarmStatus>("/swarm/status")).unwrap(),
        );
        topics.insert(
            "/swarm/markers",
            w.add_topic(topic::<MarkerArray>("/swarm/markers")).unwrap(),
        );
        let n = config.world.robots;
        let activity = if activity {
            (0..n)
                .map(|i| {
                    w.add_topic(topic::<SearchActivity>(&format!(
                        "/epuck_{i}/search_activity"
                    )))
                    .unwrap()
                })
                .collect()
        } else {
            Vec::new()
        };
        let writer = Rc::new(RefCell::new(Some(w)));
        (
            Self {
                writer: writer.clone(),
                frames: (0..n)
                    .map(|i| RobotFrames::new(&format!("/epuck_{i}")))
                    .collect(),
                topics,
                activity,
                span: None,
                found_before: 0,
                poison_at_step: None,
            },
            writer,
        )
    }
}

impl Watcher for BagRecorder {
    fn wants(&mut self, _span: &EvaluationSpan) -> bool {
        true
    }

    fn begin(&mut self, span: &EvaluationSpan, world: &World) -> Result<(), WatchError> {
        self.span = Some(*span);
        self.found_before = world.targets_found();
        Ok(())
    }

    fn step(
        &mut self,
        world: &World,
        _commands: &[VelocityCommand],
        activity: &[Activity],
    ) -> Result<(), WatchError> {
        let span = self.span.expect("begun");
        let inputs = StepInputs {
            frames: &self.frames,
            inverse: None,
            status: StatusFields {
                iteration: span.iteration as u64,
                evaluation: span.index_in_iteration,
                targets_found_in_evaluation: world.targets_found() - self.found_before,
                real_time_factor: 0.0,
            },
            markers_period_steps: MARKER_PERIOD_STEPS,
        };
        let stamp = sim_time(world);
        let t_ns = stamp.as_nanos() as u64;
        let mut guard = self.writer.borrow_mut();
        let w = guard.as_mut().expect("open");
        let mut failed = None;
        let poison = self.poison_at_step == Some(world.steps());
        step_messages(
            world,
            &inputs,
            |t| {
                matches!(
                    t,
                    StepTopic::Clock | StepTopic::Tf | StepTopic::Status | StepTopic::Markers
                )
            },
            |t, m| {
                let bytes = match (t, m) {
                    (_, StepMessage::Clock(c)) => cdr::serialize(&c),
                    (_, StepMessage::Tf(mut tf)) => {
                        if poison {
                            tf.transforms[3].transform.translation.x = f64::NAN;
                        }
                        cdr::serialize(&tf)
                    }
                    (_, StepMessage::Status(s)) => cdr::serialize(&s),
                    (_, StepMessage::Markers(mk)) => cdr::serialize(&mk),
                    _ => return,
                };
                let name = match t {
                    StepTopic::Clock => "/clock",
                    StepTopic::Tf => "/tf",
                    StepTopic::Status => "/swarm/status",
                    _ => "/swarm/markers",
                };
                if let Err(e) = bytes
                    .map_err(epuck_interfaces::bag::BagError::from)
                    .and_then(|b| w.write(self.topics[name], t_ns, t_ns, &b))
                {
                    failed.get_or_insert(e);
                }
            },
        );
        if let Some(e) = failed {
            return Err(Box::new(e));
        }
        for (i, (&id, a)) in self.activity.iter().zip(activity).enumerate() {
            let m = SearchActivity::new(Header::new(stamp, self.frames[i].base_link.clone()), *a);
            w.write(id, t_ns, t_ns, &cdr::serialize(&m)?)?;
        }
        Ok(())
    }

    fn end(&mut self, _world: &World, _result: Option<&Evaluation>) -> Result<(), WatchError> {
        Ok(())
    }

    fn finish(&mut self) -> Result<String, WatchError> {
        Ok(String::new())
    }
}

/// A bag of the whole small run (both iterations).
fn record(dir: &Path, config: &ExperimentConfig, with_config: bool, activity: bool) {
    record_with(dir, config, with_config, activity, None);
}

fn record_with(
    dir: &Path,
    config: &ExperimentConfig,
    with_config: bool,
    activity: bool,
    poison_at_step: Option<u64>,
) {
    let (mut recorder, writer) = BagRecorder::create(dir, config, with_config, activity);
    recorder.poison_at_step = poison_at_step;
    let mut a = crate::experiment::Adaptation::new(config.clone()).unwrap();
    a.set_watcher(Box::new(recorder));
    while !a.is_done() {
        a.run_iteration().unwrap();
    }
    drop(a);
    writer.borrow_mut().take().unwrap().finish().unwrap();
}

fn bag_scenes(bag: &BagSource, selection: BagSelection) -> anyhow::Result<Vec<Scene>> {
    let mut scenes = Vec::new();
    let s = settings();
    bag.scenes(selection, s.every_steps, s.trail_s, |scene| {
        scenes.push(scene);
        Ok(())
    })?;
    Ok(scenes)
}

#[test]
fn a_bag_gives_the_frames_of_the_replayed_run() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("bag");
    let config = small_config(11);
    record(&dir, &config, true, true);
    let bag = BagSource::open(&dir).unwrap();
    assert!(bag.warnings().is_empty(), "{:?}", bag.warnings());
    assert_eq!(bag.config(), &config);
    let choice = EvaluationChoice {
        iteration: 1,
        index_in_iteration: 1,
    };
    let from_bag = bag_scenes(
        &bag,
        BagSelection {
            iteration: Some(1),
            evaluation: Some(1),
        },
    )
    .unwrap();
    let replayed = replayed_scenes(&config, choice);
    assert_eq!(from_bag.len(), replayed.len());
    assert!(from_bag.len() as u64 <= bag.frame_bound(5));
    for (k, (b, r)) in from_bag.iter().zip(&replayed).enumerate() {
        assert_eq!(b.caption.iteration, Some(1));
        assert_eq!(b.caption.evaluation, Some(1));
        assert!(
            (b.caption.time_s - r.caption.time_s).abs() < 1e-9,
            "frame {k}"
        );
        assert_eq!(
            b.caption.targets_found, r.caption.targets_found,
            "frame {k}"
        );
        // Markers come every 5 steps, as the frames do: the same targets.
        assert_eq!(b.targets, r.targets, "frame {k}");
        assert!(b.activity_known);
        for (rb, rr) in b.robots.iter().zip(&r.robots) {
            let (rb, rr) = (rb.as_ref().unwrap(), rr.as_ref().unwrap());
            assert_eq!((rb.pose.x_m, rb.pose.y_m), (rr.pose.x_m, rr.pose.y_m));
            assert!((rb.pose.heading_rad - rr.pose.heading_rad).abs() < 1e-9);
            assert_eq!(rb.activity, rr.activity, "frame {k}");
            assert_eq!(rb.trail, rr.trail, "frame {k}");
        }
    }
    // Without a choice: the bag's first evaluation.
    let first = bag_scenes(&bag, BagSelection::default()).unwrap();
    assert_eq!(first[0].caption.iteration, Some(0));
    assert_eq!(first[0].caption.evaluation, Some(0));
    assert_eq!(first.len(), replayed.len());
    // An evaluation the bag does not hold is a clear error.
    let err = bag_scenes(
        &bag,
        BagSelection {
            iteration: Some(5),
            evaluation: None,
        },
    )
    .unwrap_err()
    .to_string();
    assert!(
        err.contains("iteration 5") && err.contains("0 to 1"),
        "{err}"
    );
}

#[test]
fn a_bag_without_activity_or_configuration_is_drawn_with_warnings() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("bag");
    let config = small_config(5);
    record(&dir, &config, false, false);
    let bag = BagSource::open(&dir).unwrap();
    let w = bag.warnings().join("\n");
    assert!(
        w.contains("experiment_config") && w.contains("default"),
        "{w}"
    );
    assert!(
        w.contains("search_activity") && w.contains("neutral"),
        "{w}"
    );
    let scenes = bag_scenes(&bag, BagSelection::default()).unwrap();
    assert!(!scenes[0].activity_known);
    assert!(
        scenes[0]
            .robots
            .iter()
            .flatten()
            .all(|r| r.activity.is_none())
    );
    // Drawn: robots in the neutral colour.
    let stage = Stage::of(bag.config());
    let d = decode(&gif_of(&stage, &scenes)).unwrap();
    let neutral = d.frames[0]
        .chunks(4)
        .filter(|c| [c[0], c[1], c[2]] == [NEUTRAL.0, NEUTRAL.1, NEUTRAL.2])
        .count();
    assert!(neutral > 12 * 20, "{neutral} neutral pixels");
}

#[test]
fn bags_missing_what_is_needed_or_holding_nan_are_clear_errors() {
    let tmp = tempfile::tempdir().unwrap();
    // No /tf.
    let empty = tmp.path().join("empty");
    let mut w = BagWriter::create(&empty, BagOptions::default()).unwrap();
    let id = w.add_topic(topic::<SwarmStatus>("/swarm/status")).unwrap();
    w.write(id, 0, 0, &cdr::serialize(&SwarmStatus::default()).unwrap())
        .unwrap();
    w.finish().unwrap();
    let err = BagSource::open(&empty).err().unwrap().to_string();
    assert!(err.contains("/tf"), "{err}");
    // Not a bag.
    let err = BagSource::open(&tmp.path().join("nowhere"))
        .err()
        .unwrap()
        .to_string();
    assert!(err.contains("nowhere"), "{err}");
    // A NaN pose.
    let config = small_config(2);
    let nan = tmp.path().join("nan");
    record_with(&nan, &config, true, true, Some(40));
    let bag = BagSource::open(&nan).unwrap();
    let err = bag_scenes(&bag, BagSelection::default()).unwrap_err();
    let text = format!("{err:#}");
    assert!(
        text.contains("not finite") && text.contains("epuck_3"),
        "{text}"
    );
}

/// Not a test: writes the bag that BENCHMARKS.md renders (the default run's first
/// iteration, 50 robots, 2 × 120 s, with search_activity) to `$RENDER_BENCH_BAG`:
/// `RENDER_BENCH_BAG=/tmp/bench-bag cargo test --release -p launch_scripts --lib
/// render::tests::write_the_benchmark_bag -- --ignored`. With `RENDER_BENCH_BAG_PLAIN=1`
/// the bag has neither search_activity nor the configuration (to look at that case).
#[test]
#[ignore = "writes a 120-s bag for the benchmark; run by hand"]
fn write_the_benchmark_bag() {
    let dir =
        std::env::var_os("RENDER_BENCH_BAG").expect("set RENDER_BENCH_BAG to a new directory");
    let config = ExperimentConfig {
        iterations: 1,
        ..ExperimentConfig::default()
    };
    let full = std::env::var_os("RENDER_BENCH_BAG_PLAIN").is_none();
    record(Path::new(&dir), &config, full, full);
}
