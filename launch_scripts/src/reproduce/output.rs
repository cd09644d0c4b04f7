//! Writing the analyses: raw per-run rows, aggregated tables, figures and `REPORT.md`.
//! Every file is written atomically; none holds wall times, so the output of a grid is
//! byte-identical however it was run (threads, shards, interruptions).

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use serde::Serialize;

use super::aggregate::{Aggregate, CurveRow, Evaluations, FinalRow};
use super::grid::{GridSpec, Job, RunRecord};
use super::plots::{BarChart, BarSeries, LineChart, Series, bar_chart, line_chart};
use super::report;
use crate::experiment::record::write_atomic;

fn csv_bytes<T: Serialize>(rows: impl IntoIterator<Item = T>) -> Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    for row in rows {
        w.serialize(row)?;
    }
    w.into_inner().context("finishing CSV")
}

/// `runs.csv`: every iteration of every run, the run's columns (`scenario`,
/// `neighbourhood`, `run`, `seed`) before the [`crate::experiment::IterationRow`] columns of `iterations.csv`.
/// (The csv crate cannot flatten structs; prefixing lines is safe because scenario names
/// are restricted to `[A-Za-z0-9_-]` and every other field is a number or a
/// neighbourhood name without commas.)
fn raw_csv(records: &[(Job, RunRecord)]) -> Result<Vec<u8>> {
    let mut out = Vec::new();
    for (k, (_, r)) in records.iter().enumerate() {
        let body = String::from_utf8(csv_bytes(&r.iterations)?).context("CSV is UTF-8")?;
        let mut lines = body.lines();
        let header = lines.next().unwrap_or_default();
        if k == 0 {
            writeln!(out, "scenario,neighbourhood,run,seed,{header}")?;
        }
        for line in lines {
            writeln!(
                out,
                "{},{},{},{},{line}",
                r.scenario, r.neighbourhood, r.run, r.seed
            )?;
        }
    }
    Ok(out)
}

/// A row of `best_found.csv`: the §4.2 selection of one run.
#[derive(Serialize)]
struct BestFoundRow<'a> {
    scenario: &'a str,
    neighbourhood: String,
    run: usize,
    particle: usize,
    step_size_m: f64,
    rl_range_m: f64,
    cw_limit_rad: f64,
    ccw_limit_rad: f64,
    best_reevaluation_mean: f64,
    individual_fitness: f64,
    group_fitness_mean: f64,
}

/// The file stems of a scenario's three figures: the paper's numbers for its two
/// scenarios, descriptive names for any other.
fn figure_stems(scenario: &str) -> [String; 3] {
    match scenario {
        "static" => [
            "fig2a-individual-static".into(),
            "fig2b-group-static".into(),
            "fig3-final-vs-best-static".into(),
        ],
        "non-static" => [
            "fig4a-individual-non-static".into(),
            "fig4b-group-non-static".into(),
            "final-vs-best-non-static".into(),
        ],
        s => [
            format!("individual-{s}"),
            format!("group-{s}"),
            format!("final-vs-best-{s}"),
        ],
    }
}

/// Figures of one grid: `(stem, caption)` in the order they are drawn.
pub fn figure_list(spec: &GridSpec) -> Vec<(String, String)> {
    let mut out = Vec::new();
    for s in &spec.scenarios {
        let [a, b, c] = figure_stems(&s.name);
        out.push((
            a,
            format!("individual fitness per iteration, {} scenario", s.name),
        ));
        out.push((
            b,
            format!(
                "group fitness (targets found) per iteration, {} scenario",
                s.name
            ),
        ));
        out.push((
            c,
            format!(
                "final average vs best found group fitness, {} scenario",
                s.name
            ),
        ));
    }
    out
}

