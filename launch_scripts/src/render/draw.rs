//! A [`Scene`] to pixels with plotters' bitmap backend (the crate the figures use, with the
//! same embedded font): the arena seen from above with x to the right and y up, the mean
//! emission field as a faint heat map, targets as discs of the found distance, a ring
//! where a target was just found, each robot as a disc at its body's size (at least
//! [`MIN_ROBOT_RADIUS_PX`]) coloured by its controller's phase with a white heading
//! stroke, its trail, a line to the neighbour it follows, and below the arena a caption
//! and a legend.
//!
//! Every colour is one of [`Palette::colours`], so an animation needs one global palette
//! of fewer than 256 colours; the only other colours are the anti-aliased edges of text
//! and discs, which the GIF encoder maps to the nearest palette colour.

use std::panic::{AssertUnwindSafe, catch_unwind};

use epuck_interfaces::robot::Phase;
use plotters::coord::Shift;
use plotters::prelude::*;

use super::scene::{FOUND_MARK_S, Scene, Stage, TargetMark};
use crate::analysis::figures::{FONT_FAMILY, ensure_font};

/// Smallest frame width we draw: below it the caption no longer fits.
pub const MIN_SIZE_PX: u32 = 200;
/// Largest frame width (and height): a GIF's dimensions are 16-bit, and larger frames make
/// animations far beyond what a README can hold.
pub const MAX_SIZE_PX: u32 = 2000;
/// Robots are drawn at their body's size, but never smaller than this, so that a small
/// frame still shows each robot's colour and heading.
pub const MIN_ROBOT_RADIUS_PX: f64 = 3.5;
/// White around the arena, so that its wall is not clipped.
const MARGIN_PX: u32 = 6;
/// Bands of the heat map (besides white): few, so the field reads as faint contours and
/// needs few palette colours.
const HEAT_LEVELS: usize = 6;
/// Shortest segment of a drawn trail, px.
const TRAIL_STEP_PX: i32 = 3;
/// Opacity of the heat map's strongest band over white.
const HEAT_MAX_ALPHA: f64 = 0.38;

/// Okabe–Ito colours (as the figures use), distinct for colour-blind readers.
pub const FORWARD: RGBColor = RGBColor(0, 114, 178);
pub const TURNING: RGBColor = RGBColor(0, 158, 115);
pub const AVOIDING: RGBColor = RGBColor(213, 94, 0);
/// Robots whose activity the source does not give.
pub const NEUTRAL: RGBColor = RGBColor(110, 110, 110);
const TARGET: RGBColor = RGBColor(230, 159, 0);
const FOLLOW: RGBColor = RGBColor(204, 121, 167);
const TRAIL: RGBColor = RGBColor(160, 160, 160);
const WALL: RGBColor = RGBColor(70, 70, 70);
const INK: RGBColor = RGBColor(0, 0, 0);
const PAPER: RGBColor = RGBColor(255, 255, 255);

/// Why a frame could not be drawn.
#[derive(Debug, thiserror::Error)]
pub enum DrawError {
    #[error("--size must be from {MIN_SIZE_PX} to {MAX_SIZE_PX} px, got {0}")]
    Size(u32),
    #[error(
        "the arena ({width_m} m × {height_m} m) cannot be drawn: its sides must be finite, \
         positive and at most 4:1"
    )]
    Arena { width_m: f64, height_m: f64 },
    #[error("drawing a frame failed: {0}")]
    Plotters(String),
}

/// Where things go in a frame of a given width.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Layout {
    pub width_px: u32,
    pub height_px: u32,
    /// Pixels per metre of the arena.
    pub px_per_m: f64,
    arena_height_m: f64,
    /// Top of the caption strip.
    pub caption_top_px: u32,
    font_px: u32,
}

