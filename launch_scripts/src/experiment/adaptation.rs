//! One in-process adaptation run (§4.1): every robot evaluates its own particle, all in the
//! same arena at the same time, two evaluations per PSO iteration. No I/O here: the caller
//! ([`crate::cli`], the reproduction grid) decides what to print and store.
//!
//! The arena ([`arena`]: world, controllers, fitness meters, watcher) and the experiment's
//! clock (`epuck_interfaces::schedule`, the one the simulator node follows too) are shared;
//! the two drivers differ only in how the robots' samples reach their particles
//! ([`Adapters`], chosen once in [`Adaptation::new`]). The paper's robots share one clock
//! ([`shared_clock`]: every evaluation begins and ends for all at once and the swarm moves
//! every particle at the boundary; the default, and the fast one). Robots that are lost or
//! slowed, or run the asynchronous PSO, need a clock each: [`own_clocks`] gives every robot
//! its own PSO adapter, fed its own samples, as the adapter nodes are over DDS.

mod arena;
mod chosen;
mod own_clocks;
mod shared_clock;

pub use chosen::{LOSS_INTO_ITERATION, LOST, SLOWED, chosen_robots};

use epuck_interfaces::config::StrategyParams;
use epuck_sim::World;
use pso_adapter::{Particle, best_index};
use serde::{Deserialize, Serialize};
use std::time::Duration;

use super::watch::{EvaluationKind as WatchedKind, Watcher};
use crate::analysis::statistics::mean_and_sem;
use arena::Arena;
use epuck_interfaces::config::{BetweenEvaluations, ConfigError, ExperimentConfig, Synchrony};
use epuck_interfaces::schedule::Schedule;

/// Where the wall time of evaluations went (see [`Adaptation::evaluate_profiled`]).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct EvaluationProfile {
    /// Observations, fitness samples and controller steps of all robots.
    pub controllers: Duration,
    /// `World::step`: kinematics, contacts, targets, sensors.
    pub world: Duration,
}

/// What one evaluation measured.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Evaluation {
    /// Individual fitness per robot (§4.1): mean perceived intensity / 255, in [0, 1]. Robots
    /// in order; a robot lost during the run has none, and with robots on their own clocks
    /// only those whose evaluation of this kind ended within the iteration are listed.
    pub individual: Vec<f64>,
    /// Group fitness (§4.1): targets found by all robots during this evaluation.
    pub targets_found: u64,
    /// Intensity samples the fitness meters rejected as non-finite (should stay 0).
    pub rejected_samples: u64,
}

impl Evaluation {
    /// Mean and standard error of the individual fitness over the robots.
    pub fn individual_mean_sem(&self) -> (f64, f64) {
        mean_and_sem(&self.individual)
    }
}

/// One completed PSO iteration: the two evaluations and where the swarm stands after it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IterationOutcome {
    /// 0-based iteration.
    pub iteration: usize,
    /// Index of the scenario phase that was active.
    pub phase: usize,
    /// The re-evaluation of every personal best (run first in Pugh's order, the default).
    pub personal_best: Evaluation,
    /// The evaluation of every new position.
    pub new_position: Evaluation,
    /// The search parameters each robot ran for its new-position evaluation.
    pub new_position_params: Vec<StrategyParams>,
    /// Index and running-mean fitness of the best personal best after this iteration.
    pub best_particle: usize,
    pub best_personal_best_fitness: f64,
    /// Simulated time at the end of the iteration.
    pub sim_time_s: f64,
    /// Robots with a result in this iteration (every robot when they share one clock).
    pub robots: usize,
}

impl IterationOutcome {
    /// Iteration `iteration` of `schedule`, as `record` measured it, with `best` (the best
    /// particle's index and running-mean personal-best fitness) after it, ending at
    /// simulated time `sim_time_s`. The one construction for every driver.
    pub fn new(
        schedule: &Schedule,
        iteration: usize,
        record: IterationRecord,
        best: (usize, f64),
        sim_time_s: f64,
    ) -> Self {
        Self {
            iteration,
            phase: schedule.phase_index(iteration as u64),
            personal_best: record.personal_best,
            new_position: record.new_position,
            new_position_params: record.new_position_params,
            best_particle: best.0,
            best_personal_best_fitness: best.1,
            sim_time_s,
            robots: record.robots,
        }
    }
}

