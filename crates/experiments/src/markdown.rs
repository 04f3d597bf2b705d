//! `report.md`: the setup, a table per metric and method, the paper's
//! claims restated with seed-level statistics, the rliable aggregates, the
//! paired comparisons, the per-seed means, the optimality gaps and the
//! trainings.

use std::fmt::Write as _;

use crate::bootstrap::Interval;
use crate::config::Experiment;
use crate::report::{Analysis, TrainingRecord, training_records};
use crate::runner::RunResults;
use crate::seeds::{ALPHA, PairedDiff, SeedSummary, Tally, summary_of, tally};
use crate::training::other_level;

/// A metric of the report's tables.
struct Metric {
    title: &'static str,
    cell: fn(&SeedSummary) -> String,
}

const METRICS: [Metric; 4] = [
    Metric {
        title: "Mean episode length",
        cell: |s| s.length.format(2),
    },
    Metric {
        title: "Capture rate (share of episodes with every fly captured)",
        cell: |s| format!("{:.1}%", 100.0 * s.capture_rate),
    },
    Metric {
        title: "Mean team reward",
        cell: |s| s.reward.format(1),
    },
    Metric {
        title: "Mean planning time per step (ms)",
        cell: |s| format!("{:.4}", s.planning_ms),
    },
];

/// The Markdown report of a run.
pub fn markdown(
    experiment: &Experiment,
    results: &RunResults,
    analysis: &Analysis,
    wall_seconds: f64,
    figures: &[(&str, &str)],
) -> String {
    let config = &experiment.config;
    let mut md = String::new();
    let _ = writeln!(md, "# Experiment `{}`\n", config.name);
    let _ = writeln!(
        md,
        "Rules `{}`, {}×{} grid, max_steps {}; {} episodes per cell and method, seed {}, \
         the same initial states for every method; team reward scored with the `{}` scheme. \
         Wall time {:.1} s (trainings included where this run trained models). The resolved configuration is `config.toml` \
         beside this file.\n",
        crate::runner::rules_label(experiment),
        experiment.rules.width,
        experiment.rules.height,
        experiment.rules.max_steps,
        config.episodes,
        config.seed,
        config.reward.scheme.name(),
        wall_seconds
    );
    let seeded = seeded_methods(analysis);
    if !seeded.is_empty() {
        let _ = writeln!(
            md,
            "Learned methods ({}) are trained once per training seed ({}) and every seed's \
             models are evaluated on the same episodes. **A learned method's figure is the mean \
             over training seeds, `[low, high]` its 95% percentile-bootstrap interval over seeds** \
             ({} resamples, seed {}); planners are one run each and show `± the 95% interval over \
             episodes`. The interval over episodes of learned methods, which holds the trained \
             models fixed, is in the per-seed tables.\n",
            seeded.join(", "),
            seeds_text(config.training.seeds.as_slice()),
            config.statistics.resamples,
            config.statistics.seed
        );
    }
    for (title, file) in figures {
        let _ = writeln!(md, "![{title}]({file})\n");
    }
    for metric in &METRICS {
        let _ = writeln!(md, "## {}\n", metric.title);
        for method in &results.methods {
            let _ = writeln!(md, "### {method}\n");
            table(&mut md, experiment, |n, m| {
                summary_of(&analysis.summaries, method, n, m).map_or("–".into(), metric.cell)
            });
        }
    }
    claims(&mut md, experiment, results, analysis);
    aggregates(&mut md, analysis);
    for reference in experiment.references() {
        comparison(&mut md, experiment, results, &analysis.paired, reference);
    }
    per_seed(&mut md, analysis);
    optimality(&mut md, experiment, results, analysis);
    training(&mut md, experiment);
    md
}

fn seeded_methods(analysis: &Analysis) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for s in &analysis.summaries {
        if s.seeds.iter().any(Option::is_some) && !out.contains(&s.method) {
            out.push(s.method.clone());
        }
    }
    out
}

