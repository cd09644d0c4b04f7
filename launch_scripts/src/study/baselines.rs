//! Baselines for a reproduction (issue #9, part 5): is adaptation better than not adapting?
//! For every scenario of a grid, in the world of the phase its last iteration runs in (where
//! the final average is measured):
//!
//! - the best fixed homogeneous parameters for group and for individual fitness, found by a
//!   [`landscape`](super::landscape) (common random numbers) and then re-measured with
//!   fresh seeds over more evaluations, so the winner's curse of picking the best of many
//!   noisy means does not inflate them;
//! - a random walk with obstacle avoidance (`strategy = random_walk`) at the bottom, middle
//!   and top of the `STEP_SIZE` range, the best of them reported.
//!
//! - the initial random population without adaptation: the §4.1 initial particles of
//!   [`POPULATIONS`] swarms, each held fixed for a tenth of the evaluations (in a static
//!   scenario this is what the grid's iteration 0 measures, with more evaluations).
//!
//! Everything is stored under `<grid>/baselines/`
//! (resumable: the landscape by chunks, each scenario's result as one JSON file).

use std::fs;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use anyhow::{Context, Result, bail};
use epuck_interfaces::config::{
    ExperimentConfig, Scenario, ScenarioPhase, Strategy, StrategyParams,
};
use serde::{Deserialize, Serialize};

use super::landscape::{self, LandscapeSpec};
use crate::analysis::statistics::MeanSem;
use crate::atomic::write_atomic;
use crate::experiment::Adaptation;
use crate::experiment::fixed::evaluate_fixed;
use crate::reproduction::grid::{GridSpec, Shard, fnv1a};
use crate::seeds::{Stream, derive};

/// Where a grid keeps its baselines.
pub const BASELINES_DIR: &str = "baselines";
const RESULT_JSON: &str = "baselines.json";
/// Evaluations of each re-measured controller by default.
pub const DEFAULT_EVALUATIONS: usize = 100;
/// Initial random populations measured for the no-adaptation baseline.
pub const POPULATIONS: usize = 10;

/// How the baselines are measured.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BaselinesSpec {
    /// Landscape levels per parameter.
    pub levels: usize,
    /// Landscape evaluations per point.
    pub landscape_evaluations: usize,
    /// Evaluations of every re-measured controller (fresh seeds).
    pub evaluations: usize,
}

impl Default for BaselinesSpec {
    fn default() -> Self {
        Self {
            levels: landscape::DEFAULT_LEVELS,
            landscape_evaluations: landscape::DEFAULT_EVALUATIONS,
            evaluations: DEFAULT_EVALUATIONS,
        }
    }
}

/// One fixed controller, measured.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FixedResult {
    pub params: StrategyParams,
    pub individual: MeanSem,
    pub group: MeanSem,
}

/// The baselines of one scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ScenarioBaselines {
    pub scenario: String,
    /// The phase every baseline ran in (the scenario's last).
    pub phase: ScenarioPhase,
    pub spec: BaselinesSpec,
    /// The initial random population, not adapted (mean over [`POPULATIONS`] swarms; its
    /// `params` is the first swarm's first robot's, for reference only).
    pub initial_population: FixedResult,
    /// The landscape's optimum for group fitness, re-measured.
    pub best_group: FixedResult,
    /// The landscape's optimum for individual fitness, re-measured.
    pub best_individual: FixedResult,
    /// Random walks at the bottom, middle and top of the `STEP_SIZE` range.
    pub random_walks: Vec<FixedResult>,
    /// Rank correlation of individual and group fitness over the landscape (`None` where
    /// undefined, e.g. no target found anywhere).
    pub spearman_individual_group: Option<f64>,
    /// A digest of the configuration the baselines ran in (a stored file of another grid
    /// is recomputed, not reused).
    pub config_digest: u64,
}

impl ScenarioBaselines {
    /// The random walk with the highest group fitness.
    pub fn best_random_walk(&self) -> Option<&FixedResult> {
        self.random_walks
            .iter()
            .max_by(|a, b| a.group.mean.total_cmp(&b.group.mean))
    }
}

