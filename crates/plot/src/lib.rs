//! Small, self-contained plotting layer for the report generator.
//!
//! Plain data in ([`Figure`] → [`Panel`] → [`Series`] / [`Band`]), files out
//! ([`render`] writes `<stem>.png` and `<stem>.svg`). It knows nothing about trains.
//!
//! ```no_run
//! use heavyhaul_plot::{render, Band, Figure, Panel, Series};
//! let t: Vec<f64> = (0..1000).map(|i| i as f64 * 0.1).collect();
//! let v: Vec<f64> = t.iter().map(|x| 20.0 + x.sin()).collect();
//! let lo: Vec<f64> = v.iter().map(|y| y - 0.5).collect();
//! let hi: Vec<f64> = v.iter().map(|y| y + 0.5).collect();
//! let fig = Figure::new("Lead train", 1).with_panel(
//!     Panel::new("Speed", "time t [s]", "speed v [m/s]")
//!         .with_band(Band::from_xy("tube", &t, &lo, &hi).color(0))
//!         .with_series(Series::from_xy("Tube-MPC", &t, &v).color(0))
//!         .with_series(Series::line("limit", vec![(0.0, 21.2), (100.0, 21.2)]).dashed()),
//! );
//! let (png, svg) = render(&fig, std::path::Path::new("out/speed"))?;
//! # Ok::<(), anyhow::Error>(())
//! ```
//!
//! Design choices, briefly:
//! * Text uses the DejaVu Sans font embedded in the binary (there is no system font
//!   library), registered with plotters' `ab_glyph` backend; the SVG names it `sans-serif`.
//! * plotters 0.3.7 mis-places raster glyphs (it drops their side bearings) and fills thick
//!   polylines as one self-intersecting polygon (holes where dense data doubles back). The
//!   PNG therefore draws text glyph by glyph and thick lines segment by segment; the SVG
//!   keeps whole `<text>` and `<polyline>` elements.
//! * Everything is computed from the input only (no clocks, no hash-map iteration), so the
//!   same figure always produces the same PNG and SVG bytes.
//! * Non-finite points are skipped: a line is broken into separate pieces at NaN/inf instead
//!   of being joined across the gap, so no data is invented.
//! * Data is clipped to the axis ranges in data space before drawing, since plotters clamps
//!   out-of-range coordinates to the frame (which would draw false lines along the border).
//! * Long series are reduced to a min/max envelope per pixel column (M4 downsampling), so
//!   10⁵ points draw quickly and narrow peaks stay visible.
//! * The legend goes to the corner or edge position where it hides the least data, on a
//!   semi-opaque box.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use anyhow::{anyhow, ensure, Context, Result};
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// DejaVu Sans, shipped in `assets/fonts`; embedded so rendering never depends on the host.
static FONT_BYTES: &[u8] = include_bytes!(concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/assets/fonts/DejaVuSans.ttf"
));

/// Family name used for every text element: plotters' defaults (legend, mesh) ask for it,
/// and SVG viewers understand it.
const FONT_FAMILY: &str = "sans-serif";

/// Colour-blind-friendly palette (Okabe & Ito 2008), ordered so that the first colours
/// contrast most on white; yellow is last because it is faint on white.
pub const PALETTE: [(u8, u8, u8); 8] = [
    (0, 114, 178),   // blue
    (213, 94, 0),    // vermillion
    (0, 158, 115),   // bluish green
    (204, 121, 167), // reddish purple
    (230, 159, 0),   // orange
    (86, 180, 233),  // sky blue
    (0, 0, 0),       // black
    (240, 228, 66),  // yellow
];

/// Height of the figure title strip in pixels (0 when the title is empty).
pub const TITLE_HEIGHT: u32 = 40;

/// Smallest accepted panel size; below this the axes and legend cannot be laid out.
pub const MIN_PANEL_SIZE: (u32, u32) = (160, 120);

/// Default panel size in pixels.
pub const DEFAULT_PANEL_SIZE: (u32, u32) = (640, 400);

const TITLE_FONT: f64 = 24.0;
const CAPTION_FONT: f64 = 17.0;
const DESC_FONT: f64 = 15.0;
const TICK_FONT: f64 = 13.0;
const LEGEND_FONT: f64 = 13.0;
const TICK_SIZE: i32 = 5;
const MARGIN: u32 = 8;
const MARGIN_RIGHT: u32 = 18;
/// Fill opacity of bands: light enough that lines drawn over them stay readable.
const BAND_ALPHA: f64 = 0.22;
/// Fraction of the data span added on each side of automatic axis ranges.
const PAD_FRACTION: f64 = 0.05;

/// How a [`Series`] is stroked.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LineStyle {
    #[default]
    Solid,
    Dashed,
    Dotted,
}

/// A polyline. Points are drawn in the given order; non-finite points break the line.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Series {
    /// Legend text; an empty name keeps the series out of the legend.
    pub name: String,
    pub points: Vec<(f64, f64)>,
    /// Index into [`PALETTE`] (taken modulo its length); `None` picks the next unused one.
    pub color: Option<usize>,
    pub style: LineStyle,
    /// Stroke width in pixels (0 is drawn as 1).
    pub width: u32,
}

impl Series {
    /// A solid, 2 px wide line with an automatic colour.
    pub fn line(name: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self {
            name: name.into(),
            points,
            color: None,
            style: LineStyle::Solid,
            width: 2,
        }
    }

    /// Like [`Series::line`] from separate x and y slices (extra elements of the longer are ignored).
    pub fn from_xy(name: impl Into<String>, xs: &[f64], ys: &[f64]) -> Self {
        Self::line(name, xs.iter().copied().zip(ys.iter().copied()).collect())
    }

    pub fn dashed(mut self) -> Self {
        self.style = LineStyle::Dashed;
        self
    }

    pub fn dotted(mut self) -> Self {
        self.style = LineStyle::Dotted;
        self
    }

    /// Fixes the colour to `PALETTE[index % PALETTE.len()]`.
    pub fn color(mut self, index: usize) -> Self {
        self.color = Some(index);
        self
    }

    pub fn width(mut self, width: u32) -> Self {
        self.width = width;
        self
    }
}

/// A shaded area between two curves sampled at the same x values (`lower[i].0 == upper[i].0`;
/// only the x of `lower` is used). Typical use: a tube or confidence band around a series.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Band {
    /// Legend text; an empty name keeps the band out of the legend.
    pub name: String,
    pub lower: Vec<(f64, f64)>,
    pub upper: Vec<(f64, f64)>,
    /// Index into [`PALETTE`]; `None` picks the next unused one.
    pub color: Option<usize>,
}

impl Band {
    pub fn new(name: impl Into<String>, lower: Vec<(f64, f64)>, upper: Vec<(f64, f64)>) -> Self {
        Self {
            name: name.into(),
            lower,
            upper,
            color: None,
        }
    }

    /// Band from one x slice and two y slices (truncated to the shortest).
    pub fn from_xy(name: impl Into<String>, xs: &[f64], lower: &[f64], upper: &[f64]) -> Self {
        let n = xs.len().min(lower.len()).min(upper.len());
        Self::new(
            name,
            (0..n).map(|i| (xs[i], lower[i])).collect(),
            (0..n).map(|i| (xs[i], upper[i])).collect(),
        )
    }

    /// Fixes the colour to `PALETTE[index % PALETTE.len()]`.
    pub fn color(mut self, index: usize) -> Self {
        self.color = Some(index);
        self
    }
}

