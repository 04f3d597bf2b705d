//! Drawing a [`Plan`] on any plotters backend.
//!
//! Errors are turned into text here, because each backend has its own error type and the
//! caller only needs to say which file failed.

use plotters::coord::Shift;
use plotters::coord::ranged1d::{KeyPointHint, NoDefaultFormatting, Ranged, ValueFormatter};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::font::font;
use crate::plan::{EntryKind, LegendEntry, Plan};
use crate::scale::Axis;
use crate::style::{
    AXIS_LABEL_SIZE, BAND_ALPHA, ENTRY_GAP, GRID, INK, LEGEND_ROW_HEIGHT, LEGEND_SIZE, LINE_WIDTH,
    MARKER_RADIUS, MINOR_GRID, PANEL_MARGIN, PANEL_TITLE_SIZE, POINT_RADIUS, SWATCH_GAP,
    SWATCH_WIDTH, TICK_SIZE, TITLE_SIZE, series_colour,
};
use crate::{Marker, Panel, Series};

/// What went wrong, as the backend put it.
pub(crate) type DrawResult = Result<(), String>;

fn text<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

/// Draws the whole figure on `root` and flushes it.
pub(crate) fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    plan: &Plan<'_>,
) -> DrawResult {
    root.fill(&WHITE).map_err(text)?;
    let (title, rest) = root.split_vertically(plan.title_height);
    let (legend, grid) = rest.split_vertically(plan.legend_height);
    if plan.title_height > 0 {
        draw_title(&title, &plan.figure.title)?;
    }
    draw_legend(&legend, plan)?;
    let cells = grid.split_evenly((plan.rows, plan.columns()));
    for (index, (panel, cell)) in plan.figure.panels.iter().zip(&cells).enumerate() {
        draw_panel(cell, plan, index, panel)?;
    }
    root.present().map_err(text)
}

fn centred(size: f64, bold: bool) -> TextStyle<'static> {
    font(size, bold)
        .color(&INK)
        .pos(Pos::new(HPos::Center, VPos::Center))
}

fn draw_title<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, title: &str) -> DrawResult {
    let (w, h) = area.dim_in_pixel();
    let at = ((w / 2) as i32, (h / 2 + 2) as i32);
    area.draw_text(title, &centred(TITLE_SIZE, true), at)
        .map_err(text)
}

fn draw_legend<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, plan: &Plan<'_>) -> DrawResult {
    let (w, _) = area.dim_in_pixel();
    for (r, row) in plan.legend.iter().enumerate() {
        let used: u32 = row.iter().map(|e| e.width).sum::<u32>()
            + ENTRY_GAP * (row.len() as u32).saturating_sub(1);
        let mut x = w.saturating_sub(used) as i32 / 2;
        let y = (r as u32 * LEGEND_ROW_HEIGHT + LEGEND_ROW_HEIGHT / 2 + 4) as i32;
        for entry in row {
            draw_legend_entry(area, entry, (x, y))?;
            x += (entry.width + ENTRY_GAP) as i32;
        }
    }
    Ok(())
}

fn draw_legend_entry<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entry: &LegendEntry,
    (x, y): (i32, i32),
) -> DrawResult {
    let swatch = SWATCH_WIDTH as i32;
    match entry.kind {
        EntryKind::Series(i) => {
            let colour = series_colour(i);
            let band = Rectangle::new(
                [(x, y - 7), (x + swatch, y + 7)],
                colour.mix(BAND_ALPHA).filled(),
            );
            area.draw(&band).map_err(text)?;
            let line = PathElement::new([(x, y), (x + swatch, y)], colour.stroke_width(LINE_WIDTH));
            area.draw(&line).map_err(text)?;
            area.draw(&Circle::new(
                (x + swatch / 2, y),
                POINT_RADIUS,
                colour.filled(),
            ))
            .map_err(text)?;
        }
        EntryKind::Marker(i) => {
            for element in marker_symbol((x + swatch / 2, y), i) {
                area.draw(&element).map_err(text)?;
            }
        }
    }
    let style = font(LEGEND_SIZE, false)
        .color(&INK)
        .pos(Pos::new(HPos::Left, VPos::Center));
    let at = (x + swatch + SWATCH_GAP as i32, y);
    area.draw_text(&entry.label, &style, at).map_err(text)
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    plan: &Plan<'_>,
    index: usize,
    panel: &Panel,
) -> DrawResult {
    let (x, y) = (&plan.x, &plan.y[index]);
    let (top, right, bottom, left) = PANEL_MARGIN;
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, centred(PANEL_TITLE_SIZE, true))
        .margin_top(top)
        .margin_right(right)
        .margin_bottom(bottom)
        .margin_left(left)
        .x_label_area_size(plan.x_label_area)
        .y_label_area_size(plan.y_label_area)
        .build_cartesian_2d(x.clone(), y.clone())
        .map_err(text)?;

    let mut mesh = chart.configure_mesh();
    mesh.label_style(font(TICK_SIZE, false).color(&INK))
        .axis_desc_style(font(AXIS_LABEL_SIZE, false).color(&INK))
        .axis_style(INK)
        .bold_line_style(GRID)
        .light_line_style(MINOR_GRID);
    if plan.shows_x_label(index) {
        mesh.x_desc(&plan.figure.x_label);
    }
    if plan.shows_y_label(index) {
        mesh.y_desc(&plan.figure.y_label);
    }
    mesh.draw().map_err(text)?;

    // Every band goes under every line, so no line is ever veiled by another series' band.
    for series in &panel.series {
        let colour = series_colour(plan.colour_of(&series.label));
        chart.draw_series(band(series, y, colour)).map_err(text)?;
    }
    for series in &panel.series {
        let colour = series_colour(plan.colour_of(&series.label));
        let line = series.points.iter().map(|p| (p.x, y.place(p.y)));
        chart
            .draw_series(LineSeries::new(line, colour.stroke_width(LINE_WIDTH)))
            .map_err(text)?;
        let dots = series
            .points
            .iter()
            .map(|p| Circle::new((p.x, y.place(p.y)), POINT_RADIUS, colour.filled()));
        chart.draw_series(dots).map_err(text)?;
    }
    draw_markers(&mut chart, plan, y, &panel.markers)
}

