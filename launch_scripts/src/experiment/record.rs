//! What a run leaves on disk: one CSV row per iteration, flushed as soon as the iteration
//! ends, and a JSON summary rewritten atomically after every iteration, so a crash loses at
//! most the iteration in progress and never leaves a half-written summary.

use std::fs::{self, File};
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use epuck_interfaces::config::StrategyParams;
use serde::{Deserialize, Serialize};

use super::adaptation::IterationOutcome;
use crate::analysis::statistics::mean_and_sem;
use crate::atomic::write_atomic;
use crate::provenance::{Tool, config_toml};
use epuck_interfaces::config::ExperimentConfig;

/// One row of `iterations.csv`. Both evaluations of the iteration are reported; the
/// paper's curves (Fig. 2, 4) do not say which one they plot, see the README.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IterationRow {
    pub iteration: usize,
    pub phase: usize,
    pub targets: usize,
    pub power: f64,
    pub sim_time_s: f64,
    /// Individual fitness of the personal-best re-evaluation: mean and standard error over
    /// the robots.
    pub pbest_fitness_mean: f64,
    pub pbest_fitness_sem: f64,
    /// Group fitness (targets found) of the personal-best re-evaluation.
    pub pbest_targets_found: u64,
    pub new_fitness_mean: f64,
    pub new_fitness_sem: f64,
    pub new_targets_found: u64,
    /// The best running-mean personal-best fitness in the swarm after this iteration.
    pub best_pbest_fitness: f64,
    pub best_particle: usize,
    /// Mean over robots of each of the strategy's parameters run in the new-position
    /// evaluation, in the strategy's order (CSV columns `<name>_mean`, e.g.
    /// `step_size_m_mean` … `ccw_limit_rad_mean` for the chemotaxis).
    pub param_means: Vec<f64>,
    /// Non-finite intensity samples rejected by the fitness meters in both evaluations.
    pub rejected_samples: u64,
    /// Robots whose results this row holds: every robot in process; over DDS the robots
    /// whose particle state for the iteration arrived (fewer when robots were lost).
    pub robots: usize,
}

impl IterationRow {
    pub fn new(outcome: &IterationOutcome, config: &ExperimentConfig) -> Self {
        let (pbest_fitness_mean, pbest_fitness_sem) = outcome.personal_best.individual_mean_sem();
        let (new_fitness_mean, new_fitness_sem) = outcome.new_position.individual_mean_sem();
        let phase = &config.scenario.phases[outcome.phase];
        let dimension = config.search_space().len();
        let param_means = (0..dimension)
            .map(|k| {
                let column: Vec<f64> = outcome
                    .new_position_params
                    .iter()
                    .map(|p| p.values().get(k).copied().unwrap_or(f64::NAN))
                    .collect();
                mean_and_sem(&column).0
            })
            .collect();
        Self {
            iteration: outcome.iteration,
            phase: outcome.phase,
            targets: phase.targets,
            power: phase.power,
            sim_time_s: outcome.sim_time_s,
            pbest_fitness_mean,
            pbest_fitness_sem,
            pbest_targets_found: outcome.personal_best.targets_found,
            new_fitness_mean,
            new_fitness_sem,
            new_targets_found: outcome.new_position.targets_found,
            best_pbest_fitness: outcome.best_personal_best_fitness,
            best_particle: outcome.best_particle,
            param_means,
            rejected_samples: outcome.personal_best.rejected_samples
                + outcome.new_position.rejected_samples,
            robots: outcome.robots,
        }
    }
}

/// The columns of `iterations.csv` before the parameter means.
const COLUMNS_BEFORE_PARAMS: [&str; 13] = [
    "iteration",
    "phase",
    "targets",
    "power",
    "sim_time_s",
    "pbest_fitness_mean",
    "pbest_fitness_sem",
    "pbest_targets_found",
    "new_fitness_mean",
    "new_fitness_sem",
    "new_targets_found",
    "best_pbest_fitness",
    "best_particle",
];
/// The columns after them.
const COLUMNS_AFTER_PARAMS: [&str; 2] = ["rejected_samples", "robots"];

