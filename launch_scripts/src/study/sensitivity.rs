//! One factor at a time over the open modelling choices (issue #9): for every level of every
//! factor, `runs` complete adaptations per neighbourhood, each level a reproduction grid of
//! its own (`cells/<factor>=<level>/`, the default shared by all factors as
//! `cells/default/`), so storage, resuming, `--shard K/N` and thread-count independence
//! are the grid's. A level changes one thing in the base configuration; the runs' seeds come
//! from the grid's master seed, the cell name and the run index, so level and default use
//! the same seeds and differ only by the factor.

use std::path::{Path, PathBuf};

use anyhow::{Result, bail};
use epuck_interfaces::config::{
    Avoidance, BetweenEvaluations, EvaluationOrder, ExperimentConfig, FirstIteration,
    FoundMeasuredFrom, IntensityCap, NeighbourComparison, Scenario, SharedIntensity, StepOdometry,
    Synchrony, TurnPrecision,
};
use pso_adapter::Neighbourhood;
use serde::{Deserialize, Serialize};

use crate::analysis::aggregate::{Evaluations, FINAL_WINDOW};
use crate::experiment::IterationRow;
use crate::reproduction::grid::{BestFoundSpec, GridSpec};
use crate::reproduction::runs::{RunRecord, load_all};

/// Runs per cell by default (the N).
pub const DEFAULT_RUNS: usize = 30;
/// Bound on runs per cell, checked before anything runs.
pub const MAX_RUNS: usize = 10_000;

/// One level of a factor: its name and the configuration change it makes.
#[derive(Debug, Clone)]
pub struct Level {
    pub name: String,
    pub apply: fn(&mut ExperimentConfig),
}

/// A factor: its levels, the first of which is the default (changes nothing).
#[derive(Debug, Clone)]
pub struct Factor {
    pub name: &'static str,
    /// Where it lives in the configuration.
    pub key: &'static str,
    pub levels: Vec<Level>,
}

fn level(name: &str, apply: fn(&mut ExperimentConfig)) -> Level {
    Level {
        name: name.to_string(),
        apply,
    }
}

fn nothing(_: &mut ExperimentConfig) {}

fn controller(c: &mut ExperimentConfig) -> &mut epuck_interfaces::config::ControllerConfig {
    if c.controller.is_none() {
        c.controller = Some(c.controller_section());
    }
    c.controller.as_mut().expect("just set")
}

