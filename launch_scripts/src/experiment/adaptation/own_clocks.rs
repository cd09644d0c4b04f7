//! Robots on their own clocks: one [`RobotAdapter`] per robot, as in the adapter nodes over
//! DDS, each fed its own robot's intensity samples on that robot's clock (its control steps
//! so far), so that robots can run slow, die, or move their particles without waiting
//! (`pso.synchrony = "asynchronous"`). Not in the paper, whose robots "are synchronized in
//! their evaluation" (§4.1).
//!
//! The modelling choices, each as over DDS unless said:
//! - A robot's clock counts its own control steps and its adapter measures time in them
//!   (exact in `f64`), so a 120-s evaluation is always 1875 of its own samples; a slowed
//!   robot (`robots.slowdown` = k) takes one every k world steps and holds its wheel command
//!   in between, so its evaluation lasts k × 120 s of the swarm's time.
//! - Messages arrive in the world step they are sent (no latency, no loss); the neighbour
//!   timeout runs on the waiting robot's clock. A robot waiting for its neighbours keeps
//!   running its last candidate, unmeasured; its next evaluation still ends on its own
//!   schedule (`RobotAdapter::poll`).
//! - A lost robot (`robots.lost`) stops where it is, a quarter of an iteration into
//!   `robots.lost_at_iteration` (as `swarm launch --fail-robots`), stays in the arena as an
//!   obstacle that neighbours still sense, and its neighbours stop waiting for it at once
//!   (over DDS they learn it from the simulator after its step timeout).
//! - Scenario phases change on the swarm's nominal schedule: iteration k begins at world
//!   step 2k × (steps per evaluation), whatever each robot's own iteration.
//! - An iteration's record holds, for each kind of evaluation, every result that ended
//!   within the iteration's nominal time, and the targets found in each half of it. With one
//!   clock for all and the synchronous PSO this is the shared-clock driver's record bit for
//!   bit (test `own_clocks_match_the_shared_clock`).

use std::collections::{BTreeMap, VecDeque};

use epuck_interfaces::config::StrategyParams;
use epuck_interfaces::config::{BetweenEvaluations, ExperimentConfig};
use epuck_interfaces::robot::{VelocityCommand, control_steps};
use epuck_interfaces::schedule::EvaluationKind;
use pso_adapter::{AdapterAction, AdapterConfig, Particle, ParticleMessage, RobotAdapter};
use rand_pcg::Pcg64Mcg;

use super::arena::{Arena, robot_rngs};
use super::chosen::{LOSS_INTO_ITERATION, LOST, chosen_robots};
use super::{AdaptationError, Adapters, Evaluation, IterationRecord};
use crate::experiment::watch::EvaluationKind as WatchedKind;
use crate::seeds::Stream;

/// What the robots reported during the current iteration's nominal time.
#[derive(Debug, Default)]
struct Reports {
    personal_best: Vec<(usize, f64)>,
    new_position: Vec<(usize, f64, StrategyParams)>,
}

/// The per-robot PSO state of a run.
pub(super) struct OwnClocks {
    adapters: Vec<RobotAdapter<Pcg64Mcg>>,
    /// Samples each robot has taken: its clock, in its control steps.
    own_steps: Vec<u64>,
    /// The scaled candidate each robot runs.
    running: Vec<StrategyParams>,
    /// For each robot, the robots that have it as a neighbour (who hears its broadcasts).
    listeners: Vec<Vec<usize>>,
    /// The world step whose samples were taken last (the boundary sample of an iteration
    /// is taken at the end of the one before).
    sampled_step: Option<u64>,
    lost_robots: Vec<usize>,
    lost_at_step: Option<u64>,
    reports: Reports,
    /// Non-finite samples by nominal evaluation (world step / steps per evaluation).
    rejected_samples: BTreeMap<u64, u64>,
    /// Neighbour states refused (late or repeated), over the run.
    pub rejected_states: u64,
    /// Particle moves made without some neighbour's state, over the run.
    pub moves_missing_neighbours: u64,
}

impl OwnClocks {
    /// Every robot's adapter, each robot running its first candidate.
    pub(super) fn start(arena: &mut Arena) -> Result<Self, AdaptationError> {
        let (mut own, first) = Self::new(&arena.config)?;
        let mut outbox = VecDeque::new();
        for (i, action) in first.into_iter().enumerate() {
            own.apply(arena, i, vec![action], &mut outbox)?;
        }
        own.deliver(arena, outbox)?;
        Ok(own)
    }

