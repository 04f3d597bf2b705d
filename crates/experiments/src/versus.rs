//! Two runs' methods compared cell by cell at the level of training seeds:
//! how a model layout or architecture in one run (`configs/one-model.toml`'s
//! one set-architecture model) measures against another run's (the default
//! grid's per-spider-count MAPPO), evaluated on the same episodes (the same
//! evaluation seed and episode count, which [`compare_runs`] checks).
//!
//! Per cell: each side's mean over its training seeds of the mean episode
//! length with a percentile-bootstrap interval over seeds, the difference
//! `a − b` with a two-sample bootstrap interval over seeds (the two sides'
//! seeds are different trainings, not pairs), the ratio `a / b`, and
//! Welch's test of the difference, corrected over the cells with
//! Holm–Bonferroni at a 5% family-wise error rate. A planner of the first
//! run may be shown beside them (one value per cell: its evaluation is
//! deterministic for the shared episodes).

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde::Deserialize;
use thiserror::Error;

use crate::bootstrap::{Bootstrap, Interval};
use crate::stats::{holm, welch_p};

/// Why two runs cannot be compared.
#[derive(Debug, Error)]
pub enum VersusError {
    /// `results.csv` could not be read.
    #[error("{}: {source}", path.display())]
    Csv {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: csv::Error,
    },
    /// A method has no rows in a run.
    #[error("{}: no rows of method `{method}`", path.display())]
    NoMethod {
        /// The file.
        path: PathBuf,
        /// The method asked for.
        method: String,
    },
    /// The runs did not evaluate on the same episodes.
    #[error(
        "the runs evaluated {what} (a: {a}, b: {b}): their episodes differ, so their cells do not compare"
    )]
    OtherEpisodes {
        /// What differs (`episodes`, `seed`, `rules`).
        what: &'static str,
        /// The first run's.
        a: String,
        /// The second run's.
        b: String,
    },
}

/// The columns of `results.csv` read here.
#[derive(Debug, Deserialize)]
struct Row {
    method: String,
    rules: String,
    spiders: usize,
    flies: usize,
    episodes: u64,
    seed: u64,
    mean_length: f64,
}

/// One run's rows of one method: per cell, one mean length per training seed.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MethodLengths {
    /// `(spiders, flies)` → the mean episode length of each run (training seed).
    pub cells: BTreeMap<(usize, usize), Vec<f64>>,
    /// Evaluation episodes per cell.
    pub episodes: u64,
    /// Evaluation seed.
    pub seed: u64,
    /// Rules name.
    pub rules: String,
}

/// Reads `method`'s rows of a run folder's `results.csv`.
pub fn read_lengths(run: &Path, method: &str) -> Result<MethodLengths, VersusError> {
    let path = run.join("results.csv");
    let csv_error = |source| VersusError::Csv {
        path: path.clone(),
        source,
    };
    let mut reader = csv::Reader::from_path(&path).map_err(csv_error)?;
    let mut lengths = MethodLengths::default();
    for row in reader.deserialize::<Row>() {
        let row = row.map_err(csv_error)?;
        if row.method != method {
            continue;
        }
        lengths.episodes = row.episodes;
        lengths.seed = row.seed;
        lengths.rules = row.rules;
        lengths
            .cells
            .entry((row.spiders, row.flies))
            .or_default()
            .push(row.mean_length);
    }
    if lengths.cells.is_empty() {
        return Err(VersusError::NoMethod {
            path,
            method: method.to_owned(),
        });
    }
    Ok(lengths)
}

/// One cell of a comparison.
#[derive(Clone, Debug, PartialEq)]
pub struct CellVersus {
    /// Spiders.
    pub spiders: usize,
    /// Flies.
    pub flies: usize,
    /// The first method's mean over seeds, interval over seeds.
    pub a: Interval,
    /// The second method's.
    pub b: Interval,
    /// `a − b`, two-sample bootstrap over seeds.
    pub difference: Interval,
    /// `a / b` of the means.
    pub ratio: f64,
    /// Welch's p-value of the difference (1 when a side has one seed).
    pub p: f64,
    /// Whether the difference is significant after Holm–Bonferroni over
    /// the compared cells at 5%.
    pub significant: bool,
    /// The planner's mean length on the cell, if one was asked for.
    pub planner: Option<f64>,
}

