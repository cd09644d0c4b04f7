//! The fitness landscape (issue #9, the paper's outlook "the parameter landscape of final
//! solutions"): a full grid over the four parameters in the PSO's normalised space, every
//! robot running the same parameters (homogeneous), `M` evaluations per point, both
//! fitness measures.
//!
//! Every point runs in the same world (the base configuration's seed: same placement, same
//! targets, same noise streams): common random numbers, so two points differ by their
//! parameters and not by the luck of their arenas. The points are stored in chunks (one per
//! (step, range) pair of levels, written atomically when done), so a run is resumable and
//! shardable (`--shard K/N` takes chunks `c` with `c mod N = K − 1`), and the results do
//! not depend on the thread count.

use std::fs;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use anyhow::{Context, Result, bail};
use epuck_interfaces::config::{ExperimentConfig, StrategyParams};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::analysis::statistics::{MeanSem, pearson, spearman};
use crate::atomic::write_atomic;
use crate::experiment::fixed::evaluate_fixed;
use crate::reproduction::grid::{Shard, fnv1a};

/// Levels per dimension by default (6⁴ = 1296 points).
pub const DEFAULT_LEVELS: usize = 6;
/// Evaluations per point by default.
pub const DEFAULT_EVALUATIONS: usize = 4;
/// Bounds checked before anything is allocated: 16 levels, and at most 65 536 points
/// (16⁴) whatever the strategy's dimension.
pub const MAX_LEVELS: usize = 16;
pub const MAX_POINTS: usize = 65_536;
pub const MAX_EVALUATIONS: usize = 1000;

pub const SPEC_JSON: &str = "landscape-spec.json";
pub const LANDSCAPE_CSV: &str = "landscape.csv";
pub const LANDSCAPE_JSON: &str = "landscape.json";

/// What defines a landscape; stored in its directory, a resumed or sharded run must
/// present the same one.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LandscapeSpec {
    /// Levels per dimension, evenly spaced over [0, 1] (both ends included).
    pub levels: usize,
    /// Evaluations per point (consecutive, in one arena, as an adaptation's).
    pub evaluations: usize,
    /// The world, controller, ranges and seed of every point.
    pub base: ExperimentConfig,
}

impl LandscapeSpec {
    pub fn validate(&self) -> Result<()> {
        if !(2..=MAX_LEVELS).contains(&self.levels) {
            bail!(
                "levels must be between 2 and {MAX_LEVELS}, got {}",
                self.levels
            );
        }
        if !(1..=MAX_EVALUATIONS).contains(&self.evaluations) {
            bail!(
                "evaluations per point must be between 1 and {MAX_EVALUATIONS}, got {}",
                self.evaluations
            );
        }
        self.base.validate()?;
        let d = self.dimensions();
        if self.points_checked().is_none_or(|p| p > MAX_POINTS) {
            bail!(
                "{} levels over the {d} parameters of strategy {} is more than {MAX_POINTS} points; use fewer levels",
                self.levels,
                self.base.model.controller.strategy.name()
            );
        }
        Ok(())
    }

    /// The strategy's number of parameters: the grid's dimension.
    pub fn dimensions(&self) -> usize {
        self.base.search_space().len()
    }

    fn points_checked(&self) -> Option<usize> {
        self.levels
            .checked_pow(u32::try_from(self.dimensions()).ok()?)
    }

    /// `levels^dimensions` (call after [`validate`](Self::validate)).
    pub fn points(&self) -> usize {
        self.points_checked().unwrap_or(usize::MAX)
    }

    /// Dimensions that make a chunk: a chunk is one combination of the first (up to) two
    /// parameters' levels (for the chemotaxis a (step, range) pair).
    fn chunk_dimensions(&self) -> usize {
        self.dimensions().min(2)
    }

    /// Chunks, `points_per_chunk` points each.
    pub fn chunks(&self) -> usize {
        self.levels.pow(self.chunk_dimensions() as u32)
    }

