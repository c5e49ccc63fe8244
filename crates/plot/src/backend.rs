//! Output: the PNG through plotters' bitmap backend (wrapped, see [`RasterBackend`]), the
//! SVG through plotters' SVG backend, both drawn by the same code.

use std::path::{Path, PathBuf};

use plotters::prelude::*;
use plotters_backend::{
    text_anchor::{HPos, VPos},
    BackendColor, BackendCoord, BackendStyle, BackendTextStyle, DrawingErrorKind,
};

use crate::draw::draw_figure;
use crate::error::{draw_err, Error, Result};
use crate::layout::{prepare, Prepared};
use crate::model::Figure;
use crate::text;

/// A raster backend with two fixes for plotters 0.3.7, and otherwise plotters' own drawing:
/// * text: plotters drops each glyph's side bearing when it rasterises ab_glyph text, which
///   spaces letters unevenly ("T rain", "Tub e"); here glyphs are rasterised by ab_glyph at
///   their true positions;
/// * thick lines: plotters fills a polyline wider than 1 px as one self-intersecting
///   polygon, which leaves holes where dense data doubles back; here each segment is its
///   own simple quad, with round joins from 3 px up.
pub(crate) struct RasterBackend<B> {
    inner: B,
}

impl<B: DrawingBackend> RasterBackend<B> {
    pub(crate) fn new(inner: B) -> Self {
        Self { inner }
    }
}

type DrawResult<E> = std::result::Result<(), DrawingErrorKind<E>>;

impl<B: DrawingBackend> DrawingBackend for RasterBackend<B> {
    type ErrorType = B::ErrorType;

    fn get_size(&self) -> (u32, u32) {
        self.inner.get_size()
    }

    fn ensure_prepared(&mut self) -> DrawResult<B::ErrorType> {
        self.inner.ensure_prepared()
    }

    fn present(&mut self) -> DrawResult<B::ErrorType> {
        self.inner.present()
    }

    fn draw_pixel(&mut self, point: BackendCoord, color: BackendColor) -> DrawResult<B::ErrorType> {
        self.inner.draw_pixel(point, color)
    }

    fn draw_line<S: BackendStyle>(
        &mut self,
        from: BackendCoord,
        to: BackendCoord,
        style: &S,
    ) -> DrawResult<B::ErrorType> {
        self.inner.draw_line(from, to, style)
    }

    fn draw_rect<S: BackendStyle>(
        &mut self,
        upper_left: BackendCoord,
        bottom_right: BackendCoord,
        style: &S,
        fill: bool,
    ) -> DrawResult<B::ErrorType> {
        self.inner.draw_rect(upper_left, bottom_right, style, fill)
    }

    fn draw_path<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        path: I,
        style: &S,
    ) -> DrawResult<B::ErrorType> {
        let width = style.stroke_width();
        if width <= 1 || style.color().alpha == 0.0 {
            return self.inner.draw_path(path, style);
        }
        let mut points: Vec<BackendCoord> = path.into_iter().collect();
        points.dedup();
        for (i, segment) in points.windows(2).enumerate() {
            self.inner.draw_path([segment[0], segment[1]], style)?;
            if i > 0 && width >= 3 {
                self.inner.draw_circle(segment[0], width / 2, style, true)?;
            }
        }
        Ok(())
    }

    fn draw_circle<S: BackendStyle>(
        &mut self,
        center: BackendCoord,
        radius: u32,
        style: &S,
        fill: bool,
    ) -> DrawResult<B::ErrorType> {
        self.inner.draw_circle(center, radius, style, fill)
    }

    fn fill_polygon<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        vert: I,
        style: &S,
    ) -> DrawResult<B::ErrorType> {
        self.inner.fill_polygon(vert, style)
    }

    /// Same anchoring and rotation as plotters' default text drawing; only the glyph
    /// rasterisation differs (see the type's doc).
    fn draw_text<S: BackendTextStyle>(
        &mut self,
        text: &str,
        style: &S,
        pos: BackendCoord,
    ) -> DrawResult<B::ErrorType> {
        let color = style.color();
        if color.alpha == 0.0 || text.is_empty() {
            return Ok(());
        }
        let size = style.size();
        let width = text::text_width(text, size) as i32;
        let height = text::text_height(size) as i32;
        let anchor = style.anchor();
        let dx = match anchor.h_pos {
            HPos::Left => 0,
            HPos::Center => -width / 2,
            HPos::Right => -width,
        };
        let dy = match anchor.v_pos {
            VPos::Top => 0,
            VPos::Center => -height / 2,
            VPos::Bottom => -height,
        };
        let transform = style.transform();
        let (w, h) = self.inner.get_size();
        let mut drawn = Ok(());
        text::rasterize(text, size, |x, y, coverage| {
            let (tx, ty) = transform.transform(x + dx, y + dy);
            let (px, py) = (pos.0 + tx, pos.1 + ty);
            let inside = px >= 0 && py >= 0 && px < w as i32 && py < h as i32;
            if drawn.is_ok() && inside && coverage > 0.0 {
                let alpha = color.alpha * f64::from(coverage.min(1.0));
                drawn = self
                    .inner
                    .draw_pixel((px, py), BackendColor { alpha, ..color });
            }
        })
        .map_err(|e| DrawingErrorKind::FontError(Box::new(e)))?;
        drawn
    }

    fn blit_bitmap(
        &mut self,
        pos: BackendCoord,
        (iw, ih): (u32, u32),
        src: &[u8],
    ) -> DrawResult<B::ErrorType> {
        self.inner.blit_bitmap(pos, (iw, ih), src)
    }
}

