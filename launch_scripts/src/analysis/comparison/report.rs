//! `COMPARISON.md`: its first paragraph answers the two questions from the numbers
//! (is the chemotaxis competitive? does distributed adaptation help every strategy?), then
//! per scenario the final fitness of every controller, the change during adaptation, best
//! found against the final average (§4.2) and what losing a fifth of the robots costs.
//! Group fitness (targets found, the swarm's performance, §4.2) decides; individual fitness
//! (what the PSO optimises) is shown beside it. Two means differ when their 95 % intervals
//! do not overlap ([`MeanSem::compare_95`], the report's rule).

use std::cmp::Ordering;

use epuck_interfaces::config::Strategy;

use super::figures::scenario_figures;
use super::{Comparison, Controller, Fitness, difference, fmt_pct, relation, strategy_label};
use crate::analysis::aggregate::FINAL_WINDOW;
use crate::analysis::markdown::Markdown;
use crate::analysis::statistics::{MeanSem, Z_95};
use crate::study::baselines::POPULATIONS;
use crate::study::comparison::Condition;
use crate::study::comparison::fixed::FixedController;

/// "1.23 ± 0.45" (± the 95 % interval).
fn ci(m: &MeanSem, digits: usize) -> String {
    if m.mean.is_nan() {
        return "n/a".into();
    }
    format!("{:.*} ± {:.*}", digits, m.mean, digits, m.ci95())
}

/// A strategy's best controller for group fitness with all robots: its best adapted
/// neighbourhood's final average or its best fixed parameters, whichever finds more.
fn best_controller(c: &Comparison, s: Strategy, scenario: &str) -> Option<(Controller, Fitness)> {
    let fixed = Controller::Fixed(FixedController::BestForGroup);
    let fixed = c
        .fitness(s, scenario, Condition::AllRobots, &fixed)
        .map(|f| (fixed, f));
    [c.best_adapted(s, scenario, Condition::AllRobots), fixed]
        .into_iter()
        .flatten()
        .max_by(|a, b| a.1.group.mean.total_cmp(&b.1.group.mean))
}

/// Is the chemotaxis competitive: per scenario, its best controller against the best of
/// the other strategies that sense locally only (those needing a global frame apart).
fn competitive(c: &Comparison) -> String {
    if !c.spec.strategies.contains(&Strategy::Chemotaxis) {
        return "**Is the bio-inspired search competitive?** Not answered: chemotaxis is not among the compared \
                strategies."
            .into();
    }
    let mut verdicts = Vec::new();
    let mut details = Vec::new();
    for scenario in &c.spec.scenarios {
        let name = scenario.name.as_str();
        let Some((ck, cf)) = best_controller(c, Strategy::Chemotaxis, name) else {
            continue;
        };
        let best_of = |global: bool| {
            c.spec
                .strategies
                .iter()
                .filter(|&&s| s != Strategy::Chemotaxis && s.needs_global_frame() == global)
                .filter_map(|&s| best_controller(c, s, name).map(|b| (s, b)))
                .max_by(|a, b| a.1.1.group.mean.total_cmp(&b.1.1.group.mean))
        };
        let mut text = format!(
            "in the {name} scenario chemotaxis finds {:.2} targets per evaluation ({})",
            cf.group.mean,
            ck.label()
        );
        match best_of(false) {
            Some((s, (k, f))) => {
                let r = relation(&cf.group, &f.group);
                verdicts.push(r != "worse than");
                text += &format!(
                    ", {r} the best other strategy that senses locally only, {} with {:.2} ({})",
                    s.name(),
                    f.group.mean,
                    k.label()
                );
            }
            None => text += ", with no other local-sensing strategy to compare",
        }
        if let Some((s, (k, f))) = best_of(true) {
            text += &format!(
                "; {}, which needs a global frame, finds {:.2} ({}): chemotaxis is {} it",
                s.name(),
                f.group.mean,
                k.label(),
                relation(&cf.group, &f.group)
            );
        }
        details.push(text);
    }
    let answer = match (verdicts.iter().all(|&v| v), verdicts.iter().any(|&v| v)) {
        _ if verdicts.is_empty() => "Not answered (no other local-sensing strategy)",
        (true, _) => "Yes",
        (false, true) => "In some scenarios only",
        (false, false) => "No",
    };
    format!(
        "**Is the bio-inspired search competitive?** {answer}: {}.",
        details.join("; ")
    )
}

