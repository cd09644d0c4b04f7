//! Behavioural tests of the noise-resistant PSO core (Pugh & Martinoli §2, §4.1).

use epuck_interfaces::config::FirstIteration;
use pso_adapter::neighbourhood_best;
use pso_adapter::{Neighbourhood, Particle, ParticleState, PsoError, PsoParams, Swarm};
use rand::{RngExt, SeedableRng};
use rand_distr::{Distribution, Normal};
use rand_pcg::Pcg64Mcg;

fn rng(seed: u64) -> Pcg64Mcg {
    Pcg64Mcg::seed_from_u64(seed)
}

fn rngs(base: u64, n: usize) -> Vec<Pcg64Mcg> {
    (0..n as u64).map(|i| rng(base * 1000 + i)).collect()
}

fn state(fitness: f64, evaluations: u32, tag: f64) -> ParticleState {
    ParticleState {
        personal_best: vec![tag; 4],
        personal_best_fitness: fitness,
        personal_best_evaluations: evaluations,
    }
}

const CENTRE: [f64; 4] = [0.2, 0.7, 0.4, 0.9];

fn true_fitness(x: &[f64]) -> f64 {
    let d2: f64 = x.iter().zip(CENTRE).map(|(a, c)| (a - c).powi(2)).sum();
    1.0 - d2 / x.len() as f64
}

#[test]
fn new_particle_respects_initial_ranges() {
    let params = PsoParams::default();
    let mut r = rng(1);
    for _ in 0..200 {
        let p = Particle::new(&params, &mut r).unwrap();
        assert_eq!(p.dimensions(), 4);
        assert!(p.position().iter().all(|x| (0.0..1.0).contains(x)));
        assert!(p.velocity().iter().all(|v| (-0.5..=0.5).contains(v)));
        assert_eq!(p.personal_best(), p.position());
        assert_eq!(p.personal_best_evaluations(), 0);
    }
    let bad = PsoParams {
        velocity_limit: 0.0,
        ..Default::default()
    };
    assert!(matches!(
        Particle::new(&bad, &mut r),
        Err(PsoError::Config(_))
    ));
}

#[test]
fn update_follows_the_equation_and_draw_order() {
    let params = PsoParams::default();
    let mut r = rng(7);
    let mut p = Particle::new(&params, &mut r).unwrap();
    p.record_iteration(0.5, 0.4).unwrap();
    let nb = [0.9, 0.1, 0.3, 0.8];
    let (x0, v0, pb) = (
        p.position().to_vec(),
        p.velocity().to_vec(),
        p.personal_best().to_vec(),
    );
    let mut reference_rng = r.clone();
    p.update(&nb, &params, &mut r).unwrap();
    for j in 0..4 {
        let r1: f64 = reference_rng.random();
        let r2: f64 = reference_rng.random();
        let v = (0.6 * v0[j] + 2.0 * r1 * (pb[j] - x0[j]) + 2.0 * r2 * (nb[j] - x0[j]))
            .clamp(-0.5, 0.5);
        assert_eq!(p.velocity()[j].to_bits(), v.to_bits());
        assert_eq!(p.position()[j].to_bits(), (x0[j] + v).to_bits());
    }
    // Both RNGs consumed exactly 2 * dimensions draws.
    assert_eq!(r.random::<u64>(), reference_rng.random::<u64>());
}

#[test]
fn velocity_is_clamped_after_update() {
    let params = PsoParams {
        inertia: 50.0,
        personal_weight: 1e6,
        neighbourhood_weight: 1e6,
        ..Default::default()
    };
    let mut r = rng(3);
    let mut p = Particle::new(&params, &mut r).unwrap();
    p.record_iteration(0.1, 0.1).unwrap();
    let mut hit_limit = false;
    for k in 0..50 {
        let nb = if k % 2 == 0 { [100.0; 4] } else { [-100.0; 4] };
        p.update(&nb, &params, &mut r).unwrap();
        assert!(
            p.velocity().iter().all(|v| v.abs() <= 0.5),
            "{:?}",
            p.velocity()
        );
        hit_limit |= p.velocity().iter().any(|v| v.abs() == 0.5);
    }
    assert!(
        hit_limit,
        "huge weights must drive the velocity to the limit"
    );
}

