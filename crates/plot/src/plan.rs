//! Checking a [`Figure`] and deciding everything about its layout before anything is drawn.
//!
//! A [`Plan`] holds every size, range, tick, colour and legend row, so that drawing is a plain
//! walk over it and the SVG and PNG of a figure cannot differ in anything but the backend.

use crate::font::text_width;
use crate::scale::{Axis, LinearSpec};
use crate::style::{
    AXIS_LABEL_SIZE, ENTRY_GAP, FIGURE_MARGIN, LEGEND_ROW_HEIGHT, LEGEND_SIZE, PANEL_MARGIN,
    PANEL_TITLE_SIZE, SWATCH_GAP, SWATCH_WIDTH, TICK_SIZE, TITLE_SIZE,
};
use crate::{Figure, Panel, PlotError};

/// The smallest panel that still fits axes, ticks and labels.
const MIN_PANEL: (u32, u32) = (160, 120);
/// The largest figure side: plotters draws in `i32` pixels, and no one wants a bigger file.
const MAX_SIDE: u64 = 32_768;
/// The least room per labelled tick: vertically a label's height and a gap; horizontally the
/// most that is tried before the labels' measured widths decide.
const PIXELS_PER_Y_TICK: u32 = 32;
const PIXELS_PER_X_TICK: u32 = 24;
/// Space kept between two x tick labels.
const X_TICK_GAP: u32 = 14;

/// Everything drawing needs to know, decided up front.
#[derive(Debug, Clone)]
pub(crate) struct Plan<'f> {
    /// The figure being drawn.
    pub figure: &'f Figure,
    /// Width and height of the whole figure in pixels.
    pub size: (u32, u32),
    /// Rows of the panel grid.
    pub rows: usize,
    /// Height of the band holding the figure title (0 without one).
    pub title_height: u32,
    /// Legend rows, each centred; the legend sits between title and panels.
    pub legend: Vec<Vec<LegendEntry>>,
    /// Height of the legend band.
    pub legend_height: u32,
    /// The horizontal axis, shared by every panel.
    pub x: Axis,
    /// Each panel's vertical axis, in panel order.
    pub y: Vec<Axis>,
    /// Width left of each chart for tick labels and the y label.
    pub y_label_area: u32,
    /// Height below each chart for tick labels and the x label.
    pub x_label_area: u32,
    /// Series labels in order of first appearance: a label's index is its colour.
    pub series_labels: Vec<String>,
    /// Marker labels in order of first appearance: a label's index is its symbol.
    pub marker_labels: Vec<String>,
}

/// One named sample in the legend.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct LegendEntry {
    /// The text.
    pub label: String,
    /// What the swatch shows.
    pub kind: EntryKind,
    /// Swatch and text together, in pixels.
    pub width: u32,
}

/// The sample drawn before a legend entry's text.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum EntryKind {
    /// A series' line and band in colour `n`.
    Series(usize),
    /// Marker symbol `n`.
    Marker(usize),
}

impl<'f> Plan<'f> {
    /// Checks `figure` and lays it out.
    pub fn new(figure: &'f Figure) -> Result<Self, PlotError> {
        validate(figure)?;
        let (panel_w, panel_h) = figure.panel_size;
        let columns = figure.columns.min(figure.panels.len());
        let rows = figure.panels.len().div_ceil(columns);
        let width = u64::from(panel_w) * columns as u64;

        let series_labels = first_appearances(figure, |p| p.series.iter().map(|s| &s.label));
        let marker_labels = first_appearances(figure, |p| p.markers.iter().map(|m| &m.label));
        let legend = legend_rows(&series_labels, &marker_labels, width as u32)?;
        let legend_height = match legend.len() {
            0 => 0,
            n => n as u32 * LEGEND_ROW_HEIGHT + 10,
        };
        let title_height = if figure.title.is_empty() {
            0
        } else {
            TITLE_SIZE as u32 + 18
        };
        let height = u64::from(title_height + legend_height) + u64::from(panel_h) * rows as u64;
        if width > MAX_SIDE || height > MAX_SIDE {
            return Err(layout_error(
                figure,
                format!("{width}x{height} pixels is above {MAX_SIDE} on a side"),
            ));
        }

        let x_label_area = TICK_SIZE as u32 + AXIS_LABEL_SIZE as u32 + 22;
        let caption = PANEL_TITLE_SIZE as u32 + 10;
        let plot_h =
            panel_h.saturating_sub(caption + x_label_area + PANEL_MARGIN.0 + PANEL_MARGIN.2);
        let y = y_axes(figure, (plot_h / PIXELS_PER_Y_TICK).clamp(2, 10) as usize)?;
        let widest_tick = widest(y.iter().flat_map(|a| &a.labels))?;
        let y_label_area = widest_tick + AXIS_LABEL_SIZE as u32 + 24;
        let plot_w = panel_w.saturating_sub(y_label_area + PANEL_MARGIN.1 + PANEL_MARGIN.3);
        let x = x_axis(figure, plot_w)?;

        Ok(Self {
            figure,
            size: (width as u32, height as u32),
            rows,
            title_height,
            legend,
            legend_height,
            x,
            y,
            y_label_area,
            x_label_area,
            series_labels,
            marker_labels,
        })
    }