fn draw_figures(dir: &Path, spec: &GridSpec, agg: &Aggregate, curve: Evaluations) -> Result<()> {
    let figures = dir.join("figures");
    std::fs::create_dir_all(&figures).with_context(|| format!("creating {}", figures.display()))?;
    for s in &spec.scenarios {
        let [ind_stem, grp_stem, fin_stem] = figure_stems(&s.name);
        let rows: Vec<&CurveRow> = agg.curves.iter().filter(|c| c.scenario == s.name).collect();
        let series = |f: &dyn Fn(&CurveRow) -> (f64, f64)| -> Vec<Series> {
            spec.neighbourhoods
                .iter()
                .map(|n| {
                    let name = n.to_string();
                    Series {
                        points: rows
                            .iter()
                            .filter(|c| c.neighbourhood == name)
                            .map(|c| {
                                let (m, e) = f(c);
                                (c.iteration as f64, m, e)
                            })
                            .collect(),
                        name,
                    }
                })
                .collect()
        };
        // A second panel only when the run reaches the second phase.
        let split_at = s
            .phases
            .get(1)
            .filter(|p| p.from_iteration > 0 && p.from_iteration < spec.base.iterations)
            .map(|p| p.from_iteration as f64);
        let ind = series(&|c| {
            let v = c.individual(curve);
            (v.mean, v.sem)
        });
        let ind_title = format!(
            "Individual fitness, {} ({}, {} runs)",
            s.name,
            curve.label(),
            spec.runs
        );
        line_chart(
            &figures.join(&ind_stem),
            &LineChart {
                title: &ind_title,
                x_label: "PSO iteration",
                y_label: "mean individual fitness (intensity / 255)",
                series: &ind,
                split_at,
            },
        )
        .with_context(|| format!("drawing {ind_stem}"))?;
        let grp = series(&|c| {
            let v = c.group(curve);
            (v.mean, v.sem)
        });
        let grp_title = format!(
            "Group fitness, {} ({}, {} runs)",
            s.name,
            curve.label(),
            spec.runs
        );
        line_chart(
            &figures.join(&grp_stem),
            &LineChart {
                title: &grp_title,
                x_label: "PSO iteration",
                y_label: "targets found per evaluation",
                series: &grp,
                split_at,
            },
        )
        .with_context(|| format!("drawing {grp_stem}"))?;
        let finals: Vec<&FinalRow> = agg
            .final_rows
            .iter()
            .filter(|f| f.scenario == s.name)
            .collect();
        let categories: Vec<String> = finals.iter().map(|f| f.neighbourhood.clone()).collect();
        let bars = [
            BarSeries {
                name: format!("final average (last {} iterations)", agg.final_window),
                values: finals
                    .iter()
                    .map(|f| (f.final_average_group_mean, f.final_average_group_sem))
                    .collect(),
            },
            BarSeries {
                name: format!(
                    "best found ({} evaluations)",
                    spec.best_found.group_evaluations.max(1)
                ),
                values: finals
                    .iter()
                    .map(|f| (f.best_found_group_mean, f.best_found_group_sem))
                    .collect(),
            },
        ];
        let fin_title = format!(
            "Final average vs best found group fitness, {} ({} runs)",
            s.name, spec.runs
        );
        bar_chart(
            &figures.join(&fin_stem),
            &BarChart {
                title: &fin_title,
                y_label: "targets found per evaluation",
                categories: &categories,
                series: &bars,
            },
        )
        .with_context(|| format!("drawing {fin_stem}"))?;
    }
    Ok(())
}

/// Every output file of an aggregation, relative to the output directory.
pub fn output_files(spec: &GridSpec) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = [
        "runs.csv",
        "best_found.csv",
        "curves.csv",
        "final.csv",
        "significance.csv",
        "REPORT.md",
    ]
    .iter()
    .map(PathBuf::from)
    .collect();
    for (stem, _) in figure_list(spec) {
        for ext in ["png", "svg"] {
            files.push(Path::new("figures").join(format!("{stem}.{ext}")));
        }
    }
    files
}

/// Write all analyses of a complete grid into `dir`.
pub fn write_outputs(
    dir: &Path,
    spec: &GridSpec,
    records: &[(Job, RunRecord)],
    agg: &Aggregate,
    curve: Evaluations,
) -> Result<()> {
    write_atomic(&dir.join("runs.csv"), &raw_csv(records)?)?;
    let best = records.iter().map(|(_, r)| {
        let b = &r.best_found;
        BestFoundRow {
            scenario: &r.scenario,
            neighbourhood: r.neighbourhood.to_string(),
            run: r.run,
            particle: b.particle,
            step_size_m: b.params.step_size_m,
            rl_range_m: b.params.rl_range_m,
            cw_limit_rad: b.params.cw_limit_rad,
            ccw_limit_rad: b.params.ccw_limit_rad,
            best_reevaluation_mean: b
                .reevaluation_means
                .get(b.particle)
                .copied()
                .unwrap_or(f64::NAN),
            individual_fitness: b.individual_fitness,
            group_fitness_mean: b.group_fitness_mean(),
        }
    });
    write_atomic(&dir.join("best_found.csv"), &csv_bytes(best)?)?;
    write_atomic(&dir.join("curves.csv"), &csv_bytes(&agg.curves)?)?;
    write_atomic(&dir.join("final.csv"), &csv_bytes(&agg.final_rows)?)?;
    write_atomic(
        &dir.join("significance.csv"),
        &csv_bytes(&agg.significance)?,
    )?;
    draw_figures(dir, spec, agg, curve)?;
    let mut md = report::render(spec, agg, curve);
    let _ = writeln!(md);
    write_atomic(&dir.join("REPORT.md"), md.as_bytes())?;
    Ok(())
}
