//! What a run folder holds besides figures: `results.csv`, `results.json`
//! and `report.md`.

use std::fmt::Write as _;

use serde::{Deserialize, Serialize};

use crate::config::Experiment;
use crate::eval::CellResult;
use crate::runner::RunResults;
use crate::stats::Estimate;

/// A method's paired difference in episode length against the reference
/// method on one cell (negative: the method is faster).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PairedDiff {
    /// The method compared.
    pub method: String,
    /// The method it is compared against.
    pub reference: String,
    /// Spiders.
    pub spiders: usize,
    /// Flies.
    pub flies: usize,
    /// Mean of `length(method) − length(reference)` over paired episodes.
    pub mean: f64,
    /// Half-width of its 95% confidence interval.
    pub ci95: f64,
}

impl PairedDiff {
    /// Whether the interval excludes zero.
    pub fn significant(&self) -> bool {
        Estimate {
            mean: self.mean,
            ci95: self.ci95,
        }
        .excludes_zero()
    }
}

/// Paired differences in episode length of every method against `reference`.
pub fn paired_lengths(results: &RunResults, reference: &str) -> Vec<PairedDiff> {
    let lengths = |episodes: &[crate::EpisodeResult]| -> Vec<f64> {
        episodes.iter().map(|e| f64::from(e.length)).collect()
    };
    let mut out = Vec::new();
    for cell in &results.cells {
        let r = &cell.result;
        if r.method == reference {
            continue;
        }
        let Some(base) = results.find(reference, r.spiders, r.flies) else {
            continue;
        };
        let diff = Estimate::paired(&lengths(&cell.episodes), &lengths(&base.episodes));
        out.push(PairedDiff {
            method: r.method.clone(),
            reference: reference.to_owned(),
            spiders: r.spiders,
            flies: r.flies,
            mean: diff.mean,
            ci95: diff.ci95,
        });
    }
    out
}

/// A method's optimality gap on a solved cell: its mean episode length as a
/// ratio to the exact optimum, with the ratio's 95% CI half-width (the
/// optimum is exact, so the interval is the length's divided by it).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Gap {
    /// The method.
    pub method: String,
    /// Spiders.
    pub spiders: usize,
    /// Flies.
    pub flies: usize,
    /// The exact optimal mean episode length.
    pub optimum: f64,
    /// `mean_length / optimum`.
    pub ratio: f64,
    /// Half-width of the ratio's 95% confidence interval.
    pub ci95: f64,
}

/// Every method's optimality gap on every solved cell.
pub fn gaps(results: &RunResults) -> Vec<Gap> {
    results
        .cells
        .iter()
        .filter_map(|cell| {
            let r = &cell.result;
            let optimum = results.optimum(r.spiders, r.flies)?.mean_length;
            Some(Gap {
                method: r.method.clone(),
                spiders: r.spiders,
                flies: r.flies,
                optimum,
                ratio: r.mean_length / optimum,
                ci95: r.ci95_length / optimum,
            })
        })
        .collect()
}

/// `results.json`: every cell's record, every paired comparison, the exact
/// optima, the optimality gaps and the learned methods' trainings.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct ResultsFile {
    /// One record per method × cell.
    pub cells: Vec<CellResult>,
    /// Paired differences in episode length against the reference method.
    pub paired: Vec<PairedDiff>,
    /// Exact optima of the solved cells.
    pub optima: Vec<crate::Optimum>,
    /// Optimality gaps on the solved cells.
    pub gaps: Vec<Gap>,
    /// The trainings behind the learned methods (empty without them).
    #[serde(default)]
    pub trainings: Vec<TrainingRecord>,
}

/// One training of a run, as `results.json` records it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrainingRecord {
    /// The learned method.
    pub method: String,
    /// Spiders of the model.
    pub spiders: usize,
    /// The fly counts it was trained on.
    pub flies: Vec<usize>,
    /// Environment steps trained.
    pub steps: u64,
    /// Wall time of the training in seconds (of the original run when reused).
    pub wall_seconds: f64,
    /// Whether this run found the training done and loaded it.
    pub reused: bool,
    /// Mean length of the last training episodes (the curve's last point).
    pub final_mean_length: Option<f32>,
    /// The training folder.
    pub folder: std::path::PathBuf,
}

