//! Axis ranges and ticks, computed from data extents with no drawing involved.
//!
//! An [`Axis`] lives in *drawing space*: the values themselves on a linear axis, their base-10
//! logarithms on a logarithmic one. Drawing code only ever sees drawing space, so a logarithmic
//! axis needs no special coordinate type; [`Axis::place`] is the one conversion.

/// A finished axis: its range, where its ticks go and what they say.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Axis {
    /// The lower end, in drawing space.
    pub lo: f64,
    /// The upper end, in drawing space.
    pub hi: f64,
    /// Labelled tick positions, in drawing space, increasing.
    pub ticks: Vec<f64>,
    /// The text of each tick, in the same order.
    pub labels: Vec<String>,
    /// Unlabelled grid lines (the 2…9 multiples on a logarithmic axis).
    pub minor: Vec<f64>,
    /// Whether drawing space is `log10` of the values.
    pub log: bool,
}

/// How a linear axis is fitted around its data.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct LinearSpec {
    /// Room left on each side, as a fraction of the data's span.
    pub pad: f64,
    /// The most labelled ticks wanted.
    pub max_ticks: usize,
    /// All data are integers: ticks stay on integers and the ends keep a little room.
    pub integer: bool,
}

impl Axis {
    /// A linear axis around data spanning `lo..=hi`. Padding never crosses zero from data that
    /// stays on one side of it, so a count axis does not show negative ticks.
    pub fn linear(lo: f64, hi: f64, spec: LinearSpec) -> Self {
        let span = hi - lo;
        let mut pad = if span > 0.0 {
            spec.pad * span
        } else if lo != 0.0 {
            0.1 * lo.abs()
        } else {
            1.0
        };
        if spec.integer {
            pad = pad.max(0.3);
        }
        let mut a = lo - pad;
        let mut b = hi + pad;
        if lo >= 0.0 && a < 0.0 {
            a = 0.0;
        } else if hi <= 0.0 && b > 0.0 {
            b = 0.0;
        }
        let (ticks, labels) = linear_ticks(a, b, spec.max_ticks, spec.integer);
        Self {
            lo: a,
            hi: b,
            ticks,
            labels,
            minor: Vec::new(),
            log: false,
        }
    }

    /// A logarithmic axis around positive data spanning `lo..=hi`, padded by `pad` of its span
    /// in decades. Ticks are powers of ten, then 1-2-5 multiples on narrow ranges, then plain
    /// linear ticks on ranges too narrow for either.
    pub fn log(lo: f64, hi: f64, pad: f64, max_ticks: usize) -> Self {
        debug_assert!(lo > 0.0 && hi >= lo, "log axis needs 0 < lo <= hi");
        let (mut l0, mut l1) = (lo.log10(), hi.log10());
        if l1 - l0 < 1e-9 {
            l0 -= 0.3;
            l1 += 0.3;
        }
        let p = pad * (l1 - l0);
        let (a, b) = (l0 - p, l1 + p);
        let (ticks, labels, minor) = log_ticks(a, b, max_ticks.max(2));
        Self {
            lo: a,
            hi: b,
            ticks,
            labels,
            minor,
            log: true,
        }
    }

    /// Where `value` goes in drawing space. On a logarithmic axis a value that is not positive
    /// goes to the bottom of the axis.
    pub fn place(&self, value: f64) -> f64 {
        if !self.log {
            value
        } else if value > 0.0 {
            value.log10().max(self.lo)
        } else {
            self.lo
        }
    }

    /// The label of the tick at drawing-space position `at` (empty between ticks).
    pub fn label(&self, at: f64) -> String {
        let tolerance = 1e-9 * (self.hi - self.lo).abs().max(1e-300);
        self.ticks
            .iter()
            .position(|t| (t - at).abs() <= tolerance)
            .map(|i| self.labels[i].clone())
            .unwrap_or_default()
    }
}