impl IterationRow {
    /// The header of `iterations.csv` (and of the row part of `runs.csv`) for a run whose
    /// strategy has the parameters `names`: the fixed columns, one `<name>_mean` per
    /// parameter, then `rejected_samples` and `robots`.
    pub fn csv_header<'a>(names: impl IntoIterator<Item = &'a str>) -> Vec<String> {
        COLUMNS_BEFORE_PARAMS
            .iter()
            .map(|c| c.to_string())
            .chain(names.into_iter().map(|n| format!("{n}_mean")))
            .chain(COLUMNS_AFTER_PARAMS.iter().map(|c| c.to_string()))
            .collect()
    }

    /// Rows from a CSV written by [`write_csv`]: columns found by name, every column that is
    /// not a fixed one a parameter mean, in order.
    pub fn read_csv<R: std::io::Read>(reader: R) -> Result<Vec<Self>> {
        let mut r = csv::Reader::from_reader(reader);
        let header = r.headers()?.clone();
        let column = |name: &str| {
            header
                .iter()
                .position(|h| h == name)
                .with_context(|| format!("no column {name}"))
        };
        let fixed: Vec<usize> = COLUMNS_BEFORE_PARAMS
            .iter()
            .chain(&COLUMNS_AFTER_PARAMS)
            .map(|c| column(c))
            .collect::<Result<_>>()?;
        let params: Vec<usize> = (0..header.len()).filter(|i| !fixed.contains(i)).collect();
        let mut rows = Vec::new();
        for (line, record) in r.records().enumerate() {
            let record = record?;
            let field = |i: usize| record.get(i).unwrap_or_default();
            let num = |i: usize| -> Result<f64> {
                field(i).parse::<f64>().with_context(|| {
                    format!(
                        "row {}: column {} is not a number",
                        line + 1,
                        header.get(i).unwrap_or_default()
                    )
                })
            };
            let int = |i: usize| -> Result<u64> {
                field(i).parse::<u64>().with_context(|| {
                    format!(
                        "row {}: column {} is not a count",
                        line + 1,
                        header.get(i).unwrap_or_default()
                    )
                })
            };
            rows.push(Self {
                iteration: int(fixed[0])? as usize,
                phase: int(fixed[1])? as usize,
                targets: int(fixed[2])? as usize,
                power: num(fixed[3])?,
                sim_time_s: num(fixed[4])?,
                pbest_fitness_mean: num(fixed[5])?,
                pbest_fitness_sem: num(fixed[6])?,
                pbest_targets_found: int(fixed[7])?,
                new_fitness_mean: num(fixed[8])?,
                new_fitness_sem: num(fixed[9])?,
                new_targets_found: int(fixed[10])?,
                best_pbest_fitness: num(fixed[11])?,
                best_particle: int(fixed[12])? as usize,
                param_means: params.iter().map(|&i| num(i)).collect::<Result<_>>()?,
                rejected_samples: int(fixed[13])?,
                robots: int(fixed[14])? as usize,
            });
        }
        Ok(rows)
    }
}

/// Write `rows` as CSV under the header of [`IterationRow::csv_header`] for `names`.
pub fn write_csv<'a, W: std::io::Write>(
    csv: &mut csv::Writer<W>,
    names: impl IntoIterator<Item = &'a str>,
    rows: &[IterationRow],
) -> Result<()> {
    csv.write_record(IterationRow::csv_header(names))?;
    for row in rows {
        csv.serialize(row)?;
    }
    Ok(())
}

/// The best particle at the end of a run (or at the last completed iteration).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BestParticle {
    pub index: usize,
    /// Normalised personal best as stored (may lie outside [0, 1]).
    pub personal_best: Vec<f64>,
    /// What the robot runs: clamped and scaled.
    pub params: StrategyParams,
    pub fitness: f64,
    pub evaluations: u32,
}

/// `summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// The code that ran ([`crate::provenance`]).
    pub tool: Tool,
    pub config: ExperimentConfig,
    pub completed_iterations: usize,
    pub complete: bool,
    pub wall_time_s: f64,
    pub best_particle: Option<BestParticle>,
    /// The error that stopped the run, if any.
    pub error: Option<String>,
}

impl Summary {
    /// The summary of a run of this build that has not completed an iteration yet.
    pub fn started(config: &ExperimentConfig) -> Self {
        Self {
            tool: Tool::this_build(),
            config: config.clone(),
            completed_iterations: 0,
            complete: false,
            wall_time_s: 0.0,
            best_particle: None,
            error: None,
        }
    }
}

/// The files of one run directory.
pub struct RunRecorder {
    dir: PathBuf,
    csv: csv::Writer<BufWriter<File>>,
    /// The header, until the first row writes it (an empty file until then).
    header: Option<Vec<String>>,
}

impl RunRecorder {
    pub const ITERATIONS_CSV: &'static str = "iterations.csv";
    pub const SUMMARY_JSON: &'static str = "summary.json";
    pub const CONFIG_TOML: &'static str = "config.toml";
    /// The run's fitness over its iterations ([`crate::analysis::run_plot`]).
    pub const FITNESS_PNG: &'static str = "fitness.png";
    pub const FITNESS_SVG: &'static str = "fitness.svg";

    /// What a run leaves in its directory (`swarm adapt`'s files, the fitness plot, and
    /// `swarm launch`'s `launch.json` and `logs/`): removed before a run is overwritten, so no file of the
    /// old run survives beside the new one. Nothing else in the directory is touched.
    pub const RUN_FILES: [&'static str; 7] = [
        Self::ITERATIONS_CSV,
        Self::SUMMARY_JSON,
        Self::CONFIG_TOML,
        "launch.json",
        "logs",
        Self::FITNESS_PNG,
        Self::FITNESS_SVG,
    ];