/// One set of axes. Labels are printed as given, so put units in them (`"speed [m/s]"`).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Panel {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series>,
    pub bands: Vec<Band>,
    /// Fixed x range; `None` = all finite data plus 5 % padding.
    pub x_range: Option<(f64, f64)>,
    /// Fixed y range; `None` = finite data inside the x range plus 5 % padding.
    pub y_range: Option<(f64, f64)>,
}

impl Panel {
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
    ) -> Self {
        Self {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            ..Self::default()
        }
    }

    pub fn with_series(mut self, series: Series) -> Self {
        self.series.push(series);
        self
    }

    pub fn with_band(mut self, band: Band) -> Self {
        self.bands.push(band);
        self
    }

    pub fn with_x_range(mut self, lo: f64, hi: f64) -> Self {
        self.x_range = Some((lo, hi));
        self
    }

    pub fn with_y_range(mut self, lo: f64, hi: f64) -> Self {
        self.y_range = Some((lo, hi));
        self
    }
}

/// Panels laid out row by row in a grid of `columns` columns, under a title strip.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    pub title: String,
    pub panels: Vec<Panel>,
    pub columns: usize,
    /// Size of one panel in pixels (width, height).
    pub panel_size: (u32, u32),
}

impl Default for Figure {
    fn default() -> Self {
        Self::new("", 1)
    }
}

impl Figure {
    /// Empty figure with [`DEFAULT_PANEL_SIZE`] panels.
    pub fn new(title: impl Into<String>, columns: usize) -> Self {
        Self {
            title: title.into(),
            panels: Vec::new(),
            columns,
            panel_size: DEFAULT_PANEL_SIZE,
        }
    }

    pub fn with_panel(mut self, panel: Panel) -> Self {
        self.panels.push(panel);
        self
    }

    pub fn with_panel_size(mut self, width: u32, height: u32) -> Self {
        self.panel_size = (width, height);
        self
    }

    /// Output image size: `min(columns, panels)` panels wide, `ceil(panels / columns)` high,
    /// plus [`TITLE_HEIGHT`] when the title is not empty.
    pub fn pixel_size(&self) -> (u32, u32) {
        let (cols, rows) = self.grid();
        let title = if self.title.is_empty() {
            0
        } else {
            TITLE_HEIGHT
        };
        (
            self.panel_size.0.saturating_mul(cols as u32),
            self.panel_size
                .1
                .saturating_mul(rows as u32)
                .saturating_add(title),
        )
    }

    fn grid(&self) -> (usize, usize) {
        let n = self.panels.len();
        let cols = self.columns.clamp(1, n.max(1));
        (cols, n.div_ceil(cols))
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
    let result = (|| {
        {
            let root = BitMapBackend::new(&png, figure.pixel_size()).into_drawing_area();
            draw_figure(&root, figure, &prepared, true)?;
            root.present()
                .map_err(draw_err)
                .with_context(|| format!("writing {}", png.display()))?;
        }
        std::fs::write(&svg, &svg_text).with_context(|| format!("writing {}", svg.display()))
    })();
    if result.is_err() {
        // The bitmap backend also saves on drop after a failure: leave no partial output.
        let _ = std::fs::remove_file(&png);
        let _ = std::fs::remove_file(&svg);
    }
    result.map(|()| (png, svg))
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
        let root = BitMapBackend::with_buffer(&mut buf, size).into_drawing_area();
        draw_figure(&root, figure, &prepared, true)?;
        root.present().map_err(draw_err)?;
    }
    Ok((buf, size))
}

fn with_suffix(stem: &Path, suffix: &str) -> PathBuf {
    let mut s = stem.as_os_str().to_owned();
    s.push(suffix);
    PathBuf::from(s)
}

fn draw_svg(figure: &Figure, prepared: &[Prepared]) -> Result<String> {
    let mut text = String::new();
    {
        let root = SVGBackend::with_string(&mut text, figure.pixel_size()).into_drawing_area();
        draw_figure(&root, figure, prepared, false)?;
        root.present().map_err(draw_err)?;
    }
    Ok(text)
}

fn draw_err<E: std::error::Error + Send + Sync>(e: DrawingAreaErrorKind<E>) -> anyhow::Error {
    anyhow!("plot drawing failed: {e}")
}

/// Registers the embedded font once per process (plotters keeps a global font table).
fn ensure_font() -> Result<()> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        plotters::style::register_font(FONT_FAMILY, FontStyle::Normal, FONT_BYTES).is_ok()
    });
    ensure!(ok, "embedded font DejaVuSans.ttf could not be parsed");
    Ok(())
}

fn font(size: f64) -> FontDesc<'static> {
    FontDesc::new(FontFamily::SansSerif, size, FontStyle::Normal)
}

fn rgb(index: usize) -> RGBColor {
    let (r, g, b) = PALETTE[index % PALETTE.len()];
    RGBColor(r, g, b)
}

// ---------------------------------------------------------------------------------------
// Text. plotters 0.3.7 rasterises ab_glyph text at the pen position and drops each glyph's
// left side bearing (it ignores `px_bounds().min.x`), so PNG text comes out unevenly spaced
// ("T rain", "Tub e"). For the PNG, strings are therefore drawn glyph by glyph at positions
// computed from the font's metrics; the SVG keeps whole `<text>` elements.
// ---------------------------------------------------------------------------------------

/// Size, anchor and direction of a text; `vertical` runs bottom to top (y-axis label).
#[derive(Clone, Copy)]
struct TextSpec {
    size: f64,
    h: HPos,
    v: VPos,
    vertical: bool,
}

impl TextSpec {
    fn new(size: f64, h: HPos, v: VPos) -> Self {
        Self {
            size,
            h,
            v,
            vertical: false,
        }
    }
}

fn be16(d: &[u8], off: usize) -> Option<u16> {
    let b = d.get(off..off.checked_add(2)?)?;
    Some(u16::from_be_bytes([b[0], b[1]]))
}

fn be32(d: &[u8], off: usize) -> Option<u32> {
    let b = d.get(off..off.checked_add(4)?)?;
    Some(u32::from_be_bytes([b[0], b[1], b[2], b[3]]))
}

/// The pieces of the TrueType tables needed for side bearings: `cmap` (format 4) and `hmtx`.
struct GlyphTable {
    data: &'static [u8],
    cmap4: usize,
    hmtx: usize,
    num_hmetrics: usize,
    /// ascent − descent in font units: ab_glyph scales so that this equals the font size.
    height_units: f64,
}

impl GlyphTable {
    fn parse(data: &'static [u8]) -> Option<Self> {
        let num_tables = usize::from(be16(data, 4)?);
        let table = |tag: &[u8; 4]| {
            (0..num_tables).find_map(|i| {
                let rec = 12 + 16 * i;
                if data.get(rec..rec + 4)? == tag {
                    be32(data, rec + 8).map(|o| o as usize)
                } else {
                    None
                }
            })
        };
        let (hhea, hmtx, cmap) = (table(b"hhea")?, table(b"hmtx")?, table(b"cmap")?);
        let ascent = f64::from(be16(data, hhea + 4)? as i16);
        let descent = f64::from(be16(data, hhea + 6)? as i16);
        let num_hmetrics = usize::from(be16(data, hhea + 34)?);
        let cmap4 = (0..usize::from(be16(data, cmap + 2)?)).find_map(|i| {
            let rec = cmap + 4 + 8 * i;
            let (platform, encoding) = (be16(data, rec)?, be16(data, rec + 2)?);
            let off = cmap + be32(data, rec + 4)? as usize;
            let unicode = platform == 0 || (platform == 3 && encoding == 1);
            (unicode && be16(data, off)? == 4).then_some(off)
        })?;
        let t = Self {
            data,
            cmap4,
            hmtx,
            num_hmetrics,
            height_units: ascent - descent,
        };
        (num_hmetrics > 0 && t.height_units > 0.0).then_some(t)
    }

