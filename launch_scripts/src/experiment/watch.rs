//! Looking at an in-process run while it runs. A [`Watcher`] (a bag recorder, an
//! animation) is asked at the start of every evaluation whether it wants it, and for the
//! ones it wants it is handed the world, the commands and what each controller is doing
//! at every control step. An evaluation nobody watches costs one call at its start.

use epuck_interfaces::robot::{Activity, VelocityCommand};
use epuck_sim::World;

use super::Evaluation;

/// What an evaluation is for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EvaluationKind {
    /// Re-evaluating every personal best (§4.1, noise-resistant PSO).
    PersonalBest,
    /// Evaluating every new position.
    NewPosition,
    /// The §4.2 best-found selection: re-evaluating the final personal bests, then running
    /// the chosen one on every robot (the `k`-th evaluation of the selection).
    BestFound(usize),
    /// Fixed parameters, no adaptation (`swarm evaluate`, baselines).
    Fixed,
}

/// Which evaluation of a run, and where it lies in the world's steps.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct EvaluationSpan {
    /// 0-based PSO iteration (the iteration count, after the last one, for the best-found
    /// selection).
    pub iteration: usize,
    /// 0 for the iteration's first evaluation in the arena, 1 for its second (which one is
    /// the personal best's depends on `pso.evaluation_order`).
    pub index_in_iteration: u32,
    pub kind: EvaluationKind,
    /// The world step the evaluation begins at.
    pub first_step: u64,
    /// Its control steps.
    pub steps: u64,
}

/// An error of a watcher; it stops the run (a recording that cannot be written must not
/// end silently).
pub type WatchError = Box<dyn std::error::Error + Send + Sync>;

/// An observer of an in-process run (module docs).
pub trait Watcher {
    /// Whether to watch the evaluation that is about to begin.
    fn wants(&mut self, span: &EvaluationSpan) -> bool;

    /// A watched evaluation begins; `world` is already as its first step sees it (targets
    /// replaced at a scenario switch, robots placed again with `respawn`).
    fn begin(&mut self, span: &EvaluationSpan, world: &World) -> Result<(), WatchError>;

    /// One control step of a watched evaluation: `world` as every robot observed it at
    /// this step, the commands the controllers answered and what they are doing.
    fn step(
        &mut self,
        world: &World,
        commands: &[VelocityCommand],
        activity: &[Activity],
    ) -> Result<(), WatchError>;

    /// The watched evaluation is over: `world` after its last step, and what it measured
    /// (`None` with robots on their own clocks, whose evaluations end robot by robot).
    fn end(&mut self, world: &World, result: Option<&Evaluation>) -> Result<(), WatchError>;

    /// The run is over, or stopped early: write out what is still held, and say in a line
    /// what was written. Called once, by whoever set the watcher.
    fn finish(&mut self) -> Result<String, WatchError>;
}
