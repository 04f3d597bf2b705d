//! The paper's Fig. 2 from a run: mean episode length and planning time
//! against the number of flies, a panel per spider count, a line per method
//! with its 95% confidence band; and, when the run has at least two of the
//! paper's own methods (MAPPO, DQN, Rollout), the figure as the paper draws
//! it, with only those, on a scale the heuristics do not stretch.

use std::path::Path;

use pursuit_plot::{Figure, Marker, Panel, Point, Series, write_both};

use crate::config::Experiment;
use crate::output::OutputError;
use crate::report::interval_of;
use crate::runner::RunResults;
use crate::seeds::{Aggregates, SeedSummary, summary_of};

/// One figure of the pair: what to plot and where.
struct Spec {
    stem: &'static str,
    png: &'static str,
    title: &'static str,
    y_label: &'static str,
    log_y: bool,
    /// Whether the exact optima are drawn as markers.
    optimum: bool,
    /// The methods drawn, when not every method of the run.
    only: Option<&'static [&'static str]>,
    point: fn(&SeedSummary) -> Point,
}

/// The methods of the paper's Fig. 2.
pub const PAPER_METHODS: [&str; 3] = ["mappo", "dqn", "rollout"];

const FIG2: [Spec; 3] = [
    Spec {
        stem: "fig2_length",
        png: "fig2_length.png",
        title: "Mean episode length (95% interval: over training seeds for learned methods)",
        y_label: "episode length (steps)",
        log_y: false,
        optimum: true,
        only: None,
        point: length_point,
    },
    Spec {
        stem: "fig2_paper",
        png: "fig2_paper.png",
        title: "Mean episode length of the paper's methods (95% interval over training seeds)",
        y_label: "episode length (steps)",
        log_y: false,
        optimum: true,
        only: Some(&PAPER_METHODS),
        point: length_point,
    },
    Spec {
        stem: "fig2_planning",
        png: "fig2_planning.png",
        title: "Planning time per step",
        y_label: "planning time (ms, log scale)",
        log_y: true,
        optimum: false,
        only: None,
        point: |s| Point::new(s.flies as f64, s.planning_ms, 0.0),
    },
];

/// A mean episode length with its interval: over seeds for several runs,
/// over episodes for one.
fn length_point(s: &SeedSummary) -> Point {
    let (low, high) = interval_of(&s.length);
    Point::between(s.flies as f64, s.length.mean.estimate, low, high)
}

/// Draws Fig. 2 into `dir`; returns `(title, file)` of each PNG for the report
/// (`fig2_paper` only when the run has at least two of [`PAPER_METHODS`]).
pub fn write_fig2(
    dir: &Path,
    experiment: &Experiment,
    results: &RunResults,
    summaries: &[SeedSummary],
) -> Result<Vec<(&'static str, &'static str)>, OutputError> {
    let mut written = Vec::new();
    for spec in &FIG2 {
        let drawn = methods(spec, results);
        if spec.only.is_some() && drawn.len() < 2 {
            continue;
        }
        let figure = fig2(spec, &drawn, experiment, results, summaries);
        let stem = dir.join(spec.stem);
        pursuit_fault::point("figure");
        write_both(&figure, &stem).map_err(|e| OutputError::Figure {
            path: stem.clone(),
            why: e.to_string(),
        })?;
        written.push((spec.title, spec.png));
    }
    Ok(written)
}

/// The run's methods that `spec` draws, in the run's order.
fn methods<'r>(spec: &Spec, results: &'r RunResults) -> Vec<&'r String> {
    results
        .methods
        .iter()
        .filter(|m| spec.only.is_none_or(|only| only.contains(&m.as_str())))
        .collect()
}

fn fig2(
    spec: &Spec,
    methods: &[&String],
    experiment: &Experiment,
    results: &RunResults,
    summaries: &[SeedSummary],
) -> Figure {
    let config = &experiment.config;
    let panels = config
        .spiders
        .iter()
        .map(|&n| {
            let series = methods
                .iter()
                .map(|&method| {
                    let points = config
                        .flies
                        .iter()
                        .filter_map(|&m| summary_of(summaries, method, n, m))
                        .map(spec.point)
                        .collect();
                    Series::new(method.clone(), points)
                })
                .collect();
            let title = if n == 1 {
                "1 spider".into()
            } else {
                format!("{n} spiders")
            };
            let mut panel = Panel::new(title, series);
            if spec.optimum {
                panel.markers = results
                    .optima
                    .iter()
                    .filter(|o| o.spiders == n)
                    .map(|o| Marker::new("optimum (exact)", o.flies as f64, o.mean_length))
                    .collect();
            }
            panel
        })
        .collect();
    Figure {
        title: format!("{} — {}", spec.title, config.name),
        x_label: "flies".into(),
        y_label: spec.y_label.into(),
        panels,
        columns: config.spiders.len().min(2),
        log_y: spec.log_y,
        ..Figure::default()
    }
}

/// The performance profile of every method: the share of runs whose
/// normalised score exceeds each threshold, with its stratified-bootstrap
/// band, written as `profile.{svg,png}`; returns the PNG's `(title, file)`.
pub fn write_profile(
    dir: &Path,
    experiment: &Experiment,
    aggregates: &Aggregates,
) -> Result<(&'static str, &'static str), OutputError> {
    const TITLE: &str = "Performance profile (95% stratified-bootstrap band)";
    let series = aggregates
        .profiles
        .iter()
        .map(|(method, points)| {
            let points = points
                .iter()
                .map(|(t, share)| Point::between(*t, share.estimate, share.low, share.high))
                .collect();
            Series::new(method.clone(), points)
        })
        .collect();
    let figure = Figure {
        title: format!("{TITLE} — {}", experiment.config.name),
        x_label: "normalised score τ (0: random, 1: best known)".into(),
        y_label: "share of runs with score > τ".into(),
        panels: vec![Panel::new("every cell and training seed", series)],
        columns: 1,
        log_y: false,
        share_y: true,
        panel_size: (720, 420),
    };
    let stem = dir.join("profile");
    pursuit_fault::point("figure");
    write_both(&figure, &stem).map_err(|e| OutputError::Figure {
        path: stem.clone(),
        why: e.to_string(),
    })?;
    Ok((TITLE, "profile.png"))
}
