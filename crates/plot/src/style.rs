//! Sizes and colours shared by layout and drawing, in one place so the two cannot disagree.

use plotters::style::RGBColor;

/// Figure title, in pixels.
pub(crate) const TITLE_SIZE: f64 = 22.0;
/// Panel captions.
pub(crate) const PANEL_TITLE_SIZE: f64 = 17.0;
/// Axis labels (`x_label`, `y_label`).
pub(crate) const AXIS_LABEL_SIZE: f64 = 15.0;
/// Tick labels.
pub(crate) const TICK_SIZE: f64 = 13.0;
/// Legend entries.
pub(crate) const LEGEND_SIZE: f64 = 15.0;

/// Stroke width of a series' line.
pub(crate) const LINE_WIDTH: u32 = 2;
/// Radius of the dot at each point.
pub(crate) const POINT_RADIUS: i32 = 3;
/// Half the size of a marker symbol.
pub(crate) const MARKER_RADIUS: i32 = 7;
/// Opacity of a confidence band: enough to see where bands overlap, little enough that four
/// of them do not hide the grid.
pub(crate) const BAND_ALPHA: f64 = 0.16;

/// Width of a legend swatch (the line sample).
pub(crate) const SWATCH_WIDTH: u32 = 30;
/// Space between a swatch and its text.
pub(crate) const SWATCH_GAP: u32 = 6;
/// Space between two legend entries of a row.
pub(crate) const ENTRY_GAP: u32 = 26;
/// Height of one legend row.
pub(crate) const LEGEND_ROW_HEIGHT: u32 = 26;
/// Room kept free at the left and right edges of the figure.
pub(crate) const FIGURE_MARGIN: u32 = 16;

/// Space around each chart inside its panel: top, right, bottom, left.
pub(crate) const PANEL_MARGIN: (u32, u32, u32, u32) = (4, 18, 6, 8);

/// Grid lines at labelled ticks.
pub(crate) const GRID: RGBColor = RGBColor(218, 218, 218);
/// Grid lines between labelled ticks (logarithmic axes).
pub(crate) const MINOR_GRID: RGBColor = RGBColor(240, 240, 240);
/// Text, axes and marker symbols.
pub(crate) const INK: RGBColor = RGBColor(34, 34, 34);

/// Series colours in the order labels first appear (Tableau 10, as in matplotlib's `tab10`):
/// distinct in hue and lightness, and readable on white.
pub(crate) const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// The colour of the series whose label appeared `index`-th; past ten labels colours repeat.
pub(crate) fn series_colour(index: usize) -> RGBColor {
    PALETTE[index % PALETTE.len()]
}
