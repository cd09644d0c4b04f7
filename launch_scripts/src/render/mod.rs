//! `swarm render`: an animation of one evaluation, from a bag or replayed in process.
//!
//! - [`scene`]: what one frame shows (pure): arena and emission model, targets and where
//!   they were just found, robots with pose, controller phase, trail and the neighbour
//!   followed;
//! - [`draw`]: a scene to RGB pixels (plotters, the figures' font);
//! - [`gif`]: frames to an animated GIF in memory (the `gif` crate, one global palette,
//!   only what changed stored per frame), and decoding it back;
//! - two sources of scenes: [`replay`] (an in-process [`crate::experiment::watch::Watcher`]
//!   on the run replayed from its configuration and seed) and [`bag`] (a recorded bag).
//!
//! [`Renderer`] ties painter and encoder together; [`job`] runs one render (a source's
//! scenes into a renderer, replay and painter on two threads); the command
//! (`cli::render`) checks its flags, shows progress and writes the files.

pub mod bag;
pub mod draw;
pub mod gif;
pub mod job;
pub mod replay;
pub mod scene;

#[cfg(test)]
mod tests;

use draw::{DrawError, Frame, Layout, Painter, Palette};
use gif::{Animation, AnimationError};
use scene::{Scene, Stage};

/// Width of a frame, px: 128 px per metre of the paper's 4-m arena, so a robot's body
/// (3.7 cm) is a 10-px disc; two fit side by side in a README.
pub const DEFAULT_SIZE_PX: u32 = 520;
/// Frames per second of the animation.
pub const DEFAULT_FPS: u32 = 10;
/// Control steps per frame: 8 × 64 ms = 0.512 s of sim time, so at 10 fps a 120-s
/// evaluation plays in 23.5 s (5.1× real time) in 235 frames, ≈ 2–3 MB (BENCHMARKS.md).
/// A robot moves at most 6.5 cm (8 px) between frames.
pub const DEFAULT_EVERY_STEPS: u64 = 8;
/// Seconds of path each robot drags behind it.
pub const DEFAULT_TRAIL_S: f64 = 4.0;
/// Above 50 fps (a 2-cs delay) browsers slow GIFs down to 10 fps.
pub const MAX_FPS: u32 = 50;
pub const MAX_EVERY_STEPS: u64 = 100_000;
pub const MAX_TRAIL_S: f64 = 120.0;
/// Frames × pixels per frame at most: the GIF is assembled in memory before it is written
/// atomically, and LZW may take up to ≈ 1.5 bytes per pixel for frames that change
/// everywhere, so this bounds its memory to about 800 MiB (a 120-s evaluation at the
/// defaults is ≈ 0.13 Gpx).
pub const MAX_FRAME_PIXELS: u64 = 1 << 29;
/// The last frame is held this long, so that the loop's restart is visible.
const HOLD_LAST_CS: u16 = 150;

/// How to render: sizes and sampling, checked before anything is allocated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RenderSettings {
    pub size_px: u32,
    pub fps: u32,
    pub every_steps: u64,
    pub trail_s: f64,
}

impl Default for RenderSettings {
    fn default() -> Self {
        Self {
            size_px: DEFAULT_SIZE_PX,
            fps: DEFAULT_FPS,
            every_steps: DEFAULT_EVERY_STEPS,
            trail_s: DEFAULT_TRAIL_S,
        }
    }
}

impl RenderSettings {
    /// Each value in its range; the error names the flag.
    pub fn check(&self) -> Result<(), String> {
        if !(draw::MIN_SIZE_PX..=draw::MAX_SIZE_PX).contains(&self.size_px) {
            return Err(format!(
                "--size must be from {} to {} px, got {}",
                draw::MIN_SIZE_PX,
                draw::MAX_SIZE_PX,
                self.size_px
            ));
        }
        if !(1..=MAX_FPS).contains(&self.fps) {
            return Err(format!(
                "--fps must be from 1 to {MAX_FPS}, got {}",
                self.fps
            ));
        }
        if !(1..=MAX_EVERY_STEPS).contains(&self.every_steps) {
            return Err(format!(
                "--every-steps must be from 1 to {MAX_EVERY_STEPS}, got {}",
                self.every_steps
            ));
        }
        if !(self.trail_s.is_finite() && (0.0..=MAX_TRAIL_S).contains(&self.trail_s)) {
            return Err(format!(
                "--trail-s must be from 0 to {MAX_TRAIL_S} s, got {}",
                self.trail_s
            ));
        }
        Ok(())
    }

