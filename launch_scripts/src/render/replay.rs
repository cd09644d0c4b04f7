//! The in-process source: the run replayed from its configuration and seed up to the
//! chosen evaluation (deterministic: the same configuration and seed give the same
//! frames), watched by a [`SceneWatcher`] that turns every `every_steps`-th control step
//! of that evaluation into a [`Scene`].

use epuck_interfaces::config::ExperimentConfig;
use epuck_interfaces::robot::{Activity, Pose2, VelocityCommand};
use epuck_sim::World;

use super::scene::{Caption, Scene, SceneBuilder, Stage, TargetMark, evaluation_purpose};
use crate::experiment::watch::{EvaluationKind, EvaluationSpan, WatchError, Watcher};
use crate::experiment::{Adaptation, AdaptationError, Evaluation};

/// Which evaluation of a run: the PSO iteration (0-based) and the evaluation in it (0: the
/// first in the arena, 1: the second; which of them re-evaluates the personal bests
/// depends on `pso.evaluation_order`, personal bests first by default).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct EvaluationChoice {
    pub iteration: usize,
    pub index_in_iteration: u32,
}

impl EvaluationChoice {
    /// The choice, checked against the run `config` describes.
    pub fn checked(
        config: &ExperimentConfig,
        iteration: usize,
        index_in_iteration: u32,
    ) -> Result<Self, String> {
        if iteration >= config.iterations {
            return Err(format!(
                "--iteration {iteration} is beyond the run: it has {} iterations (0 to {})",
                config.iterations,
                config.iterations - 1
            ));
        }
        if index_in_iteration >= epuck_interfaces::paper::EVALUATIONS_PER_ITERATION {
            return Err(format!(
                "--evaluation must be 0 or 1, got {index_in_iteration}"
            ));
        }
        Ok(Self {
            iteration,
            index_in_iteration,
        })
    }
}

/// Frames of an evaluation of `steps` control steps sampled every `every_steps`: steps 0,
/// k, 2k, … before the end.
pub fn frame_count(steps: u64, every_steps: u64) -> u64 {
    steps.div_ceil(every_steps.max(1))
}

/// What a scene is handed to (a channel to the painter, a test's list).
pub type SceneSink = Box<dyn FnMut(Scene) -> Result<(), WatchError>>;

/// Watches one evaluation of an in-process run (module docs).
pub struct SceneWatcher {
    choice: EvaluationChoice,
    stage: Stage,
    trail_s: f64,
    every_steps: u64,
    evaluation_s: f64,
    purpose: &'static str,
    sink: SceneSink,
    watching: Option<Watching>,
    done: bool,
}

struct Watching {
    builder: SceneBuilder,
    step: u64,
    found_before: u64,
    poses: Vec<Option<Pose2>>,
    activities: Vec<Option<Activity>>,
    targets: Vec<TargetMark>,
}

impl SceneWatcher {
    pub fn new(
        config: &ExperimentConfig,
        choice: EvaluationChoice,
        every_steps: u64,
        trail_s: f64,
        sink: SceneSink,
    ) -> Self {
        Self {
            choice,
            stage: Stage::of(config),
            trail_s,
            every_steps: every_steps.max(1),
            evaluation_s: config.evaluation_s,
            purpose: evaluation_purpose(config, choice.index_in_iteration),
            sink,
            watching: None,
            done: false,
        }
    }
}

fn targets_of(world: &World, out: &mut Vec<TargetMark>) {
    out.clear();
    out.extend(world.targets().iter().map(|t| TargetMark {
        x_m: t.x_m,
        y_m: t.y_m,
        power: t.power,
    }));
}

impl Watcher for SceneWatcher {
    fn wants(&mut self, span: &EvaluationSpan) -> bool {
        !self.done
            && span.iteration == self.choice.iteration
            && span.index_in_iteration == self.choice.index_in_iteration
            && matches!(
                span.kind,
                EvaluationKind::PersonalBest | EvaluationKind::NewPosition
            )
    }

    fn begin(&mut self, _span: &EvaluationSpan, world: &World) -> Result<(), WatchError> {
        let mut w = Watching {
            builder: SceneBuilder::new(self.stage, self.trail_s),
            step: 0,
            found_before: world.targets_found(),
            poses: vec![None; world.robot_count()],
            activities: vec![None; world.robot_count()],
            targets: Vec::new(),
        };
        targets_of(world, &mut w.targets);
        w.builder.set_targets(0.0, &w.targets);
        self.watching = Some(w);
        Ok(())
    }

    fn step(
        &mut self,
        world: &World,
        _commands: &[VelocityCommand],
        activity: &[Activity],
    ) -> Result<(), WatchError> {
        let Some(w) = self.watching.as_mut() else {
            return Ok(());
        };
        let time_s = w.step as f64 * self.stage.control_step_s;
        targets_of(world, &mut w.targets);
        w.builder.set_targets(time_s, &w.targets);
        for (i, p) in w.poses.iter_mut().enumerate() {
            *p = Some(world.pose(i));
        }
        w.builder.step(time_s, &w.poses);
        if w.step.is_multiple_of(self.every_steps) {
            for (a, b) in w.activities.iter_mut().zip(activity) {
                *a = Some(*b);
            }
            let caption = Caption {
                iteration: Some(self.choice.iteration as u64),
                evaluation: Some(self.choice.index_in_iteration),
                purpose: Some(self.purpose.to_string()),
                time_s,
                evaluation_s: Some(self.evaluation_s),
                targets_found: world.targets_found() - w.found_before,
            };
            let scene = w.builder.scene(Some(&w.activities), caption);
            (self.sink)(scene)?;
        }
        w.step += 1;
        Ok(())
    }

    fn end(&mut self, _world: &World, _result: Option<&Evaluation>) -> Result<(), WatchError> {
        self.watching = None;
        self.done = true;
        Ok(())
    }

    /// The frames went to the sink as they were made: nothing is held.
    fn finish(&mut self) -> Result<String, WatchError> {
        Ok(String::new())
    }
}

/// Replay the run of `config` up to and including `choice`'s iteration with `watcher`;
/// `on_iteration(k)` after each iteration (progress).
pub fn replay(
    config: &ExperimentConfig,
    choice: EvaluationChoice,
    watcher: SceneWatcher,
    mut on_iteration: impl FnMut(usize),
) -> Result<(), AdaptationError> {
    let mut adaptation = Adaptation::new(config.clone())?;
    adaptation.set_watcher(Box::new(watcher));
    while adaptation.iteration() <= choice.iteration && !adaptation.is_done() {
        adaptation.run_iteration()?;
        on_iteration(adaptation.iteration());
    }
    Ok(())
}
