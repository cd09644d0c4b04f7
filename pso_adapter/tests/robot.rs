//! One robot's side of the distributed PSO against the in-process swarm.

use epuck_interfaces::config::{EvaluationOrder, FirstIteration};
use pso_adapter::{
    AdapterAction, AdapterConfig, EvaluationKind, Neighbourhood, ParticleMessage, PsoParams,
    Rejected, RobotAdapter, Swarm,
};
use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;

const DT: f64 = 0.064;

fn rng(i: usize) -> Pcg64Mcg {
    Pcg64Mcg::seed_from_u64(1000 + i as u64)
}

/// A noisy landscape: the intensity a robot running `candidate` perceives at sample k.
fn intensity(candidate: &[f64], robot: usize, k: u64) -> f64 {
    let quality = 1.0 - candidate.iter().map(|x| (x - 0.7).powi(2)).sum::<f64>() / 4.0;
    let noise = ((robot as u64 * 7919 + k * 104_729) % 1000) as f64 / 1000.0;
    (200.0 * quality + 40.0 * noise).min(255.0)
}

fn config(evaluation_s: f64) -> AdapterConfig {
    AdapterConfig {
        evaluation_s,
        ..AdapterConfig::default()
    }
}

/// 12 robots exchanging messages with no loss must move their particles exactly as the
/// in-process swarm does when fed the fitness values the robots measured.
#[test]
fn distributed_adapters_match_the_in_process_swarm_bit_for_bit() {
    adapters_match_the_swarm(PsoParams::default());
}

/// The same with the other evaluation order and iteration-0 rule: the adapters run the new
/// position first and the swarm, given the same values by kind, still agrees bit for bit.
#[test]
fn position_first_and_mean_of_two_match_the_in_process_swarm_too() {
    adapters_match_the_swarm(PsoParams {
        evaluation_order: EvaluationOrder::PositionFirst,
        first_iteration: FirstIteration::MeanOfTwo,
        ..PsoParams::default()
    });
}

fn adapters_match_the_swarm(pso: PsoParams) {
    let n = 12;
    let nb = Neighbourhood::Ring { per_side: 2 };
    let order = EvaluationKind::in_order(pso.evaluation_order);
    let mut robots = Vec::new();
    let mut running = Vec::new();
    for i in 0..n {
        let (a, first) =
            RobotAdapter::new(i, n, nb, pso.clone(), config(2.0), rng(i), 0.0).unwrap();
        let AdapterAction::Run {
            candidate,
            evaluation,
            ..
        } = first
        else {
            panic!("first action must be Run")
        };
        assert_eq!(evaluation, order[0]);
        robots.push(a);
        running.push(candidate);
    }
    let mut swarm = Swarm::new(pso.clone(), nb, n, (0..n).map(rng).collect()).unwrap();
    let mut pb_fit = vec![f64::NAN; n];
    let mut pos_fit = vec![f64::NAN; n];
    let mut moved = 0;
    let mut samples_per_evaluation = Vec::new();
    let mut kinds_run = Vec::new();
    for k in 0..2000u64 {
        let t = k as f64 * DT;
        let mut outbox = Vec::new();
        for i in 0..n {
            let s = intensity(&running[i], i, k);
            for action in robots[i].on_sample(t, s) {
                match action {
                    AdapterAction::Run {
                        candidate,
                        evaluation,
                        ..
                    } => {
                        kinds_run.push(evaluation);
                        running[i] = candidate;
                    }
                    AdapterAction::Broadcast(m) => outbox.push(m),
                    AdapterAction::Evaluated {
                        evaluation,
                        fitness,
                        samples,
                        ..
                    } => {
                        samples_per_evaluation.push(samples);
                        match evaluation {
                            EvaluationKind::PersonalBest => pb_fit[i] = fitness,
                            EvaluationKind::NewPosition => pos_fit[i] = fitness,
                        }
                    }
                    AdapterAction::Moved { missing, .. } => assert!(missing.is_empty()),
                }
            }
        }
        // Every robot ends its evaluations at the same sample here.
        if !outbox.is_empty() {
            assert_eq!(outbox.len(), n);
            let before: Vec<_> = robots.iter().map(|r| r.iteration()).collect();
            for m in &outbox {
                for i in 0..n {
                    if robots[i].neighbours().contains(&m.robot_id) {
                        for action in robots[i].on_neighbour(t, m.clone()).unwrap() {
                            if let AdapterAction::Run {
                                candidate,
                                evaluation,
                                ..
                            } = action
                            {
                                kinds_run.push(evaluation);
                                running[i] = candidate;
                            }
                        }
                    }
                }
            }
            assert!(
                robots
                    .iter()
                    .zip(before)
                    .all(|(r, b)| r.iteration() == b + 1)
            );
            swarm.step(&pb_fit, &pos_fit).unwrap();
            moved += 1;
            for (i, r) in robots.iter().enumerate() {
                let (a, b) = (r.particle(), &swarm.particles()[i]);
                assert_eq!(
                    a.position(),
                    b.position(),
                    "robot {i} after {moved} iterations"
                );
                assert_eq!(a.velocity(), b.velocity());
                assert_eq!(a.personal_best(), b.personal_best());
                assert_eq!(a.personal_best_fitness(), b.personal_best_fitness());
            }
        }
    }
    assert!(moved >= 7, "{moved}");
    // Every robot alternates the two kinds in the configured order.
    assert!(
        kinds_run
            .chunks(n)
            .enumerate()
            .all(|(k, c)| c.iter().all(|&e| e == order[(k + 1) % 2])),
        "{kinds_run:?}"
    );
    // 2 s of 64-ms samples is 31.25 samples: 31 or 32 depending on where the evaluation
    // starts between two samples (a 120-s evaluation is exactly 1875, see below).
    assert!(
        samples_per_evaluation.iter().all(|&s| s == 31 || s == 32),
        "{samples_per_evaluation:?}"
    );
}