    fn glyph(&self, c: char) -> Option<u16> {
        let c = u16::try_from(u32::from(c)).ok()?;
        let (d, t) = (self.data, self.cmap4);
        let seg_x2 = usize::from(be16(d, t + 6)?);
        let ends = t + 14;
        let starts = ends + seg_x2 + 2;
        let deltas = starts + seg_x2;
        let ranges = deltas + seg_x2;
        for i in (0..seg_x2).step_by(2) {
            if be16(d, ends + i)? < c {
                continue;
            }
            let start = be16(d, starts + i)?;
            if start > c {
                return None;
            }
            let delta = be16(d, deltas + i)?;
            let range = usize::from(be16(d, ranges + i)?);
            if range == 0 {
                return Some(c.wrapping_add(delta));
            }
            let g = be16(d, ranges + i + range + 2 * usize::from(c - start))?;
            return (g != 0).then(|| g.wrapping_add(delta));
        }
        None
    }

    /// (advance, left side bearing) in font units.
    fn h_metrics(&self, c: char) -> Option<(f64, f64)> {
        let g = usize::from(self.glyph(c).unwrap_or(0));
        let last = self.num_hmetrics - 1;
        let adv = be16(self.data, self.hmtx + 4 * g.min(last))?;
        let lsb_off = if g < self.num_hmetrics {
            self.hmtx + 4 * g + 2
        } else {
            self.hmtx + 4 * self.num_hmetrics + 2 * (g - self.num_hmetrics)
        };
        let lsb = be16(self.data, lsb_off)? as i16;
        Some((f64::from(adv), f64::from(lsb)))
    }
}

/// Parsed once; `None` (plain plotters text) if the tables cannot be read or do not agree
/// with plotters' own layout, so a different font can never produce garbled positions.
fn glyph_table() -> Option<&'static GlyphTable> {
    static TABLE: OnceLock<Option<GlyphTable>> = OnceLock::new();
    TABLE
        .get_or_init(|| {
            let t = GlyphTable::parse(FONT_BYTES)?;
            let probe = font(t.height_units);
            let agrees = "MaT1g".chars().all(|c| {
                let w = probe.box_size(&c.to_string()).ok().map(|b| f64::from(b.0));
                w.is_some() && w == t.h_metrics(c).map(|m| m.0)
            });
            agrees.then_some(t)
        })
        .as_ref()
}

/// A laid-out glyph: character, pen position and side bearing, both in pixels.
type Glyph = (char, f64, f64);

/// Glyph positions and total advance of `text` at `size` px. Advances and kerning come
/// from plotters at a size where one pixel is one font unit (exact integers), the side
/// bearings from `hmtx`.
fn layout(text: &str, size: f64) -> Option<(Vec<Glyph>, f64)> {
    let t = glyph_table()?;
    let probe = font(t.height_units);
    let width = |s: &str| probe.box_size(s).ok().map(|b| f64::from(b.0));
    let scale = size / t.height_units;
    let mut glyphs = Vec::with_capacity(text.len());
    let mut pen = 0.0;
    let mut prev: Option<(char, f64)> = None;
    let mut buf = [0u8; 4];
    for c in text.chars() {
        let adv = width(c.encode_utf8(&mut buf))?;
        if let Some((p, p_adv)) = prev {
            pen += width(&format!("{p}{c}"))? - p_adv - adv;
        }
        let lsb = t.h_metrics(c)?.1;
        glyphs.push((c, pen * scale, lsb * scale));
        pen += adv;
        prev = Some((c, adv));
    }
    Some((glyphs, pen * scale))
}

/// Width and height of a text as it will be drawn in the PNG.
fn text_size(text: &str, size: f64) -> Result<(u32, u32)> {
    let height = (size / 1.24) as u32; // plotters' ab_glyph layout height
    if let Some((_, w)) = layout(text, size) {
        return Ok((w.ceil() as u32, height));
    }
    font(size)
        .box_size(text)
        .map_err(|e| anyhow!("font layout failed: {e}"))
}

