//! What a run says once its learned methods have several training seeds:
//! per method and cell, the mean over seeds with a seed-level bootstrap
//! interval beside the episode-level one ([`SeedSummary`]); paired
//! comparisons whose significance is tested over seeds and corrected for
//! the number of cells ([`PairedDiff`], Holm–Bonferroni); and the rliable
//! aggregates over cells ([`Aggregates`]: IQM of a normalised score,
//! probability of improvement, performance profiles).
//!
//! A planner (a heuristic, Rollout, the exact policy) is one run: its
//! evaluation is a function of the shared evaluation seeds. A learned
//! method is one run per training seed. Where a test needs a spread over
//! seeds and a side has a single run, the evaluation episodes are held
//! fixed (they are the same for every run), so the test measures how much
//! the trained models differ, not how the episodes were drawn; the
//! episode-level interval, reported beside, measures the latter.

use serde::{Deserialize, Serialize};

use crate::bootstrap::{Bootstrap, Interval, iqm, mean, probability_lower, share_above};
use crate::runner::{CellOutcome, RunResults};
use crate::stats::{Estimate, Z95, holm, normal_p, one_sample_p, welch_p};

/// The family-wise error rate of every corrected count in the report.
pub const ALPHA: f64 = 0.05;

/// One metric of a method on a cell over its runs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SeedStat {
    /// The metric's mean over each run's episodes, one value per run.
    pub per_seed: Vec<f64>,
    /// The mean over runs, with its percentile-bootstrap interval over runs
    /// (degenerate for a single run).
    pub mean: Interval,
    /// Half-width of the 95% interval from the evaluation episodes alone
    /// (the runs' models held fixed).
    pub episode_ci95: f64,
}

impl SeedStat {
    fn of(estimates: &[Estimate], bootstrap: &Bootstrap) -> SeedStat {
        let per_seed: Vec<f64> = estimates.iter().map(|e| e.mean).collect();
        let k = estimates.len().max(1) as f64;
        SeedStat {
            mean: bootstrap.mean(&per_seed),
            episode_ci95: estimates.iter().map(|e| e.ci95.powi(2)).sum::<f64>().sqrt() / k,
            per_seed,
        }
    }

    /// The mean with the interval that matters: over seeds for several runs
    /// (`mean [low, high]`), over episodes for one (`mean ± ci`).
    pub fn format(&self, digits: usize) -> String {
        if self.per_seed.len() > 1 {
            self.mean.format(digits)
        } else {
            format!(
                "{:.d$} ± {:.d$}",
                self.mean.estimate,
                self.episode_ci95,
                d = digits
            )
        }
    }
}

/// A method on one cell over its runs (training seeds).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SeedSummary {
    /// The method.
    pub method: String,
    /// Spiders.
    pub spiders: usize,
    /// Flies.
    pub flies: usize,
    /// The training seed of each run (`None`: a planner).
    pub seeds: Vec<Option<u64>>,
    /// Episode length.
    pub length: SeedStat,
    /// Team reward per episode.
    pub reward: SeedStat,
    /// Share of episodes with every fly captured, mean over runs.
    pub capture_rate: f64,
    /// Planning milliseconds per step, mean over runs.
    pub planning_ms: f64,
}

/// The cells of a run, in the order of its first method's outcomes.
pub fn cells_of(results: &RunResults) -> Vec<(usize, usize)> {
    let mut cells = Vec::new();
    for c in &results.cells {
        let cell = (c.result.spiders, c.result.flies);
        if !cells.contains(&cell) {
            cells.push(cell);
        }
    }
    cells
}