    /// The colour index of the series labelled `label`.
    pub fn colour_of(&self, label: &str) -> usize {
        position(&self.series_labels, label)
    }

    /// The symbol index of the markers labelled `label`.
    pub fn symbol_of(&self, label: &str) -> usize {
        position(&self.marker_labels, label)
    }

    /// The number of columns actually used (never more than there are panels).
    pub fn columns(&self) -> usize {
        self.figure.columns.min(self.figure.panels.len())
    }

    /// Whether panel `index` shows the x label: it has no panel below it.
    pub fn shows_x_label(&self, index: usize) -> bool {
        index + self.columns() >= self.figure.panels.len()
    }

    /// Whether panel `index` shows the y label: it starts a row.
    pub fn shows_y_label(&self, index: usize) -> bool {
        index.is_multiple_of(self.columns())
    }
}

fn position(labels: &[String], label: &str) -> usize {
    labels.iter().position(|l| l == label).unwrap_or(0)
}

fn layout_error(figure: &Figure, reason: String) -> PlotError {
    PlotError::Layout {
        figure: figure.title.clone(),
        reason,
    }
}

/// Rejects what cannot be drawn, naming the first offending value.
fn validate(figure: &Figure) -> Result<(), PlotError> {
    if figure.panels.is_empty() {
        return Err(PlotError::Empty {
            figure: figure.title.clone(),
        });
    }
    if figure.columns == 0 {
        return Err(layout_error(figure, "columns is 0".to_owned()));
    }
    let (w, h) = figure.panel_size;
    if w < MIN_PANEL.0 || h < MIN_PANEL.1 {
        return Err(layout_error(
            figure,
            format!(
                "panel_size {w}x{h} is below the {}x{} pixels that fit axes and labels",
                MIN_PANEL.0, MIN_PANEL.1
            ),
        ));
    }
    figure.panels.iter().try_for_each(validate_panel)
}

fn validate_panel(panel: &Panel) -> Result<(), PlotError> {
    let not_finite = |item: String, field, value| PlotError::NotFinite {
        panel: panel.title.clone(),
        item,
        field,
        value,
    };
    for series in &panel.series {
        for (i, p) in series.points.iter().enumerate() {
            let item = || format!("series {:?}, point {i}", series.label);
            let fields = [
                ("x", p.x),
                ("y", p.y),
                ("below", p.below),
                ("above", p.above),
            ];
            for (field, value) in fields {
                if !value.is_finite() {
                    return Err(not_finite(item(), field, value));
                }
            }
            if let Some(value) = [p.below, p.above].into_iter().find(|v| *v < 0.0) {
                return Err(PlotError::NegativeCi {
                    panel: panel.title.clone(),
                    item: item(),
                    value,
                });
            }
        }
    }
    for (i, m) in panel.markers.iter().enumerate() {
        for (field, value) in [("x", m.x), ("y", m.y)] {
            if !value.is_finite() {
                let item = format!("marker {:?} (#{i})", m.label);
                return Err(not_finite(item, field, value));
            }
        }
    }
    let has_data = panel.series.iter().any(|s| !s.points.is_empty()) || !panel.markers.is_empty();
    if has_data {
        Ok(())
    } else {
        Err(PlotError::EmptyPanel {
            panel: panel.title.clone(),
        })
    }
}