#[test]
fn evaluation_is_clamped_but_position_stays_unbounded() {
    let params = PsoParams::default();
    let p = Particle::from_parts(
        vec![-0.3, 1.7, 0.5, 1.0],
        vec![0.0; 4],
        ParticleState {
            personal_best: vec![2.5, -1.0, 0.25, 0.0],
            personal_best_fitness: 0.3,
            personal_best_evaluations: 2,
        },
    )
    .unwrap();
    assert_eq!(p.evaluation_position(&params), vec![0.0, 1.0, 0.5, 1.0]);
    assert_eq!(
        p.evaluation_personal_best(&params),
        vec![1.0, 0.0, 0.25, 0.0]
    );
    assert_eq!(p.position(), &[-0.3, 1.7, 0.5, 1.0]);
    assert_eq!(p.personal_best(), &[2.5, -1.0, 0.25, 0.0]);

    // Movement beyond the range is kept: the stored position leaves [0, 1].
    let mut r = rng(11);
    let mut q = Particle::new(&params, &mut r).unwrap();
    q.record_iteration(0.0, 0.0).unwrap();
    for _ in 0..20 {
        q.update(&[5.0; 4], &params, &mut r).unwrap();
    }
    assert!(q.position().iter().any(|&x| x > 1.0));
    assert!(q.evaluation_position(&params).iter().all(|&x| x <= 1.0));
}

#[test]
fn running_mean_of_reevaluations_and_replacement() {
    let params = PsoParams::default();
    let mut r = rng(5);
    let mut p = Particle::new(&params, &mut r).unwrap();
    let initial = p.position().to_vec();
    for f in [0.2, 0.4, 0.9] {
        p.record_personal_best_evaluation(f).unwrap();
    }
    assert!((p.personal_best_fitness() - 0.5).abs() < 1e-12);
    assert_eq!(p.personal_best_evaluations(), 3);

    // Move away so that "position" differs from the personal best.
    p.update(&[0.9; 4], &params, &mut r).unwrap();
    let moved = p.position().to_vec();
    assert_ne!(moved, initial);

    // Worse and equal values do not replace (strict comparison).
    assert!(!p.record_position_evaluation(0.3).unwrap());
    let mean = p.personal_best_fitness();
    assert!(!p.record_position_evaluation(mean).unwrap());
    assert_eq!(p.personal_best(), initial.as_slice());
    assert_eq!(p.personal_best_evaluations(), 3);

    // A single better value replaces it with count 1.
    assert!(p.record_position_evaluation(0.51).unwrap());
    assert_eq!(p.personal_best(), moved.as_slice());
    assert_eq!(p.personal_best_fitness(), 0.51);
    assert_eq!(p.personal_best_evaluations(), 1);
}

#[test]
fn fresh_particle_first_iteration() {
    let params = PsoParams::default();
    let mut p = Particle::new(&params, &mut rng(9)).unwrap();
    // First re-evaluation of the initial position is its first evaluation.
    p.record_personal_best_evaluation(0.7).unwrap();
    assert_eq!(
        (p.personal_best_fitness(), p.personal_best_evaluations()),
        (0.7, 1)
    );
    // A fresh particle with no evaluation at all accepts any position value.
    let mut q = Particle::new(&params, &mut rng(9)).unwrap();
    assert!(q.record_position_evaluation(-3.0).unwrap());
    assert_eq!(
        (q.personal_best_fitness(), q.personal_best_evaluations()),
        (-3.0, 1)
    );
    // record_iteration: re-evaluation first (mean of 0.2 then compared to 0.6).
    let mut s = Particle::new(&params, &mut rng(9)).unwrap();
    assert!(s.record_iteration(0.2, 0.6).unwrap());
    assert_eq!(
        (s.personal_best_fitness(), s.personal_best_evaluations()),
        (0.6, 1)
    );
}

