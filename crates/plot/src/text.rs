//! Text: the embedded DejaVu Sans, its metrics and glyph outlines through ab_glyph, and its
//! registration with plotters (which lays out labels and writes the SVG's `<text>`).

use std::sync::OnceLock;

use ab_glyph::{point, Font, FontRef, ScaleFont};
use plotters::prelude::{FontDesc, FontFamily, FontStyle};

use crate::error::{Error, Result};

/// DejaVu Sans, shipped in `assets/fonts`; embedded so rendering never depends on the host.
static FONT_BYTES: &[u8] = include_bytes!(concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/assets/fonts/DejaVuSans.ttf"
));

/// Family name used for every text element: plotters' defaults (legend, mesh) ask for it,
/// and SVG viewers understand it.
const FONT_FAMILY: &str = "sans-serif";

/// plotters' ab_glyph layout height of a line is the font size over this factor.
const LAYOUT_HEIGHT_DIVISOR: f64 = 1.24;

/// The parsed font, once per process.
fn font_ref() -> Result<&'static FontRef<'static>> {
    static FONT: OnceLock<Option<FontRef<'static>>> = OnceLock::new();
    FONT.get_or_init(|| FontRef::try_from_slice(FONT_BYTES).ok())
        .as_ref()
        .ok_or(Error::Font)
}

/// Registers the embedded font with plotters once (plotters keeps a global font table).
pub(crate) fn ensure_font() -> Result<()> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        plotters::style::register_font(FONT_FAMILY, FontStyle::Normal, FONT_BYTES).is_ok()
    });
    font_ref()?;
    if ok {
        Ok(())
    } else {
        Err(Error::Font)
    }
}

/// The one font of every figure at `size` px.
pub(crate) fn font(size: f64) -> FontDesc<'static> {
    FontDesc::new(FontFamily::SansSerif, size, FontStyle::Normal)
}

/// Advance width of `text` at `size` px, kerning included (the width plotters lays out).
pub(crate) fn text_width(text: &str, size: f64) -> f64 {
    let Ok(font) = font_ref() else {
        return 0.0;
    };
    let scaled = font.as_scaled(size as f32);
    let mut width = 0.0f32;
    let mut prev = None;
    for c in text.chars() {
        let id = scaled.glyph_id(c);
        if let Some(p) = prev {
            width += scaled.kern(p, id);
        }
        width += scaled.h_advance(id);
        prev = Some(id);
    }
    f64::from(width)
}

/// Height of one line of text at `size` px, as plotters lays it out.
pub(crate) fn text_height(size: f64) -> u32 {
    (size / LAYOUT_HEIGHT_DIVISOR) as u32
}

/// Width (rounded up) and height of a text as it will be drawn.
pub(crate) fn text_size(text: &str, size: f64) -> (u32, u32) {
    (text_width(text, size).ceil() as u32, text_height(size))
}

/// Rasterises `text` at `size` px with the top of its layout box at y = 0 and its pen
/// starting at x = 0, calling `put(x, y, coverage)` for every covered pixel. Each glyph's
/// outline sits at its pen position, side bearing included (what plotters 0.3.7 drops).
pub(crate) fn rasterize(text: &str, size: f64, mut put: impl FnMut(i32, i32, f32)) -> Result<()> {
    let font = font_ref()?;
    let scaled = font.as_scaled(size as f32);
    // plotters puts the baseline half a font size below the top of the layout box.
    let baseline = (size / 2.0) as f32;
    let mut pen = 0.0f32;
    let mut prev = None;
    for c in text.chars() {
        let id = scaled.glyph_id(c);
        if let Some(p) = prev {
            pen += scaled.kern(p, id);
        }
        let glyph = id.with_scale_and_position(size as f32, point(pen, baseline));
        if let Some(outline) = font.outline_glyph(glyph) {
            let bounds = outline.px_bounds();
            let (x0, y0) = (bounds.min.x as i32, bounds.min.y as i32);
            outline.draw(|x, y, coverage| put(x0 + x as i32, y0 + y as i32, coverage));
        }
        pen += scaled.h_advance(id);
        prev = Some(id);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn widths_agree_with_plotters_layout() {
        ensure_font().unwrap();
        for text in [
            "Train 0: speed [m/s]",
            "Tube-MPC",
            "Δv_i − Δv_{i−1} [m/s]",
            "0.25",
        ] {
            let ours = text_width(text, 13.0);
            let plotters = f64::from(font(13.0).box_size(text).unwrap().0);
            assert!(
                (ours - plotters).abs() <= 1.0,
                "{text}: {ours} vs {plotters}"
            );
            assert_eq!(text_height(13.0), font(13.0).box_size(text).unwrap().1);
        }
    }

    /// plotters 0.3.7 starts every glyph's bitmap at the pen (no left side bearing); here the
    /// first inked column of a glyph sits at its bearing.
    #[test]
    fn glyphs_keep_their_side_bearings() {
        let scaled = font_ref().unwrap().as_scaled(40.0);
        for c in ['b', 'o', 'l', 'T'] {
            let bearing = scaled.h_side_bearing(scaled.glyph_id(c));
            let mut first = i32::MAX;
            rasterize(&c.to_string(), 40.0, |x, _, coverage| {
                if coverage > 0.0 {
                    first = first.min(x);
                }
            })
            .unwrap();
            assert!(
                (first as f32 - bearing).abs() <= 1.0,
                "{c}: first column {first}, bearing {bearing}"
            );
        }
        assert!(scaled.h_side_bearing(scaled.glyph_id('b')) > 2.0);
    }
}
