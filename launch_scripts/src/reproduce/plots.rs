//! Figures for the reproduction report: line charts of mean ± standard error over time
//! (optionally split into two panels with independent y axes, like Fig. 4 of Pugh & Martinoli)
//! and grouped bar charts with error bars.
//!
//! Every function writes both `<stem>.png` and `<stem>.svg` (1000×650 px, white background).
//! All text is set in DejaVu Sans, embedded in the binary and registered with plotters'
//! `ab_glyph` font table under the family name `sans-serif`, so no system font library
//! (fontconfig, freetype) is needed. The SVG keeps text as `<text>` elements.
//!
//! Inputs are cleaned rather than trusted: points whose x or mean is not finite are skipped
//! (together with their error bar), a non-finite or zero standard error draws the point without
//! an error bar, negative standard errors are taken by absolute value, and series or categories
//! without any usable value still get their legend entry (a panel with no data at all says so).
//! Degenerate ranges (a single point, all-equal values) are widened around the value.

use std::ops::Range;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, Ranged};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{FontStyle, register_font};

/// Width of every figure, in pixels (PNG) or user units (SVG).
pub const WIDTH: u32 = 1000;
/// Height of every figure, in pixels (PNG) or user units (SVG).
pub const HEIGHT: u32 = 650;
/// The font family every text element uses; the embedded font is registered under this name.
pub const FONT_FAMILY: &str = "sans-serif";

/// DejaVu Sans 2.37 (Bitstream Vera licence, see `assets/DejaVuSans-LICENSE.txt`).
static FONT_BYTES: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");

// Font sizes as plotters takes them (the `ab_glyph` backend draws glyphs at about 0.8 of this).
const TITLE_FONT: u32 = 30;
const CAPTION_FONT: u32 = 24;
const DESC_FONT: u32 = 21;
const TICK_FONT: u32 = 18;
const LEGEND_FONT: u32 = 19;
const MARGIN: u32 = 15;
const X_LABEL_AREA: u32 = 55;
const Y_LABEL_AREA: u32 = 80;
/// Pixel width reserved for the legend's line/marker sample.
const LEGEND_SAMPLE: u32 = 36;
/// Approximate heights, used only to place the legend where it hides the least data.
const TITLE_HEIGHT_ESTIMATE: u32 = 42;
const CAPTION_HEIGHT_ESTIMATE: u32 = 32;

/// Why a figure could not be written.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// plotters failed (or panicked) while drawing; the message is plotters' error text.
    #[error("drawing {path} failed: {message}")]
    Drawing { path: PathBuf, message: String },
    /// Writing an output file failed.
    #[error("cannot write {path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// The embedded font could not be registered with plotters.
    #[error("cannot register the embedded font: {0}")]
    Font(String),
    /// The input cannot be drawn (empty stem, non-finite split point, values too large).
    #[error("cannot plot: {0}")]
    InvalidInput(String),
}

/// One curve: (x, mean, standard error) points; error bars are mean ± sem.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    pub name: String,
    pub points: Vec<(f64, f64, f64)>,
}

/// A line chart with error bars, one curve per [`Series`].
#[derive(Debug, Clone, Copy)]
pub struct LineChart<'a> {
    pub title: &'a str,
    pub x_label: &'a str,
    pub y_label: &'a str,
    pub series: &'a [Series],
    /// Fig. 4 of the paper: the later part of the run has a much larger scale. `Some(x0)` draws two panels side by side
    /// sharing the x convention: points with x < x0 on the left panel, x >= x0 on the right panel, each with its own y axis
    /// (the paper rescaled the later half instead; independent axes show the same thing without a chosen factor).
    pub split_at: Option<f64>,
}

/// Grouped bars with error bars: one group per category (e.g. lbest, ibest, gbest), one bar per series in each group
/// (e.g. "final average", "best found"); values[i] is (mean, sem) for category i.
#[derive(Debug, Clone, PartialEq)]
pub struct BarSeries {
    pub name: String,
    pub values: Vec<(f64, f64)>,
}

/// A grouped bar chart; the y axis starts at 0 (or below, if a bar is negative).
#[derive(Debug, Clone, Copy)]
pub struct BarChart<'a> {
    pub title: &'a str,
    pub y_label: &'a str,
    pub categories: &'a [String],
    pub series: &'a [BarSeries],
}

/// Registers the embedded DejaVu Sans as plotters' `sans-serif` family, once per process.
/// Safe to call from several threads; later calls return the first call's outcome.
pub fn ensure_font() -> Result<(), PlotError> {
    static REGISTERED: OnceLock<Result<(), String>> = OnceLock::new();
    REGISTERED
        .get_or_init(|| {
            register_font(FONT_FAMILY, FontStyle::Normal, FONT_BYTES)
                .map_err(|_| "the embedded DejaVu Sans is not a valid font file".to_string())
        })
        .clone()
        .map_err(PlotError::Font)
}

/// Draws a line chart with error bars to `<stem>.png` and `<stem>.svg`.
pub fn line_chart(stem: &Path, chart: &LineChart) -> Result<(), PlotError> {
    ensure_font()?;
    let plan = plan_line_chart(chart)?;
    write_figure(stem, &plan)
}

/// Draws a grouped bar chart with error bars to `<stem>.png` and `<stem>.svg`.
pub fn bar_chart(stem: &Path, chart: &BarChart) -> Result<(), PlotError> {
    ensure_font()?;
    let plan = plan_bar_chart(chart)?;
    write_figure(stem, &plan)
}

// ---------------------------------------------------------------------------------------------
// Output

type DynError = Box<dyn std::error::Error>;

/// A figure that can be drawn on any plotters backend.
trait Figure {
    fn render<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), DynError>
    where
        DB::ErrorType: 'static;
}

fn with_extension_appended(stem: &Path, ext: &str) -> PathBuf {
    let mut name = stem.as_os_str().to_os_string();
    name.push(".");
    name.push(ext);
    PathBuf::from(name)
}

/// Fills, draws and presents; a panic inside plotters becomes an error message.
fn render_guarded<DB: DrawingBackend, F: Figure>(
    root: &DrawingArea<DB, Shift>,
    figure: &F,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let outcome = catch_unwind(AssertUnwindSafe(|| -> Result<(), DynError> {
        root.fill(&WHITE)?;
        figure.render(root)?;
        root.present()?;
        Ok(())
    }));
    match outcome {
        Ok(Ok(())) => Ok(()),
        Ok(Err(e)) => Err(e.to_string()),
        Err(payload) => Err(match payload.downcast_ref::<&str>() {
            Some(s) => format!("plotters panicked: {s}"),
            None => match payload.downcast_ref::<String>() {
                Some(s) => format!("plotters panicked: {s}"),
                None => "plotters panicked".to_string(),
            },
        }),
    }
}

