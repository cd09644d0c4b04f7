//! `swarm render`: an animated GIF (and PNG frames on request) of one evaluation, replayed
//! in process from a configuration and seed, or read from a recorded bag.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use clap::Args;
use epuck_interfaces::config::args::ExperimentArgs;

use crate::atomic::write_atomic;
use crate::render::bag::{BagSelection, BagSource};
use crate::render::job::{FrameSink, Source, paint};
use crate::render::{
    DEFAULT_EVERY_STEPS, DEFAULT_FPS, DEFAULT_SIZE_PX, DEFAULT_TRAIL_S, RenderSettings, Renderer,
};

#[derive(Debug, Args)]
pub struct RenderArgs {
    /// The run to replay: the experiment file and the flags of `swarm adapt` (the same
    /// configuration and seed give the same frames).
    #[command(flatten)]
    experiment: ExperimentArgs,
    /// Render a recorded bag (a rosbag2 directory with metadata.yaml) instead of replaying
    /// a run; its metadata's custom_data.experiment_config gives the arena and emission.
    #[arg(
        long,
        value_name = "DIR",
        conflicts_with_all = [
            "config", "set", "robots", "iterations", "evaluation_s", "between_evaluations",
            "seed", "neighbourhood", "scenario"
        ]
    )]
    bag: Option<PathBuf>,
    /// PSO iteration to render, 0-based [default: 0 when replaying; the first evaluation
    /// in the bag with --bag].
    #[arg(long, value_name = "K")]
    iteration: Option<usize>,
    /// Evaluation of the iteration: 0, the first in the arena (the personal bests'
    /// re-evaluation in Pugh's order), or 1 [default: 0].
    #[arg(long, value_name = "0|1", value_parser = clap::value_parser!(u32).range(0..=1))]
    evaluation: Option<u32>,
    /// The animated GIF to write.
    #[arg(long, value_name = "FILE.gif")]
    out: Option<PathBuf>,
    /// Also (or only) write every frame as DIR/frame-NNNNN.png.
    #[arg(long, value_name = "DIR")]
    frames_dir: Option<PathBuf>,
    /// Frames per second of the animation (1 to 50; the GIF stores whole hundredths of a
    /// second per frame).
    #[arg(long, default_value_t = DEFAULT_FPS)]
    fps: u32,
    /// Control steps (64 ms each) per frame: 8 gives 235 frames for a 120-s evaluation,
    /// 5.1× real time at 10 fps.
    #[arg(long, value_name = "STEPS", default_value_t = DEFAULT_EVERY_STEPS)]
    every_steps: u64,
    /// Width of a frame in pixels (200 to 2000); the height follows from the arena plus
    /// a caption strip.
    #[arg(long, value_name = "PX", default_value_t = DEFAULT_SIZE_PX)]
    size: u32,
    /// Seconds of path drawn behind each robot (0 to 120).
    #[arg(long, value_name = "SECONDS", default_value_t = DEFAULT_TRAIL_S)]
    trail_s: f64,
    /// Overwrite an existing GIF, and frame-*.png files in --frames-dir.
    #[arg(long)]
    force: bool,
    /// No progress bar, only the final line.
    #[arg(long)]
    quiet: bool,
}

