//! `REPORT.md`: each claim of the paper beside our number, saying plainly where they
//! differ.

use std::fmt::Write as _;

use epuck_interfaces::paper;

use super::aggregate::{Aggregate, CurveRow, Evaluations, FinalRow, SignificanceRow};
use super::paper_figures::figure_list;
use crate::reproduction::grid::GridSpec;
use crate::study::baselines::{FixedResult, POPULATIONS, ScenarioBaselines};

fn pct(from: f64, to: f64) -> f64 {
    100.0 * (to - from) / from
}

fn fmt_p(p: f64) -> String {
    if p.is_nan() {
        "n/a".into()
    } else if p < 1e-4 {
        format!("{p:.1e}")
    } else {
        format!("{p:.4}")
    }
}

/// Mean over the window of iterations `[from, to)` of one cell's curve.
fn window_mean(rows: &[&CurveRow], from: usize, to: usize, f: &dyn Fn(&CurveRow) -> f64) -> f64 {
    let v: Vec<f64> = rows
        .iter()
        .filter(|c| c.iteration >= from && c.iteration < to)
        .map(|c| f(c))
        .collect();
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

struct Change {
    neighbourhood: String,
    start: f64,
    end: f64,
}

/// Change of a curve from `start_iteration` to the mean of the last `window` iterations
/// of `[start_iteration, end_iteration)`.
fn changes(
    spec: &GridSpec,
    agg: &Aggregate,
    scenario: &str,
    start_iteration: usize,
    end_iteration: usize,
    f: &dyn Fn(&CurveRow) -> f64,
) -> Vec<Change> {
    spec.neighbourhoods
        .iter()
        .filter_map(|n| {
            let name = n.to_string();
            let rows: Vec<&CurveRow> = agg
                .curves
                .iter()
                .filter(|c| c.scenario == scenario && c.neighbourhood == name)
                .collect();
            let start = rows.iter().find(|c| c.iteration == start_iteration)?;
            let to = end_iteration.min(rows.len());
            let from = to.saturating_sub(agg.final_window).max(start_iteration);
            Some(Change {
                neighbourhood: name,
                start: f(start),
                end: window_mean(&rows, from, to, f),
            })
        })
        .collect()
}

fn change_table(out: &mut String, title: &str, unit: &str, rows: &[Change], paper: &str) {
    let _ = writeln!(out, "| {title} | start | end | change | paper |");
    let _ = writeln!(out, "| --- | --- | --- | --- | --- |");
    for c in rows {
        let _ = writeln!(
            out,
            "| {} | {:.4}{unit} | {:.4}{unit} | {:+.1} % | {paper} |",
            c.neighbourhood,
            c.start,
            c.end,
            pct(c.start, c.end)
        );
    }
    let _ = writeln!(out);
}

fn verdict(ok: bool) -> &'static str {
    if ok { "**agrees**" } else { "**differs**" }
}

fn final_row<'a>(agg: &'a Aggregate, scenario: &str, n: &str) -> Option<&'a FinalRow> {
    agg.final_rows
        .iter()
        .find(|f| f.scenario == scenario && f.neighbourhood == n)
}

fn sig<'a>(
    agg: &'a Aggregate,
    scenario: &str,
    measure: &str,
    test: &str,
) -> Option<&'a SignificanceRow> {
    agg.significance
        .iter()
        .find(|s| s.scenario == scenario && s.measure == measure && s.test == test)
}