#[test]
fn a_120_s_evaluation_holds_1875_samples() {
    let (mut a, _) = RobotAdapter::new(
        0,
        1,
        Neighbourhood::GBEST,
        PsoParams::default(),
        config(120.0),
        rng(0),
        0.0,
    )
    .unwrap();
    let mut counts = Vec::new();
    for k in 0..(4 * 1875 + 10) {
        for action in a.on_sample(k as f64 * DT, 100.0) {
            if let AdapterAction::Evaluated {
                samples, fitness, ..
            } = action
            {
                counts.push(samples);
                assert!((fitness - 100.0 / 255.0).abs() < 1e-12);
            }
        }
    }
    // Alone in its neighbourhood the robot never waits.
    assert_eq!(counts, vec![1875; 4]);
}

#[test]
fn a_silent_neighbour_delays_only_until_the_timeout() {
    let cfg = AdapterConfig {
        evaluation_s: 1.0,
        neighbour_timeout_s: 0.5,
        ..AdapterConfig::default()
    };
    let (mut a, _) = RobotAdapter::new(
        0,
        5,
        Neighbourhood::LBEST,
        PsoParams::default(),
        cfg,
        rng(0),
        0.0,
    )
    .unwrap();
    assert_eq!(a.neighbours(), &[4, 1]);
    let mut t = 0.0;
    let mut broadcast = None;
    while broadcast.is_none() {
        t += DT;
        broadcast = a.on_sample(t, 50.0).into_iter().find_map(|x| match x {
            AdapterAction::Broadcast(m) => Some(m),
            _ => None,
        });
    }
    assert_eq!(broadcast.unwrap().iteration, 0);
    // Robot 1 answers, robot 4 never does.
    let mut other = broadcast_like(1, 0);
    other.state.personal_best_fitness = 0.9;
    assert!(a.on_neighbour(t, other).unwrap().is_empty());
    assert!(a.poll(t + 0.49).is_empty());
    assert_eq!(a.iteration(), 0);
    let actions = a.poll(t + 0.5);
    assert_eq!(
        actions[0],
        AdapterAction::Moved {
            iteration: 0,
            missing: vec![4]
        }
    );
    assert!(matches!(
        actions[1],
        AdapterAction::Run {
            iteration: 1,
            evaluation: EvaluationKind::PersonalBest,
            ..
        }
    ));
    assert_eq!(a.iteration(), 1);
    // The next evaluation still began where the last one ended (the common schedule), not
    // at the timeout: the samples of the wait are lost, the boundary is not moved.
    let AdapterAction::Run {
        from_s, until_s, ..
    } = &actions[1]
    else {
        unreachable!()
    };
    assert_eq!((*from_s, *until_s), (t, None));
}

