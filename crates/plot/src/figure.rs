//! The data a figure is made of: plain structs with public fields, built by the caller.

/// One measured value on a line.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Point {
    /// Position on the horizontal axis.
    pub x: f64,
    /// Position on the vertical axis (for example a mean).
    pub y: f64,
    /// How far the interval drawn around `y` reaches below it (for example the lower half of a
    /// 95% confidence interval); `0.0` with `above` `0.0` draws no band at this point. Must not be
    /// negative.
    pub below: f64,
    /// How far the interval reaches above `y`. Must not be negative.
    pub above: f64,
}

impl Point {
    /// A point with a symmetric interval of half-width `ci` around `y`.
    pub fn new(x: f64, y: f64, ci: f64) -> Self {
        Self {
            x,
            y,
            below: ci,
            above: ci,
        }
    }

    /// A point with the interval `[low, high]` around `y` (for example a percentile bootstrap
    /// interval, which need not be symmetric); `low ≤ y ≤ high` is expected.
    pub fn between(x: f64, y: f64, low: f64, high: f64) -> Self {
        Self {
            x,
            y,
            below: y - low,
            above: high - y,
        }
    }

    /// The interval's lower and upper ends.
    pub fn interval(&self) -> (f64, f64) {
        (self.y - self.below, self.y + self.above)
    }
}

/// One line, with a translucent band `y ± ci` in the same colour.
///
/// Points are joined in the order given, so give them in increasing `x`. A series keeps its
/// colour in every panel in which its label appears; colours follow the order in which labels
/// first appear in the figure and repeat after ten labels. A series with an empty label is drawn
/// but left out of the legend.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// The name shown in the legend; also what decides the colour.
    pub label: String,
    /// The points of the line, in increasing `x`.
    pub points: Vec<Point>,
}

impl Series {
    /// A series named `label` through `points`.
    pub fn new(label: impl Into<String>, points: Vec<Point>) -> Self {
        Self {
            label: label.into(),
            points,
        }
    }
}

/// A single highlighted point, such as an optimum, drawn as a large symbol of its own.
///
/// Markers that share a label share a symbol, and the legend names each label once.
#[derive(Debug, Clone, PartialEq)]
pub struct Marker {
    /// The name shown in the legend next to the symbol.
    pub label: String,
    /// Position on the horizontal axis.
    pub x: f64,
    /// Position on the vertical axis.
    pub y: f64,
}

impl Marker {
    /// A marker named `label` at `(x, y)`.
    pub fn new(label: impl Into<String>, x: f64, y: f64) -> Self {
        Self {
            label: label.into(),
            x,
            y,
        }
    }
}

/// One chart of the grid: its own title, lines and markers.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Panel {
    /// The caption above the chart.
    pub title: String,
    /// The lines, drawn in order (later ones on top).
    pub series: Vec<Series>,
    /// Highlighted single points, drawn above every line.
    pub markers: Vec<Marker>,
}

impl Panel {
    /// A panel titled `title` with the given lines and no markers.
    pub fn new(title: impl Into<String>, series: Vec<Series>) -> Self {
        Self {
            title: title.into(),
            series,
            markers: Vec::new(),
        }
    }
}

/// A titled grid of panels sharing one legend and one pair of axis labels.
///
/// The horizontal range is shared by all panels; the vertical range is each panel's own unless
/// `share_y` is set. Build one with struct-update syntax from [`Figure::default`].
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// The title at the top of the figure; empty for none.
    pub title: String,
    /// The horizontal axis label, written under the bottom panel of each column.
    pub x_label: String,
    /// The vertical axis label, written left of each panel in the first column.
    pub y_label: String,
    /// The panels, filled into the grid row by row.
    pub panels: Vec<Panel>,
    /// How many panels a row holds; at least 1.
    pub columns: usize,
    /// Draw the vertical axis on a logarithmic scale. Values that are not positive (a point, or
    /// the lower edge of a band) cannot be placed on it and are drawn at the bottom of the axis,
    /// which sits just below the smallest positive value of the panel.
    pub log_y: bool,
    /// Give every panel the same vertical range, so that heights compare across panels.
    pub share_y: bool,
    /// The size of one panel in pixels (width, height), axis labels included; the PNG is
    /// `columns` panels wide, plus room for the title and legend above.
    pub panel_size: (u32, u32),
}

impl Default for Figure {
    fn default() -> Self {
        Self {
            title: String::new(),
            x_label: String::new(),
            y_label: String::new(),
            panels: Vec::new(),
            columns: 2,
            log_y: false,
            share_y: false,
            panel_size: (480, 360),
        }
    }
}