impl Layout {
    /// The layout of frames `width_px` wide for `stage`'s arena.
    pub fn new(width_px: u32, stage: &Stage) -> Result<Self, DrawError> {
        if !(MIN_SIZE_PX..=MAX_SIZE_PX).contains(&width_px) {
            return Err(DrawError::Size(width_px));
        }
        let (w, h) = (stage.arena_width_m, stage.arena_height_m);
        if !(w.is_finite() && h.is_finite() && w > 0.0 && h > 0.0 && h / w <= 4.0 && w / h <= 4.0) {
            return Err(DrawError::Arena {
                width_m: w,
                height_m: h,
            });
        }
        let px_per_m = f64::from(width_px - 2 * MARGIN_PX) / w;
        let arena_px = (h * px_per_m).round() as u32;
        let font_px = (width_px / 38).max(11);
        // Two lines of text and their spacing.
        let caption_px = font_px * 4;
        // At most 4 × MAX_SIZE_PX plus the caption: within a GIF's 16-bit sides.
        let height_px = 2 * MARGIN_PX + arena_px + caption_px;
        Ok(Self {
            width_px,
            height_px,
            px_per_m,
            arena_height_m: h,
            caption_top_px: 2 * MARGIN_PX + arena_px,
            font_px,
        })
    }

    /// Pixel of the arena point `(x_m, y_m)` (y up in the arena, down in the image).
    pub fn to_px(&self, x_m: f64, y_m: f64) -> (i32, i32) {
        let x = f64::from(MARGIN_PX) + x_m * self.px_per_m;
        let y = f64::from(MARGIN_PX) + (self.arena_height_m - y_m) * self.px_per_m;
        (clamp_px(x), clamp_px(y))
    }

    fn length_px(&self, m: f64) -> f64 {
        m * self.px_per_m
    }

    pub fn pixels(&self) -> usize {
        self.width_px as usize * self.height_px as usize
    }
}

/// A coordinate far outside the frame stays far outside, without overflowing.
fn clamp_px(v: f64) -> i32 {
    if v.is_finite() {
        v.round().clamp(-100_000.0, 100_000.0) as i32
    } else {
        -100_000
    }
}

/// The colours a frame is drawn with (index 0 is left free for the GIF's transparency).
#[derive(Debug, Clone, PartialEq)]
pub struct Palette {
    pub colours: Vec<[u8; 3]>,
}

impl Palette {
    /// Every colour [`Painter`] draws with, plus blends of them with white and grey steps,
    /// so that anti-aliased edges keep their look after mapping. Fewer than 256.
    pub fn scene() -> Self {
        let base = [
            PAPER, INK, WALL, TRAIL, FOLLOW, TARGET, FORWARD, TURNING, AVOIDING, NEUTRAL,
        ];
        let mut colours: Vec<[u8; 3]> = base.iter().map(|c| [c.0, c.1, c.2]).collect();
        colours.extend((1..=HEAT_LEVELS).map(heat_colour));
        // Anti-aliased edges of the coloured marks, over white and over the heat map.
        for c in [FOLLOW, TARGET, FORWARD, TURNING, AVOIDING, NEUTRAL, TRAIL] {
            for k in 1..=3 {
                colours.push(mix(PAPER, c, f64::from(k) / 4.0));
            }
            colours.push(mix(RGBColor(255, 225, 170), c, 0.5));
        }
        // Text and its edges.
        colours.extend((1..16).map(|k| {
            let v = (k * 16) as u8;
            [v, v, v]
        }));
        let mut unique: Vec<[u8; 3]> = Vec::with_capacity(colours.len() + 1);
        for c in colours {
            if !unique.contains(&c) {
                unique.push(c);
            }
        }
        // Index 0, the GIF's transparent index, is white too: a viewer that ignores
        // transparency shows the background.
        unique.insert(0, [255, 255, 255]);
        Self { colours: unique }
    }
}

fn mix(under: RGBColor, over: RGBColor, alpha: f64) -> [u8; 3] {
    let m = |a: u8, b: u8| (f64::from(a) * (1.0 - alpha) + f64::from(b) * alpha).round() as u8;
    [m(under.0, over.0), m(under.1, over.1), m(under.2, over.2)]
}

/// Band `level` (1..=HEAT_LEVELS) of the heat map: the target colour, faint over white.
fn heat_colour(level: usize) -> [u8; 3] {
    mix(
        PAPER,
        TARGET,
        HEAT_MAX_ALPHA * level as f64 / HEAT_LEVELS as f64,
    )
}

/// One frame's pixels, RGB, row by row from the top.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    pub width_px: u32,
    pub height_px: u32,
    pub rgb: Vec<u8>,
}

