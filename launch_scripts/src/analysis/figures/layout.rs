//! Ranges and legend placement.

use plotters::prelude::*;

use super::*;

// ---------------------------------------------------------------------------------------------
// Ranges and legend placement

pub(super) fn extent(values: impl IntoIterator<Item = f64>) -> Option<(f64, f64)> {
    values
        .into_iter()
        .filter(|v| v.is_finite())
        .fold(None, |acc, v| match acc {
            None => Some((v, v)),
            Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
        })
}

pub(super) fn check_range(lo: f64, hi: f64) -> Result<(f64, f64), PlotError> {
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
pub(super) fn padded_range(ext: Option<(f64, f64)>, frac: f64) -> Result<(f64, f64), PlotError> {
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
pub(super) enum Corner {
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

    pub(super) fn position(self) -> SeriesLabelPosition {
        match self {
            Corner::UpperRight => SeriesLabelPosition::UpperRight,
            Corner::UpperLeft => SeriesLabelPosition::UpperLeft,
            Corner::LowerRight => SeriesLabelPosition::LowerRight,
            Corner::LowerLeft => SeriesLabelPosition::LowerLeft,
        }
    }

    /// The legend box in normalised plot coordinates (0..1, y pointing up).
    pub(super) fn contains(self, (x, y): (f64, f64), (w, h): (f64, f64)) -> bool {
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
pub(super) fn legend_box(names: &[&str], plot_px: (u32, u32)) -> (f64, f64) {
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
pub(super) fn best_corner(samples: &[(f64, f64)], size: (f64, f64)) -> (Corner, usize) {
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
pub(super) fn place_legend(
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
