//! Means with normal-approximation 95% confidence intervals, the p-values
//! of the tests the report uses (paired z-tests over episodes, t-tests over
//! training seeds) and the Holm–Bonferroni correction for counting cells.

use serde::{Deserialize, Serialize};
use statrs::distribution::{ContinuousCDF, Normal, StudentsT};

/// The two-sided 95% quantile of the standard normal distribution.
pub const Z95: f64 = 1.959_963_984_540_054;

/// A sample mean and the half-width of its 95% confidence interval
/// (`1.96 · s / √n` with the sample standard deviation `s`; zero for fewer
/// than two values).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Estimate {
    /// Sample mean (zero for an empty sample).
    pub mean: f64,
    /// Half-width of the 95% confidence interval.
    pub ci95: f64,
}

impl Estimate {
    /// The estimate of `values`' mean.
    pub fn of(values: &[f64]) -> Estimate {
        let n = values.len();
        if n == 0 {
            return Estimate {
                mean: 0.0,
                ci95: 0.0,
            };
        }
        let mean = values.iter().sum::<f64>() / n as f64;
        if n < 2 {
            return Estimate { mean, ci95: 0.0 };
        }
        let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
        Estimate {
            mean,
            ci95: Z95 * (var / n as f64).sqrt(),
        }
    }

    /// The estimate of the mean paired difference `a[k] − b[k]`.
    ///
    /// # Panics
    /// If the samples differ in length: a paired comparison needs one value
    /// of each per episode.
    pub fn paired(a: &[f64], b: &[f64]) -> Estimate {
        assert_eq!(a.len(), b.len(), "paired samples must have equal lengths");
        let diffs: Vec<f64> = a.iter().zip(b).map(|(x, y)| x - y).collect();
        Estimate::of(&diffs)
    }

    /// Whether the interval excludes zero.
    pub fn excludes_zero(&self) -> bool {
        self.mean.abs() > self.ci95
    }
}

/// The two-sided p-value of a standard-normal statistic `z`.
pub fn normal_p(z: f64) -> f64 {
    let normal = Normal::standard();
    2.0 * (1.0 - normal.cdf(z.abs()))
}

/// The two-sided p-value of a Student-t statistic with `df` degrees of freedom.
fn t_p(t: f64, df: f64) -> f64 {
    match StudentsT::new(0.0, 1.0, df) {
        Ok(dist) => 2.0 * (1.0 - dist.cdf(t.abs())),
        // Only an invalid `df` fails, and callers ensure `df > 0`.
        Err(_) => 1.0,
    }
}

/// The p-value of a statistic whose spread is zero: 0 when the mean
/// differs from zero (every value says the same), 1 when it does not.
fn degenerate_p(mean: f64) -> f64 {
    if mean == 0.0 { 1.0 } else { 0.0 }
}

fn mean_var(values: &[f64]) -> (f64, f64) {
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, var)
}

/// The two-sided p-value of a one-sample t-test of `values`' mean against
/// zero; `None` for fewer than two values.
pub fn one_sample_p(values: &[f64]) -> Option<f64> {
    if values.len() < 2 {
        return None;
    }
    let (mean, var) = mean_var(values);
    if var == 0.0 {
        return Some(degenerate_p(mean));
    }
    let t = mean / (var / values.len() as f64).sqrt();
    Some(t_p(t, (values.len() - 1) as f64))
}

/// The two-sided p-value of Welch's t-test of `mean(x) − mean(y)` (two
/// independent samples, variances not assumed equal, Welch–Satterthwaite
/// degrees of freedom); `None` unless both have two values or more.
pub fn welch_p(x: &[f64], y: &[f64]) -> Option<f64> {
    if x.len() < 2 || y.len() < 2 {
        return None;
    }
    let ((mx, vx), (my, vy)) = (mean_var(x), mean_var(y));
    let (sx, sy) = (vx / x.len() as f64, vy / y.len() as f64);
    let se2 = sx + sy;
    if se2 == 0.0 {
        return Some(degenerate_p(mx - my));
    }
    let df = se2.powi(2) / (sx.powi(2) / (x.len() - 1) as f64 + sy.powi(2) / (y.len() - 1) as f64);
    Some(t_p((mx - my) / se2.sqrt(), df))
}