/// Draws scenes of one layout; keeps the heat map of the last set of targets, which
/// changes only when a target is found.
pub struct Painter {
    layout: Layout,
    background: Vec<u8>,
    background_of: Option<Vec<(f64, f64, f64)>>,
}

impl Painter {
    pub fn new(layout: Layout) -> Result<Self, DrawError> {
        ensure_font().map_err(|e| DrawError::Plotters(e.to_string()))?;
        Ok(Self {
            layout,
            background: Vec::new(),
            background_of: None,
        })
    }

    pub fn layout(&self) -> &Layout {
        &self.layout
    }

    /// A new frame of `scene`.
    pub fn draw(&mut self, scene: &Scene) -> Result<Frame, DrawError> {
        let mut frame = Frame {
            width_px: self.layout.width_px,
            height_px: self.layout.height_px,
            rgb: Vec::new(),
        };
        self.draw_into(scene, &mut frame)?;
        Ok(frame)
    }

    /// `scene` into `frame` (its buffer reused).
    pub fn draw_into(&mut self, scene: &Scene, frame: &mut Frame) -> Result<(), DrawError> {
        let key: Vec<(f64, f64, f64)> = scene
            .targets
            .iter()
            .map(|t| (t.x_m, t.y_m, t.power))
            .collect();
        if self.background_of.as_ref() != Some(&key) {
            self.background = heat_map(&self.layout, &scene.stage, &scene.targets);
            self.background_of = Some(key);
        }
        frame.width_px = self.layout.width_px;
        frame.height_px = self.layout.height_px;
        frame.rgb.clear();
        frame.rgb.extend_from_slice(&self.background);
        let layout = self.layout;
        let drawn = catch_unwind(AssertUnwindSafe(|| -> Result<(), String> {
            let root =
                BitMapBackend::with_buffer(&mut frame.rgb, (layout.width_px, layout.height_px))
                    .into_drawing_area();
            draw_marks(&root, &layout, scene).map_err(|e| e.to_string())?;
            root.present().map_err(|e| e.to_string())
        }));
        match drawn {
            Ok(r) => r.map_err(DrawError::Plotters),
            Err(_) => Err(DrawError::Plotters("plotters panicked".into())),
        }
    }
}

/// White, with the arena's mean emission field in [`HEAT_LEVELS`] bands on a log scale
/// from the noise's mean (white) to the sensor's limit: the intensity falls as 1/d², so a
/// linear scale would show only a dot at each target.
fn heat_map(layout: &Layout, stage: &Stage, targets: &[TargetMark]) -> Vec<u8> {
    let mut rgb = vec![255u8; layout.pixels() * 3];
    let floor = (stage.noise_sigma * (2.0 / std::f64::consts::PI).sqrt()).max(1e-3);
    let span = (stage.max_intensity / floor).ln();
    if targets.is_empty() || !(span.is_finite() && span > 0.0) {
        return rgb;
    }
    let colours: Vec<[u8; 3]> = (0..=HEAT_LEVELS)
        .map(|k| {
            if k == 0 {
                [255, 255, 255]
            } else {
                heat_colour(k)
            }
        })
        .collect();
    let (x0, y0) = layout.to_px(0.0, stage.arena_height_m);
    let (x1, y1) = layout.to_px(stage.arena_width_m, 0.0);
    let clamp_x = |v: i32| v.clamp(0, layout.width_px as i32) as u32;
    let clamp_y = |v: i32| v.clamp(0, layout.caption_top_px as i32) as u32;
    for py in clamp_y(y0)..clamp_y(y1) {
        for px in clamp_x(x0)..clamp_x(x1) {
            let x_m = (f64::from(px) + 0.5 - f64::from(MARGIN_PX)) / layout.px_per_m;
            let y_m = stage.arena_height_m
                - (f64::from(py) + 0.5 - f64::from(MARGIN_PX)) / layout.px_per_m;
            let i = stage.mean_intensity(targets, x_m, y_m);
            let frac = ((i / floor).ln() / span).clamp(0.0, 1.0);
            let level = ((frac * (HEAT_LEVELS + 1) as f64) as usize).min(HEAT_LEVELS);
            let at = (py as usize * layout.width_px as usize + px as usize) * 3;
            rgb[at..at + 3].copy_from_slice(&colours[level]);
        }
    }
    rgb
}

