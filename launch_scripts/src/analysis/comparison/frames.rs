//! One animation frame per strategy: what its robots did in the last evaluation of an
//! adapted run, each robot's whole path of that evaluation drawn behind it.
//!
//! The run is the first run of the comparison's first scenario with its last
//! neighbourhood (gbest by default) and every robot, replayed in process from its seed
//! (the same run whose JSON is stored in `cells/`); the frame is the evaluation's last,
//! as `swarm render` draws it.

use std::path::Path;

use anyhow::{Context, Result};
use epuck_interfaces::config::{ExperimentConfig, Strategy};

use crate::atomic::write_atomic;
use crate::render::bag::BagSelection;
use crate::render::job::{FrameSink, Source, paint};
use crate::render::{
    DEFAULT_FPS, DEFAULT_SIZE_PX, MAX_TRAIL_S, RenderSettings, Renderer, png_bytes,
};
use crate::reproduction::grid::Job;
use crate::study::comparison::{CompareSpec, Condition};

/// The frame of `strategy`, in `figures/`.
pub fn frame_stem(strategy: Strategy) -> String {
    format!("frame-{}", strategy.name())
}

/// The run a strategy's frame shows, and the iteration (its last) and evaluation (the
/// second, the new positions') drawn.
pub fn frame_run(spec: &CompareSpec, strategy: Strategy) -> (ExperimentConfig, usize, u32) {
    let grid = spec.grid(strategy, Condition::AllRobots);
    let job = Job {
        scenario: 0,
        neighbourhood: spec.neighbourhoods.len().saturating_sub(1),
        run: 0,
    };
    let config = grid.config(job);
    let last = config.iterations.saturating_sub(1);
    (config, last, 1)
}

/// What a frame's caption in the report says of the run it shows.
pub fn frame_caption(spec: &CompareSpec, strategy: Strategy) -> String {
    let (config, iteration, evaluation) = frame_run(spec, strategy);
    format!(
        "{}: the last frame of iteration {iteration}, evaluation {evaluation}, of an adapted run \
         ({} scenario, {}, seed {}), each robot's path of the evaluation behind it",
        super::strategy_label(strategy),
        config.scenario.name,
        config.neighbourhood,
        config.seed
    )
}

/// Draw every strategy's frame into `dir` as `frame-<strategy>.png`.
pub fn draw_frames(dir: &Path, spec: &CompareSpec) -> Result<()> {
    for &strategy in &spec.strategies {
        let (config, iteration, evaluation) = frame_run(spec, strategy);
        let steps = config.steps_per_evaluation();
        let settings = RenderSettings {
            size_px: DEFAULT_SIZE_PX,
            fps: DEFAULT_FPS,
            // Two frames: the evaluation's first step and its last (frames are drawn at
            // the steps that are multiples of this, below the evaluation's length).
            every_steps: steps.saturating_sub(1).max(1),
            trail_s: config.evaluation_s.min(MAX_TRAIL_S),
        };
        let source = Source::replay(config, iteration, evaluation)?;
        let max_frames = source.max_frames(settings.every_steps);
        let renderer = Renderer::new(&source.stage(), &settings, max_frames, false)?;
        let sink = FrameSink {
            renderer,
            frames_dir: None,
            on_frame: Box::new(|| {}),
        };
        let selection = BagSelection {
            iteration: None,
            evaluation: None,
        };
        let (sink, _) = paint(source, selection, &settings, sink, |_, _| {})
            .with_context(|| format!("the frame of {}", strategy.name()))?;
        let frame = sink
            .renderer
            .last_frame()
            .with_context(|| format!("the frame of {}: nothing was drawn", strategy.name()))?;
        let bytes = png_bytes(frame).context("encoding a PNG frame")?;
        write_atomic(&dir.join(format!("{}.png", frame_stem(strategy))), &bytes)?;
    }
    Ok(())
}
