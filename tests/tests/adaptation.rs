//! Whole-system checks of the in-process adaptation (world + controller + PSO).

use epuck_interfaces::config::{EvaluationOrder, SharedIntensity, Synchrony};
use launch_scripts::experiment::{Adaptation, BestFound, ExperimentConfig, IterationOutcome};
use pso_adapter::Neighbourhood;

fn run(config: ExperimentConfig) -> Vec<IterationOutcome> {
    let mut a = Adaptation::new(config).unwrap();
    let mut out = Vec::new();
    while !a.is_done() {
        out.push(a.run_iteration().unwrap());
    }
    out
}

fn mean(v: impl Iterator<Item = f64>) -> f64 {
    let v: Vec<f64> = v.collect();
    v.iter().sum::<f64>() / v.len() as f64
}

/// §4.1 claims that adaptation raises individual fitness. With the paper's set-up (50
/// robots, 120-s evaluations) and gbest, 40 iterations must raise the mean new-position
/// fitness of the last 10 iterations over the first 10 by at least 5 % (one seed; the
/// 250-run statistics are `swarm reproduce`'s job). A PSO that ignores fitness, a
/// controller that ignores the gradient, or a broken emission model fails this.
#[test]
fn adaptation_raises_individual_fitness() {
    let config = ExperimentConfig {
        iterations: 40,
        neighbourhood: Neighbourhood::GBEST,
        seed: 3,
        ..ExperimentConfig::default()
    };
    let out = run(config);
    let fit = |o: &IterationOutcome| o.new_position.individual_mean_sem().0;
    let first = mean(out[..10].iter().map(fit));
    let last = mean(out[30..].iter().map(fit));
    assert!(
        last > 1.05 * first,
        "first 10: {first:.4}, last 10: {last:.4}"
    );
    // Every sample was valid and the simulated clock advanced 2 × 120 s per iteration.
    assert!(
        out.iter()
            .all(|o| o.personal_best.rejected_samples == 0 && o.new_position.rejected_samples == 0)
    );
    assert!((out[39].sim_time_s - 40.0 * 240.0).abs() < 1e-6);
}

/// Two runs with one seed are identical to the last bit; another seed differs.
#[test]
fn runs_are_deterministic_per_seed() {
    let config = |seed| {
        let mut c = ExperimentConfig {
            iterations: 3,
            evaluation_s: 20.0,
            seed,
            ..ExperimentConfig::default()
        };
        c.world.robots = 20;
        c
    };
    let a = run(config(5));
    assert_eq!(a, run(config(5)));
    assert_ne!(a, run(config(6)));
}

/// The non-static scenario (§5) switches from 3 targets of power 3 to 10 of power 10 at
/// iteration 50; here moved to iteration 2 so the switch happens in a short run.
#[test]
fn scenario_phases_switch_targets() {
    let mut config = ExperimentConfig {
        iterations: 4,
        evaluation_s: 30.0,
        scenario: epuck_sim::Scenario::paper_non_static(),
        ..ExperimentConfig::default()
    };
    config.scenario.phases[1].from_iteration = 2;
    let mut a = Adaptation::new(config).unwrap();
    for expected in [(0, 3, 3.0), (0, 3, 3.0), (1, 10, 10.0), (1, 10, 10.0)] {
        let o = a.run_iteration().unwrap();
        let targets = a.world().targets();
        assert_eq!((o.phase, targets.len()), (expected.0, expected.1));
        assert!(targets.iter().all(|t| t.power == expected.2));
    }
}

/// `pso.evaluation_order = position_first` runs the new positions first: at iteration 0
/// both sets are the initial positions, so the first evaluation of a position-first run is
/// the default run's personal-best evaluation, bit for bit, and vice versa.
/// `pso.first_iteration = mean_of_two` starts every personal best at the mean of those two.
#[test]
fn evaluation_order_and_first_iteration_rule() {
    use epuck_interfaces::config::FirstIteration;
    let mut config = ExperimentConfig {
        iterations: 1,
        evaluation_s: 10.0,
        seed: 5,
        ..ExperimentConfig::default()
    };
    config.world.robots = 8;
    let default = run(config.clone());
    let mut swapped = config.clone();
    swapped.pso.evaluation_order = EvaluationOrder::PositionFirst;
    let swapped = run(swapped);
    assert_eq!(swapped[0].new_position, default[0].personal_best);
    assert_eq!(swapped[0].personal_best, default[0].new_position);
    assert_ne!(default[0].personal_best, default[0].new_position);

    let best = |o: &IterationOutcome, mean: bool| -> Vec<f64> {
        let (a, b) = (&o.personal_best.individual, &o.new_position.individual);
        a.iter()
            .zip(b)
            .map(|(x, y)| if mean { 0.5 * (x + y) } else { x.max(*y) })
            .collect()
    };
    config.pso.first_iteration = FirstIteration::MeanOfTwo;
    let personal_bests = |a: &Adaptation| -> Vec<f64> {
        a.particles()
            .iter()
            .map(|p| p.personal_best_fitness())
            .collect()
    };
    let mut a = Adaptation::new(config).unwrap();
    let o = a.run_iteration().unwrap();
    assert_eq!(personal_bests(&a), best(&o, true));
    assert!(
        a.particles()
            .iter()
            .all(|p| p.personal_best_evaluations() == 2)
    );
    let mut b = Adaptation::new(ExperimentConfig {
        pso: Default::default(),
        ..a.config().clone()
    })
    .unwrap();
    let o = b.run_iteration().unwrap();
    assert_eq!(personal_bests(&b), best(&o, false));
}