/// Issue #10: a neighbour the simulator reports unresponsive is not waited for; a robot
/// waiting only for such neighbours moves at once, and one that hears of it before the
/// boundary never waits.
#[test]
fn unresponsive_neighbours_are_not_waited_for() {
    let cfg = AdapterConfig {
        evaluation_s: 1.0,
        neighbour_timeout_s: 100.0,
        ..AdapterConfig::default()
    };
    let new = || {
        RobotAdapter::new(
            0,
            5,
            Neighbourhood::LBEST,
            PsoParams::default(),
            cfg,
            rng(0),
            0.0,
        )
        .unwrap()
        .0
    };
    let to_boundary = |a: &mut RobotAdapter<_>| {
        let mut t = 0.0;
        loop {
            t += DT;
            let actions = a.on_sample(t, 50.0);
            if actions
                .iter()
                .any(|x| matches!(x, AdapterAction::Broadcast(_)))
            {
                return (t, actions);
            }
        }
    };
    // Told while waiting.
    let mut a = new();
    let (t, _) = to_boundary(&mut a);
    a.on_neighbour(t, broadcast_like(1, 0)).unwrap();
    assert!(
        a.set_unresponsive(t, [3]).is_empty(),
        "3 is not a neighbour"
    );
    let actions = a.set_unresponsive(t, [4, 3]);
    assert_eq!(
        actions[0],
        AdapterAction::Moved {
            iteration: 0,
            missing: vec![4]
        }
    );
    assert_eq!(a.unresponsive().iter().copied().collect::<Vec<_>>(), [4]);
    // Told before the boundary: moves at the boundary without waiting.
    let mut b = new();
    b.set_unresponsive(0.0, [4]);
    let mut b_actions = Vec::new();
    let mut t = 0.0;
    while !b_actions
        .iter()
        .any(|x| matches!(x, AdapterAction::Broadcast(_)))
    {
        t += DT;
        b_actions = b.on_sample(t, 50.0);
    }
    assert_eq!(b.iteration(), 0, "still waits for robot 1");
    let moved = b.on_neighbour(t, broadcast_like(1, 0)).unwrap();
    assert!(matches!(moved[0], AdapterAction::Moved { .. }));
    assert_eq!(b.iteration(), 1);
    // Robot 4 comes back during iteration 1 (restarted: it joins at iteration 2, so it has
    // no state for 1): not waited for at the end of 1, waited for again at the end of 2.
    b.set_unresponsive(t, []);
    let boundary = |b: &mut RobotAdapter<_>, mut t: f64| loop {
        t += DT;
        if b.on_sample(t, 50.0)
            .iter()
            .any(|x| matches!(x, AdapterAction::Broadcast(_)))
        {
            return t;
        }
    };
    let t1 = boundary(&mut b, t);
    b.on_neighbour(t1, broadcast_like(1, 1)).unwrap();
    assert_eq!(b.iteration(), 2, "robot 4 was away during iteration 1");
    let t2 = boundary(&mut b, t1);
    b.on_neighbour(t2, broadcast_like(1, 2)).unwrap();
    assert_eq!(b.iteration(), 2, "robot 4 is awaited again for iteration 2");
}