/// Every method's summary on every cell it ran, methods-major.
pub fn seed_summaries(results: &RunResults, bootstrap: &Bootstrap) -> Vec<SeedSummary> {
    let mut out = Vec::new();
    for method in &results.methods {
        for (n, m) in cells_of(results) {
            let runs: Vec<&CellOutcome> = results.runs(method, n, m).collect();
            if runs.is_empty() {
                continue;
            }
            let estimate = |f: fn(&crate::CellResult) -> Estimate| -> Vec<Estimate> {
                runs.iter().map(|r| f(&r.result)).collect()
            };
            let k = runs.len() as f64;
            out.push(SeedSummary {
                method: method.clone(),
                spiders: n,
                flies: m,
                seeds: runs.iter().map(|r| r.seed).collect(),
                length: SeedStat::of(
                    &estimate(|r| Estimate {
                        mean: r.mean_length,
                        ci95: r.ci95_length,
                    }),
                    bootstrap,
                ),
                reward: SeedStat::of(
                    &estimate(|r| Estimate {
                        mean: r.mean_reward,
                        ci95: r.ci95_reward,
                    }),
                    bootstrap,
                ),
                capture_rate: runs.iter().map(|r| r.result.capture_rate).sum::<f64>() / k,
                planning_ms: runs.iter().map(|r| r.result.planning_ms).sum::<f64>() / k,
            });
        }
    }
    out
}

/// The summary of `method` on a cell.
pub fn summary_of<'a>(
    summaries: &'a [SeedSummary],
    method: &str,
    spiders: usize,
    flies: usize,
) -> Option<&'a SeedSummary> {
    summaries
        .iter()
        .find(|s| s.method == method && s.spiders == spiders && s.flies == flies)
}

/// How a paired difference was tested.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Test {
    /// Both sides are single runs: a z-test of the paired per-episode
    /// differences.
    PairedEpisodes,
    /// One side has several training seeds: a one-sample t-test of the
    /// per-seed paired differences against the other side's single run.
    SeedsAgainstRun,
    /// Both sides have several training seeds (independent trainings):
    /// Welch's t-test of the per-seed means.
    WelchSeeds,
}

/// A method's paired difference in episode length against a reference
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
    /// Mean of `length(method) − length(reference)`, over paired episodes
    /// and (mean over runs) training seeds.
    pub mean: f64,
    /// Half-width of its 95% interval from the evaluation episodes alone.
    pub ci95: f64,
    /// Its 95% percentile-bootstrap interval over training seeds (absent
    /// when both sides are single runs).
    pub seed_interval: Option<Interval>,
    /// The p-value of the test named by `test` (two-sided, uncorrected).
    pub p_value: f64,
    /// How the difference was tested.
    pub test: Test,
    /// Whether the difference is significant after Holm–Bonferroni over
    /// every cell of this method against this reference, at [`ALPHA`].
    pub significant: bool,
}

/// Per run, the episode lengths of `method` on the cell.
fn lengths(results: &RunResults, method: &str, n: usize, m: usize) -> Vec<Vec<f64>> {
    results
        .runs(method, n, m)
        .map(|c| c.episodes.iter().map(|e| f64::from(e.length)).collect())
        .collect()
}

/// Per episode, the mean over runs.
fn episode_means(runs: &[Vec<f64>]) -> Vec<f64> {
    let k = runs.len() as f64;
    (0..runs[0].len())
        .map(|e| runs.iter().map(|r| r[e]).sum::<f64>() / k)
        .collect()
}

/// The paired difference of two sides' runs on one cell, uncorrected.
fn difference(
    a: &[Vec<f64>],
    b: &[Vec<f64>],
    bootstrap: &Bootstrap,
) -> (f64, f64, Option<Interval>, f64, Test) {
    let episodes = Estimate::paired(&episode_means(a), &episode_means(b));
    let means = |runs: &[Vec<f64>]| -> Vec<f64> { runs.iter().map(|r| mean(r)).collect() };
    let (ma, mb) = (means(a), means(b));
    match (a.len(), b.len()) {
        (1, 1) => {
            let se = episodes.ci95 / Z95;
            let p = if se > 0.0 {
                normal_p(episodes.mean / se)
            } else if episodes.mean == 0.0 {
                1.0
            } else {
                0.0
            };
            (episodes.mean, episodes.ci95, None, p, Test::PairedEpisodes)
        }
        (_, 1) | (1, _) => {
            let per_seed: Vec<f64> = if b.len() == 1 {
                ma.iter().map(|x| x - mb[0]).collect()
            } else {
                mb.iter().map(|y| ma[0] - y).collect()
            };
            let interval = bootstrap.mean(&per_seed);
            let p = one_sample_p(&per_seed).expect("two runs or more");
            (
                episodes.mean,
                episodes.ci95,
                Some(interval),
                p,
                Test::SeedsAgainstRun,
            )
        }
        _ => {
            let interval = bootstrap.mean_difference(&ma, &mb);
            let p = welch_p(&ma, &mb).expect("two runs or more on each side");
            (
                episodes.mean,
                episodes.ci95,
                Some(interval),
                p,
                Test::WelchSeeds,
            )
        }
    }
}