/// A small run with a phase switch (targets change at iteration 2).
fn small(robots: usize, iterations: usize) -> ExperimentConfig {
    let mut c = ExperimentConfig {
        iterations,
        evaluation_s: 12.8,
        seed: 11,
        neighbourhood: Neighbourhood::Ring { per_side: 1 },
        ..ExperimentConfig::default()
    };
    // Three weak targets, then ten strong ones from iteration 2.
    c.scenario.phases = epuck_interfaces::config::Scenario::paper_non_static().phases;
    c.scenario.phases[1].from_iteration = 2;
    c.world.robots = robots;
    c
}

fn run_with_best(config: ExperimentConfig) -> (Vec<IterationOutcome>, BestFound) {
    let mut a = Adaptation::new(config).unwrap();
    let mut out = Vec::new();
    while !a.is_done() {
        out.push(a.run_iteration().unwrap());
    }
    (out, a.best_found(2, 2).unwrap())
}

/// Every robot on its own clock with its own PSO adapter (the per-robot driver) and no robot
/// lost or slowed: the synchronous PSO gives the shared-clock driver's results bit for bit,
/// every iteration's record and the best-found selection, in both evaluation orders and
/// with a shared intensity that is not the latest sample. A driver whose adapters lose a
/// sample at a boundary, deliver a state late, change the targets at another step or feed
/// the controllers other candidates fails this.
#[test]
fn own_clocks_match_the_shared_clock() {
    for (order, shared) in [
        (
            EvaluationOrder::PersonalBestFirst,
            SharedIntensity::LatestSample,
        ),
        (EvaluationOrder::PositionFirst, SharedIntensity::StepMean),
    ] {
        let mut shared_clock = small(10, 5);
        shared_clock.pso.evaluation_order = order;
        shared_clock.model.controller.shared_intensity = shared;
        let mut own = shared_clock.clone();
        own.robots.own_clocks = true;
        assert!(Adaptation::uses_own_clocks(&own) && !Adaptation::uses_own_clocks(&shared_clock));
        let (a, best_a) = run_with_best(shared_clock);
        let (b, best_b) = run_with_best(own);
        assert_eq!(a, b, "{order:?}, {shared:?}");
        assert_eq!(best_a, best_b);
        // The phase switch happened and changed what was found.
        assert_eq!(a[1].phase, 0);
        assert_eq!(a[2].phase, 1);
    }
}

/// Robots lost at an iteration: from then on they take no part (fewer robots in every
/// record, never the best particle, none of the best-found selection), the others keep
/// adapting to the end, and the run is deterministic.
#[test]
fn lost_robots_drop_out_and_the_rest_go_on() {
    let mut c = small(10, 5);
    c.robots.lost = 3;
    c.robots.lost_at_iteration = 2;
    let mut a = Adaptation::new(c.clone()).unwrap();
    let mut out = Vec::new();
    while !a.is_done() {
        out.push(a.run_iteration().unwrap());
    }
    let lost = a.lost_robots();
    assert_eq!(lost.len(), 3);
    assert_eq!(
        lost,
        launch_scripts::experiment::adaptation::chosen_robots(c.seed, 0, 10, 3),
        "the robots --fail-robots would kill"
    );
    let robots: Vec<usize> = out.iter().map(|o| o.robots).collect();
    // Lost a quarter into iteration 2: its first evaluation never ends for them.
    assert_eq!(robots, [10, 10, 7, 7, 7]);
    assert_eq!(out[2].personal_best.individual.len(), 7);
    assert!(out.iter().skip(2).all(|o| !lost.contains(&o.best_particle)));
    let best = a.best_found(2, 1).unwrap();
    assert!(!lost.contains(&best.particle));
    assert!(lost.iter().all(|&i| best.reevaluation_means[i] == 0.0));
    let (again, best_again) = run_with_best(c);
    assert_eq!(again, out);
    assert_eq!(best_again.particle, best.particle);
}