fn seeds_text(seeds: &[u64]) -> String {
    seeds
        .iter()
        .map(u64::to_string)
        .collect::<Vec<_>>()
        .join(", ")
}

const TESTS: &str = "Significance: a z-test over paired episodes where both sides are single \
    runs, a one-sample t-test of the per-seed paired differences where one side has several \
    training seeds, Welch's t-test of the per-seed means where both have; then \
    Holm–Bonferroni over the cells counted, family-wise error rate 5%.";

/// One paired difference as a table cell: the seed-level interval where
/// there is one, else the episode-level; bold when significant.
fn diff_cell(d: &PairedDiff) -> String {
    let text = match &d.seed_interval {
        Some(i) => format!("{:+.2} [{:+.2}, {:+.2}]", d.mean, i.low, i.high),
        None => format!("{:+.2} ± {:.2}", d.mean, d.ci95),
    };
    if d.significant {
        format!("**{text}**")
    } else {
        text
    }
}

fn tally_text(t: Tally) -> String {
    format!(
        "significantly shorter on {} cells, longer on {}, no significant difference on {}",
        t.shorter, t.longer, t.tied
    )
}

/// The paired comparison of every method against `reference`.
fn comparison(
    md: &mut String,
    experiment: &Experiment,
    results: &RunResults,
    paired: &[PairedDiff],
    reference: &str,
) {
    let _ = writeln!(
        md,
        "## Paired comparison against `{reference}`\n\nMean paired difference in episode \
         length (method − {reference}) over the same initial states, with its 95% interval \
         over training seeds `[low, high]` where a side has several, else `±` over episodes. \
         **Bold**: significant after Holm–Bonferroni over the method's cells below. Negative is \
         faster. {TESTS}\n"
    );
    for method in results.methods.iter().filter(|m| *m != reference) {
        let mine: Vec<&PairedDiff> = paired
            .iter()
            .filter(|d| d.reference == reference && d.method == *method)
            .collect();
        let _ = writeln!(md, "### {method}\n");
        table(md, experiment, |n, m| {
            mine.iter()
                .find(|d| d.spiders == n && d.flies == m)
                .map_or("–".into(), |d| diff_cell(d))
        });
        let _ = writeln!(
            md,
            "{} against {reference}: {}.\n",
            method,
            tally_text(tally(&mine))
        );
    }
}