/// Ticks at multiples of a 1-2-5 step inside `a..=b`, with labels that show just enough digits.
fn linear_ticks(a: f64, b: f64, max_ticks: usize, integer: bool) -> (Vec<f64>, Vec<String>) {
    let step = nice_step(b - a, max_ticks.max(1), integer);
    let first = (a / step - 1e-9).ceil() as i64;
    let last = (b / step + 1e-9).floor() as i64;
    let ticks: Vec<f64> = (first..=last).map(|k| k as f64 * step).collect();
    let largest = ticks.iter().fold(0.0_f64, |m, t| m.max(t.abs()));
    let labels = ticks
        .iter()
        .map(|&t| format_linear(t, step, largest))
        .collect();
    (ticks, labels)
}

/// The smallest of 1, 2, 5 times a power of ten that splits `span` into at most `intervals`.
fn nice_step(span: f64, intervals: usize, integer: bool) -> f64 {
    let raw = span / intervals as f64;
    let magnitude = 10_f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * magnitude)
        .find(|s| *s >= raw * (1.0 - 1e-9))
        .unwrap_or(10.0 * magnitude);
    if integer { step.max(1.0).round() } else { step }
}

/// `value` with as many decimals as `step` needs; in `ae±b` form when the axis reaches
/// `1e5` or stays below `1e-3`.
fn format_linear(value: f64, step: f64, largest: f64) -> String {
    if value.abs() < step * 1e-6 {
        return "0".to_owned();
    }
    if largest > 0.0 && !(1e-3..1e5).contains(&largest) {
        let exponent = largest.log10().floor() as i32;
        let scale = 10_f64.powi(exponent);
        let decimals = decimals_for(step / scale);
        return format!("{:.*}e{exponent}", decimals, value / scale);
    }
    format!("{:.*}", decimals_for(step), value)
}

/// How many decimals show a multiple of `step` exactly (steps are 1-2-5 multiples of powers
/// of ten, so this is minus the step's exponent).
fn decimals_for(step: f64) -> usize {
    if step >= 1.0 - 1e-9 {
        0
    } else {
        (-step.log10() - 1e-9).ceil() as usize
    }
}

/// Ticks, labels and minor grid lines of a logarithmic axis over `a..=b` (in decades).
fn log_ticks(a: f64, b: f64, max_ticks: usize) -> (Vec<f64>, Vec<String>, Vec<f64>) {
    let inside = |l: f64| l >= a - 1e-9 && l <= b + 1e-9;
    let candidates = |mantissas: &[u32]| -> Vec<(u32, i32)> {
        let (k0, k1) = (a.floor() as i32, b.ceil() as i32);
        (k0..=k1)
            .flat_map(|k| mantissas.iter().map(move |&m| (m, k)))
            .filter(|&(m, k)| inside(log_position(m, k)))
            .collect()
    };
    let decades = candidates(&[1]);
    let one_two_five = candidates(&[1, 2, 5]);
    let all_nine: Vec<(u32, i32)> = candidates(&[1, 2, 3, 4, 5, 6, 7, 8, 9]);

    let major: Vec<(u32, i32)> = if one_two_five.len() >= 3 && one_two_five.len() <= max_ticks {
        one_two_five
    } else if decades.len() >= 2 {
        let stride = decades.len().div_ceil(max_ticks);
        decades.into_iter().step_by(stride).collect()
    } else {
        // Too narrow for 1-2-5 ticks: plain linear ticks in value space.
        let (ticks, labels) = linear_ticks(10_f64.powf(a), 10_f64.powf(b), max_ticks, false);
        let (ticks, labels) = ticks
            .into_iter()
            .zip(labels)
            .filter(|(t, _)| *t > 0.0)
            .map(|(t, l)| (t.log10(), l))
            .unzip();
        return (ticks, labels, Vec::new());
    };
    // Over more than three decades the 2…9 lines would crowd into grey stripes.
    let minor = if b - a <= 3.0 {
        all_nine
            .into_iter()
            .filter(|c| !major.contains(c))
            .map(|(m, k)| log_position(m, k))
            .collect()
    } else {
        Vec::new()
    };
    let ticks = major.iter().map(|&(m, k)| log_position(m, k)).collect();
    let labels = major.iter().map(|&(m, k)| format_power(m, k)).collect();
    (ticks, labels, minor)
}

/// `log10(m · 10^k)`.
fn log_position(m: u32, k: i32) -> f64 {
    f64::from(m).log10() + f64::from(k)
}

