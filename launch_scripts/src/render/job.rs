//! One render from start to end: scenes from a [`Source`] painted into a [`Renderer`]
//! (and, when asked, each frame written as a PNG), the replay and the painter on two
//! threads. The command (`cli::render`) checks its flags, shows progress and writes the
//! GIF.

use std::path::PathBuf;
use std::sync::mpsc;

use anyhow::{Context, Result};
use epuck_interfaces::config::ExperimentConfig;

use super::bag::{BagSelection, BagSource};
use super::replay::{EvaluationChoice, SceneWatcher, frame_count, replay};
use super::scene::{Scene, Stage, evaluation_purpose};
use super::{RenderSettings, Renderer, png_bytes};
use crate::atomic::write_atomic;
use crate::experiment::Adaptation;

/// Scenes in flight between the replay and the painter (each a few tens of kB).
const SCENE_QUEUE: usize = 16;

/// Where the scenes come from.
pub enum Source {
    /// The run of a configuration replayed in process up to one evaluation.
    Replay {
        config: Box<ExperimentConfig>,
        choice: EvaluationChoice,
    },
    /// A recorded bag.
    Bag(Box<BagSource>),
}

impl Source {
    /// Iteration `iteration` (0-based), evaluation `evaluation` (0 or 1) of the run of
    /// `config`, checked against the configuration.
    pub fn replay(config: ExperimentConfig, iteration: usize, evaluation: u32) -> Result<Self> {
        Adaptation::check(&config)?;
        let choice = EvaluationChoice::checked(&config, iteration, evaluation)
            .map_err(anyhow::Error::msg)?;
        Ok(Self::Replay {
            config: Box::new(config),
            choice,
        })
    }

    /// The arena and emission model the frames show.
    pub fn stage(&self) -> Stage {
        match self {
            Self::Replay { config, .. } => Stage::of(config),
            Self::Bag(bag) => Stage::of(bag.config()),
        }
    }

    /// At most this many frames come out (what the progress bar and the GIF's memory
    /// bound are sized by).
    pub fn max_frames(&self, every_steps: u64) -> u64 {
        match self {
            Self::Replay { config, .. } => frame_count(config.steps_per_evaluation(), every_steps),
            Self::Bag(bag) => bag.frame_bound(every_steps),
        }
    }
}

/// Where scenes go: drawn, added to the GIF, written as PNG when asked; `on_frame` after
/// each (progress).
pub struct FrameSink {
    pub renderer: Renderer,
    pub frames_dir: Option<PathBuf>,
    pub on_frame: Box<dyn FnMut() + Send>,
}

impl FrameSink {
    fn put(&mut self, scene: &Scene) -> Result<()> {
        let index = self.renderer.frames();
        let frame = self.renderer.push(scene)?;
        if let Some(dir) = &self.frames_dir {
            let bytes = png_bytes(frame).context("encoding a PNG frame")?;
            write_atomic(&dir.join(format!("frame-{index:05}.png")), &bytes)?;
        }
        (self.on_frame)();
        Ok(())
    }
}

/// Paint every scene of `source` into `sink`; for a bag, `selection` picks the
/// evaluation. `on_iteration(done, of)` while a replay runs up to its evaluation.
/// Returns the sink and what was rendered, in words ("iteration 3, evaluation 0 (...) of
/// seed 1").
pub fn paint(
    source: Source,
    selection: BagSelection,
    settings: &RenderSettings,
    mut sink: FrameSink,
    mut on_iteration: impl FnMut(usize, usize),
) -> Result<(FrameSink, String)> {
    match source {
        Source::Bag(bag) => {
            let r = bag.scenes(selection, settings.every_steps, settings.trail_s, |scene| {
                sink.put(&scene)
            })?;
            let described = match (r.iteration, r.evaluation) {
                (Some(i), Some(e)) => format!("iteration {i}, evaluation {e} of the bag"),
                _ => "the whole bag".to_string(),
            };
            Ok((sink, described))
        }
        Source::Replay { config, choice } => {
            // The painter runs on a thread of its own, beside the simulation.
            let (tx, rx) = mpsc::sync_channel::<Scene>(SCENE_QUEUE);
            let painter = std::thread::spawn(move || -> Result<FrameSink> {
                for scene in rx {
                    sink.put(&scene)?;
                }
                Ok(sink)
            });
            let watcher = SceneWatcher::new(
                &config,
                choice,
                settings.every_steps,
                settings.trail_s,
                Box::new(move |scene| {
                    tx.send(scene)
                        .map_err(|_| "the painter stopped (its error follows)".into())
                }),
            );
            let replayed = replay(&config, choice, watcher, |done| {
                on_iteration(done, choice.iteration + 1);
            });
            let painted = painter
                .join()
                .map_err(|_| anyhow::anyhow!("the painter thread panicked"))?;
            let sink = painted?;
            replayed.context("replaying the run")?;
            let described = format!(
                "iteration {}, evaluation {} ({}) of seed {}",
                choice.iteration,
                choice.index_in_iteration,
                evaluation_purpose(&config, choice.index_in_iteration),
                config.seed
            );
            Ok((sink, described))
        }
    }
}