    /// Create `dir` (and parents) and start a run there. Refuses a directory that already
    /// holds a run unless `overwrite`, which first removes the old run's
    /// [`RUN_FILES`](Self::RUN_FILES).
    pub fn create(dir: &Path, config: &ExperimentConfig, overwrite: bool) -> Result<Self> {
        let csv_path = dir.join(Self::ITERATIONS_CSV);
        if !overwrite && (csv_path.exists() || dir.join(Self::SUMMARY_JSON).exists()) {
            anyhow::bail!(
                "{} already holds a run; choose another --out or pass --force to overwrite it",
                dir.display()
            );
        }
        if overwrite {
            for name in Self::RUN_FILES {
                let path = dir.join(name);
                let removed = if path.is_dir() {
                    fs::remove_dir_all(&path)
                } else {
                    fs::remove_file(&path)
                };
                match removed {
                    Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                        return Err(anyhow::Error::new(e)
                            .context(format!("removing the old run's {}", path.display())));
                    }
                    _ => {}
                }
            }
        }
        fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        write_atomic(&dir.join(Self::CONFIG_TOML), config_toml(config).as_bytes())?;
        let file =
            File::create(&csv_path).with_context(|| format!("creating {}", csv_path.display()))?;
        Ok(Self {
            dir: dir.to_path_buf(),
            csv: csv::WriterBuilder::new()
                .has_headers(false)
                .from_writer(BufWriter::new(file)),
            header: Some(IterationRow::csv_header(config.search_space().names())),
        })
    }

    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Append one iteration and flush it to the file.
    pub fn append(&mut self, row: &IterationRow) -> Result<()> {
        if let Some(header) = self.header.take() {
            self.csv.write_record(header)?;
        }
        self.csv.serialize(row)?;
        self.csv.flush()?;
        Ok(())
    }

    /// Rewrite the summary (atomically).
    pub fn write_summary(&self, summary: &Summary) -> Result<()> {
        let json = serde_json::to_vec_pretty(summary)?;
        write_atomic(&self.dir.join(Self::SUMMARY_JSON), &json)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(param_means: Vec<f64>) -> IterationRow {
        IterationRow {
            iteration: 3,
            phase: 1,
            targets: 10,
            power: 10.0,
            sim_time_s: 960.0,
            pbest_fitness_mean: 0.25,
            pbest_fitness_sem: 0.01,
            pbest_targets_found: 2,
            new_fitness_mean: 0.3,
            new_fitness_sem: 0.02,
            new_targets_found: 1,
            best_pbest_fitness: 0.5,
            best_particle: 7,
            param_means,
            rejected_samples: 0,
            robots: 50,
        }
    }

    /// The chemotaxis' `iterations.csv` keeps the columns it always had; another strategy's
    /// names its own; both read back as written.
    #[test]
    fn the_csv_names_the_strategys_parameters_and_reads_back() {
        let chemotaxis = ExperimentConfig::default().search_space();
        assert_eq!(
            IterationRow::csv_header(chemotaxis.names()).join(","),
            "iteration,phase,targets,power,sim_time_s,pbest_fitness_mean,pbest_fitness_sem,\
             pbest_targets_found,new_fitness_mean,new_fitness_sem,new_targets_found,\
             best_pbest_fitness,best_particle,step_size_m_mean,rl_range_m_mean,\
             cw_limit_rad_mean,ccw_limit_rad_mean,rejected_samples,robots"
        );
        for (names, means) in [
            (
                chemotaxis.names().collect::<Vec<_>>(),
                vec![0.5, 1.0, 0.25, 3.0],
            ),
            (vec!["exponent", "scale_m"], vec![2.0, 0.1]),
        ] {
            let rows = vec![row(means.clone()), row(means)];
            let mut w = csv::WriterBuilder::new()
                .has_headers(false)
                .from_writer(Vec::new());
            write_csv(&mut w, names.iter().copied(), &rows).unwrap();
            let bytes = w.into_inner().unwrap();
            let text = String::from_utf8(bytes.clone()).unwrap();
            assert!(text.contains(&format!("{}_mean", names[0])), "{text}");
            assert_eq!(IterationRow::read_csv(&bytes[..]).unwrap(), rows);
        }
        let e = IterationRow::read_csv(&b"iteration,phase\n1,2\n"[..]).unwrap_err();
        assert!(e.to_string().contains("no column targets"), "{e}");
    }

    #[test]
    fn force_removes_every_file_of_the_old_run_and_nothing_else() {
        let dir = tempfile::tempdir().unwrap();
        let run = dir.path();
        for f in ["iterations.csv", "summary.json", "launch.json", "notes.txt"] {
            fs::write(run.join(f), b"old").unwrap();
        }
        fs::create_dir(run.join("logs")).unwrap();
        fs::write(run.join("logs/robot_0.log"), b"old").unwrap();
        let config = ExperimentConfig::default();
        assert!(RunRecorder::create(run, &config, false).is_err());
        RunRecorder::create(run, &config, true).unwrap();
        let mut left: Vec<_> = fs::read_dir(run)
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .collect();
        left.sort();
        assert_eq!(left, ["config.toml", "iterations.csv", "notes.txt"]);
        assert_eq!(fs::read_to_string(run.join("iterations.csv")).unwrap(), "");
    }
}
