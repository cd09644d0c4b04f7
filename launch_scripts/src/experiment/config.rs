//! Everything one adaptation run needs, with the paper's values as defaults.
//!
//! One source of truth: the world's numbers live in [`WorldConfig`], the controller's in
//! [`ControllerConfig`], the PSO's in [`PsoParams`], the parameter ranges in
//! [`ParamRanges`]. This type only adds what belongs to the experiment itself (how long,
//! how many iterations, what happens between evaluations) and checks that the parts agree.

use epuck_search::{ControllerConfig, PARAM_COUNT, ParamRanges};
use epuck_sim::{Scenario, WorldConfig};
use pso_adapter::{Neighbourhood, PsoParams};
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Between evaluations each controller is also reset, so it never compares an intensity
/// with one measured under other parameters (see [`crate::experiment::Adaptation::evaluate`]).
pub use epuck_sim::BetweenEvaluations;

/// A complete, serialisable description of one adaptation run (also written into every
/// run's `summary.json`, so a run can be repeated from its own output).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AdaptationConfig {
    /// Master seed; every random stream of the run is derived from it ([`crate::seeds`]).
    pub seed: u64,
    /// PSO iterations (§4.1: 100). Each iteration runs two evaluations.
    pub iterations: usize,
    /// Length of one evaluation in simulated seconds (§4.1: 2 minutes).
    pub evaluation_s: f64,
    /// Particle neighbourhood (§4.1: lbest, ibest or gbest).
    pub neighbourhood: Neighbourhood,
    pub between_evaluations: BetweenEvaluations,
    /// Targets per phase (§4.1 static, §5 non-static).
    pub scenario: Scenario,
    /// Arena, robots (`world.robots` is also the swarm size: one particle per robot),
    /// sensors, emission model.
    pub world: WorldConfig,
    /// Fixed controller settings. `None`: derived from `world.geometry` and
    /// `world.control_step_s` (top wheel speed, the e-puck's sensor layout).
    pub controller: Option<ControllerConfig>,
    /// How a normalised particle maps to the four search parameters (§4.1).
    pub param_ranges: ParamRanges,
    /// The PSO constants (§4.1).
    pub pso: PsoParams,
}

impl Default for AdaptationConfig {
    fn default() -> Self {
        Self {
            seed: 1,
            iterations: 100,
            evaluation_s: 120.0,
            neighbourhood: Neighbourhood::default(),
            between_evaluations: BetweenEvaluations::Keep,
            scenario: Scenario::paper_static(),
            world: WorldConfig::default(),
            controller: None,
            param_ranges: ParamRanges::default(),
            pso: PsoParams::default(),
        }
    }
}

/// Why a configuration was rejected.
#[derive(Debug, Error)]
pub enum ConfigError {
    #[error(transparent)]
    World(#[from] epuck_sim::SimError),
    #[error(transparent)]
    Controller(#[from] epuck_search::ConfigError),
    #[error(transparent)]
    ParamRanges(#[from] epuck_search::ParamError),
    #[error(transparent)]
    Pso(#[from] pso_adapter::PsoError),
    #[error("{0}")]
    Invalid(String),
}

impl AdaptationConfig {
    /// The controller settings this run uses (explicit, or derived from the world).
    pub fn controller_config(&self) -> ControllerConfig {
        self.controller.clone().unwrap_or_else(|| {
            let mut c = ControllerConfig::from_geometry(&self.world.geometry);
            c.control_step_s = self.world.control_step_s;
            c
        })
    }

    /// Control steps per evaluation: `evaluation_s / control_step_s`, rounded (1875 for
    /// the paper's 120 s at 64 ms).
    pub fn steps_per_evaluation(&self) -> u64 {
        epuck_interfaces::robot::control_steps(self.evaluation_s, self.world.control_step_s) as u64
    }

    /// Control steps per PSO iteration (its [`EVALUATIONS_PER_ITERATION`] evaluations).
    ///
    /// [`EVALUATIONS_PER_ITERATION`]: pso_adapter::EVALUATIONS_PER_ITERATION
    pub fn steps_per_iteration(&self) -> u64 {
        u64::from(pso_adapter::EVALUATIONS_PER_ITERATION) * self.steps_per_evaluation()
    }

    /// Check every part and that the parts agree with each other.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.world.validate()?;
        self.scenario.validate()?;
        let controller = self.controller_config();
        controller.validate()?;
        if controller.control_step_s != self.world.control_step_s {
            return Err(ConfigError::Invalid(format!(
                "controller.control_step_s ({}) must equal world.control_step_s ({}): the \
                 controller is stepped once per world step",
                controller.control_step_s, self.world.control_step_s
            )));
        }
        self.param_ranges.validate()?;
        self.pso.validate()?;
        if self.pso.dimensions != PARAM_COUNT {
            return Err(ConfigError::Invalid(format!(
                "pso.dimensions is {} but the controller has {PARAM_COUNT} parameters",
                self.pso.dimensions
            )));
        }
        if self.iterations == 0 {
            return Err(ConfigError::Invalid("iterations must be at least 1".into()));
        }
        if !(self.evaluation_s.is_finite() && self.evaluation_s >= self.world.control_step_s) {
            return Err(ConfigError::Invalid(format!(
                "evaluation_s must be finite and at least one control step ({} s), got {}",
                self.world.control_step_s, self.evaluation_s
            )));
        }
        if self.world.robots == 0 {
            return Err(ConfigError::Invalid(
                "world.robots must be at least 1".into(),
            ));
        }
        Ok(())
    }

    /// Parse a TOML configuration (missing fields take the defaults) and validate it.
    pub fn from_toml(text: &str) -> Result<Self, ConfigError> {
        let config: Self =
            toml::from_str(text).map_err(|e| ConfigError::Invalid(format!("TOML: {e}")))?;
        config.validate()?;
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
        let c = AdaptationConfig::default();
        c.validate().unwrap();
        assert_eq!(c.steps_per_evaluation(), 1875);
        assert_eq!(c.world.robots, 50);
        assert_eq!(c.iterations, 100);
    }

    #[test]
    fn toml_round_trip_and_partial_files() {
        let c = AdaptationConfig::default();
        let back = AdaptationConfig::from_toml(&c.to_toml()).unwrap();
        assert_eq!(back, c);
        let partial =
            AdaptationConfig::from_toml("iterations = 3\nneighbourhood = \"lbest\"\n").unwrap();
        assert_eq!(partial.iterations, 3);
        assert_eq!(partial.neighbourhood, Neighbourhood::LBEST);
        assert_eq!(partial.world, WorldConfig::default());
    }

    #[test]
    fn bad_files_are_clear_errors() {
        for (text, needle) in [
            ("iteratons = 3", "unknown field"),
            ("iterations = 0", "at least 1"),
            ("evaluation_s = nan", "evaluation_s"),
            ("neighbourhood = \"ring:x\"", "ring:x"),
            ("[pso]\ndimensions = 3", "dimensions"),
            ("[world]\nrobots = 0", "robots"),
            ("[controller]\ncontrol_step_s = 0.032", "control_step_s"),
            ("this is not toml", "TOML"),
        ] {
            let err = AdaptationConfig::from_toml(text).unwrap_err().to_string();
            assert!(err.contains(needle), "{text:?}: {err}");
        }
    }
}
