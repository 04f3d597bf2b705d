//! What a run folder holds besides figures: `results.csv`, `results.json`
//! and `report.md`.

use serde::{Deserialize, Serialize};

use crate::bootstrap::Interval;
use crate::config::Experiment;
use crate::eval::CellResult;
use crate::runner::RunResults;
use crate::seeds::{
    Aggregates, PAIRS, PairedDiff, Scores, SeedStat, SeedSummary, aggregates, normalised_scores,
    paired_lengths, seed_summaries,
};

/// A method's optimality gap on a solved cell: its mean episode length
/// (over training seeds for a learned method) as a ratio to the exact
/// optimum, with the ratio's 95% interval (the optimum is exact, so the
/// interval is the length's divided by it: over seeds for several runs,
/// over episodes for one).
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
    /// `mean_length / optimum`, with its interval.
    pub ratio: Interval,
    /// The ratio of each run (training seed).
    pub per_seed: Vec<f64>,
}

/// Every method's optimality gap on every solved cell.
pub fn gaps(results: &RunResults, summaries: &[SeedSummary]) -> Vec<Gap> {
    summaries
        .iter()
        .filter_map(|s| {
            let optimum = results.optimum(s.spiders, s.flies)?.mean_length;
            let (low, high) = interval_of(&s.length);
            Some(Gap {
                method: s.method.clone(),
                spiders: s.spiders,
                flies: s.flies,
                optimum,
                ratio: Interval {
                    estimate: s.length.mean.estimate / optimum,
                    low: low / optimum,
                    high: high / optimum,
                },
                per_seed: s.length.per_seed.iter().map(|l| l / optimum).collect(),
            })
        })
        .collect()
}

/// The 95% interval of a statistic: over seeds for several runs, over
/// episodes (normal approximation) for one.
pub fn interval_of(stat: &SeedStat) -> (f64, f64) {
    if stat.per_seed.len() > 1 {
        (stat.mean.low, stat.mean.high)
    } else {
        (
            stat.mean.estimate - stat.episode_ci95,
            stat.mean.estimate + stat.episode_ci95,
        )
    }
}

/// `results.json`: every run's record on every cell, the seed-level
/// summaries, every paired comparison, the exact optima, the optimality
/// gaps, the rliable aggregates and the learned methods' trainings.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct ResultsFile {
    /// One record per method run (training seed) × cell.
    pub cells: Vec<CellResult>,
    /// One summary per method × cell, over its runs.
    pub summaries: Vec<SeedSummary>,
    /// Paired differences in episode length against the reference methods.
    pub paired: Vec<PairedDiff>,
    /// Exact optima of the solved cells.
    pub optima: Vec<crate::Optimum>,
    /// Optimality gaps on the solved cells.
    pub gaps: Vec<Gap>,
    /// IQM, probabilities of improvement and performance profiles (IQM and
    /// profiles empty without a `random` method to normalise by).
    pub aggregates: Option<Aggregates>,
    /// The trainings behind the learned methods (empty without them).
    #[serde(default)]
    pub trainings: Vec<TrainingRecord>,
}

/// One training of a run, as `results.json` records it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrainingRecord {
    /// The learned method.
    pub method: String,
    /// The training seed.
    pub seed: u64,
    /// Spiders of the model.
    pub spiders: usize,
    /// The fly counts it was trained on.
    pub flies: Vec<usize>,
    /// The spider counts it was trained on (one model for several,
    /// `layout = "one-model"`); absent when it serves `spiders` only.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub spider_mix: Vec<usize>,
    /// Environment steps trained.
    pub steps: u64,
    /// Wall time of the training in seconds (of the original run when reused).
    pub wall_seconds: f64,
    /// CPU time of the training's thread in seconds (of the original run
    /// when reused); absent where the folder predates the record.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cpu_seconds: Option<f64>,
    /// Whether this run found the training done and loaded it.
    pub reused: bool,
    /// Mean length of the last training episodes (the curve's last point).
    pub final_mean_length: Option<f32>,
    /// The SIMD level of Burn's kernels on the machine that trained it
    /// ([`pursuit_learn::kernels`]); absent where the folder predates the record.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kernels: Option<String>,
    /// The training folder.
    pub folder: std::path::PathBuf,
}

impl TrainingRecord {
    /// Whether it was trained with kernels other than `here`'s (never for
    /// a folder that predates the record: unknown is not different).
    pub fn other_kernels(&self, here: &str) -> bool {
        crate::training::other_level(self.kernels.as_deref(), here).is_some()
    }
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
                seed: t.seed,
                spiders: t.scenario.spiders(),
                flies: if t.fly_mix.is_empty() {
                    vec![t.scenario.flies()]
                } else {
                    t.fly_mix.clone()
                },
                spider_mix: t.spider_mix.clone(),
                steps: last.map_or(0, |p| p.steps),
                wall_seconds: t.trained.wall_seconds,
                cpu_seconds: t.trained.cpu_seconds,
                reused: t.trained.reused,
                final_mean_length: last.and_then(|p| p.mean_length),
                kernels: t.trained.kernels.clone(),
                folder: t.dir.clone(),
            }
        })
        .collect()
}

/// The CPU time of the trainings `records` ran now (not reused), summed:
/// `None` when there is none or one lacks it (older folders, or no thread
/// clock).
pub fn new_trainings_cpu_seconds(records: &[TrainingRecord]) -> Option<f64> {
    let mut ran = records.iter().filter(|t| !t.reused).peekable();
    ran.peek()?;
    ran.try_fold(0.0, |total, t| t.cpu_seconds.map(|cpu| total + cpu))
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

/// What the report derives from a run: seed-level summaries, paired
/// comparisons against every reference, optimality gaps and, when the run
/// has a `random` method to normalise by, the rliable aggregates.
#[derive(Clone, Debug)]
pub struct Analysis {
    /// One summary per method × cell.
    pub summaries: Vec<SeedSummary>,
    /// Paired differences against every reference, each method's cells
    /// corrected together.
    pub paired: Vec<PairedDiff>,
    /// Optimality gaps on the solved cells.
    pub gaps: Vec<Gap>,
    /// Normalised scores of every run.
    pub scores: Option<Scores>,
    /// IQM, probabilities of improvement and performance profiles.
    pub aggregates: Option<Aggregates>,
}

/// The analysis of `results`, with `experiment`'s references and bootstrap.
pub fn analyse(experiment: &Experiment, results: &RunResults) -> Analysis {
    let bootstrap = &experiment.config.statistics;
    let summaries = seed_summaries(results, bootstrap);
    let mut references = experiment.references();
    for (x, y) in PAIRS {
        // The claims compare these pairs cell by cell.
        let has = |name: &str| results.methods.iter().any(|m| m == name);
        if has(x) && has(y) && !references.contains(&y) {
            references.push(y);
        }
    }
    let paired = references
        .into_iter()
        .flat_map(|reference| paired_lengths(results, reference, bootstrap))
        .collect();
    let gaps = gaps(results, &summaries);
    let scores = normalised_scores(results, &summaries);
    let aggregates = Some(aggregates(results, scores.as_ref(), bootstrap));
    Analysis {
        summaries,
        paired,
        gaps,
        scores,
        aggregates,
    }
}