/// Issue #10: the first state of a robot for an iteration stands; a second (a forged copy
/// sent after the real one) is rejected, not swapped in.
#[test]
fn a_second_state_for_the_same_iteration_does_not_replace_the_first() {
    let (mut a, _) = RobotAdapter::new(
        0,
        5,
        Neighbourhood::LBEST,
        PsoParams::default(),
        config(1.0),
        rng(0),
        0.0,
    )
    .unwrap();
    a.on_neighbour(0.0, broadcast_like(1, 0)).unwrap();
    let mut forged = broadcast_like(1, 0);
    forged.state.personal_best_fitness = 0.99;
    let e = a.on_neighbour(0.0, forged).unwrap_err();
    assert_eq!(
        e,
        Rejected::Duplicate {
            robot: 1,
            iteration: 0
        }
    );
    assert_eq!(e.kind(), "duplicate");
}

/// Issue #10: a robot that joins a running swarm runs its first candidate unmeasured until
/// the iteration boundary it was given, then evaluates from there like the others.
#[test]
fn a_joining_robot_starts_measuring_at_the_next_iteration_boundary() {
    let cfg = AdapterConfig {
        evaluation_s: 1.0 - DT / 2.0,
        neighbour_timeout_s: 0.5,
        ..AdapterConfig::default()
    };
    let join = pso_adapter::JoinAt {
        iteration: 3,
        at_s: 6.0,
        first_sample_s: 6.0 - DT / 2.0,
    };
    let (mut a, warm_up) = RobotAdapter::join(
        2,
        5,
        Neighbourhood::LBEST,
        PsoParams::default(),
        cfg,
        rng(2),
        4.2,
        join,
    )
    .unwrap();
    let AdapterAction::Run {
        iteration,
        from_s,
        until_s,
        ..
    } = warm_up
    else {
        panic!("a joining robot first runs a candidate")
    };
    assert_eq!((iteration, from_s, until_s), (3, 4.2, Some(6.0)));
    assert_eq!(a.iteration(), 3);
    assert!(
        a.on_sample(5.9, 80.0).is_empty(),
        "not measured before the boundary"
    );
    let at = a.on_sample(6.0, 80.0);
    assert!(matches!(
        at[..],
        [AdapterAction::Run {
            iteration: 3,
            until_s: None,
            ..
        }]
    ));
    let mut evaluated = None;
    let mut t = 6.0;
    while evaluated.is_none() {
        t += DT;
        evaluated = a.on_sample(t, 80.0).into_iter().find_map(|x| match x {
            AdapterAction::Evaluated {
                iteration, samples, ..
            } => Some((iteration, samples)),
            _ => None,
        });
    }
    assert_eq!(
        evaluated,
        Some((3, 16)),
        "a whole evaluation from the boundary"
    );
}

/// `pso.synchrony = asynchronous`: a robot never waits at the end of its iteration; it
/// moves with each neighbour's latest state, whatever its iteration, and keeps only the
/// newest state of each.
#[test]
fn an_asynchronous_robot_moves_at_once_with_the_latest_states() {
    let pso = PsoParams {
        synchrony: epuck_interfaces::config::Synchrony::Asynchronous,
        ..PsoParams::default()
    };
    let (mut a, _) =
        RobotAdapter::new(0, 5, Neighbourhood::LBEST, pso, config(1.0), rng(0), 0.0).unwrap();
    // Robot 1 is two iterations ahead; robot 4 not heard yet.
    a.on_neighbour(0.0, broadcast_like(1, 2)).unwrap();
    assert!(matches!(
        a.on_neighbour(0.0, broadcast_like(1, 1)),
        Err(Rejected::WrongIteration { got: 1, current: 2 })
    ));
    assert!(matches!(
        a.on_neighbour(0.0, broadcast_like(1, 2)),
        Err(Rejected::Duplicate { .. })
    ));
    let mut t = 0.0;
    let mut moved = None;
    while moved.is_none() {
        t += DT;
        moved = a.on_sample(t, 50.0).into_iter().find_map(|x| match x {
            AdapterAction::Moved { iteration, missing } => Some((iteration, missing)),
            _ => None,
        });
    }
    assert_eq!(
        moved,
        Some((0, vec![4])),
        "moved at its own boundary, without robot 4"
    );
    assert_eq!(a.iteration(), 1);
}