/// Does adaptation help: per strategy and scenario, the best adapted neighbourhood's final
/// average against the initial random population it started from, and against the best
/// fixed parameters.
fn adaptation_helps(c: &Comparison) -> String {
    let (mut helped, mut not) = (Vec::new(), Vec::new());
    let (mut reaches, mut below) = (Vec::new(), Vec::new());
    for &s in &c.spec.strategies {
        for scenario in &c.spec.scenarios {
            let name = scenario.name.as_str();
            let fixed = |k| c.fitness(s, name, Condition::AllRobots, &Controller::Fixed(k));
            let Some((k, adapted)) = c.best_adapted(s, name, Condition::AllRobots) else {
                continue;
            };
            let tag = format!("{} ({name})", s.name());
            if let Some(initial) = fixed(FixedController::InitialPopulation) {
                let item = format!(
                    "{tag} {} ({})",
                    fmt_pct(initial.group.mean, adapted.group.mean),
                    k.label()
                );
                match adapted.group.compare_95(&initial.group) {
                    Some(Ordering::Greater) => helped.push(item),
                    _ => not.push(item),
                }
            }
            if let Some(best) = fixed(FixedController::BestForGroup) {
                match adapted.group.compare_95(&best.group) {
                    Some(Ordering::Less) => below.push(tag),
                    _ => reaches.push(tag),
                }
            }
        }
    }
    let list = |v: &[String]| {
        if v.is_empty() {
            "none".to_string()
        } else {
            v.join(", ")
        }
    };
    let answer = match (not.is_empty(), helped.is_empty()) {
        (true, false) => "Yes, every strategy",
        (false, false) => "Only some strategies",
        (_, true) => "No",
    };
    format!(
        "**Does distributed adaptation help every strategy?** {answer}: the adapted swarm (best neighbourhood, \
         final average) finds more targets than the initial random population it starts from, 95 % intervals \
         apart, for {}; not for {}. It is as good as or better than the best fixed parameters for {}, and below \
         them for {}.",
        list(&helped),
        list(&not),
        list(&reaches),
        list(&below)
    )
}

fn setup(md: &mut Markdown, c: &Comparison) {
    let s = c.spec;
    md.heading(2, "Set-up");
    md.para(format!(
        "{} strategies × {} scenarios × {} neighbourhoods × {} runs of {} iterations with {} robots, each \
         with all robots and with a fifth ({}) lost at iteration {}; master seed {}, the same seeds for \
         every strategy and condition (same arenas, targets, noise and lost robots). Adaptation starts from \
         random particles (§4.1); the final average is the mean of the last {FINAL_WINDOW} iterations, best \
         found the §4.2 selection ({} re-evaluations, {} group evaluations). Fixed controllers ran in the \
         phase of the scenario's last iteration with seeds of their own, {} evaluations each: the best fixed \
         parameters are the optima of a landscape over the strategy's own parameters (up to {} points, {} \
         evaluations per point, common random numbers) re-measured with fresh seeds; the initial random \
         population is {POPULATIONS} swarms of §4.1 initial particles, not adapted. With a fifth lost the \
         fixed controllers lose the same robots before their first evaluation. Group fitness = targets \
         found per evaluation; ± = 95 % interval ({Z_95} standard errors); two means differ when their \
         intervals do not overlap. Strategies marked *(global frame)* know where they are in the arena; \
         the others sense locally only.",
        s.strategies.len(),
        s.scenarios.len(),
        s.neighbourhoods.len(),
        s.runs,
        s.base.iterations,
        s.base.world.robots,
        s.base.world.robots / 5,
        s.base.iterations / 5,
        s.master_seed,
        s.best_found.reevaluations,
        s.best_found.group_evaluations,
        s.fixed.evaluations,
        s.fixed.landscape_points,
        s.fixed.landscape_evaluations,
    ));
    md.table_header(&["strategy", "landscape", "rank correlation individual/group"]);
    for f in &c.fixed {
        md.row(&[
            format!("{} ({})", strategy_label(f.strategy), f.scenario),
            format!("{} levels, {} points", f.levels, f.points),
            f.spearman_individual_group
                .map_or("undefined".into(), |r| format!("{r:.3}")),
        ]);
    }
    md.blank();
}

/// Final fitness of every controller, one table per measure.
fn finals(md: &mut Markdown, c: &Comparison, scenario: &str) {
    md.heading(3, "Final fitness (all robots)");
    let controllers = c.controllers();
    let mut header = vec!["strategy".to_string()];
    header.extend(controllers.iter().map(Controller::label));
    let header: Vec<&str> = header.iter().map(String::as_str).collect();
    for (measure, individual) in [("group fitness", false), ("individual fitness", true)] {
        md.para(format!("{measure}:"));
        md.table_header(&header);
        for &s in &c.spec.strategies {
            let mut row = vec![strategy_label(s)];
            for k in &controllers {
                row.push(c.fitness(s, scenario, Condition::AllRobots, k).map_or(
                    "n/a".into(),
                    |f| {
                        if individual {
                            ci(&f.individual, 4)
                        } else {
                            ci(&f.group, 2)
                        }
                    },
                ));
            }
            md.row(&row);
        }
        md.blank();
    }
}