/// The distinct labels `of` yields over all panels, in order of first appearance.
fn first_appearances<'a, I>(figure: &'a Figure, of: impl Fn(&'a Panel) -> I) -> Vec<String>
where
    I: Iterator<Item = &'a String>,
{
    let mut labels: Vec<String> = Vec::new();
    for label in figure.panels.iter().flat_map(of) {
        if !labels.contains(label) {
            labels.push(label.clone());
        }
    }
    labels
}

/// Legend entries (series first, then markers; empty labels left out), wrapped into rows that
/// fit `width`.
fn legend_rows(
    series: &[String],
    markers: &[String],
    width: u32,
) -> Result<Vec<Vec<LegendEntry>>, PlotError> {
    let kinds = series
        .iter()
        .enumerate()
        .map(|(i, l)| (l, EntryKind::Series(i)))
        .chain(
            markers
                .iter()
                .enumerate()
                .map(|(i, l)| (l, EntryKind::Marker(i))),
        )
        .filter(|(l, _)| !l.is_empty());
    let room = width.saturating_sub(2 * FIGURE_MARGIN);
    let mut rows: Vec<Vec<LegendEntry>> = Vec::new();
    let mut used = 0;
    for (label, kind) in kinds {
        let width = SWATCH_WIDTH + SWATCH_GAP + text_width(label, LEGEND_SIZE, false)?;
        let entry = LegendEntry {
            label: label.clone(),
            kind,
            width,
        };
        match rows.last_mut() {
            Some(row) if used + ENTRY_GAP + width <= room => {
                used += ENTRY_GAP + width;
                row.push(entry);
            }
            _ => {
                used = width;
                rows.push(vec![entry]);
            }
        }
    }
    Ok(rows)
}

/// The shared horizontal axis, on integer ticks when every x is an integer, with as many ticks
/// as fit `plot_width` without their labels touching.
fn x_axis(figure: &Figure, plot_width: u32) -> Result<Axis, PlotError> {
    let xs = || {
        figure.panels.iter().flat_map(|p| {
            let points = p.series.iter().flat_map(|s| s.points.iter().map(|q| q.x));
            points.chain(p.markers.iter().map(|m| m.x))
        })
    };
    let (lo, hi) = extent(xs()).unwrap_or((0.0, 1.0));
    let integer = xs().all(|x| x.fract() == 0.0);
    let mut max_ticks = (plot_width / PIXELS_PER_X_TICK).clamp(2, 16) as usize;
    loop {
        let spec = LinearSpec {
            pad: 0.04,
            max_ticks,
            integer,
        };
        let axis = Axis::linear(lo, hi, spec);
        let widest = widest(&axis.labels)?;
        if max_ticks == 2 || (widest + X_TICK_GAP) * axis.ticks.len() as u32 <= plot_width {
            return Ok(axis);
        }
        max_ticks -= 1;
    }
}

/// One vertical axis per panel, shared when `share_y` is set. Bands count towards the range.
fn y_axes(figure: &Figure, max_ticks: usize) -> Result<Vec<Axis>, PlotError> {
    let axis_for = |panels: &[Panel]| -> Result<Axis, PlotError> {
        let ys = panels.iter().flat_map(|p| {
            let points = p.series.iter().flat_map(|s| s.points.iter());
            let edges = points.flat_map(|q| [q.y - q.below, q.y, q.y + q.above]);
            edges.chain(p.markers.iter().map(|m| m.y))
        });
        if figure.log_y {
            let (lo, hi) =
                extent(ys.filter(|y| *y > 0.0)).ok_or_else(|| PlotError::NoPositiveValue {
                    panel: panels[0].title.clone(),
                })?;
            Ok(Axis::log(lo, hi, 0.05, max_ticks))
        } else {
            let (lo, hi) = extent(ys).unwrap_or((0.0, 1.0));
            let spec = LinearSpec {
                pad: 0.05,
                max_ticks,
                integer: false,
            };
            Ok(Axis::linear(lo, hi, spec))
        }
    };
    if figure.share_y {
        let axis = axis_for(&figure.panels)?;
        Ok(vec![axis; figure.panels.len()])
    } else {
        figure
            .panels
            .iter()
            .map(|p| axis_for(std::slice::from_ref(p)))
            .collect()
    }
}

/// The width of the widest of `labels` as tick labels.
fn widest<'a>(labels: impl IntoIterator<Item = &'a String>) -> Result<u32, PlotError> {
    labels
        .into_iter()
        .map(|l| text_width(l, TICK_SIZE, false))
        .try_fold(0, |m, w| w.map(|w| m.max(w)))
}

