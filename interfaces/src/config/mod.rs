//! The experiment's configuration: one type, [`ExperimentConfig`], for the one file every
//! program of the project reads (`swarm config` prints it with its defaults; `swarm
//! adapt|launch|reproduce --config` and every node binary's `--config` read it). Each part
//! of the system derives what it needs from it (the simulator node its world and clock, a
//! search node its controller, an adapter its PSO), so an in-process run and the ROS 2
//! nodes given the same file run the same experiment.
//!
//! A key the format does not have is an error naming it, in every section (a typo must not
//! silently fall back to a default); a value out of range is an error naming its key.
//!
//! One source of truth: the paper's numbers are the defaults ([`crate::paper`]); the
//! world's settings are [`WorldConfig`], the controller's [`ControllerConfig`], the PSO's
//! [`PsoParams`] and [`Neighbourhood`], the parameter ranges [`ParamRanges`]. This module
//! lives in `epuck_interfaces`, below the simulator, the controller and the PSO, because
//! every one of their node binaries reads the whole file.

#[cfg(feature = "ros")]
pub mod args;
pub mod controller;
pub(crate) mod exact;
pub mod model;
pub mod neighbourhood;
pub mod pso;
pub mod robots;
pub mod scenario;
pub mod search;
pub mod strategy;
pub mod world;

use std::path::Path;

use serde::{Deserialize, Serialize};

pub use controller::ControllerConfig;
pub use model::{
    Avoidance, ControllerChoices, ModelChoices, NeighbourComparison, SharedIntensity, StepOdometry,
    Strategy, TurnPrecision,
};
pub use neighbourhood::Neighbourhood;
pub use pso::{EvaluationOrder, FirstIteration, PsoParams, Synchrony};
pub use robots::RobotsConfig;
pub use scenario::{BetweenEvaluations, Scenario, ScenarioPhase};
pub use search::{PARAM_COUNT, PARAM_NAMES, ParamError, ParamRanges, SearchParams};
pub use strategy::{
    LevyConfig, ParamSpec, PsoMotionConfig, SearchSpace, StrategiesConfig, StrategyParams,
    SweepConfig, check_pso_motion,
};
pub use world::{FoundMeasuredFrom, IntensityCap, WorldConfig};

use crate::paper;
use crate::seeds::{Stream, derive};

/// The master seed when none is given (ours, not the paper's).
pub const DEFAULT_SEED: u64 = 1;

/// Upper bounds on the sizes a user gives, checked by [`ExperimentConfig::validate`] before
/// anything is allocated or run: far above any experiment of the paper (50 robots, 10
/// targets, 100 iterations, 120 s) and below what would exhaust memory or never end.
pub mod limits {
    /// `world.robots`: a swarm of this size steps at a few real-time seconds per sim second.
    pub const MAX_ROBOTS: usize = 10_000;
    /// Targets in any scenario phase.
    pub const MAX_TARGETS: usize = 10_000;
    /// `iterations`: 2 · 10⁵ evaluations, ≈ 1 year of simulated time at 120 s each.
    pub const MAX_ITERATIONS: usize = 100_000;
    /// `evaluation_s`: one simulated day per evaluation.
    pub const MAX_EVALUATION_S: f64 = 86_400.0;
}

/// A complete, serialisable description of one adaptation run (also written into every
/// run's `summary.json` and `config.toml`, so a run can be repeated from its own output).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ExperimentConfig {
    /// Master seed; every random stream of the run is derived from it ([`crate::seeds`]):
    /// the world's ([`Self::world_seed`]), each controller's and each particle's.
    pub seed: u64,
    /// PSO iterations (§4.1: 100). Each iteration runs
    /// [`paper::EVALUATIONS_PER_ITERATION`] evaluations.
    pub iterations: usize,
    /// Length of one evaluation in simulated seconds (§4.1: 2 minutes).
    pub evaluation_s: f64,
    /// Particle neighbourhood (§4.1: lbest, ibest or gbest).
    pub neighbourhood: Neighbourhood,
    /// What happens to robots and targets between evaluations (the paper does not say).
    /// Each controller is reset at the start of every evaluation either way, so it never
    /// compares an intensity with one measured under other parameters.
    pub between_evaluations: BetweenEvaluations,
    /// Targets per phase (§4.1 static, §5 non-static).
    pub scenario: Scenario,
    /// Arena, robots (`world.robots` is also the swarm size: one particle per robot),
    /// sensors, emission model.
    pub world: WorldConfig,
    /// Fixed controller settings. `None`: derived from `world.geometry` and
    /// `world.control_step_s` (top wheel speed, the e-puck's sensor layout).
    pub controller: Option<ControllerConfig>,
    /// The open modelling choices (`[model.*]`, README "Model choices"): what §3–§4 leave
    /// unsaid, each a named option with our reading as default.
    pub model: ModelChoices,
    /// How a normalised particle maps to the chemotaxis' four search parameters (§4.1)
    /// (and the random walk's step size).
    pub param_ranges: ParamRanges,
    /// The ranges and fixed settings of the other search strategies
    /// (`model.controller.strategy` says which one runs).
    pub strategies: StrategiesConfig,
    /// The PSO constants (§4.1).
    pub pso: PsoParams,
    /// The robots as separate machines: their adapters' neighbour timeout, robots lost or
    /// slowed during the run (not in the paper).
    pub robots: RobotsConfig,
}