/// The paper's two claims, restated with corrected counts and
/// probabilities of improvement.
fn claims(md: &mut String, experiment: &Experiment, results: &RunResults, analysis: &Analysis) {
    let has = |m: &str| results.methods.iter().any(|x| x == m);
    if !has("mappo") || !(has("dqn") || has("rollout")) {
        return;
    }
    let _ = writeln!(
        md,
        "## The paper's claims\n\nCell counts are Holm–Bonferroni-corrected over exactly the \
         cells counted (family-wise error rate {:.0}%). {TESTS} P(X < Y) is the probability \
         that a run of X has a shorter mean episode length than a run of Y on a cell drawn \
         uniformly from those named (rliable's probability of improvement; ties count half), \
         with its 95% stratified-bootstrap interval; above 0.5 favours X.\n",
        100.0 * ALPHA
    );
    let cells_with = |spiders: &[usize]| -> Vec<(usize, usize)> {
        experiment
            .scenarios
            .iter()
            .map(|s| (s.spiders(), s.flies()))
            .filter(|(n, _)| spiders.contains(n))
            .collect()
    };
    let counted = |x: &str, y: &str, cells: &[(usize, usize)]| -> Vec<&PairedDiff> {
        analysis
            .paired
            .iter()
            .filter(|d| d.method == x && d.reference == y && cells.contains(&(d.spiders, d.flies)))
            .collect()
    };
    let probability = |x: &str, y: &str, spiders: Option<usize>| -> Option<Interval> {
        let aggregates = analysis.aggregates.as_ref()?;
        aggregates
            .improvement
            .iter()
            .find(|i| i.x == x && i.y == y && i.spiders == spiders)
            .map(|i| i.probability)
    };
    let p_text = |x: &str, y: &str, spiders: Option<usize>| {
        probability(x, y, spiders).map_or("–".into(), |p| p.format(2))
    };
    if has("dqn") {
        let many: Vec<usize> = experiment
            .config
            .spiders
            .iter()
            .copied()
            .filter(|&n| n >= 3)
            .collect();
        let diffs = counted("mappo", "dqn", &cells_with(&many));
        if !diffs.is_empty() {
            let t = tally(&diffs);
            let _ = writeln!(
                md,
                "**MAPPO ≤ DQN on the cells with 3–4 spiders** ({} cells): MAPPO is {} \
                 (MAPPO − DQN).",
                diffs.len(),
                tally_text(t)
            );
            let per: Vec<String> = many
                .iter()
                .map(|&n| format!("{n} spiders {}", p_text("mappo", "dqn", Some(n))))
                .collect();
            let _ = writeln!(
                md,
                "P(MAPPO < DQN): {}; over all cells {}. The claim {}.\n",
                per.join("; "),
                p_text("mappo", "dqn", None),
                verdict(t)
            );
        }
    }
    if has("rollout") {
        let all: Vec<usize> = experiment.config.spiders.clone();
        let diffs = counted("mappo", "rollout", &cells_with(&all));
        if !diffs.is_empty() {
            let t = tally(&diffs);
            let _ = writeln!(
                md,
                "**MAPPO against Rollout** ({} cells): MAPPO is {} (MAPPO − Rollout).",
                diffs.len(),
                tally_text(t)
            );
            let per: Vec<String> = all
                .iter()
                .map(|&n| format!("{n} spiders {}", p_text("mappo", "rollout", Some(n))))
                .collect();
            let _ = writeln!(
                md,
                "P(MAPPO < Rollout): {}; over all cells {}.\n",
                per.join("; "),
                p_text("mappo", "rollout", None)
            );
        }
    }
}

fn verdict(t: Tally) -> &'static str {
    match (t.shorter, t.longer, t.tied) {
        (_, 0, 0) => "holds on every cell counted",
        (_, 0, _) => {
            "is not contradicted on any cell (MAPPO is never significantly longer), \
                      but not every cell shows a significant difference"
        }
        _ => "fails on the cells where MAPPO is significantly longer",
    }
}

/// The rliable aggregates: IQM of the normalised score, probabilities of
/// improvement, and the performance profile.
fn aggregates(md: &mut String, analysis: &Analysis) {
    let Some(aggregates) = &analysis.aggregates else {
        return;
    };
    if aggregates.iqm.is_empty() && aggregates.improvement.is_empty() {
        return;
    }
    let cells = analysis.scores.as_ref().map_or(0, |s| s.cells.len());
    let _ = writeln!(md, "## Aggregates over cells (rliable)\n");
    if aggregates.iqm.is_empty() {
        let _ = writeln!(
            md,
            "No IQM or performance profile: they normalise by the `random` method, which this \
             run leaves out.\n"
        );
    } else {
        let _ = writeln!(
            md,
            "Normalised score of a run on a cell: \
             `(random − length) / (random − best)`, with `random` the `random` method's mean \
             episode length and `best` the exact optimum where the cell was solved, else the \
             shortest mean of any run on the cell (0: random play, 1: the best known; \
             docs/DECISIONS.md says why). IQM: the interquartile mean over every cell and run \
             ({cells} cells), with its 95% stratified-bootstrap interval (runs resampled within \
             each cell).\n"
        );
        let _ = writeln!(
            md,
            "| method | runs per cell | IQM of the normalised score |"
        );
        let _ = writeln!(md, "|---|---|---|");
    }
    for (method, interval) in &aggregates.iqm {
        let runs = analysis
            .summaries
            .iter()
            .find(|s| s.method == *method)
            .map_or(0, |s| s.seeds.len());
        let _ = writeln!(md, "| {method} | {runs} | {} |", interval.format(3));
    }
    if !aggregates.improvement.is_empty() {
        let _ = writeln!(
            md,
            "\nProbability of improvement P(X < Y) in mean episode length, with its 95% \
             stratified-bootstrap interval:\n"
        );
        let _ = writeln!(md, "| X | Y | cells | P(X < Y) |");
        let _ = writeln!(md, "|---|---|---|---|");
        for i in &aggregates.improvement {
            let cells = i.spiders.map_or("all".into(), |n| format!("{n} spiders"));
            let _ = writeln!(
                md,
                "| {} | {} | {cells} | {} |",
                i.x,
                i.y,
                i.probability.format(3)
            );
        }
    }
    md.push('\n');
}