#[test]
fn first_iteration_best_of_two_or_mean_of_two() {
    let params = PsoParams::default();
    // Best of two (default): the better value, counted once.
    let mut best = Particle::new(&params, &mut rng(9)).unwrap();
    best.record_iteration_with(FirstIteration::BestOfTwo, 0.2, 0.6)
        .unwrap();
    assert_eq!(
        (
            best.personal_best_fitness(),
            best.personal_best_evaluations()
        ),
        (0.6, 1)
    );
    // Mean of two: both evaluations ran the initial position, so they are averaged.
    let mut mean = Particle::new(&params, &mut rng(9)).unwrap();
    let initial = mean.position().to_vec();
    assert!(
        !mean
            .record_iteration_with(FirstIteration::MeanOfTwo, 0.2, 0.6)
            .unwrap()
    );
    assert_eq!(mean.personal_best(), initial.as_slice());
    assert!((mean.personal_best_fitness() - 0.4).abs() < 1e-12);
    assert_eq!(mean.personal_best_evaluations(), 2);
    // Later iterations are Pugh's: (2 · 0.4 + 0.1) / 3 = 0.3, then 0.35 > 0.3 replaces.
    mean.update(&[0.9; 4], &params, &mut rng(3)).unwrap();
    assert!(
        mean.record_iteration_with(FirstIteration::MeanOfTwo, 0.1, 0.35)
            .unwrap()
    );
    assert_eq!(
        (
            mean.personal_best_fitness(),
            mean.personal_best_evaluations()
        ),
        (0.35, 1)
    );
}

#[test]
fn non_finite_fitness_is_rejected_without_change() {
    let params = PsoParams::default();
    let mut p = Particle::new(&params, &mut rng(2)).unwrap();
    p.record_iteration(0.4, 0.3).unwrap();
    let before = p.clone();
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        assert_eq!(
            p.record_personal_best_evaluation(bad),
            Err(PsoError::NonFiniteFitness)
        );
        assert_eq!(
            p.record_position_evaluation(bad),
            Err(PsoError::NonFiniteFitness)
        );
        assert_eq!(
            p.record_iteration(0.5, bad),
            Err(PsoError::NonFiniteFitness)
        );
        assert_eq!(
            p.record_iteration(bad, 0.5),
            Err(PsoError::NonFiniteFitness)
        );
        assert_eq!(p, before);
    }

    let mut swarm = Swarm::new(params, Neighbourhood::lbest(), 3, rngs(1, 3)).unwrap();
    let before: Vec<Particle> = swarm.particles().to_vec();
    assert_eq!(
        swarm.step(&[0.1, 0.2, 0.3], &[0.1, f64::NAN, 0.3]),
        Err(PsoError::NonFiniteFitness)
    );
    assert_eq!(swarm.particles(), before.as_slice());
    assert_eq!(swarm.iteration(), 0);
}

#[test]
fn neighbourhood_best_picks_highest_and_ignores_invalid() {
    let own = state(0.5, 3, 0.0);
    let others = [
        state(0.6, 1, 1.0),
        state(f64::NAN, 2, 2.0),
        state(0.9, 0, 3.0), // not evaluated: ignored
        state(0.8, 2, 4.0),
        state(f64::INFINITY, 1, 5.0),
        state(0.8, 1, 6.0), // tie with an earlier one: earlier wins
    ];
    let best = neighbourhood_best(&own, &others);
    assert_eq!(best.personal_best[0], 4.0);

    // Own wins ties and when nobody is better.
    let tie = [state(0.5, 1, 1.0), state(0.4, 1, 2.0)];
    assert_eq!(neighbourhood_best(&own, &tie).personal_best[0], 0.0);
    assert_eq!(neighbourhood_best(&own, []).personal_best[0], 0.0);

    // Unusable own state is replaced by the first usable neighbour.
    let fresh = state(0.0, 0, 9.0);
    let low = [state(f64::NAN, 1, 1.0), state(-0.2, 1, 2.0)];
    assert_eq!(neighbourhood_best(&fresh, &low).personal_best[0], 2.0);
}