    pub fn points_per_chunk(&self) -> usize {
        self.levels
            .pow((self.dimensions() - self.chunk_dimensions()) as u32)
    }

    /// The normalised level value `k / (levels − 1)`.
    pub fn level(&self, k: usize) -> f64 {
        k as f64 / (self.levels - 1) as f64
    }

    /// Point `p`'s level indices, the first parameter slowest, the last fastest.
    pub fn indices(&self, p: usize) -> Vec<usize> {
        let l = self.levels;
        let d = self.dimensions();
        let mut out = vec![0; d];
        let mut rest = p;
        for k in (0..d).rev() {
            out[k] = rest % l;
            rest /= l;
        }
        out
    }

    pub fn normalised(&self, p: usize) -> Vec<f64> {
        self.indices(p).into_iter().map(|k| self.level(k)).collect()
    }

    fn digest(&self) -> u64 {
        fnv1a(&serde_json::to_vec(self).expect("a spec serialises"))
    }

    fn chunk_path(dir: &Path, chunk: usize) -> PathBuf {
        dir.join("points").join(format!("chunk-{chunk:04}.json"))
    }
}

/// One point's measurements.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PointResult {
    pub point: usize,
    pub normalised: Vec<f64>,
    pub params: StrategyParams,
    /// Individual fitness of each evaluation (mean over robots).
    pub individual: Vec<f64>,
    /// Targets found in each evaluation.
    pub group: Vec<u64>,
}

impl PointResult {
    pub fn individual_stats(&self) -> MeanSem {
        MeanSem::of(&self.individual)
    }
    pub fn group_stats(&self) -> MeanSem {
        MeanSem::of(&self.group.iter().map(|&g| g as f64).collect::<Vec<_>>())
    }
}

#[derive(Debug, Serialize, Deserialize)]
struct Chunk {
    digest: u64,
    chunk: usize,
    points: Vec<PointResult>,
}

fn evaluate_point(spec: &LandscapeSpec, p: usize) -> Result<PointResult> {
    let normalised = spec.normalised(p);
    let params = spec.base.search_space().scale(&normalised)?;
    let fixed = evaluate_fixed(
        spec.base.clone(),
        std::slice::from_ref(&params),
        spec.evaluations,
        |_, _| Ok(()),
    )
    .with_context(|| format!("landscape point {p} ({normalised:?})"))?;
    Ok(PointResult {
        point: p,
        normalised,
        params,
        individual: fixed
            .evaluations
            .iter()
            .map(|e| e.individual_mean_sem().0)
            .collect(),
        group: fixed.evaluations.iter().map(|e| e.targets_found).collect(),
    })
}

fn load_chunk(spec: &LandscapeSpec, dir: &Path, chunk: usize) -> Option<Vec<PointResult>> {
    let bytes = fs::read(LandscapeSpec::chunk_path(dir, chunk)).ok()?;
    let c: Chunk = serde_json::from_slice(&bytes).ok()?;
    let per = spec.points_per_chunk();
    (c.digest == spec.digest()
        && c.chunk == chunk
        && c.points.len() == per
        && c.points
            .iter()
            .enumerate()
            .all(|(i, r)| r.point == chunk * per + i && r.individual.len() == spec.evaluations))
    .then_some(c.points)
}

/// Write the spec into `dir`, or check that the stored one is the same.
pub fn prepare_dir(dir: &Path, spec: &LandscapeSpec) -> Result<()> {
    crate::provenance::store_or_check_spec(
        dir,
        SPEC_JSON,
        spec,
        "landscape",
        "landscape (levels, evaluations or configuration); use another --out",
    )?;
    fs::create_dir_all(dir.join("points")).with_context(|| format!("creating {}", dir.display()))
}

/// How a call to [`run_landscape`] ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LandscapeProgress {
    pub already_stored: usize,
    pub completed: usize,
    pub remaining: usize,
}