fn broadcast_like(robot_id: usize, iteration: u64) -> ParticleMessage {
    let (a, _) = RobotAdapter::new(
        robot_id,
        5,
        Neighbourhood::LBEST,
        PsoParams::default(),
        config(1.0),
        rng(robot_id),
        0.0,
    )
    .unwrap();
    let mut state = a.particle().state();
    state.personal_best_evaluations = 1;
    state.personal_best_fitness = 0.5;
    ParticleMessage {
        robot_id,
        iteration,
        state,
    }
}

#[test]
fn bad_neighbour_messages_are_rejected_without_change() {
    let (mut a, _) = RobotAdapter::new(
        0,
        5,
        Neighbourhood::LBEST,
        PsoParams::default(),
        config(1.0),
        rng(0),
        0.0,
    )
    .unwrap();
    assert_eq!(
        a.on_neighbour(0.0, broadcast_like(2, 0)),
        Err(Rejected::NotANeighbour(2))
    );
    assert!(matches!(
        a.on_neighbour(0.0, broadcast_like(1, 2)),
        Err(Rejected::WrongIteration { got: 2, current: 0 })
    ));
    let mut nan = broadcast_like(1, 0);
    nan.state.personal_best[2] = f64::NAN;
    assert!(matches!(
        a.on_neighbour(0.0, nan),
        Err(Rejected::Invalid(_))
    ));
    let mut short = broadcast_like(1, 0);
    short.state.personal_best.pop();
    assert!(matches!(
        a.on_neighbour(0.0, short),
        Err(Rejected::Invalid(_))
    ));
    let mut inf = broadcast_like(4, 0);
    inf.state.personal_best_fitness = f64::INFINITY;
    assert!(matches!(
        a.on_neighbour(0.0, inf),
        Err(Rejected::Invalid(_))
    ));
    // Out of what a robot can measure (issue #10): a forged 1e30 would win every
    // neighbourhood-best choice.
    for forge in [
        |m: &mut ParticleMessage| m.state.personal_best_fitness = 1e30,
        |m: &mut ParticleMessage| m.state.personal_best_fitness = -0.5,
        |m: &mut ParticleMessage| m.state.personal_best_evaluations = 0,
    ] {
        let mut m = broadcast_like(1, 0);
        forge(&mut m);
        let e = a.on_neighbour(0.0, m).unwrap_err();
        assert!(matches!(e, Rejected::Invalid(_)), "{e}");
    }
    // NaN time and NaN samples do not crash or end an evaluation.
    assert!(a.on_sample(f64::NAN, 10.0).is_empty());
    assert!(a.on_sample(0.1, f64::NAN).is_empty());
    assert_eq!(a.iteration(), 0);
    assert!(
        RobotAdapter::new(
            5,
            5,
            Neighbourhood::LBEST,
            PsoParams::default(),
            config(1.0),
            rng(0),
            0.0
        )
        .is_err()
    );
    assert!(
        RobotAdapter::new(
            0,
            5,
            Neighbourhood::LBEST,
            PsoParams::default(),
            config(f64::NAN),
            rng(0),
            0.0
        )
        .is_err()
    );
}

