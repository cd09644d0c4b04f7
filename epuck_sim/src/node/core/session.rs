//! The world with its experiment clock: which evaluation and PSO iteration a step belongs
//! to, scenario phase switches and (optionally) respawns at evaluation boundaries. No DDS.
//!
//! Evaluation `e` covers steps `[e·S, (e+1)·S)` with `S = round(evaluation_s /
//! control_step_s)`, iteration `k` covers evaluations `[k·E, (k+1)·E)` (E = 2, §4.1), exactly as
//! the in-process run counts them. At the first step of an iteration whose scenario phase
//! differs from the current one the targets are replaced (§5); with `respawn` robots and
//! targets are placed again at the first step of every evaluation but the first.

use epuck_interfaces::robot::VelocityCommand;

use epuck_interfaces::config::ConfigError;

use crate::{BetweenEvaluations, Scenario, SimError, World};

/// What changed in the world with one step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct StepEvents {
    /// This step began a new evaluation.
    pub new_evaluation: bool,
    /// The scenario phase changed (targets replaced).
    pub phase_changed: bool,
    /// Robots and targets were placed again (`respawn`).
    pub respawned: bool,
}

pub struct Session {
    world: World,
    scenario: Scenario,
    steps_per_evaluation: u64,
    evaluations_per_iteration: u32,
    between: BetweenEvaluations,
    phase: usize,
    found_at_evaluation_start: u64,
}

impl Session {
    /// The world of `world` (seeded `seed`) with its first scenario phase, counting
    /// evaluations of `steps_per_evaluation` steps, `evaluations_per_iteration` per iteration.
    pub fn new(
        world: crate::WorldConfig,
        scenario: Scenario,
        seed: u64,
        steps_per_evaluation: u64,
        evaluations_per_iteration: u32,
        between: BetweenEvaluations,
    ) -> Result<Self, SimError> {
        scenario.validate()?;
        if steps_per_evaluation == 0 || evaluations_per_iteration == 0 {
            return Err(ConfigError::invalid(
                "evaluation_s",
                "an evaluation needs at least one step and an iteration one evaluation",
            )
            .into());
        }
        let phase = scenario.phase_index_at(0);
        let first = &scenario.phases[phase];
        let world = World::new(world, first.targets, first.power, seed)?;
        Ok(Self {
            world,
            scenario,
            steps_per_evaluation,
            evaluations_per_iteration,
            between,
            phase,
            found_at_evaluation_start: 0,
        })
    }

    pub fn world(&self) -> &World {
        &self.world
    }

    /// Mutable world, for scripted set-ups in tests.
    pub fn world_mut(&mut self) -> &mut World {
        &mut self.world
    }

    /// Evaluations since the start (0-based index of the current one).
    pub fn evaluation_index(&self) -> u64 {
        self.world.steps() / self.steps_per_evaluation
    }

    /// Current PSO iteration, 0-based.
    pub fn iteration(&self) -> u64 {
        self.evaluation_index() / u64::from(self.evaluations_per_iteration)
    }

    /// Evaluation within the iteration (0 = personal bests, 1 = new positions).
    pub fn evaluation_in_iteration(&self) -> u32 {
        (self.evaluation_index() % u64::from(self.evaluations_per_iteration)) as u32
    }

    /// Index of the scenario phase in force.
    pub fn phase(&self) -> usize {
        self.phase
    }

    /// Targets found since the current evaluation began (group fitness so far).
    pub fn targets_found_in_evaluation(&self) -> u64 {
        self.world.targets_found() - self.found_at_evaluation_start
    }

    /// One control step with one command per robot.
    pub fn step(&mut self, commands: &[VelocityCommand]) -> Result<StepEvents, SimError> {
        self.world.step(commands)?;
        let mut events = StepEvents::default();
        if !self.world.steps().is_multiple_of(self.steps_per_evaluation) {
            return Ok(events);
        }
        events.new_evaluation = true;
        let iteration = usize::try_from(self.iteration()).unwrap_or(usize::MAX);
        let phase = self.scenario.phase_index_at(iteration);
        if phase != self.phase {
            self.phase = phase;
            events.phase_changed = true;
        }
        let p = &self.scenario.phases[self.phase];
        self.world
            .begin_evaluation(p, events.phase_changed, self.between)?;
        events.respawned = self.between == BetweenEvaluations::Respawn;
        self.found_at_evaluation_start = self.world.targets_found();
        Ok(events)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::WorldConfig;

    fn small(robots: usize) -> WorldConfig {
        WorldConfig {
            robots,
            ..WorldConfig::default()
        }
    }

    #[test]
    fn evaluations_and_iterations_are_counted_in_steps_and_phases_switch() {
        let scenario = Scenario::paper_non_static();
        // 3 steps per evaluation, 2 per iteration: phase 1 begins at iteration 50 = step 300.
        let mut s = Session::new(small(2), scenario, 4, 3, 2, BetweenEvaluations::Keep).unwrap();
        let stop = [VelocityCommand::STOP; 2];
        assert_eq!(s.world().targets().len(), 3);
        let mut switched_at = None;
        for _ in 0..310 {
            let e = s.step(&stop).unwrap();
            assert_eq!(e.new_evaluation, s.world().steps().is_multiple_of(3));
            if e.phase_changed {
                assert!(switched_at.is_none());
                switched_at = Some(s.world().steps());
            }
        }
        assert_eq!(switched_at, Some(300));
        assert_eq!(s.world().targets().len(), 10);
        assert!(s.world().targets().iter().all(|t| t.power == 10.0));
        assert_eq!(s.iteration(), 51); // step 310 = evaluation 103
        assert_eq!(s.evaluation_in_iteration(), 1);
    }

    #[test]
    fn respawn_moves_robots_at_evaluation_boundaries_only() {
        let mut s = Session::new(
            small(3),
            Scenario::paper_static(),
            5,
            4,
            2,
            BetweenEvaluations::Respawn,
        )
        .unwrap();
        let stop = [VelocityCommand::STOP; 3];
        let before = s.world().pose(0);
        for _ in 0..3 {
            assert!(!s.step(&stop).unwrap().respawned);
            assert_eq!(
                s.world().pose(0),
                before,
                "stopped robots stay within an evaluation"
            );
        }
        assert!(s.step(&stop).unwrap().respawned);
        assert_ne!(s.world().pose(0), before);
    }

    #[test]
    fn targets_found_in_evaluation_restarts_at_boundaries() {
        let mut s = Session::new(
            small(1),
            Scenario::paper_static(),
            6,
            5,
            2,
            BetweenEvaluations::Keep,
        )
        .unwrap();
        // Put a target under the robot: it is found at the next step.
        let p = s.world().pose(0);
        s.world_mut().set_target(
            0,
            crate::Target {
                x_m: p.x_m,
                y_m: p.y_m,
                power: 10.0,
            },
        );
        s.step(&[VelocityCommand::STOP]).unwrap();
        assert!(s.targets_found_in_evaluation() >= 1);
        for _ in 1..5 {
            s.step(&[VelocityCommand::STOP]).unwrap();
        }
        assert_eq!(s.world().steps(), 5);
        assert_eq!(s.targets_found_in_evaluation(), 0);
        assert!(s.world().targets_found() >= 1);
    }
}
