//! Writes representative figures for looking at: mean episode length against flies (linear
//! scale), planning time against flies (log scale) and a figure with markers.
//!
//! `cargo run -p pursuit-plot --example demo [STEM]` writes `STEM.svg`/`STEM.png`,
//! `STEM-log.*` and `STEM-markers.*`; STEM defaults to `pursuit-plot-demo` in the system's
//! temporary folder. The numbers are made up by formula; they only look like results.

use std::path::PathBuf;

use pursuit_plot::{Figure, Marker, Panel, PlotError, Point, Series, write_both};

const METHODS: [&str; 4] = ["random", "closest", "hungarian-greedy", "rollout"];

/// A deterministic wobble in `-1..1`, so the made-up curves are not perfectly smooth.
fn wobble(a: usize, b: usize, c: usize) -> f64 {
    ((a * 7 + b * 13 + c * 29) as f64 * 1.7).sin()
}

/// Mean episode length of `method` with `spiders` spiders and `flies` flies.
fn episode_length(method: usize, spiders: usize, flies: usize) -> Point {
    let skill = [1.0, 0.55, 0.45, 0.38][method];
    let f = flies as f64;
    let mean = (20.0 + 40.0 * f.powf(0.9) * skill) / (spiders as f64).powf(0.7);
    let mean = mean * (1.0 + 0.03 * wobble(method, spiders, flies));
    let ci = mean * (0.05 + 0.02 * wobble(flies, method, spiders)) * (1.5 - 0.1 * f.min(5.0));
    Point::new(f, mean, ci)
}

/// Planning time per step in milliseconds, spanning several orders of magnitude.
fn planning_ms(method: usize, spiders: usize, flies: usize) -> Point {
    let (f, s) = (flies as f64, spiders as f64);
    let mean = match method {
        0 => 0.0008 * s,
        1 => 0.004 * s * f,
        2 => 0.02 * (s * f).powf(1.6),
        _ => 3.0 * s * f.powf(1.5),
    } * (1.0 + 0.1 * wobble(method, spiders, flies));
    // The cheapest method's interval reaches below zero: drawn at the bottom of the axis.
    let ci = if method == 0 { mean * 1.2 } else { mean * 0.25 };
    Point::new(f, mean, ci)
}

fn figure(title: &str, y_label: &str, point: fn(usize, usize, usize) -> Point) -> Figure {
    let panels = (1..=4)
        .map(|spiders| {
            let series = METHODS
                .iter()
                .enumerate()
                .map(|(m, label)| {
                    let points = (1..=10).map(|flies| point(m, spiders, flies)).collect();
                    Series::new(*label, points)
                })
                .collect();
            let noun = if spiders == 1 { "spider" } else { "spiders" };
            Panel::new(format!("{spiders} {noun}"), series)
        })
        .collect();
    Figure {
        title: title.into(),
        x_label: "flies".into(),
        y_label: y_label.into(),
        panels,
        columns: 2,
        ..Figure::default()
    }
}

fn main() -> Result<(), PlotError> {
    let stem = std::env::args()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| std::env::temp_dir().join("pursuit-plot-demo"));
    let with = |suffix: &str| PathBuf::from(format!("{}{suffix}", stem.display()));

    let lengths = figure(
        "Mean episode length (95% CI)",
        "episode length (steps)",
        episode_length,
    );
    write_both(&lengths, &stem)?;

    let times = Figure {
        log_y: true,
        ..figure("Planning time per step (95% CI)", "time (ms)", planning_ms)
    };
    write_both(&times, &with("-log"))?;

    let mut marked = lengths.clone();
    marked.title = "Shared y axis, with markers".into();
    marked.share_y = true;
    marked.columns = 4;
    marked.panel_size = (360, 300);
    for panel in &mut marked.panels {
        let best = &panel.series[3].points[4];
        panel.markers.push(Marker::new("optimum", best.x, best.y));
        panel.markers.push(Marker::new("bound", 8.0, best.y * 0.5));
    }
    write_both(&marked, &with("-markers"))?;

    for s in ["", "-log", "-markers"] {
        println!("wrote {0}.svg and {0}.png", with(s).display());
    }
    Ok(())
}