/// Every factor of the study, each with its default first. The levels are the documented
/// alternatives of each choice (README "Model choices"); for the numeric ones, halving and
/// doubling the default.
pub fn all_factors() -> Vec<Factor> {
    vec![
        Factor {
            name: "equal_intensity",
            key: "controller.keep_bearing_on_equal",
            levels: vec![
                level("keeps bearing", nothing),
                level("turns", |c| controller(c).keep_bearing_on_equal = false),
            ],
        },
        Factor {
            name: "neighbour_comparison",
            key: "model.controller.neighbour_comparison",
            levels: vec![
                level("current", nothing),
                level("previous", |c| {
                    c.model.controller.neighbour_comparison = NeighbourComparison::Previous
                }),
            ],
        },
        Factor {
            name: "avoidance",
            key: "model.controller.avoidance",
            levels: vec![
                level("latched", nothing),
                level("proportional", |c| {
                    c.model.controller.avoidance = Avoidance::Proportional
                }),
            ],
        },
        Factor {
            name: "step_odometry",
            key: "model.controller.step_odometry",
            levels: vec![
                level("displacement", nothing),
                level("signed wheel travel", |c| {
                    c.model.controller.step_odometry = StepOdometry::SignedWheelTravel
                }),
            ],
        },
        Factor {
            name: "avoidance_travel",
            key: "model.controller.avoidance_travel_counts",
            levels: vec![
                level("counts", nothing),
                level("does not count", |c| {
                    c.model.controller.avoidance_travel_counts = false
                }),
            ],
        },
        Factor {
            name: "turn",
            key: "model.controller.turn",
            levels: vec![
                level("exact", nothing),
                level("overshoot", |c| {
                    c.model.controller.turn = TurnPrecision::Overshoot
                }),
            ],
        },
        Factor {
            name: "between_evaluations",
            key: "between_evaluations",
            levels: vec![
                level("keep", nothing),
                level("respawn", |c| {
                    c.between_evaluations = BetweenEvaluations::Respawn
                }),
            ],
        },
        Factor {
            name: "forward_speed",
            key: "controller.forward_speed_m_s",
            levels: vec![
                level("top speed", nothing),
                level("half", |c| controller(c).forward_speed_m_s *= 0.5),
            ],
        },
        Factor {
            name: "found_radius",
            key: "world.emission.found_radius_m",
            levels: vec![
                level("as configured", nothing),
                level("half", |c| c.world.emission.found_radius_m *= 0.5),
                level("double", |c| c.world.emission.found_radius_m *= 2.0),
            ],
        },
        Factor {
            name: "found_measured_from",
            key: "world.emission.found_measured_from",
            levels: vec![
                level("centre", nothing),
                level("body edge", |c| {
                    c.world.emission.found_measured_from = FoundMeasuredFrom::BodyEdge
                }),
            ],
        },
        Factor {
            name: "intensity_cap",
            key: "world.emission.cap_applies_to",
            levels: vec![
                level("sensing and fitness", nothing),
                level("fitness only", |c| {
                    c.world.emission.cap_applies_to = IntensityCap::FitnessOnly
                }),
            ],
        },
        Factor {
            name: "shared_intensity",
            key: "model.controller.shared_intensity",
            levels: vec![
                level("latest sample", nothing),
                level("step end", |c| {
                    c.model.controller.shared_intensity = SharedIntensity::StepEnd
                }),
                level("step mean", |c| {
                    c.model.controller.shared_intensity = SharedIntensity::StepMean
                }),
            ],
        },
        Factor {
            name: "evaluation_order",
            key: "pso.evaluation_order",
            levels: vec![
                level("personal best first", nothing),
                level("position first", |c| {
                    c.pso.evaluation_order = EvaluationOrder::PositionFirst
                }),
            ],
        },
        Factor {
            name: "first_iteration",
            key: "pso.first_iteration",
            levels: vec![
                level("best of two", nothing),
                level("mean of two", |c| {
                    c.pso.first_iteration = FirstIteration::MeanOfTwo
                }),
            ],
        },
        Factor {
            name: "synchrony",
            key: "pso.synchrony",
            levels: vec![
                level("synchronous", nothing),
                level("asynchronous", |c| {
                    c.pso.synchrony = Synchrony::Asynchronous
                }),
            ],
        },
        Factor {
            // Issue #10: a fifth of the robots lost a fifth into the run (20 % at iteration
            // 20 of the paper's 100), or a fifth with controllers at half speed.
            name: "robots",
            key: "robots",
            levels: vec![
                level("all well", nothing),
                level("a fifth lost at a fifth of the run", |c| {
                    c.robots.lost = c.world.robots / 5;
                    c.robots.lost_at_iteration = c.iterations / 5;
                }),
                level("a fifth at half speed", |c| {
                    c.robots.slowed = c.world.robots / 5;
                    c.robots.slowdown = 2;
                }),
            ],
        },
        Factor {
            name: "obstacle_threshold",
            key: "controller.obstacle_threshold",
            levels: vec![
                level("as configured", nothing),
                level("half", |c| controller(c).obstacle_threshold *= 0.5),
                level("double", |c| controller(c).obstacle_threshold *= 2.0),
            ],
        },
    ]
}