/// Evaluate every missing chunk of `shard` with `threads` workers (0: one per core);
/// `on_point` is called after each point (progress). Stops between points once `stop`.
pub fn run_landscape(
    dir: &Path,
    spec: &LandscapeSpec,
    shard: Shard,
    threads: usize,
    stop: &AtomicBool,
    on_point: &(dyn Fn() + Sync),
) -> Result<LandscapeProgress> {
    spec.validate()?;
    prepare_dir(dir, spec)?;
    let mine: Vec<usize> = (0..spec.chunks())
        .filter(|c| c % shard.count == shard.index)
        .collect();
    let pending: Vec<usize> = mine
        .iter()
        .copied()
        .filter(|&c| load_chunk(spec, dir, c).is_none())
        .collect();
    let per = spec.points_per_chunk();
    let completed = AtomicUsize::new(0);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .context("starting worker threads")?;
    pool.install(|| {
        pending.par_iter().try_for_each(|&chunk| -> Result<()> {
            let mut points = Vec::with_capacity(per);
            for p in chunk * per..(chunk + 1) * per {
                if stop.load(Ordering::Relaxed) {
                    return Ok(());
                }
                points.push(evaluate_point(spec, p)?);
                on_point();
            }
            let record = Chunk {
                digest: spec.digest(),
                chunk,
                points,
            };
            write_atomic(
                &LandscapeSpec::chunk_path(dir, chunk),
                &serde_json::to_vec(&record)?,
            )?;
            completed.fetch_add(1, Ordering::Relaxed);
            Ok(())
        })
    })?;
    let completed = completed.into_inner();
    Ok(LandscapeProgress {
        already_stored: mine.len() - pending.len(),
        completed,
        remaining: pending.len() - completed,
    })
}

/// The chunks stored and current (what a resumed or sharded run will not evaluate again).
pub fn stored_chunks(dir: &Path, spec: &LandscapeSpec) -> Vec<usize> {
    (0..spec.chunks())
        .filter(|&c| load_chunk(spec, dir, c).is_some())
        .collect()
}

/// Every point, if every chunk is stored; else the missing chunks.
pub fn load_all(dir: &Path, spec: &LandscapeSpec) -> Result<Vec<PointResult>, Vec<usize>> {
    let mut points = Vec::with_capacity(spec.points());
    let mut missing = Vec::new();
    for c in 0..spec.chunks() {
        match load_chunk(spec, dir, c) {
            Some(p) => points.extend(p),
            None => missing.push(c),
        }
    }
    if missing.is_empty() {
        Ok(points)
    } else {
        Err(missing)
    }
}

/// Where a measure peaks, and what the other measure is there.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Optimum {
    pub point: usize,
    pub normalised: Vec<f64>,
    pub params: StrategyParams,
    pub individual: MeanSem,
    pub group: MeanSem,
}

/// `landscape.json`: the optima and the alignment of the two measures (§5: "the
/// individual and group fitness metrics are well-aligned").
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LandscapeSummary {
    pub points: usize,
    pub evaluations_per_point: usize,
    pub best_individual: Optimum,
    pub best_group: Optimum,
    /// Spearman's rank correlation of the points' mean individual and mean group fitness.
    pub spearman_individual_group: f64,
    /// Pearson's correlation of the same means.
    pub pearson_individual_group: f64,
}

fn optimum(points: &[PointResult], key: impl Fn(&PointResult) -> f64) -> Optimum {
    // Highest mean; ties to the lowest index (deterministic).
    let best = points
        .iter()
        .fold(&points[0], |b, p| if key(p) > key(b) { p } else { b });
    Optimum {
        point: best.point,
        normalised: best.normalised.clone(),
        params: best.params.clone(),
        individual: best.individual_stats(),
        group: best.group_stats(),
    }
}

