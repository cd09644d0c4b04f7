//! Style: text, colours, markers, tick labels.

use plotters::prelude::*;

use super::*;

// ---------------------------------------------------------------------------------------------
// Style

pub(super) fn text_style(size: u32) -> TextStyle<'static> {
    TextStyle::from((FONT_FAMILY, size).into_font()).color(&BLACK)
}

/// Okabe–Ito colours (distinct for colour-blind readers and in print), then plotters' palette.
pub(super) fn series_color(i: usize) -> RGBColor {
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
pub(super) enum Marker {
    Circle,
    Square,
    TriangleUp,
    Diamond,
    TriangleDown,
    Cross,
}

impl Marker {
    pub(super) fn for_series(i: usize) -> Self {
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
pub(super) struct TickFormat {
    scientific: bool,
    decimals: usize,
    /// Values closer to 0 than this print as "0" (avoids "-0.0" and 1e-17 noise).
    zero: f64,
}

impl TickFormat {
    pub(super) fn for_range(lo: f64, hi: f64) -> Self {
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

    pub(super) fn format(&self, v: f64) -> String {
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
pub(super) fn text_width(text: &str, size: u32) -> u32 {
    match (FONT_FAMILY, size).into_font().box_size(text) {
        Ok((w, _)) => w,
        Err(_) => (text.chars().count() as u32) * size * 6 / 10,
    }
}