/// What a study is: the factors chosen, the cells' shape and the base configuration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensitivitySpec {
    pub master_seed: u64,
    pub runs: usize,
    pub scenario: Scenario,
    pub neighbourhoods: Vec<Neighbourhood>,
    /// Factor names, in study order.
    pub factors: Vec<String>,
    /// Factors whose non-default levels are also combined pairwise (each pair of factors,
    /// each pair of their levels), after the one-at-a-time cells.
    #[serde(default)]
    pub combine: Vec<String>,
    pub base: ExperimentConfig,
    pub best_found: BestFoundSpec,
}

/// A level name as a directory name.
fn slug(name: &str) -> String {
    name.chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect()
}

/// One grid of the study: a level (or the default) and where it is stored.
#[derive(Debug, Clone)]
pub struct Cell {
    /// The factor's name, `a × b` for a combination, `default` for the default cell.
    pub factor: String,
    pub level: String,
    pub dir: PathBuf,
    pub grid: GridSpec,
}

impl SensitivitySpec {
    pub fn validate(&self) -> Result<()> {
        if !(1..=MAX_RUNS).contains(&self.runs) {
            bail!(
                "runs per cell must be between 1 and {MAX_RUNS}, got {}",
                self.runs
            );
        }
        let known: Vec<&str> = all_factors().iter().map(|f| f.name).collect();
        for f in self.factors.iter().chain(&self.combine) {
            if !known.contains(&f.as_str()) {
                bail!("unknown factor {f:?}; the factors are {}", known.join(", "));
            }
        }
        Ok(())
    }

    fn grid(&self, config: ExperimentConfig) -> GridSpec {
        GridSpec {
            master_seed: self.master_seed,
            runs: self.runs,
            scenarios: vec![self.scenario.clone()],
            neighbourhoods: self.neighbourhoods.clone(),
            base: config,
            best_found: self.best_found,
        }
    }

    /// The default cell first, then every non-default level of every chosen factor, then
    /// the pairwise combinations of the `combine` factors.
    pub fn cells(&self, out: &Path) -> Vec<Cell> {
        let mut cells = vec![Cell {
            factor: "default".into(),
            level: "default".into(),
            dir: out.join("cells").join("default"),
            grid: self.grid(self.base.clone()),
        }];
        for f in all_factors() {
            if !self.factors.iter().any(|n| n == f.name) {
                continue;
            }
            for l in f.levels.iter().skip(1) {
                let mut config = self.base.clone();
                (l.apply)(&mut config);
                cells.push(Cell {
                    factor: f.name.to_string(),
                    level: l.name.clone(),
                    dir: out
                        .join("cells")
                        .join(format!("{}={}", f.name, slug(&l.name))),
                    grid: self.grid(config),
                });
            }
        }
        let factors = all_factors();
        let combined: Vec<&Factor> = factors
            .iter()
            .filter(|f| self.combine.iter().any(|n| n == f.name))
            .collect();
        for (i, a) in combined.iter().enumerate() {
            for b in &combined[i + 1..] {
                for la in a.levels.iter().skip(1) {
                    for lb in b.levels.iter().skip(1) {
                        let mut config = self.base.clone();
                        (la.apply)(&mut config);
                        (lb.apply)(&mut config);
                        cells.push(Cell {
                            factor: format!("{} × {}", a.name, b.name),
                            level: format!("{} + {}", la.name, lb.name),
                            dir: out.join("cells").join(format!(
                                "{}={}+{}={}",
                                a.name,
                                slug(&la.name),
                                b.name,
                                slug(&lb.name)
                            )),
                            grid: self.grid(config),
                        });
                    }
                }
            }
        }
        cells
    }
}

/// A mean with its 95 % confidence half-width (normal approximation, 1.96 standard errors).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Estimate {
    pub mean: f64,
    pub ci95: f64,
}

fn estimate(values: &[f64]) -> Estimate {
    let (mean, sem) = crate::experiment::stats::mean_and_sem(values);
    Estimate {
        mean,
        ci95: 1.96 * sem,
    }
}