fn put_text<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    text: &str,
    (x, y): (i32, i32),
    spec: TextSpec,
    color: &RGBColor,
    raster: bool,
) -> Result<()> {
    if text.is_empty() {
        return Ok(());
    }
    let mut style = TextStyle::from(font(spec.size)).color(color);
    if spec.vertical {
        style = style.transform(FontTransform::Rotate270);
    }
    let laid = if raster {
        layout(text, spec.size)
    } else {
        None
    };
    let Some((glyphs, width)) = laid else {
        let style = style.pos(Pos::new(spec.h, spec.v));
        return area.draw_text(text, &style, (x, y)).map_err(draw_err);
    };
    // Same anchoring arithmetic as plotters' default text drawing.
    let height = (spec.size / 1.24) as i32;
    let dx = match spec.h {
        HPos::Left => 0.0,
        HPos::Center => -width / 2.0,
        HPos::Right => -width,
    };
    let dy = match spec.v {
        VPos::Top => 0,
        VPos::Center => -height / 2,
        VPos::Bottom => -height,
    };
    let style = style.pos(Pos::new(HPos::Left, VPos::Top));
    let mut buf = [0u8; 4];
    for (c, pen, lsb) in glyphs {
        if c.is_whitespace() {
            continue;
        }
        // plotters puts the glyph's bitmap where its bounding box should start.
        let ox = (dx + pen).round() as i32 + lsb.floor() as i32;
        let pos = if spec.vertical {
            (x + dy, y - ox)
        } else {
            (x + ox, y + dy)
        };
        area.draw_text(c.encode_utf8(&mut buf), &style, pos)
            .map_err(draw_err)?;
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------
// Preparation: validation, ranges, layout, clipping and downsampling (backend independent).
// ---------------------------------------------------------------------------------------

type Pt = (f64, f64);
/// Band sample: (x, lower, upper).
type BandPt = (f64, f64, f64);

struct PreparedSeries {
    color: RGBColor,
    style: LineStyle,
    width: u32,
    runs: Vec<Vec<Pt>>,
}

struct PreparedBand {
    color: RGBColor,
    runs: Vec<Vec<BandPt>>,
}

enum LegendKind {
    Line {
        color: RGBColor,
        style: LineStyle,
        width: u32,
    },
    Patch {
        color: RGBColor,
    },
}

struct Prepared {
    x: (f64, f64),
    y: (f64, f64),
    x_ticks: usize,
    y_ticks: usize,
    x_fmt: TickFormat,
    y_fmt: TickFormat,
    x_area: u32,
    y_area: u32,
    caption_h: u32,
    tick_h: u32,
    series: Vec<PreparedSeries>,
    bands: Vec<PreparedBand>,
    legend: Vec<(String, LegendKind)>,
}

fn prepare(figure: &Figure) -> Result<Vec<Prepared>> {
    ensure_font()?;
    ensure!(!figure.panels.is_empty(), "figure has no panels");
    ensure!(figure.columns >= 1, "figure needs at least one column");
    let (w, h) = figure.panel_size;
    ensure!(
        w >= MIN_PANEL_SIZE.0 && h >= MIN_PANEL_SIZE.1,
        "panel size {w}x{h} is below the minimum {}x{}",
        MIN_PANEL_SIZE.0,
        MIN_PANEL_SIZE.1
    );
    let (fw, fh) = figure.pixel_size();
    ensure!(
        (fw as u64) * (fh as u64) <= 100_000_000,
        "figure of {fw}x{fh} pixels is too large"
    );
    figure
        .panels
        .iter()
        .enumerate()
        .map(|(i, p)| {
            prepare_panel(p, figure.panel_size)
                .with_context(|| format!("panel {} ({:?})", i + 1, p.title))
        })
        .collect()
}

fn prepare_panel(panel: &Panel, (pw, ph): (u32, u32)) -> Result<Prepared> {
    ensure!(
        !panel.series.is_empty() || !panel.bands.is_empty(),
        "panel has no series and no bands"
    );
    for b in &panel.bands {
        ensure!(
            b.lower.len() == b.upper.len(),
            "band {:?}: lower has {} points, upper {}",
            b.name,
            b.lower.len(),
            b.upper.len()
        );
    }
    let band_pts: Vec<Vec<BandPt>> = panel
        .bands
        .iter()
        .map(|b| {
            b.lower
                .iter()
                .zip(&b.upper)
                .map(|(l, u)| (l.0, l.1, u.1))
                .collect()
        })
        .collect();

    // x range: fixed, or from every finite point.
    let x = match panel.x_range {
        Some(r) => check_range(r, "x_range")?,
        None => {
            let xs = panel
                .series
                .iter()
                .flat_map(|s| s.points.iter().filter(|p| finite(p)).map(|p| p.0))
                .chain(
                    band_pts
                        .iter()
                        .flatten()
                        .filter(|p| finite3(p))
                        .map(|p| p.0),
                );
            auto_range(xs).ok_or_else(|| anyhow!("panel has no finite data"))?
        }
    };
    // y range: fixed, or from finite points inside the x range (all finite points if none are).
    let y = match panel.y_range {
        Some(r) => check_range(r, "y_range")?,
        None => {
            let ys = |in_x: bool| {
                let inside = move |px: f64| !in_x || (px >= x.0 && px <= x.1);
                panel
                    .series
                    .iter()
                    .flat_map(|s| s.points.iter())
                    .filter(move |p| finite(p) && inside(p.0))
                    .map(|p| p.1)
                    .chain(
                        band_pts
                            .iter()
                            .flatten()
                            .filter(move |p| finite3(p) && inside(p.0))
                            .flat_map(|p| [p.1, p.2]),
                    )
                    .collect::<Vec<_>>()
            };
            auto_range(ys(true).into_iter())
                .or_else(|| auto_range(ys(false).into_iter()))
                .ok_or_else(|| anyhow!("panel has no finite data"))?
        }
    };
    ensure!(
        (x.1 - x.0).is_finite() && (y.1 - y.0).is_finite(),
        "data range too large to plot: x {x:?}, y {y:?}"
    );
    let any_finite = panel.series.iter().any(|s| s.points.iter().any(finite))
        || band_pts.iter().flatten().any(finite3);
    ensure!(any_finite, "panel has no finite data");

    // Layout: tick labels are measured so the label areas fit them exactly.
    let caption_h = if panel.title.is_empty() {
        0
    } else {
        text_size(&panel.title, CAPTION_FONT)?.1 + 12
    };
    let desc_h = if panel.y_label.is_empty() {
        0
    } else {
        text_size("Ag", DESC_FONT)?.1 + 8
    };
    let x_desc_h = if panel.x_label.is_empty() {
        0
    } else {
        text_size("Ag", DESC_FONT)?.1 + 8
    };
    let tick_h = text_size("0", TICK_FONT)?.1;
    let y_ticks = ((ph.saturating_sub(caption_h + 60)) / 45).clamp(3, 11) as usize;
    let y_fmt = TickFormat::for_range(y, y_ticks);
    let mut max_label_w = 0;
    for v in RangedCoordf64::from(y.0..y.1).key_points(y_ticks) {
        max_label_w = max_label_w.max(text_size(&y_fmt.format(v), TICK_FONT)?.0);
    }
    let y_area = 4 + desc_h + max_label_w + TICK_SIZE as u32 + 6;
    let x_area = TICK_SIZE as u32 + 3 + tick_h + x_desc_h + 6;
    let plot_w = pw.saturating_sub(y_area + MARGIN + MARGIN_RIGHT).max(20);
    let x_ticks = (plot_w / 100).clamp(2, 11) as usize;
    let x_fmt = TickFormat::for_range(x, x_ticks);
    let buckets = plot_w as usize;

    // Colours: explicit indices are reserved first, then `None` takes the lowest free index.
    let mut used = [false; PALETTE.len()];
    for c in panel
        .series
        .iter()
        .map(|s| s.color)
        .chain(panel.bands.iter().map(|b| b.color))
        .flatten()
    {
        used[c % PALETTE.len()] = true;
    }
    let mut auto = 0usize;
    let mut next_color = |explicit: Option<usize>| -> RGBColor {
        if let Some(c) = explicit {
            return rgb(c);
        }
        let idx = match used.iter().position(|u| !u) {
            Some(i) => {
                used[i] = true;
                i
            }
            None => {
                auto += 1;
                auto - 1
            }
        };
        rgb(idx)
    };

    let mut legend = Vec::new();
    let mut series = Vec::new();
    for s in &panel.series {
        let color = next_color(s.color);
        let width = s.width.max(1);
        let runs = split_finite(&s.points, finite)
            .iter()
            .flat_map(|r| clip_polyline(r, x, y))
            .map(|r| downsample(&r, x, buckets))
            .collect();
        if !s.name.is_empty() {
            legend.push((
                s.name.clone(),
                LegendKind::Line {
                    color,
                    style: s.style,
                    width,
                },
            ));
        }
        series.push(PreparedSeries {
            color,
            style: s.style,
            width,
            runs,
        });
    }
    let mut bands = Vec::new();
    for (b, pts) in panel.bands.iter().zip(&band_pts) {
        let color = next_color(b.color);
        let runs = split_finite(pts, finite3)
            .iter()
            .flat_map(|r| clip_band(r, x, y))
            .map(|r| downsample_band(&r, x, buckets))
            .filter(|r| r.len() >= 2)
            .collect();
        if !b.name.is_empty() {
            legend.push((b.name.clone(), LegendKind::Patch { color }));
        }
        bands.push(PreparedBand { color, runs });
    }
    Ok(Prepared {
        x,
        y,
        x_ticks,
        y_ticks,
        x_fmt,
        y_fmt,
        x_area,
        y_area,
        caption_h,
        tick_h,
        series,
        bands,
        legend,
    })
}

fn finite(p: &Pt) -> bool {
    p.0.is_finite() && p.1.is_finite()
}

fn finite3(p: &BandPt) -> bool {
    p.0.is_finite() && p.1.is_finite() && p.2.is_finite()
}

fn check_range((lo, hi): (f64, f64), what: &str) -> Result<(f64, f64)> {
    ensure!(
        lo.is_finite() && hi.is_finite() && lo < hi,
        "{what} ({lo}, {hi}) must be finite with lo < hi"
    );
    Ok((lo, hi))
}

/// Min/max of finite values plus padding; constant data gets a symmetric ±10 % (±1 at zero)
/// window so it still has a visible, labelled axis. `None` if there are no values.
fn auto_range(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold(None, |acc: Option<(f64, f64)>, v| match acc {
            None => Some((v, v)),
            Some((a, b)) => Some((a.min(v), b.max(v))),
        })?;
    let span = hi - lo;
    let scale = lo.abs().max(hi.abs());
    let (lo, hi) = if span <= scale * 1e-12 {
        let mid = 0.5 * (lo + hi);
        let pad = if mid == 0.0 { 1.0 } else { mid.abs() * 0.1 };
        (mid - pad, mid + pad)
    } else {
        (lo - span * PAD_FRACTION, hi + span * PAD_FRACTION)
    };
    // Spans near f64::MAX overflow; fall back to the unpadded limits.
    if lo.is_finite() && hi.is_finite() && lo < hi {
        Some((lo, hi))
    } else {
        Some((lo.max(f64::MIN), hi.min(f64::MAX))).filter(|(a, b)| a < b)
    }
}

/// Splits a point list into maximal runs of points accepted by `ok`.
fn split_finite<P: Copy>(points: &[P], ok: impl Fn(&P) -> bool) -> Vec<Vec<P>> {
    points
        .split(|p| !ok(p))
        .filter(|r| !r.is_empty())
        .map(|r| r.to_vec())
        .collect()
}

/// Liang–Barsky: parameter interval of segment a→b inside the rectangle, if any.
fn clip_t(a: Pt, b: Pt, x: (f64, f64), y: (f64, f64)) -> Option<(f64, f64)> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let mut t0 = 0.0f64;
    let mut t1 = 1.0f64;
    for (p, q) in [
        (-dx, a.0 - x.0),
        (dx, x.1 - a.0),
        (-dy, a.1 - y.0),
        (dy, y.1 - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                if r > t1 {
                    return None;
                }
                t0 = t0.max(r);
            } else {
                if r < t0 {
                    return None;
                }
                t1 = t1.min(r);
            }
        }
    }
    Some((t0, t1))
}