type DrawResult = Result<(), Box<dyn std::error::Error>>;

fn phase_colour(phase: Option<Phase>) -> RGBColor {
    match phase {
        Some(Phase::Forward) => FORWARD,
        Some(Phase::Turning) => TURNING,
        Some(Phase::Avoiding) => AVOIDING,
        None => NEUTRAL,
    }
}

fn font(size_px: u32) -> TextStyle<'static> {
    TextStyle::from((FONT_FAMILY, size_px).into_font()).color(&INK)
}

fn text_width_px(text: &str, size_px: u32) -> i32 {
    match (FONT_FAMILY, size_px).into_font().box_size(text) {
        Ok((w, _)) => w as i32,
        Err(_) => (text.chars().count() as u32 * size_px * 6 / 10) as i32,
    }
}

fn draw_marks<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    layout: &Layout,
    scene: &Scene,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let stage = &scene.stage;
    let robot_r = layout
        .length_px(stage.body_radius_m)
        .max(MIN_ROBOT_RADIUS_PX);
    let found_r = layout.length_px(stage.found_distance_m).max(2.0);

    // Everything in the arena is drawn on an area clipped to its wall, so that the mark of
    // a target found near the wall ends there instead of outside the frame.
    let (ax0, ay0) = layout.to_px(0.0, stage.arena_height_m);
    let (ax1, ay1) = layout.to_px(stage.arena_width_m, 0.0);
    let arena = root.clone().shrink(
        (ax0, ay0),
        ((ax1 - ax0).max(1) as u32, (ay1 - ay0).max(1) as u32),
    );
    let clip = (ax1 - ax0, ay1 - ay0);
    let at = |x_m: f64, y_m: f64| {
        let (x, y) = layout.to_px(x_m, y_m);
        (x - ax0, y - ay0)
    };

    // Trails first, under everything.
    for robot in scene.robots.iter().flatten() {
        if robot.trail.len() >= 2 {
            let points = trail_points(robot.trail.iter().map(|&(x, y)| at(x, y)));
            for w in points.windows(2) {
                thin_line(&arena, clip, w[0], w[1], TRAIL)?;
            }
        }
    }
    // Targets: the disc within which a robot finds them.
    for t in &scene.targets {
        let c = at(t.x_m, t.y_m);
        let r = found_r.round() as i32;
        arena.draw(&Circle::new(c, r, TARGET.filled()))?;
        arena.draw(&Circle::new(c, r, INK.stroke_width(1)))?;
    }
    // Where targets were just found: a ring that widens as it ages.
    for f in &scene.found {
        let c = at(f.x_m, f.y_m);
        let grown = found_r * (1.0 + 2.0 * (f.age_s / FOUND_MARK_S).clamp(0.0, 1.0));
        arena.draw(&Circle::new(c, grown.round() as i32, INK.stroke_width(2)))?;
    }
    // Lines to the neighbours followed.
    for robot in scene.robots.iter().flatten() {
        let followed = robot
            .activity
            .and_then(|a| a.following)
            .and_then(|j| scene.robots.get(j as usize))
            .and_then(Option::as_ref);
        if let Some(other) = followed {
            let from = at(robot.pose.x_m, robot.pose.y_m);
            let to = at(other.pose.x_m, other.pose.y_m);
            thin_line(&arena, clip, from, to, FOLLOW)?;
        }
    }
    // Robots, with their heading.
    let r = robot_r.round() as i32;
    for robot in scene.robots.iter().flatten() {
        let c = at(robot.pose.x_m, robot.pose.y_m);
        let colour = phase_colour(robot.activity.map(|a| a.phase));
        arena.draw(&Circle::new(c, r, colour.filled()))?;
        let (s, co) = robot.pose.heading_rad.sin_cos();
        let tip = (
            c.0 + (co * robot_r).round() as i32,
            c.1 - (s * robot_r).round() as i32,
        );
        arena.draw(&PathElement::new(vec![c, tip], PAPER.stroke_width(2)))?;
    }
    // The wall, over the marks' clipped edges.
    root.draw(&Rectangle::new(
        [(ax0 - 1, ay0 - 1), (ax1 + 1, ay1 + 1)],
        WALL.stroke_width(2),
    ))?;
    draw_caption(root, layout, scene)
}

