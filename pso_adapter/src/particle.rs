//! One particle of the noise-resistant PSO: the state a single robot owns.

use rand::{Rng, RngExt};
use serde::{Deserialize, Serialize};

use crate::{PsoError, PsoParams};
use epuck_interfaces::config::FirstIteration;

/// What a robot broadcasts to its neighbours after an iteration's two
/// evaluations (§4.1: robots "communicate the resulting fitness measure").
///
/// `personal_best_fitness` is meaningful only if
/// `personal_best_evaluations > 0`; [`neighbourhood_best`] ignores states
/// without evaluations.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParticleState {
    /// Personal best position (unbounded, as stored; not clamped).
    pub personal_best: Vec<f64>,
    /// Running mean of all evaluations of `personal_best`.
    pub personal_best_fitness: f64,
    /// Number of evaluations averaged into `personal_best_fitness`.
    pub personal_best_evaluations: u32,
}

impl ParticleState {
    /// What an honest robot can broadcast, checked by every receiver (the adapters and the
    /// launcher's monitor) before folding a state in: `dimensions` finite components, a
    /// fitness in [0, 1] (a mean intensity over the sensor's cap) and at least one
    /// evaluation. The error says what is wrong.
    pub fn check(&self, dimensions: usize) -> Result<(), String> {
        check_shared_state(
            &self.personal_best,
            self.personal_best_fitness,
            self.personal_best_evaluations,
            dimensions,
        )
    }

    /// `true` if this state can take part in the neighbourhood-best choice:
    /// it has been evaluated at least once and its fitness is finite.
    pub fn is_usable(&self) -> bool {
        self.personal_best_evaluations > 0 && self.personal_best_fitness.is_finite()
    }
}

/// [`ParticleState::check`] on the fields themselves, for a receiver that holds them in
/// another type (the launcher's message).
pub fn check_shared_state(
    personal_best: &[f64],
    personal_best_fitness: f64,
    personal_best_evaluations: u32,
    dimensions: usize,
) -> Result<(), String> {
    if personal_best.len() != dimensions {
        return Err(format!(
            "personal best has {} values, expected {dimensions}",
            personal_best.len()
        ));
    }
    if !personal_best.iter().all(|x| x.is_finite()) {
        return Err("personal best is not finite".into());
    }
    check_unit_fitness("personal_best_fitness", personal_best_fitness)?;
    if personal_best_evaluations == 0 {
        return Err("personal_best_evaluations is 0".into());
    }
    Ok(())
}

/// A fitness value as a robot measures it: finite and in [0, 1].
pub fn check_unit_fitness(name: &str, f: f64) -> Result<(), String> {
    if f.is_finite() && (0.0..=1.0).contains(&f) {
        Ok(())
    } else {
        Err(format!("{name} = {f} is outside [0, 1]"))
    }
}

/// Chooses the neighbourhood best (the `i'` of §2) among a particle's own
/// state and its neighbours' broadcast states.
///
/// Starts from `own` and replaces the current choice only on STRICTLY greater
/// fitness, so ties keep the particle's own best and otherwise the earliest
/// state in iteration order: the result is deterministic for a given input
/// order. States without evaluations or with non-finite fitness are ignored
/// (if `own` itself is unusable, the first usable neighbour replaces it).
/// If nothing is usable, `own` is returned.
///
/// [`crate::Swarm`] passes neighbours in [`crate::Neighbourhood::neighbours_of`]
/// order; a robot that wants bit-identical results even under exact ties must
/// present them in that order too.
pub fn neighbourhood_best<'a>(
    own: &'a ParticleState,
    others: impl IntoIterator<Item = &'a ParticleState>,
) -> &'a ParticleState {
    let mut best = own;
    for s in others {
        if !s.is_usable() {
            continue;
        }
        if !best.is_usable() || s.personal_best_fitness > best.personal_best_fitness {
            best = s;
        }
    }
    best
}

/// One PSO particle: current position and velocity plus the personal best
/// with its averaged fitness (noise-resistant PSO of Pugh et al., §4.1).
///
/// Positions are unbounded (§4.1: "elements are allowed to change to any
/// value during evolution"); use [`Particle::evaluation_position`] /
/// [`Particle::evaluation_personal_best`] to get what the robot must run.
///
/// The same methods drive both a single robot and the in-process
/// [`crate::Swarm`], so both produce bit-identical particles given the same
/// RNG stream and fitness values.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Particle {
    position: Vec<f64>,
    velocity: Vec<f64>,
    personal_best: Vec<f64>,
    personal_best_fitness: f64,
    personal_best_evaluations: u32,
}

fn check_len(expected: usize, actual: usize) -> Result<(), PsoError> {
    if expected == actual {
        Ok(())
    } else {
        Err(PsoError::DimensionMismatch { expected, actual })
    }
}

fn check_fitness(f: f64) -> Result<(), PsoError> {
    if f.is_finite() {
        Ok(())
    } else {
        Err(PsoError::NonFiniteFitness)
    }
}