/// Compares method `a` of run `run_a` with method `b` of run `run_b` on
/// every cell both evaluated, with `planner` of `run_a` beside them.
pub fn compare_runs(
    (run_a, a): (&Path, &str),
    (run_b, b): (&Path, &str),
    planner: Option<&str>,
    bootstrap: &Bootstrap,
) -> Result<Vec<CellVersus>, VersusError> {
    let (x, y) = (read_lengths(run_a, a)?, read_lengths(run_b, b)?);
    let same = |what, p: String, q: String| {
        if p == q {
            Ok(())
        } else {
            Err(VersusError::OtherEpisodes { what, a: p, b: q })
        }
    };
    same("episodes", x.episodes.to_string(), y.episodes.to_string())?;
    same("seed", x.seed.to_string(), y.seed.to_string())?;
    same("rules", x.rules.clone(), y.rules.clone())?;
    let planner = planner.map(|p| read_lengths(run_a, p)).transpose()?;
    let mut cells: Vec<CellVersus> = x
        .cells
        .iter()
        .filter_map(|(&(spiders, flies), xs)| {
            let ys = y.cells.get(&(spiders, flies))?;
            let (a, b) = (bootstrap.mean(xs), bootstrap.mean(ys));
            Some(CellVersus {
                spiders,
                flies,
                a,
                b,
                difference: bootstrap.mean_difference(xs, ys),
                ratio: a.estimate / b.estimate,
                p: welch_p(xs, ys).unwrap_or(1.0),
                significant: false,
                planner: planner
                    .as_ref()
                    .and_then(|p| p.cells.get(&(spiders, flies)))
                    .map(|v| crate::bootstrap::mean(v)),
            })
        })
        .collect();
    let p: Vec<f64> = cells.iter().map(|c| c.p).collect();
    for (cell, rejected) in cells.iter_mut().zip(holm(&p, 0.05)) {
        cell.significant = rejected;
    }
    Ok(cells)
}

/// The comparison as a Markdown table with a summary line; `names` are the
/// two sides' and the planner's labels.
pub fn markdown(cells: &[CellVersus], names: [&str; 3]) -> String {
    let [a, b, planner] = names;
    let mut md = String::new();
    let with_planner = cells.iter().any(|c| c.planner.is_some());
    let _ = write!(
        md,
        "| cell | {a} | {b} | {a} − {b} [95% over seeds] | {a} / {b} | Holm 5% |"
    );
    if with_planner {
        let _ = write!(md, " {planner} | {a} − {planner} |");
    }
    md.push('\n');
    md.push_str("|---|---|---|---|---|---|");
    if with_planner {
        md.push_str("---|---|");
    }
    md.push('\n');
    for c in cells {
        let verdict = match (c.significant, c.difference.estimate < 0.0) {
            (false, _) => "–",
            (true, true) => "shorter",
            (true, false) => "longer",
        };
        let _ = write!(
            md,
            "| {}×{} | {} | {} | {} | {:.3} | {verdict} |",
            c.spiders,
            c.flies,
            c.a.format(2),
            c.b.format(2),
            c.difference.format(2),
            c.ratio
        );
        if let Some(p) = c.planner {
            let _ = write!(md, " {p:.2} | {:+.2} |", c.a.estimate - p);
        }
        md.push('\n');
    }
    let shorter = cells
        .iter()
        .filter(|c| c.significant && c.difference.estimate < 0.0)
        .count();
    let longer = cells
        .iter()
        .filter(|c| c.significant && c.difference.estimate > 0.0)
        .count();
    let over = cells.iter().filter(|c| c.ratio > 1.05).count();
    let _ = writeln!(
        md,
        "\n{a} is significantly shorter than {b} on {shorter} of {} cells and longer on \
         {longer} (Welch's test on seed means, Holm–Bonferroni over the cells at 5%); its \
         mean is more than 5% above {b}'s on {over}.",
        cells.len()
    );
    if with_planner {
        let beats = cells
            .iter()
            .filter(|c| c.planner.is_some_and(|p| c.a.high < p))
            .count();
        let _ = writeln!(
            md,
            "Its seed-level interval lies wholly below {planner}'s mean on {beats} of {} cells.",
            cells.len()
        );
    }
    md
}