/// The records of `experiment`'s trainings.
pub fn training_records(experiment: &Experiment) -> Vec<TrainingRecord> {
    experiment
        .trainings
        .iter()
        .map(|t| {
            let last = t.trained.curve.last();
            TrainingRecord {
                method: t.method.clone(),
                spiders: t.scenario.spiders(),
                flies: if t.fly_mix.is_empty() {
                    vec![t.scenario.flies()]
                } else {
                    t.fly_mix.clone()
                },
                steps: last.map_or(0, |p| p.steps),
                wall_seconds: t.trained.wall_seconds,
                reused: t.trained.reused,
                final_mean_length: last.and_then(|p| p.mean_length),
                folder: t.dir.clone(),
            }
        })
        .collect()
}

/// The records as CSV, one row per method × cell, with a header.
pub fn csv(cells: &[CellResult]) -> Result<String, csv::Error> {
    let mut writer = csv::Writer::from_writer(Vec::new());
    for cell in cells {
        writer.serialize(cell)?;
    }
    let bytes = writer.into_inner().map_err(|e| e.into_error())?;
    Ok(String::from_utf8(bytes).expect("CSV of numbers and names is UTF-8"))
}

/// A metric of the report's tables.
struct Metric {
    title: &'static str,
    cell: fn(&CellResult) -> String,
}

const METRICS: [Metric; 4] = [
    Metric {
        title: "Mean episode length (± 95% CI)",
        cell: |r| format!("{:.2} ± {:.2}", r.mean_length, r.ci95_length),
    },
    Metric {
        title: "Capture rate (share of episodes with every fly captured)",
        cell: |r| format!("{:.1}%", 100.0 * r.capture_rate),
    },
    Metric {
        title: "Mean team reward (± 95% CI)",
        cell: |r| format!("{:.1} ± {:.1}", r.mean_reward, r.ci95_reward),
    },
    Metric {
        title: "Mean planning time per step (ms)",
        cell: |r| format!("{:.4}", r.planning_ms),
    },
];

/// The Markdown report: the setup, a table per metric and method (spiders as
/// rows, flies as columns), and the paired comparison against the reference.
pub fn markdown(
    experiment: &Experiment,
    results: &RunResults,
    paired: &[PairedDiff],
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
         Wall time {:.1} s. The resolved configuration is `config.toml` beside this file.\n",
        crate::runner::rules_label(experiment),
        experiment.rules.width,
        experiment.rules.height,
        experiment.rules.max_steps,
        config.episodes,
        config.seed,
        config.reward.scheme.name(),
        wall_seconds
    );
    for (title, file) in figures {
        let _ = writeln!(md, "![{title}]({file})\n");
    }
    for metric in &METRICS {
        let _ = writeln!(md, "## {}\n", metric.title);
        for method in &results.methods {
            let _ = writeln!(md, "### {method}\n");
            table(&mut md, config, |n, m| {
                results
                    .find(method, n, m)
                    .map_or("–".into(), |c| (metric.cell)(&c.result))
            });
        }
    }
    for reference in experiment.references() {
        comparison(&mut md, experiment, results, paired, reference);
    }
    optimality(&mut md, experiment, results);
    training(&mut md, experiment);
    md
}