pub fn summarise(spec: &LandscapeSpec, points: &[PointResult]) -> LandscapeSummary {
    let ind: Vec<f64> = points.iter().map(|p| p.individual_stats().mean).collect();
    let grp: Vec<f64> = points.iter().map(|p| p.group_stats().mean).collect();
    LandscapeSummary {
        points: points.len(),
        evaluations_per_point: spec.evaluations,
        best_individual: optimum(points, |p| p.individual_stats().mean),
        best_group: optimum(points, |p| p.group_stats().mean),
        spearman_individual_group: spearman(&ind, &grp),
        pearson_individual_group: pearson(&ind, &grp),
    }
}

/// One row of `landscape.csv`: the point, its normalised coordinates (`n_<name>`, the
/// parameter's name without its unit), its parameters, its fitness.
#[derive(Debug, Serialize)]
struct Row<'a> {
    point: usize,
    normalised: &'a [f64],
    params: &'a [f64],
    individual_mean: f64,
    individual_sem: f64,
    group_mean: f64,
    group_sem: f64,
}

/// How a heat-map cell summarises the two dimensions it does not show.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, Serialize, Deserialize)]
pub enum Reduce {
    Max,
    Mean,
}

/// The (x, y) dimension pairs of the heat maps: every pair, in order ((0, 1), (0, 2), …).
pub fn pairs(dimensions: usize) -> Vec<(usize, usize)> {
    (0..dimensions)
        .flat_map(|x| (x + 1..dimensions).map(move |y| (x, y)))
        .collect()
}

/// A parameter's name without its unit suffix (`step_size_m` → `step_size`).
fn bare(name: &str) -> &str {
    name.strip_suffix("_rad")
        .or_else(|| name.strip_suffix("_m"))
        .unwrap_or(name)
}

/// A heat-map panel per pair of dimensions, each cell the max or mean of `value` over the
/// other two.
pub fn panels(
    spec: &LandscapeSpec,
    points: &[PointResult],
    value: impl Fn(&PointResult) -> f64,
    reduce: Reduce,
    overlay: &[Vec<f64>],
) -> Vec<crate::analysis::figures::HeatMapPanel> {
    let l = spec.levels;
    let space = spec.base.search_space();
    let names: Vec<&str> = space.names().collect();
    pairs(names.len())
        .iter()
        .map(|&(dx, dy)| {
            let mut acc = vec![vec![(f64::NEG_INFINITY, 0.0, 0usize); l]; l];
            for p in points {
                let k = spec.indices(p.point);
                let v = value(p);
                let cell = &mut acc[k[dy]][k[dx]];
                cell.0 = cell.0.max(v);
                cell.1 += v;
                cell.2 += 1;
            }
            let values = acc
                .iter()
                .map(|row| {
                    row.iter()
                        .map(|&(max, sum, n)| match reduce {
                            Reduce::Max => max,
                            Reduce::Mean => sum / n.max(1) as f64,
                        })
                        .collect()
                })
                .collect();
            crate::analysis::figures::HeatMapPanel {
                x_label: format!("{} (normalised)", names[dx]),
                y_label: format!("{} (normalised)", names[dy]),
                levels: (0..l).map(|k| spec.level(k)).collect(),
                values,
                overlay: overlay.iter().map(|o| (o[dx], o[dy])).collect(),
            }
        })
        .collect()
}