/// The band `y ± ci` of `series` as a polygon, or a vertical bar for a lone point.
fn band<DB: DrawingBackend>(
    series: &Series,
    y: &Axis,
    colour: RGBColor,
) -> Vec<DynElement<'static, DB, (f64, f64)>> {
    let points = &series.points;
    if points.iter().all(|p| p.below == 0.0 && p.above == 0.0) {
        return Vec::new();
    }
    if let [p] = points.as_slice() {
        let bar = [(p.x, y.place(p.y - p.below)), (p.x, y.place(p.y + p.above))];
        return vec![PathElement::new(bar, colour.mix(0.6).stroke_width(LINE_WIDTH)).into_dyn()];
    }
    let upper = points.iter().map(|p| (p.x, y.place(p.y + p.above)));
    let lower = points.iter().rev().map(|p| (p.x, y.place(p.y - p.below)));
    let outline: Vec<(f64, f64)> = upper.chain(lower).collect();
    vec![Polygon::new(outline, colour.mix(BAND_ALPHA).filled()).into_dyn()]
}

type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<Axis, Axis>>;

fn draw_markers<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    plan: &Plan<'_>,
    y: &Axis,
    markers: &[Marker],
) -> DrawResult {
    for marker in markers {
        let at = (marker.x, y.place(marker.y));
        let [halo, core] = marker_symbol((0, 0), plan.symbol_of(&marker.label));
        let element = EmptyElement::at(at) + halo + core;
        chart.draw_series(std::iter::once(element)).map_err(text)?;
    }
    Ok(())
}

/// Marker symbol `index` centred on pixel `(cx, cy)`: a dark shape on a white halo, so it stands
/// out on lines and bands of any colour. Shapes cycle through diamond, triangle, square and an
/// inverted triangle.
fn marker_symbol((cx, cy): (i32, i32), index: usize) -> [Polygon<(i32, i32)>; 2] {
    let shape = |r: i32| -> Vec<(i32, i32)> {
        let corners: &[(i32, i32)] = match index % 4 {
            0 => &[(0, -1), (1, 0), (0, 1), (-1, 0)],
            1 => &[(0, -1), (1, 1), (-1, 1)],
            2 => &[(-1, -1), (1, -1), (1, 1), (-1, 1)],
            _ => &[(-1, -1), (1, -1), (0, 1)],
        };
        // Squares and triangles look bigger than a diamond of the same reach.
        let r = if index.is_multiple_of(4) {
            r + 1
        } else {
            r - 1
        };
        corners
            .iter()
            .map(|(dx, dy)| (cx + dx * r, cy + dy * r))
            .collect()
    };
    [
        Polygon::new(shape(MARKER_RADIUS + 2), WHITE.filled()),
        Polygon::new(shape(MARKER_RADIUS), INK.filled()),
    ]
}

/// An [`Axis`] is its own plotters coordinate: linear in drawing space, with exactly the planned
/// ticks (bold) and minor lines (light), labelled by the plan.
impl Ranged for Axis {
    type FormatOption = NoDefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        let t = (value - self.lo) / (self.hi - self.lo);
        limit.0 + (f64::from(limit.1 - limit.0) * t).round() as i32
    }

    fn key_points<Hint: KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            self.minor.clone()
        } else {
            self.ticks.clone()
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.lo..self.hi
    }
}

impl ValueFormatter<f64> for Axis {
    fn format_ext(&self, value: &f64) -> String {
        self.label(*value)
    }
}
