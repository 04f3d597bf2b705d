//! What can go wrong when drawing a figure.

use std::path::PathBuf;

/// Why a figure could not be drawn or written.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The figure has no panels at all.
    #[error("figure {figure:?} has no panels to draw")]
    Empty {
        /// The figure's title.
        figure: String,
    },
    /// A panel has neither a point nor a marker, so it has no range to show.
    #[error("panel {panel:?} has no points and no markers to draw")]
    EmptyPanel {
        /// The panel's title.
        panel: String,
    },
    /// A value is NaN or infinite.
    #[error("panel {panel:?}, {item}: {field} is {value}, but every value must be finite")]
    NotFinite {
        /// The panel's title.
        panel: String,
        /// Which point or marker, for example `series "rollout", point 3`.
        item: String,
        /// Which field: `x`, `y` or `ci`.
        field: &'static str,
        /// The offending value.
        value: f64,
    },
    /// An interval half-width is negative.
    #[error("panel {panel:?}, {item}: ci is {value}, but a half-width cannot be negative")]
    NegativeCi {
        /// The panel's title.
        panel: String,
        /// Which point, for example `series "rollout", point 3`.
        item: String,
        /// The offending value.
        value: f64,
    },
    /// On a logarithmic axis, a panel has no positive value to scale by.
    #[error("panel {panel:?} has no positive value to place on a logarithmic y axis")]
    NoPositiveValue {
        /// The panel's title.
        panel: String,
    },
    /// The grid or panel size cannot be laid out.
    #[error("figure {figure:?} cannot be laid out: {reason}")]
    Layout {
        /// The figure's title.
        figure: String,
        /// What is wrong, for example `columns is 0`.
        reason: String,
    },
    /// The embedded font could not be loaded or measured.
    #[error("the embedded font is unusable: {0}")]
    Font(String),
    /// Reading or writing a file failed.
    #[error("cannot write {path}: {source}")]
    Io {
        /// The file being written.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// The drawing backend (plotters) failed.
    #[error("drawing {target} failed: {message}")]
    Backend {
        /// What was being drawn: a file path, or `SVG text`.
        target: String,
        /// The backend's own description of the failure.
        message: String,
    },
}