/// Render the report for a complete grid.
/// The baselines section of one scenario (issue #9 part 5): the adapted swarm beside
/// controllers that do not adapt, and the answer to "is adaptation better?".
fn baselines_section(out: &mut String, agg: &Aggregate, name: &str, b: &ScenarioBaselines) {
    let _ = writeln!(
        out,
        "### Baselines: adaptation against fixed controllers
"
    );
    let _ = writeln!(
        out,
        "Every baseline ran in the phase of the scenario's last iteration ({} targets of power {}), {} evaluations each, seeds of \
         its own (`swarm reproduce` stores them in `baselines/`). The best fixed parameters are the optima of a \
         {}⁴-point landscape ({} evaluations per point, rank correlation of individual and group fitness {}), \
         re-measured. Group fitness = targets found per evaluation; ± one standard error.\n",
        b.phase.targets,
        b.phase.power,
        b.spec.evaluations,
        b.spec.levels,
        b.spec.landscape_evaluations,
        b.spearman_individual_group
            .map_or("undefined".to_string(), |r| format!("{r:.3}"))
    );
    let _ = writeln!(out, "| controller | group fitness | individual fitness |");
    let _ = writeln!(out, "| --- | --- | --- |");
    let cells: Vec<&FinalRow> = agg
        .final_rows
        .iter()
        .filter(|f| f.scenario == name)
        .collect();
    for f in &cells {
        let _ = writeln!(
            out,
            "| adapted, final average, {} | {:.2} ± {:.2} | {:.4} ± {:.4} |",
            f.neighbourhood,
            f.final_average_group_mean,
            f.final_average_group_sem,
            f.final_average_individual_mean,
            f.final_average_individual_sem
        );
    }
    for f in &cells {
        let _ = writeln!(
            out,
            "| adapted, best found, {} | {:.2} ± {:.2} | {:.4} ± {:.4} |",
            f.neighbourhood,
            f.best_found_group_mean,
            f.best_found_group_sem,
            f.best_found_individual_mean,
            f.best_found_individual_sem
        );
    }
    let params = |p: &epuck_search::SearchParams| {
        format!(
            "step {:.2} m, `RL_RANGE` {:.2} m, cw {:.2}, ccw {:.2} rad",
            p.step_size_m, p.rl_range_m, p.cw_limit_rad, p.ccw_limit_rad
        )
    };
    let row = |out: &mut String, label: String, r: &FixedResult| {
        let _ = writeln!(
            out,
            "| {label} | {:.2} ± {:.2} | {:.4} ± {:.4} |",
            r.group.mean, r.group.sem, r.individual.mean, r.individual.sem
        );
    };
    row(
        out,
        format!(
            "(a) initial random population, not adapted ({} swarms)",
            POPULATIONS
        ),
        &b.initial_population,
    );
    row(
        out,
        format!(
            "(b) best fixed for group fitness: {}",
            params(&b.best_group.params)
        ),
        &b.best_group,
    );
    row(
        out,
        format!(
            "(b) best fixed for individual fitness: {}",
            params(&b.best_individual.params)
        ),
        &b.best_individual,
    );
    for r in &b.random_walks {
        row(
            out,
            format!(
                "(c) random walk with obstacle avoidance, step {:.2} m",
                r.params.step_size_m
            ),
            r,
        );
    }
    let _ = writeln!(out);
    let best_cell = cells.iter().max_by(|a, c| {
        a.final_average_group_mean
            .total_cmp(&c.final_average_group_mean)
    });
    if let (Some(f), Some(walk)) = (best_cell, b.best_random_walk()) {
        let adapted = f.final_average_group_mean;
        let fixed = b.best_group.group.mean;
        let relation =
            if adapted > fixed + 2.0 * (f.final_average_group_sem + b.best_group.group.sem) {
                "better than"
            } else if adapted + 2.0 * (f.final_average_group_sem + b.best_group.group.sem) < fixed {
                "worse than"
            } else {
                "within two standard errors of"
            };
        let _ = writeln!(
            out,
            "- Is adaptation better than the best fixed controller? The best adapted swarm ({}, final average \
             {adapted:.2}) is **{relation}** the best fixed homogeneous controller ({fixed:.2}): {:+.1} %. Against \
             the initial random population: {:+.1} %; against the best random walk (step {:.2} m): {:+.1} %.\n",
            f.neighbourhood,
            pct(fixed, adapted),
            pct(b.initial_population.group.mean, adapted),
            walk.params.step_size_m,
            pct(walk.group.mean, adapted)
        );
    }
}