/// Both evaluations of an iteration averaged, as the reproduction's report does.
fn both_group(r: &IterationRow) -> f64 {
    Evaluations::Both.group(r)
}

fn both_individual(r: &IterationRow) -> f64 {
    Evaluations::Both.individual(r)
}

/// One row of `sensitivity.csv`: a level and neighbourhood over its runs. Start = the first
/// iteration of the scenario's last phase (iteration 0 for the static scenario), end = mean
/// of the last [`FINAL_WINDOW`] iterations, both evaluations of an iteration
/// averaged (the report's default). Changes in % are of the mean curves; their confidence
/// half-widths come from the per-run differences, divided by the mean start.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LevelRow {
    pub factor: String,
    pub level: String,
    pub neighbourhood: String,
    pub runs: usize,
    pub individual_start: f64,
    pub individual_end: f64,
    pub individual_change_pct: f64,
    pub individual_change_pct_ci95: f64,
    pub group_start: f64,
    pub group_end: f64,
    pub group_change_pct: f64,
    pub group_change_pct_ci95: f64,
    pub final_average_group: f64,
    pub final_average_group_ci95: f64,
    pub best_found_group: f64,
    pub best_found_group_ci95: f64,
    /// Rank of this neighbourhood by final average group fitness within the level (1 best).
    pub rank: usize,
}

fn change(
    records: &[&RunRecord],
    start_iteration: usize,
    f: fn(&IterationRow) -> f64,
) -> (f64, f64, Estimate) {
    let per_run: Vec<(f64, f64)> = records
        .iter()
        .map(|r| {
            let n = r.iterations.len();
            let window = &r.iterations[n.saturating_sub(FINAL_WINDOW)..];
            let end = window.iter().map(f).sum::<f64>() / window.len().max(1) as f64;
            (f(&r.iterations[start_iteration.min(n - 1)]), end)
        })
        .collect();
    let start = estimate(&per_run.iter().map(|p| p.0).collect::<Vec<_>>()).mean;
    let end = estimate(&per_run.iter().map(|p| p.1).collect::<Vec<_>>()).mean;
    let diff = estimate(&per_run.iter().map(|p| p.1 - p.0).collect::<Vec<_>>());
    (
        start,
        end,
        Estimate {
            mean: 100.0 * (end - start) / start,
            ci95: 100.0 * diff.ci95 / start.abs(),
        },
    )
}

/// The rows of one cell, or `None` if some of its runs are not stored yet.
pub fn cell_rows(cell: &Cell) -> Option<Vec<LevelRow>> {
    let loaded = load_all(&cell.dir, &cell.grid);
    if !loaded.missing.is_empty() {
        return None;
    }
    // Adaptation within the last scenario phase: a change measured across a phase switch
    // would be the new targets', not the swarm's (iteration 0 for the static scenario).
    let start = cell.grid.scenarios[0]
        .phases
        .last()
        .map_or(0, |p| p.from_iteration);
    let mut rows: Vec<LevelRow> = cell
        .grid
        .neighbourhoods
        .iter()
        .enumerate()
        .map(|(n, nb)| {
            let records: Vec<&RunRecord> = loaded
                .records
                .iter()
                .filter(|(j, _)| j.neighbourhood == n)
                .map(|(_, r)| r)
                .collect();
            let (is, ie, ic) = change(&records, start, both_individual);
            let (gs, ge, gc) = change(&records, start, both_group);
            let finals: Vec<f64> = records.iter().map(|r| final_average_group(r)).collect();
            let best: Vec<f64> = records
                .iter()
                .map(|r| r.best_found.group_fitness_mean())
                .collect();
            let (fa, bf) = (estimate(&finals), estimate(&best));
            LevelRow {
                factor: cell.factor.clone(),
                level: cell.level.clone(),
                neighbourhood: nb.to_string(),
                runs: records.len(),
                individual_start: is,
                individual_end: ie,
                individual_change_pct: ic.mean,
                individual_change_pct_ci95: ic.ci95,
                group_start: gs,
                group_end: ge,
                group_change_pct: gc.mean,
                group_change_pct_ci95: gc.ci95,
                final_average_group: fa.mean,
                final_average_group_ci95: fa.ci95,
                best_found_group: bf.mean,
                best_found_group_ci95: bf.ci95,
                rank: 0,
            }
        })
        .collect();
    let mut order: Vec<usize> = (0..rows.len()).collect();
    order.sort_by(|&a, &b| {
        rows[b]
            .final_average_group
            .total_cmp(&rows[a].final_average_group)
    });
    for (rank, i) in order.into_iter().enumerate() {
        rows[i].rank = rank + 1;
    }
    Some(rows)
}