/// Per learned method: each seed's mean episode length on every cell, the
/// seed-level interval and the episode-level interval side by side.
fn per_seed(md: &mut String, analysis: &Analysis) {
    let methods = seeded_methods(analysis);
    if methods.is_empty() {
        return;
    }
    let _ = writeln!(
        md,
        "## Training seeds\n\nMean episode length of each training seed's models, the mean \
         over seeds with its 95% bootstrap interval over seeds, and the 95% half-width over \
         evaluation episodes (models held fixed) of that mean.\n"
    );
    for method in methods {
        let mine: Vec<&SeedSummary> = analysis
            .summaries
            .iter()
            .filter(|s| s.method == method)
            .collect();
        let seeds = &mine[0].seeds;
        let _ = writeln!(md, "### {method}\n");
        let _ = write!(md, "| cell |");
        for seed in seeds {
            let _ = write!(md, " seed {} |", seed.map_or("?".into(), |s| s.to_string()));
        }
        let _ = writeln!(md, " mean | over seeds | over episodes |");
        let _ = writeln!(md, "|---|{}---|---|---|", "---|".repeat(seeds.len()));
        for s in mine {
            let _ = write!(md, "| {} × {} |", s.spiders, s.flies);
            for v in &s.length.per_seed {
                let _ = write!(md, " {v:.2} |");
            }
            let i = s.length.mean;
            let _ = writeln!(
                md,
                " {:.2} | [{:.2}, {:.2}] | ± {:.2} |",
                i.estimate, i.low, i.high, s.length.episode_ci95
            );
        }
        md.push('\n');
    }
}

