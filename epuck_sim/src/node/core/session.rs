//! The world with its experiment clock: which evaluation and PSO iteration a step belongs
//! to, scenario phase switches and (optionally) respawns at evaluation boundaries, all as
//! the [`Schedule`] says (the one the in-process drivers ask too). No DDS.

use epuck_interfaces::robot::VelocityCommand;
use epuck_interfaces::schedule::Schedule;

use crate::{SimError, World};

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
    schedule: Schedule,
    phase: usize,
    found_at_evaluation_start: u64,
}

impl Session {
    /// The world of `world` (seeded `seed`) in the first scenario phase of `schedule`.
    pub fn new(world: crate::WorldConfig, schedule: Schedule, seed: u64) -> Result<Self, SimError> {
        let phase = schedule.phase_index(0);
        let first = schedule.phase(phase);
        let world = World::new(world, first.targets, first.power, seed)?;
        Ok(Self {
            world,
            schedule,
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

    pub fn schedule(&self) -> &Schedule {
        &self.schedule
    }

    /// Evaluations since the start (0-based index of the current one).
    pub fn evaluation_index(&self) -> u64 {
        self.schedule.slot(self.world.steps()).evaluation
    }

    /// Current PSO iteration, 0-based.
    pub fn iteration(&self) -> u64 {
        self.schedule.slot(self.world.steps()).iteration
    }

    /// Evaluation within the iteration (0 = the first of the iteration's two).
    pub fn evaluation_in_iteration(&self) -> u32 {
        self.schedule.slot(self.world.steps()).index_in_iteration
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
        let Some(boundary) = self.schedule.boundary(self.world.steps(), self.phase) else {
            return Ok(StepEvents::default());
        };
        self.world.begin_evaluation(&boundary, &self.schedule)?;
        self.world.reset_bests();
        self.phase = boundary.phase;
        self.found_at_evaluation_start = self.world.targets_found();
        Ok(StepEvents {
            new_evaluation: true,
            phase_changed: boundary.phase_changed,
            respawned: boundary.respawn,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{BetweenEvaluations, Scenario, WorldConfig};
    use epuck_interfaces::config::EvaluationOrder;

    /// `steps` per evaluation, 100 iterations.
    fn schedule(steps: u64, scenario: Scenario, between: BetweenEvaluations) -> Schedule {
        Schedule::new(
            steps,
            100,
            EvaluationOrder::PersonalBestFirst,
            between,
            scenario,
        )
        .unwrap()
    }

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
        let mut s =
            Session::new(small(2), schedule(3, scenario, BetweenEvaluations::Keep), 4).unwrap();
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
            schedule(4, Scenario::paper_static(), BetweenEvaluations::Respawn),
            5,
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
            schedule(5, Scenario::paper_static(), BetweenEvaluations::Keep),
            6,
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