/// Slowed robots take `slowdown` times as long for an evaluation: with slowdown 2 a slowed
/// robot reports one evaluation per iteration of the swarm, alternately of each kind; the
/// synchronous robots wait for it up to the timeout and move without it, the asynchronous
/// ones never wait; both finish every iteration with every full-speed robot in the record.
#[test]
fn slowed_robots_report_half_as_often() {
    for synchrony in [Synchrony::Synchronous, Synchrony::Asynchronous] {
        let mut c = small(8, 6);
        c.robots.slowed = 2;
        c.robots.slowdown = 2;
        c.pso.synchrony = synchrony;
        let mut a = Adaptation::new(c).unwrap();
        let slowed = a.slowed_robots();
        assert_eq!(slowed.len(), 2);
        let mut out = Vec::new();
        while !a.is_done() {
            out.push(a.run_iteration().unwrap());
        }
        for o in &out {
            let (pb, np) = (
                o.personal_best.individual.len(),
                o.new_position.individual.len(),
            );
            // Six full-speed robots in both, the two slowed ones in one of the two.
            assert_eq!(
                pb + np,
                6 + 6 + 2,
                "{synchrony:?} iteration {}: {pb} + {np}",
                o.iteration
            );
            assert!((6..=8).contains(&pb), "{pb}");
            assert_eq!(o.robots, 8);
        }
        assert!(out.iter().all(|o| {
            o.personal_best
                .individual
                .iter()
                .all(|f| (0.0..=1.0).contains(f))
        }));
    }
}

/// The asynchronous PSO in process: deterministic per seed, different from the synchronous
/// one (each robot moves with its neighbours' states of the iteration before).
#[test]
fn asynchronous_pso_runs_in_process() {
    let mut c = small(8, 4);
    c.pso.synchrony = Synchrony::Asynchronous;
    let (a, best_a) = run_with_best(c.clone());
    let (b, best_b) = run_with_best(c.clone());
    assert_eq!(a, b);
    assert_eq!(best_a, best_b);
    c.pso.synchrony = Synchrony::Synchronous;
    let (s, _) = run_with_best(c);
    assert_eq!(
        s[0], a[0],
        "iteration 0 runs every initial position either way"
    );
    assert_ne!(s[3].new_position_params, a[3].new_position_params);
}

/// Respawning between evaluations needs a boundary all robots share: refused with robots on
/// their own clocks, before anything runs.
#[test]
fn respawn_is_refused_with_own_clocks() {
    let mut c = small(8, 4);
    c.robots.own_clocks = true;
    c.between_evaluations = epuck_interfaces::config::BetweenEvaluations::Respawn;
    let e = Adaptation::check(&c).unwrap_err().to_string();
    assert!(
        e.contains("between_evaluations") && e.contains("keep"),
        "{e}"
    );
    assert!(Adaptation::new(c).is_err());
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig { cases: 128, ..Default::default() })]

    /// Random robots lost and slowed, timeouts (up to 1.2 evaluations), synchronies and
    /// orders on tiny swarms: a configuration is refused with an error or runs to the end
    /// without a panic, every record holds at least one robot and no more than the swarm,
    /// and the best found is a robot that was not lost.
    #[test]
    fn robots_on_their_own_clocks_never_panic(
        robots in 2usize..9,
        iterations in 1usize..5,
        steps in 1u32..12,
        lost in 0usize..4,
        lost_at_iteration in 0usize..4,
        slowed in 0usize..5,
        slowdown in 1u32..5,
        timeout_per_evaluation in 0.0f64..1.2,
        asynchronous in proptest::bool::ANY,
        position_first in proptest::bool::ANY,
        seed in 0u64..1000,
    ) {
        let mut c = ExperimentConfig {
            iterations,
            evaluation_s: f64::from(steps) * 0.064,
            seed,
            ..ExperimentConfig::default()
        };
        c.world.robots = robots;
        c.robots = epuck_interfaces::config::RobotsConfig {
            neighbour_timeout_s: timeout_per_evaluation * c.evaluation_s,
            lost,
            lost_at_iteration,
            slowed,
            slowdown,
            own_clocks: true,
        };
        if asynchronous {
            c.pso.synchrony = Synchrony::Asynchronous;
        }
        if position_first {
            c.pso.evaluation_order = EvaluationOrder::PositionFirst;
        }
        let Ok(mut a) = Adaptation::new(c.clone()) else {
            proptest::prop_assert!(Adaptation::check(&c).is_err());
            return Ok(());
        };
        while !a.is_done() {
            let o = a.run_iteration().unwrap();
            proptest::prop_assert!((1..=robots).contains(&o.robots), "{}", o.robots);
            proptest::prop_assert!(!a.lost_robots().contains(&o.best_particle));
        }
        let best = a.best_found(1, 1).unwrap();
        proptest::prop_assert!(!a.lost_robots().contains(&best.particle));
        proptest::prop_assert_eq!(a.lost_robots().len(), lost);
    }
}

