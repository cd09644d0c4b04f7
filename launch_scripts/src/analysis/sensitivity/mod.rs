//! The outputs of `swarm sensitivity` ([`crate::study::sensitivity`]), written atomically
//! into the study's directory: `sensitivity.csv` and `SENSITIVITY.md` ([`tables`]), the
//! tornado chart ([`tornado`]), and from the runs themselves `curves.csv`, the curve
//! figures, `pairs.csv` and `PAIRS.md`. `SENSITIVITY.md` and the tornado chart can be
//! redrawn from a stored `sensitivity.csv` alone ([`replot`]).

pub mod tables;
pub mod tornado;

use std::path::Path;

use anyhow::{Context, Result};

use crate::analysis::figures::{LineChart, Series, line_chart};
use crate::analysis::files::csv_bytes;
use crate::atomic::write_atomic;
use crate::study::sensitivity::{
    Cell, LevelRow, SensitivitySpec, cell_curves, comparisons, paired,
};

/// The study's table, one row per level and neighbourhood.
pub const SENSITIVITY_CSV: &str = "sensitivity.csv";
/// The study's report.
pub const SENSITIVITY_MD: &str = "SENSITIVITY.md";

/// Every output of a complete study: the rows' table and report, the tornado chart, the
/// curves and the paired comparisons. Returns the number of levels reported.
pub fn write_study(
    out: &Path,
    spec: &SensitivitySpec,
    cells: &[Cell],
    rows: &[LevelRow],
) -> Result<usize> {
    write_curves_and_pairs(out, spec, cells)?;
    write_atomic(&out.join(SENSITIVITY_CSV), &csv_bytes(rows)?)?;
    write_report(out, &tables::study_header(spec), rows)
}

/// Redraw the tornado chart and `SENSITIVITY.md` from the `sensitivity.csv` stored in
/// `out` (the curves and pairs need the runs). Returns the number of levels reported.
pub fn replot(out: &Path) -> Result<usize> {
    let path = out.join(SENSITIVITY_CSV);
    let mut reader =
        csv::Reader::from_path(&path).with_context(|| format!("reading {}", path.display()))?;
    let rows = reader
        .deserialize::<LevelRow>()
        .enumerate()
        .map(|(i, r)| r.with_context(|| format!("{}: row {}", path.display(), i + 1)))
        .collect::<Result<Vec<_>>>()?;
    write_report(
        out,
        &format!("Redrawn by `swarm sensitivity --replot` from {SENSITIVITY_CSV}."),
        &rows,
    )
}

/// The tornado chart and `SENSITIVITY.md` of `rows`, under `header`.
fn write_report(out: &Path, header: &str, rows: &[LevelRow]) -> Result<usize> {
    let effects = tornado::level_effects(rows);
    let figures = out.join("figures");
    std::fs::create_dir_all(&figures).with_context(|| format!("creating {}", figures.display()))?;
    let runs = rows.first().map(|r| r.runs);
    let same_runs = runs.filter(|&n| rows.iter().all(|r| r.runs == n));
    tornado::draw(&figures, &effects, same_runs)?;
    let md = tables::sensitivity_md(header, rows, &effects);
    write_atomic(&out.join(SENSITIVITY_MD), md.as_bytes())?;
    Ok(rows.len() / effects.neighbourhoods.len().max(1))
}

/// `curves.csv` and `figures/curves-group-<neighbourhood>` (every cell's mean group-fitness
/// curve), `pairs.csv` and `PAIRS.md` (cells against each other on the same seeds).
fn write_curves_and_pairs(out: &Path, spec: &SensitivitySpec, cells: &[Cell]) -> Result<()> {
    let figures = out.join("figures");
    std::fs::create_dir_all(&figures).with_context(|| format!("creating {}", figures.display()))?;
    let mut curves = Vec::new();
    for cell in cells {
        curves.extend(cell_curves(cell).context("a cell's runs went missing")?);
    }
    write_atomic(&out.join("curves.csv"), &csv_bytes(&curves)?)?;
    let split_at = spec
        .scenario
        .phases
        .last()
        .map(|p| p.from_iteration)
        .filter(|&i| i > 0)
        .map(|i| i as f64);
    for nb in &spec.neighbourhoods {
        let nb = nb.to_string();
        let series: Vec<Series> = cells
            .iter()
            .map(|c| Series {
                name: if c.factor == "default" {
                    "default".to_string()
                } else {
                    c.level.clone()
                },
                points: curves
                    .iter()
                    .filter(|p| p.neighbourhood == nb && p.factor == c.factor && p.level == c.level)
                    .map(|p| (p.iteration as f64, p.group_mean, p.group_sem))
                    .collect(),
            })
            .collect();
        let title = format!("Group fitness, {} runs per cell, {nb}", spec.runs);
        line_chart(
            &figures.join(format!("curves-group-{nb}")),
            &LineChart {
                title: &title,
                x_label: "iteration",
                y_label: "targets found per evaluation (mean ± sem)",
                series: &series,
                split_at,
            },
        )?;
    }
    let mut pairs = Vec::new();
    for (i, k) in comparisons(cells) {
        pairs.extend(paired(&cells[i], &cells[k]).context("a cell's runs went missing")?);
    }
    write_atomic(&out.join("pairs.csv"), &csv_bytes(&pairs)?)?;
    write_atomic(
        &out.join("PAIRS.md"),
        tables::pairs_md(spec, &pairs).as_bytes(),
    )?;
    Ok(())
}