/// Generic run clipper: keeps the parts of a polyline inside the view, splitting where it
/// leaves and re-enters, with exact boundary points interpolated.
fn clip_runs<P: Copy>(
    pts: &[P],
    inside: impl Fn(&P) -> bool,
    t_range: impl Fn(&P, &P) -> Option<(f64, f64)>,
    lerp: impl Fn(&P, &P, f64) -> P,
) -> Vec<Vec<P>> {
    if pts.len() == 1 {
        return if inside(&pts[0]) {
            vec![pts.to_vec()]
        } else {
            Vec::new()
        };
    }
    let mut runs = Vec::new();
    let mut cur: Vec<P> = Vec::new();
    for w in pts.windows(2) {
        match t_range(&w[0], &w[1]) {
            None => {
                if !cur.is_empty() {
                    runs.push(std::mem::take(&mut cur));
                }
            }
            Some((t0, t1)) => {
                if t0 > 0.0 || cur.is_empty() {
                    if !cur.is_empty() {
                        runs.push(std::mem::take(&mut cur));
                    }
                    cur.push(if t0 > 0.0 {
                        lerp(&w[0], &w[1], t0)
                    } else {
                        w[0]
                    });
                }
                cur.push(if t1 < 1.0 {
                    lerp(&w[0], &w[1], t1)
                } else {
                    w[1]
                });
                if t1 < 1.0 {
                    runs.push(std::mem::take(&mut cur));
                }
            }
        }
    }
    if !cur.is_empty() {
        runs.push(cur);
    }
    runs
}

fn clip_polyline(pts: &[Pt], x: (f64, f64), y: (f64, f64)) -> Vec<Vec<Pt>> {
    clip_runs(
        pts,
        |p| p.0 >= x.0 && p.0 <= x.1 && p.1 >= y.0 && p.1 <= y.1,
        |a, b| clip_t(*a, *b, x, y),
        |a, b, t| (a.0 + (b.0 - a.0) * t, a.1 + (b.1 - a.1) * t),
    )
}

/// Bands are clipped in x by interpolation and then clamped in y, which is exact for the
/// area between two curves intersected with a horizontal strip.
fn clip_band(pts: &[BandPt], x: (f64, f64), y: (f64, f64)) -> Vec<Vec<BandPt>> {
    let runs = clip_runs(
        pts,
        |p| p.0 >= x.0 && p.0 <= x.1,
        |a, b| clip_t((a.0, 0.0), (b.0, 0.0), x, (-1.0, 1.0)),
        |a, b, t| {
            (
                a.0 + (b.0 - a.0) * t,
                a.1 + (b.1 - a.1) * t,
                a.2 + (b.2 - a.2) * t,
            )
        },
    );
    runs.into_iter()
        .map(|r| {
            r.into_iter()
                .map(|(px, lo, hi)| (px, lo.clamp(y.0, y.1), hi.clamp(y.0, y.1)))
                .collect()
        })
        .collect()
}

fn is_x_sorted<P>(pts: &[P], x: impl Fn(&P) -> f64) -> bool {
    pts.windows(2).all(|w| x(&w[0]) <= x(&w[1]))
}

/// M4 downsampling: for x-sorted data, keep the first, lowest, highest and last point of
/// each pixel column (in original order), which is visually lossless for a line plot.
/// Unsorted data (e.g. phase portraits) is reduced per index chunk, keeping the x and y
/// extremes. Short series are returned unchanged.
fn downsample(pts: &[Pt], x: (f64, f64), buckets: usize) -> Vec<Pt> {
    let buckets = buckets.max(1);
    if pts.len() <= 4 * buckets {
        return pts.to_vec();
    }
    let mut out = Vec::with_capacity(6 * buckets + 6);
    let mut emit = |chunk: &[Pt], with_x: bool| {
        let mut idx = [0, 0, 0, 0, 0, chunk.len() - 1];
        for (i, p) in chunk.iter().enumerate() {
            if p.1 < chunk[idx[1]].1 {
                idx[1] = i;
            }
            if p.1 > chunk[idx[2]].1 {
                idx[2] = i;
            }
            if with_x && p.0 < chunk[idx[3]].0 {
                idx[3] = i;
            }
            if with_x && p.0 > chunk[idx[4]].0 {
                idx[4] = i;
            }
        }
        idx.sort_unstable();
        let mut last = usize::MAX;
        for i in idx {
            if i != last {
                out.push(chunk[i]);
                last = i;
            }
        }
    };
    if is_x_sorted(pts, |p| p.0) {
        let bucket = column_fn(x, buckets);
        let mut start = 0;
        while start < pts.len() {
            let b = bucket(pts[start].0);
            let mut end = start + 1;
            while end < pts.len() && bucket(pts[end].0) == b {
                end += 1;
            }
            emit(&pts[start..end], false);
            start = end;
        }
    } else {
        for chunk in pts.chunks(pts.len().div_ceil(2 * buckets)) {
            emit(chunk, true);
        }
    }
    out
}

/// Pixel column of an x value, for bucketing.
fn column_fn(x: (f64, f64), buckets: usize) -> impl Fn(f64) -> usize {
    let scale = buckets as f64 / (x.1 - x.0);
    move |v: f64| (((v - x.0) * scale).floor().max(0.0) as usize).min(buckets - 1)
}

/// Band envelope per pixel column: lowest lower and highest upper value, at the column's
/// first and last x, so the shaded area never shrinks. Unsorted bands are left alone.
fn downsample_band(pts: &[BandPt], x: (f64, f64), buckets: usize) -> Vec<BandPt> {
    let buckets = buckets.max(1);
    if pts.len() <= 4 * buckets || !is_x_sorted(pts, |p| p.0) {
        return pts.to_vec();
    }
    let bucket = column_fn(x, buckets);
    let mut out = Vec::with_capacity(2 * buckets + 2);
    let mut start = 0;
    while start < pts.len() {
        let b = bucket(pts[start].0);
        let mut end = start;
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        while end < pts.len() && bucket(pts[end].0) == b {
            lo = lo.min(pts[end].1);
            hi = hi.max(pts[end].2);
            end += 1;
        }
        out.push((pts[start].0, lo, hi));
        if end - 1 > start {
            out.push((pts[end - 1].0, lo, hi));
        }
        start = end;
    }
    out
}

