//! Panels of heat maps over pairs of dimensions (the fitness landscape): one colour scale
//! for every panel of a figure, the panel's best cell marked, optional overlay points.

use plotters::prelude::*;

use super::*;

/// One panel: `values[j][i]` is the value at (`levels[i]`, `levels[j]`), x along `i`.
#[derive(Debug, Clone, PartialEq)]
pub struct HeatMapPanel {
    pub x_label: String,
    pub y_label: String,
    /// Cell centres, shared by both axes (the landscape's normalised levels).
    pub levels: Vec<f64>,
    pub values: Vec<Vec<f64>>,
    /// Points drawn over the cells (e.g. where reproduction runs ended), in axis units.
    pub overlay: Vec<(f64, f64)>,
}

/// Heat-map panels laid out in a grid of `columns`, under one title and caption.
#[derive(Debug, Clone, Copy)]
pub struct HeatMapGrid<'a> {
    pub title: &'a str,
    /// Printed under the title (one line), above the colour scale's range.
    pub caption: &'a str,
    pub columns: usize,
    pub panels: &'a [HeatMapPanel],
}

pub(super) struct HeatMapPlan<'a> {
    grid: HeatMapGrid<'a>,
    lo: f64,
    hi: f64,
}

pub(super) fn plan_heat_maps<'a>(grid: &HeatMapGrid<'a>) -> Result<HeatMapPlan<'a>, PlotError> {
    if grid.panels.is_empty() || grid.columns == 0 {
        return Err(PlotError::InvalidInput("no panels to draw".into()));
    }
    for p in grid.panels {
        let n = p.levels.len();
        if n == 0 || p.values.len() != n || p.values.iter().any(|row| row.len() != n) {
            return Err(PlotError::InvalidInput(format!(
                "panel {} × {}: values must be {n} × {n}",
                p.x_label, p.y_label
            )));
        }
    }
    let ext = extent(
        grid.panels
            .iter()
            .flat_map(|p| p.values.iter().flatten().copied()),
    );
    let (lo, hi) = match ext {
        Some((lo, hi)) if hi > lo => (lo, hi),
        Some((v, _)) => (v - 0.5, v + 0.5),
        None => (0.0, 1.0),
    };
    Ok(HeatMapPlan {
        grid: *grid,
        lo,
        hi,
    })
}

/// Viridis, interpolated between five of its anchors: dark blue (low) to yellow (high),
/// readable in grey-scale and by colour-blind readers.
pub(super) fn viridis(t: f64) -> RGBColor {
    const ANCHORS: [(f64, f64, f64); 5] = [
        (68.0, 1.0, 84.0),
        (59.0, 82.0, 139.0),
        (33.0, 145.0, 140.0),
        (94.0, 201.0, 98.0),
        (253.0, 231.0, 37.0),
    ];
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let x = t * (ANCHORS.len() - 1) as f64;
    let i = (x.floor() as usize).min(ANCHORS.len() - 2);
    let f = x - i as f64;
    let (a, b) = (ANCHORS[i], ANCHORS[i + 1]);
    let mix = |p: f64, q: f64| (p + f * (q - p)).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

impl Figure for HeatMapPlan<'_> {
    fn render<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), DynError>
    where
        DB::ErrorType: 'static,
    {
        let grid = self.grid;
        let body = root.titled(grid.title, text_style(TITLE_FONT))?;
        let fmt = TickFormat::for_range(self.lo, self.hi);
        let legend = format!(
            "colour: {} (dark) to {} (yellow); star: the panel's best cell",
            fmt.format(self.lo),
            fmt.format(self.hi)
        );
        let body = body.titled(grid.caption, text_style(TICK_FONT))?;
        let body = body.titled(&legend, text_style(TICK_FONT))?;
        let rows = grid.panels.len().div_ceil(grid.columns);
        let areas = body.split_evenly((rows, grid.columns));
        for (panel, area) in grid.panels.iter().zip(areas) {
            let n = panel.levels.len();
            let half = if n > 1 {
                0.5 * (panel.levels[1] - panel.levels[0]).abs()
            } else {
                0.5
            };
            let (lo_axis, hi_axis) = (panel.levels[0] - half, panel.levels[n - 1] + half);
            let mut ctx = ChartBuilder::on(&area)
                .margin(8)
                .x_label_area_size(38)
                .y_label_area_size(44)
                .build_cartesian_2d(lo_axis..hi_axis, lo_axis..hi_axis)?;
            ctx.configure_mesh()
                .disable_mesh()
                .x_desc(panel.x_label.as_str())
                .y_desc(panel.y_label.as_str())
                .axis_desc_style(text_style(TICK_FONT))
                .label_style(text_style(TICK_FONT - 4))
                .x_labels(3)
                .y_labels(3)
                .draw()?;
            let span = self.hi - self.lo;
            let mut best: Option<(usize, usize, f64)> = None;
            for (j, row) in panel.values.iter().enumerate() {
                for (i, &v) in row.iter().enumerate() {
                    if v.is_finite() && best.is_none_or(|(_, _, b)| v > b) {
                        best = Some((i, j, v));
                    }
                }
            }
            ctx.draw_series(panel.values.iter().enumerate().flat_map(|(j, row)| {
                row.iter().enumerate().map(move |(i, &v)| {
                    let (x, y) = (panel.levels[i], panel.levels[j]);
                    let color = if v.is_finite() {
                        viridis((v - self.lo) / span)
                    } else {
                        RGBColor(200, 200, 200)
                    };
                    Rectangle::new([(x - half, y - half), (x + half, y + half)], color.filled())
                })
            }))?;
            ctx.draw_series(
                panel
                    .overlay
                    .iter()
                    .filter(|(x, y)| x.is_finite() && y.is_finite())
                    .map(|&(x, y)| {
                        Circle::new(
                            (x.clamp(lo_axis, hi_axis), y.clamp(lo_axis, hi_axis)),
                            2,
                            RGBColor(230, 230, 230).filled(),
                        )
                    }),
            )?;
            if let Some((i, j, _)) = best {
                let at = (panel.levels[i], panel.levels[j]);
                ctx.draw_series(std::iter::once(
                    EmptyElement::at(at)
                        + Polygon::new(star_points(9.0, 4.0), RGBColor(220, 20, 60).filled()),
                ))?;
            }
        }
        Ok(())
    }
}

/// A five-pointed star around (0, 0), in pixels.
fn star_points(outer: f64, inner: f64) -> Vec<(i32, i32)> {
    (0..10)
        .map(|k| {
            let r = if k % 2 == 0 { outer } else { inner };
            let a = -std::f64::consts::FRAC_PI_2 + k as f64 * std::f64::consts::PI / 5.0;
            ((r * a.cos()).round() as i32, (r * a.sin()).round() as i32)
        })
        .collect()
}
