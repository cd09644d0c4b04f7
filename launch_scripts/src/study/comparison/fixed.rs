//! The comparison's fixed controllers, per strategy and scenario, in the world of the
//! phase the scenario's last iteration runs in (where the final average is measured, as
//! [`baselines::scenario_config`]):
//!
//! - (a) the best fixed homogeneous parameters, for group and for individual fitness: the
//!   optima of a [`landscape`] over the strategy's own parameters (common random numbers),
//!   re-measured with fresh seeds over more evaluations, so the winner's curse of picking
//!   the best of many noisy means does not inflate them;
//! - (c) the initial random population (§4.1), not adapted ([`baselines::POPULATIONS`]
//!   swarms).
//!
//! Each is measured with all robots and with a fifth lost (the same parameters: what the
//! loss costs the controller, not a new optimum). Every strategy's landscape has about the
//! same number of points ([`FixedSpec::levels`]), so no strategy gets a finer search than
//! another merely for having fewer parameters than 4; the landscape is stored by chunks
//! (resumable, shardable), each unit's measurements as one JSON file.

use std::fs;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

use anyhow::{Context, Result, bail};
use epuck_interfaces::config::{ExperimentConfig, ScenarioPhase, Strategy};
use serde::{Deserialize, Serialize};

use super::{CompareSpec, Condition};
use crate::atomic::write_atomic;
use crate::reproduction::grid::{Shard, fnv1a};
use crate::seeds::{Stream, derive};
use crate::study::baselines::{self, FixedResult, POPULATIONS};
use crate::study::landscape::{self, LandscapeSpec};

const RESULT_JSON: &str = "fixed.json";

/// How the fixed controllers are found and measured.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FixedSpec {
    /// The most landscape points of any strategy (the chemotaxis' default 6⁴ = 1296, the
    /// reproduction's baselines).
    pub landscape_points: usize,
    /// Evaluations per landscape point.
    pub landscape_evaluations: usize,
    /// Evaluations of every re-measured controller (fresh seeds).
    pub evaluations: usize,
}

impl Default for FixedSpec {
    fn default() -> Self {
        Self {
            landscape_points: landscape::DEFAULT_LEVELS.pow(4),
            landscape_evaluations: landscape::DEFAULT_EVALUATIONS,
            evaluations: baselines::DEFAULT_EVALUATIONS,
        }
    }
}

impl FixedSpec {
    pub fn validate(&self) -> Result<()> {
        if !(2..=landscape::MAX_POINTS).contains(&self.landscape_points) {
            bail!(
                "landscape points must be between 2 and {}, got {}",
                landscape::MAX_POINTS,
                self.landscape_points
            );
        }
        if !(1..=landscape::MAX_EVALUATIONS).contains(&self.landscape_evaluations) {
            bail!(
                "landscape evaluations must be between 1 and {}, got {}",
                landscape::MAX_EVALUATIONS,
                self.landscape_evaluations
            );
        }
        let max = crate::experiment::fixed::MAX_EVALUATIONS;
        if !(1..=max).contains(&self.evaluations) {
            bail!(
                "fixed evaluations must be between 1 and {max}, got {}",
                self.evaluations
            );
        }
        Ok(())
    }

    /// Levels per parameter of a strategy with `dimensions` parameters: the most (up to
    /// [`landscape::MAX_LEVELS`]) whose grid has at most `landscape_points` points; `None`
    /// if not even 2 levels fit.
    pub fn levels(&self, dimensions: usize) -> Option<usize> {
        let d = u32::try_from(dimensions).ok()?;
        (2..=landscape::MAX_LEVELS)
            .rev()
            .find(|l| l.checked_pow(d).is_some_and(|p| p <= self.landscape_points))
    }

    /// Evaluations of the initial random population: [`POPULATIONS`] swarms, each a tenth
    /// of `evaluations` (at least one), as [`baselines::initial_population`] runs them.
    pub fn initial_population_evaluations(&self) -> usize {
        POPULATIONS * (self.evaluations / POPULATIONS).max(1)
    }

    /// Evaluations one unit's measurements take after its landscape.
    pub fn measurement_evaluations(&self) -> u64 {
        let per_condition = self.initial_population_evaluations() + 2 * self.evaluations;
        (Condition::ALL.len() * per_condition) as u64
    }
}

/// Which fixed controller.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FixedController {
    /// (c): the §4.1 initial particles, held fixed.
    InitialPopulation,
    /// (a): the landscape's optimum for group fitness.
    BestForGroup,
    /// (a): the landscape's optimum for individual fitness.
    BestForIndividual,
}

