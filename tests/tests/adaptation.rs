//! Whole-system checks of the in-process adaptation (world + controller + PSO).

use launch_scripts::experiment::{Adaptation, ExperimentConfig, IterationOutcome};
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
    use epuck_interfaces::config::{EvaluationOrder, FirstIteration};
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
        a.swarm()
            .particles()
            .iter()
            .map(|p| p.personal_best_fitness())
            .collect()
    };
    let mut a = Adaptation::new(config).unwrap();
    let o = a.run_iteration().unwrap();
    assert_eq!(personal_bests(&a), best(&o, true));
    assert!(
        a.swarm()
            .particles()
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