#[test]
fn update_rejects_dimension_mismatch_and_non_finite() {
    let params = PsoParams::default();
    let mut r = rng(4);
    let mut p = Particle::new(&params, &mut r).unwrap();
    let before = p.clone();
    assert_eq!(
        p.update(&[0.5; 3], &params, &mut r),
        Err(PsoError::DimensionMismatch {
            expected: 4,
            actual: 3
        })
    );
    assert_eq!(
        p.update(&[0.5, f64::NAN, 0.5, 0.5], &params, &mut r),
        Err(PsoError::NonFiniteVector)
    );
    let other = PsoParams {
        dimensions: 5,
        ..Default::default()
    };
    assert!(matches!(
        p.update(&[0.5; 4], &other, &mut r),
        Err(PsoError::DimensionMismatch { .. })
    ));
    let wrong = ParticleState {
        personal_best: vec![0.1; 2],
        personal_best_fitness: 0.1,
        personal_best_evaluations: 1,
    };
    assert!(matches!(
        p.update_from_neighbours([&wrong], &params, &mut r),
        Err(PsoError::DimensionMismatch { .. })
    ));
    assert_eq!(p, before);
}

#[test]
fn swarm_rejects_bad_construction_and_input() {
    let params = PsoParams::default();
    assert_eq!(
        Swarm::new(params.clone(), Neighbourhood::gbest(), 0, rngs(1, 0)).unwrap_err(),
        PsoError::EmptySwarm
    );
    assert!(matches!(
        Swarm::new(params.clone(), Neighbourhood::gbest(), 3, rngs(1, 2)),
        Err(PsoError::CountMismatch { .. })
    ));
    let mut s = Swarm::new(params, Neighbourhood::gbest(), 3, rngs(1, 3)).unwrap();
    assert!(matches!(
        s.step(&[0.1; 3], &[0.1; 2]),
        Err(PsoError::CountMismatch { .. })
    ));
    assert_eq!(s.len(), 3);
    assert!(!s.is_empty());
}

/// Noisy fitness of §4.1's kind: true fitness plus Gaussian noise, σ = 0.1.
fn noisy_fitnesses(points: &[Vec<f64>], noise: &mut Pcg64Mcg) -> Vec<f64> {
    let normal = Normal::new(0.0, 0.1).unwrap();
    points
        .iter()
        .map(|x| true_fitness(x) + normal.sample(noise))
        .collect()
}