#[cfg(test)]
mod tests {
    use super::*;

    const HEADER: &str = "method,rules,spiders,flies,episodes,seed,training_seed,mean_length,\
                          ci95_length,capture_rate,flies_captured,mean_reward,ci95_reward,\
                          planning_ms\n";

    /// A run folder whose `results.csv` holds `rows` of
    /// `(method, spiders, flies, seed, mean_length)`, evaluated with `episodes`.
    fn run(name: &str, episodes: u64, rows: &[(&str, usize, usize, Option<u64>, f64)]) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("pursuit-versus-{}-{name}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut text = HEADER.to_owned();
        for (method, n, m, seed, length) in rows {
            let seed = seed.map_or(String::new(), |s| s.to_string());
            text += &format!(
                "{method},paper,{n},{m},{episodes},2024,{seed},{length},0.1,1,1,0,0,0.1\n"
            );
        }
        std::fs::write(dir.join("results.csv"), text).unwrap();
        dir
    }

    #[test]
    fn cells_compare_over_seeds_and_are_corrected_for_their_number() {
        let a = run(
            "a",
            100,
            &[
                ("mappo", 1, 1, Some(1), 5.0),
                ("mappo", 1, 1, Some(2), 5.1),
                ("mappo", 1, 1, Some(3), 4.9),
                ("mappo", 2, 1, Some(1), 8.0),
                ("mappo", 2, 1, Some(2), 9.0),
                ("mappo", 2, 1, Some(3), 10.0),
                ("rollout", 1, 1, None, 6.0),
                ("rollout", 2, 1, None, 7.0),
            ],
        );
        let b = run(
            "b",
            100,
            &[
                ("mappo", 1, 1, Some(1), 10.0),
                ("mappo", 1, 1, Some(2), 10.1),
                ("mappo", 1, 1, Some(3), 9.9),
                ("mappo", 2, 1, Some(1), 9.0),
                ("mappo", 2, 1, Some(2), 8.0),
                ("mappo", 2, 1, Some(3), 10.0),
            ],
        );
        let cells = compare_runs(
            (&a, "mappo"),
            (&b, "mappo"),
            Some("rollout"),
            &Bootstrap::default(),
        )
        .unwrap();
        assert_eq!(cells.len(), 2);
        let (clear, even) = (&cells[0], &cells[1]);
        assert!((clear.difference.estimate + 5.0).abs() < 1e-9);
        assert!((clear.ratio - 0.5).abs() < 1e-9);
        assert!(clear.significant && clear.difference.high < 0.0);
        assert!((even.difference.estimate).abs() < 1e-9);
        assert!(!even.significant && !even.difference.excludes(0.0));
        assert_eq!(clear.planner, Some(6.0));
        let md = markdown(&cells, ["one", "two", "rollout"]);
        assert!(md.contains("| 1×1 | 5.00 ["), "{md}");
        assert!(
            md.contains("shorter than two on 1 of 2 cells and longer on 0"),
            "{md}"
        );
        assert!(md.contains("below rollout's mean on 1 of 2 cells"), "{md}");
        // Other episodes, or a method with no rows, are refused with a reason.
        let other = run("other", 200, &[("mappo", 1, 1, Some(1), 5.0)]);
        let err = compare_runs(
            (&a, "mappo"),
            (&other, "mappo"),
            None,
            &Bootstrap::default(),
        )
        .unwrap_err()
        .to_string();
        assert!(
            err.contains("episodes") && err.contains("100") && err.contains("200"),
            "{err}"
        );
        let err = compare_runs((&a, "dqn"), (&b, "mappo"), None, &Bootstrap::default())
            .unwrap_err()
            .to_string();
        assert!(err.contains("`dqn`"), "{err}");
        for dir in [a, b, other] {
            std::fs::remove_dir_all(dir).unwrap();
        }
    }
}