/// The change from the initial random population to the final average, per neighbourhood.
fn changes(md: &mut Markdown, c: &Comparison, scenario: &str) {
    md.heading(3, "Change during adaptation (all robots)");
    md.para(
        "From the initial random population (measured in the phase the final average is measured in) to the \
         final average; the verdict compares the two with 95 % intervals.",
    );
    md.table_header(&[
        "strategy",
        "neighbourhood",
        "group: initial → final",
        "change",
        "final vs initial",
        "individual: change",
        "final vs best fixed (group)",
    ]);
    for &s in &c.spec.strategies {
        let fixed = |k| c.fitness(s, scenario, Condition::AllRobots, &Controller::Fixed(k));
        let (Some(initial), best) = (
            fixed(FixedController::InitialPopulation),
            fixed(FixedController::BestForGroup),
        ) else {
            continue;
        };
        for n in &c.spec.neighbourhoods {
            let k = Controller::FinalAverage(n.to_string());
            let Some(f) = c.fitness(s, scenario, Condition::AllRobots, &k) else {
                continue;
            };
            md.row(&[
                strategy_label(s),
                n.to_string(),
                format!("{:.2} → {:.2}", initial.group.mean, f.group.mean),
                fmt_pct(initial.group.mean, f.group.mean),
                relation(&f.group, &initial.group).to_string(),
                fmt_pct(initial.individual.mean, f.individual.mean),
                best.map_or("n/a".into(), |b| relation(&f.group, &b.group).to_string()),
            ]);
        }
    }
    md.blank();
}

/// §4.2: best found against the final average, per neighbourhood.
fn best_found(md: &mut Markdown, c: &Comparison, scenario: &str) {
    md.heading(3, "Best found vs final average (§4.2, all robots)");
    md.table_header(&[
        "strategy",
        "neighbourhood",
        "final average (group)",
        "best found (group)",
        "best found − final",
        "best found vs final",
    ]);
    for &s in &c.spec.strategies {
        for n in &c.spec.neighbourhoods {
            let get = |k| c.fitness(s, scenario, Condition::AllRobots, &k);
            let (Some(fa), Some(bf)) = (
                get(Controller::FinalAverage(n.to_string())),
                get(Controller::BestFound(n.to_string())),
            ) else {
                continue;
            };
            md.row(&[
                strategy_label(s),
                n.to_string(),
                ci(&fa.group, 2),
                ci(&bf.group, 2),
                ci(&difference(&fa.group, &bf.group), 2),
                relation(&bf.group, &fa.group).to_string(),
            ]);
        }
    }
    md.blank();
}

/// What a fifth of the robots lost costs every controller.
fn degradation(md: &mut Markdown, c: &Comparison, scenario: &str) {
    md.heading(3, "With a fifth of the robots lost");
    md.table_header(&[
        "strategy",
        "controller",
        "group: all robots",
        "group: a fifth lost",
        "change",
        "lost vs all",
        "individual: change",
    ]);
    for &s in &c.spec.strategies {
        for k in c.controllers() {
            let (Some(all), Some(lost)) = (
                c.fitness(s, scenario, Condition::AllRobots, &k),
                c.fitness(s, scenario, Condition::FifthLost, &k),
            ) else {
                continue;
            };
            md.row(&[
                strategy_label(s),
                k.label(),
                ci(&all.group, 2),
                ci(&lost.group, 2),
                fmt_pct(all.group.mean, lost.group.mean),
                relation(&lost.group, &all.group).to_string(),
                fmt_pct(all.individual.mean, lost.individual.mean),
            ]);
        }
    }
    md.blank();
}

/// The whole of `COMPARISON.md`.
pub fn render(c: &Comparison) -> String {
    let mut md = Markdown::new();
    md.heading(1, "Search strategies compared (issue #19, §6)");
    md.para(format!("{} {}", competitive(c), adaptation_helps(c)));
    md.para(
        "Generated by `swarm compare` from the stored runs; every number below is in `comparison.csv` \
         (controllers) and `curves.csv` (adaptation curves).",
    );
    setup(&mut md, c);
    for scenario in &c.spec.scenarios {
        let name = scenario.name.as_str();
        md.heading(2, format!("Scenario `{name}`"));
        finals(&mut md, c, name);
        changes(&mut md, c, name);
        best_found(&mut md, c, name);
        degradation(&mut md, c, name);
        md.heading(3, "Figures");
        for (stem, caption) in scenario_figures(name) {
            md.para(format!("![{caption}](figures/{stem}.png)"));
        }
    }
    md.heading(2, "What the robots do: one frame per strategy");
    md.para(
        "Targets are the orange discs (their emission shaded around them), robots the small \
         discs coloured by what they do, each with its path of the evaluation behind it; \
         `swarm render` with the run's configuration and seed draws the whole evaluation as \
         an animation.",
    );
    for &s in &c.spec.strategies {
        md.para(format!(
            "![{}](figures/{}.png)",
            super::frames::frame_caption(c.spec, s),
            super::frames::frame_stem(s)
        ));
    }
    md.into_string()
}