/// The best-found solution at the end of a run (§4.2): every particle's final personal
/// best re-evaluated `reevaluations` times on its own robot, the one with the highest mean
/// individual fitness chosen, and that one run on all robots `group_evaluations` times.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BestFound {
    /// Index of the chosen particle (its robot's).
    pub particle: usize,
    /// Its (clamped, scaled) parameters.
    pub params: StrategyParams,
    /// Mean individual fitness of each particle's personal best over the re-evaluations
    /// (0 for a robot lost during the run: it takes no part).
    pub reevaluation_means: Vec<f64>,
    /// Targets found in each evaluation of the chosen solution on all robots.
    pub group_fitness: Vec<u64>,
    /// Mean individual fitness (over robots, then evaluations) of the chosen solution on
    /// all robots.
    pub individual_fitness: f64,
}

impl BestFound {
    /// Mean targets found per evaluation with the chosen solution.
    pub fn group_fitness_mean(&self) -> f64 {
        self.group_fitness.iter().sum::<u64>() as f64 / self.group_fitness.len().max(1) as f64
    }
}

/// Why a run stopped with an error. Configuration errors are caught by
/// [`Adaptation::new`]; the others mean a bug or a non-finite value from the world.
#[derive(Debug, thiserror::Error)]
pub enum AdaptationError {
    #[error(transparent)]
    Config(#[from] ConfigError),
    #[error(transparent)]
    Sim(#[from] epuck_sim::SimError),
    #[error(transparent)]
    Pso(#[from] pso_adapter::PsoError),
    #[error(transparent)]
    Params(#[from] epuck_search::ParamError),
    #[error("robot {robot} measured no valid intensity sample during an evaluation")]
    NoSamples { robot: usize },
    #[error("expected {expected} parameter sets (one per robot), got {got}")]
    ParamCount { expected: usize, got: usize },
    #[error("no robot finished an evaluation of each kind in iteration {iteration}")]
    EmptyIteration { iteration: usize },
    #[error("watching the run: {0}")]
    Watch(String),
}

/// How the robots' samples reach their particles: the one thing the two drivers do
/// differently (module docs). Both run on the same [`Arena`] and [`epuck_interfaces::schedule::Schedule`].
trait Adapters {
    /// Every robot's particle, in robot order.
    fn particles(&self) -> Vec<&Particle>;
    /// Run iteration `iteration`'s two evaluations in `arena` and move the particles.
    fn run_iteration(
        &mut self,
        arena: &mut Arena,
        iteration: usize,
    ) -> Result<IterationRecord, AdaptationError>;
    /// With robots on their own clocks: particle moves made without some neighbour's state
    /// and neighbour states refused (late or repeated), over the run so far.
    fn own_clock_counts(&self) -> Option<(u64, u64)> {
        None
    }
}

/// What an iteration's two evaluations measured: by an in-process driver, or gathered from
/// the adapter nodes' states over DDS (`launch::monitor`). [`IterationOutcome::new`] makes
/// the iteration's row of it.
#[derive(Debug, Clone, PartialEq)]
pub struct IterationRecord {
    /// The re-evaluation of every personal best.
    pub personal_best: Evaluation,
    /// The evaluation of every new position.
    pub new_position: Evaluation,
    /// The search parameters each robot ran for its new-position evaluation.
    pub new_position_params: Vec<StrategyParams>,
    /// Robots with a result in this iteration.
    pub robots: usize,
}

/// The state of one in-process adaptation run.
pub struct Adaptation {
    arena: Arena,
    adapters: Box<dyn Adapters>,
    /// Iterations completed so far.
    iteration: usize,
}

impl Adaptation {
    /// Does `config` need robots with clocks of their own (robots lost or slowed, the
    /// asynchronous PSO, or `robots.own_clocks`)?
    pub fn uses_own_clocks(config: &ExperimentConfig) -> bool {
        config.robots.own_clocks
            || config.robots.disturbed()
            || config.pso.synchrony == Synchrony::Asynchronous
    }

    /// Can this driver run `config`? Its validation plus what the drivers cannot do:
    /// callers check before they make output directories.
    pub fn check(config: &ExperimentConfig) -> Result<(), AdaptationError> {
        config.validate()?;
        if Self::uses_own_clocks(config)
            && config.between_evaluations == BetweenEvaluations::Respawn
        {
            // Respawning places every robot again at a boundary all robots share.
            return Err(ConfigError::invalid(
                "between_evaluations",
                "respawn needs an evaluation boundary all robots share; robots on their own \
                 clocks (robots.lost, robots.slowed, robots.own_clocks, asynchronous PSO) \
                 have none: use keep",
            )
            .into());
        }
        if Self::uses_own_clocks(config) && config.robots.neighbour_timeout_s >= config.evaluation_s
        {
            // Evaluations keep their schedule through a wait, so a robot that waited an
            // evaluation or longer would have lost the whole next one.
            return Err(ConfigError::invalid(
                "robots.neighbour_timeout_s",
                format!(
                    "({} s) must be shorter than an evaluation ({} s) with robots on their own \
                     clocks",
                    config.robots.neighbour_timeout_s, config.evaluation_s
                ),
            )
            .into());
        }
        Ok(())
    }

    /// Validate the configuration, place robots and targets, initialise the particles.
    pub fn new(config: ExperimentConfig) -> Result<Self, AdaptationError> {
        Self::check(&config)?;
        let own_clocks = Self::uses_own_clocks(&config);
        let mut arena = Arena::new(config)?;
        let adapters: Box<dyn Adapters> = if own_clocks {
            Box::new(own_clocks::OwnClocks::start(&mut arena)?)
        } else {
            Box::new(shared_clock::SharedClock::new(&arena.config)?)
        };
        Ok(Self {
            arena,
            adapters,
            iteration: 0,
        })
    }

    pub fn config(&self) -> &ExperimentConfig {
        &self.arena.config
    }

    /// Watch the run from now on ([`super::watch`]); replaces an earlier watcher.
    pub fn set_watcher(&mut self, watcher: Box<dyn Watcher>) {
        self.arena.watcher = Some(watcher);
    }

    /// The watcher, taken back (to finish what it writes).
    pub fn take_watcher(&mut self) -> Option<Box<dyn Watcher>> {
        self.arena.watcher.take()
    }

    pub fn world(&self) -> &World {
        &self.arena.world
    }

    /// Every robot's particle, in robot order (a lost robot's as it was when lost).
    pub fn particles(&self) -> Vec<&Particle> {
        self.adapters.particles()
    }

    /// With robots on their own clocks: particle moves made without some neighbour's state
    /// and neighbour states refused (late or repeated), over the run so far.
    pub fn own_clock_counts(&self) -> Option<(u64, u64)> {
        self.adapters.own_clock_counts()
    }

    /// The robots lost so far.
    pub fn lost_robots(&self) -> Vec<usize> {
        let lost = &self.arena.lost;
        (0..lost.len()).filter(|&i| lost[i]).collect()
    }

    /// Lose the `robots.lost` robots now, the ones an adaptation with this seed loses at
    /// `robots.lost_at_iteration` ([`chosen_robots`]): they stop for good, stay in the arena
    /// as obstacles and are neither sampled nor stepped. For evaluations of fixed
    /// parameters, which have no iterations to be lost in (the swarm of issue #10 after its
    /// loss); the PSO adapters are not told, so it is not for a run that adapts afterwards.
    pub fn lose_robots_now(&mut self) {
        let config = &self.arena.config;
        let lost = chosen_robots(config.seed, LOST, self.arena.lost.len(), config.robots.lost);
        for i in lost {
            self.arena.lost[i] = true;
            self.arena.commands[i] = epuck_interfaces::robot::VelocityCommand::STOP;
        }
    }

    /// Robots whose controllers are slowed (`robots.slowed`).
    pub fn slowed_robots(&self) -> Vec<usize> {
        let period = &self.arena.period;
        (0..period.len()).filter(|&i| period[i] > 1).collect()
    }

    /// Every particle's current position clamped to the evaluation range.
    pub fn evaluation_positions(&self) -> Vec<Vec<f64>> {
        let pso = self.arena.config.pso_params();
        self.particles()
            .iter()
            .map(|p| p.evaluation_position(&pso))
            .collect()
    }

    /// Every particle's personal best clamped to the evaluation range.
    pub fn evaluation_personal_bests(&self) -> Vec<Vec<f64>> {
        let pso = self.arena.config.pso_params();
        self.particles()
            .iter()
            .map(|p| p.evaluation_personal_best(&pso))
            .collect()
    }

    /// Index and particle with the highest personal-best fitness among the robots not lost
    /// ([`best_index`]'s rule: ties to the lowest index, never-evaluated ones last).
    pub fn best_particle(&self) -> (usize, &Particle) {
        let particles = self.particles();
        let best = best_index(particles.iter().zip(&self.arena.lost).map(|(p, &lost)| {
            if lost {
                (0, 0.0)
            } else {
                (p.personal_best_evaluations(), p.personal_best_fitness())
            }
        }));
        (best, particles[best])
    }

    /// Iterations completed so far.
    pub fn iteration(&self) -> usize {
        self.iteration
    }

    /// Whether every configured iteration has run.
    pub fn is_done(&self) -> bool {
        self.iteration >= self.arena.config.iterations
    }

    /// Scale normalised particle positions to search parameters (clamped to [0, 1] first,
    /// §4.1).
    pub fn scale(&self, normalised: &[Vec<f64>]) -> Result<Vec<StrategyParams>, AdaptationError> {
        self.arena.scale(normalised)
    }

    /// Run one evaluation of `evaluation_s` with robot `i` running `params[i]`, outside the
    /// adaptation's iterations (the scenario phase in force stays; the schedule's
    /// `extra_boundary`).
    ///
    /// Every controller is reset first; with [`epuck_sim::BetweenEvaluations::Respawn`] robots
    /// and targets are re-placed (but for the run's first evaluation). Individual fitness
    /// samples the intensity each robot observes at each control step (1875 samples for
    /// 120 s at 64 ms).
    pub fn evaluate(&mut self, params: &[StrategyParams]) -> Result<Evaluation, AdaptationError> {
        self.evaluate_extra::<false>(
            params,
            WatchedKind::Fixed,
            &mut EvaluationProfile::default(),
        )
    }

    /// [`evaluate`](Self::evaluate), also timing the controllers (observation, fitness
    /// sample, controller step) apart from the world step. The clock reads cost ≈ 2 × 1875
    /// × 25 ns per evaluation; results are identical to `evaluate`.
    pub fn evaluate_profiled(
        &mut self,
        params: &[StrategyParams],
        profile: &mut EvaluationProfile,
    ) -> Result<Evaluation, AdaptationError> {
        self.evaluate_extra::<true>(params, WatchedKind::Fixed, profile)
    }

    fn evaluate_extra<const PROFILE: bool>(
        &mut self,
        params: &[StrategyParams],
        kind: WatchedKind,
        profile: &mut EvaluationProfile,
    ) -> Result<Evaluation, AdaptationError> {
        let a = &mut self.arena;
        let boundary = a.schedule.extra_boundary(a.world.steps(), a.phase);
        let span = a.span(self.iteration, 0, kind);
        a.evaluate::<PROFILE>(params, &boundary, span, profile)
    }

    /// The §4.2 best-found selection, run after the last iteration in the same arena (the
    /// robots stay where adaptation left them unless `between_evaluations` is `respawn`).
    /// Uses `reevaluations + group_evaluations` evaluations; at least one of each.
    pub fn best_found(
        &mut self,
        reevaluations: usize,
        group_evaluations: usize,
    ) -> Result<BestFound, AdaptationError> {
        let (reevaluations, group_evaluations) = (reevaluations.max(1), group_evaluations.max(1));
        let n = self.arena.controllers.len();
        let pbest_params = self.scale(&self.evaluation_personal_bests())?;
        let taking_part = self.arena.taking_part();
        let mut sums = vec![0.0; n];
        let mut profile = EvaluationProfile::default();
        for k in 0..reevaluations {
            let e = self.evaluate_extra::<false>(
                &pbest_params,
                WatchedKind::BestFound(k),
                &mut profile,
            )?;
            for (&i, f) in taking_part.iter().zip(&e.individual) {
                sums[i] += f;
            }
        }
        let reevaluation_means: Vec<f64> = sums.iter().map(|s| s / reevaluations as f64).collect();
        // Highest mean among the robots not lost; ties go to the lowest index.
        let particle = taking_part.iter().copied().fold(taking_part[0], |best, i| {
            if reevaluation_means[i] > reevaluation_means[best] {
                i
            } else {
                best
            }
        });
        let chosen = vec![pbest_params[particle].clone(); n];
        let mut group_fitness = Vec::with_capacity(group_evaluations);
        let mut individual = 0.0;
        for k in 0..group_evaluations {
            let kind = WatchedKind::BestFound(reevaluations + k);
            let e = self.evaluate_extra::<false>(&chosen, kind, &mut profile)?;
            group_fitness.push(e.targets_found);
            individual += e.individual_mean_sem().0;
        }
        Ok(BestFound {
            particle,
            params: pbest_params[particle].clone(),
            reevaluation_means,
            group_fitness,
            individual_fitness: individual / group_evaluations as f64,
        })
    }

    /// One PSO iteration on the schedule: its two evaluations (the scenario's phase switch
    /// at its first, if any) and the particles' moves, by the run's driver; then the
    /// iteration's outcome, made here for both drivers.
    pub fn run_iteration(&mut self) -> Result<IterationOutcome, AdaptationError> {
        let iteration = self.iteration;
        let record = self.adapters.run_iteration(&mut self.arena, iteration)?;
        let (best_particle, best) = self.best_particle();
        let outcome = IterationOutcome::new(
            &self.arena.schedule,
            iteration,
            record,
            (best_particle, best.personal_best_fitness()),
            self.arena.world.time_s(),
        );
        self.iteration += 1;
        Ok(outcome)
    }
}