/// Holm–Bonferroni at family-wise error rate `alpha`: which of the
/// hypotheses with p-values `p` are rejected. The smallest p-value is
/// compared with `alpha / m`, the next with `alpha / (m − 1)`, and so on,
/// until one is not below its bound; it and every larger one are kept.
pub fn holm(p: &[f64], alpha: f64) -> Vec<bool> {
    let m = p.len();
    let mut order: Vec<usize> = (0..m).collect();
    order.sort_by(|&a, &b| p[a].total_cmp(&p[b]).then(a.cmp(&b)));
    let mut rejected = vec![false; m];
    for (rank, &i) in order.iter().enumerate() {
        if p[i] < alpha / (m - rank) as f64 {
            rejected[i] = true;
        } else {
            break;
        }
    }
    rejected
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn p_values_match_tables() {
        // z = 1.96 is the 5% two-sided point; t = 2.776 with 4 df is too.
        assert!((normal_p(Z95) - 0.05).abs() < 1e-9);
        assert!((t_p(2.776_445, 4.0) - 0.05).abs() < 1e-5);
        // [1, 3]: mean 2, standard error 1, t = 2 with 1 df (Cauchy): p = 1 − 2·atan(2)/π.
        let p = one_sample_p(&[1.0, 3.0]).unwrap();
        let cauchy = 1.0 - 2.0 * 2.0_f64.atan() / std::f64::consts::PI;
        assert!((p - cauchy).abs() < 1e-9, "{p} against {cauchy}");
        assert_eq!(one_sample_p(&[3.0]), None);
        assert_eq!(one_sample_p(&[3.0, 3.0]), Some(0.0));
        assert_eq!(one_sample_p(&[0.0, 0.0]), Some(1.0));
        // Welch with equal sizes and variances is Student's t with 2n − 2 df.
        let p = welch_p(&[1.0, 2.0, 3.0], &[4.0, 5.0, 6.0]).unwrap();
        // t = −3/√(2/3) = −3.674, 4 df: p ≈ 0.0213.
        assert!((p - 0.0213).abs() < 2e-4, "{p}");
    }

    #[test]
    fn holm_steps_down() {
        // m = 4: 0.01 < 0.0125 and 0.015 < 0.0167 are rejected; 0.03 > 0.025 stops the rest.
        assert_eq!(
            holm(&[0.03, 0.01, 0.04, 0.015], 0.05),
            [false, true, false, true]
        );
        // Bonferroni (p < 0.025) would reject only the first; Holm also the second.
        assert_eq!(holm(&[0.02, 0.04], 0.05), [true, true]);
        assert_eq!(holm(&[0.2, 0.01], 0.05), [false, true]);
        assert!(holm(&[], 0.05).is_empty());
    }

    #[test]
    fn known_values() {
        let e = Estimate::of(&[1.0, 2.0, 3.0, 4.0]);
        assert_eq!(e.mean, 2.5);
        // s² = 5/3, s/√n = √(5/12).
        assert!((e.ci95 - Z95 * (5.0_f64 / 12.0).sqrt()).abs() < 1e-12);
        assert_eq!(Estimate::of(&[]).mean, 0.0);
        assert_eq!(Estimate::of(&[7.0]).ci95, 0.0);
    }

    #[test]
    fn paired_differences() {
        let e = Estimate::paired(&[3.0, 5.0, 7.0], &[1.0, 3.0, 5.0]);
        assert_eq!(
            e,
            Estimate {
                mean: 2.0,
                ci95: 0.0
            }
        );
        assert!(e.excludes_zero());
        assert!(!Estimate::paired(&[1.0, 3.0], &[2.0, 2.0]).excludes_zero());
    }
}
