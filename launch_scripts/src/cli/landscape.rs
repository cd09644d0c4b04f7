//! `swarm landscape`: the fitness of fixed homogeneous parameters over a grid of the four
//! parameters ([`crate::study::landscape`]).

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use clap::Args;
use epuck_interfaces::config::StrategyParams;
use epuck_interfaces::config::args::FixedExperimentArgs;

use crate::analysis::files::BEST_FOUND_CSV;
use crate::reproduction::grid::Shard;
use crate::study::landscape::{
    DEFAULT_EVALUATIONS, DEFAULT_LEVELS, LandscapeSpec, Reduce, load_all, run_landscape,
    write_outputs,
};

#[derive(Debug, Args)]
pub struct LandscapeArgs {
    /// The world every point runs in (no PSO runs: no --iterations, no --neighbourhood).
    #[command(flatten)]
    pub experiment: FixedExperimentArgs,
    /// Levels per parameter, evenly spaced over the normalised [0, 1] (levels⁴ points).
    #[arg(long, default_value_t = DEFAULT_LEVELS)]
    pub levels: usize,
    /// Evaluations per point.
    #[arg(long, default_value_t = DEFAULT_EVALUATIONS)]
    pub evaluations: usize,
    /// Output directory (resumable: rerun the same command to continue).
    #[arg(long, default_value = "runs/landscape", value_name = "DIR")]
    pub out: PathBuf,
    /// Worker threads (0: one per core). Results do not depend on it.
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Run only shard K of N (chunks c with c mod N = K − 1); the outputs are written by
    /// the command that finds every chunk stored.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<Shard>,
    /// How a heat-map cell summarises the two parameters it does not show.
    #[arg(long, value_enum, default_value_t = Reduce::Max)]
    pub reduce: Reduce,
    /// A `swarm reproduce` directory: the best-found solutions of its runs of the same
    /// scenario (its best_found.csv) are drawn over the heat maps.
    #[arg(long, value_name = "DIR")]
    pub overlay: Option<PathBuf>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

static STOP: AtomicBool = AtomicBool::new(false);

/// The best-found solutions of a reproduction's runs of this landscape's scenario (its
/// `best_found.csv`, whose columns name the strategy's parameters), in this landscape's
/// normalised coordinates.
fn overlay_points(dir: &Path, spec: &LandscapeSpec) -> Result<Vec<Vec<f64>>> {
    let path = dir.join(BEST_FOUND_CSV);
    let mut reader = csv::Reader::from_path(&path).with_context(|| {
        format!(
            "reading {} (is {} an aggregated `swarm reproduce` output?)",
            path.display(),
            dir.display()
        )
    })?;
    let header = reader
        .headers()
        .with_context(|| format!("reading {}", path.display()))?
        .clone();
    let space = spec.base.search_space();
    let column = |name: &str| {
        header.iter().position(|h| h == name).with_context(|| {
            format!(
                "{} has no column {name} (the landscape's strategy is {})",
                path.display(),
                space.strategy().name()
            )
        })
    };
    let scenario = column("scenario")?;
    let columns: Vec<usize> = space.names().map(column).collect::<Result<_>>()?;
    let mut out = Vec::new();
    for (i, row) in reader.records().enumerate() {
        let row = row.with_context(|| format!("{}: row {}", path.display(), i + 1))?;
        if row.get(scenario) != Some(spec.base.scenario.name.as_str()) {
            continue;
        }
        let values = columns
            .iter()
            .map(|&c| {
                row.get(c)
                    .unwrap_or_default()
                    .parse::<f64>()
                    .with_context(|| format!("{}: row {}: not a number", path.display(), i + 1))
            })
            .collect::<Result<Vec<f64>>>()?;
        let p = StrategyParams::new(space.strategy(), values)
            .with_context(|| format!("{}: row {}", path.display(), i + 1))?;
        out.push(space.normalise(&p));
    }
    if out.is_empty() {
        bail!(
            "{} has no run of scenario {:?} to overlay",
            path.display(),
            spec.base.scenario.name
        );
    }
    Ok(out)
}

pub fn landscape(args: &LandscapeArgs) -> Result<()> {
    let spec = LandscapeSpec {
        levels: args.levels,
        evaluations: args.evaluations,
        base: args.experiment.load()?,
    };
    spec.validate()?;
    let overlay = match &args.overlay {
        Some(dir) => overlay_points(dir, &spec)?,
        None => Vec::new(),
    };
    let shard = args.shard.unwrap_or_default();
    epuck_interfaces::dds::on_interrupt("swarm landscape", || {
        STOP.store(true, Ordering::SeqCst);
        eprintln!("\nstopping: finished chunks are stored; rerun the same command to continue");
    });
    let mine = (0..spec.chunks())
        .filter(|c| c % shard.count == shard.index)
        .count();
    let bar = crate::experiment::progress::bar(
        (mine * spec.levels * spec.levels) as u64,
        args.quiet,
        "{elapsed_precise} [{bar:30}] {pos}/{len} points, {per_sec}, ETA {eta_precise}",
    );
    let started = Instant::now();
    let done = run_landscape(&args.out, &spec, shard, args.threads, &STOP, &|| bar.inc(1))?;
    bar.finish_and_clear();
    println!(
        "{} chunks of {} points evaluated now in {:.1} s, {} were already stored, {} left in this shard",
        done.completed,
        spec.levels * spec.levels,
        started.elapsed().as_secs_f64(),
        done.already_stored,
        done.remaining
    );
    if STOP.load(Ordering::SeqCst) && done.remaining > 0 {
        eprintln!("interrupted; rerun the same command to continue");
        std::process::exit(130);
    }
    match load_all(&args.out, &spec) {
        Ok(points) => {
            let s = write_outputs(&args.out, &spec, &points, args.reduce, &overlay)?;
            let show = |o: &crate::study::landscape::Optimum| {
                format!(
                    "{}: individual {:.4}, group {:.1}",
                    o.params, o.individual.mean, o.group.mean
                )
            };
            println!("best individual fitness at {}", show(&s.best_individual));
            println!("best group fitness at {}", show(&s.best_group));
            println!(
                "rank correlation of individual and group fitness over {} points: {:.3} (Pearson {:.3}); \
                 landscape.csv, landscape.json and figures/ in {}",
                s.points,
                s.spearman_individual_group,
                s.pearson_individual_group,
                args.out.display()
            );
        }
        Err(missing) => println!(
            "{} chunks of other shards are not stored yet; rerun without --shard (or run the missing shards) to write the outputs",
            missing.len()
        ),
    }
    Ok(())
}