/// One point of a cell's mean curves (`curves.csv`): an iteration over the cell's runs of
/// one neighbourhood, both evaluations of the iteration averaged; ± are standard errors
/// over the runs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CurvePoint {
    pub factor: String,
    pub level: String,
    pub neighbourhood: String,
    pub iteration: usize,
    pub group_mean: f64,
    pub group_sem: f64,
    pub individual_mean: f64,
    pub individual_sem: f64,
    /// Robots with a result in the iteration, mean over the runs.
    pub robots_mean: f64,
}

/// The stored runs of `cell` by neighbourhood index and run, or `None` if some are missing.
fn records_by_job(cell: &Cell) -> Option<Vec<(crate::reproduction::grid::Job, RunRecord)>> {
    let loaded = load_all(&cell.dir, &cell.grid);
    loaded.missing.is_empty().then_some(loaded.records)
}

/// The mean curves of one cell, or `None` if some of its runs are not stored yet.
pub fn cell_curves(cell: &Cell) -> Option<Vec<CurvePoint>> {
    let records = records_by_job(cell)?;
    let mut points = Vec::new();
    for (n, nb) in cell.grid.neighbourhoods.iter().enumerate() {
        let runs: Vec<&RunRecord> = records
            .iter()
            .filter(|(j, _)| j.neighbourhood == n)
            .map(|(_, r)| r)
            .collect();
        let iterations = runs.iter().map(|r| r.iterations.len()).min().unwrap_or(0);
        for i in 0..iterations {
            let of = |f: &dyn Fn(&IterationRow) -> f64| {
                crate::experiment::stats::mean_and_sem(
                    &runs.iter().map(|r| f(&r.iterations[i])).collect::<Vec<_>>(),
                )
            };
            let (group_mean, group_sem) = of(&both_group);
            let (individual_mean, individual_sem) = of(&both_individual);
            points.push(CurvePoint {
                factor: cell.factor.clone(),
                level: cell.level.clone(),
                neighbourhood: nb.to_string(),
                iteration: i,
                group_mean,
                group_sem,
                individual_mean,
                individual_sem,
                robots_mean: of(&|r: &IterationRow| r.robots as f64).0,
            });
        }
    }
    Some(points)
}

/// A cell against another on the same seeds (`pairs.csv`): the mean of the per-run
/// differences (cell − against) of the final average group fitness (last
/// [`FINAL_WINDOW`] iterations) and of the best-found group fitness, with 95 % confidence
/// half-widths of the paired differences.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PairRow {
    pub factor: String,
    pub level: String,
    /// The cell compared with: `default`, or for a combination each of its one-factor cells.
    pub against: String,
    pub neighbourhood: String,
    pub runs: usize,
    pub final_average_group_diff: f64,
    pub final_average_group_diff_ci95: f64,
    pub best_found_group_diff: f64,
    pub best_found_group_diff_ci95: f64,
}

