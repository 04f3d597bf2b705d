//! The embedded font: registered once with plotters, and used to measure text for layout.
//!
//! plotters is built with `ab_glyph` and without `ttf`, so a family name resolves only to fonts
//! registered here; there is no path by which it could reach the fonts installed on the machine.

use std::sync::OnceLock;

use plotters::style::{FontDesc, FontFamily, FontStyle, register_font};

use crate::PlotError;

/// The family every text of a figure uses. It is also what an SVG names as `font-family`, so a
/// viewer picks DejaVu Sans (the metrics the layout was measured with) or, lacking it, any
/// sans-serif font.
pub(crate) const FAMILY: &str = "DejaVu Sans, sans-serif";

/// Registers the embedded DejaVu Sans (regular and bold) under [`FAMILY`], once per process.
pub(crate) fn ensure_registered() -> Result<(), PlotError> {
    static REGISTERED: OnceLock<Result<(), String>> = OnceLock::new();
    REGISTERED
        .get_or_init(|| {
            register_font(FAMILY, FontStyle::Normal, dejavu::sans::regular())
                .map_err(|_| "DejaVu Sans regular does not parse".to_owned())?;
            register_font(FAMILY, FontStyle::Bold, dejavu::sans::bold())
                .map_err(|_| "DejaVu Sans bold does not parse".to_owned())
        })
        .clone()
        .map_err(PlotError::Font)
}

/// A text style of the embedded family at `size` pixels.
pub(crate) fn font(size: f64, bold: bool) -> FontDesc<'static> {
    let style = if bold {
        FontStyle::Bold
    } else {
        FontStyle::Normal
    };
    FontDesc::new(FontFamily::Name(FAMILY), size, style)
}

/// The width in pixels of `text` at `size` pixels.
pub(crate) fn text_width(text: &str, size: f64, bold: bool) -> Result<u32, PlotError> {
    ensure_registered()?;
    font(size, bold)
        .box_size(text)
        .map(|(w, _)| w)
        .map_err(|e| PlotError::Font(format!("cannot measure {text:?}: {e}")))
}

#[cfg(test)]
mod tests {
    use plotters::prelude::*;

    use super::*;

    /// Draws `text` in `family` on a white bitmap and counts the pixels that are not white.
    fn inked_pixels(family: &'static str, text: &str) -> Result<usize, String> {
        let (w, h) = (200_u32, 60_u32);
        let mut buffer = vec![255_u8; (w * h * 3) as usize];
        {
            let root = BitMapBackend::with_buffer(&mut buffer, (w, h)).into_drawing_area();
            let style = FontDesc::new(FontFamily::Name(family), 30.0, FontStyle::Normal);
            root.draw_text(text, &style.color(&BLACK), (10, 10))
                .map_err(|e| e.to_string())?;
            root.present().map_err(|e| e.to_string())?;
        }
        Ok(buffer.chunks(3).filter(|p| p != &[255, 255, 255]).count())
    }

    #[test]
    fn embedded_font_draws_text_into_a_bitmap() {
        ensure_registered().unwrap();
        let ink = inked_pixels(FAMILY, "Hg 10").unwrap();
        assert!(ink > 100, "only {ink} pixels inked");
        assert_eq!(inked_pixels(FAMILY, "").unwrap(), 0);
    }

    /// With plotters' `ttf` feature a family name would be looked up among the system's fonts.
    /// Here it must not be: a name nobody registered has no font, even though DejaVu Sans (for
    /// one) is installed on most machines.
    #[test]
    fn unregistered_family_has_no_font_even_if_installed() {
        ensure_registered().unwrap();
        assert!(inked_pixels("DejaVu Sans", "Hg").is_err());
        assert!(inked_pixels("sans-serif", "Hg").is_err());
    }

    #[test]
    fn measured_widths_grow_with_text_and_size() {
        let short = text_width("rollout", 15.0, false).unwrap();
        let long = text_width("hungarian-greedy", 15.0, false).unwrap();
        let big = text_width("rollout", 30.0, false).unwrap();
        assert!(
            short > 20 && long > short && big > short,
            "{short} {long} {big}"
        );
    }
}