    /// The adapters and every robot's first action.
    fn new(config: &ExperimentConfig) -> Result<(Self, Vec<AdapterAction>), AdaptationError> {
        let n = config.world.robots;
        let rngs = robot_rngs(config.seed, Stream::Particle, n);
        let dt = config.world.control_step_s;
        let adapter_config = AdapterConfig {
            evaluation_s: config.steps_per_evaluation() as f64,
            max_intensity: config.world.emission.max_intensity,
            neighbour_timeout_s: control_steps(config.robots.neighbour_timeout_s, dt),
        };
        let mut adapters = Vec::with_capacity(n);
        let mut first = Vec::with_capacity(n);
        for (i, rng) in rngs.into_iter().enumerate() {
            let (adapter, action) = RobotAdapter::new(
                i,
                n,
                config.neighbourhood,
                config.pso_params(),
                adapter_config,
                rng,
                0.0,
            )?;
            adapters.push(adapter);
            first.push(action);
        }
        let mut listeners = vec![Vec::new(); n];
        for (j, a) in adapters.iter().enumerate() {
            for &i in a.neighbours() {
                listeners[i].push(j);
            }
        }
        let lost_robots = chosen_robots(config.seed, LOST, n, config.robots.lost);
        let per_iteration = config.steps_per_iteration();
        let lost_at_step = (config.robots.lost > 0).then(|| {
            per_iteration * config.robots.lost_at_iteration as u64
                + (LOSS_INTO_ITERATION * per_iteration as f64) as u64
        });
        let space = config.search_space();
        let placeholder = space.scale(&vec![0.5; space.len()])?;
        let own = Self {
            adapters,
            own_steps: vec![0; n],
            running: vec![placeholder; n],
            listeners,
            sampled_step: None,
            lost_robots,
            lost_at_step,
            reports: Reports::default(),
            rejected_samples: BTreeMap::new(),
            rejected_states: 0,
            moves_missing_neighbours: 0,
        };
        Ok((own, first))
    }
}

impl Adapters for OwnClocks {
    fn particles(&self) -> Vec<&Particle> {
        self.adapters.iter().map(RobotAdapter::particle).collect()
    }

    fn run_iteration(
        &mut self,
        arena: &mut Arena,
        iteration: usize,
    ) -> Result<IterationRecord, AdaptationError> {
        self.iteration(arena, iteration)
    }

    fn own_clock_counts(&self) -> Option<(u64, u64)> {
        Some((self.moves_missing_neighbours, self.rejected_states))
    }
}

impl OwnClocks {
    /// Carry out robot `i`'s adapter's actions.
    fn apply(
        &mut self,
        arena: &mut Arena,
        i: usize,
        actions: Vec<AdapterAction>,
        outbox: &mut VecDeque<ParticleMessage>,
    ) -> Result<(), AdaptationError> {
        for action in actions {
            match action {
                AdapterAction::Run { candidate, .. } => {
                    // A fresh controller, as at the start of every shared-clock evaluation.
                    let params = arena.config.search_space().scale(&candidate)?;
                    arena.assign(i, &params)?;
                    // This robot's evaluation begins (on its own clock): its best too.
                    arena.world.reset_best(i);
                    if arena.shares_intensity() {
                        arena.world.set_shared_intensity(i, None);
                    }
                    self.running[i] = params;
                }
                AdapterAction::Broadcast(msg) => outbox.push_back(msg),
                AdapterAction::Evaluated {
                    evaluation,
                    fitness,
                    ..
                } => match evaluation {
                    EvaluationKind::PersonalBest => {
                        self.reports.personal_best.push((i, fitness));
                    }
                    EvaluationKind::NewPosition => {
                        let params = self.running[i].clone();
                        self.reports.new_position.push((i, fitness, params));
                    }
                },
                AdapterAction::Moved { missing, .. } => {
                    if !missing.is_empty() {
                        self.moves_missing_neighbours += 1;
                    }
                }
            }
        }
        Ok(())
    }

    /// Hand every broadcast to the robots that listen to its sender, in the step it was
    /// sent, and what they answer with, until nothing is left.
    fn deliver(
        &mut self,
        arena: &mut Arena,
        mut outbox: VecDeque<ParticleMessage>,
    ) -> Result<(), AdaptationError> {
        while let Some(msg) = outbox.pop_front() {
            let listeners = self.listeners[msg.robot_id].clone();
            for j in listeners {
                if arena.lost[j] {
                    continue;
                }
                // The listener's clock: the time of its latest sample.
                let now = self.own_steps[j].saturating_sub(1) as f64;
                match self.adapters[j].on_neighbour(now, msg.clone()) {
                    Ok(actions) => self.apply(arena, j, actions, &mut outbox)?,
                    Err(_) => self.rejected_states += 1,
                }
            }
        }
        Ok(())
    }

