//! In-process swarm: all particles of §4.1 in one process.

use rand::Rng;

use crate::{Neighbourhood, Particle, ParticleState, PsoError, PsoParams};

/// The whole swarm run in one process, built only from the [`Particle`]
/// methods a single robot uses, so that it is bit-identical to the
/// distributed setting of §4.1 (one particle and one RNG per robot).
#[derive(Debug, Clone)]
pub struct Swarm<R> {
    params: PsoParams,
    neighbourhood: Neighbourhood,
    particles: Vec<Particle>,
    rngs: Vec<R>,
    iteration: u64,
}

fn check_count(what: &'static str, expected: usize, actual: usize) -> Result<(), PsoError> {
    if expected == actual {
        Ok(())
    } else {
        Err(PsoError::CountMismatch {
            what,
            expected,
            actual,
        })
    }
}

impl<R: Rng> Swarm<R> {
    /// Builds `size` particles; particle `i` is initialised by
    /// [`Particle::new`] from `rngs[i]`, which it keeps for all its updates
    /// (each robot owns its RNG).
    pub fn new(
        params: PsoParams,
        neighbourhood: Neighbourhood,
        size: usize,
        mut rngs: Vec<R>,
    ) -> Result<Self, PsoError> {
        params.validate()?;
        if size == 0 {
            return Err(PsoError::EmptySwarm);
        }
        check_count("RNGs", size, rngs.len())?;
        let particles = rngs
            .iter_mut()
            .map(|rng| Particle::new(&params, rng))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Self {
            params,
            neighbourhood,
            particles,
            rngs,
            iteration: 0,
        })
    }

    /// One synchronous PSO iteration (§4.1: all robots are synchronised).
    ///
    /// `personal_best_fitness[i]` is the re-evaluation of particle `i`'s
    /// personal best, `position_fitness[i]` the evaluation of its current
    /// position (both obtained on [`Swarm::evaluation_personal_bests`] /
    /// [`Swarm::evaluation_positions`]). For every particle: record both
    /// (re-evaluation first); then compute every neighbourhood best from the
    /// states AFTER recording; then update every particle with its own RNG.
    ///
    /// All inputs are validated before anything changes.
    pub fn step(
        &mut self,
        personal_best_fitness: &[f64],
        position_fitness: &[f64],
    ) -> Result<(), PsoError> {
        let n = self.particles.len();
        check_count(
            "personal-best fitness values",
            n,
            personal_best_fitness.len(),
        )?;
        check_count("position fitness values", n, position_fitness.len())?;
        if !personal_best_fitness
            .iter()
            .chain(position_fitness)
            .all(|f| f.is_finite())
        {
            return Err(PsoError::NonFiniteFitness);
        }
        for ((p, &pb), &pos) in self
            .particles
            .iter_mut()
            .zip(personal_best_fitness)
            .zip(position_fitness)
        {
            p.record_iteration_with(self.params.first_iteration, pb, pos)?;
        }
        let states: Vec<ParticleState> = self.particles.iter().map(Particle::state).collect();
        for (i, (p, rng)) in self.particles.iter_mut().zip(&mut self.rngs).enumerate() {
            let neighbours = self
                .neighbourhood
                .neighbours_of(i, n)
                .into_iter()
                .map(|j| &states[j]);
            p.update_from_neighbours(neighbours, &self.params, rng)?;
        }
        self.iteration += 1;
        Ok(())
    }
}

impl<R> Swarm<R> {
    /// The parameters the swarm was built with.
    pub fn params(&self) -> &PsoParams {
        &self.params
    }

    /// The neighbourhood topology.
    pub fn neighbourhood(&self) -> Neighbourhood {
        self.neighbourhood
    }

    /// All particles, indexed like the robots.
    pub fn particles(&self) -> &[Particle] {
        &self.particles
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.particles.len()
    }

    /// Always `false`: a swarm has at least one particle.
    pub fn is_empty(&self) -> bool {
        self.particles.is_empty()
    }

    /// Number of completed [`Swarm::step`] calls.
    pub fn iteration(&self) -> u64 {
        self.iteration
    }

    /// Every particle's current position clamped to the evaluation range.
    pub fn evaluation_positions(&self) -> Vec<Vec<f64>> {
        self.particles
            .iter()
            .map(|p| p.evaluation_position(&self.params))
            .collect()
    }

    /// Every particle's personal best clamped to the evaluation range.
    pub fn evaluation_personal_bests(&self) -> Vec<Vec<f64>> {
        self.particles
            .iter()
            .map(|p| p.evaluation_personal_best(&self.params))
            .collect()
    }

    /// Every particle's broadcast state.
    pub fn states(&self) -> Vec<ParticleState> {
        self.particles.iter().map(Particle::state).collect()
    }

    /// Index and particle with the highest personal-best fitness (ties: the
    /// lowest index). Particles without evaluations rank below all others;
    /// before the first step this is particle 0.
    pub fn best_particle(&self) -> (usize, &Particle) {
        let best = best_index(
            self.particles
                .iter()
                .map(|p| (p.personal_best_evaluations(), p.personal_best_fitness())),
        );
        (best, &self.particles[best])
    }

    /// The per-particle RNGs (e.g. to checkpoint them).
    pub fn rngs(&self) -> &[R] {
        &self.rngs
    }
}

/// The index of the best personal best among `(evaluations, fitness)` pairs, in particle
/// order: the highest fitness, the lowest index on ties; a personal best never evaluated
/// ranks below all others; 0 for none. One rule for the in-process [`Swarm`] and for the
/// launcher, which reads the particles from the neighbourhood topic.
pub fn best_index(personal_bests: impl IntoIterator<Item = (u32, f64)>) -> usize {
    let key = |(evaluations, fitness): (u32, f64)| {
        if evaluations == 0 {
            f64::NEG_INFINITY
        } else {
            fitness
        }
    };
    let mut best = (0, f64::NEG_INFINITY);
    for (i, pb) in personal_bests.into_iter().enumerate() {
        let k = key(pb);
        if i == 0 || k > best.1 {
            best = (i, k);
        }
    }
    best.0
}