/// The training section: every training, what it cost and where its model is.
fn training(md: &mut String, experiment: &Experiment) {
    if experiment.trainings.is_empty() {
        return;
    }
    let layout = match experiment.config.training.layout {
        crate::Layout::PerCell => "One model per cell",
        crate::Layout::PerSpiderCount => {
            "One model per spider count, trained on a mix of the grid's fly counts"
        }
        crate::Layout::OneModel => {
            "One MAPPO model (set architecture) for the whole grid, trained on a mix of every \
             spider and fly count; other learners one model per spider count"
        }
    };
    let _ = writeln!(
        md,
        "## Training\n\n{layout}, per training seed ({}); each training folder (model, \
         `curve.csv`, `train.toml`) is under `models/<method>/seed-<s>/`. *Reused*: found \
         finished in the run folder and loaded instead of trained.\n",
        seeds_text(&experiment.config.training.seeds)
    );
    let _ = writeln!(
        md,
        "| method | seed | spiders × flies trained on | steps | training time | share of a core | steps/s | last 100 training episodes: mean length | reused |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|");
    let records = training_records(experiment);
    for t in &records {
        let flies = match t.flies.as_slice() {
            [first, .., last] => format!("{first}–{last}"),
            [only] => only.to_string(),
            [] => "–".into(),
        };
        let spiders = match t.spider_mix.as_slice() {
            [first, .., last] => format!("{first}–{last}"),
            _ => t.spiders.to_string(),
        };
        let _ = writeln!(
            md,
            "| {} | {} | {spiders}×{flies} | {} | {:.0} s | {} | {:.0} | {} | {} |",
            t.method,
            t.seed,
            t.steps,
            t.wall_seconds,
            t.cpu_seconds.map_or("–".into(), |cpu| format!(
                "{:.2}",
                cpu / t.wall_seconds.max(1e-9)
            )),
            t.steps as f64 / t.wall_seconds.max(1e-9),
            t.final_mean_length
                .map_or("–".into(), |l| format!("{l:.2}")),
            if t.reused { "yes" } else { "no" }
        );
    }
    // A fold from +0, not `sum`: the sum of no f64 is −0, printed "-0".
    let seconds = |reused: bool| -> f64 {
        records
            .iter()
            .filter(|t| t.reused == reused)
            .fold(0.0, |total, t| total + t.wall_seconds)
    };
    let total = seconds(false);
    let reused = if records.iter().any(|t| t.reused) {
        format!(
            " (the reused trainings took {:.0} s when they ran)",
            seconds(true)
        )
    } else {
        String::new()
    };
    let cpu = crate::new_trainings_cpu_seconds(&records).map_or(String::new(), |cpu| {
        format!(" of wall time and {cpu:.0} s of CPU time on the trainings' threads")
    });
    let _ = writeln!(
        md,
        "\nTraining time of this run, summed over trainings: {total:.0} s{cpu}{reused}. \
         A training's share of a core is its thread's CPU time over its wall time: \
         below 1 where it waited for a core.\n"
    );
    let _ = writeln!(
        md,
        "{}\n",
        kernels_note(&records, &pursuit_learn::kernels())
    );
}

/// Which SIMD level of Burn's kernels the models were trained with, against
/// `here`'s: a model reproduces bit for bit only under the same level.
pub(crate) fn kernels_note(records: &[TrainingRecord], here: &str) -> String {
    let mut other = std::collections::BTreeMap::<&str, usize>::new();
    for label in records
        .iter()
        .filter_map(|t| other_level(t.kernels.as_deref(), here))
    {
        *other.entry(label).or_default() += 1;
    }
    let unknown = records.iter().filter(|t| t.kernels.is_none()).count();
    let mut note = format!(
        "Burn's CPU kernels on this machine: `{here}` (`pursuit_learn::kernels`; the same seed \
         and configuration train the same model only under the same kernels)."
    );
    if !other.is_empty() {
        let labels: Vec<String> = other
            .iter()
            .map(|(label, count)| format!("`{label}` ({count})"))
            .collect();
        let _ = write!(
            note,
            " **{} of {} trainings were made with other kernels**: {}. Training them again \
             here would give other models, so their rows reproduce only on a machine with \
             those kernels.",
            other.values().sum::<usize>(),
            records.len(),
            labels.join(", ")
        );
    } else if unknown == 0 {
        note.push_str(" Every model of this run was trained with them.");
    }
    if unknown > 0 {
        let _ = write!(
            note,
            " {unknown} of {} trainings predate the record and do not say.",
            records.len()
        );
    }
    note
}

