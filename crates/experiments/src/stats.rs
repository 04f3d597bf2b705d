//! Means with normal-approximation 95% confidence intervals.

use serde::{Deserialize, Serialize};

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

#[cfg(test)]
mod tests {
    use super::*;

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