impl FixedController {
    pub const ALL: [FixedController; 3] = [
        Self::InitialPopulation,
        Self::BestForGroup,
        Self::BestForIndividual,
    ];

    pub fn label(self) -> &'static str {
        match self {
            Self::InitialPopulation => "initial random population",
            Self::BestForGroup => "best fixed (for group fitness)",
            Self::BestForIndividual => "best fixed (for individual fitness)",
        }
    }
}

/// One fixed controller measured in one condition.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MeasuredFixed {
    pub controller: FixedController,
    pub condition: Condition,
    pub result: FixedResult,
}

/// The fixed controllers of one strategy in one scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StrategyFixed {
    pub strategy: Strategy,
    pub scenario: String,
    /// The phase every controller ran in (the scenario's last).
    pub phase: ScenarioPhase,
    /// Landscape levels per parameter and points.
    pub levels: usize,
    pub points: usize,
    /// Rank correlation of individual and group fitness over the landscape (`None` where
    /// undefined, e.g. no target found anywhere).
    pub spearman_individual_group: Option<f64>,
    /// Every controller in every condition ([`FixedController::ALL`] × [`Condition::ALL`]).
    pub measured: Vec<MeasuredFixed>,
    /// Of the landscape and the measurement's configuration: a stored file of another
    /// comparison is measured again, not reused.
    pub config_digest: u64,
}

impl StrategyFixed {
    pub fn get(&self, controller: FixedController, condition: Condition) -> Option<&FixedResult> {
        self.measured
            .iter()
            .find(|m| m.controller == controller && m.condition == condition)
            .map(|m| &m.result)
    }
}

/// One strategy in one scenario: its landscape and where it is stored.
#[derive(Debug, Clone)]
pub struct FixedUnit {
    pub strategy: Strategy,
    pub scenario: usize,
    pub dir: PathBuf,
    pub landscape: LandscapeSpec,
    /// The re-measurements' world: the landscape's with fresh seeds.
    pub fresh: ExperimentConfig,
    pub evaluations: usize,
}

impl FixedUnit {
    fn digest(&self) -> u64 {
        let json = serde_json::to_vec(&(&self.landscape, &self.fresh, self.evaluations))
            .expect("configurations serialise");
        fnv1a(&json)
    }

    fn landscape_dir(&self) -> PathBuf {
        self.dir.join("landscape")
    }

    /// Its stored measurements, if current.
    pub fn load(&self) -> Option<StrategyFixed> {
        let text = fs::read_to_string(self.dir.join(RESULT_JSON)).ok()?;
        let f: StrategyFixed = serde_json::from_str(&text).ok()?;
        (f.config_digest == self.digest() && f.strategy == self.strategy).then_some(f)
    }

    /// Landscape points of `shard` not stored yet.
    pub fn pending_points(&self, shard: Shard) -> usize {
        let done = landscape::stored_chunks(&self.landscape_dir(), &self.landscape);
        let per = self.landscape.points_per_chunk();
        (0..self.landscape.chunks())
            .filter(|c| c % shard.count == shard.index && !done.contains(c))
            .count()
            * per
    }

    /// Evaluate the missing landscape chunks of `shard`.
    pub fn run_landscape(
        &self,
        shard: Shard,
        threads: usize,
        stop: &AtomicBool,
        on_point: &(dyn Fn() + Sync),
    ) -> Result<()> {
        landscape::run_landscape(
            &self.landscape_dir(),
            &self.landscape,
            shard,
            threads,
            stop,
            on_point,
        )
        .map(|_| ())
        .with_context(|| {
            format!(
                "landscape of {} in {}",
                self.strategy.name(),
                self.landscape.base.scenario.name
            )
        })
    }