pub fn render(
    spec: &GridSpec,
    agg: &Aggregate,
    curve: Evaluations,
    baselines: &[ScenarioBaselines],
) -> String {
    let mut out = String::new();
    let b = &spec.base;
    let _ = writeln!(
        out,
        "# Reproduction report: Pugh & Martinoli, distributed adaptation in multi-robot search\n"
    );
    let _ = writeln!(
        out,
        "Generated by `swarm reproduce` / `swarm aggregate` from {} runs per cell; master seed {}; {} robots; {} \
         iterations × 2 evaluations × {} s; between evaluations robots `{}`; best found: {} re-evaluations of every \
         final personal best, then the chosen solution on all robots for {} evaluations (group fitness averaged \
         over those). Final average = mean of the last {} iterations.\n",
        spec.runs,
        spec.master_seed,
        b.world.robots,
        b.iterations,
        b.evaluation_s,
        b.between_evaluations,
        spec.best_found.reevaluations.max(1),
        spec.best_found.group_evaluations.max(1),
        agg.final_window
    );
    let _ = writeln!(
        out,
        "**Which evaluation the curves use:** every curve and every per-iteration number below is the *{}* of \
         each iteration (each iteration runs a personal-best re-evaluation and a new-position evaluation); \
         `curves.csv` has all three variants (`pbest`, `new`, `both`). The final average uses the mean of both \
         evaluations too.\n",
        curve.label()
    );
    let deviates = b.world.robots != paper::ROBOTS
        || b.iterations != paper::ITERATIONS
        || b.evaluation_s != paper::EVALUATION_S
        || spec.runs != paper::RUNS;
    if deviates {
        let _ = writeln!(
            out,
            "> This grid is **not** the paper's set-up ({} runs, {} robots, {} iterations, {} s); the \
             comparisons below are indicative only.\n",
            paper::RUNS,
            paper::ROBOTS,
            paper::ITERATIONS,
            paper::EVALUATION_S
        );
    }

    let last = b.iterations;
    for s in &spec.scenarios {
        let name = s.name.as_str();
        let switch = s
            .phases
            .get(1)
            .map(|p| p.from_iteration)
            .filter(|&i| i < last);
        let first_end = switch.unwrap_or(last);
        let _ = writeln!(out, "## Scenario `{name}`\n");
        let phases: Vec<String> = s
            .phases
            .iter()
            .map(|p| {
                format!(
                    "from iteration {}: {} targets of power {}",
                    p.from_iteration, p.targets, p.power
                )
            })
            .collect();
        let _ = writeln!(out, "Phases: {}.\n", phases.join("; "));

        let ind = changes(spec, agg, name, 0, first_end, &|c| c.individual(curve).mean);
        let grp = changes(spec, agg, name, 0, first_end, &|c| c.group(curve).mean);
        let span = if switch.is_some() {
            " (first phase)"
        } else {
            ""
        };
        let _ = writeln!(out, "### Improvement during adaptation{span}\n");
        let _ = writeln!(
            out,
            "Start = iteration 0; end = mean of the last {} iterations{span}.\n",
            agg.final_window
        );
        change_table(&mut out, "individual fitness", "", &ind, "≈ +30 %");
        change_table(&mut out, "group fitness (targets)", "", &grp, "> +100 %");
        if !ind.is_empty() {
            let ind_ok = ind
                .iter()
                .all(|c| pct(c.start, c.end) > 15.0 && pct(c.start, c.end) < 60.0);
            let grp_ok = grp.iter().all(|c| pct(c.start, c.end) > 100.0);
            let _ = writeln!(
                out,
                "- Paper: individual fitness rises by about 30 %. Ours: {} — {} (we call 15–60 % agreement).",
                ind.iter()
                    .map(|c| format!("{} {:+.1} %", c.neighbourhood, pct(c.start, c.end)))
                    .collect::<Vec<_>>()
                    .join(", "),
                verdict(ind_ok)
            );
            let _ = writeln!(
                out,
                "- Paper: group fitness rises by more than 100 %, much more than individual fitness. Ours: {} — {}.",
                grp.iter()
                    .map(|c| format!("{} {:+.1} %", c.neighbourhood, pct(c.start, c.end)))
                    .collect::<Vec<_>>()
                    .join(", "),
                verdict(grp_ok)
            );
            let larger = ind
                .iter()
                .zip(&grp)
                .all(|(i, g)| pct(g.start, g.end) > pct(i.start, i.end));
            let _ = writeln!(
                out,
                "- Paper: group fitness improves more than individual fitness (the two are well aligned). Ours: {}.\n",
                verdict(larger)
            );
        }

        if let Some(sw) = switch {
            let _ = writeln!(out, "### Adaptation after the switch at iteration {sw}\n");
            let ind2 = changes(spec, agg, name, sw, last, &|c| c.individual(curve).mean);
            let grp2 = changes(spec, agg, name, sw, last, &|c| c.group(curve).mean);
            let _ = writeln!(
                out,
                "Start = iteration {sw}; end = mean of the last {} iterations.\n",
                agg.final_window
            );
            change_table(
                &mut out,
                "individual fitness",
                "",
                &ind2,
                "rises, similar final values",
            );
            change_table(
                &mut out,
                "group fitness (targets)",
                "",
                &grp2,
                "lbest, ibest rise; gbest ≈ flat",
            );
            let g = |n: &str| {
                grp2.iter()
                    .find(|c| c.neighbourhood == n)
                    .map(|c| pct(c.start, c.end))
            };
            if let (Some(l), Some(i), Some(gb)) = (g("lbest"), g("ibest"), g("gbest")) {
                let _ = writeln!(
                    out,
                    "- Paper: after the switch lbest and ibest keep improving group fitness, gbest stays about constant \
                     (premature convergence). Ours: lbest {l:+.1} %, ibest {i:+.1} %, gbest {gb:+.1} % — {}.\n",
                    verdict(l > 5.0 && i > 5.0 && gb < l.min(i))
                );
            }
        }

        let _ = writeln!(out, "### Final average vs best found (Fig. 3)\n");
        let _ = writeln!(
            out,
            "| neighbourhood | runs | final average group fitness | best found group fitness |"
        );
        let _ = writeln!(out, "| --- | --- | --- | --- |");
        for f in agg.final_rows.iter().filter(|f| f.scenario == name) {
            let _ = writeln!(
                out,
                "| {} | {} | {:.2} ± {:.2} | {:.2} ± {:.2} |",
                f.neighbourhood,
                f.runs,
                f.final_average_group_mean,
                f.final_average_group_sem,
                f.best_found_group_mean,
                f.best_found_group_sem
            );
        }
        let _ = writeln!(out, "\n(mean ± standard error over runs)\n");
        let cells: Vec<&FinalRow> = agg
            .final_rows
            .iter()
            .filter(|f| f.scenario == name)
            .collect();
        if !cells.is_empty() {
            let as_high = cells.iter().all(|f| {
                f.final_average_group_mean
                    + 2.0 * f.final_average_group_sem.max(f.best_found_group_sem)
                    >= f.best_found_group_mean
            });
            let _ = writeln!(
                out,
                "- Paper: the final average group fitness is as high as the best-found solution's for every \
                 neighbourhood (continuing adaptation costs nothing). Ours (final average ≥ best found − 2 SE): {}.",
                verdict(as_high)
            );
            if let Some(g) = final_row(agg, name, "gbest") {
                let _ = writeln!(
                    out,
                    "- Paper: for gbest the final average is even higher than the best found. Ours: {:.2} vs {:.2} — {}.",
                    g.final_average_group_mean,
                    g.best_found_group_mean,
                    verdict(g.final_average_group_mean > g.best_found_group_mean)
                );
            }
            let mut ranked = cells.clone();
            ranked.sort_by(|a, b| {
                b.final_average_group_mean
                    .total_cmp(&a.final_average_group_mean)
            });
            let order: Vec<&str> = ranked.iter().map(|f| f.neighbourhood.as_str()).collect();
            let _ = writeln!(
                out,
                "- Paper: ibest reaches the highest group fitness. Our ranking by final average: {} — {}.\n",
                order.join(" > "),
                verdict(order.first() == Some(&"ibest"))
            );
        }

        match baselines.iter().find(|b| b.scenario == name) {
            Some(b) => baselines_section(&mut out, agg, name, b),
            None => {
                let _ = writeln!(
                    out,
                    "### Baselines\n\nNot measured (`--no-baselines`, or not stored yet): rerun `swarm aggregate` \
                     without `--no-baselines` to add them.\n"
                );
            }
        }

        let _ = writeln!(out, "### Significance (§4.2)\n");
        let _ = writeln!(out, "| measure | test | statistic | df | p | effect size |");
        let _ = writeln!(out, "| --- | --- | --- | --- | --- | --- |");
        for r in agg.significance.iter().filter(|r| r.scenario == name) {
            if r.p.is_nan() {
                let _ = writeln!(
                    out,
                    "| {} | {} | – | – | – | {} |",
                    r.measure, r.test, r.effect_name
                );
                continue;
            }
            let df = if r.df2.is_nan() {
                format!("{:.1}", r.df1)
            } else {
                format!("{:.0}, {:.0}", r.df1, r.df2)
            };
            let _ = writeln!(
                out,
                "| {} | {} | {:.3} | {df} | {} | {} = {:.3} |",
                r.measure,
                r.test,
                r.statistic,
                fmt_p(r.p),
                r.effect_name,
                r.effect_size
            );
        }
        let _ = writeln!(out);
        if name == "static" {
            let paper = [
                ("best found group fitness", "lbest", 0.0084),
                ("best found group fitness", "gbest", 0.0005),
                ("final average group fitness", "lbest", 1.6e-8),
                ("final average group fitness", "gbest", 0.0014),
            ];
            let _ = writeln!(
                out,
                "| paper's claim: ibest better than | measure | paper p | our p (Welch) | our mean difference sign |"
            );
            let _ = writeln!(out, "| --- | --- | --- | --- | --- |");
            for (measure, other, p) in paper {
                let ours = sig(agg, name, measure, &format!("Welch t: ibest vs {other}"));
                let (op, sign) = ours.map_or(("n/a".into(), "n/a"), |r| {
                    (
                        fmt_p(r.p),
                        if r.statistic > 0.0 {
                            "ibest higher"
                        } else {
                            "ibest lower"
                        },
                    )
                });
                let _ = writeln!(
                    out,
                    "| {other} | {measure} | {} | {op} | {sign} |",
                    fmt_p(p)
                );
            }
            let _ = writeln!(
                out,
                "\nThe paper reports p-values without naming its pairwise test; we use Welch's t-test (unequal \
                 variances) after a one-way ANOVA. A claim agrees if our p < 0.05 with ibest higher.\n"
            );
            for (measure, other, _) in paper {
                if let Some(r) = sig(agg, name, measure, &format!("Welch t: ibest vs {other}")) {
                    let v = if r.p.is_nan() {
                        "not computed"
                    } else {
                        verdict(r.p < 0.05 && r.statistic > 0.0)
                    };
                    let _ = writeln!(out, "- ibest vs {other}, {measure}: {v}.");
                }
            }
            let _ = writeln!(out);
        }
    }

    let _ = writeln!(out, "## Figures\n");
    for (stem, caption) in figure_list(spec) {
        let _ = writeln!(out, "- `figures/{stem}.png` (and `.svg`): {caption}.");
    }
    let _ = writeln!(
        out,
        "\nError bars are standard errors over runs. For the non-static scenario the later phase is drawn in a \
         second panel with its own y axis instead of the paper's rescaling by a chosen factor.\n"
    );
    let _ = writeln!(out, "## What was checked when results differ\n");
    let _ = writeln!(
        out,
        "See the README section *Reproduction: what we checked*: the model was checked against §3–§4 \
         (emission law and cap, noise, fitness normalisation, parameter scaling, PSO constants and order of \
         evaluations); it was not tuned to the paper's numbers."
    );
    out
}