/// `m · 10^k` written out, or as `me±k` far from 1.
fn format_power(m: u32, k: i32) -> String {
    if !(-3..5).contains(&k) {
        format!("{m}e{k}")
    } else if k >= 0 {
        format!("{}", u64::from(m) * 10_u64.pow(k as u32))
    } else {
        let digits = (-k) as usize;
        format!("0.{}{m}", "0".repeat(digits - 1))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const X: LinearSpec = LinearSpec {
        pad: 0.04,
        max_ticks: 10,
        integer: true,
    };
    const Y: LinearSpec = LinearSpec {
        pad: 0.05,
        max_ticks: 6,
        integer: false,
    };

    fn check_linear(lo: f64, hi: f64, spec: LinearSpec, labels: &[&str]) {
        let axis = Axis::linear(lo, hi, spec);
        assert_eq!(axis.labels, labels, "ticks {:?}", axis.ticks);
        assert!(
            axis.lo <= lo && axis.hi >= hi,
            "{axis:?} must hold {lo}..{hi}"
        );
        assert!(axis.ticks.iter().all(|t| (axis.lo..=axis.hi).contains(t)));
    }

    #[test]
    fn linear_ticks_read_well() {
        check_linear(
            1.0,
            10.0,
            X,
            &["1", "2", "3", "4", "5", "6", "7", "8", "9", "10"],
        );
        check_linear(
            1.0,
            40.0,
            X,
            &["0", "5", "10", "15", "20", "25", "30", "35", "40"],
        );
        check_linear(3.0, 3.0, X, &["3"]);
        check_linear(0.0, 1.0, X, &["0", "1"]);
        check_linear(20.0, 400.0, Y, &["100", "200", "300", "400"]);
        check_linear(0.12, 0.31, Y, &["0.15", "0.20", "0.25", "0.30"]);
        check_linear(-2.0, 2.0, Y, &["-2", "-1", "0", "1", "2"]);
        check_linear(0.0, 0.0, Y, &["0", "0.2", "0.4", "0.6", "0.8", "1.0"]);
        check_linear(1e5, 4e5, Y, &["1e5", "2e5", "3e5", "4e5"]);
        check_linear(1.2e5, 1.9e5, Y, &["1.2e5", "1.4e5", "1.6e5", "1.8e5"]);
    }

    #[test]
    fn linear_padding_does_not_cross_zero() {
        let axis = Axis::linear(0.1, 10.0, Y);
        assert_eq!(axis.lo, 0.0);
        let axis = Axis::linear(-10.0, -0.1, Y);
        assert_eq!(axis.hi, 0.0);
    }

    fn check_log(lo: f64, hi: f64, labels: &[&str]) {
        let axis = Axis::log(lo, hi, 0.05, 7);
        assert_eq!(axis.labels, labels, "ticks {:?}", axis.ticks);
        assert!(axis.lo <= lo.log10() && axis.hi >= hi.log10());
    }

    #[test]
    fn log_ticks_read_well() {
        check_log(1e-3, 10.0, &["0.001", "0.01", "0.1", "1", "10"]);
        check_log(
            1e-6,
            1e6,
            &["1e-6", "1e-4", "0.01", "1", "100", "10000", "1e6"],
        );
        check_log(
            1e-9,
            1e9,
            &["1e-9", "1e-6", "0.001", "1", "1000", "1e6", "1e9"],
        );
        check_log(3.0, 400.0, &["5", "10", "20", "50", "100", "200", "500"]);
        check_log(20.0, 40.0, &["20", "25", "30", "35", "40"]);
        check_log(5.0, 5.0, &["4", "6", "8", "10"]);
    }

    #[test]
    fn log_axis_sends_non_positive_values_to_the_bottom() {
        let axis = Axis::log(1.0, 100.0, 0.05, 7);
        assert_eq!(axis.place(0.0), axis.lo);
        assert_eq!(axis.place(-3.0), axis.lo);
        assert_eq!(axis.place(10.0), 1.0);
        assert_eq!(axis.label(axis.place(10.0)), "10");
        assert!(!axis.minor.is_empty());
    }
}