impl Default for ExperimentConfig {
    fn default() -> Self {
        Self {
            seed: DEFAULT_SEED,
            iterations: paper::ITERATIONS,
            evaluation_s: paper::EVALUATION_S,
            neighbourhood: Neighbourhood::default(),
            between_evaluations: BetweenEvaluations::Keep,
            scenario: Scenario::paper_static(),
            world: WorldConfig::default(),
            controller: None,
            model: ModelChoices::default(),
            param_ranges: ParamRanges::default(),
            strategies: StrategiesConfig::default(),
            pso: PsoParams::default(),
            robots: RobotsConfig::default(),
        }
    }
}

/// Why a configuration was rejected.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ConfigError {
    /// The file could not be read.
    #[error("cannot read the file: {0}")]
    Read(String),
    /// Not TOML, or not this format: an unknown key or a wrong type (the message names the
    /// key and its line).
    #[error("TOML: {0}")]
    Parse(String),
    /// A value out of range.
    #[error("{key}: {reason}")]
    Invalid { key: String, reason: String },
    /// A `--set KEY=VALUE` of the command line (`config::args`, feature `ros`) that names
    /// no key of the file, gives a value of the wrong type, or names a key the command sets
    /// itself.
    #[error("--set {set}: {reason}")]
    Set { set: String, reason: String },
    /// Any of the above, in a named file.
    #[error("{file}: {error}")]
    InFile {
        file: String,
        error: Box<ConfigError>,
    },
}

impl ConfigError {
    /// `key` (its path in the file, e.g. `world.arena.width_m`) has a bad value.
    pub fn invalid(key: impl Into<String>, reason: impl Into<String>) -> Self {
        Self::Invalid {
            key: key.into(),
            reason: reason.into(),
        }
    }

    /// This error, found in `file`.
    pub fn in_file(self, file: &Path) -> Self {
        Self::InFile {
            file: file.display().to_string(),
            error: Box::new(self),
        }
    }
}

/// `key` must be finite and > 0.
pub(crate) fn positive(key: &str, v: f64) -> Result<(), ConfigError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(ConfigError::invalid(
            key,
            format!("must be finite and > 0, got {v}"),
        ))
    }
}

/// `key` must be finite and >= 0.
pub(crate) fn non_negative(key: &str, v: f64) -> Result<(), ConfigError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(ConfigError::invalid(
            key,
            format!("must be finite and >= 0, got {v}"),
        ))
    }
}

impl ExperimentConfig {
    /// The `[controller]` values this run uses: the explicit section, or derived from the
    /// world. Without the choices (`[model.controller]`'s, not part of the section): what
    /// to store as an explicit `[controller]` so that it survives a round trip.
    pub fn controller_section(&self) -> ControllerConfig {
        self.controller.clone().unwrap_or_else(|| {
            let mut c = ControllerConfig::from_geometry(&self.world.geometry);
            c.control_step_s = self.world.control_step_s;
            c
        })
    }

    /// The controller settings this run uses ([`Self::controller_section`]) with the
    /// controller's choices from `[model.controller]`.
    pub fn controller_config(&self) -> ControllerConfig {
        let mut c = self.controller_section();
        c.choices = self.model.controller;
        c
    }

    /// The PSO's search space: the strategy's parameters and their ranges.
    pub fn search_space(&self) -> SearchSpace {
        SearchSpace::new(
            self.model.controller.strategy,
            &self.param_ranges,
            &self.strategies,
        )
    }

    /// The PSO's constants with the search space's dimension: what every particle is built
    /// and moved with.
    pub fn pso_params(&self) -> PsoParams {
        PsoParams {
            dimensions: self.search_space().len(),
            ..self.pso.clone()
        }
    }