impl Particle {
    /// Random initial particle (§2, §4.1).
    ///
    /// Draw order: first `dimensions` uniform values for the position in
    /// \[`initial_position_min`, `initial_position_max`) (one `f64` draw
    /// each, also when min == max), then `dimensions` velocities uniform in
    /// \[−`velocity_limit`, `velocity_limit`\]. The personal best is the
    /// initial position, with no evaluations yet.
    pub fn new<R: Rng + ?Sized>(params: &PsoParams, rng: &mut R) -> Result<Self, PsoError> {
        params.validate()?;
        let d = params.dimensions;
        let (lo, hi) = (params.initial_position_min, params.initial_position_max);
        let position: Vec<f64> = (0..d)
            .map(|_| lo + rng.random::<f64>() * (hi - lo))
            .collect();
        let l = params.velocity_limit;
        let velocity = (0..d).map(|_| rng.random_range(-l..=l)).collect();
        Ok(Self {
            personal_best: position.clone(),
            position,
            velocity,
            personal_best_fitness: 0.0,
            personal_best_evaluations: 0,
        })
    }

    /// Rebuilds a particle from stored parts (e.g. a checkpoint).
    ///
    /// All three vectors must have the same non-zero length and finite
    /// components; `personal_best_fitness` must be finite.
    pub fn from_parts(
        position: Vec<f64>,
        velocity: Vec<f64>,
        state: ParticleState,
    ) -> Result<Self, PsoError> {
        if position.is_empty() {
            return Err(PsoError::InvalidParameter {
                name: "dimensions",
                reason: "must be at least 1",
            });
        }
        check_len(position.len(), velocity.len())?;
        check_len(position.len(), state.personal_best.len())?;
        check_fitness(state.personal_best_fitness)?;
        if !position
            .iter()
            .chain(&velocity)
            .chain(&state.personal_best)
            .all(|x| x.is_finite())
        {
            return Err(PsoError::NonFiniteVector);
        }
        Ok(Self {
            position,
            velocity,
            personal_best: state.personal_best,
            personal_best_fitness: state.personal_best_fitness,
            personal_best_evaluations: state.personal_best_evaluations,
        })
    }

    /// Number of dimensions of this particle.
    pub fn dimensions(&self) -> usize {
        self.position.len()
    }

    /// Current (unbounded) position `x_i`.
    pub fn position(&self) -> &[f64] {
        &self.position
    }

    /// Current velocity `v_i`, always within \[−limit, limit\].
    pub fn velocity(&self) -> &[f64] {
        &self.velocity
    }

    /// Personal best position `x*_i` (unbounded).
    pub fn personal_best(&self) -> &[f64] {
        &self.personal_best
    }

    /// Running mean of all evaluations of the personal best; meaningless
    /// while [`Particle::personal_best_evaluations`] is 0.
    pub fn personal_best_fitness(&self) -> f64 {
        self.personal_best_fitness
    }

    /// How many evaluations are averaged into the personal-best fitness.
    pub fn personal_best_evaluations(&self) -> u32 {
        self.personal_best_evaluations
    }

    /// The current position clamped to the evaluation range: the candidate
    /// the robot actually runs this iteration (§4.1).
    pub fn evaluation_position(&self, params: &PsoParams) -> Vec<f64> {
        params.clamp_for_evaluation(&self.position)
    }

    /// The personal best clamped to the evaluation range: what the robot
    /// re-evaluates this iteration (§4.1).
    pub fn evaluation_personal_best(&self, params: &PsoParams) -> Vec<f64> {
        params.clamp_for_evaluation(&self.personal_best)
    }

    /// Records a re-evaluation of the personal best (first half of an
    /// iteration, §4.1: "reevaluates the previous best locations, averaging
    /// the new fitness value with previous ones").
    ///
    /// `mean ← (n·mean + fitness)/(n+1)`, `n ← n+1`. On a fresh particle
    /// (n = 0) this is simply the first evaluation of its initial position.
    /// Non-finite fitness is rejected and nothing changes.
    pub fn record_personal_best_evaluation(&mut self, fitness: f64) -> Result<(), PsoError> {
        check_fitness(fitness)?;
        let n = self.personal_best_evaluations;
        self.personal_best_fitness = if n == 0 {
            fitness
        } else {
            (f64::from(n) * self.personal_best_fitness + fitness) / (f64::from(n) + 1.0)
        };
        self.personal_best_evaluations = n.saturating_add(1);
        Ok(())
    }

    /// Records the single evaluation of the current position (second half of
    /// an iteration). If the personal best has no evaluations yet, or the
    /// new value is STRICTLY greater than the personal best's running mean,
    /// the current position becomes the personal best with this fitness and
    /// an evaluation count of 1.
    ///
    /// Returns whether the personal best was replaced. Non-finite fitness is
    /// rejected and nothing changes.
    pub fn record_position_evaluation(&mut self, fitness: f64) -> Result<bool, PsoError> {
        check_fitness(fitness)?;
        if self.personal_best_evaluations == 0 || fitness > self.personal_best_fitness {
            self.personal_best.clone_from(&self.position);
            self.personal_best_fitness = fitness;
            self.personal_best_evaluations = 1;
            Ok(true)
        } else {
            Ok(false)
        }
    }