fn write_figure<F: Figure>(stem: &Path, figure: &F) -> Result<(), PlotError> {
    if stem.as_os_str().is_empty() {
        return Err(PlotError::InvalidInput("the output stem is empty".into()));
    }
    let svg_path = with_extension_appended(stem, "svg");
    let png_path = with_extension_appended(stem, "png");

    // SVG first, into memory: a missing directory then shows up as a plain I/O error.
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (WIDTH, HEIGHT)).into_drawing_area();
        render_guarded(&root, figure).map_err(|message| PlotError::Drawing {
            path: svg_path.clone(),
            message,
        })?;
    }
    std::fs::write(&svg_path, svg).map_err(|source| PlotError::Io {
        path: svg_path.clone(),
        source,
    })?;

    let root = BitMapBackend::new(&png_path, (WIDTH, HEIGHT)).into_drawing_area();
    render_guarded(&root, figure).map_err(|message| PlotError::Drawing {
        path: png_path.clone(),
        message,
    })
}

// ---------------------------------------------------------------------------------------------
// Style

fn text_style(size: u32) -> TextStyle<'static> {
    TextStyle::from((FONT_FAMILY, size).into_font()).color(&BLACK)
}

/// Okabe–Ito colours (distinct for colour-blind readers and in print), then plotters' palette.
fn series_color(i: usize) -> RGBColor {
    const OKABE_ITO: [RGBColor; 7] = [
        RGBColor(0, 114, 178),   // blue
        RGBColor(213, 94, 0),    // vermillion
        RGBColor(0, 158, 115),   // bluish green
        RGBColor(204, 121, 167), // reddish purple
        RGBColor(230, 159, 0),   // orange
        RGBColor(86, 180, 233),  // sky blue
        RGBColor(0, 0, 0),       // black
    ];
    match OKABE_ITO.get(i) {
        Some(c) => *c,
        None => {
            let (r, g, b) = Palette99::pick(i - OKABE_ITO.len()).rgb();
            RGBColor(r, g, b)
        }
    }
}

/// Marker shapes, so that curves stay apart in grey-scale print too.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Marker {
    Circle,
    Square,
    TriangleUp,
    Diamond,
    TriangleDown,
    Cross,
}

impl Marker {
    fn for_series(i: usize) -> Self {
        const ALL: [Marker; 6] = [
            Marker::Circle,
            Marker::Square,
            Marker::TriangleUp,
            Marker::Diamond,
            Marker::TriangleDown,
            Marker::Cross,
        ];
        ALL[i % ALL.len()]
    }
}

/// Binds `$make` to a closure building the marker `$kind` (half-size `$s` pixels, colour
/// `$color`) centred on a point of any coordinate system, then evaluates `$body`. A macro rather
/// than a function because every shape is a different element type (and plotters' `DynElement`
/// cannot be drawn on a backend that borrows, like `BitMapBackend`).
macro_rules! with_marker {
    ($kind:expr, $s:expr, $color:expr, |$make:ident| $body:expr) => {{
        let s: i32 = $s;
        let color: RGBColor = $color;
        let fill = color.filled();
        match $kind {
            Marker::Circle => {
                let $make = move |at| EmptyElement::at(at) + Circle::new((0, 0), s, fill);
                $body
            }
            Marker::Square => {
                let $make =
                    move |at| EmptyElement::at(at) + Rectangle::new([(-s, -s), (s, s)], fill);
                $body
            }
            Marker::TriangleUp => {
                let $make = move |at| {
                    EmptyElement::at(at)
                        + Polygon::new(vec![(0, -s - 1), (s + 1, s), (-s - 1, s)], fill)
                };
                $body
            }
            Marker::Diamond => {
                let $make = move |at| {
                    EmptyElement::at(at)
                        + Polygon::new(vec![(0, -s - 1), (s + 1, 0), (0, s + 1), (-s - 1, 0)], fill)
                };
                $body
            }
            Marker::TriangleDown => {
                let $make = move |at| {
                    EmptyElement::at(at)
                        + Polygon::new(vec![(0, s + 1), (s + 1, -s), (-s - 1, -s)], fill)
                };
                $body
            }
            Marker::Cross => {
                let $make =
                    move |at| EmptyElement::at(at) + Cross::new((0, 0), s, color.stroke_width(2));
                $body
            }
        }
    }};
}

/// Tick-label formatting chosen once per axis from its range.
#[derive(Debug, Clone, Copy)]
struct TickFormat {
    scientific: bool,
    decimals: usize,
    /// Values closer to 0 than this print as "0" (avoids "-0.0" and 1e-17 noise).
    zero: f64,
}

impl TickFormat {
    fn for_range(lo: f64, hi: f64) -> Self {
        let span = (hi - lo).abs();
        let step = span / 10.0;
        let magnitude = lo.abs().max(hi.abs());
        // plotters puts at most 10 labels at multiples of 1, 2 or 5 × 10^k: its step is at
        // least the smallest such multiple above span / 10, whose exponent is taken here.
        let step_exp = if step > 0.0 && step.is_finite() {
            let e = step.log10().floor();
            let mantissa = step / 10f64.powf(e);
            if mantissa > 5.0 * (1.0 + 1e-9) {
                e + 1.0
            } else {
                e
            }
        } else {
            0.0
        };
        let scientific = magnitude >= 1e6 || (magnitude > 0.0 && magnitude < 1e-3);
        let decimals = if scientific {
            let mag_exp = if magnitude > 0.0 {
                magnitude.log10().floor()
            } else {
                0.0
            };
            (mag_exp - step_exp).clamp(0.0, 10.0) as usize
        } else {
            (-step_exp).clamp(0.0, 10.0) as usize
        };
        Self {
            scientific,
            decimals,
            zero: step * 1e-6,
        }
    }

    fn format(&self, v: f64) -> String {
        if !v.is_finite() {
            return String::new();
        }
        if v.abs() <= self.zero {
            return "0".to_string();
        }
        let d = self.decimals;
        if self.scientific {
            format!("{v:.d$e}")
        } else {
            format!("{v:.d$}")
        }
    }
}

/// Text that plotters would render, measured with the registered font; a rough estimate if
/// measuring fails.
fn text_width(text: &str, size: u32) -> u32 {
    match (FONT_FAMILY, size).into_font().box_size(text) {
        Ok((w, _)) => w,
        Err(_) => (text.chars().count() as u32) * size * 6 / 10,
    }
}

// ---------------------------------------------------------------------------------------------
// Ranges and legend placement

fn extent(values: impl IntoIterator<Item = f64>) -> Option<(f64, f64)> {
    values
        .into_iter()
        .filter(|v| v.is_finite())
        .fold(None, |acc, v| match acc {
            None => Some((v, v)),
            Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
        })
}

fn check_range(lo: f64, hi: f64) -> Result<(f64, f64), PlotError> {
    if lo.is_finite() && hi.is_finite() && (hi - lo).is_finite() && hi > lo {
        Ok((lo, hi))
    } else {
        Err(PlotError::InvalidInput(format!(
            "values span [{lo:e}, {hi:e}], which is too large to plot"
        )))
    }
}