    /// The GIF's delay per frame, hundredths of a second (GIF delays are whole ones).
    pub fn delay_cs(&self) -> u16 {
        (100.0 / f64::from(self.fps.max(1))).round().max(2.0) as u16
    }

    /// Refuse `frames` frames of `layout` that would exceed [`MAX_FRAME_PIXELS`].
    pub fn check_frames(&self, frames: u64, layout: &Layout) -> Result<(), String> {
        let pixels = frames.saturating_mul(layout.pixels() as u64);
        if pixels > MAX_FRAME_PIXELS {
            return Err(format!(
                "{frames} frames of {} × {} px are {:.2} Gpx, more than the {:.2} Gpx an \
                 animation may hold in memory: raise --every-steps or lower --size",
                layout.width_px,
                layout.height_px,
                pixels as f64 * 1e-9,
                MAX_FRAME_PIXELS as f64 * 1e-9
            ));
        }
        Ok(())
    }
}

/// Why rendering stopped.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    #[error(transparent)]
    Draw(#[from] DrawError),
    #[error(transparent)]
    Animation(#[from] AnimationError),
    #[error("{0}")]
    TooLarge(String),
}

/// Scenes in, frames drawn and (optionally) added to a GIF.
pub struct Renderer {
    painter: Painter,
    animation: Option<Animation>,
    frame: Frame,
    frames: u64,
    max_frames: u64,
}

impl Renderer {
    /// A renderer for frames of `stage` with `settings` (checked), at most `max_frames`
    /// of them (checked against [`MAX_FRAME_PIXELS`]), making a GIF if `gif`.
    pub fn new(
        stage: &Stage,
        settings: &RenderSettings,
        max_frames: u64,
        gif: bool,
    ) -> Result<Self, RenderError> {
        settings.check().map_err(RenderError::TooLarge)?;
        let layout = Layout::new(settings.size_px, stage)?;
        settings
            .check_frames(max_frames, &layout)
            .map_err(RenderError::TooLarge)?;
        let animation = if gif {
            Some(Animation::new(
                layout.width_px,
                layout.height_px,
                &Palette::scene(),
                settings.delay_cs(),
            )?)
        } else {
            None
        };
        Ok(Self {
            painter: Painter::new(layout)?,
            animation,
            frame: Frame {
                width_px: layout.width_px,
                height_px: layout.height_px,
                rgb: Vec::new(),
            },
            frames: 0,
            max_frames,
        })
    }

    pub fn layout(&self) -> &Layout {
        self.painter.layout()
    }

    /// Draw `scene`, add it to the GIF, and return the frame (to be written as a PNG).
    pub fn push(&mut self, scene: &Scene) -> Result<&Frame, RenderError> {
        if self.frames >= self.max_frames {
            return Err(RenderError::TooLarge(format!(
                "more than the {} frames planned for (a longer evaluation than its \
                 configuration says?)",
                self.max_frames
            )));
        }
        self.painter.draw_into(scene, &mut self.frame)?;
        if let Some(a) = self.animation.as_mut() {
            a.push(&self.frame)?;
        }
        self.frames += 1;
        Ok(&self.frame)
    }

    /// The frame drawn last, if any.
    pub fn last_frame(&self) -> Option<&Frame> {
        (self.frames > 0).then_some(&self.frame)
    }

    pub fn frames(&self) -> u64 {
        self.frames
    }

    /// The GIF's bytes (`None` if no GIF was asked for).
    pub fn finish(self) -> Result<Option<Vec<u8>>, RenderError> {
        match self.animation {
            Some(a) => Ok(Some(a.finish(HOLD_LAST_CS)?)),
            None => Ok(None),
        }
    }
}

/// A frame as PNG bytes.
pub fn png_bytes(frame: &Frame) -> Result<Vec<u8>, png::EncodingError> {
    let mut out = Vec::new();
    {
        let mut encoder = png::Encoder::new(&mut out, frame.width_px, frame.height_px);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        let mut writer = encoder.write_header()?;
        writer.write_image_data(&frame.rgb)?;
    }
    Ok(out)
}