/// The optimality-gap section: the exact optima and each method's ratio to them.
fn optimality(md: &mut String, experiment: &Experiment, results: &RunResults, analysis: &Analysis) {
    if results.optima.is_empty() {
        return;
    }
    let _ = writeln!(
        md,
        "## Optimality gap\n\nThe exact optimal mean episode length (value iteration, \
         `pursuit-exact`) of every cell with at most {} joint states, and each method's mean \
         episode length as a ratio to it, with its 95% interval (over training seeds for \
         learned methods, over episodes for planners). 1.000 is optimal.\n",
        experiment.config.optimum.max_states
    );
    let _ = writeln!(md, "| cell | optimum | states | solve s |");
    let _ = writeln!(md, "|---|---|---|---|");
    for o in &results.optima {
        let _ = writeln!(
            md,
            "| {} × {} | {:.4} | {} | {:.2} |",
            o.spiders, o.flies, o.mean_length, o.states, o.seconds
        );
    }
    let _ = write!(md, "\n| method |");
    for o in &results.optima {
        let _ = write!(md, " {} × {} |", o.spiders, o.flies);
    }
    let _ = write!(md, "\n|---|");
    for _ in &results.optima {
        let _ = write!(md, "---|");
    }
    md.push('\n');
    for method in &results.methods {
        let _ = write!(md, "| {method} |");
        for o in &results.optima {
            let gap = analysis
                .gaps
                .iter()
                .find(|g| g.method == *method && g.spiders == o.spiders && g.flies == o.flies);
            let _ = match gap {
                Some(g) => write!(md, " {} |", g.ratio.format(3)),
                None => write!(md, " – |"),
            };
        }
        md.push('\n');
    }
    md.push('\n');
}

fn table(md: &mut String, experiment: &Experiment, cell: impl Fn(usize, usize) -> String) {
    let config = &experiment.config;
    let _ = write!(md, "| spiders \\ flies |");
    for m in &config.flies {
        let _ = write!(md, " {m} |");
    }
    let _ = write!(md, "\n|---|");
    for _ in &config.flies {
        let _ = write!(md, "---|");
    }
    md.push('\n');
    for &n in &config.spiders {
        let _ = write!(md, "| **{n}** |");
        for &m in &config.flies {
            let _ = write!(md, " {} |", cell(n, m));
        }
        md.push('\n');
    }
    md.push('\n');
}

#[cfg(test)]
mod tests {
    use super::*;

    fn record(kernels: Option<&str>) -> TrainingRecord {
        TrainingRecord {
            method: "mappo".into(),
            seed: 1,
            spiders: 2,
            flies: vec![1, 2],
            spider_mix: Vec::new(),
            steps: 2048,
            wall_seconds: 1.0,
            cpu_seconds: None,
            reused: true,
            final_mean_length: None,
            kernels: kernels.map(str::to_owned),
            folder: "models/mappo/seed-1/2x1-2".into(),
        }
    }

    #[test]
    fn the_cpu_total_counts_the_trainings_run_now_and_only_when_each_has_one() {
        let ran = |cpu: Option<f64>| TrainingRecord {
            reused: false,
            cpu_seconds: cpu,
            ..record(None)
        };
        let reused = TrainingRecord {
            cpu_seconds: Some(100.0),
            ..record(None)
        };
        let total = crate::new_trainings_cpu_seconds;
        assert_eq!(
            total(&[ran(Some(1.5)), reused.clone(), ran(Some(2.0))]),
            Some(3.5)
        );
        assert_eq!(total(&[ran(Some(1.5)), ran(None)]), None);
        assert_eq!(total(std::slice::from_ref(&reused)), None);
        assert_eq!(total(&[]), None);
    }

    #[test]
    fn the_kernels_note_counts_trainings_made_under_other_kernels() {
        let here = "x86_64 V3";
        let same = kernels_note(&[record(Some(here)), record(Some(here))], here);
        assert!(same.contains("`x86_64 V3`"), "{same}");
        assert!(
            same.contains("Every model of this run was trained with them."),
            "{same}"
        );
        assert!(!same.contains("other kernels**"), "{same}");

        let mixed = [
            record(Some(here)),
            record(Some("aarch64 Neon")),
            record(Some("aarch64 Neon")),
            record(None),
        ];
        let note = kernels_note(&mixed, here);
        assert!(
            note.contains("**2 of 4 trainings were made with other kernels**: `aarch64 Neon` (2)."),
            "{note}"
        );
        assert!(
            note.contains("1 of 4 trainings predate the record"),
            "{note}"
        );
        assert!(!note.contains("Every model"), "{note}");
        assert!(
            !record(None).other_kernels(here),
            "unknown is not different"
        );
    }
}