/// The world a scenario's baselines run in: the grid's base configuration with only the
/// phase of the scenario's last iteration (where the final average is measured), from
/// iteration 0.
pub fn scenario_config(grid: &GridSpec, scenario: &Scenario) -> ExperimentConfig {
    let mut c = grid.base.clone();
    let last = scenario
        .phase_at(grid.base.iterations.saturating_sub(1))
        .clone();
    c.scenario = Scenario {
        name: scenario.name.clone(),
        phases: vec![ScenarioPhase {
            from_iteration: 0,
            ..last
        }],
    };
    c.seed = derive(
        grid.master_seed,
        Stream::Run,
        fnv1a(format!("baselines/{}", scenario.name).as_bytes()),
    );
    c
}

fn scenario_dir(dir: &Path, scenario: &Scenario) -> PathBuf {
    dir.join(BASELINES_DIR)
        .join(scenario.name.replace(['/', '\\', ':'], "_"))
}

fn digest(config: &ExperimentConfig, spec: &BaselinesSpec) -> u64 {
    fnv1a(&serde_json::to_vec(&(config, spec)).expect("configurations serialise"))
}

/// Re-measure `params` on every robot with `evaluations` evaluations in `config`.
pub(crate) fn measure(
    config: &ExperimentConfig,
    params: StrategyParams,
    evaluations: usize,
) -> Result<FixedResult> {
    let e = evaluate_fixed(
        config.clone(),
        std::slice::from_ref(&params),
        evaluations,
        |_, _| Ok(()),
    )?;
    Ok(FixedResult {
        params,
        individual: e.individual(),
        group: e.group(),
    })
}

/// [`POPULATIONS`] initial swarms (§4.1: uniform positions in [0, 1]), each run unchanged
/// for `evaluations / POPULATIONS` evaluations (at least one); means and standard errors
/// over all those evaluations.
pub(crate) fn initial_population(
    config: &ExperimentConfig,
    evaluations: usize,
) -> Result<FixedResult> {
    let per = (evaluations / POPULATIONS).max(1);
    let (mut individual, mut group, mut first) = (Vec::new(), Vec::new(), None);
    for k in 0..POPULATIONS {
        let mut c = config.clone();
        c.seed = derive(config.seed, Stream::Run, 100 + k as u64);
        let a = Adaptation::new(c.clone())?;
        let params = a.scale(&a.evaluation_positions())?;
        first.get_or_insert_with(|| params[0].clone());
        let e = evaluate_fixed(c, &params, per, |_, _| Ok(()))?;
        individual.extend(e.evaluations.iter().map(|e| e.individual_mean_sem().0));
        group.extend(e.evaluations.iter().map(|e| e.targets_found as f64));
    }
    Ok(FixedResult {
        params: first.context("no initial population was drawn")?,
        individual: MeanSem::of(&individual),
        group: MeanSem::of(&group),
    })
}

/// A stored result, if it is this configuration's.
fn load_one(path: &Path, digest: u64) -> Option<ScenarioBaselines> {
    let text = fs::read_to_string(path).ok()?;
    let b: ScenarioBaselines = serde_json::from_str(&text).ok()?;
    (b.config_digest == digest).then_some(b)
}

