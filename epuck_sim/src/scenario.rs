//! Scenarios as data: which targets the arena holds, from which PSO iteration on.
//!
//! The paper's static case (§4.1) and its non-static case (§5) are two configurations of the
//! same type, not two code paths.

use serde::{Deserialize, Serialize};

use crate::SimError;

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
                targets: 3,
                power: 10.0,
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
                    targets: 3,
                    power: 3.0,
                },
                ScenarioPhase {
                    from_iteration: 50,
                    targets: 10,
                    power: 10.0,
                },
            ],
        }
    }

    /// A scenario by its name (`static`, `non-static`).
    pub fn named(name: &str) -> Result<Self, SimError> {
        match name {
            "static" => Ok(Self::paper_static()),
            "non-static" | "nonstatic" | "non_static" => Ok(Self::paper_non_static()),
            other => Err(SimError::Config(format!(
                "unknown scenario {other:?}: use \"static\" or \"non-static\", or give phases in a config file"
            ))),
        }
    }

    pub fn validate(&self) -> Result<(), SimError> {
        let Some(first) = self.phases.first() else {
            return Err(SimError::Config(
                "a scenario needs at least one phase".into(),
            ));
        };
        if first.from_iteration != 0 {
            return Err(SimError::Config(
                "the first scenario phase must start at iteration 0".into(),
            ));
        }
        if self
            .phases
            .windows(2)
            .any(|w| w[1].from_iteration <= w[0].from_iteration)
        {
            return Err(SimError::Config(
                "scenario phases must start at increasing iterations".into(),
            ));
        }
        if let Some(p) = self
            .phases
            .iter()
            .find(|p| !(p.power.is_finite() && p.power >= 0.0))
        {
            return Err(SimError::Config(format!(
                "target power must be finite and >= 0, got {}",
                p.power
            )));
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