/// A one-pixel line from `from` to `to` in `colour`, pixels outside `0..clip` left alone
/// (Bresenham). Not plotters' one-pixel line: it anti-aliases, which leaves gaps in
/// short shallow segments and blends that the GIF palette does not hold.
fn thin_line<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    clip: (i32, i32),
    from: (i32, i32),
    to: (i32, i32),
    colour: RGBColor,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let (mut x, mut y) = from;
    let (dx, dy) = ((to.0 - x).abs(), -(to.1 - y).abs());
    let (sx, sy) = ((to.0 - x).signum(), (to.1 - y).signum());
    let mut err = dx + dy;
    // Coordinates are clamped to ±10⁵ px (`clamp_px`), so this ends within 2·10⁵ steps.
    loop {
        if (0..clip.0).contains(&x) && (0..clip.1).contains(&y) {
            area.draw_pixel((x, y), &colour)?;
        }
        if (x, y) == to {
            return Ok(());
        }
        let e2 = 2 * err;
        if e2 >= dy {
            err += dy;
            x += sx;
        }
        if e2 <= dx {
            err += dx;
            y += sy;
        }
    }
}

/// A trail's pixels thinned to points at least [`TRAIL_STEP_PX`] apart (and its last):
/// a robot moves about a pixel per control step, and a polyline of one-pixel segments
/// comes out dotted.
fn trail_points(points: impl Iterator<Item = (i32, i32)>) -> Vec<(i32, i32)> {
    let mut out: Vec<(i32, i32)> = Vec::new();
    let mut last = None;
    for p in points {
        last = Some(p);
        let far = out.last().is_none_or(|q| {
            let (dx, dy) = (p.0 - q.0, p.1 - q.1);
            dx * dx + dy * dy >= TRAIL_STEP_PX * TRAIL_STEP_PX
        });
        if far {
            out.push(p);
        }
    }
    if let Some(p) = last
        && out.last() != Some(&p)
    {
        out.push(p);
    }
    out
}