/// A data extent padded by `frac` of its span on both sides; degenerate extents are widened
/// around their value, no data gives 0..1.
fn padded_range(ext: Option<(f64, f64)>, frac: f64) -> Result<(f64, f64), PlotError> {
    let Some((lo, hi)) = ext else {
        return Ok((0.0, 1.0));
    };
    let magnitude = lo.abs().max(hi.abs());
    let span = hi - lo;
    if span < (magnitude * 1e-9).max(1e-12) {
        let centre = lo + span / 2.0;
        let half = if magnitude < 1e-12 {
            1.0
        } else {
            magnitude * 0.1
        };
        check_range(centre - half, centre + half)
    } else {
        check_range(lo - span * frac, hi + span * frac)
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Corner {
    UpperRight,
    UpperLeft,
    LowerRight,
    LowerLeft,
}

impl Corner {
    const PREFERENCE: [Corner; 4] = [
        Corner::UpperRight,
        Corner::UpperLeft,
        Corner::LowerRight,
        Corner::LowerLeft,
    ];

    fn position(self) -> SeriesLabelPosition {
        match self {
            Corner::UpperRight => SeriesLabelPosition::UpperRight,
            Corner::UpperLeft => SeriesLabelPosition::UpperLeft,
            Corner::LowerRight => SeriesLabelPosition::LowerRight,
            Corner::LowerLeft => SeriesLabelPosition::LowerLeft,
        }
    }

    /// The legend box in normalised plot coordinates (0..1, y pointing up).
    fn contains(self, (x, y): (f64, f64), (w, h): (f64, f64)) -> bool {
        let in_x = match self {
            Corner::UpperRight | Corner::LowerRight => x >= 1.0 - w,
            Corner::UpperLeft | Corner::LowerLeft => x <= w,
        };
        let in_y = match self {
            Corner::UpperRight | Corner::UpperLeft => y >= 1.0 - h,
            Corner::LowerRight | Corner::LowerLeft => y <= h,
        };
        in_x && in_y
    }
}

/// Legend box size in normalised plot coordinates, for `names` on a plot of `plot_px` pixels.
fn legend_box(names: &[&str], plot_px: (u32, u32)) -> (f64, f64) {
    let text = names
        .iter()
        .map(|n| text_width(n, LEGEND_FONT))
        .max()
        .unwrap_or(0);
    let w = text + LEGEND_SAMPLE + 2 * 10 + 8;
    let h = names.len() as u32 * (LEGEND_FONT * 5 / 4 + 2) + 2 * 10 + 8;
    (
        f64::from(w) / f64::from(plot_px.0.max(1)),
        f64::from(h) / f64::from(plot_px.1.max(1)),
    )
}

/// The corner whose legend box covers the fewest samples, and how many it covers.
fn best_corner(samples: &[(f64, f64)], size: (f64, f64)) -> (Corner, usize) {
    let mut best = (Corner::UpperRight, usize::MAX);
    for corner in Corner::PREFERENCE {
        let covered = samples
            .iter()
            .filter(|&&p| corner.contains(p, size))
            .count();
        if covered < best.1 {
            best = (corner, covered);
        }
    }
    best
}

/// Places a legend of normalised `size` over data `samples` (normalised to the current y
/// range): a free corner if there is one, otherwise the top of the y range is raised so that
/// the upper right corner is free. Returns the corner and the new upper y limit.
fn place_legend(
    samples: &[(f64, f64)],
    size: (f64, f64),
    (y_lo, y_hi): (f64, f64),
) -> (Corner, f64) {
    let (corner, covered) = best_corner(samples, size);
    if covered == 0 || size.1 >= 0.5 {
        return (corner, y_hi);
    }
    let raised = y_lo + (y_hi - y_lo) / (1.0 - size.1 - 0.02);
    if raised.is_finite() {
        (Corner::UpperRight, raised)
    } else {
        (corner, y_hi)
    }
}

// ---------------------------------------------------------------------------------------------
// Line chart

#[derive(Debug, Clone, Copy, PartialEq)]
struct Pt {
    x: f64,
    y: f64,
    err: Option<f64>,
}

fn clean_points(points: &[(f64, f64, f64)]) -> Vec<Pt> {
    let mut pts: Vec<Pt> = points
        .iter()
        .filter(|(x, y, _)| x.is_finite() && y.is_finite())
        .map(|&(x, y, e)| Pt {
            x,
            y,
            err: (e.is_finite() && e != 0.0).then_some(e.abs()),
        })
        // An error bar that would overflow is dropped, the point is kept.
        .map(|p| match p.err {
            Some(e) if !((p.y + e).is_finite() && (p.y - e).is_finite()) => Pt { err: None, ..p },
            _ => p,
        })
        .collect();
    pts.sort_by(|a, b| a.x.total_cmp(&b.x));
    pts
}

#[derive(Debug, Clone)]
struct LinePanel {
    caption: Option<String>,
    x: (f64, f64),
    y: (f64, f64),
    /// Cleaned points, indexed like the chart's series.
    series: Vec<Vec<Pt>>,
    legend: Option<Corner>,
}

impl LinePanel {
    fn has_data(&self) -> bool {
        self.series.iter().any(|s| !s.is_empty())
    }

    fn max_points(&self) -> usize {
        self.series.iter().map(Vec::len).max().unwrap_or(0)
    }

    /// Points, error bars and line segments, normalised to the panel's ranges.
    fn samples(&self) -> Vec<(f64, f64)> {
        let nx = |x: f64| (x - self.x.0) / (self.x.1 - self.x.0);
        let ny = |y: f64| (y - self.y.0) / (self.y.1 - self.y.0);
        let mut out = Vec::new();
        for pts in &self.series {
            for p in pts {
                out.push((nx(p.x), ny(p.y)));
                if let Some(e) = p.err {
                    for k in 0..=4 {
                        let t = f64::from(k) / 4.0;
                        out.push((nx(p.x), ny(p.y - e + 2.0 * e * t)));
                    }
                }
            }
            for w in pts.windows(2) {
                for k in 1..16 {
                    let t = f64::from(k) / 16.0;
                    out.push((
                        nx(w[0].x + (w[1].x - w[0].x) * t),
                        ny(w[0].y + (w[1].y - w[0].y) * t),
                    ));
                }
            }
        }
        out
    }
}

#[derive(Debug, Clone)]
struct LinePlan<'a> {
    chart: &'a LineChart<'a>,
    panels: Vec<LinePanel>,
}

fn format_split(x0: f64) -> String {
    let s = format!("{x0}");
    if s.len() > 12 { format!("{x0:.4e}") } else { s }
}

fn plan_line_chart<'a>(chart: &'a LineChart<'a>) -> Result<LinePlan<'a>, PlotError> {
    let cleaned: Vec<Vec<Pt>> = chart
        .series
        .iter()
        .map(|s| clean_points(&s.points))
        .collect();

    let parts: Vec<(Option<String>, Vec<Vec<Pt>>)> = match chart.split_at {
        None => vec![(None, cleaned)],
        Some(x0) if !x0.is_finite() => {
            return Err(PlotError::InvalidInput(format!(
                "split_at must be finite, got {x0}"
            )));
        }
        Some(x0) => {
            let name = if chart.x_label.is_empty() {
                "x"
            } else {
                chart.x_label
            };
            let split = format_split(x0);
            let left = cleaned
                .iter()
                .map(|s| s.iter().copied().filter(|p| p.x < x0).collect())
                .collect();
            let right = cleaned
                .iter()
                .map(|s| s.iter().copied().filter(|p| p.x >= x0).collect())
                .collect();
            vec![
                (Some(format!("{name} < {split}")), left),
                (Some(format!("{name} \u{2265} {split}")), right),
            ]
        }
    };

    let n_panels = parts.len() as u32;
    let title_h = if chart.title.is_empty() {
        0
    } else {
        TITLE_HEIGHT_ESTIMATE
    };
    let plot_w = (WIDTH / n_panels).saturating_sub(2 * MARGIN + Y_LABEL_AREA);
    let caption_h = if n_panels > 1 {
        CAPTION_HEIGHT_ESTIMATE
    } else {
        0
    };
    let plot_h = HEIGHT.saturating_sub(title_h + caption_h + 2 * MARGIN + X_LABEL_AREA);
    let names: Vec<&str> = chart.series.iter().map(|s| s.name.as_str()).collect();
    let legend_size = legend_box(&names, (plot_w, plot_h));

    let mut panels = Vec::with_capacity(parts.len());
    for (caption, series) in parts {
        let x = padded_range(extent(series.iter().flatten().map(|p| p.x)), 0.02)?;
        let y = padded_range(
            extent(series.iter().flatten().flat_map(|p| {
                let e = p.err.unwrap_or(0.0);
                [p.y - e, p.y + e]
            })),
            0.05,
        )?;
        panels.push(LinePanel {
            caption,
            x,
            y,
            series,
            legend: None,
        });
    }

    if !chart.series.is_empty() {
        // One legend: in the panel (with data) where it covers the fewest samples.
        let mut choice: Option<(usize, Corner, usize)> = None;
        for (i, panel) in panels.iter().enumerate() {
            if !panel.has_data() && panels.iter().any(LinePanel::has_data) {
                continue;
            }
            let (corner, covered) = best_corner(&panel.samples(), legend_size);
            if choice.is_none_or(|(_, _, c)| covered < c) {
                choice = Some((i, corner, covered));
            }
        }
        if let Some((i, _, _)) = choice {
            let panel = &mut panels[i];
            let (corner, y_hi) = place_legend(&panel.samples(), legend_size, panel.y);
            panel.y.1 = y_hi;
            panel.legend = Some(corner);
        }
    }

    Ok(LinePlan { chart, panels })
}

impl Figure for LinePlan<'_> {
    fn render<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), DynError>
    where
        DB::ErrorType: 'static,
    {
        let body = if self.chart.title.is_empty() {
            root.clone()
        } else {
            root.titled(self.chart.title, text_style(TITLE_FONT))?
        };
        let areas = body.split_evenly((1, self.panels.len().max(1)));
        for (area, panel) in areas.iter().zip(&self.panels) {
            draw_line_panel(area, self.chart, panel)?;
        }
        Ok(())
    }
}

