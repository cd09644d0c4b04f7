//! The arena both drivers share: the world, every robot's controller and fitness meter, the
//! robots lost or slowed, the scenario phase in force and the run's watcher. One control
//! step, one evaluation's boundary and the watcher's calls are written here once.

use std::time::Instant;

use epuck_interfaces::config::{ExperimentConfig, ParamError, SharedIntensity, StrategyParams};
use epuck_interfaces::robot::{Activity, VelocityCommand};
use epuck_interfaces::schedule::{Boundary, Schedule};
use epuck_search::strategy::RobotContext;
use epuck_search::{SearchController, strategies};
use epuck_sim::World;
use pso_adapter::FitnessMeter;
use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;

use super::chosen::{SLOWED, chosen_robots};
use super::{AdaptationError, Evaluation, EvaluationProfile};
use crate::experiment::watch::{EvaluationKind as WatchedKind, EvaluationSpan, Watcher};
use crate::seeds::{Stream, derive};

pub(super) struct Arena {
    pub(super) config: ExperimentConfig,
    pub(super) schedule: Schedule,
    pub(super) world: World,
    pub(super) controllers: Vec<SearchController>,
    controller_rngs: Vec<Pcg64Mcg>,
    pub(super) meters: Vec<FitnessMeter>,
    pub(super) commands: Vec<VelocityCommand>,
    /// Robot `i`'s control loop runs on the world steps divisible by `period[i]` (1; a
    /// slowed robot's `robots.slowdown`).
    pub(super) period: Vec<u64>,
    /// Robots lost so far: they stand still and are neither sampled nor stepped.
    pub(super) lost: Vec<bool>,
    /// The scenario phase in force (index into the scenario's phases).
    pub(super) phase: usize,
    /// An observer of the run (a recording, an animation), if any ([`super::super::watch`]).
    pub(super) watcher: Option<Box<dyn Watcher>>,
    /// What each controller is doing, filled only in watched evaluations.
    activity: Vec<Activity>,
    /// The evaluation in progress is watched.
    watching: bool,
}

/// The per-robot random streams of `stream` for `n` robots of a run seeded `seed`.
pub(super) fn robot_rngs(seed: u64, stream: Stream, n: usize) -> Vec<Pcg64Mcg> {
    (0..n as u64)
        .map(|i| Pcg64Mcg::seed_from_u64(derive(seed, stream, i)))
        .collect()
}

impl Arena {
    /// Robots and targets placed for the schedule's first phase, every controller with
    /// placeholder parameters (each evaluation sets each robot's own).
    pub(super) fn new(config: ExperimentConfig) -> Result<Self, AdaptationError> {
        let schedule = Schedule::of(&config)?;
        let n = config.world.robots;
        let phase = schedule.phase_index(0);
        let first = schedule.phase(phase);
        let world = World::new(
            config.world.clone(),
            first.targets,
            first.power,
            config.world_seed(),
        )?;
        let mut period = vec![1; n];
        if config.robots.slowed > 0 {
            for i in chosen_robots(config.seed, SLOWED, n, config.robots.slowed) {
                period[i] = u64::from(config.robots.slowdown);
            }
        }
        let space = config.search_space();
        let start = space.scale(&vec![0.5; space.len()])?;
        let controller = config.controller_config();
        // One build per robot: a strategy may depend on which robot it runs on (the sweep's
        // strip).
        let controllers = (0..n)
            .map(|i| {
                let robot = RobotContext::of(&config, i);
                let strategy = strategies::build(&start, &controller, &config.strategies, &robot)?;
                Ok(SearchController::with_strategy(
                    controller.clone(),
                    strategy,
                ))
            })
            .collect::<Result<Vec<_>, AdaptationError>>()?;
        let meter = FitnessMeter::new(config.world.emission.max_intensity)?;
        Ok(Self {
            controllers,
            controller_rngs: robot_rngs(config.seed, Stream::Controller, n),
            meters: vec![meter; n],
            commands: vec![VelocityCommand::STOP; n],
            world,
            period,
            lost: vec![false; n],
            phase,
            watcher: None,
            activity: vec![Activity::default(); n],
            watching: false,
            schedule,
            config,
        })
    }