/// The baselines of every scenario of `grid`, computed where not stored yet. `on_point`
/// is called after every landscape point (progress). `None` if `stop` interrupted it.
pub fn ensure(
    dir: &Path,
    grid: &GridSpec,
    spec: BaselinesSpec,
    threads: usize,
    stop: &AtomicBool,
    on_point: &(dyn Fn() + Sync),
) -> Result<Option<Vec<ScenarioBaselines>>> {
    if !(1..=crate::experiment::fixed::MAX_EVALUATIONS).contains(&spec.evaluations) {
        bail!(
            "baseline evaluations must be between 1 and {}, got {}",
            crate::experiment::fixed::MAX_EVALUATIONS,
            spec.evaluations
        );
    }
    let mut out = Vec::new();
    for scenario in &grid.scenarios {
        let config = scenario_config(grid, scenario);
        let digest = digest(&config, &spec);
        let sdir = scenario_dir(dir, scenario);
        let path = sdir.join(RESULT_JSON);
        if let Some(b) = load_one(&path, digest) {
            out.push(b);
            continue;
        }
        let land = LandscapeSpec {
            levels: spec.levels,
            evaluations: spec.landscape_evaluations,
            base: config.clone(),
        };
        land.validate()?;
        let ldir = sdir.join("landscape");
        let done =
            landscape::run_landscape(&ldir, &land, Shard::default(), threads, stop, on_point)?;
        if done.remaining > 0 {
            return Ok(None);
        }
        let points = landscape::load_all(&ldir, &land).map_err(|missing| {
            anyhow::anyhow!(
                "{}: {} landscape chunks missing",
                ldir.display(),
                missing.len()
            )
        })?;
        let summary = landscape::summarise(&land, &points);
        // Fresh seeds for the re-measurement: not the landscape's common random numbers.
        let mut fresh = config.clone();
        fresh.seed = derive(config.seed, Stream::Run, 1);
        let best_group = measure(&fresh, summary.best_group.params, spec.evaluations)?;
        let best_individual = measure(&fresh, summary.best_individual.params, spec.evaluations)?;
        let mut walk = fresh.clone();
        walk.model.controller.strategy = Strategy::RandomWalk;
        let [lo, hi] = walk.param_ranges.step_size_m;
        let mut random_walks = Vec::new();
        for step in [lo, 0.5 * (lo + hi), hi] {
            let params = StrategyParams::new(Strategy::RandomWalk, vec![step])?;
            random_walks.push(measure(&walk, params, spec.evaluations)?);
        }
        let initial_population = initial_population(&fresh, spec.evaluations)?;
        let b = ScenarioBaselines {
            scenario: scenario.name.clone(),
            phase: config.scenario.phases[0].clone(),
            spec,
            initial_population,
            best_group,
            best_individual,
            random_walks,
            spearman_individual_group: Some(summary.spearman_individual_group)
                .filter(|r| r.is_finite()),
            config_digest: digest,
        };
        fs::create_dir_all(&sdir).with_context(|| format!("creating {}", sdir.display()))?;
        let bytes = serde_json::to_vec_pretty(&b)?;
        write_atomic(&path, &bytes)?;
        // As a later call will read it back, to the last bit.
        out.push(serde_json::from_slice(&bytes)?);
    }
    Ok(Some(out))
}

/// The stored baselines of `grid`'s scenarios, whichever are there and current (for
/// `swarm aggregate --no-baselines` and re-rendering).
pub fn load(dir: &Path, grid: &GridSpec, spec: BaselinesSpec) -> Vec<ScenarioBaselines> {
    grid.scenarios
        .iter()
        .filter_map(|s| {
            let config = scenario_config(grid, s);
            load_one(
                &scenario_dir(dir, s).join(RESULT_JSON),
                digest(&config, &spec),
            )
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reproduction::grid::GridSpec;

    fn grid() -> GridSpec {
        let mut g = GridSpec {
            runs: 1,
            scenarios: vec![Scenario::paper_non_static()],
            ..GridSpec::default()
        };
        g.base.world.robots = 4;
        g.base.evaluation_s = 2.0;
        g
    }

    #[test]
    fn the_phase_of_the_last_iteration_and_thread_independent_stored_results() {
        let mut g = grid();
        // 100 iterations end in the non-static scenario's second phase, 3 in its first.
        assert_eq!(
            scenario_config(&g, &g.scenarios[0]).scenario.phases[0].targets,
            10
        );
        g.base.iterations = 3;
        let c = scenario_config(&g, &g.scenarios[0]);
        assert_eq!(c.scenario.phases.len(), 1);
        assert_eq!(
            (c.scenario.phases[0].targets, c.scenario.phases[0].power),
            (3, 3.0)
        );
        let spec = BaselinesSpec {
            levels: 2,
            landscape_evaluations: 1,
            evaluations: 20,
        };
        let stop = AtomicBool::new(false);
        let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
        let one = ensure(a.path(), &g, spec, 1, &stop, &|| ())
            .unwrap()
            .unwrap();
        let two = ensure(b.path(), &g, spec, 2, &stop, &|| ())
            .unwrap()
            .unwrap();
        assert_eq!(one, two);
        let r = &one[0];
        assert_eq!(r.random_walks.len(), 3);
        assert_eq!(r.random_walks[0].params.values()[0], 0.1);
        assert_eq!(r.random_walks[2].params.values()[0], 1.0);
        assert!(r.best_group.group.mean >= 0.0 && r.initial_population.individual.mean > 0.0);
        // Stored: loaded as is; another configuration does not match it.
        assert_eq!(load(a.path(), &g, spec), one);
        let mut other = g.clone();
        other.base.world.robots = 5;
        assert!(load(a.path(), &other, spec).is_empty());
        let bad = BaselinesSpec {
            evaluations: 0,
            ..spec
        };
        assert!(ensure(a.path(), &g, bad, 1, &stop, &|| ()).is_err());
    }
}