    /// The start of a world step: robots due to be lost are lost, then every robot due
    /// takes its sample (once per step).
    fn begin_step(&mut self, arena: &mut Arena) -> Result<(), AdaptationError> {
        let step = arena.world.steps();
        if self.lost_at_step == Some(step) {
            self.lose(arena)?;
        }
        if self.sampled_step == Some(step) {
            return Ok(());
        }
        let per_evaluation = arena.schedule.steps_per_evaluation();
        let mut outbox = VecDeque::new();
        for i in 0..arena.lost.len() {
            if !arena.due(i, step) {
                continue;
            }
            let intensity = arena.world.intensity(i);
            let now = self.own_steps[i] as f64;
            self.own_steps[i] += 1;
            if !intensity.is_finite() {
                *self
                    .rejected_samples
                    .entry(step / per_evaluation)
                    .or_default() += 1;
            }
            // A timeout first: a robot that moves on it measures this sample already.
            let mut actions = self.adapters[i].poll(now);
            actions.extend(self.adapters[i].on_sample(now, intensity));
            self.apply(arena, i, actions, &mut outbox)?;
        }
        self.deliver(arena, outbox)?;
        self.sampled_step = Some(step);
        Ok(())
    }

    /// `robots.lost`: the chosen robots stop for good; everyone else stops waiting for them.
    fn lose(&mut self, arena: &mut Arena) -> Result<(), AdaptationError> {
        let lost = self.lost_robots.clone();
        for &i in &lost {
            arena.lost[i] = true;
            arena.commands[i] = VelocityCommand::STOP;
        }
        let mut outbox = VecDeque::new();
        for j in 0..arena.lost.len() {
            if arena.lost[j] {
                continue;
            }
            let now = self.own_steps[j].saturating_sub(1) as f64;
            let actions = self.adapters[j].set_unresponsive(now, lost.iter().copied());
            self.apply(arena, j, actions, &mut outbox)?;
        }
        self.deliver(arena, outbox)
    }

    /// One nominal iteration of the schedule (its two evaluations' world steps) of robots on
    /// their own clocks, and its record (module docs).
    fn iteration(
        &mut self,
        arena: &mut Arena,
        iteration: usize,
    ) -> Result<IterationRecord, AdaptationError> {
        debug_assert_eq!(arena.schedule.between(), BetweenEvaluations::Keep);
        let per_evaluation = arena.schedule.steps_per_evaluation();
        let mut found = [arena.world.targets_found(); 3];
        for index in 0..2u32 {
            // Nominal evaluations: robots on their own clocks end theirs one by one.
            let kind = match arena.schedule.kind(index) {
                EvaluationKind::PersonalBest => WatchedKind::PersonalBest,
                EvaluationKind::NewPosition => WatchedKind::NewPosition,
            };
            let span = arena.span(iteration, index, kind);
            let watching = arena.begin_watching(&span)?;
            for _ in 0..per_evaluation {
                self.begin_step(arena)?;
                arena.step_controllers::<false>();
                if watching {
                    arena.watch_step()?;
                }
                arena.world.step(&arena.commands)?;
            }
            arena.end_watching(None)?;
            found[index as usize + 1] = arena.world.targets_found();
            // The next nominal evaluation's world (the next iteration's targets, if its
            // phase changes) is in place before its first sample, as the shared-clock
            // driver places it before its first evaluation's first sample.
            if let Some(next) = arena.schedule.boundary(arena.world.steps(), arena.phase) {
                arena.begin_evaluation(&next)?;
            }
        }
        // The boundary sample ends this iteration's last evaluations.
        self.begin_step(arena)?;
        let first_evaluation = arena
            .schedule
            .slot(arena.schedule.first_step(iteration, 0))
            .evaluation;
        let order = arena.schedule.order();
        let reports = std::mem::take(&mut self.reports);
        let rejected = &mut self.rejected_samples;
        let mut evaluation = |kind: EvaluationKind, individual: Vec<f64>| {
            let half = kind.index(order) as usize;
            Evaluation {
                individual,
                targets_found: found[half + 1] - found[half],
                rejected_samples: rejected
                    .remove(&(first_evaluation + half as u64))
                    .unwrap_or(0),
            }
        };
        let personal_best = evaluation(
            EvaluationKind::PersonalBest,
            reports.personal_best.iter().map(|r| r.1).collect(),
        );
        let new_position = evaluation(
            EvaluationKind::NewPosition,
            reports.new_position.iter().map(|r| r.1).collect(),
        );
        if personal_best.individual.is_empty() || new_position.individual.is_empty() {
            // Cannot happen with a valid configuration (`Adaptation::check`): a robot at full
            // speed survives, and it ends an evaluation of each kind in every iteration.
            return Err(AdaptationError::EmptyIteration { iteration });
        }
        let mut robots: Vec<usize> = reports
            .personal_best
            .iter()
            .map(|r| r.0)
            .chain(reports.new_position.iter().map(|r| r.0))
            .collect();
        robots.sort_unstable();
        robots.dedup();
        Ok(IterationRecord {
            personal_best,
            new_position,
            new_position_params: reports.new_position.iter().map(|r| r.2.clone()).collect(),
            robots: robots.len(),
        })
    }
}