/// The paired comparison of every method against `reference`.
fn comparison(
    md: &mut String,
    experiment: &Experiment,
    results: &RunResults,
    paired: &[PairedDiff],
    reference: &str,
) {
    let config = &experiment.config;
    let _ = writeln!(
        md,
        "## Paired comparison against `{reference}`\n\nMean paired difference in episode \
         length (method − {reference}) with its 95% CI, over the same initial states. \
         **Bold**: the interval excludes zero. Negative is faster.\n"
    );
    let paired: Vec<PairedDiff> = paired
        .iter()
        .filter(|d| d.reference == reference)
        .cloned()
        .collect();
    for method in results.methods.iter().filter(|m| *m != reference) {
        let _ = writeln!(md, "### {method}\n");
        table(md, config, |n, m| {
            paired
                .iter()
                .find(|d| d.method == *method && d.spiders == n && d.flies == m)
                .map_or("–".into(), |d| {
                    let text = format!("{:+.2} ± {:.2}", d.mean, d.ci95);
                    if d.significant() {
                        format!("**{text}**")
                    } else {
                        text
                    }
                })
        });
        let (better, worse, tied) = tally(&paired, method);
        let _ = writeln!(
            md,
            "Significantly shorter on {better} cells, longer on {worse}, no significant \
             difference on {tied}.\n"
        );
    }
}

/// The training section: every learned method's cells, what they cost and
/// where their models are.
fn training(md: &mut String, experiment: &Experiment) {
    if experiment.trainings.is_empty() {
        return;
    }
    let layout = match experiment.config.training.layout {
        crate::Layout::PerCell => "One model per cell",
        crate::Layout::PerSpiderCount => {
            "One model per spider count, trained on a mix of the grid's fly counts"
        }
    };
    let _ = writeln!(
        md,
        "## Training\n\n{layout}, seed {}; each training folder (model, `curve.csv`, \
         `train.toml`) is under `models/`. *Reused*: found finished in the run folder and \
         loaded instead of trained.\n",
        experiment.config.training.seed
    );
    let _ = writeln!(
        md,
        "| method | spiders × flies trained on | steps | training time | steps/s | last 100 training episodes: mean length | reused |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|---|");
    let records = training_records(experiment);
    for t in &records {
        let flies = match t.flies.as_slice() {
            [first, .., last] => format!("{first}–{last}"),
            [only] => only.to_string(),
            [] => "–".into(),
        };
        let _ = writeln!(
            md,
            "| {} | {}×{flies} | {} | {:.0} s | {:.0} | {} | {} |",
            t.method,
            t.spiders,
            t.steps,
            t.wall_seconds,
            t.steps as f64 / t.wall_seconds.max(1e-9),
            t.final_mean_length
                .map_or("–".into(), |l| format!("{l:.2}")),
            if t.reused { "yes" } else { "no" }
        );
    }
    let total: f64 = records
        .iter()
        .filter(|t| !t.reused)
        .map(|t| t.wall_seconds)
        .sum();
    let _ = writeln!(
        md,
        "\nTraining time of this run, summed over trainings: {total:.0} s.\n"
    );
}

/// The optimality-gap section: the exact optima and each method's ratio to them.
fn optimality(md: &mut String, experiment: &Experiment, results: &RunResults) {
    if results.optima.is_empty() {
        return;
    }
    let _ = writeln!(
        md,
        "## Optimality gap\n\nThe exact optimal mean episode length (value iteration, \
         `pursuit-exact`) of every cell with at most {} joint states, and each method's mean \
         episode length as a ratio to it (± 95% CI). 1.000 is optimal.\n",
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
    let all = gaps(results);
    for method in &results.methods {
        let _ = write!(md, "| {method} |");
        for o in &results.optima {
            let gap = all
                .iter()
                .find(|g| g.method == *method && g.spiders == o.spiders && g.flies == o.flies);
            let _ = match gap {
                Some(g) => write!(md, " {:.3} ± {:.3} |", g.ratio, g.ci95),
                None => write!(md, " – |"),
            };
        }
        md.push('\n');
    }
    md.push('\n');
}

fn tally(paired: &[PairedDiff], method: &str) -> (usize, usize, usize) {
    let mine = paired.iter().filter(|d| d.method == method);
    let better = mine
        .clone()
        .filter(|d| d.significant() && d.mean < 0.0)
        .count();
    let worse = mine
        .clone()
        .filter(|d| d.significant() && d.mean > 0.0)
        .count();
    (better, worse, mine.count() - better - worse)
}

fn table(md: &mut String, config: &crate::ExperimentConfig, cell: impl Fn(usize, usize) -> String) {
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
