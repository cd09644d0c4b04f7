//! What happens to the world at the start of every evaluation. One definition, used by the
//! in-process driver and by the simulator node, so both runs treat robots and targets the
//! same way.

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::{ScenarioPhase, SimError, World};

/// What happens to robots and targets between two evaluations.
///
/// The paper (§4.1) does not say. [`Keep`](Self::Keep) is the default: robots evaluate one
/// after another in the same arena, as they would on real hardware where nobody
/// repositions fifty e-pucks every two minutes, and targets keep their places (found ones
/// have already been moved by the world).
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

impl World {
    /// Prepare the world for an evaluation run under scenario phase `phase`:
    /// with [`BetweenEvaluations::Respawn`] robots and targets are placed again; otherwise
    /// the targets are replaced only when the phase has just changed (§5's switch).
    pub fn begin_evaluation(
        &mut self,
        phase: &ScenarioPhase,
        phase_changed: bool,
        between: BetweenEvaluations,
    ) -> Result<(), SimError> {
        match between {
            BetweenEvaluations::Respawn => {
                self.place_robots()?;
                self.set_targets(phase.targets, phase.power)
            }
            BetweenEvaluations::Keep if phase_changed => {
                self.set_targets(phase.targets, phase.power)
            }
            BetweenEvaluations::Keep => Ok(()),
        }
    }
}