    /// Re-measure the landscape's optima and the initial population in every condition and
    /// store them; `None` if the landscape is not complete (other shards) or `stop` was
    /// raised. `on_evaluations` is told after each controller.
    pub fn measure(
        &self,
        stop: &AtomicBool,
        on_evaluations: &dyn Fn(u64),
    ) -> Result<Option<StrategyFixed>> {
        if let Some(f) = self.load() {
            return Ok(Some(f));
        }
        let Ok(points) = landscape::load_all(&self.landscape_dir(), &self.landscape) else {
            return Ok(None);
        };
        let summary = landscape::summarise(&self.landscape, &points);
        let mut measured = Vec::with_capacity(FixedController::ALL.len() * Condition::ALL.len());
        for condition in Condition::ALL {
            let mut config = self.fresh.clone();
            condition.apply(&mut config);
            for controller in FixedController::ALL {
                if stop.load(Ordering::Relaxed) {
                    return Ok(None);
                }
                let result = match controller {
                    FixedController::InitialPopulation => {
                        baselines::initial_population(&config, self.evaluations)?
                    }
                    FixedController::BestForGroup => baselines::measure(
                        &config,
                        summary.best_group.params.clone(),
                        self.evaluations,
                    )?,
                    FixedController::BestForIndividual => baselines::measure(
                        &config,
                        summary.best_individual.params.clone(),
                        self.evaluations,
                    )?,
                };
                on_evaluations(match controller {
                    FixedController::InitialPopulation => {
                        POPULATIONS * (self.evaluations / POPULATIONS).max(1)
                    }
                    _ => self.evaluations,
                } as u64);
                measured.push(MeasuredFixed {
                    controller,
                    condition,
                    result,
                });
            }
        }
        let f = StrategyFixed {
            strategy: self.strategy,
            scenario: self.landscape.base.scenario.name.clone(),
            phase: self.landscape.base.scenario.phases[0].clone(),
            levels: self.landscape.levels,
            points: points.len(),
            spearman_individual_group: Some(summary.spearman_individual_group)
                .filter(|r| r.is_finite()),
            measured,
            config_digest: self.digest(),
        };
        let bytes = serde_json::to_vec_pretty(&f)?;
        write_atomic(&self.dir.join(RESULT_JSON), &bytes)?;
        // As a later call reads it back, to the last bit.
        Ok(Some(serde_json::from_slice(&bytes)?))
    }
}

impl CompareSpec {
    /// Every strategy's fixed controllers in every scenario, under `out/fixed/`, in the
    /// order strategy, scenario.
    pub fn fixed_units(&self, out: &Path) -> Result<Vec<FixedUnit>> {
        let mut units = Vec::with_capacity(self.strategies.len() * self.scenarios.len());
        for &strategy in &self.strategies {
            let grid = self.grid(strategy, Condition::AllRobots);
            let dimensions = grid.base.search_space().len();
            let levels = self.fixed.levels(dimensions).with_context(|| {
                format!(
                    "{} landscape points are too few for strategy {} ({dimensions} parameters need at least {})",
                    self.fixed.landscape_points,
                    strategy.name(),
                    2usize.saturating_pow(dimensions as u32)
                )
            })?;
            for (s, scenario) in self.scenarios.iter().enumerate() {
                let base = baselines::scenario_config(&grid, scenario);
                let mut fresh = base.clone();
                // Fresh seeds for the re-measurement: not the landscape's common random
                // numbers.
                fresh.seed = derive(base.seed, Stream::Run, 1);
                let landscape = LandscapeSpec {
                    levels,
                    evaluations: self.fixed.landscape_evaluations,
                    base,
                };
                landscape.validate()?;
                units.push(FixedUnit {
                    strategy,
                    scenario: s,
                    dir: out
                        .join("fixed")
                        .join(strategy.name())
                        .join(scenario.name.replace(['/', '\\', ':'], "_")),
                    landscape,
                    fresh,
                    evaluations: self.fixed.evaluations,
                });
            }
        }
        Ok(units)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_strategy_gets_about_the_same_landscape_size() {
        let f = FixedSpec::default();
        assert_eq!(f.levels(4), Some(6));
        assert_eq!(f.levels(2), Some(16));
        assert_eq!(f.levels(1), Some(16));
        let small = FixedSpec {
            landscape_points: 20,
            ..f
        };
        assert_eq!(small.levels(4), Some(2));
        assert_eq!(small.levels(2), Some(4));
        let tiny = FixedSpec {
            landscape_points: 15,
            ..f
        };
        assert_eq!(tiny.levels(4), None);
        let spec = CompareSpec {
            fixed: tiny,
            ..CompareSpec::default()
        };
        let e = spec.fixed_units(Path::new("/x")).unwrap_err().to_string();
        assert!(
            e.contains("strategy chemotaxis") && e.contains("at least 16"),
            "{e}"
        );
        let units = CompareSpec::default().fixed_units(Path::new("/x")).unwrap();
        assert_eq!(units.len(), 2 * Strategy::ALL.len());
        // The same world for every strategy; the last phase of the non-static scenario.
        assert_eq!(units[0].landscape.base.seed, units[2].landscape.base.seed);
        assert_eq!(units[1].landscape.base.scenario.phases[0].targets, 10);
        assert_ne!(units[0].fresh.seed, units[0].landscape.base.seed);
    }
}
