//! The comparison's analysis ([`crate::study::comparison`]): every controller's group and
//! individual fitness per strategy, scenario and condition (`comparison.csv`), the
//! adaptation curves (`curves.csv`), and the verdicts `COMPARISON.md` ([`report`]) and the
//! figures ([`figures`]) are drawn from. Pure functions of the stored runs and fixed
//! measurements, with the report's statistics (the reproduction's [`aggregate`], the
//! final-window mean of §4.2, [`MeanSem`] and its 95 % rule), so the outputs are
//! byte-identical however the comparison was run.

pub mod figures;
pub mod frames;
pub mod report;

use std::cmp::Ordering;
use std::path::Path;

use anyhow::{Context, Result};
use epuck_interfaces::config::Strategy;
use serde::Serialize;

use super::aggregate::{Aggregate, Evaluations, FINAL_WINDOW, aggregate};
use super::files::csv_bytes;
use super::statistics::MeanSem;
use crate::atomic::write_atomic;
use crate::reproduction::grid::Job;
use crate::reproduction::runs::RunRecord;
use crate::study::comparison::fixed::{FixedController, StrategyFixed};
use crate::study::comparison::{Cell, CompareSpec, Condition};

pub const COMPARISON_CSV: &str = "comparison.csv";
pub const CURVES_CSV: &str = "curves.csv";
pub const COMPARISON_MD: &str = "COMPARISON.md";

/// One controller's fitness: group (targets found per evaluation) and individual.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fitness {
    pub group: MeanSem,
    pub individual: MeanSem,
    /// Runs (adapted) or evaluations (fixed) the means are over.
    pub samples: usize,
}

/// Which controller a value is of.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Controller {
    Fixed(FixedController),
    /// (b): the mean of the last [`FINAL_WINDOW`] iterations (§4.2).
    FinalAverage(String),
    /// (b): the §4.2 best-found solution on all robots.
    BestFound(String),
}

impl Controller {
    pub fn label(&self) -> String {
        match self {
            Self::Fixed(f) => f.label().to_string(),
            Self::FinalAverage(n) => format!("adapted {n}, final average"),
            Self::BestFound(n) => format!("adapted {n}, best found"),
        }
    }
}

/// Everything measured, indexed by strategy, scenario, condition and controller.
pub struct Comparison<'a> {
    pub spec: &'a CompareSpec,
    /// One per cell, in [`CompareSpec::cells`] order.
    pub cells: Vec<(Strategy, Condition, Aggregate)>,
    /// One per fixed unit, in [`CompareSpec::fixed_units`] order.
    pub fixed: Vec<StrategyFixed>,
}

impl<'a> Comparison<'a> {
    /// From every cell's stored runs (canonical order) and every unit's measurements.
    pub fn new(
        spec: &'a CompareSpec,
        cells: &[(Cell, Vec<(Job, RunRecord)>)],
        fixed: Vec<StrategyFixed>,
    ) -> Self {
        let cells = cells
            .iter()
            .map(|(c, records)| {
                (
                    c.strategy,
                    c.condition,
                    aggregate(&c.grid, records, FINAL_WINDOW),
                )
            })
            .collect();
        Self { spec, cells, fixed }
    }

    pub fn aggregate_of(&self, strategy: Strategy, condition: Condition) -> Option<&Aggregate> {
        self.cells
            .iter()
            .find(|(s, c, _)| *s == strategy && *c == condition)
            .map(|(_, _, a)| a)
    }

    /// The controllers of every strategy, in table order.
    pub fn controllers(&self) -> Vec<Controller> {
        let mut out: Vec<Controller> = FixedController::ALL
            .into_iter()
            .map(Controller::Fixed)
            .collect();
        for n in &self.spec.neighbourhoods {
            out.push(Controller::FinalAverage(n.to_string()));
            out.push(Controller::BestFound(n.to_string()));
        }
        out
    }

    /// A controller's fitness, if measured.
    pub fn fitness(
        &self,
        strategy: Strategy,
        scenario: &str,
        condition: Condition,
        controller: &Controller,
    ) -> Option<Fitness> {
        if let Controller::Fixed(f) = controller {
            let r = self
                .fixed
                .iter()
                .find(|u| u.strategy == strategy && u.scenario == scenario)?
                .get(*f, condition)?;
            let samples = match f {
                FixedController::InitialPopulation => {
                    self.spec.fixed.initial_population_evaluations()
                }
                _ => self.spec.fixed.evaluations,
            };
            return Some(Fitness {
                group: r.group,
                individual: r.individual,
                samples,
            });
        }
        let agg = self.aggregate_of(strategy, condition)?;
        let (Controller::FinalAverage(n) | Controller::BestFound(n)) = controller else {
            return None;
        };
        let row = agg
            .final_rows
            .iter()
            .find(|r| r.scenario == scenario && &r.neighbourhood == n)?;
        let (group, individual) = match controller {
            Controller::FinalAverage(_) => {
                (row.final_average_group(), row.final_average_individual())
            }
            _ => (row.best_found_group(), row.best_found_individual()),
        };
        Some(Fitness {
            group,
            individual,
            samples: row.runs,
        })
    }

    /// The adapted neighbourhood with the highest final average group fitness.
    pub fn best_adapted(
        &self,
        strategy: Strategy,
        scenario: &str,
        condition: Condition,
    ) -> Option<(Controller, Fitness)> {
        self.spec
            .neighbourhoods
            .iter()
            .filter_map(|n| {
                let c = Controller::FinalAverage(n.to_string());
                self.fitness(strategy, scenario, condition, &c)
                    .map(|f| (c, f))
            })
            .max_by(|a, b| a.1.group.mean.total_cmp(&b.1.group.mean))
    }
}