/// Write `landscape.csv`, `landscape.json` and the heat maps (`figures/`).
pub fn write_outputs(
    dir: &Path,
    spec: &LandscapeSpec,
    points: &[PointResult],
    reduce: Reduce,
    overlay: &[Vec<f64>],
) -> Result<LandscapeSummary> {
    let space = spec.base.search_space();
    let mut csv_bytes = Vec::new();
    {
        let mut w = csv::WriterBuilder::new()
            .has_headers(false)
            .from_writer(&mut csv_bytes);
        let header: Vec<String> = std::iter::once("point".to_string())
            .chain(space.names().map(|n| format!("n_{}", bare(n))))
            .chain(space.names().map(str::to_string))
            .chain(
                [
                    "individual_mean",
                    "individual_sem",
                    "group_mean",
                    "group_sem",
                ]
                .map(str::to_string),
            )
            .collect();
        w.write_record(header)?;
        for p in points {
            let (i, g) = (p.individual_stats(), p.group_stats());
            w.serialize(Row {
                point: p.point,
                normalised: &p.normalised,
                params: p.params.values(),
                individual_mean: i.mean,
                individual_sem: i.sem,
                group_mean: g.mean,
                group_sem: g.sem,
            })?;
        }
        w.flush()?;
    }
    write_atomic(&dir.join(LANDSCAPE_CSV), &csv_bytes)?;
    let summary = summarise(spec, points);
    write_atomic(
        &dir.join(LANDSCAPE_JSON),
        &crate::provenance::json_with_tool(&summary)?,
    )?;
    let figures = dir.join("figures");
    fs::create_dir_all(&figures).with_context(|| format!("creating {}", figures.display()))?;
    let how = match reduce {
        Reduce::Max => "max",
        Reduce::Mean => "mean",
    };
    for (name, label, value) in [
        (
            "individual",
            "individual fitness",
            (&|p: &PointResult| p.individual_stats().mean) as &dyn Fn(&PointResult) -> f64,
        ),
        (
            "group",
            "group fitness (targets found per evaluation)",
            &|p: &PointResult| p.group_stats().mean,
        ),
    ] {
        let panels = panels(spec, points, value, reduce, overlay);
        let title = format!("Landscape of {label}");
        let caption = format!(
            "{} points × {} evaluations, all robots alike; cell: {how} over the other two{}",
            points.len(),
            spec.evaluations,
            if overlay.is_empty() {
                String::new()
            } else {
                format!("; dots: {} best-found solutions", overlay.len())
            }
        );
        crate::analysis::figures::heat_maps(
            &figures.join(format!("landscape-{name}-{how}")),
            &crate::analysis::figures::HeatMapGrid {
                title: &title,
                caption: &caption,
                columns: 3,
                panels: &panels,
            },
        )?;
    }
    Ok(summary)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn point_indices_cover_the_grid_in_order() {
        let spec = LandscapeSpec {
            levels: 3,
            evaluations: 1,
            base: ExperimentConfig::default(),
        };
        assert_eq!(spec.points(), 81);
        assert_eq!(spec.indices(0), [0, 0, 0, 0]);
        assert_eq!(spec.indices(1), [0, 0, 0, 1]);
        assert_eq!(spec.indices(80), [2, 2, 2, 2]);
        assert_eq!(spec.indices(27 + 9 + 3 + 1), [1, 1, 1, 1]);
        assert_eq!(spec.normalised(80), [1.0; 4]);
        assert_eq!(pairs(4), [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)]);
        assert_eq!(bare("step_size_m"), "step_size");
        assert_eq!(bare("ccw_limit_rad"), "ccw_limit");
        assert_eq!(bare("exponent"), "exponent");
        // A chunk is one (step, range) pair: its points share the first two indices.
        let per = 9;
        for c in 0..spec.chunks() {
            let first = spec.indices(c * per);
            for p in c * per..(c + 1) * per {
                assert_eq!(spec.indices(p)[..2], first[..2]);
            }
        }
    }

    #[test]
    fn bounds_are_checked_before_allocating() {
        let mut spec = LandscapeSpec {
            levels: 1,
            evaluations: 1,
            base: ExperimentConfig::default(),
        };
        assert!(spec.validate().unwrap_err().to_string().contains("levels"));
        spec.levels = MAX_LEVELS + 1;
        assert!(spec.validate().is_err());
        spec.levels = 2;
        spec.evaluations = 0;
        assert!(
            spec.validate()
                .unwrap_err()
                .to_string()
                .contains("evaluations")
        );
    }
}