/// The mean group fitness of a run's last [`FINAL_WINDOW`] iterations, both evaluations.
fn final_average_group(r: &RunRecord) -> f64 {
    let w = &r.iterations[r.iterations.len().saturating_sub(FINAL_WINDOW)..];
    w.iter().map(both_group).sum::<f64>() / w.len().max(1) as f64
}

/// `cell` against `against`, run by run (the same job has the same seed in every cell), or
/// `None` if some runs of either are not stored yet.
pub fn paired(cell: &Cell, against: &Cell) -> Option<Vec<PairRow>> {
    let (a, b) = (records_by_job(cell)?, records_by_job(against)?);
    let rows = cell
        .grid
        .neighbourhoods
        .iter()
        .enumerate()
        .map(|(n, nb)| {
            let diffs: Vec<(f64, f64)> = a
                .iter()
                .filter(|(j, _)| j.neighbourhood == n)
                .filter_map(|(j, ra)| {
                    let (_, rb) = b.iter().find(|(k, _)| k == j)?;
                    Some((
                        final_average_group(ra) - final_average_group(rb),
                        ra.best_found.group_fitness_mean() - rb.best_found.group_fitness_mean(),
                    ))
                })
                .collect();
            let fa = estimate(&diffs.iter().map(|d| d.0).collect::<Vec<_>>());
            let bf = estimate(&diffs.iter().map(|d| d.1).collect::<Vec<_>>());
            PairRow {
                factor: cell.factor.clone(),
                level: cell.level.clone(),
                against: against.level.clone(),
                neighbourhood: nb.to_string(),
                runs: diffs.len(),
                final_average_group_diff: fa.mean,
                final_average_group_diff_ci95: fa.ci95,
                best_found_group_diff: bf.mean,
                best_found_group_diff_ci95: bf.ci95,
            }
        })
        .collect();
    Some(rows)
}