#[test]
fn distributed_robots_match_in_process_swarm_bit_for_bit() {
    const N: usize = 50;
    for neighbourhood in [
        Neighbourhood::lbest(),
        Neighbourhood::ibest(),
        Neighbourhood::gbest(),
    ] {
        let params = PsoParams::default();
        let mut swarm = Swarm::new(params.clone(), neighbourhood, N, rngs(42, N)).unwrap();

        // Each "robot" owns its particle and RNG and only sees broadcasts.
        let mut robot_rngs = rngs(42, N);
        let mut robots: Vec<Particle> = robot_rngs
            .iter_mut()
            .map(|r| Particle::new(&params, r).unwrap())
            .collect();
        assert_eq!(robots.as_slice(), swarm.particles());

        let mut noise_a = rng(777);
        let mut noise_b = rng(777);
        for _ in 0..10 {
            // In-process.
            let pb = noisy_fitnesses(&swarm.evaluation_personal_bests(), &mut noise_a);
            let pos = noisy_fitnesses(&swarm.evaluation_positions(), &mut noise_a);
            swarm.step(&pb, &pos).unwrap();

            // Distributed: every robot evaluates, records, broadcasts.
            let pb_pts: Vec<Vec<f64>> = robots
                .iter()
                .map(|r| r.evaluation_personal_best(&params))
                .collect();
            let pos_pts: Vec<Vec<f64>> = robots
                .iter()
                .map(|r| r.evaluation_position(&params))
                .collect();
            let pb = noisy_fitnesses(&pb_pts, &mut noise_b);
            let pos = noisy_fitnesses(&pos_pts, &mut noise_b);
            let mut inbox: Vec<(usize, ParticleState)> = Vec::new();
            for (i, robot) in robots.iter_mut().enumerate() {
                robot.record_iteration(pb[i], pos[i]).unwrap();
                inbox.push((i, robot.state()));
            }
            // Each robot keeps only its neighbours' messages, in ring order.
            for (i, (robot, r)) in robots.iter_mut().zip(&mut robot_rngs).enumerate() {
                let heard: Vec<&ParticleState> = neighbourhood
                    .neighbours_of(i, N)
                    .into_iter()
                    .map(|j| &inbox.iter().find(|(k, _)| *k == j).unwrap().1)
                    .collect();
                robot.update_from_neighbours(heard, &params, r).unwrap();
            }
        }
        for (a, b) in robots.iter().zip(swarm.particles()) {
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(a.position()), bits(b.position()));
            assert_eq!(bits(a.velocity()), bits(b.velocity()));
            assert_eq!(bits(a.personal_best()), bits(b.personal_best()));
            assert_eq!(
                a.personal_best_fitness().to_bits(),
                b.personal_best_fitness().to_bits()
            );
            assert_eq!(a.personal_best_evaluations(), b.personal_best_evaluations());
        }
        assert_eq!(swarm.iteration(), 10);
    }
}

fn mean_true_pbest_fitness<R>(swarm: &Swarm<R>) -> f64 {
    let pts = swarm.evaluation_personal_bests();
    pts.iter().map(|x| true_fitness(x)).sum::<f64>() / pts.len() as f64
}

fn run_noisy(
    seed: u64,
    neighbourhood: Neighbourhood,
    iterations: usize,
) -> (f64, f64, Swarm<Pcg64Mcg>) {
    let mut swarm = Swarm::new(PsoParams::default(), neighbourhood, 50, rngs(seed, 50)).unwrap();
    let mut noise = rng(seed ^ 0xdead_beef);
    let initial = mean_true_pbest_fitness(&swarm);
    for _ in 0..iterations {
        let pb = noisy_fitnesses(&swarm.evaluation_personal_bests(), &mut noise);
        let pos = noisy_fitnesses(&swarm.evaluation_positions(), &mut noise);
        swarm.step(&pb, &pos).unwrap();
    }
    let fin = mean_true_pbest_fitness(&swarm);
    (initial, fin, swarm)
}

#[test]
fn noisy_optimisation_improves_personal_bests() {
    for seed in [1, 2, 3] {
        let (initial, fin, swarm) = run_noisy(seed, Neighbourhood::ibest(), 40);
        eprintln!("seed {seed}: initial {initial:.4} final {fin:.4}");
        assert!(
            fin > initial + 0.08,
            "seed {seed}: initial {initial:.4} final {fin:.4}"
        );
        let (_, best) = swarm.best_particle();
        assert!(best.personal_best_evaluations() >= 1);
        assert!(
            swarm
                .particles()
                .iter()
                .all(|p| p.personal_best_fitness() <= best.personal_best_fitness())
        );
    }
}

#[test]
fn same_seed_same_result_different_seed_differs() {
    let (_, a, sa) = run_noisy(10, Neighbourhood::ibest(), 15);
    let (_, b, sb) = run_noisy(10, Neighbourhood::ibest(), 15);
    let (_, c, sc) = run_noisy(11, Neighbourhood::ibest(), 15);
    assert_eq!(a.to_bits(), b.to_bits());
    assert_eq!(sa.particles(), sb.particles());
    assert_ne!(sa.particles(), sc.particles());
    assert_ne!(a.to_bits(), c.to_bits());
}

