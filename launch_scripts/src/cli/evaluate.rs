//! `swarm evaluate`: fixed search parameters, no adaptation, `M` evaluations; mean and
//! standard error of individual and group fitness.

use std::fs::{self, File};
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use clap::{ArgGroup, Args};
use epuck_interfaces::config::args::FixedExperimentArgs;
use epuck_interfaces::config::{ExperimentConfig, Strategy, StrategyParams};
use serde::Serialize;

use crate::analysis::statistics::MeanSem;
use crate::atomic::write_atomic;
use crate::experiment::fixed::{FixedEvaluations, MAX_EVALUATIONS, evaluate_fixed};
use crate::experiment::{Evaluation, RunRecorder};
use crate::provenance::{Tool, config_toml};

/// Default number of evaluations.
pub const DEFAULT_EVALUATIONS: usize = 10;

/// The most rows a parameter file may have (one per robot).
const MAX_PARAM_ROWS: usize = 100_000;

#[derive(Debug, Args)]
#[command(group(ArgGroup::new("parameters").required(true).args(["params", "normalised", "params_file"])))]
pub struct EvaluateArgs {
    /// The world the parameters run in (no PSO runs: no --iterations, no --neighbourhood).
    #[command(flatten)]
    pub experiment: FixedExperimentArgs,
    /// One parameter set for every robot, in physical units, in the strategy's order: for
    /// the chemotaxis STEP_SIZE_M,RL_RANGE_M,CW_LIMIT_RAD,CCW_LIMIT_RAD (e.g.
    /// 0.5,1.0,1.57,1.57), for the random walk STEP_SIZE_M, for the Lévy walk
    /// EXPONENT,SCALE_M. A leading `-` is a value (refused by the parameters' own check).
    #[arg(long, value_name = "S,RL,CW,CCW", value_parser = parse_values, allow_hyphen_values = true)]
    pub params: Option<Values>,
    /// One parameter set for every robot as a point of the PSO's normalised space
    /// ([0, 1] per component, scaled by the strategy's ranges).
    #[arg(long, value_name = "A,B,C,D", value_parser = parse_values, allow_hyphen_values = true)]
    pub normalised: Option<Values>,
    /// One parameter set per robot: a CSV file whose header names the strategy's
    /// parameters (step_size_m,rl_range_m,cw_limit_rad,ccw_limit_rad for the chemotaxis)
    /// and one row per robot.
    #[arg(long, value_name = "FILE")]
    pub params_file: Option<PathBuf>,
    /// Evaluations to run (consecutive, in one arena, as an adaptation's).
    #[arg(long, default_value_t = DEFAULT_EVALUATIONS)]
    pub evaluations: usize,
    /// Output directory [default: runs/evaluate-<scenario>-seed<seed>].
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Overwrite an existing evaluation in the output directory.
    #[arg(long)]
    pub force: bool,
    /// No progress bar, only the result.
    #[arg(long)]
    pub quiet: bool,
}

/// The most numbers `--params` and `--normalised` take (more than any strategy has).
const MAX_VALUES: usize = 64;

/// A flag's comma-separated numbers (one value to clap, not a list of them).
#[derive(Debug, Clone, PartialEq)]
pub struct Values(pub Vec<f64>);

fn parse_values(s: &str) -> Result<Values, String> {
    split_values(s).map(Values)
}

/// Comma-separated numbers. Their count and finiteness are checked against the strategy
/// (`StrategyParams::new`, `SearchSpace::scale`), whose errors name the parameter.
fn split_values(s: &str) -> Result<Vec<f64>, String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    if parts.len() > MAX_VALUES {
        return Err(format!("more than {MAX_VALUES} numbers"));
    }
    parts
        .iter()
        .enumerate()
        .map(|(i, p)| {
            p.parse::<f64>()
                .map_err(|e| format!("value {}: {p:?} is not a number ({e})", i + 1))
        })
        .collect()
}

/// The configuration's strategy and its parameters' names, for error messages.
fn strategy_names(strategy: Strategy) -> String {
    let names: Vec<&str> = strategy.params().iter().map(|p| p.name).collect();
    format!("strategy {} takes {}", strategy.name(), names.join(","))
}

/// Read a parameter file: a header naming the strategy's parameters in its order, one row
/// per robot; stops with an error naming the file and line.
fn read_params_file(path: &Path, config: &ExperimentConfig) -> Result<Vec<StrategyParams>> {
    let robots = config.world.robots;
    let strategy = config.model.controller.strategy;
    let mut reader = csv::Reader::from_path(path)
        .with_context(|| format!("reading parameter file {}", path.display()))?;
    let header = reader
        .headers()
        .with_context(|| format!("reading parameter file {}", path.display()))?;
    if !header.iter().eq(strategy.params().iter().map(|p| p.name)) {
        bail!(
            "{}: the header is {}, but {}",
            path.display(),
            header.iter().collect::<Vec<_>>().join(","),
            strategy_names(strategy)
        );
    }
    let mut out = Vec::new();
    for (i, row) in reader.records().enumerate() {
        let row = row.with_context(|| format!("{}: row {}", path.display(), i + 1))?;
        if out.len() >= robots.min(MAX_PARAM_ROWS) {
            bail!(
                "{}: more than {robots} rows; give one row per robot ({robots} robots)",
                path.display()
            );
        }
        // The header has the strategy's count of columns, so has every row (csv checks).
        let values = row
            .iter()
            .map(|field| field.trim().parse::<f64>())
            .collect::<Result<Vec<f64>, _>>()
            .map_err(|e| {
                anyhow::anyhow!("{}: row {}: not a number ({e})", path.display(), i + 1)
            })?;
        let p = StrategyParams::new(strategy, values)
            .and_then(|p| p.validate(&config.strategies).map(|()| p))
            .with_context(|| format!("{}: row {} (robot {i})", path.display(), i + 1))?;
        out.push(p);
    }
    if out.len() != robots {
        bail!(
            "{}: {} rows, expected one per robot ({robots})",
            path.display(),
            out.len()
        );
    }
    Ok(out)
}