/// Paired differences in episode length of every method against
/// `reference` on every cell both ran, each method's cells corrected
/// together (Holm–Bonferroni at [`ALPHA`]).
pub fn paired_lengths(
    results: &RunResults,
    reference: &str,
    bootstrap: &Bootstrap,
) -> Vec<PairedDiff> {
    let mut out = Vec::new();
    for method in results.methods.iter().filter(|m| *m != reference) {
        let mut mine = Vec::new();
        for (n, m) in cells_of(results) {
            let (a, b) = (
                lengths(results, method, n, m),
                lengths(results, reference, n, m),
            );
            if a.is_empty() || b.is_empty() {
                continue;
            }
            let (mean, ci95, seed_interval, p_value, test) = difference(&a, &b, bootstrap);
            mine.push(PairedDiff {
                method: method.clone(),
                reference: reference.to_owned(),
                spiders: n,
                flies: m,
                mean,
                ci95,
                seed_interval,
                p_value,
                test,
                significant: false,
            });
        }
        let p: Vec<f64> = mine.iter().map(|d| d.p_value).collect();
        for (d, rejected) in mine.iter_mut().zip(holm(&p, ALPHA)) {
            d.significant = rejected;
        }
        out.extend(mine);
    }
    out
}

/// A count of cells: where the method is significantly shorter, longer, or
/// neither, Holm–Bonferroni-corrected over exactly these cells.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Tally {
    /// Cells where the method is significantly shorter.
    pub shorter: usize,
    /// Cells where it is significantly longer.
    pub longer: usize,
    /// Cells with no significant difference.
    pub tied: usize,
}

/// The corrected tally of `diffs` (one method against one reference, on
/// the cells that make the family).
pub fn tally(diffs: &[&PairedDiff]) -> Tally {
    let p: Vec<f64> = diffs.iter().map(|d| d.p_value).collect();
    let rejected = holm(&p, ALPHA);
    let count = |sign: f64| {
        diffs
            .iter()
            .zip(&rejected)
            .filter(|(d, r)| **r && d.mean * sign > 0.0)
            .count()
    };
    let (shorter, longer) = (count(-1.0), count(1.0));
    Tally {
        shorter,
        longer,
        tied: diffs.len() - shorter - longer,
    }
}

/// The normalised score of every run: per cell,
/// `(random − length) / (random − best)`, where `random` is the `random`
/// method's mean episode length and `best` the exact optimum when the cell
/// was solved, else the shortest mean of any run on the cell. 0 is random
/// play, 1 the best known; the lengths of different cells (7 steps at 1 × 1
/// for the optimum, 500 for a trapped heuristic) become comparable.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Scores {
    /// The cells, in run order (those where the score is defined).
    pub cells: Vec<(usize, usize)>,
    /// Per method: per cell, one score per run.
    pub methods: Vec<(String, Vec<Vec<f64>>)>,
}

