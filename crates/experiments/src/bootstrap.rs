//! Seed-level statistics in the protocol of rliable (Agarwal et al. 2021,
//! "Deep Reinforcement Learning at the Edge of the Statistical Precipice"):
//! percentile-bootstrap intervals over training seeds, the interquartile
//! mean (IQM), the probability of improvement and performance profiles, each
//! with a stratified bootstrap (runs resampled within each task, here each
//! cell, so every cell keeps its weight).
//!
//! Every resampling draws from a ChaCha8 generator seeded by the caller
//! ([`Bootstrap::seed`]), so a report's intervals are reproducible to the
//! bit; each statistic restarts the generator from that seed, so adding a
//! statistic to a report never changes the others.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// How intervals are resampled: `[statistics]` in an experiment
/// configuration.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Bootstrap {
    /// Bootstrap resamples per interval.
    pub resamples: usize,
    /// Seed of the resampling generator.
    pub seed: u64,
}

impl Default for Bootstrap {
    fn default() -> Self {
        Bootstrap {
            resamples: 10_000,
            seed: 0,
        }
    }
}

/// A point estimate with a 95% interval `[low, high]` (not necessarily
/// symmetric).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Interval {
    /// The statistic on the data as observed.
    pub estimate: f64,
    /// Lower end of the 95% interval.
    pub low: f64,
    /// Upper end of the 95% interval.
    pub high: f64,
}

impl Interval {
    /// Whether the interval lies wholly on one side of `value`.
    pub fn excludes(&self, value: f64) -> bool {
        self.low > value || self.high < value
    }

    /// The interval as `estimate [low, high]` with `digits` decimals.
    pub fn format(&self, digits: usize) -> String {
        format!(
            "{:.d$} [{:.d$}, {:.d$}]",
            self.estimate,
            self.low,
            self.high,
            d = digits
        )
    }
}

impl Bootstrap {
    fn rng(&self) -> ChaCha8Rng {
        ChaCha8Rng::seed_from_u64(self.seed)
    }

    /// The percentile interval of `statistic` over resamples of the tasks'
    /// runs: each task's runs are drawn with replacement, as many as it
    /// has, independently of the other tasks (a stratified bootstrap; with
    /// one task, the plain bootstrap).
    ///
    /// Tasks with no runs are left empty in every resample.
    pub fn stratified(
        &self,
        tasks: &[Vec<f64>],
        statistic: impl Fn(&[Vec<f64>]) -> f64,
    ) -> Interval {
        let estimate = statistic(tasks);
        let mut rng = self.rng();
        let mut resample: Vec<Vec<f64>> =
            tasks.iter().map(|t| Vec::with_capacity(t.len())).collect();
        let mut values = Vec::with_capacity(self.resamples);
        for _ in 0..self.resamples {
            for (task, drawn) in tasks.iter().zip(&mut resample) {
                drawn.clear();
                drawn.extend((0..task.len()).map(|_| task[rng.random_range(0..task.len())]));
            }
            values.push(statistic(&resample));
        }
        percentile_interval(estimate, values)
    }

    /// As [`stratified`](Self::stratified) for a statistic of two
    /// independent groups of tasks (two methods' runs on the same cells):
    /// each group's runs are resampled within each task.
    pub fn stratified_pair(
        &self,
        x: &[Vec<f64>],
        y: &[Vec<f64>],
        statistic: impl Fn(&[Vec<f64>], &[Vec<f64>]) -> f64,
    ) -> Interval {
        let estimate = statistic(x, y);
        let mut rng = self.rng();
        let empty = |tasks: &[Vec<f64>]| -> Vec<Vec<f64>> {
            tasks.iter().map(|t| Vec::with_capacity(t.len())).collect()
        };
        let (mut rx, mut ry) = (empty(x), empty(y));
        let mut values = Vec::with_capacity(self.resamples);
        for _ in 0..self.resamples {
            for (tasks, drawn) in [(x, &mut rx), (y, &mut ry)] {
                for (task, d) in tasks.iter().zip(drawn.iter_mut()) {
                    d.clear();
                    d.extend((0..task.len()).map(|_| task[rng.random_range(0..task.len())]));
                }
            }
            values.push(statistic(&rx, &ry));
        }
        percentile_interval(estimate, values)
    }