    /// Issue #10's disturbance: a fifth of the robots (`world.robots / 5`) lost a fifth
    /// into the run (iteration `iterations / 5`, 20 of the paper's 100). One definition
    /// for the sensitivity study's `robots` factor and `swarm compare`'s degraded swarm.
    pub fn lose_a_fifth_of_the_robots(&mut self) {
        self.robots.lost = self.world.robots / 5;
        self.robots.lost_at_iteration = self.iterations / 5;
    }

    /// The world's seed, derived from the master seed (the same in the in-process run and
    /// in the simulator node).
    pub fn world_seed(&self) -> u64 {
        derive(self.seed, Stream::World, 0)
    }

    /// Control steps per evaluation: `evaluation_s / control_step_s`, rounded (1875 for
    /// the paper's 120 s at 64 ms).
    pub fn steps_per_evaluation(&self) -> u64 {
        crate::robot::control_steps(self.evaluation_s, self.world.control_step_s) as u64
    }

    /// Control steps per PSO iteration (its [`paper::EVALUATIONS_PER_ITERATION`]
    /// evaluations).
    pub fn steps_per_iteration(&self) -> u64 {
        u64::from(paper::EVALUATIONS_PER_ITERATION) * self.steps_per_evaluation()
    }

    /// Check every part and that the parts agree with each other.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.world.validate()?;
        self.neighbourhood.check_fits(self.world.robots)?;
        self.scenario.validate()?;
        let controller = self.controller_config();
        controller.validate()?;
        if controller.control_step_s != self.world.control_step_s {
            return Err(ConfigError::invalid(
                "controller.control_step_s",
                format!(
                    "({}) must equal world.control_step_s ({}): the controller is stepped \
                     once per world step",
                    controller.control_step_s, self.world.control_step_s
                ),
            ));
        }
        self.param_ranges
            .validate()
            .map_err(|e| ConfigError::invalid("param_ranges", e.to_string()))?;
        self.strategies
            .levy
            .validate()
            .map_err(|e| ConfigError::invalid("strategies.levy", e.to_string()))?;
        self.strategies
            .sweep
            .validate(self.world.arena.width_m, self.world.arena.height_m)
            .map_err(|e| ConfigError::invalid("strategies.sweep", e.to_string()))?;
        self.strategies
            .pso_motion
            .validate()
            .map_err(|e| ConfigError::invalid("strategies.pso_motion", e.to_string()))?;
        self.pso_params().validate()?;
        let space = self.search_space();
        if let Some(stated) = self.pso.stated_dimensions
            && stated != space.len()
        {
            let names: Vec<&str> = space.names().collect();
            return Err(ConfigError::invalid(
                "pso.dimensions",
                format!(
                    "is {stated} but strategy {} has {} parameters ({}); the strategy \
                     decides the dimension: remove the key",
                    space.strategy().name(),
                    space.len(),
                    names.join(", "),
                ),
            ));
        }
        self.robots.validate(self.world.robots, self.iterations)?;
        if self.robots.slowed > 0 && u64::from(self.robots.slowdown) > self.steps_per_evaluation() {
            // A slowed robot must take a sample in every evaluation the swarm runs together
            // (the best-found selection's).
            return Err(ConfigError::invalid(
                "robots.slowdown",
                format!(
                    "{} is more than the {} control steps of an evaluation: a slowed robot \
                     would measure nothing in some",
                    self.robots.slowdown,
                    self.steps_per_evaluation()
                ),
            ));
        }
        if !(1..=limits::MAX_ITERATIONS).contains(&self.iterations) {
            return Err(ConfigError::invalid(
                "iterations",
                format!(
                    "must be between 1 and {}, got {}",
                    limits::MAX_ITERATIONS,
                    self.iterations
                ),
            ));
        }
        if !(self.evaluation_s.is_finite()
            && self.evaluation_s >= self.world.control_step_s
            && self.evaluation_s <= limits::MAX_EVALUATION_S)
        {
            return Err(ConfigError::invalid(
                "evaluation_s",
                format!(
                    "must be between one control step ({} s) and {} s, got {}",
                    self.world.control_step_s,
                    limits::MAX_EVALUATION_S,
                    self.evaluation_s
                ),
            ));
        }
        Ok(())
    }

    /// Parse a TOML configuration (missing fields take the defaults; unknown keys are
    /// errors) and validate it.
    pub fn from_toml(text: &str) -> Result<Self, ConfigError> {
        let config: Self = toml::from_str(text).map_err(|e| ConfigError::Parse(e.to_string()))?;
        config.validate()?;
        Ok(config)
    }

    /// Read and parse the file at `path`, not yet validated (flags may still change it);
    /// every error names the file. The one place where the experiment file is read.
    pub fn read(path: &Path) -> Result<Self, ConfigError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| ConfigError::Read(e.to_string()).in_file(path))?;
        toml::from_str(&text).map_err(|e| ConfigError::Parse(e.to_string()).in_file(path))
    }

    /// [`Self::read`] and [`Self::validate`]; every error names the file.
    pub fn load(path: &Path) -> Result<Self, ConfigError> {
        let config = Self::read(path)?;
        config.validate().map_err(|e| e.in_file(path))?;
        Ok(config)
    }

    /// The configuration as TOML (what `swarm config` prints).
    pub fn to_toml(&self) -> String {
        toml::to_string_pretty(self).expect("configuration types always serialise to TOML")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_papers_and_valid() {
        let c = ExperimentConfig::default();
        c.validate().unwrap();
        assert_eq!(c.steps_per_evaluation(), 1875);
        assert_eq!(c.steps_per_iteration(), 3750);
        assert_eq!(c.world.robots, 50);
        assert_eq!(c.iterations, 100);
        assert_eq!(c.evaluation_s, 120.0);
        assert_eq!(c.world.emission.max_intensity, 255.0);
    }

    #[test]
    fn toml_round_trip_and_partial_files() {
        let c = ExperimentConfig::default();
        let back = ExperimentConfig::from_toml(&c.to_toml()).unwrap();
        assert_eq!(back, c);
        let partial =
            ExperimentConfig::from_toml("iterations = 3\nneighbourhood = \"lbest\"\n").unwrap();
        assert_eq!(partial.iterations, 3);
        assert_eq!(partial.neighbourhood, Neighbourhood::LBEST);
        assert_eq!(partial.world, WorldConfig::default());
    }

    #[test]
    fn bad_files_are_clear_errors() {
        for (text, needle) in [
            ("iteratons = 3", "unknown field `iteratons`"),
            ("[world]\nrobotz = 3", "unknown field `robotz`"),
            ("[world.emission]\nnoise = 3.0", "unknown field `noise`"),
            ("[pso]\nww = 0.5", "unknown field `ww`"),
            ("[controller]\nspeed = 0.1", "unknown field `speed`"),
            ("[param_ranges]\nstep = [0.1, 1.0]", "unknown field `step`"),
            (
                "[scenario]\nname = \"x\"\nphases = []\ncolour = 1",
                "unknown field `colour`",
            ),
            ("iterations = 0", "iterations: must be between 1 and 100000"),
            ("evaluation_s = nan", "evaluation_s"),
            ("neighbourhood = \"ring:x\"", "ring:x"),
            (
                "neighbourhood = \"ring:100\"\n[world]\nrobots = 5",
                "neighbourhood: ring:100 has 201 members",
            ),
            ("[pso]\ndimensions = 3", "pso.dimensions"),
            ("[pso]\ninertia = nan", "pso.inertia"),
            ("[world]\nrobots = 0", "world.robots"),
            ("[world.arena]\nwidth_m = -1.0", "world.arena.width_m"),
            ("[controller]\ncontrol_step_s = 0.032", "control_step_s"),
            ("this is not toml", "TOML"),
        ] {
            let err = ExperimentConfig::from_toml(text).unwrap_err().to_string();
            assert!(err.contains(needle), "{text:?}: {err}");
        }
    }

    #[test]
    fn a_file_error_names_the_file() {
        let dir = std::env::temp_dir().join(format!("epuck_config_test_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("bad.toml");
        std::fs::write(&path, "[world]\nrobotz = 3\n").unwrap();
        let err = ExperimentConfig::load(&path).unwrap_err().to_string();
        assert!(err.starts_with(&path.display().to_string()), "{err}");
        assert!(err.contains("robotz"), "{err}");
        let missing = ExperimentConfig::load(&dir.join("missing.toml"))
            .unwrap_err()
            .to_string();
        assert!(missing.contains("missing.toml") && missing.contains("cannot read"));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn lists_of_the_wrong_length_are_errors_naming_key_and_length() {
        for (text, key, expected) in [
            (
                "[param_ranges]\nstep_size_m = [0.1, 0.5, 1.0]\n",
                "step_size_m",
                2,
            ),
            ("[param_ranges]\nrl_range_m = [0.5]\n", "rl_range_m", 2),
            (
                "[world.geometry]\nproximity_angles_rad = [0, 1, 2, 3, 4, 5, 6, 7, 8, 9]\n",
                "proximity_angles_rad",
                8,
            ),
            (
                "[world.proximity]\nresponse = [[0.0, 4095.0, 0.002, 1.0]]\n",
                "response",
                3,
            ),
        ] {
            let e = ExperimentConfig::from_toml(text).unwrap_err().to_string();
            assert!(e.contains(key), "{e}");
            assert!(e.contains(&format!("exactly {expected} numbers")), "{e}");
        }
    }
}
