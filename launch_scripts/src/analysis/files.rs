//! The files an analysis writes: raw per-run rows, aggregated tables, figures and
//! `REPORT.md`.
//! Every file is written atomically; none holds wall times, so the output of a grid is
//! byte-identical however it was run (threads, shards, interruptions).

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use serde::Serialize;

use super::aggregate::{Aggregate, Evaluations};
use super::paper_figures::{draw_figures, figure_list};
use super::report;
use crate::atomic::write_atomic;
use crate::experiment::record::write_csv;
use crate::reproduction::grid::{GridSpec, Job};
use crate::reproduction::runs::RunRecord;
use crate::study::baselines::ScenarioBaselines;

/// `rows` as CSV with a header (one writer for every table the tools write whole).
pub(crate) fn csv_bytes<T: Serialize>(rows: impl IntoIterator<Item = T>) -> Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    for row in rows {
        w.serialize(row)?;
    }
    w.into_inner().context("finishing CSV")
}

/// `rows` under `header`, for rows with a field of the strategy's parameters (the csv crate
/// writes a sequence field as consecutive fields, but cannot name them).
fn csv_with_header<'a, T: Serialize>(
    header: impl IntoIterator<Item = &'a str>,
    rows: impl IntoIterator<Item = T>,
) -> Result<Vec<u8>> {
    let mut w = csv::WriterBuilder::new()
        .has_headers(false)
        .from_writer(Vec::new());
    w.write_record(header)?;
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
fn raw_csv(records: &[(Job, RunRecord)], names: &[&str]) -> Result<Vec<u8>> {
    let mut out = Vec::new();
    for (k, (_, r)) in records.iter().enumerate() {
        let mut w = csv::WriterBuilder::new()
            .has_headers(false)
            .from_writer(Vec::new());
        write_csv(&mut w, names.iter().copied(), &r.iterations)?;
        let body =
            String::from_utf8(w.into_inner().context("finishing CSV")?).context("CSV is UTF-8")?;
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

/// The file of the §4.2 selections, one row per run.
pub const BEST_FOUND_CSV: &str = "best_found.csv";

/// A row of `best_found.csv`: the §4.2 selection of one run.
#[derive(Serialize)]
struct BestFoundRow<'a> {
    scenario: &'a str,
    neighbourhood: String,
    run: usize,
    particle: usize,
    /// The strategy's parameters, in its order (columns named after them).
    params: &'a [f64],
    best_reevaluation_mean: f64,
    individual_fitness: f64,
    group_fitness_mean: f64,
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

/// The baselines' table (one row per fixed controller and scenario).
pub const BASELINES_CSV: &str = "baselines.csv";

#[derive(serde::Serialize)]
struct BaselineRow<'a> {
    scenario: &'a str,
    controller: &'static str,
    /// The grid strategy's parameters by name (0 where a controller, e.g. the random walk
    /// beside the chemotaxis, has no such parameter).
    params: Vec<f64>,
    group_fitness_mean: f64,
    group_fitness_sem: f64,
    individual_fitness_mean: f64,
    individual_fitness_sem: f64,
}

fn baselines_csv(baselines: &[ScenarioBaselines], names: &[&str]) -> Result<Vec<u8>> {
    let rows = baselines.iter().flat_map(|b| {
        let named = [
            (
                "initial population (first swarm's robot 0 shown)",
                &b.initial_population,
            ),
            ("best fixed for group fitness", &b.best_group),
            ("best fixed for individual fitness", &b.best_individual),
        ];
        named
            .into_iter()
            .chain(b.random_walks.iter().map(|r| ("random walk", r)))
            .map(|(controller, r)| BaselineRow {
                scenario: &b.scenario,
                controller,
                params: names
                    .iter()
                    .map(|n| r.params.get(n).unwrap_or(0.0))
                    .collect(),
                group_fitness_mean: r.group.mean,
                group_fitness_sem: r.group.sem,
                individual_fitness_mean: r.individual.mean,
                individual_fitness_sem: r.individual.sem,
            })
            .collect::<Vec<_>>()
    });
    let header = ["scenario", "controller"]
        .into_iter()
        .chain(names.iter().copied())
        .chain([
            "group_fitness_mean",
            "group_fitness_sem",
            "individual_fitness_mean",
            "individual_fitness_sem",
        ]);
    csv_with_header(header, rows)
}

/// Write all analyses of a complete grid into `dir`.
pub fn write_outputs(
    dir: &Path,
    spec: &GridSpec,
    records: &[(Job, RunRecord)],
    agg: &Aggregate,
    curve: Evaluations,
    baselines: &[ScenarioBaselines],
) -> Result<()> {
    let space = spec.base.search_space();
    let names: Vec<&str> = space.names().collect();
    write_atomic(&dir.join("runs.csv"), &raw_csv(records, &names)?)?;
    if !baselines.is_empty() {
        write_atomic(&dir.join(BASELINES_CSV), &baselines_csv(baselines, &names)?)?;
    }
    let best = records.iter().map(|(_, r)| {
        let b = &r.best_found;
        BestFoundRow {
            scenario: &r.scenario,
            neighbourhood: r.neighbourhood.to_string(),
            run: r.run,
            particle: b.particle,
            params: b.params.values(),
            best_reevaluation_mean: b
                .reevaluation_means
                .get(b.particle)
                .copied()
                .unwrap_or(f64::NAN),
            individual_fitness: b.individual_fitness,
            group_fitness_mean: b.group_fitness_mean(),
        }
    });
    let header = ["scenario", "neighbourhood", "run", "particle"]
        .into_iter()
        .chain(names.iter().copied())
        .chain([
            "best_reevaluation_mean",
            "individual_fitness",
            "group_fitness_mean",
        ]);
    write_atomic(&dir.join(BEST_FOUND_CSV), &csv_with_header(header, best)?)?;
    write_atomic(&dir.join("curves.csv"), &csv_bytes(&agg.curves)?)?;
    write_atomic(&dir.join("final.csv"), &csv_bytes(&agg.final_rows)?)?;
    write_atomic(
        &dir.join("significance.csv"),
        &csv_bytes(&agg.significance)?,
    )?;
    draw_figures(dir, spec, agg, curve)?;
    let mut md = report::render(spec, agg, curve, baselines);
    let _ = writeln!(md);
    write_atomic(&dir.join("REPORT.md"), md.as_bytes())?;
    Ok(())
}