#[test]
fn best_particle_is_the_highest_personal_best() {
    let mut s = Swarm::new(PsoParams::default(), Neighbourhood::lbest(), 4, rngs(3, 4)).unwrap();
    assert_eq!(s.best_particle().0, 0);
    s.step(&[0.1, 0.7, 0.3, 0.7], &[0.0, 0.0, 0.0, 0.0])
        .unwrap();
    assert_eq!(s.best_particle().0, 1);
    assert_eq!(s.best_particle().1.personal_best_fitness(), 0.7);
}

#[test]
fn serde_forms() {
    let p: PsoParams = serde_json::from_str(r#"{"inertia": 0.7}"#).unwrap();
    assert_eq!(p.inertia, 0.7);
    assert_eq!(p.dimensions, 4);
    assert!(serde_json::from_str::<PsoParams>(r#"{"inertai": 0.7}"#).is_err());
    let p = PsoParams::default();
    let back: PsoParams = serde_json::from_str(&serde_json::to_string(&p).unwrap()).unwrap();
    assert_eq!(back, p);

    assert_eq!(
        serde_json::to_string(&Neighbourhood::gbest()).unwrap(),
        r#""gbest""#
    );
    assert_eq!(
        serde_json::to_string(&Neighbourhood::ibest()).unwrap(),
        r#""ibest""#
    );
    let n: Neighbourhood = serde_json::from_str(r#""ring:1""#).unwrap();
    assert_eq!(n, Neighbourhood::lbest());

    let st = Particle::new(&p, &mut rng(1)).unwrap().state();
    let back: ParticleState = serde_json::from_str(&serde_json::to_string(&st).unwrap()).unwrap();
    assert_eq!(back, st);
}

mod properties {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig {
            failure_persistence: None,
            ..ProptestConfig::default()
        })]

        #[test]
        fn velocity_always_within_limit(
            seed in any::<u64>(),
            inertia in -10.0f64..10.0,
            pw in 0.0f64..100.0,
            nw in 0.0f64..100.0,
            limit in 0.01f64..5.0,
            nb in proptest::collection::vec(-1e3f64..1e3, 4),
            steps in 1usize..20,
        ) {
            let params = PsoParams {
                inertia,
                personal_weight: pw,
                neighbourhood_weight: nw,
                velocity_limit: limit,
                ..Default::default()
            };
            let mut r = rng(seed);
            let mut p = Particle::new(&params, &mut r).unwrap();
            prop_assert!(p.velocity().iter().all(|v| v.abs() <= limit));
            for _ in 0..steps {
                p.update(&nb, &params, &mut r).unwrap();
                prop_assert!(p.velocity().iter().all(|v| v.abs() <= limit));
                prop_assert!(p.position().iter().all(|x| x.is_finite()));
            }
        }

        #[test]
        fn ring_membership_is_well_formed(per_side in 0usize..40, size in 1usize..80, i in 0usize..80) {
            let i = i % size;
            let n = Neighbourhood::Ring { per_side };
            let m = n.members(i, size);
            let expected_len = (2 * per_side + 1).min(size);
            prop_assert_eq!(m.len(), expected_len);
            prop_assert!(m.contains(&i));
            let mut sorted = m.clone();
            sorted.sort_unstable();
            sorted.dedup();
            prop_assert_eq!(sorted.len(), m.len());
            for &j in &m {
                prop_assert!(j < size);
                let d = (j + size - i) % size;
                prop_assert!(d.min(size - d) <= per_side);
            }
            // Symmetry: j is i's neighbour iff i is j's neighbour.
            for &j in &n.neighbours_of(i, size) {
                prop_assert!(n.members(j, size).contains(&i));
            }
        }
    }
}
