//! Scenarios as data: which targets the arena holds, from which PSO iteration on; and what
//! happens to robots and targets between two evaluations.
//!
//! The paper's static case (§4.1) and its non-static case (§5) are two configurations of the
//! same type, not two code paths.

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use super::ConfigError;
use crate::paper;

/// One stretch of an experiment with a fixed set of targets.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioPhase {
    /// First PSO iteration (0-based) of this phase.
    pub from_iteration: usize,
    /// Number of targets in the arena.
    pub targets: usize,
    /// Emission power P of every target.
    pub power: f64,
}

/// A list of phases ordered by `from_iteration`; the first starts at iteration 0.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    pub name: String,
    pub phases: Vec<ScenarioPhase>,
}

impl Scenario {
    /// §4.1: three targets of power 10 throughout.
    pub fn paper_static() -> Self {
        Self {
            name: "static".into(),
            phases: vec![ScenarioPhase {
                from_iteration: 0,
                targets: paper::STATIC_TARGETS,
                power: paper::STATIC_POWER,
            }],
        }
    }

    /// §5: three targets of power 3, then ten targets of power 10 after 50 iterations.
    pub fn paper_non_static() -> Self {
        Self {
            name: "non-static".into(),
            phases: vec![
                ScenarioPhase {
                    from_iteration: 0,
                    targets: paper::NON_STATIC_FIRST_TARGETS,
                    power: paper::NON_STATIC_FIRST_POWER,
                },
                ScenarioPhase {
                    from_iteration: paper::NON_STATIC_SWITCH_ITERATION,
                    targets: paper::NON_STATIC_SECOND_TARGETS,
                    power: paper::NON_STATIC_SECOND_POWER,
                },
            ],
        }
    }

    /// A scenario by its name (`static`, `non-static`).
    pub fn named(name: &str) -> Result<Self, ConfigError> {
        match name {
            "static" => Ok(Self::paper_static()),
            "non-static" | "nonstatic" | "non_static" => Ok(Self::paper_non_static()),
            other => Err(ConfigError::invalid(
                "scenario",
                format!(
                    "unknown scenario {other:?}: use \"static\" or \"non-static\", or give phases in a config file"
                ),
            )),
        }
    }

    pub fn validate(&self) -> Result<(), ConfigError> {
        // The name becomes part of output paths (`runs/adapt-<scenario>-…`, a grid's cells).
        if self.name.is_empty()
            || !self
                .name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
        {
            return Err(ConfigError::invalid(
                "scenario.name",
                format!("{:?}: use letters, digits, '-' and '_' only", self.name),
            ));
        }
        let Some(first) = self.phases.first() else {
            return Err(ConfigError::invalid(
                "scenario.phases",
                "a scenario needs at least one phase",
            ));
        };
        if first.from_iteration != 0 {
            return Err(ConfigError::invalid(
                "scenario.phases",
                "the first phase must start at iteration 0",
            ));
        }
        if self
            .phases
            .windows(2)
            .any(|w| w[1].from_iteration <= w[0].from_iteration)
        {
            return Err(ConfigError::invalid(
                "scenario.phases",
                "phases must start at increasing iterations",
            ));
        }
        let max = super::limits::MAX_TARGETS;
        if let Some(p) = self.phases.iter().find(|p| p.targets > max) {
            return Err(ConfigError::invalid(
                "scenario.phases.targets",
                format!("must be at most {max}, got {}", p.targets),
            ));
        }
        if let Some(p) = self
            .phases
            .iter()
            .find(|p| !(p.power.is_finite() && p.power >= 0.0))
        {
            return Err(ConfigError::invalid(
                "scenario.phases.power",
                format!("must be finite and >= 0, got {}", p.power),
            ));
        }
        Ok(())
    }

    /// Index of the phase in force at `iteration`.
    pub fn phase_index_at(&self, iteration: usize) -> usize {
        self.phases
            .iter()
            .rposition(|p| p.from_iteration <= iteration)
            .unwrap_or(0)
    }

    /// The phase in force at `iteration`.
    pub fn phase_at(&self, iteration: usize) -> &ScenarioPhase {
        &self.phases[self.phase_index_at(iteration)]
    }
}

/// What happens to robots and targets between two evaluations.
///
/// The paper (§4.1) does not say. [`Keep`](Self::Keep) is the default: robots evaluate one
/// after another in the same arena, as they would on real hardware where nobody
/// repositions fifty e-pucks every two minutes, and targets keep their places (found ones
/// have already been moved by the world). The world carries it out
/// (`epuck_sim::World::begin_evaluation`), for the in-process driver and the simulator node
/// alike.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum BetweenEvaluations {
    /// Robots stay where the last evaluation left them; targets stay.
    #[default]
    Keep,
    /// Robots are placed again at random and all targets are re-placed at random.
    Respawn,
}

impl fmt::Display for BetweenEvaluations {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::Keep => "keep",
            Self::Respawn => "respawn",
        })
    }
}

impl FromStr for BetweenEvaluations {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "keep" => Ok(Self::Keep),
            "respawn" => Ok(Self::Respawn),
            _ => Err(format!("expected `keep` or `respawn`, got `{s}`")),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn non_static_switches_at_fifty() {
        let s = Scenario::paper_non_static();
        s.validate().unwrap();
        assert_eq!(s.phase_at(0).targets, 3);
        assert_eq!(s.phase_at(49).power, 3.0);
        assert_eq!(s.phase_at(50).targets, 10);
        assert_eq!(s.phase_at(99).power, 10.0);
    }

    #[test]
    fn bad_scenarios_are_rejected() {
        assert!(Scenario::named("dynamic").is_err());
        let mut s = Scenario::paper_non_static();
        s.phases[1].from_iteration = 0;
        assert!(s.validate().is_err());
        let mut s = Scenario::paper_static();
        s.phases[0].power = f64::NAN;
        assert!(s.validate().is_err());
        assert!(
            Scenario {
                name: "x".into(),
                phases: vec![]
            }
            .validate()
            .is_err()
        );
    }
}