/// The normalised scores of a run, or `None` without a `random` method.
pub fn normalised_scores(results: &RunResults, summaries: &[SeedSummary]) -> Option<Scores> {
    if !results.methods.iter().any(|m| m == "random") {
        return None;
    }
    let mut cells = Vec::new();
    let mut methods: Vec<(String, Vec<Vec<f64>>)> = results
        .methods
        .iter()
        .map(|m| (m.clone(), Vec::new()))
        .collect();
    for (n, m) in cells_of(results) {
        let Some(random) = summary_of(summaries, "random", n, m) else {
            continue;
        };
        let random = random.length.mean.estimate;
        let shortest = summaries
            .iter()
            .filter(|s| s.spiders == n && s.flies == m)
            .flat_map(|s| s.length.per_seed.iter().copied())
            .fold(f64::INFINITY, f64::min);
        let best = results.optimum(n, m).map_or(shortest, |o| o.mean_length);
        if random - best <= 0.0 {
            continue;
        }
        cells.push((n, m));
        for (method, tasks) in &mut methods {
            let runs = summary_of(summaries, method, n, m)
                .map(|s| {
                    s.length
                        .per_seed
                        .iter()
                        .map(|x| (random - x) / (random - best))
                        .collect()
                })
                .unwrap_or_default();
            tasks.push(runs);
        }
    }
    Some(Scores { cells, methods })
}

/// The probability that `x` is shorter than `y` on a set of cells.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Improvement {
    /// The method hoped shorter.
    pub x: String,
    /// The method it is compared with.
    pub y: String,
    /// The spider count of the cells, or `None` for every cell.
    pub spiders: Option<usize>,
    /// `P(length(x) < length(y))` for a run of each on a random cell (ties
    /// half), with its stratified-bootstrap interval.
    pub probability: Interval,
}

/// The rliable aggregates of a run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Aggregates {
    /// Per method: the IQM of its normalised scores over every cell and
    /// run, with its stratified-bootstrap interval (empty without scores).
    pub iqm: Vec<(String, Interval)>,
    /// The probabilities of improvement of [`PAIRS`], per spider count and
    /// overall.
    pub improvement: Vec<Improvement>,
    /// Per method: the performance profile, at each of [`thresholds`] the
    /// share of runs whose score exceeds it, with its interval.
    pub profiles: Vec<(String, Vec<(f64, Interval)>)>,
}

/// The pairs of the paper's claims: MAPPO against DQN, and both against Rollout.
pub const PAIRS: [(&str, &str); 3] = [("mappo", "dqn"), ("mappo", "rollout"), ("dqn", "rollout")];

/// The score thresholds of a performance profile: 0 to 1 by 0.025.
pub fn thresholds() -> Vec<f64> {
    (0..=40).map(|i| f64::from(i) / 40.0).collect()
}

/// The aggregates of a run.
/// Without normalised scores (no `random` method to normalise by) only the
/// probabilities of improvement, which need none, are computed.
pub fn aggregates(
    results: &RunResults,
    scores: Option<&Scores>,
    bootstrap: &Bootstrap,
) -> Aggregates {
    let scored = scores.map_or(&[][..], |s| s.methods.as_slice());
    let iqm = scored
        .iter()
        .map(|(m, tasks)| (m.clone(), bootstrap.stratified(tasks, iqm)))
        .collect();
    let profiles = scored
        .iter()
        .map(|(m, tasks)| {
            let points = thresholds()
                .into_iter()
                .map(|t| (t, bootstrap.stratified(tasks, |r| share_above(r, t))))
                .collect();
            (m.clone(), points)
        })
        .collect();
    let mut improvement = Vec::new();
    let mut spider_counts: Vec<usize> = cells_of(results).iter().map(|c| c.0).collect();
    spider_counts.dedup();
    for (x, y) in PAIRS {
        if !results.methods.iter().any(|m| m == x) || !results.methods.iter().any(|m| m == y) {
            continue;
        }
        let groups = spider_counts.iter().map(|&n| Some(n)).chain([None]);
        for spiders in groups {
            let cells: Vec<(usize, usize)> = cells_of(results)
                .into_iter()
                .filter(|c| spiders.is_none_or(|n| c.0 == n))
                .collect();
            let tasks = |method: &str| -> Vec<Vec<f64>> {
                cells
                    .iter()
                    .map(|&(n, m)| {
                        lengths(results, method, n, m)
                            .iter()
                            .map(|r| mean(r))
                            .collect()
                    })
                    .collect()
            };
            improvement.push(Improvement {
                x: x.into(),
                y: y.into(),
                spiders,
                probability: bootstrap.stratified_pair(&tasks(x), &tasks(y), probability_lower),
            });
        }
    }
    Aggregates {
        iqm,
        improvement,
        profiles,
    }
}
