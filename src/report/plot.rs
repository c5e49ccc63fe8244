//! Small, self-contained plotting layer for the report generator.
//!
//! Plain data in ([`Figure`] → [`Panel`] → [`Series`] / [`Band`]), files out
//! ([`render`] writes `<stem>.png` and `<stem>.svg`). It knows nothing about trains.
//!
//! Design choices, briefly:
//! * Text is rasterised with `ab_glyph` from the DejaVu Sans font embedded in the binary,
//!   because the build has no system font library; the SVG names the family `sans-serif`.
//! * Everything is computed from the input only (no clocks, no hash-map iteration), so the
//!   same figure always produces the same PNG and SVG bytes.
//! * Non-finite points are skipped: a line is broken into separate pieces at NaN/inf instead
//!   of being joined across the gap, so no data is invented.
//! * Data is clipped to the axis ranges in data space before drawing, since plotters clamps
//!   out-of-range coordinates to the frame (which would draw false lines along the border).
//! * Long series are reduced to a min/max envelope per pixel column (M4 downsampling), so
//!   10⁵ points draw quickly and narrow peaks stay visible.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use anyhow::{anyhow, bail, ensure, Context, Result};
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
#[derive(Debug, Clone, PartialEq)]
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
#[derive(Debug, Clone, PartialEq)]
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
    std::fs::write(&svg, svg_text).with_context(|| format!("writing {}", svg.display()))?;

    let size = figure.pixel_size();
    let result = {
        let root = BitMapBackend::new(&png, size).into_drawing_area();
        draw_figure(&root, figure, &prepared).and_then(|()| root.present().map_err(draw_err))
    };
    if let Err(e) = result {
        // The bitmap backend saves on drop even after a failure; do not leave a half image.
        let _ = std::fs::remove_file(&png);
        return Err(e.context(format!("writing {}", png.display())));
    }
    Ok((png, svg))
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
        draw_figure(&root, figure, &prepared)?;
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
        draw_figure(&root, figure, prepared)?;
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
    let any_finite = panel.series.iter().any(|s| s.points.iter().any(finite))
        || band_pts.iter().flatten().any(finite3);
    ensure!(any_finite, "panel has no finite data");

    // Layout: tick labels are measured so the label areas fit them exactly.
    let caption_h = if panel.title.is_empty() {
        0
    } else {
        text_size(&panel.title, CAPTION_FONT)?.1 + 10
    };
    let desc_h = text_size("Ag", DESC_FONT)?.1;
    let tick_h = text_size("0", TICK_FONT)?.1;
    let y_ticks = ((ph.saturating_sub(caption_h + 60)) / 45).clamp(3, 11) as usize;
    let y_fmt = TickFormat::for_range(y, y_ticks);
    let mut max_label_w = 0;
    for v in RangedCoordf64::from(y.0..y.1).key_points(y_ticks) {
        max_label_w = max_label_w.max(text_size(&y_fmt.format(v), TICK_FONT)?.0);
    }
    let y_area = 6 + desc_h + 8 + max_label_w + 3 * TICK_SIZE as u32;
    let x_area = tick_h + desc_h + 3 * TICK_SIZE as u32 + 14;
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