/// The PSO adapts a strategy whose parameter count is not the chemotaxis' four: the Lévy
/// walk's two (exponent, scale), the random walk's and the sweep's one, the PSO-inspired
/// search's five (inertia, two weights, range, longest leg), on the shared clock and on every
/// robot's own clock, with the same results on both; the particles have the strategy's
/// dimension, every robot runs parameters inside the strategy's ranges, and the swarm moves
/// them (the last iteration's means differ from the first's).
#[test]
fn the_pso_adapts_strategies_of_other_dimensions_on_both_clocks() {
    use epuck_interfaces::config::Strategy;
    for (strategy, dimension) in [
        (Strategy::Levy, 2),
        (Strategy::RandomWalk, 1),
        (Strategy::Sweep, 1),
        (Strategy::PsoMotion, 5),
    ] {
        let mut shared_clock = small(10, 5);
        shared_clock.model.controller.strategy = strategy;
        let mut own = shared_clock.clone();
        own.robots.own_clocks = true;
        let (a, best_a) = run_with_best(shared_clock.clone());
        let (b, best_b) = run_with_best(own);
        assert_eq!(a, b, "{strategy:?}");
        assert_eq!(best_a, best_b);
        let space = shared_clock.search_space();
        assert_eq!(space.len(), dimension);
        assert_eq!(best_a.params.strategy(), strategy);
        for o in &a {
            assert_eq!(o.new_position_params.len(), 10);
            for p in &o.new_position_params {
                assert_eq!(p.strategy(), strategy);
                for (v, [min, max]) in p.values().iter().zip(space.ranges()) {
                    assert!(
                        (min..=max).contains(&v),
                        "{strategy:?}: {v} outside [{min}, {max}]"
                    );
                }
            }
        }
        assert_ne!(
            a[0].new_position_params, a[4].new_position_params,
            "{strategy:?}: the swarm did not move"
        );
        let a = Adaptation::new(shared_clock).unwrap();
        assert!(a.particles().iter().all(|p| p.dimensions() == dimension));
    }
}

/// A configuration naming an unknown strategy, an unknown key in a strategy's section, a
/// range a strategy cannot run and an old file's `pso.dimensions` that is not the
/// strategy's are errors naming them.
#[test]
fn strategy_configuration_errors_name_what_is_wrong() {
    let err = |toml: &str| ExperimentConfig::from_toml(toml).unwrap_err().to_string();
    let e = err("[model.controller]\nstrategy = \"spiral\"\n");
    assert!(e.contains("spiral") && e.contains("levy"), "{e}");
    let e = err("[strategies.levy]\nexponent = [1.0, 2.0]\nalpha = 3\n");
    assert!(e.contains("alpha"), "{e}");
    let e = err("[strategies.levy]\nexponent = [0.5, 2.0]\n");
    assert!(
        e.contains("strategies.levy") && e.contains("exponent"),
        "{e}"
    );
    let e = err("[model.controller]\nstrategy = \"levy\"\n[pso]\ndimensions = 4\n");
    assert!(
        e.contains("pso.dimensions") && e.contains("exponent, scale_m"),
        "{e}"
    );
    let e = err("[strategies.pso_motion]\nmax_leg_m = [0.01, 1.0]\n");
    assert!(
        e.contains("strategies.pso_motion") && e.contains("min_leg_m"),
        "{e}"
    );
    let e = err("[strategies.pso_motion]\ninertia = [-0.5, 1.0]\n");
    assert!(e.contains("inertia"), "{e}");
    // An old file's dimensions = 4 for the chemotaxis is still read.
    let c = ExperimentConfig::from_toml("[pso]\ndimensions = 4\n").unwrap();
    assert_eq!(c.pso_params().dimensions, 4);
    // And the Lévy walk's dimension comes from the strategy, not from the file.
    let c = ExperimentConfig::from_toml("[model.controller]\nstrategy = \"levy\"\n").unwrap();
    assert_eq!(c.pso_params().dimensions, 2);
    assert!(!c.to_toml().contains("dimensions"), "derived, not written");
}