/// Tick label format chosen once per axis: the fewest decimals that represent every tick,
/// switching to scientific notation for very large or very small magnitudes.
#[derive(Debug, Clone, Copy, PartialEq)]
struct TickFormat {
    scientific: bool,
    precision: usize,
    /// Tick spacing; values much smaller than it are printed as 0 (key points can carry
    /// rounding noise such as -2e-21).
    step: f64,
}

impl TickFormat {
    fn for_range((lo, hi): (f64, f64), n: usize) -> Self {
        let ticks = RangedCoordf64::from(lo..hi).key_points(n);
        let step = ticks
            .windows(2)
            .map(|w| (w[1] - w[0]).abs())
            .fold(f64::INFINITY, f64::min);
        let step = if step.is_finite() && step > 0.0 {
            step
        } else {
            (hi - lo).abs().max(f64::MIN_POSITIVE)
        };
        let mag = ticks.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let scientific = mag >= 1e6 || (mag > 0.0 && mag < 1e-3);
        let tol = step * 1e-6;
        let precision = (0..=12)
            .find(|&p| {
                let f = Self {
                    scientific,
                    precision: p,
                    step,
                };
                ticks.iter().all(|&v| {
                    f.format(v)
                        .parse::<f64>()
                        .map(|r| (r - v).abs() <= tol)
                        .unwrap_or(false)
                })
            })
            .unwrap_or(6);
        Self {
            scientific,
            precision,
            step,
        }
    }

    fn format(&self, v: f64) -> String {
        if v == 0.0 || v.abs() < self.step * 1e-6 {
            return if self.scientific || self.precision == 0 {
                "0".to_string()
            } else {
                format!("{:.*}", self.precision, 0.0)
            };
        }
        let s = if self.scientific {
            format!("{:.*e}", self.precision, v)
        } else {
            format!("{:.*}", self.precision, v)
        };
        // "-0.0" reads like a bug on an axis.
        if s.starts_with('-') && s[1..].chars().all(|c| c == '0' || c == '.') {
            s[1..].to_string()
        } else {
            s
        }
    }
}

// ---------------------------------------------------------------------------------------
// Drawing (generic over the PNG and SVG backends so both show exactly the same thing).
// ---------------------------------------------------------------------------------------

/// `raster` selects the pixel-exact line and text drawing used for the PNG.
fn draw_figure<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    figure: &Figure,
    prepared: &[Prepared],
    raster: bool,
) -> Result<()> {
    root.fill(&WHITE).map_err(draw_err)?;
    let body = if figure.title.is_empty() {
        root.clone()
    } else {
        let (top, body) = root.split_vertically(TITLE_HEIGHT);
        let (w, h) = top.dim_in_pixel();
        let spec = TextSpec::new(TITLE_FONT, HPos::Center, VPos::Center);
        put_text(
            &top,
            &figure.title,
            (w as i32 / 2, h as i32 / 2 + 2),
            spec,
            &BLACK,
            raster,
        )?;
        body
    };
    let (cols, rows) = figure.grid();
    let cells = body.split_evenly((rows, cols));
    for ((panel, prep), cell) in figure.panels.iter().zip(prepared).zip(&cells) {
        draw_panel(cell, panel, prep, raster)?;
    }
    Ok(())
}

type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

fn draw_panel<DB: DrawingBackend>(
    cell: &DrawingArea<DB, Shift>,
    panel: &Panel,
    p: &Prepared,
    raster: bool,
) -> Result<()> {
    let mut chart = ChartBuilder::on(cell)
        .margin(MARGIN)
        .margin_right(MARGIN_RIGHT)
        .margin_top(MARGIN + p.caption_h)
        .x_label_area_size(p.x_area)
        .y_label_area_size(p.y_area)
        .build_cartesian_2d(p.x.0..p.x.1, p.y.0..p.y.1)
        .map_err(draw_err)?;
    // Only the grid comes from plotters; axes, ticks and labels are drawn below so that
    // their text goes through `put_text`.
    chart
        .configure_mesh()
        .x_labels(p.x_ticks)
        .y_labels(p.y_ticks)
        .max_light_lines(4)
        .bold_line_style(BLACK.mix(0.12))
        .light_line_style(BLACK.mix(0.04))
        .disable_x_axis()
        .disable_y_axis()
        .draw()
        .map_err(draw_err)?;

    // Bands first so that lines stay on top of the shading.
    for b in &p.bands {
        for run in &b.runs {
            let mut poly: Vec<Pt> = run.iter().map(|q| (q.0, q.1)).collect();
            poly.extend(run.iter().rev().map(|q| (q.0, q.2)));
            let area = chart.plotting_area();
            area.draw(&Polygon::new(poly, b.color.mix(BAND_ALPHA).filled()))
                .map_err(draw_err)?;
            let edge = b.color.mix(0.45).stroke_width(1);
            let lower: Vec<Pt> = run.iter().map(|q| (q.0, q.1)).collect();
            let upper: Vec<Pt> = run.iter().map(|q| (q.0, q.2)).collect();
            area.draw(&PathElement::new(lower, edge))
                .map_err(draw_err)?;
            area.draw(&PathElement::new(upper, edge))
                .map_err(draw_err)?;
        }
    }
    let plot_px = chart.plotting_area().strip_coord_spec();
    let base = chart.plotting_area().get_base_pixel();
    let to_px = |q: &Pt| {
        let c = chart.backend_coord(q);
        (c.0 - base.0, c.1 - base.1)
    };
    for s in &p.series {
        for run in &s.runs {
            if raster {
                draw_run_raster(&plot_px, run.iter().map(to_px), s)?;
            } else {
                draw_run_vector(&chart, run, s)?;
            }
        }
    }
    draw_axes(cell, &chart, panel, p, raster)?;
    draw_legend(&plot_px, p, raster)
}

/// Left and bottom axis lines, outward ticks at plotters' grid positions, tick labels,
/// axis labels and the panel title.
fn draw_axes<DB: DrawingBackend>(
    cell: &DrawingArea<DB, Shift>,
    chart: &Chart<'_, DB>,
    panel: &Panel,
    p: &Prepared,
    raster: bool,
) -> Result<()> {
    let base = cell.get_base_pixel();
    let at = |x: f64, y: f64| {
        let c = chart.backend_coord(&(x, y));
        (c.0 - base.0, c.1 - base.1)
    };
    let (x0, y0) = at(p.x.0, p.y.0);
    let (x1, y1) = at(p.x.1, p.y.1);
    let axis = BLACK.mix(0.7).stroke_width(1);
    cell.draw(&PathElement::new(vec![(x0, y1), (x0, y0), (x1, y0)], axis))
        .map_err(draw_err)?;

    let tick_spec = TextSpec::new(TICK_FONT, HPos::Center, VPos::Top);
    for v in RangedCoordf64::from(p.x.0..p.x.1).key_points(p.x_ticks) {
        let x = at(v, p.y.0).0;
        cell.draw(&PathElement::new(vec![(x, y0), (x, y0 + TICK_SIZE)], axis))
            .map_err(draw_err)?;
        let label = p.x_fmt.format(v);
        put_text(
            cell,
            &label,
            (x, y0 + TICK_SIZE + 3),
            tick_spec,
            &BLACK,
            raster,
        )?;
    }
    let tick_spec = TextSpec::new(TICK_FONT, HPos::Right, VPos::Center);
    for v in RangedCoordf64::from(p.y.0..p.y.1).key_points(p.y_ticks) {
        let y = at(p.x.0, v).1;
        cell.draw(&PathElement::new(vec![(x0 - TICK_SIZE, y), (x0, y)], axis))
            .map_err(draw_err)?;
        let label = p.y_fmt.format(v);
        put_text(
            cell,
            &label,
            (x0 - TICK_SIZE - 4, y),
            tick_spec,
            &BLACK,
            raster,
        )?;
    }

    let desc = TextSpec::new(DESC_FONT, HPos::Center, VPos::Top);
    let x_desc_y = y0 + TICK_SIZE + 3 + p.tick_h as i32 + 8;
    put_text(
        cell,
        &panel.x_label,
        ((x0 + x1) / 2, x_desc_y),
        desc,
        &BLACK,
        raster,
    )?;
    let y_desc = TextSpec {
        vertical: true,
        ..desc
    };
    put_text(
        cell,
        &panel.y_label,
        (MARGIN as i32 + 2, (y0 + y1) / 2),
        y_desc,
        &BLACK,
        raster,
    )?;
    let caption = TextSpec::new(CAPTION_FONT, HPos::Center, VPos::Center);
    put_text(
        cell,
        &panel.title,
        ((x0 + x1) / 2, MARGIN as i32 + p.caption_h as i32 / 2),
        caption,
        &BLACK,
        raster,
    )
}