    /// Records both evaluations of one iteration in Pugh's order: first the
    /// personal-best re-evaluation, then the new position's evaluation.
    /// Both values are checked first, so on error nothing changes.
    /// Returns whether the personal best was replaced.
    ///
    /// This is [`FirstIteration::BestOfTwo`] at iteration 0; see
    /// [`record_iteration_with`](Self::record_iteration_with).
    pub fn record_iteration(
        &mut self,
        personal_best_fitness: f64,
        position_fitness: f64,
    ) -> Result<bool, PsoError> {
        self.record_iteration_with(
            FirstIteration::BestOfTwo,
            personal_best_fitness,
            position_fitness,
        )
    }

    /// [`record_iteration`](Self::record_iteration) with the iteration-0 rule: while the
    /// personal best has never been evaluated (it is the initial position, which both
    /// evaluations ran), [`FirstIteration::MeanOfTwo`] starts it at the mean of the two
    /// values, counted as two evaluations, and returns `false`. Later iterations, and
    /// [`FirstIteration::BestOfTwo`], record in Pugh's order.
    pub fn record_iteration_with(
        &mut self,
        first_iteration: FirstIteration,
        personal_best_fitness: f64,
        position_fitness: f64,
    ) -> Result<bool, PsoError> {
        check_fitness(personal_best_fitness)?;
        check_fitness(position_fitness)?;
        if first_iteration == FirstIteration::MeanOfTwo
            && self.personal_best_evaluations == 0
            && self.personal_best == self.position
        {
            self.personal_best_fitness = 0.5 * (personal_best_fitness + position_fitness);
            self.personal_best_evaluations = 2;
            return Ok(false);
        }
        self.record_personal_best_evaluation(personal_best_fitness)?;
        self.record_position_evaluation(position_fitness)
    }

    /// The message this particle's robot broadcasts to its neighbours.
    pub fn state(&self) -> ParticleState {
        ParticleState {
            personal_best: self.personal_best.clone(),
            personal_best_fitness: self.personal_best_fitness,
            personal_best_evaluations: self.personal_best_evaluations,
        }
    }

    /// The PSO move of §2, given the neighbourhood best position `x*_i'`.
    ///
    /// Per dimension j (draw order: r1 then r2, fresh for every j, both
    /// uniform in \[0, 1)):
    /// `v = w·v + pw·r1·(x*_j − x_j) + nw·r2·(x*_i'j − x_j)`, then `v` is
    /// clamped to \[−limit, limit\] (§4.1) and `x += v`.
    ///
    /// Errors (nothing changes, no random numbers drawn) if the parameters
    /// are invalid, if their `dimensions` or `neighbourhood_best`'s length
    /// differ from the particle's, or if `neighbourhood_best` is not finite.
    pub fn update<R: Rng + ?Sized>(
        &mut self,
        neighbourhood_best: &[f64],
        params: &PsoParams,
        rng: &mut R,
    ) -> Result<(), PsoError> {
        params.validate()?;
        check_len(self.dimensions(), params.dimensions)?;
        check_len(self.dimensions(), neighbourhood_best.len())?;
        if !neighbourhood_best.iter().all(|x| x.is_finite()) {
            return Err(PsoError::NonFiniteVector);
        }
        let limit = params.velocity_limit;
        let dims = self
            .position
            .iter_mut()
            .zip(&mut self.velocity)
            .zip(&self.personal_best)
            .zip(neighbourhood_best);
        for (((x, v), &pb), &nb) in dims {
            let r1: f64 = rng.random();
            let r2: f64 = rng.random();
            let new_v = params.inertia * *v
                + params.personal_weight * r1 * (pb - *x)
                + params.neighbourhood_weight * r2 * (nb - *x);
            *v = new_v.clamp(-limit, limit);
            *x += *v;
        }
        Ok(())
    }

    /// Chooses the neighbourhood best from this particle's own state and the
    /// neighbours' broadcast states (see [`neighbourhood_best`]), then
    /// performs [`Particle::update`]. This is the one call a robot makes once
    /// it has recorded its evaluations and received its neighbours' states;
    /// [`crate::Swarm::step`] calls exactly this for every particle.
    ///
    /// Every neighbour state must have the particle's dimensions (checked
    /// before anything changes).
    pub fn update_from_neighbours<'a, R: Rng + ?Sized>(
        &mut self,
        neighbours: impl IntoIterator<Item = &'a ParticleState>,
        params: &PsoParams,
        rng: &mut R,
    ) -> Result<(), PsoError> {
        let neighbours: Vec<&ParticleState> = neighbours.into_iter().collect();
        for s in &neighbours {
            check_len(self.dimensions(), s.personal_best.len())?;
        }
        let own = self.state();
        let best = neighbourhood_best(&own, neighbours).personal_best.clone();
        self.update(&best, params, rng)
    }
}
