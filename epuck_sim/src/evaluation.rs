//! What happens to the world at the start of every evaluation. One definition, used by the
//! in-process driver and by the simulator node, so both runs treat robots and targets the
//! same way.

use crate::{BetweenEvaluations, ScenarioPhase, SimError, World};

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