/// An isolated point would be invisible as a line, so it is marked with a dot.
fn dot_radius(width: u32) -> u32 {
    width + 1
}

/// SVG: one polyline (or one per dash) in data coordinates; the viewer does the stroking.
fn draw_run_vector<DB: DrawingBackend>(
    chart: &Chart<'_, DB>,
    run: &[Pt],
    s: &PreparedSeries,
) -> Result<()> {
    let area = chart.plotting_area();
    if run.len() == 1 {
        return area
            .draw(&Circle::new(run[0], dot_radius(s.width), s.color.filled()))
            .map_err(draw_err);
    }
    let style = s.color.stroke_width(s.width);
    match dash_pattern(s.style, s.width) {
        None => area.draw(&PathElement::new(run.to_vec(), style)),
        Some((on, off)) => area.draw(&DashedPathElement::new(
            run.iter().copied(),
            on as i32,
            off as i32,
            style,
        )),
    }
    .map_err(draw_err)
}

/// PNG: plotters fills a thick polyline as a single polygon, which leaves holes where the
/// path doubles back (exactly what min/max envelopes of dense data do) and breaks on
/// repeated pixels. So lines are deduplicated and dashed in pixel space here, and strokes
/// wider than 1 px are drawn segment by segment (each a simple quad) with round joins.
fn draw_run_raster<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    pixels: impl Iterator<Item = (i32, i32)>,
    s: &PreparedSeries,
) -> Result<()> {
    let mut pix: Vec<(i32, i32)> = Vec::new();
    for c in pixels {
        if pix.last() != Some(&c) {
            pix.push(c);
        }
    }
    if pix.len() == 1 {
        return area
            .draw(&Circle::new(pix[0], dot_radius(s.width), s.color.filled()))
            .map_err(draw_err);
    }
    let pieces = match dash_pattern(s.style, s.width) {
        None => vec![pix],
        Some((on, off)) => dash_pieces(&pix, on, off),
    };
    let style = s.color.stroke_width(s.width);
    let join = s.color.filled();
    let r = s.width / 2;
    for piece in &pieces {
        if s.width == 1 {
            area.draw(&PathElement::new(piece.clone(), style))
                .map_err(draw_err)?;
            continue;
        }
        for (i, w) in piece.windows(2).enumerate() {
            area.draw(&PathElement::new(vec![w[0], w[1]], style))
                .map_err(draw_err)?;
            if i > 0 && s.width >= 3 {
                area.draw(&Circle::new(w[0], r, join)).map_err(draw_err)?;
            }
        }
    }
    Ok(())
}

/// Cuts a pixel polyline into dashes of `on` pixels separated by `off` pixels, carrying
/// the pattern across vertices; repeated pixels inside a dash are dropped.
fn dash_pieces(pts: &[(i32, i32)], on: u32, off: u32) -> Vec<Vec<(i32, i32)>> {
    let (on, off) = (f64::from(on.max(1)), f64::from(off.max(1)));
    let round = |p: (f64, f64)| (p.0.round() as i32, p.1.round() as i32);
    let mut pieces = Vec::new();
    let mut cur = vec![pts[0]];
    let mut drawing = true;
    let mut left = on;
    for w in pts.windows(2) {
        let a = (f64::from(w[0].0), f64::from(w[0].1));
        let b = (f64::from(w[1].0), f64::from(w[1].1));
        let len = (b.0 - a.0).hypot(b.1 - a.1);
        let mut done = 0.0;
        while len - done >= left {
            done += left;
            let q = round((
                a.0 + (b.0 - a.0) * done / len,
                a.1 + (b.1 - a.1) * done / len,
            ));
            if drawing {
                if cur.last() != Some(&q) {
                    cur.push(q);
                }
                pieces.push(std::mem::take(&mut cur));
                left = off;
            } else {
                cur = vec![q];
                left = on;
            }
            drawing = !drawing;
        }
        left -= len - done;
        if drawing && cur.last() != Some(&w[1]) {
            cur.push(w[1]);
        }
    }
    if drawing {
        pieces.push(cur);
    }
    pieces.retain(|p| p.len() >= 2);
    pieces
}

/// Dash and gap length in pixels, scaled with the stroke width; `None` for solid lines.
fn dash_pattern(style: LineStyle, width: u32) -> Option<(u32, u32)> {
    let w = width;
    match style {
        LineStyle::Solid => None,
        LineStyle::Dashed => Some((4 * w + 4, 2 * w + 4)),
        LineStyle::Dotted => Some((w.max(2), 2 * w + 2)),
    }
}

const LEGEND_PAD: i32 = 6;
const LEGEND_SAMPLE: i32 = 30;
const LEGEND_INSET: i32 = 6;

/// Legend in a semi-opaque box, placed in the corner (or edge middle) where it covers the
/// least data; ties prefer the upper right. Series are listed before bands.
fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    p: &Prepared,
    raster: bool,
) -> Result<()> {
    if p.legend.is_empty() {
        return Ok(());
    }
    let (aw, ah) = area.dim_in_pixel();
    let (aw, ah) = (aw as i32, ah as i32);
    let mut text_w = 0;
    let mut text_h = 0;
    for (name, _) in &p.legend {
        let (w, h) = text_size(name, LEGEND_FONT)?;
        text_w = text_w.max(w as i32);
        text_h = text_h.max(h as i32);
    }
    let row_h = text_h.max(10) + 6;
    let bw = 2 * LEGEND_PAD + LEGEND_SAMPLE + 6 + text_w;
    let bh = 2 * LEGEND_PAD + row_h * p.legend.len() as i32 - 6 + 2;

    let left = LEGEND_INSET;
    let right = aw - bw - LEGEND_INSET;
    let top = LEGEND_INSET;
    let bottom = ah - bh - LEGEND_INSET;
    let cy = (ah - bh) / 2;
    let along = |k: i32| left + (right - left) * k / 5;
    let mut candidates = vec![(right, top), (left, top), (right, bottom), (left, bottom)];
    candidates.extend((1..5).rev().map(|k| (along(k), top)));
    candidates.extend((1..5).rev().map(|k| (along(k), bottom)));
    candidates.extend([(right, cy), (left, cy)]);
    let (lx, ly) = candidates
        .iter()
        .copied()
        .min_by_key(|&(x, y)| occlusion(p, (aw, ah), (x, y, x + bw, y + bh)))
        .unwrap_or((right, top));

    area.draw(&Rectangle::new(
        [(lx, ly), (lx + bw, ly + bh)],
        WHITE.mix(0.85).filled(),
    ))
    .map_err(draw_err)?;
    area.draw(&Rectangle::new(
        [(lx, ly), (lx + bw, ly + bh)],
        BLACK.mix(0.3).stroke_width(1),
    ))
    .map_err(draw_err)?;

    let text_spec = TextSpec::new(LEGEND_FONT, HPos::Left, VPos::Center);
    for (i, (name, kind)) in p.legend.iter().enumerate() {
        let yc = ly + LEGEND_PAD + row_h * i as i32 + row_h / 2;
        let x0 = lx + LEGEND_PAD;
        let x1 = x0 + LEGEND_SAMPLE;
        match kind {
            LegendKind::Line {
                color,
                style,
                width,
            } => {
                let st = color.stroke_width(*width);
                let pts = vec![(x0, yc), (x1, yc)];
                match dash_pattern(*style, *width) {
                    None => area.draw(&PathElement::new(pts, st)),
                    Some((on, off)) => {
                        area.draw(&DashedPathElement::new(pts, on as i32, off as i32, st))
                    }
                }
                .map_err(draw_err)?;
            }
            LegendKind::Patch { color } => {
                let r = [(x0, yc - 6), (x1, yc + 6)];
                area.draw(&Rectangle::new(r, color.mix(BAND_ALPHA * 1.5).filled()))
                    .map_err(draw_err)?;
                area.draw(&Rectangle::new(r, color.mix(0.6).stroke_width(1)))
                    .map_err(draw_err)?;
            }
        }
        put_text(area, name, (x1 + 6, yc), text_spec, &BLACK, raster)?;
    }
    Ok(())
}