/// Random field values in neighbours' messages (issue #10): whatever arrives, the adapter
/// either folds it in or rejects it with a reason, never panics, and its particle stays
/// finite with a fitness in [0, 1].
#[test]
fn random_neighbour_messages_are_folded_in_or_rejected_never_panic() {
    use proptest::prelude::*;
    use proptest::test_runner::{Config, TestRunner};
    let float = prop_oneof![
        any::<f64>(),
        Just(f64::NAN),
        Just(f64::INFINITY),
        -2.0..2.0f64,
        0.0..1.0f64
    ];
    // Mostly well-formed (4 components in [0, 1], a few evaluations) so that many are
    // folded in, with hostile values mixed in.
    let component = prop_oneof![4 => 0.0..1.0f64, 1 => float.clone()];
    let message = (
        0..8usize,
        0..3u64,
        prop_oneof![
            4 => prop::collection::vec(component, 4..=4),
            1 => prop::collection::vec(float.clone(), 0..7)
        ],
        prop_oneof![4 => 0.0..1.0f64, 1 => float],
        prop_oneof![4 => 1..10u32, 1 => any::<u32>()],
    );
    let mut runner = TestRunner::new(Config {
        cases: 3000,
        failure_persistence: None,
        ..Config::default()
    });
    let (accepted, rejected) = (std::cell::Cell::new(0), std::cell::Cell::new(0));
    runner
        .run(&prop::collection::vec(message, 1..20), |messages| {
            let (mut a, _) = RobotAdapter::new(
                2,
                5,
                Neighbourhood::Ring { per_side: 2 },
                PsoParams::default(),
                config(1.0),
                rng(2),
                0.0,
            )
            .unwrap();
            for (k, (robot_id, iteration, personal_best, fitness, evaluations)) in
                messages.into_iter().enumerate()
            {
                let m = ParticleMessage {
                    robot_id,
                    iteration,
                    state: pso_adapter::ParticleState {
                        personal_best,
                        personal_best_fitness: fitness,
                        personal_best_evaluations: evaluations,
                    },
                };
                match a.on_neighbour(k as f64 * 0.1, m) {
                    Ok(_) => accepted.set(accepted.get() + 1),
                    Err(_) => rejected.set(rejected.get() + 1),
                }
                a.poll(k as f64 * 0.1 + 6.0);
                let p = a.particle();
                prop_assert!(p.position().iter().all(|x| x.is_finite()));
                prop_assert!(p.velocity().iter().all(|v| v.abs() <= 0.5));
            }
            Ok(())
        })
        .unwrap();
    let (accepted, rejected) = (accepted.get(), rejected.get());
    println!("neighbour messages: {accepted} folded in, {rejected} rejected, none panicked");
    assert!(accepted > 0 && rejected > 0);
}

/// A robot that waits for its neighbour's state and gets it later in the same step (or
/// after steps of waiting) still measures the boundary sample as the first of its next
/// evaluation: every evaluation holds as many samples as one that moved at once.
#[test]
fn an_evaluation_after_a_wait_holds_the_boundary_sample() {
    let cfg = AdapterConfig {
        evaluation_s: 10.0,
        neighbour_timeout_s: 100.0,
        ..AdapterConfig::default()
    };
    let nb = Neighbourhood::Ring { per_side: 1 };
    let mk = |i| {
        RobotAdapter::new(i, 2, nb, PsoParams::default(), cfg, rng(i), 0.0)
            .unwrap()
            .0
    };
    let (mut a, mut b) = (mk(0), mk(1));
    let mut counts = Vec::new();
    let mut held = Vec::new();
    for k in 0..=60u64 {
        let t = k as f64;
        let mut out = Vec::new();
        for (robot, adapter) in [(0, &mut a), (1, &mut b)] {
            for action in adapter.on_sample(t, (k % 7) as f64) {
                match action {
                    AdapterAction::Broadcast(m) => out.push(m),
                    AdapterAction::Evaluated { samples, .. } if robot == 0 => counts.push(samples),
                    _ => {}
                }
            }
        }
        // Robot 1's state for iteration 1 (sent at t = 40) arrives 3 samples late.
        for m in out {
            if m.robot_id == 1 && m.iteration == 1 {
                held.push(m);
            } else {
                let to = if m.robot_id == 0 { &mut b } else { &mut a };
                let _ = to.on_neighbour(t, m).unwrap();
            }
        }
        if k == 43 {
            for m in held.drain(..) {
                let _ = a.on_neighbour(t, m).unwrap();
            }
        }
    }
    // Robot 0 waited from t = 40 to 43: its next evaluation (40 to 50) lost the samples
    // at 41, 42 and 43 but kept the boundary sample at 40 (10 − 3 = 7, not 6).
    assert_eq!(counts[..4], [10, 10, 10, 10], "{counts:?}");
    assert_eq!(counts[4], 7, "{counts:?}");
    assert_eq!(counts[5], 10, "{counts:?}");
}