    /// Begin the evaluation at `boundary`: the world as the schedule says (targets of a new
    /// phase, robots placed again), the phase in force updated.
    pub(super) fn begin_evaluation(&mut self, boundary: &Boundary) -> Result<(), AdaptationError> {
        self.world.begin_evaluation(boundary, &self.schedule)?;
        self.phase = boundary.phase;
        Ok(())
    }

    /// Scale normalised particle positions to the strategy's parameters (clamped to [0, 1]
    /// first, §4.1).
    pub(super) fn scale(
        &self,
        normalised: &[Vec<f64>],
    ) -> Result<Vec<StrategyParams>, AdaptationError> {
        let space = self.config.search_space();
        normalised.iter().map(|p| Ok(space.scale(p)?)).collect()
    }

    /// Give robot `i`'s controller `params` (of the configuration's strategy) and reset it,
    /// as at the start of every evaluation.
    pub(super) fn assign(
        &mut self,
        i: usize,
        params: &StrategyParams,
    ) -> Result<(), AdaptationError> {
        let running = self.config.model.controller.strategy;
        if params.strategy() != running {
            return Err(ParamError::Strategy {
                strategy: running.name(),
                reason: format!(
                    "robot {i} was given parameters of strategy {}",
                    params.strategy().name()
                ),
            }
            .into());
        }
        self.controllers[i].set_params(params.values())?;
        self.controllers[i].reset();
        Ok(())
    }

    /// One evaluation of the schedule's length from `boundary`, robot `i` running
    /// `params[i]`, measured by the robots' fitness meters (the shared clock): every
    /// controller and meter reset first. `span` says what a watcher is told; `PROFILE`
    /// times the controllers apart from the world step.
    pub(super) fn evaluate<const PROFILE: bool>(
        &mut self,
        params: &[StrategyParams],
        boundary: &Boundary,
        span: EvaluationSpan,
        profile: &mut EvaluationProfile,
    ) -> Result<Evaluation, AdaptationError> {
        let n = self.controllers.len();
        if params.len() != n {
            return Err(AdaptationError::ParamCount {
                expected: n,
                got: params.len(),
            });
        }
        self.begin_evaluation(boundary)?;
        // Every robot's evaluation begins: what it reports as its best starts here.
        self.world.reset_bests();
        for (i, p) in params.iter().enumerate() {
            self.assign(i, p)?;
            self.meters[i].reset();
        }
        if self.shares_intensity() {
            for i in 0..n {
                self.world.set_shared_intensity(i, None);
            }
        }
        let found_before = self.world.targets_found();
        if self.begin_watching(&span)? {
            for _ in 0..span.steps {
                self.step_controllers::<true>();
                self.watch_step()?;
                self.world.step(&self.commands)?;
            }
        } else {
            for _ in 0..span.steps {
                let t0 = PROFILE.then(Instant::now);
                self.step_controllers::<true>();
                let t1 = PROFILE.then(Instant::now);
                self.world.step(&self.commands)?;
                if let (Some(t0), Some(t1)) = (t0, t1) {
                    profile.controllers += t1 - t0;
                    profile.world += t1.elapsed();
                }
            }
        }
        let individual = self
            .meters
            .iter()
            .enumerate()
            .filter(|&(robot, _)| !self.lost[robot])
            .map(|(robot, m)| m.fitness().ok_or(AdaptationError::NoSamples { robot }))
            .collect::<Result<Vec<_>, _>>()?;
        let evaluation = Evaluation {
            individual,
            targets_found: self.world.targets_found() - found_before,
            rejected_samples: self.meters.iter().map(FitnessMeter::rejected).sum(),
        };
        self.end_watching(Some(&evaluation))?;
        Ok(evaluation)
    }