    /// The mean of `values` (one per training seed) with its percentile
    /// bootstrap interval.
    pub fn mean(&self, values: &[f64]) -> Interval {
        self.stratified(std::slice::from_ref(&values.to_vec()), |t| mean(&t[0]))
    }

    /// The difference of the means of two independent samples (`x − y`, one
    /// value per training seed each) with its bootstrap interval.
    pub fn mean_difference(&self, x: &[f64], y: &[f64]) -> Interval {
        self.stratified_pair(
            std::slice::from_ref(&x.to_vec()),
            std::slice::from_ref(&y.to_vec()),
            |a, b| mean(&a[0]) - mean(&b[0]),
        )
    }
}

/// The 2.5% and 97.5% percentiles of `values` around `estimate` (linear
/// interpolation between order statistics); a degenerate interval without
/// resamples.
fn percentile_interval(estimate: f64, mut values: Vec<f64>) -> Interval {
    if values.is_empty() {
        return Interval {
            estimate,
            low: estimate,
            high: estimate,
        };
    }
    values.sort_by(f64::total_cmp);
    Interval {
        estimate,
        low: quantile(&values, 0.025),
        high: quantile(&values, 0.975),
    }
}

/// The `q` quantile of sorted `values`, interpolating linearly.
fn quantile(sorted: &[f64], q: f64) -> f64 {
    let position = q * (sorted.len() - 1) as f64;
    let below = position.floor() as usize;
    let above = position.ceil() as usize;
    let weight = position - below as f64;
    sorted[below] * (1.0 - weight) + sorted[above] * weight
}

/// The arithmetic mean (zero for no values).
pub fn mean(values: &[f64]) -> f64 {
    if values.is_empty() {
        0.0
    } else {
        values.iter().sum::<f64>() / values.len() as f64
    }
}

/// The interquartile mean of every run of every task pooled: the mean of
/// the middle 50% of the values, with the values at the 25% and 75% cuts
/// weighted by the share of them inside (rliable's `IQM`, which is
/// `scipy.stats.trim_mean(x, 0.25)` for sizes divisible by 4).
pub fn iqm(tasks: &[Vec<f64>]) -> f64 {
    let mut all: Vec<f64> = tasks.iter().flatten().copied().collect();
    if all.is_empty() {
        return 0.0;
    }
    all.sort_by(f64::total_cmp);
    let n = all.len() as f64;
    let (from, to) = (0.25 * n, 0.75 * n);
    let mut sum = 0.0;
    for (i, v) in all.iter().enumerate() {
        // The share of the order statistic's unit interval [i, i + 1] inside [from, to].
        let inside = ((i + 1) as f64).min(to) - (i as f64).max(from);
        if inside > 0.0 {
            sum += inside * v;
        }
    }
    sum / (to - from)
}

/// The probability that a run of `x` has a *lower* value than a run of `y`
/// on a task drawn uniformly, ties counting half (rliable's probability of
/// improvement, with "lower is better" as for episode lengths): the mean
/// over tasks of the Mann–Whitney statistic of the task's runs. Tasks where
/// either side has no run are skipped.
pub fn probability_lower(x: &[Vec<f64>], y: &[Vec<f64>]) -> f64 {
    let mut total = 0.0;
    let mut tasks = 0;
    for (xs, ys) in x.iter().zip(y) {
        if xs.is_empty() || ys.is_empty() {
            continue;
        }
        let mut wins = 0.0;
        for a in xs {
            for b in ys {
                wins += if a < b {
                    1.0
                } else if a == b {
                    0.5
                } else {
                    0.0
                };
            }
        }
        total += wins / (xs.len() * ys.len()) as f64;
        tasks += 1;
    }
    if tasks == 0 {
        0.5
    } else {
        total / tasks as f64
    }
}

