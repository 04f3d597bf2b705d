//! Multi-panel line charts with confidence bands, written as SVG and PNG.
//!
//! A [`Figure`] is plain data: a grid of [`Panel`]s, each holding [`Series`] (a line through
//! [`Point`]s with a translucent band `y ± ci`) and optional [`Marker`]s. [`write_svg`],
//! [`write_png`] and [`write_both`] draw it with one legend above the grid, one colour per series
//! label across all panels, a shared x axis (on integer ticks when every x is an integer) and an
//! optional logarithmic y axis. The crate knows nothing about what is being plotted.
//!
//! A key design decision made in this crate is that text never depends on the fonts of the
//! machine: DejaVu Sans is compiled in (the `dejavu` crate) and handed to plotters, which is
//! built with its `ab_glyph` text renderer and *without* its `ttf`/font-kit feature, so there is
//! no code path that could look a font up on the system. A PNG therefore looks the same wherever
//! it is made, and a machine with no fonts at all still labels its axes. (An SVG stores its text
//! as text, naming DejaVu Sans with a `sans-serif` fallback for the viewer.) The price is that
//! another crate of the build must not enable plotters' `ttf` feature; a test here fails if one
//! does.
//!
//! A second decision: everything about a figure (ranges, ticks, colours, legend rows, sizes) is
//! decided by one plain layout step before a backend is touched, so the SVG and the PNG of a
//! figure agree, and [`pixel_size`] can say how large the PNG will be.

mod error;
mod figure;
mod font;
mod plan;
mod render;
mod scale;
mod style;

use std::ffi::OsString;
use std::path::{Path, PathBuf};

use plotters::prelude::{BitMapBackend, IntoDrawingArea, SVGBackend};

pub use error::PlotError;
pub use figure::{Figure, Marker, Panel, Point, Series};

use plan::Plan;

/// Draws `figure` as SVG text, the same drawing [`write_svg`] saves.
pub fn svg_string(figure: &Figure) -> Result<String, PlotError> {
    let plan = laid_out(figure)?;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, plan.size).into_drawing_area();
        render::draw(&root, &plan).map_err(|message| PlotError::Backend {
            target: "SVG text".to_owned(),
            message,
        })?;
    }
    Ok(svg)
}

/// Writes `figure` as an SVG file at `path`, replacing any file there. The
/// file is written beside it under a temporary name ([`PARTIAL_SVG`]) and
/// renamed into place, so a crash never leaves a half-written figure.
pub fn write_svg(figure: &Figure, path: &Path) -> Result<(), PlotError> {
    let svg = svg_string(figure)?;
    let io = |source| PlotError::Io {
        path: path.to_owned(),
        source,
    };
    let tmp = partial(path, PARTIAL_SVG);
    std::fs::write(&tmp, svg).map_err(io)?;
    std::fs::rename(&tmp, path).map_err(io)
}

/// The suffix of an SVG being written (`fig.svg` is written as `fig.svg.tmp`).
pub const PARTIAL_SVG: &str = ".tmp";
/// The suffix of a PNG being written (`fig.png` is written as
/// `fig.png.tmp.png`: the encoder picks the format by the extension).
pub const PARTIAL_PNG: &str = ".tmp.png";

fn partial(path: &Path, suffix: &str) -> std::path::PathBuf {
    let mut name = path.as_os_str().to_owned();
    name.push(suffix);
    name.into()
}

/// Writes `figure` as a PNG file at `path`, [`pixel_size`] pixels large, replacing any file
/// there; like [`write_svg`], under a temporary name first ([`PARTIAL_PNG`]).
pub fn write_png(figure: &Figure, path: &Path) -> Result<(), PlotError> {
    let plan = laid_out(figure)?;
    let tmp = partial(path, PARTIAL_PNG);
    // The PNG encoder reports a missing folder or a read-only file only as an image error;
    // creating the file first names the real cause.
    std::fs::File::create(&tmp).map_err(|source| PlotError::Io {
        path: path.to_owned(),
        source,
    })?;
    {
        let root = BitMapBackend::new(&tmp, plan.size).into_drawing_area();
        render::draw(&root, &plan).map_err(|message| {
            // Leave no empty or half-written file behind to be mistaken for a figure.
            let _ = std::fs::remove_file(&tmp);
            PlotError::Backend {
                target: path.display().to_string(),
                message,
            }
        })?;
    }
    std::fs::rename(&tmp, path).map_err(|source| PlotError::Io {
        path: path.to_owned(),
        source,
    })
}

/// Writes `figure` to `stem.svg` and `stem.png` (the extensions are appended, so a stem such as
/// `out/fig.v2` keeps its dot).
pub fn write_both(figure: &Figure, stem: &Path) -> Result<(), PlotError> {
    laid_out(figure)?;
    write_svg(figure, &with_suffix(stem, ".svg"))?;
    write_png(figure, &with_suffix(stem, ".png"))
}

/// The width and height in pixels of the PNG that [`write_png`] writes for `figure` (also the
/// SVG's view box); fails exactly where drawing would fail for the figure's content.
pub fn pixel_size(figure: &Figure) -> Result<(u32, u32), PlotError> {
    laid_out(figure).map(|plan| plan.size)
}

fn laid_out(figure: &Figure) -> Result<Plan<'_>, PlotError> {
    font::ensure_registered()?;
    Plan::new(figure)
}

fn with_suffix(stem: &Path, suffix: &str) -> PathBuf {
    let mut name = OsString::from(stem.as_os_str());
    name.push(suffix);
    PathBuf::from(name)
}