/// "better than", "indistinguishable from", "worse than" (95 % intervals); "not comparable
/// with" when a value is undefined.
pub fn relation(a: &MeanSem, b: &MeanSem) -> &'static str {
    match a.compare_95(b) {
        Some(Ordering::Greater) => "better than",
        Some(Ordering::Less) => "worse than",
        Some(Ordering::Equal) => "indistinguishable from",
        None => "not comparable with",
    }
}

/// `100 (to − from) / from`, the relative change the report prints.
pub fn pct(from: f64, to: f64) -> f64 {
    100.0 * (to - from) / from
}

/// [`pct`] as the tables print it: "+12.3 %", or "n/a" from a mean of 0 (no targets found:
/// a relative change is undefined).
pub fn fmt_pct(from: f64, to: f64) -> String {
    let p = pct(from, to);
    if p.is_finite() {
        format!("{p:+.1} %")
    } else {
        "n/a".into()
    }
}

/// The difference `to − from` of two independent means, with its standard error.
pub fn difference(from: &MeanSem, to: &MeanSem) -> MeanSem {
    MeanSem {
        mean: to.mean - from.mean,
        sem: from.sem.hypot(to.sem),
    }
}

/// A strategy as tables and figures name it; one that needs a global frame is marked.
pub fn strategy_label(s: Strategy) -> String {
    if s.needs_global_frame() {
        format!("{} (global frame)", s.name())
    } else {
        s.name().to_string()
    }
}

/// One row of `comparison.csv`.
#[derive(Debug, Serialize)]
struct ComparisonRow<'a> {
    scenario: &'a str,
    strategy: &'static str,
    needs_global_frame: bool,
    condition: &'static str,
    controller: String,
    samples: usize,
    group_mean: f64,
    group_sem: f64,
    group_ci95: f64,
    individual_mean: f64,
    individual_sem: f64,
    individual_ci95: f64,
}

/// One row of `curves.csv`: one strategy's mean curve in one cell at one iteration.
#[derive(Debug, Serialize)]
struct CurveRow<'a> {
    scenario: &'a str,
    strategy: &'static str,
    condition: &'static str,
    neighbourhood: &'a str,
    iteration: usize,
    runs: usize,
    group_mean: f64,
    group_sem: f64,
    individual_mean: f64,
    individual_sem: f64,
}

fn comparison_rows<'c>(c: &'c Comparison) -> Vec<ComparisonRow<'c>> {
    let mut rows = Vec::new();
    for scenario in &c.spec.scenarios {
        for &strategy in &c.spec.strategies {
            for condition in Condition::ALL {
                for controller in c.controllers() {
                    let Some(f) = c.fitness(strategy, &scenario.name, condition, &controller)
                    else {
                        continue;
                    };
                    rows.push(ComparisonRow {
                        scenario: &scenario.name,
                        strategy: strategy.name(),
                        needs_global_frame: strategy.needs_global_frame(),
                        condition: condition.slug(),
                        controller: controller.label(),
                        samples: f.samples,
                        group_mean: f.group.mean,
                        group_sem: f.group.sem,
                        group_ci95: f.group.ci95(),
                        individual_mean: f.individual.mean,
                        individual_sem: f.individual.sem,
                        individual_ci95: f.individual.ci95(),
                    });
                }
            }
        }
    }
    rows
}

fn curve_rows<'c>(c: &'c Comparison) -> Vec<CurveRow<'c>> {
    let e = Evaluations::Both;
    let mut rows = Vec::new();
    for (strategy, condition, agg) in &c.cells {
        for r in &agg.curves {
            rows.push(CurveRow {
                scenario: &r.scenario,
                strategy: strategy.name(),
                condition: condition.slug(),
                neighbourhood: &r.neighbourhood,
                iteration: r.iteration,
                runs: r.runs,
                group_mean: r.group(e).mean,
                group_sem: r.group(e).sem,
                individual_mean: r.individual(e).mean,
                individual_sem: r.individual(e).sem,
            });
        }
    }
    rows
}

/// Every output file, relative to the output directory.
pub fn output_files(spec: &CompareSpec) -> Vec<std::path::PathBuf> {
    let mut files = vec![
        COMPARISON_CSV.into(),
        CURVES_CSV.into(),
        COMPARISON_MD.into(),
    ];
    for (stem, _) in figures::figure_list(spec) {
        for ext in ["png", "svg"] {
            files.push(Path::new("figures").join(format!("{stem}.{ext}")));
        }
    }
    for &s in &spec.strategies {
        files.push(Path::new("figures").join(format!("{}.png", frames::frame_stem(s))));
    }
    files
}

/// Write `comparison.csv`, `curves.csv`, the figures and `COMPARISON.md` into `out`.
pub fn write_comparison(out: &Path, c: &Comparison) -> Result<()> {
    write_atomic(&out.join(COMPARISON_CSV), &csv_bytes(comparison_rows(c))?)?;
    write_atomic(&out.join(CURVES_CSV), &csv_bytes(curve_rows(c))?)?;
    let dir = out.join("figures");
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    figures::draw(&dir, c)?;
    frames::draw_frames(&dir, c.spec)?;
    write_atomic(&out.join(COMPARISON_MD), report::render(c).as_bytes())
}