    /// The span of an evaluation of `kind` beginning now.
    pub(super) fn span(
        &self,
        iteration: usize,
        index_in_iteration: u32,
        kind: WatchedKind,
    ) -> EvaluationSpan {
        EvaluationSpan {
            iteration,
            index_in_iteration,
            kind,
            first_step: self.world.steps(),
            steps: self.schedule.steps_per_evaluation(),
        }
    }

    /// Does a controller share something other than its latest sample? It tells the world
    /// after every control step; neighbours read it at the next (a robot's broadcast
    /// reaches the others one control step later, whatever the robots' order).
    pub(super) fn shares_intensity(&self) -> bool {
        self.config.model.controller.shared_intensity != SharedIntensity::LatestSample
    }

    /// Does robot `i` run its control loop at world step `step` (not lost, not held by
    /// its slowdown)? A robot that is not slowed is due at every step: checked first, as
    /// the remainder is an integer division for every robot at every step.
    pub(super) fn due(&self, i: usize, step: u64) -> bool {
        let period = self.period[i];
        !self.lost[i] && (period == 1 || step.is_multiple_of(period))
    }

    /// One control step of every robot due at this world step: observe, record the
    /// sample in the robot's fitness meter (`RECORD`: the shared-clock evaluation; on their
    /// own clocks the adapters measure), command; then what the controllers share.
    pub(super) fn step_controllers<const RECORD: bool>(&mut self) {
        let step = self.world.steps();
        for i in 0..self.controllers.len() {
            if !self.due(i, step) {
                continue;
            }
            let robot = self.world.robot(i);
            let obs = robot.observe();
            if RECORD {
                self.meters[i].record(obs.intensity);
            }
            self.commands[i] = self.controllers[i].step(&obs, &mut self.controller_rngs[i]);
        }
        if self.shares_intensity() {
            for i in 0..self.controllers.len() {
                if self.due(i, step) {
                    let shared = self.controllers[i].shared_intensity();
                    self.world.set_shared_intensity(i, shared);
                }
            }
        }
    }

    /// Ask the watcher about `span`; `true` (and the watcher told) if it watches it.
    pub(super) fn begin_watching(
        &mut self,
        span: &EvaluationSpan,
    ) -> Result<bool, AdaptationError> {
        let Some(w) = self.watcher.as_mut() else {
            return Ok(false);
        };
        self.watching = w.wants(span);
        if self.watching {
            w.begin(span, &self.world)
                .map_err(|e| AdaptationError::Watch(e.to_string()))?;
        }
        Ok(self.watching)
    }

    /// Hand the watcher this control step (world as observed, commands, activities).
    pub(super) fn watch_step(&mut self) -> Result<(), AdaptationError> {
        let Some(w) = self.watcher.as_mut().filter(|_| self.watching) else {
            return Ok(());
        };
        for (a, c) in self.activity.iter_mut().zip(&self.controllers) {
            *a = c.activity();
        }
        w.step(&self.world, &self.commands, &self.activity)
            .map_err(|e| AdaptationError::Watch(e.to_string()))
    }

    pub(super) fn end_watching(
        &mut self,
        result: Option<&Evaluation>,
    ) -> Result<(), AdaptationError> {
        if !std::mem::take(&mut self.watching) {
            return Ok(());
        }
        match self.watcher.as_mut() {
            Some(w) => w
                .end(&self.world, result)
                .map_err(|e| AdaptationError::Watch(e.to_string())),
            None => Ok(()),
        }
    }

    /// The robots not lost, in order (never empty: `robots.lost` < `world.robots`).
    pub(super) fn taking_part(&self) -> Vec<usize> {
        (0..self.lost.len()).filter(|&i| !self.lost[i]).collect()
    }
}