pub fn render(args: &RenderArgs) -> Result<()> {
    let started = Instant::now();
    let settings = RenderSettings {
        size_px: args.size,
        fps: args.fps,
        every_steps: args.every_steps,
        trail_s: args.trail_s,
    };
    settings.check().map_err(anyhow::Error::msg)?;
    if args.out.is_none() && args.frames_dir.is_none() {
        bail!("nothing to write: give --out FILE.gif, --frames-dir DIR, or both");
    }
    if let Some(out) = &args.out {
        check_gif_path(out, args.force)?;
    }
    if let Some(dir) = &args.frames_dir {
        check_frames_dir(dir, args.force)?;
    }
    let source = match &args.bag {
        Some(dir) => {
            let bag = BagSource::open(dir)?;
            for w in bag.warnings() {
                eprintln!("{w}");
            }
            Source::Bag(Box::new(bag))
        }
        None => Source::replay(
            args.experiment.load()?,
            args.iteration.unwrap_or(0),
            args.evaluation.unwrap_or(0),
        )?,
    };
    let stage = source.stage();
    let max_frames = source.max_frames(settings.every_steps);
    let renderer = Renderer::new(&stage, &settings, max_frames, args.out.is_some())?;
    let (width_px, height_px) = (renderer.layout().width_px, renderer.layout().height_px);
    if let Some(dir) = &args.frames_dir {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    let bar = frames_bar(max_frames, args.quiet);
    let frame_bar = bar.clone();
    let sink = FrameSink {
        renderer,
        frames_dir: args.frames_dir.clone(),
        on_frame: Box::new(move || frame_bar.inc(1)),
    };
    let selection = BagSelection {
        iteration: args.iteration.map(|k| k as u64),
        evaluation: args.evaluation,
    };
    let (sink, described) = paint(source, selection, &settings, sink, |done, of| {
        bar.set_message(format!("(replayed {done} of {of} iterations)"));
    })?;
    bar.finish_and_clear();
    let frames = sink.renderer.frames();
    let gif = sink.renderer.finish()?;
    let mut what = Vec::new();
    if let (Some(out), Some(bytes)) = (&args.out, gif) {
        write_atomic(out, &bytes)?;
        what.push(format!(
            "{} ({:.2} MB)",
            out.display(),
            bytes.len() as f64 / 1e6
        ));
    }
    if let Some(dir) = &args.frames_dir {
        what.push(format!("{frames} PNG frames in {}", dir.display()));
    }
    let delay_s = f64::from(settings.delay_cs()) / 100.0;
    let sim_per_frame_s = settings.every_steps as f64 * stage.control_step_s;
    println!(
        "rendered {described}: {frames} frames of {width_px} × {height_px} px, {:.1} s at \
         {:.1} fps ({:.1}× real time) in {:.1} s wall; wrote {}",
        frames as f64 * delay_s,
        1.0 / delay_s,
        sim_per_frame_s / delay_s,
        started.elapsed().as_secs_f64(),
        what.join(" and ")
    );
    Ok(())
}

fn frames_bar(frames: u64, quiet: bool) -> indicatif::ProgressBar {
    crate::experiment::progress::bar(
        frames,
        quiet,
        "{elapsed_precise} [{bar:30}] {pos}/{len} frames, ETA {eta}  {msg}",
    )
}

fn check_gif_path(out: &Path, force: bool) -> Result<()> {
    let is_gif = out
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("gif"));
    if !is_gif {
        bail!("--out must name a .gif file, got {}", out.display());
    }
    if out.is_dir() {
        bail!("--out {} is a directory", out.display());
    }
    if out.exists() && !force {
        bail!(
            "{} exists; choose another --out or pass --force to overwrite it",
            out.display()
        );
    }
    if let Some(parent) = out.parent().filter(|p| !p.as_os_str().is_empty())
        && !parent.is_dir()
    {
        bail!(
            "--out {}: the directory {} does not exist",
            out.display(),
            parent.display()
        );
    }
    Ok(())
}

/// The frames directory must hold no frames of another render, unless `force` (which
/// removes them, and nothing else).
fn check_frames_dir(dir: &Path, force: bool) -> Result<()> {
    if !dir.exists() {
        return Ok(());
    }
    if !dir.is_dir() {
        bail!("--frames-dir {} is not a directory", dir.display());
    }
    let frames: Vec<PathBuf> = std::fs::read_dir(dir)
        .with_context(|| format!("reading {}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.file_name()
                .and_then(|n| n.to_str())
                .is_some_and(|n| n.starts_with("frame-") && n.ends_with(".png"))
        })
        .collect();
    if frames.is_empty() {
        return Ok(());
    }
    if !force {
        bail!(
            "--frames-dir {} already holds {} frame-*.png files; pass --force to replace them",
            dir.display(),
            frames.len()
        );
    }
    for f in frames {
        std::fs::remove_file(&f).with_context(|| format!("removing {}", f.display()))?;
    }
    Ok(())
}