fn draw_no_data<DB: DrawingBackend, X: Ranged<ValueType = f64>>(
    ctx: &ChartContext<DB, Cartesian2d<X, RangedCoordf64>>,
    at: (f64, f64),
) -> Result<(), DynError>
where
    DB::ErrorType: 'static,
{
    let style = text_style(DESC_FONT)
        .color(&RGBColor(110, 110, 110))
        .pos(Pos::new(HPos::Center, VPos::Center));
    ctx.plotting_area().draw(&Text::new("no data", at, style))?;
    Ok(())
}

fn draw_line_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    chart: &LineChart,
    panel: &LinePanel,
) -> Result<(), DynError>
where
    DB::ErrorType: 'static,
{
    let mut builder = ChartBuilder::on(area);
    builder
        .margin(MARGIN)
        .x_label_area_size(X_LABEL_AREA)
        .y_label_area_size(Y_LABEL_AREA);
    if let Some(caption) = &panel.caption {
        builder.caption(caption, text_style(CAPTION_FONT));
    }
    let mut ctx = builder.build_cartesian_2d(panel.x.0..panel.x.1, panel.y.0..panel.y.1)?;

    let x_fmt = TickFormat::for_range(panel.x.0, panel.x.1);
    let y_fmt = TickFormat::for_range(panel.y.0, panel.y.1);
    let x_formatter = |v: &f64| x_fmt.format(*v);
    let y_formatter = |v: &f64| y_fmt.format(*v);
    ctx.configure_mesh()
        .x_desc(chart.x_label)
        .y_desc(chart.y_label)
        .axis_desc_style(text_style(DESC_FONT))
        .label_style(text_style(TICK_FONT))
        .x_labels(10)
        .y_labels(10)
        .x_label_formatter(&x_formatter)
        .y_label_formatter(&y_formatter)
        .bold_line_style(RGBColor(215, 215, 215))
        .light_line_style(RGBColor(240, 240, 240))
        .max_light_lines(1)
        .draw()?;

    let dense = panel.max_points() > 60;
    let cap: i32 = if dense { 2 } else { 4 };
    let marker_size: i32 = if dense { 3 } else { 4 };
    let n_series = panel.series.len().max(1);

    for (i, pts) in panel.series.iter().enumerate() {
        let color = series_color(i);
        let marker = Marker::for_series(i);
        let bar_style = color.stroke_width(1);
        let line_style = color.stroke_width(2);

        let bars: Vec<(f64, f64, f64)> = pts
            .iter()
            .filter_map(|p| p.err.map(|e| (p.x, p.y - e, p.y + e)))
            .collect();
        ctx.draw_series(
            bars.iter()
                .map(|&(x, lo, hi)| PathElement::new(vec![(x, lo), (x, hi)], bar_style)),
        )?;
        ctx.draw_series(bars.iter().flat_map(|&(x, lo, hi)| {
            [lo, hi].map(|y| {
                EmptyElement::at((x, y)) + PathElement::new(vec![(-cap, 0), (cap, 0)], bar_style)
            })
        }))?;

        let annotation =
            ctx.draw_series(LineSeries::new(pts.iter().map(|p| (p.x, p.y)), line_style))?;
        if panel.legend.is_some() {
            let name = chart.series.get(i).map(|s| s.name.as_str()).unwrap_or("");
            let mid = (LEGEND_SAMPLE as i32 - 8) / 2;
            with_marker!(marker, 4, color, |make| {
                annotation.label(name).legend(move |(x, y)| {
                    EmptyElement::at((x, y))
                        + PathElement::new(vec![(0, 0), (2 * mid, 0)], line_style)
                        + make((mid, 0))
                });
            });
        }

        // Thin out markers on long series (≈ 25 per curve), staggered between curves.
        let stride = pts.len().div_ceil(25).max(1);
        let offset = i * stride / n_series;
        with_marker!(marker, marker_size, color, |make| {
            ctx.draw_series(
                pts.iter()
                    .enumerate()
                    .filter(|(k, _)| stride == 1 || k % stride == offset % stride)
                    .map(|(_, p)| make((p.x, p.y))),
            )
        })?;
    }

    if !panel.has_data() {
        draw_no_data(
            &ctx,
            ((panel.x.0 + panel.x.1) / 2.0, (panel.y.0 + panel.y.1) / 2.0),
        )?;
    }

    if let Some(corner) = panel.legend {
        ctx.configure_series_labels()
            .position(corner.position())
            .legend_area_size(LEGEND_SAMPLE)
            .background_style(WHITE.mix(0.9).filled())
            .border_style(RGBColor(120, 120, 120))
            .label_font(text_style(LEGEND_FONT))
            .draw()?;
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Bar chart

/// Category axis: category `i` occupies `[i, i + 1)`, its label sits at `i + 0.5`.
#[derive(Debug, Clone, Copy)]
struct CategoryAxis {
    n: usize,
}

impl CategoryAxis {
    fn len(&self) -> f64 {
        self.n.max(1) as f64
    }
}

impl Ranged for CategoryAxis {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        let t = value / self.len();
        let t = if t.is_finite() {
            t.clamp(-1.0, 2.0)
        } else {
            0.0
        };
        limit.0 + (f64::from(limit.1 - limit.0) * t).round() as i32
    }

    fn key_points<Hint: KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        if hint.weight().allow_light_points() || hint.max_num_points() == 0 {
            return Vec::new();
        }
        (0..self.n).map(|i| i as f64 + 0.5).collect()
    }

    fn range(&self) -> Range<f64> {
        0.0..self.len()
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Bar {
    series: usize,
    x0: f64,
    x1: f64,
    mean: f64,
    err: Option<f64>,
}

#[derive(Debug, Clone)]
struct BarPlan<'a> {
    chart: &'a BarChart<'a>,
    bars: Vec<Bar>,
    y: (f64, f64),
    legend: Option<Corner>,
}

fn plan_bar_chart<'a>(chart: &'a BarChart<'a>) -> Result<BarPlan<'a>, PlotError> {
    let n_cat = chart.categories.len();
    let n_series = chart.series.len().max(1);
    let group = 0.8;
    let width = group / n_series as f64;
    let mut bars = Vec::new();
    for (j, series) in chart.series.iter().enumerate() {
        for (i, &(mean, sem)) in series.values.iter().take(n_cat).enumerate() {
            if !mean.is_finite() {
                continue;
            }
            let err = (sem.is_finite() && sem != 0.0)
                .then_some(sem.abs())
                .filter(|e| (mean + e).is_finite() && (mean - e).is_finite());
            let x0 = i as f64 + (1.0 - group) / 2.0 + j as f64 * width;
            // A small gap between neighbouring bars of a group.
            bars.push(Bar {
                series: j,
                x0: x0 + width * 0.04,
                x1: x0 + width * 0.96,
                mean,
                err,
            });
        }
    }

    let ext = extent(
        bars.iter()
            .flat_map(|b| {
                let e = b.err.unwrap_or(0.0);
                [b.mean - e, b.mean + e]
            })
            .chain([0.0]),
    );
    let (lo, hi) = ext.unwrap_or((0.0, 0.0));
    let span = hi - lo;
    let (mut y_lo, mut y_hi) = if span <= 0.0 {
        (0.0, 1.0)
    } else {
        (
            if lo < 0.0 { lo - 0.08 * span } else { 0.0 },
            if hi > 0.0 { hi + 0.08 * span } else { 0.0 },
        )
    };
    if span > 0.0 && span < (lo.abs().max(hi.abs()) * 1e-9).max(1e-12) {
        // All values (numerically) zero: show 0..1.
        (y_lo, y_hi) = (0.0, 1.0);
    }
    let (y_lo, y_hi) = check_range(y_lo, y_hi)?;

    let title_h = if chart.title.is_empty() {
        0
    } else {
        TITLE_HEIGHT_ESTIMATE
    };
    let plot_w = WIDTH.saturating_sub(2 * MARGIN + Y_LABEL_AREA);
    let plot_h = HEIGHT.saturating_sub(title_h + 2 * MARGIN + X_LABEL_AREA);
    let names: Vec<&str> = chart.series.iter().map(|s| s.name.as_str()).collect();

    let (legend, y_hi) = if chart.series.is_empty() {
        (None, y_hi)
    } else {
        let n = n_cat.max(1) as f64;
        let ny = |y: f64| (y - y_lo) / (y_hi - y_lo);
        let mut samples = Vec::new();
        for b in &bars {
            let top = b.mean + b.err.unwrap_or(0.0);
            let (from, to) = (b.mean.min(0.0).min(top), b.mean.max(0.0).max(top));
            for kx in 0..=4 {
                let x = b.x0 + (b.x1 - b.x0) * f64::from(kx) / 4.0;
                for ky in 0..=10 {
                    let y = from + (to - from) * f64::from(ky) / 10.0;
                    samples.push((x / n, ny(y)));
                }
            }
        }
        let (corner, y_hi) =
            place_legend(&samples, legend_box(&names, (plot_w, plot_h)), (y_lo, y_hi));
        (Some(corner), y_hi)
    };
    let (y_lo, y_hi) = check_range(y_lo, y_hi)?;

    Ok(BarPlan {
        chart,
        bars,
        y: (y_lo, y_hi),
        legend,
    })
}

impl Figure for BarPlan<'_> {
    fn render<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), DynError>
    where
        DB::ErrorType: 'static,
    {
        let chart = self.chart;
        let body = if chart.title.is_empty() {
            root.clone()
        } else {
            root.titled(chart.title, text_style(TITLE_FONT))?
        };
        let axis = CategoryAxis {
            n: chart.categories.len(),
        };
        let mut ctx = ChartBuilder::on(&body)
            .margin(MARGIN)
            .x_label_area_size(X_LABEL_AREA)
            .y_label_area_size(Y_LABEL_AREA)
            .build_cartesian_2d(axis, self.y.0..self.y.1)?;

        let y_fmt = TickFormat::for_range(self.y.0, self.y.1);
        let y_formatter = |v: &f64| y_fmt.format(*v);
        let x_formatter = |v: &f64| {
            let i = v.floor();
            if i >= 0.0 {
                chart
                    .categories
                    .get(i as usize)
                    .cloned()
                    .unwrap_or_default()
            } else {
                String::new()
            }
        };
        ctx.configure_mesh()
            .disable_x_mesh()
            .y_desc(chart.y_label)
            .axis_desc_style(text_style(DESC_FONT))
            .label_style(text_style(TICK_FONT))
            .x_label_style(text_style(DESC_FONT))
            .x_labels(chart.categories.len().max(1))
            .y_labels(10)
            .x_label_formatter(&x_formatter)
            .y_label_formatter(&y_formatter)
            .bold_line_style(RGBColor(215, 215, 215))
            .max_light_lines(0)
            .draw()?;

        if self.y.0 < 0.0 {
            ctx.draw_series(std::iter::once(PathElement::new(
                vec![(0.0, 0.0), (axis.len(), 0.0)],
                BLACK.stroke_width(1),
            )))?;
        }

        for (j, series) in chart.series.iter().enumerate() {
            let color = series_color(j);
            let annotation = ctx.draw_series(
                self.bars
                    .iter()
                    .filter(|b| b.series == j)
                    .map(|b| Rectangle::new([(b.x0, 0.0), (b.x1, b.mean)], color.filled())),
            )?;
            if self.legend.is_some() {
                annotation
                    .label(series.name.as_str())
                    .legend(move |(x, y)| {
                        let w = LEGEND_SAMPLE as i32 - 10;
                        EmptyElement::at((x, y))
                            + Rectangle::new([(0, -7), (w, 7)], color.filled())
                            + Rectangle::new([(0, -7), (w, 7)], BLACK.stroke_width(1))
                    });
            }
            ctx.draw_series(
                self.bars
                    .iter()
                    .filter(|b| b.series == j)
                    .map(|b| Rectangle::new([(b.x0, 0.0), (b.x1, b.mean)], BLACK.stroke_width(1))),
            )?;
        }

        let err_style = BLACK.stroke_width(2);
        let bars_with_err: Vec<(f64, f64, f64)> = self
            .bars
            .iter()
            .filter_map(|b| b.err.map(|e| ((b.x0 + b.x1) / 2.0, b.mean - e, b.mean + e)))
            .collect();
        ctx.draw_series(
            bars_with_err
                .iter()
                .map(|&(x, lo, hi)| PathElement::new(vec![(x, lo), (x, hi)], err_style)),
        )?;
        ctx.draw_series(bars_with_err.iter().flat_map(|&(x, lo, hi)| {
            [lo, hi].map(|y| {
                EmptyElement::at((x, y)) + PathElement::new(vec![(-6, 0), (6, 0)], err_style)
            })
        }))?;

        if self.bars.is_empty() {
            draw_no_data(&ctx, (axis.len() / 2.0, (self.y.0 + self.y.1) / 2.0))?;
        }

        if let Some(corner) = self.legend {
            ctx.configure_series_labels()
                .position(corner.position())
                .legend_area_size(LEGEND_SAMPLE)
                .background_style(WHITE.mix(0.9).filled())
                .border_style(RGBColor(120, 120, 120))
                .label_font(text_style(LEGEND_FONT))
                .draw()?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const PNG_SIGNATURE: [u8; 8] = [0x89, b'P', b'N', b'G', b'\r', b'\n', 0x1a, b'\n'];

    /// Width and height from the PNG's IHDR chunk (which must come first).
    fn png_size(bytes: &[u8]) -> (u32, u32) {
        assert!(bytes.len() > 33, "PNG too short: {} bytes", bytes.len());
        assert_eq!(bytes[..8], PNG_SIGNATURE, "not a PNG signature");
        assert_eq!(&bytes[8..12], &[0, 0, 0, 13], "IHDR length");
        assert_eq!(&bytes[12..16], b"IHDR");
        let be = |b: &[u8]| u32::from_be_bytes([b[0], b[1], b[2], b[3]]);
        (be(&bytes[16..20]), be(&bytes[20..24]))
    }

    /// Reads both outputs of `stem`, checking the PNG header and the SVG's overall shape.
    fn outputs(stem: &Path) -> (Vec<u8>, String) {
        let png = std::fs::read(with_extension_appended(stem, "png")).expect("PNG written");
        assert_eq!(png_size(&png), (WIDTH, HEIGHT));
        let svg = std::fs::read_to_string(with_extension_appended(stem, "svg")).expect("SVG");
        let trimmed = svg.trim();
        assert!(
            trimmed.starts_with("<svg"),
            "SVG starts with {:?}",
            &svg[..20]
        );
        assert!(trimmed.ends_with("</svg>"), "SVG is not closed");
        assert!(svg.contains(&format!("width=\"{WIDTH}\" height=\"{HEIGHT}\"")));
        assert_eq!(
            svg.matches("<text").count(),
            svg.matches("</text>").count(),
            "unbalanced <text> elements"
        );
        (png, svg)
    }

    /// The text contents of the SVG's `<text>` elements (plotters writes them on their own line).
    fn svg_texts(svg: &str) -> Vec<String> {
        svg.split("<text")
            .skip(1)
            .filter_map(|t| {
                let body = &t[t.find('>')? + 1..t.find("</text>")?];
                Some(body.trim().to_string())
            })
            .collect()
    }

    fn series(name: &str, points: Vec<(f64, f64, f64)>) -> Series {
        Series {
            name: name.to_string(),
            points,
        }
    }

    fn ramp(name: &str, slope: f64, n: usize) -> Series {
        series(
            name,
            (0..n)
                .map(|i| (i as f64, 5.0 + slope * i as f64, 0.5 + 0.1 * i as f64))
                .collect(),
        )
    }

    fn line<'a>(series: &'a [Series], split_at: Option<f64>) -> LineChart<'a> {
        LineChart {
            title: "Fitness over iterations",
            x_label: "iteration",
            y_label: "fitness",
            series,
            split_at,
        }
    }

    fn categories() -> Vec<String> {
        ["lbest", "ibest", "gbest"]
            .iter()
            .map(|s| s.to_string())
            .collect()
    }

    #[test]
    fn font_registration_is_idempotent_and_thread_safe() {
        let handles: Vec<_> = (0..8)
            .map(|_| std::thread::spawn(|| ensure_font().is_ok()))
            .collect();
        for h in handles {
            assert!(h.join().expect("no panic"));
        }
        ensure_font().expect("registered");
        // The registered family measures text (plotters would fail with FontUnavailable).
        let (w, h) = (FONT_FAMILY, 20).into_font().box_size("fitness").unwrap();
        assert!(w > 20 && h > 5, "{w}x{h}");
    }

    #[test]
    fn line_chart_writes_png_and_svg_with_text() {
        let dir = tempfile::tempdir().unwrap();
        let stem = dir.path().join("fitness");
        let s = [
            ramp("lbest", 1.0, 30),
            ramp("ibest", 0.8, 30),
            ramp("gbest", 0.5, 30),
        ];
        line_chart(&stem, &line(&s, None)).unwrap();
        let (_, svg) = outputs(&stem);
        let texts = svg_texts(&svg);
        for expected in [
            "Fitness over iterations",
            "iteration",
            "fitness",
            "lbest",
            "ibest",
            "gbest",
        ] {
            assert!(
                texts.iter().any(|t| t == expected),
                "{expected:?} missing in {texts:?}"
            );
        }
        assert!(svg.contains("font-family=\"sans-serif\""));
        // Tick labels are numbers formatted for the axis (no "0.30000000000000004").
        assert!(texts.iter().any(|t| t == "10"), "{texts:?}");
        assert!(texts.iter().all(|t| t.len() < 40), "{texts:?}");
        // One colour per series: the three Okabe–Ito colours are used.
        for colour in ["#0072B2", "#D55E00", "#009E73"] {
            assert!(svg.contains(colour), "{colour} not used");
        }
    }

    #[test]
    fn stem_keeps_its_dots_and_png_is_a_real_image() {
        let dir = tempfile::tempdir().unwrap();
        let stem = dir.path().join("fig4.final");
        let s = [ramp("a", 1.0, 5)];
        line_chart(&stem, &line(&s, None)).unwrap();
        assert!(dir.path().join("fig4.final.png").exists());
        assert!(dir.path().join("fig4.final.svg").exists());
        let (png, _) = outputs(&stem);
        // A white 1000×650 picture would compress to a few kB; text, curves and axes do not.
        assert!(
            png.len() > 8_000,
            "PNG suspiciously small: {} bytes",
            png.len()
        );
    }

    #[test]
    fn split_chart_draws_two_panels() {
        let dir = tempfile::tempdir().unwrap();
        let stem = dir.path().join("split");
        let mut late = ramp("gbest", 1.0, 100);
        for p in &mut late.points {
            if p.0 >= 50.0 {
                p.1 *= 20.0;
            }
        }
        let s = [ramp("lbest", 0.5, 100), late];
        line_chart(&stem, &line(&s, Some(50.0))).unwrap();
        let (_, svg) = outputs(&stem);
        let texts = svg_texts(&svg);
        let count = |needle: &str| texts.iter().filter(|t| *t == needle).count();
        assert_eq!(count("iteration"), 2, "{texts:?}");
        assert_eq!(count("fitness"), 2, "{texts:?}");
        assert_eq!(count("iteration &lt; 50"), 1, "{texts:?}");
        assert_eq!(count("iteration \u{2265} 50"), 1, "{texts:?}");
        // One legend for the whole figure.
        assert_eq!(count("lbest"), 1, "{texts:?}");
        assert_eq!(count("gbest"), 1, "{texts:?}");
        // Independent y axes: the right panel reaches ~2000, the left one stays below 100.
        assert!(texts.iter().any(|t| t == "2000"), "{texts:?}");

        // The plain chart has a single x axis description.
        let plain = dir.path().join("plain");
        line_chart(&plain, &line(&s, None)).unwrap();
        let (_, svg) = outputs(&plain);
        assert_eq!(
            svg_texts(&svg).iter().filter(|t| *t == "iteration").count(),
            1
        );
    }

    #[test]
    fn split_with_all_points_on_one_side_and_bad_split_point() {
        let dir = tempfile::tempdir().unwrap();
        let s = [ramp("lbest", 1.0, 10)];
        line_chart(&dir.path().join("right"), &line(&s, Some(-5.0))).unwrap();
        let (_, svg) = outputs(&dir.path().join("right"));
        assert!(svg_texts(&svg).iter().any(|t| t == "no data"));
        line_chart(&dir.path().join("left"), &line(&s, Some(1e9))).unwrap();
        outputs(&dir.path().join("left"));
        for bad in [f64::NAN, f64::INFINITY] {
            let err = line_chart(&dir.path().join("bad"), &line(&s, Some(bad))).unwrap_err();
            assert!(matches!(err, PlotError::InvalidInput(_)), "{err}");
        }
    }

    #[test]
    fn line_chart_survives_degenerate_inputs() {
        let dir = tempfile::tempdir().unwrap();
        let nan = f64::NAN;
        let inf = f64::INFINITY;
        let cases: Vec<(&str, Vec<Series>)> = vec![
            ("no_series", vec![]),
            (
                "empty_series",
                vec![series("empty", vec![]), series("also", vec![])],
            ),
            ("single_point", vec![series("one", vec![(3.0, 7.0, 0.5)])]),
            ("all_equal", vec![series("flat", vec![(1.0, 4.0, 0.0); 5])]),
            ("all_zero", vec![series("zero", vec![(0.0, 0.0, 0.0); 3])]),
            (
                "nan_and_inf",
                vec![
                    series(
                        "holes",
                        vec![
                            (0.0, 1.0, 0.1),
                            (1.0, nan, 0.1),
                            (nan, 2.0, 0.1),
                            (2.0, 3.0, nan),
                            (3.0, inf, 0.1),
                            (4.0, 2.0, -0.3),
                            (5.0, 2.5, inf),
                        ],
                    ),
                    series("all_nan", vec![(nan, nan, nan); 4]),
                ],
            ),
            (
                "unsorted",
                vec![series(
                    "zigzag",
                    vec![(3.0, 1.0, 0.1), (1.0, 2.0, 0.1), (2.0, 0.5, 0.2)],
                )],
            ),
            (
                "tiny",
                vec![series(
                    "tiny",
                    vec![(0.0, 1e-300, 1e-301), (1.0, 2e-300, 0.0)],
                )],
            ),
            (
                "big",
                vec![series(
                    "big",
                    vec![(0.0, 1e200, 1e199), (1e12, -1e200, 0.0)],
                )],
            ),
            (
                "huge_sem",
                vec![series("sem", vec![(0.0, 1.0, f64::MAX), (1.0, 2.0, 0.1)])],
            ),
            ("many", vec![ramp("long", 0.01, 5000)]),
            (
                "odd_names",
                vec![
                    series("a<b & \"c\" ≥ π", vec![(0.0, 1.0, 0.1)]),
                    series("", vec![]),
                ],
            ),
        ];
        for (name, s) in &cases {
            for split in [None, Some(2.0)] {
                let stem = dir.path().join(format!("{name}_{}", split.is_some()));
                let chart = LineChart {
                    title: "",
                    x_label: "",
                    y_label: "",
                    series: s,
                    split_at: split,
                };
                match line_chart(&stem, &chart) {
                    Ok(()) => {
                        outputs(&stem);
                    }
                    // An error bar of ±f64::MAX spans more than f64 can: a clear error is fine.
                    Err(PlotError::InvalidInput(_)) if *name == "huge_sem" => {}
                    Err(e) => panic!("{name} (split {split:?}) failed: {e}"),
                }
            }
        }
        let (_, svg) = outputs(&dir.path().join("odd_names_false"));
        assert!(
            svg.contains("a&lt;b &amp; &quot;c&quot; ≥ π")
                || svg.contains("a&lt;b &amp; \"c\" ≥ π")
        );
        let (_, svg) = outputs(&dir.path().join("no_series_false"));
        assert!(svg_texts(&svg).iter().any(|t| t == "no data"));
    }

    #[test]
    fn values_too_large_give_an_error() {
        let dir = tempfile::tempdir().unwrap();
        let s = [series(
            "overflow",
            vec![(0.0, f64::MAX, 0.0), (1.0, -f64::MAX, 0.0)],
        )];
        let err = line_chart(&dir.path().join("x"), &line(&s, None)).unwrap_err();
        assert!(matches!(err, PlotError::InvalidInput(_)), "{err}");
    }

    #[test]
    fn bar_chart_writes_png_and_svg_with_text() {
        let dir = tempfile::tempdir().unwrap();
        let stem = dir.path().join("bars");
        let cats = categories();
        let s = [
            BarSeries {
                name: "final average".into(),
                values: vec![(42.0, 2.0), (38.0, 2.5), (31.0, 3.0)],
            },
            BarSeries {
                name: "best found".into(),
                values: vec![(55.0, 1.5), (52.0, 1.9), (49.0, 2.4)],
            },
        ];
        let chart = BarChart {
            title: "Final average vs best found",
            y_label: "fitness",
            categories: &cats,
            series: &s,
        };
        bar_chart(&stem, &chart).unwrap();
        let (_, svg) = outputs(&stem);
        let texts = svg_texts(&svg);
        for expected in [
            "Final average vs best found",
            "fitness",
            "final average",
            "best found",
            "lbest",
            "ibest",
            "gbest",
            "0",
        ] {
            assert!(
                texts.iter().any(|t| t == expected),
                "{expected:?} missing in {texts:?}"
            );
        }
        // The y axis starts at 0: no negative tick labels.
        assert!(!texts.iter().any(|t| t.starts_with('-')), "{texts:?}");
        for colour in ["#0072B2", "#D55E00"] {
            assert!(svg.contains(colour), "{colour} not used");
        }
    }

    #[test]
    fn bar_chart_survives_degenerate_inputs() {
        let dir = tempfile::tempdir().unwrap();
        let cats = categories();
        let nan = f64::NAN;
        let bs = |name: &str, values: Vec<(f64, f64)>| BarSeries {
            name: name.into(),
            values,
        };
        let cases: Vec<(&str, Vec<String>, Vec<BarSeries>)> = vec![
            ("nothing", vec![], vec![]),
            ("no_categories", vec![], vec![bs("a", vec![(1.0, 0.1)])]),
            ("no_series", cats.clone(), vec![]),
            (
                "empty_values",
                cats.clone(),
                vec![bs("a", vec![]), bs("b", vec![])],
            ),
            (
                "nan",
                cats.clone(),
                vec![bs("a", vec![(nan, 1.0), (2.0, nan), (nan, nan)])],
            ),
            (
                "short_and_long",
                cats.clone(),
                vec![bs("a", vec![(1.0, 0.1)]), bs("b", vec![(1.0, 0.1); 7])],
            ),
            ("zeros", cats.clone(), vec![bs("a", vec![(0.0, 0.0); 3])]),
            ("equal", cats.clone(), vec![bs("a", vec![(5.0, 0.0); 3])]),
            (
                "negative",
                cats.clone(),
                vec![bs("a", vec![(-3.0, 1.0), (2.0, 0.5), (-0.5, -0.2)])],
            ),
            (
                "tiny",
                cats.clone(),
                vec![bs("a", vec![(1e-300, 0.0), (2e-300, 1e-301), (0.0, 0.0)])],
            ),
            (
                "infinite",
                cats.clone(),
                vec![bs(
                    "a",
                    vec![(f64::INFINITY, 1.0), (1.0, f64::INFINITY), (2.0, 0.1)],
                )],
            ),
            (
                "many_series",
                cats.clone(),
                (0..12)
                    .map(|j| bs(&format!("s{j}"), vec![(j as f64, 0.5); 3]))
                    .collect(),
            ),
        ];
        for (name, cats, s) in &cases {
            let stem = dir.path().join(name);
            let chart = BarChart {
                title: name,
                y_label: "y",
                categories: cats,
                series: s,
            };
            if let Err(e) = bar_chart(&stem, &chart) {
                panic!("{name} failed: {e}");
            }
            outputs(&stem);
        }
        let (_, svg) = outputs(&dir.path().join("nothing"));
        assert!(svg_texts(&svg).iter().any(|t| t == "no data"));
        let (_, svg) = outputs(&dir.path().join("negative"));
        assert!(
            svg_texts(&svg).iter().any(|t| t.starts_with('-')),
            "negative axis"
        );
    }

    #[test]
    fn bad_output_paths_are_errors() {
        let dir = tempfile::tempdir().unwrap();
        let s = [ramp("a", 1.0, 3)];
        let err = line_chart(&dir.path().join("missing/dir/x"), &line(&s, None)).unwrap_err();
        assert!(matches!(err, PlotError::Io { .. }), "{err}");
        let err = line_chart(Path::new(""), &line(&s, None)).unwrap_err();
        assert!(matches!(err, PlotError::InvalidInput(_)), "{err}");
        let cats = categories();
        let chart = BarChart {
            title: "t",
            y_label: "y",
            categories: &cats,
            series: &[],
        };
        let err = bar_chart(&dir.path().join("missing/x"), &chart).unwrap_err();
        assert!(matches!(err, PlotError::Io { .. }), "{err}");
    }

    #[test]
    fn charts_can_be_drawn_from_several_threads() {
        let dir = tempfile::tempdir().unwrap();
        std::thread::scope(|scope| {
            for t in 0..4 {
                let path = dir.path().join(format!("t{t}"));
                scope.spawn(move || {
                    let s = [ramp("a", t as f64, 20), ramp("b", 1.0, 20)];
                    line_chart(&path, &line(&s, Some(10.0))).unwrap();
                    outputs(&path);
                });
            }
        });
    }

    #[test]
    fn tick_format_follows_the_axis_range() {
        let f = TickFormat::for_range(0.0, 100.0);
        assert_eq!(f.format(20.0), "20");
        let f = TickFormat::for_range(0.0, 1.0);
        assert_eq!(f.format(0.30000000000000004), "0.3");
        assert_eq!(f.format(-1e-17), "0");
        let f = TickFormat::for_range(0.0, 0.05);
        assert_eq!(f.format(0.025), "0.025");
        let f = TickFormat::for_range(3.6, 4.4);
        assert_eq!(f.format(4.0), "4.0");
        assert_eq!(f.format(3.7), "3.7");
        let f = TickFormat::for_range(0.0, 5e6);
        assert_eq!(f.format(2.5e6), "2.5e6");
        assert_eq!(f.format(f64::NAN), "");
    }

    #[test]
    fn legend_avoids_the_data() {
        // A rising curve fills the upper right: the legend goes to the upper left.
        let samples: Vec<(f64, f64)> = (0..=100)
            .map(|i| (i as f64 / 100.0, i as f64 / 100.0))
            .collect();
        let (corner, y_hi) = place_legend(&samples, (0.2, 0.2), (0.0, 1.0));
        assert_ne!(corner, Corner::UpperRight);
        assert!(!samples.iter().any(|&p| corner.contains(p, (0.2, 0.2))));
        assert_eq!(y_hi, 1.0);
        // Data everywhere: the y range is raised to free the top.
        let full: Vec<(f64, f64)> = (0..=20)
            .flat_map(|i| (0..=20).map(move |j| (f64::from(i) / 20.0, f64::from(j) / 20.0)))
            .collect();
        let (corner, y_hi) = place_legend(&full, (0.2, 0.2), (0.0, 1.0));
        assert_eq!(corner, Corner::UpperRight);
        assert!(y_hi > 1.0 / 0.8);
    }
}