/// The smallest and largest of `values`, or `None` when there are none.
fn extent(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    values.fold(None, |acc, v| match acc {
        None => Some((v, v)),
        Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Marker, Point, Series};

    /// `(label, [(x, y, ci)])` for each series.
    type Lines<'a> = &'a [(&'a str, &'a [(f64, f64, f64)])];

    fn panel(title: &str, series: Lines<'_>) -> Panel {
        let series = series
            .iter()
            .map(|(label, points)| {
                let points = points.iter().map(|&(x, y, ci)| Point::new(x, y, ci));
                Series::new(*label, points.collect())
            })
            .collect();
        Panel::new(title, series)
    }

    fn figure(panels: Vec<Panel>) -> Figure {
        Figure {
            title: "t".into(),
            panels,
            ..Figure::default()
        }
    }

    #[test]
    fn colours_follow_first_appearance_across_panels() {
        let f = figure(vec![
            panel("a", &[("b", &[(1.0, 1.0, 0.0)]), ("a", &[(1.0, 2.0, 0.0)])]),
            panel("b", &[("c", &[(1.0, 1.0, 0.0)]), ("b", &[(2.0, 2.0, 0.0)])]),
        ]);
        let plan = Plan::new(&f).unwrap();
        assert_eq!(plan.series_labels, ["b", "a", "c"]);
        assert_eq!(plan.colour_of("c"), 2);
        let legend: Vec<&str> = plan.legend.iter().flatten().map(|e| &*e.label).collect();
        assert_eq!(legend, ["b", "a", "c"]);
    }

    #[test]
    fn grid_shape_and_label_placement() {
        let p = || panel("p", &[("s", &[(1.0, 1.0, 0.0)])]);
        let f = Figure {
            columns: 2,
            ..figure(vec![p(), p(), p()])
        };
        let plan = Plan::new(&f).unwrap();
        assert_eq!(plan.rows, 2);
        assert_eq!(plan.size.0, 2 * f.panel_size.0);
        assert_eq!(
            plan.size.1,
            plan.title_height + plan.legend_height + 2 * f.panel_size.1
        );
        let x: Vec<bool> = (0..3).map(|i| plan.shows_x_label(i)).collect();
        let y: Vec<bool> = (0..3).map(|i| plan.shows_y_label(i)).collect();
        assert_eq!((x, y), (vec![false, true, true], vec![true, false, true]));
    }

    #[test]
    fn bands_and_markers_widen_the_ranges() {
        let mut p = panel("p", &[("s", &[(1.0, 10.0, 5.0), (2.0, 20.0, 5.0)])]);
        p.markers.push(Marker::new("best", 3.0, 30.0));
        let f = figure(vec![p]);
        let plan = Plan::new(&f).unwrap();
        assert!(plan.y[0].lo <= 5.0 && plan.y[0].hi >= 30.0);
        assert!(plan.x.lo < 1.0 && plan.x.hi > 3.0);
        assert_eq!(plan.x.labels, ["1", "2", "3"]);
    }

    #[test]
    fn log_range_ignores_non_positive_band_edges() {
        let f = Figure {
            log_y: true,
            ..figure(vec![panel(
                "p",
                &[("s", &[(1.0, 1.0, 3.0), (2.0, 100.0, 0.0)])],
            )])
        };
        let plan = Plan::new(&f).unwrap();
        assert!(plan.y[0].lo < 0.0 && plan.y[0].lo > -0.2, "{:?}", plan.y[0]);
    }

    #[test]
    fn shared_y_gives_every_panel_one_axis() {
        let f = Figure {
            share_y: true,
            ..figure(vec![
                panel("a", &[("s", &[(1.0, 1.0, 0.0)])]),
                panel("b", &[("s", &[(1.0, 50.0, 0.0)])]),
            ])
        };
        let plan = Plan::new(&f).unwrap();
        assert_eq!(plan.y[0], plan.y[1]);
        assert!(plan.y[0].hi >= 50.0);
    }

    #[test]
    fn long_legends_wrap_within_the_figure() {
        let labels: Vec<String> = (0..12)
            .map(|i| format!("a rather long label {i}"))
            .collect();
        let rows = legend_rows(&labels, &[], 480).unwrap();
        assert!(rows.len() > 2);
        for row in &rows {
            let used: u32 =
                row.iter().map(|e| e.width).sum::<u32>() + ENTRY_GAP * (row.len() as u32 - 1);
            assert!(used <= 480 - 2 * FIGURE_MARGIN);
        }
    }
}