/// The strip under the arena: where the frame stands, then the legend.
fn draw_caption<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    layout: &Layout,
    scene: &Scene,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let f = layout.font_px;
    let fi = f as i32;
    let top = layout.caption_top_px as i32;
    let x0 = MARGIN_PX as i32;
    root.draw(&Rectangle::new(
        [(0, top), (layout.width_px as i32, layout.height_px as i32)],
        PAPER.filled(),
    ))?;
    let c = &scene.caption;
    let mut line = Vec::new();
    if let Some(i) = c.iteration {
        line.push(format!("iteration {i}"));
    }
    if let Some(e) = c.evaluation {
        line.push(match &c.purpose {
            Some(p) => format!("evaluation {e} ({p})"),
            None => format!("evaluation {e}"),
        });
    }
    line.push(match c.evaluation_s {
        Some(total) => format!("t = {:.1} / {total:.0} s", c.time_s),
        None => format!("t = {:.1} s", c.time_s),
    });
    line.push(format!("targets found {}", c.targets_found));
    root.draw(&Text::new(line.join("  ·  "), (x0, top + fi / 3), font(f)))?;

    // Legend: symbol, then its words.
    let y = top + fi * 2;
    let mid = y + fi / 2;
    let dot = (fi * 2 / 5).max(3);
    let gap = fi;
    let mut x = x0;
    let item = |x: &mut i32, label: &str| -> DrawResult {
        root.draw(&Text::new(label.to_string(), (*x, y), font(f)))?;
        *x += text_width_px(label, f) + gap;
        Ok(())
    };
    if scene.activity_known {
        for (colour, label) in [
            (FORWARD, "forward"),
            (TURNING, "turning"),
            (AVOIDING, "avoiding"),
        ] {
            root.draw(&Circle::new((x + dot, mid), dot, colour.filled()))?;
            x += 2 * dot + 4;
            item(&mut x, label)?;
        }
        root.draw(&PathElement::new(
            vec![(x, mid), (x + 3 * dot, mid)],
            FOLLOW.stroke_width(2),
        ))?;
        x += 3 * dot + 4;
        item(&mut x, "follows")?;
    } else {
        root.draw(&Circle::new((x + dot, mid), dot, NEUTRAL.filled()))?;
        x += 2 * dot + 4;
        item(&mut x, "robot (activity not recorded)")?;
    }
    root.draw(&Circle::new((x + dot, mid), dot, TARGET.filled()))?;
    root.draw(&Circle::new((x + dot, mid), dot, INK.stroke_width(1)))?;
    x += 2 * dot + 4;
    item(&mut x, "target")?;
    root.draw(&Circle::new((x + dot, mid), dot, INK.stroke_width(2)))?;
    x += 2 * dot + 4;
    item(&mut x, "found")?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::scene::{Caption, RobotMark};
    use epuck_interfaces::config::ExperimentConfig;
    use epuck_interfaces::robot::{Activity, Pose2};

    fn scene() -> Scene {
        let stage = Stage::of(&ExperimentConfig::default());
        Scene {
            stage,
            caption: Caption::default(),
            targets: vec![TargetMark {
                x_m: 1.0,
                y_m: 3.0,
                power: 10.0,
            }],
            found: vec![],
            robots: vec![Some(RobotMark {
                pose: Pose2 {
                    x_m: 3.0,
                    y_m: 1.0,
                    heading_rad: 0.0,
                },
                activity: Some(Activity {
                    phase: Phase::Avoiding,
                    following: None,
                }),
                trail: vec![(2.9, 1.0), (3.0, 1.0)],
            })],
            activity_known: true,
        }
    }

    fn pixel(f: &Frame, (x, y): (i32, i32)) -> [u8; 3] {
        let at = (y as usize * f.width_px as usize + x as usize) * 3;
        [f.rgb[at], f.rgb[at + 1], f.rgb[at + 2]]
    }

    #[test]
    fn robots_targets_and_field_are_where_the_scene_says() {
        let s = scene();
        let layout = Layout::new(400, &s.stage).unwrap();
        assert_eq!(layout.width_px, 400);
        assert!(layout.height_px > 400);
        let mut p = Painter::new(layout).unwrap();
        let f = p.draw(&s).unwrap();
        assert_eq!(f.rgb.len(), layout.pixels() * 3);
        // The robot's body, off its heading stroke (which points along +x).
        let (rx, ry) = layout.to_px(3.0, 1.0);
        assert_eq!(pixel(&f, (rx - 2, ry)), [213, 94, 0]);
        // The target's disc.
        let t = layout.to_px(1.0, 3.0);
        assert_eq!(pixel(&f, t), [230, 159, 0]);
        // The field: tinted near the target, white far away.
        let near = layout.to_px(1.3, 3.0);
        assert_ne!(pixel(&f, near), [255, 255, 255]);
        let far = layout.to_px(3.9, 0.1);
        assert_eq!(pixel(&f, far), [255, 255, 255]);
        // Every pixel outside text and edges is a palette colour.
        let palette = Palette::scene();
        assert!(palette.colours.len() < 256);
        let exact = f
            .rgb
            .chunks(3)
            .filter(|c| palette.colours.contains(&[c[0], c[1], c[2]]))
            .count();
        assert!(exact as f64 > 0.98 * layout.pixels() as f64, "{exact}");
    }

    #[test]
    fn bad_sizes_and_arenas_are_refused() {
        let mut stage = scene().stage;
        assert!(matches!(Layout::new(10, &stage), Err(DrawError::Size(10))));
        assert!(Layout::new(MAX_SIZE_PX + 1, &stage).is_err());
        stage.arena_width_m = f64::NAN;
        assert!(matches!(
            Layout::new(400, &stage),
            Err(DrawError::Arena { .. })
        ));
        stage.arena_width_m = 100.0;
        assert!(Layout::new(400, &stage).is_err());
        // The tallest arena allowed is drawn whole, caption included.
        stage.arena_width_m = 1.0;
        let layout = Layout::new(MIN_SIZE_PX, &stage).unwrap();
        assert!(layout.height_px > 4 * (MIN_SIZE_PX - 2 * MARGIN_PX));
        let mut s = scene();
        s.stage = stage;
        let f = Painter::new(layout).unwrap().draw(&s).unwrap();
        assert_eq!(f.rgb.len(), layout.pixels() * 3);
    }
}