/// `params.csv`: the strategy's parameter names, then one row per robot.
fn params_csv(all: &[StrategyParams]) -> Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    if let Some(first) = all.first() {
        w.write_record(first.strategy().params().iter().map(|p| p.name))?;
    }
    for p in all {
        w.serialize(p.values())?;
    }
    w.into_inner().context("finishing params.csv")
}

/// One row of `evaluations.csv`.
#[derive(Debug, Serialize)]
struct EvaluationRow {
    evaluation: usize,
    individual_fitness_mean: f64,
    individual_fitness_sem: f64,
    targets_found: u64,
    rejected_samples: u64,
}

/// `summary.json`.
#[derive(Debug, Serialize)]
struct EvaluateSummary<'a> {
    /// The code that ran ([`crate::provenance`]).
    tool: Tool,
    evaluations: usize,
    homogeneous: bool,
    /// Individual fitness: mean over robots per evaluation, then mean ± SEM over them.
    individual_fitness: MeanSem,
    /// Group fitness: targets found per evaluation, mean ± SEM.
    group_fitness: MeanSem,
    wall_time_s: f64,
    config: &'a ExperimentConfig,
}

/// The parameter sets `--params`, `--normalised` or `--params-file` name (one, or one per
/// robot), as the strategy's; not yet range-checked.
fn chosen_params(args: &EvaluateArgs, config: &ExperimentConfig) -> Result<Vec<StrategyParams>> {
    let strategy = config.model.controller.strategy;
    Ok(match (&args.params, &args.normalised, &args.params_file) {
        (Some(p), _, _) => vec![
            StrategyParams::new(strategy, p.0.clone())
                .with_context(|| format!("--params: {}", strategy_names(strategy)))?,
        ],
        (_, Some(n), _) => vec![
            config
                .search_space()
                .scale(&n.0)
                .with_context(|| format!("--normalised: {}", strategy_names(strategy)))?,
        ],
        (_, _, Some(path)) => read_params_file(path, config)?,
        _ => bail!("give --params, --normalised or --params-file"),
    })
}

pub fn evaluate(args: &EvaluateArgs) -> Result<()> {
    let config = args.experiment.load()?;
    if !(1..=MAX_EVALUATIONS).contains(&args.evaluations) {
        bail!(
            "--evaluations must be between 1 and {MAX_EVALUATIONS}, got {}",
            args.evaluations
        );
    }
    let params = chosen_params(args, &config)?;
    // Validated, and expanded to one set per robot, before anything is written.
    let all = crate::experiment::fixed::per_robot(&params, &config)?;
    let out = args.out.clone().unwrap_or_else(|| {
        Path::new("runs").join(format!(
            "evaluate-{}-seed{}",
            config.scenario.name, config.seed
        ))
    });
    let csv_path = out.join("evaluations.csv");
    if !args.force && (csv_path.exists() || out.join(RunRecorder::SUMMARY_JSON).exists()) {
        bail!(
            "{} already holds an evaluation; choose another --out or pass --force to overwrite it",
            out.display()
        );
    }
    fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    write_atomic(
        &out.join(RunRecorder::CONFIG_TOML),
        config_toml(&config).as_bytes(),
    )?;
    write_atomic(&out.join("params.csv"), &params_csv(&all)?)?;
    let file =
        File::create(&csv_path).with_context(|| format!("creating {}", csv_path.display()))?;
    let mut rows = csv::Writer::from_writer(BufWriter::new(file));

    let bar = crate::experiment::progress::bar(
        args.evaluations as u64,
        args.quiet,
        "{elapsed_precise} [{bar:30}] {pos}/{len} evaluations, ETA {eta}",
    );
    let started = Instant::now();
    let homogeneous = params.len() == 1;
    let result: FixedEvaluations = evaluate_fixed(
        config.clone(),
        &params,
        args.evaluations,
        |i, e: &Evaluation| {
            let (mean, sem) = e.individual_mean_sem();
            rows.serialize(EvaluationRow {
                evaluation: i,
                individual_fitness_mean: mean,
                individual_fitness_sem: sem,
                targets_found: e.targets_found,
                rejected_samples: e.rejected_samples,
            })?;
            rows.flush()
                .with_context(|| format!("writing {}", csv_path.display()))?;
            bar.inc(1);
            Ok(())
        },
    )?;
    bar.finish_and_clear();
    let summary = EvaluateSummary {
        tool: Tool::this_build(),
        evaluations: args.evaluations,
        homogeneous,
        individual_fitness: result.individual(),
        group_fitness: result.group(),
        wall_time_s: started.elapsed().as_secs_f64(),
        config: &config,
    };
    write_atomic(
        &out.join(RunRecorder::SUMMARY_JSON),
        &serde_json::to_vec_pretty(&summary)?,
    )?;
    println!(
        "{} evaluations of {} robots ({}, {}): individual fitness {:.4} ± {:.4}, group fitness \
         {:.2} ± {:.2} targets found per evaluation (mean ± standard error); results in {}",
        args.evaluations,
        config.world.robots,
        config.scenario.name,
        if homogeneous {
            "one parameter set for all"
        } else {
            "one parameter set per robot"
        },
        summary.individual_fitness.mean,
        summary.individual_fitness.sem,
        summary.group_fitness.mean,
        summary.group_fitness.sem,
        out.display()
    );
    Ok(())
}