/// How much data a legend box at `rect` (plot-area pixels) would hide: each line segment
/// crossing it counts 4, each crossing band edge or band column counts 1.
fn occlusion(p: &Prepared, (aw, ah): (i32, i32), rect: (i32, i32, i32, i32)) -> u64 {
    let sx = aw as f64 / (p.x.1 - p.x.0);
    let sy = ah as f64 / (p.y.1 - p.y.0);
    let px = |x: f64, y: f64| ((x - p.x.0) * sx, (p.y.1 - y) * sy);
    let rx = (rect.0 as f64 - 2.0, rect.2 as f64 + 2.0);
    let ry = (rect.1 as f64 - 2.0, rect.3 as f64 + 2.0);
    let hits = |a: Pt, b: Pt| clip_t(a, b, rx, ry).is_some_and(|(t0, t1)| t0 <= t1);
    let mut score = 0u64;
    for s in &p.series {
        for run in &s.runs {
            let pix: Vec<Pt> = run.iter().map(|q| px(q.0, q.1)).collect();
            if pix.len() == 1 {
                score += 4 * u64::from(hits(pix[0], pix[0]));
            }
            score += 4 * pix.windows(2).filter(|w| hits(w[0], w[1])).count() as u64;
        }
    }
    for b in &p.bands {
        for run in &b.runs {
            for (i, q) in run.iter().enumerate() {
                score += u64::from(hits(px(q.0, q.1), px(q.0, q.2)));
                if let Some(n) = run.get(i + 1) {
                    score += u64::from(hits(px(q.0, q.1), px(n.0, n.1)));
                    score += u64::from(hits(px(q.0, q.2), px(n.0, n.2)));
                }
            }
        }
    }
    score
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn m4_keeps_peaks_and_bounds_size() {
        let mut pts: Vec<Pt> = (0..100_000).map(|i| (i as f64, 0.0)).collect();
        pts[54_321].1 = 10.0;
        pts[7].1 = -3.0;
        let out = downsample(&pts, (0.0, 100_000.0), 500);
        assert!(out.len() <= 4 * 500);
        assert!(out.contains(&(54_321.0, 10.0)));
        assert!(out.contains(&(7.0, -3.0)));
        assert_eq!(out.first(), pts.first());
        assert_eq!(out.last(), pts.last());
        assert!(is_x_sorted(&out, |p| p.0));
    }

    #[test]
    fn m4_unsorted_keeps_extremes() {
        let pts: Vec<Pt> = (0..50_000)
            .map(|i| {
                let t = i as f64 * 0.001;
                (t.cos() * (1.0 + t), t.sin() * (1.0 + t))
            })
            .collect();
        let out = downsample(&pts, (-60.0, 60.0), 300);
        assert!(out.len() <= 6 * 600 + 6);
        let max_y = pts.iter().map(|p| p.1).fold(f64::MIN, f64::max);
        assert!(out.iter().any(|p| p.1 == max_y));
    }

    #[test]
    fn clipping_splits_and_interpolates() {
        let pts = [(0.0, 0.0), (2.0, 2.0), (4.0, 0.0), (6.0, 2.0)];
        let runs = clip_polyline(&pts, (0.0, 6.0), (0.0, 1.0));
        assert_eq!(runs.len(), 2);
        assert_eq!(runs[0], vec![(0.0, 0.0), (1.0, 1.0)]);
        assert_eq!(runs[1], vec![(3.0, 1.0), (4.0, 0.0), (5.0, 1.0)]);
        assert!(clip_polyline(&[(10.0, 10.0), (11.0, 11.0)], (0.0, 1.0), (0.0, 1.0)).is_empty());
    }

    #[test]
    fn auto_range_pads_and_handles_constants() {
        assert_eq!(auto_range([1.0, 3.0].into_iter()), Some((0.9, 3.1)));
        assert_eq!(auto_range([0.0, 0.0].into_iter()), Some((-1.0, 1.0)));
        let (lo, hi) = auto_range([5.0, f64::NAN].into_iter()).unwrap();
        assert!(lo < 5.0 && hi > 5.0);
        assert_eq!(auto_range([f64::NAN, f64::INFINITY].into_iter()), None);
    }

    #[test]
    fn tick_format_is_minimal() {
        let f = TickFormat::for_range((0.0, 10.0), 6);
        assert_eq!(f.format(4.0), "4");
        let f = TickFormat::for_range((0.0, 0.5), 6);
        assert_eq!(f.format(0.1), "0.1");
        assert_eq!(f.format(-0.0), "0.0");
        let f = TickFormat::for_range((0.0, 2e7), 5);
        assert!(f.scientific);
    }

    #[test]
    fn glyph_metrics_are_used_and_agree_with_plotters() {
        ensure_font().unwrap();
        assert!(glyph_table().is_some(), "per-glyph text placement disabled");
        let (glyphs, width) = layout("Train 0: speed [m/s]", 13.0).unwrap();
        assert!(glyphs.windows(2).all(|w| w[1].1 > w[0].1));
        let plotters_width = f64::from(font(13.0).box_size("Train 0: speed [m/s]").unwrap().0);
        assert!(
            (width - plotters_width).abs() <= 1.0,
            "{width} vs {plotters_width}"
        );
    }

    #[test]
    fn legend_avoids_data() {
        ensure_font().unwrap();
        let pts = (0..200)
            .map(|i| (i as f64, (i as f64 / 20.0).exp()))
            .collect();
        let panel = Panel::new("", "x", "y").with_series(Series::line("grows", pts));
        let p = prepare_panel(&panel, (600, 400)).unwrap();
        let (w, h) = (500, 300);
        let upper_right = occlusion(&p, (w, h), (w - 120, 6, w - 6, 40));
        let upper_left = occlusion(&p, (w, h), (6, 6, 120, 40));
        assert!(
            upper_right > 0 && upper_left == 0,
            "{upper_right} {upper_left}"
        );
    }
}