/// Writes `<stem>.png` and `<stem>.svg` (the extension is appended, so `run.v2` gives
/// `run.v2.png`); returns both paths. Validates everything before touching the disk and
/// returns an error (never panics) for empty/non-finite data or I/O failures.
pub fn render(figure: &Figure, stem: &Path) -> Result<(PathBuf, PathBuf)> {
    let png = with_suffix(stem, ".png");
    let svg = with_suffix(stem, ".svg");
    let prepared = prepare(figure)?;
    let svg_text = draw_svg(figure, &prepared)?;
    let written = write_png(figure, &prepared, &png).and_then(|()| {
        std::fs::write(&svg, &svg_text).map_err(|e| Error::Write {
            path: svg.clone(),
            message: e.to_string(),
        })
    });
    if written.is_err() {
        // The bitmap backend also saves on drop after a failure: leave no partial output.
        let _ = std::fs::remove_file(&png);
        let _ = std::fs::remove_file(&svg);
    }
    written.map(|()| (png, svg))
}

/// The SVG document as a string (same bytes [`render`] writes).
pub fn render_svg(figure: &Figure) -> Result<String> {
    let prepared = prepare(figure)?;
    draw_svg(figure, &prepared)
}

/// The raster image as packed RGB bytes (row-major, 3 bytes per pixel) with its size;
/// identical pixels to the PNG [`render`] writes. Useful for tests and embedding.
pub fn render_rgb(figure: &Figure) -> Result<(Vec<u8>, (u32, u32))> {
    let prepared = prepare(figure)?;
    let size = figure.pixel_size();
    let mut buf = vec![255u8; 3 * size.0 as usize * size.1 as usize];
    {
        let backend = RasterBackend::new(BitMapBackend::with_buffer(&mut buf, size));
        let root = backend.into_drawing_area();
        draw_figure(&root, figure, &prepared)?;
        root.present().map_err(draw_err)?;
    }
    Ok((buf, size))
}

fn write_png(figure: &Figure, prepared: &[Prepared], png: &Path) -> Result<()> {
    let backend = RasterBackend::new(BitMapBackend::new(png, figure.pixel_size()));
    let root = backend.into_drawing_area();
    draw_figure(&root, figure, prepared)?;
    root.present().map_err(|e| Error::Write {
        path: png.to_path_buf(),
        message: e.to_string(),
    })
}

fn draw_svg(figure: &Figure, prepared: &[Prepared]) -> Result<String> {
    let mut text = String::new();
    {
        let root = SVGBackend::with_string(&mut text, figure.pixel_size()).into_drawing_area();
        draw_figure(&root, figure, prepared)?;
        root.present().map_err(draw_err)?;
    }
    Ok(text)
}

fn with_suffix(stem: &Path, suffix: &str) -> PathBuf {
    let mut s = stem.as_os_str().to_owned();
    s.push(suffix);
    PathBuf::from(s)
}