/// The comparisons of a study: every cell against the default; a combination also against
/// each of its one-factor cells (what the other factor changes given this one).
pub fn comparisons(cells: &[Cell]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    for (i, c) in cells.iter().enumerate().skip(1) {
        out.push((i, 0));
        if let Some((la, lb)) = c.level.split_once(" + ") {
            let (fa, fb) = c.factor.split_once(" × ").unwrap_or_default();
            for (f, l) in [(fa, la), (fb, lb)] {
                if let Some(k) = cells.iter().position(|p| p.factor == f && p.level == l) {
                    out.push((i, k));
                }
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A run whose group fitness is `group[i]` (both evaluations) at iteration `i`.
    fn run(group: &[u64]) -> RunRecord {
        let iterations: Vec<IterationRow> = group
            .iter()
            .enumerate()
            .map(|(i, &g)| {
                serde_json::from_value::<IterationRow>(serde_json::json!({
                    "iteration": i, "phase": 0, "targets": 3, "power": 10.0, "sim_time_s": 0.0,
                    "pbest_fitness_mean": 0.1, "pbest_fitness_sem": 0.0, "pbest_targets_found": g,
                    "new_fitness_mean": 0.1, "new_fitness_sem": 0.0, "new_targets_found": g,
                    "best_pbest_fitness": 0.1, "best_particle": 0, "step_size_m_mean": 0.5,
                    "rl_range_m_mean": 1.0, "cw_limit_rad_mean": 1.0, "ccw_limit_rad_mean": 1.0,
                    "rejected_samples": 0,
                    "robots": 50
                }))
                .unwrap()
            })
            .collect();
        serde_json::from_value(serde_json::json!({
            "scenario": "static", "neighbourhood": "ibest", "run": 0, "seed": 1,
            "config_digest": 0, "iterations": iterations, "wall_time_s": 0.0,
            "best_found": {"particle": 0,
                "params": serde_json::to_value(epuck_search::SearchParams::default()).unwrap(),
                "reevaluation_means": [0.1], "group_fitness": [1], "individual_fitness": 0.1}
        }))
        .unwrap()
    }

    #[test]
    fn changes_run_from_the_start_iteration_to_the_last_five() {
        // 10 iterations: 10 at the start, 40 at iteration 5, 20 over the last five.
        let a = run(&[10, 10, 10, 10, 10, 40, 20, 20, 20, 20]);
        let b = run(&[10, 10, 10, 10, 10, 40, 20, 20, 20, 20]);
        let records = [&a, &b];
        let (start, end, pct) = change(&records, 0, both_group);
        assert_eq!((start, end), (10.0, 24.0));
        assert!(
            (pct.mean - 140.0).abs() < 1e-9 && pct.ci95 == 0.0,
            "{pct:?}"
        );
        // From a later phase start (iteration 5): 40 → 24, a loss.
        let (start, _, pct) = change(&records, 5, both_group);
        assert_eq!(start, 40.0);
        assert!((pct.mean + 40.0).abs() < 1e-9, "{pct:?}");
    }

    #[test]
    fn every_level_changes_its_key_and_only_the_default_nothing() {
        let base = ExperimentConfig::default();
        for f in all_factors() {
            let mut first = base.clone();
            (f.levels[0].apply)(&mut first);
            assert_eq!(first, base, "{}: the first level is the default", f.name);
            for l in &f.levels[1..] {
                let mut c = base.clone();
                (l.apply)(&mut c);
                assert_ne!(c, base, "{} = {} changes nothing", f.name, l.name);
                c.validate().unwrap();
            }
        }
    }

    #[test]
    fn cells_share_the_default_and_have_distinct_dirs() {
        let spec = SensitivitySpec {
            master_seed: 3,
            runs: 2,
            scenario: Scenario::paper_static(),
            neighbourhoods: vec![Neighbourhood::IBEST],
            factors: vec!["turn".into(), "found_radius".into()],
            combine: vec!["turn".into(), "found_radius".into()],
            base: ExperimentConfig::default(),
            best_found: BestFoundSpec::default(),
        };
        spec.validate().unwrap();
        let cells = spec.cells(Path::new("/x"));
        let names: Vec<String> = cells
            .iter()
            .map(|c| c.dir.file_name().unwrap().to_string_lossy().into_owned())
            .collect();
        assert_eq!(
            names,
            [
                "default",
                "turn=overshoot",
                "found_radius=half",
                "found_radius=double",
                "turn=overshoot+found_radius=half",
                "turn=overshoot+found_radius=double"
            ]
        );
        // Every cell's grid survives the round trip through its `grid.json` (a resumed
        // study must recognise its own cells).
        let all = SensitivitySpec {
            factors: all_factors().iter().map(|f| f.name.to_string()).collect(),
            combine: all_factors().iter().map(|f| f.name.to_string()).collect(),
            ..spec.clone()
        };
        for c in all.cells(Path::new("/x")) {
            let back: GridSpec =
                serde_json::from_str(&serde_json::to_string(&c.grid).unwrap()).unwrap();
            assert_eq!(back, c.grid, "{}", c.dir.display());
        }
        // Every cell against the default; a combination also against its two parents.
        assert_eq!(
            comparisons(&cells),
            [
                (1, 0),
                (2, 0),
                (3, 0),
                (4, 0),
                (4, 1),
                (4, 2),
                (5, 0),
                (5, 1),
                (5, 3)
            ]
        );
        let mut expect = ExperimentConfig::default();
        expect.model.controller.turn = TurnPrecision::Overshoot;
        expect.world.emission.found_radius_m *= 2.0;
        assert_eq!(cells[5].grid.base, expect);
        // Same seeds in every cell: the grids differ only by their base configuration.
        let job = cells[0].grid.jobs()[1];
        for c in &cells {
            assert_eq!(c.grid.seed(job), cells[0].grid.seed(job));
        }
        let bad = SensitivitySpec {
            factors: vec!["colour".into()],
            ..spec
        };
        assert!(bad.validate().unwrap_err().to_string().contains("colour"));
    }
}