fn text_size(text: &str, size: f64) -> Result<(u32, u32)> {
    font(size)
        .box_size(text)
        .map_err(|e| anyhow!("font layout failed: {e}"))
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
        }
    }

    fn format(&self, v: f64) -> String {
        let v = if v == 0.0 { 0.0 } else { v };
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

fn draw_figure<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    figure: &Figure,
    prepared: &[Prepared],
) -> Result<()> {
    root.fill(&WHITE).map_err(draw_err)?;
    let body = if figure.title.is_empty() {
        root.clone()
    } else {
        let (top, body) = root.split_vertically(TITLE_HEIGHT);
        let (w, h) = top.dim_in_pixel();
        let style = TextStyle::from(font(TITLE_FONT))
            .color(&BLACK)
            .pos(Pos::new(HPos::Center, VPos::Center));
        top.draw_text(&figure.title, &style, (w as i32 / 2, h as i32 / 2))
            .map_err(draw_err)?;
        body
    };
    let (cols, rows) = figure.grid();
    let cells = body.split_evenly((rows, cols));
    for ((panel, prep), cell) in figure.panels.iter().zip(prepared).zip(&cells) {
        draw_panel(cell, panel, prep)?;
    }
    Ok(())
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
    p: &Prepared,
) -> Result<()> {
    let mut builder = ChartBuilder::on(area);
    builder
        .margin(MARGIN)
        .margin_right(MARGIN_RIGHT)
        .x_label_area_size(p.x_area)
        .y_label_area_size(p.y_area);
    if !panel.title.is_empty() {
        builder.caption(&panel.title, font(CAPTION_FONT));
    }
    let mut chart = builder
        .build_cartesian_2d(p.x.0..p.x.1, p.y.0..p.y.1)
        .map_err(draw_err)?;

    let x_fmt = |v: &f64| p.x_fmt.format(*v);
    let y_fmt = |v: &f64| p.y_fmt.format(*v);
    let mut mesh = chart.configure_mesh();
    mesh.x_labels(p.x_ticks)
        .y_labels(p.y_ticks)
        .max_light_lines(4)
        .bold_line_style(BLACK.mix(0.12))
        .light_line_style(BLACK.mix(0.04))
        .axis_style(BLACK.mix(0.7))
        .set_all_tick_mark_size(TICK_SIZE)
        .label_style(font(TICK_FONT))
        .axis_desc_style(font(DESC_FONT))
        .x_label_formatter(&x_fmt)
        .y_label_formatter(&y_fmt);
    if !panel.x_label.is_empty() {
        mesh.x_desc(panel.x_label.as_str());
    }
    if !panel.y_label.is_empty() {
        mesh.y_desc(panel.y_label.as_str());
    }
    mesh.draw().map_err(draw_err)?;

    // Bands first so that lines stay on top of the shading.
    for b in &p.bands {
        for run in &b.runs {
            let mut poly: Vec<Pt> = run.iter().map(|q| (q.0, q.1)).collect();
            poly.extend(run.iter().rev().map(|q| (q.0, q.2)));
            chart
                .draw_series(std::iter::once(Polygon::new(
                    poly,
                    b.color.mix(BAND_ALPHA).filled(),
                )))
                .map_err(draw_err)?;
            let edge = b.color.mix(0.45).stroke_width(1);
            let lower: Vec<Pt> = run.iter().map(|q| (q.0, q.1)).collect();
            let upper: Vec<Pt> = run.iter().map(|q| (q.0, q.2)).collect();
            chart
                .draw_series([PathElement::new(lower, edge), PathElement::new(upper, edge)])
                .map_err(draw_err)?;
        }
    }
    for s in &p.series {
        let style = s.color.stroke_width(s.width);
        for run in &s.runs {
            if run.len() == 1 {
                // An isolated finite point would be invisible as a line: mark it.
                chart
                    .draw_series(std::iter::once(Circle::new(
                        run[0],
                        s.width + 1,
                        s.color.filled(),
                    )))
                    .map_err(draw_err)?;
                continue;
            }
            match dash_pattern(s.style, s.width) {
                None => chart
                    .draw_series(std::iter::once(PathElement::new(run.clone(), style)))
                    .map(|_| ()),
                Some((on, off)) => chart
                    .draw_series(std::iter::once(DashedPathElement::new(
                        run.iter().copied(),
                        on,
                        off,
                        style,
                    )))
                    .map(|_| ()),
            }
            .map_err(draw_err)?;
        }
    }
    draw_legend(&chart.plotting_area().strip_coord_spec(), p)
}

/// Dash and gap length in pixels, scaled with the stroke width; `None` for solid lines.
fn dash_pattern(style: LineStyle, width: u32) -> Option<(i32, i32)> {
    let w = width as i32;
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
fn draw_legend<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, p: &Prepared) -> Result<()> {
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
    let cx = (aw - bw) / 2;
    let cy = (ah - bh) / 2;
    let candidates = [
        (right, top),
        (left, top),
        (right, bottom),
        (left, bottom),
        (cx, top),
        (cx, bottom),
        (right, cy),
        (left, cy),
    ];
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

    let text_style = TextStyle::from(font(LEGEND_FONT))
        .color(&BLACK)
        .pos(Pos::new(HPos::Left, VPos::Center));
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
                        area.draw(&DashedPathElement::new(pts.into_iter(), on, off, st))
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
        area.draw_text(name, &text_style, (x1 + 6, yc))
            .map_err(draw_err)?;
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
        assert_eq!(runs.len(), 3);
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
}