/// The share of all runs (every task weighted by its runs) whose score
/// exceeds `threshold`: one point of a performance profile.
pub fn share_above(tasks: &[Vec<f64>], threshold: f64) -> f64 {
    let runs: usize = tasks.iter().map(Vec::len).sum();
    if runs == 0 {
        return 0.0;
    }
    let above = tasks.iter().flatten().filter(|&&v| v > threshold).count();
    above as f64 / runs as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tasks(values: &[&[f64]]) -> Vec<Vec<f64>> {
        values.iter().map(|v| v.to_vec()).collect()
    }

    #[test]
    fn iqm_matches_trimmed_means() {
        // Eight values: the middle four are 3, 4, 5, 6.
        assert_eq!(
            iqm(&tasks(&[&[8.0, 1.0, 2.0, 7.0], &[3.0, 6.0, 4.0, 5.0]])),
            4.5
        );
        // Five values: cuts at 1.25 and 3.75 give 0.75·2 + 3 + 0.75·4 over 2.5.
        let five = iqm(&tasks(&[&[1.0, 2.0, 3.0, 4.0, 100.0]]));
        assert!((five - (0.75 * 2.0 + 3.0 + 0.75 * 4.0) / 2.5).abs() < 1e-12);
        // An outlier moves the mean but not the IQM.
        assert_eq!(iqm(&tasks(&[&[1.0, 2.0, 3.0, 1e9]])), 2.5);
    }

    #[test]
    fn probability_of_improvement_counts_pairs_per_task() {
        // Task 1: x always lower (1.0); task 2: one of four pairs lower, one tied (0.375).
        let x = tasks(&[&[1.0, 2.0], &[5.0, 3.0]]);
        let y = tasks(&[&[3.0, 4.0], &[3.0, 4.0]]);
        assert!((probability_lower(&x, &y) - (1.0 + 0.375) / 2.0).abs() < 1e-12);
        assert!((probability_lower(&y, &x) - (0.0 + 0.625) / 2.0).abs() < 1e-12);
    }

    #[test]
    fn profile_points_are_shares_of_runs() {
        let scores = tasks(&[&[0.1, 0.5, 0.9], &[0.95]]);
        assert_eq!(share_above(&scores, 0.0), 1.0);
        assert_eq!(share_above(&scores, 0.5), 0.5);
        assert_eq!(share_above(&scores, 0.95), 0.0);
    }

    #[test]
    fn bootstrap_intervals_are_reproducible_and_cover_the_mean() {
        let b = Bootstrap {
            resamples: 2000,
            seed: 3,
        };
        let values = [10.0, 11.0, 12.5, 9.5, 10.5];
        let i = b.mean(&values);
        assert_eq!(i, b.mean(&values));
        assert!((i.estimate - 10.7).abs() < 1e-12);
        // Percentile bootstrap of a mean lies within the sample's range and around its mean.
        assert!(
            i.low > 9.5 && i.low < 10.7 && i.high > 10.7 && i.high < 12.5,
            "{i:?}"
        );
        // Constant samples have no spread.
        assert_eq!(
            b.mean(&[4.0; 5]),
            Interval {
                estimate: 4.0,
                low: 4.0,
                high: 4.0
            }
        );
        // The seed drives the resampling: with many distinct values (so that the resampled
        // means are nearly continuous) two seeds give different interval ends.
        let many: Vec<f64> = (0..50).map(|k| f64::from(k * k % 37)).collect();
        assert_ne!(Bootstrap { seed: 4, ..b }.mean(&many), b.mean(&many));
    }

    #[test]
    fn a_bootstrap_interval_has_about_its_coverage() {
        // 400 samples of 10 normal-ish values (sums of uniforms) with known mean 0: a 95%
        // percentile interval should cover 0 in roughly 95% of them. The percentile bootstrap
        // under-covers at n = 10 (about 91–93% in the literature); 85%–99% is a wide but
        // failing-worthy tolerance for 400 trials (binomial sd ≈ 1.2%).
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let b = Bootstrap {
            resamples: 500,
            seed: 1,
        };
        let mut covered = 0;
        for _ in 0..400 {
            let sample: Vec<f64> = (0..10)
                .map(|_| (0..4).map(|_| rng.random::<f64>() - 0.5).sum())
                .collect();
            if !b.mean(&sample).excludes(0.0) {
                covered += 1;
            }
        }
        assert!((340..=396).contains(&covered), "covered {covered} of 400");
    }

    #[test]
    fn stratified_resampling_keeps_each_task() {
        // Two tasks with constant runs: every resample has the same IQM.
        let b = Bootstrap::default();
        let i = b.stratified(&tasks(&[&[1.0, 1.0], &[3.0, 3.0]]), iqm);
        assert_eq!((i.low, i.high), (2.0, 2.0));
        let p = b.stratified_pair(&tasks(&[&[1.0]]), &tasks(&[&[2.0]]), probability_lower);
        assert_eq!((p.estimate, p.low, p.high), (1.0, 1.0, 1.0));
    }
}
