//! The paper's Fig. 2 from a run: mean episode length and planning time
//! against the number of flies, a panel per spider count, a line per method
//! with its 95% confidence band; and, when the run has at least two of the
//! paper's own methods (MAPPO, DQN, Rollout), the figure as the paper draws
//! it, with only those, on a scale the heuristics do not stretch.

use std::path::Path;

use pursuit_plot::{Figure, Marker, Panel, Point, Series, write_both};

use crate::config::Experiment;
use crate::eval::CellResult;
use crate::output::OutputError;
use crate::runner::RunResults;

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
    point: fn(&CellResult) -> Point,
}

/// The methods of the paper's Fig. 2.
pub const PAPER_METHODS: [&str; 3] = ["mappo", "dqn", "rollout"];

const FIG2: [Spec; 3] = [
    Spec {
        stem: "fig2_length",
        png: "fig2_length.png",
        title: "Mean episode length (95% CI)",
        y_label: "episode length (steps)",
        log_y: false,
        optimum: true,
        only: None,
        point: |r| Point::new(r.flies as f64, r.mean_length, r.ci95_length),
    },
    Spec {
        stem: "fig2_paper",
        png: "fig2_paper.png",
        title: "Mean episode length of the paper's methods (95% CI)",
        y_label: "episode length (steps)",
        log_y: false,
        optimum: true,
        only: Some(&PAPER_METHODS),
        point: |r| Point::new(r.flies as f64, r.mean_length, r.ci95_length),
    },
    Spec {
        stem: "fig2_planning",
        png: "fig2_planning.png",
        title: "Planning time per step",
        y_label: "planning time (ms, log scale)",
        log_y: true,
        optimum: false,
        only: None,
        point: |r| Point::new(r.flies as f64, r.planning_ms, 0.0),
    },
];

/// Draws Fig. 2 into `dir`; returns `(title, file)` of each PNG for the report
/// (`fig2_paper` only when the run has at least two of [`PAPER_METHODS`]).
pub fn write_fig2(
    dir: &Path,
    experiment: &Experiment,
    results: &RunResults,
) -> Result<Vec<(&'static str, &'static str)>, OutputError> {
    let mut written = Vec::new();
    for spec in &FIG2 {
        let drawn = methods(spec, results);
        if spec.only.is_some() && drawn.len() < 2 {
            continue;
        }
        let figure = fig2(spec, &drawn, experiment, results);
        let stem = dir.join(spec.stem);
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

fn fig2(spec: &Spec, methods: &[&String], experiment: &Experiment, results: &RunResults) -> Figure {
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
                        .filter_map(|&m| results.find(method, n, m))
                        .map(|c| (spec.point)(&c.result))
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
