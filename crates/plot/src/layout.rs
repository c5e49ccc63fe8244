//! Preparation, independent of the backend: validation, axis ranges, the sizes of the label
//! areas (measured from the tick labels, so they fit exactly), colours, and the clipped,
//! downsampled runs of every series and band.

use plotters::coord::ranged1d::Ranged;
use plotters::coord::types::RangedCoordf64;
use plotters::style::RGBColor;

use crate::axes::{TickFormat, TICK_SIZE};
use crate::error::{Error, Result};
use crate::geometry::{
    auto_range, check_range, clip_band, clip_polyline, downsample, downsample_band, finite,
    finite3, split_finite, BandPt, Pt,
};
use crate::legend::LegendEntry;
use crate::model::{Figure, LineStyle, Panel, MIN_PANEL_SIZE, PALETTE};
use crate::text::{ensure_font, text_height, text_size};

pub(crate) const CAPTION_FONT: f64 = 17.0;
pub(crate) const DESC_FONT: f64 = 15.0;
pub(crate) const TICK_FONT: f64 = 13.0;
pub(crate) const MARGIN: u32 = 8;
pub(crate) const MARGIN_RIGHT: u32 = 18;
/// Extra room left of the y-axis description and below the x-axis description.
pub(crate) const DESC_MARGIN: (u32, u32) = (2, 6);
/// Gap between the tick labels and the axis description.
const DESC_GAP: u32 = 6;
/// Largest figure drawn, in pixels (a guard against absurd sizes).
const MAX_PIXELS: u64 = 100_000_000;

pub(crate) struct PreparedSeries {
    pub color: RGBColor,
    pub style: LineStyle,
    pub width: u32,
    pub runs: Vec<Vec<Pt>>,
}

pub(crate) struct PreparedBand {
    pub color: RGBColor,
    pub runs: Vec<Vec<BandPt>>,
}

/// One axis: range, tick count and tick label format.
#[derive(Clone, Copy)]
pub(crate) struct Axis {
    pub range: (f64, f64),
    pub ticks: usize,
    pub format: TickFormat,
}

/// A panel ready to draw.
pub(crate) struct Prepared {
    pub x: Axis,
    pub y: Axis,
    /// Heights/widths of the x and y label areas in pixels.
    pub x_area: u32,
    pub y_area: u32,
    pub series: Vec<PreparedSeries>,
    pub bands: Vec<PreparedBand>,
    pub legend: Vec<LegendEntry>,
}

/// Checks the figure and prepares every panel; nothing is drawn.
pub(crate) fn prepare(figure: &Figure) -> Result<Vec<Prepared>> {
    ensure_font()?;
    let bad = |m: String| Err(Error::Figure(m));
    if figure.panels.is_empty() {
        return bad("figure has no panels".into());
    }
    if figure.columns == 0 {
        return bad("figure needs at least one column".into());
    }
    let (w, h) = figure.panel_size;
    if w < MIN_PANEL_SIZE.0 || h < MIN_PANEL_SIZE.1 {
        let (mw, mh) = MIN_PANEL_SIZE;
        return bad(format!("panel size {w}x{h} is below the minimum {mw}x{mh}"));
    }
    let (fw, fh) = figure.pixel_size();
    if u64::from(fw) * u64::from(fh) > MAX_PIXELS {
        return bad(format!("figure of {fw}x{fh} pixels is too large"));
    }
    figure
        .panels
        .iter()
        .enumerate()
        .map(|(i, p)| {
            prepare_panel(p, figure.panel_size).map_err(|message| Error::Panel {
                panel: i + 1,
                title: p.title.clone(),
                message,
            })
        })
        .collect()
}

/// One panel; errors are plain messages, [`prepare`] adds which panel.
pub(crate) fn prepare_panel(panel: &Panel, panel_size: (u32, u32)) -> Result<Prepared, String> {
    if panel.series.is_empty() && panel.bands.is_empty() {
        return Err("panel has no series and no bands".into());
    }
    let band_pts = band_points(panel)?;
    let any_finite = panel.series.iter().any(|s| s.points.iter().any(finite))
        || band_pts.iter().flatten().any(finite3);
    if !any_finite {
        return Err("panel has no finite data".into());
    }
    let x = x_range(panel, &band_pts)?;
    let y = y_range(panel, &band_pts, x)?;
    if !((x.1 - x.0).is_finite() && (y.1 - y.0).is_finite()) {
        return Err(format!("data range too large to plot: x {x:?}, y {y:?}"));
    }
    let (x_axis, y_axis, areas) = axes_layout(panel, x, y, panel_size);
    let buckets = plot_width(panel_size.0, areas.1) as usize;
    let mut colors = ColorPicker::new(panel);
    let mut legend = Vec::new();
    let series = panel
        .series
        .iter()
        .map(|s| {
            let color = colors.next(s.color);
            let width = s.width.max(1);
            if !s.name.is_empty() {
                legend.push(LegendEntry::line(&s.name, color, s.style, width));
            }
            let runs = split_finite(&s.points, finite)
                .iter()
                .flat_map(|r| clip_polyline(r, x, y))
                .map(|r| downsample(&r, x, buckets))
                .collect();
            PreparedSeries {
                color,
                style: s.style,
                width,
                runs,
            }
        })
        .collect();
    let bands = panel
        .bands
        .iter()
        .zip(&band_pts)
        .map(|(b, pts)| {
            let color = colors.next(b.color);
            if !b.name.is_empty() {
                legend.push(LegendEntry::patch(&b.name, color));
            }
            let runs = split_finite(pts, finite3)
                .iter()
                .flat_map(|r| clip_band(r, x, y))
                .map(|r| downsample_band(&r, x, buckets))
                .filter(|r| r.len() >= 2)
                .collect();
            PreparedBand { color, runs }
        })
        .collect();
    Ok(Prepared {
        x: x_axis,
        y: y_axis,
        x_area: areas.0,
        y_area: areas.1,
        series,
        bands,
        legend,
    })
}

/// Each band as (x, lower, upper) samples; the two curves must have the same length.
fn band_points(panel: &Panel) -> Result<Vec<Vec<BandPt>>, String> {
    panel
        .bands
        .iter()
        .map(|b| {
            if b.lower.len() != b.upper.len() {
                return Err(format!(
                    "band {:?}: lower has {} points, upper {}",
                    b.name,
                    b.lower.len(),
                    b.upper.len()
                ));
            }
            Ok(b.lower
                .iter()
                .zip(&b.upper)
                .map(|(l, u)| (l.0, l.1, u.1))
                .collect())
        })
        .collect()
}

/// The fixed x range, or every finite point's.
fn x_range(panel: &Panel, band_pts: &[Vec<BandPt>]) -> Result<(f64, f64), String> {
    if let Some(r) = panel.x_range {
        return check_range(r, "x_range");
    }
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
    auto_range(xs).ok_or_else(|| "panel has no finite data".to_string())
}

/// The fixed y range, or that of the finite points inside the x range (all finite points
/// if none are inside).
fn y_range(panel: &Panel, band_pts: &[Vec<BandPt>], x: (f64, f64)) -> Result<(f64, f64), String> {
    if let Some(r) = panel.y_range {
        return check_range(r, "y_range");
    }
    let ys = |in_x: bool| {
        let inside = move |px: f64| !in_x || (px >= x.0 && px <= x.1);
        let lines = panel
            .series
            .iter()
            .flat_map(|s| s.points.iter())
            .filter(move |p| finite(p) && inside(p.0))
            .map(|p| p.1);
        let bands = band_pts
            .iter()
            .flatten()
            .filter(move |p| finite3(p) && inside(p.0))
            .flat_map(|p| [p.1, p.2]);
        lines.chain(bands).collect::<Vec<_>>()
    };
    auto_range(ys(true).into_iter())
        .or_else(|| auto_range(ys(false).into_iter()))
        .ok_or_else(|| "panel has no finite data".to_string())
}

/// Tick counts from the panel size, and label areas that fit the tick labels and axis
/// descriptions as plotters places them: labels twice the tick length from the axis, the
/// x description at the bottom of its area, the y description at the left of its area.
fn axes_layout(
    panel: &Panel,
    x: (f64, f64),
    y: (f64, f64),
    (pw, ph): (u32, u32),
) -> (Axis, Axis, (u32, u32)) {
    let caption_h = if panel.title.is_empty() {
        0
    } else {
        text_height(CAPTION_FONT) + 12
    };
    let desc = |label: &str| {
        if label.is_empty() {
            0
        } else {
            text_height(DESC_FONT) + DESC_GAP
        }
    };
    let label_dist = 2 * TICK_SIZE as u32;
    let y_ticks = (ph.saturating_sub(caption_h + 60) / 45).clamp(3, 11) as usize;
    let y_format = TickFormat::for_range(y, y_ticks);
    let max_label_w = RangedCoordf64::from(y.0..y.1)
        .key_points(y_ticks)
        .into_iter()
        .map(|v| text_size(&y_format.format(v), TICK_FONT).0)
        .max()
        .unwrap_or(0);
    let y_area = desc(&panel.y_label) + 6 + max_label_w + label_dist;
    let x_area = label_dist + text_height(TICK_FONT) + desc(&panel.x_label);
    let x_ticks = (plot_width(pw, y_area) / 100).clamp(2, 11) as usize;
    let x_axis = Axis {
        range: x,
        ticks: x_ticks,
        format: TickFormat::for_range(x, x_ticks),
    };
    let y_axis = Axis {
        range: y,
        ticks: y_ticks,
        format: y_format,
    };
    (x_axis, y_axis, (x_area, y_area))
}

/// Width of the plotting area in pixels (at least 20), for tick counts and downsampling.
fn plot_width(panel_w: u32, y_area: u32) -> u32 {
    let margins = MARGIN + DESC_MARGIN.0 + MARGIN_RIGHT;
    panel_w.saturating_sub(y_area + margins).max(20)
}

/// Colours: explicit palette indices are reserved first, then each `None` takes the lowest
/// free index (cycling through the palette once it is used up).
struct ColorPicker {
    used: [bool; PALETTE.len()],
    overflow: usize,
}

impl ColorPicker {
    fn new(panel: &Panel) -> Self {
        let mut used = [false; PALETTE.len()];
        let explicit = panel.series.iter().map(|s| s.color);
        for c in explicit
            .chain(panel.bands.iter().map(|b| b.color))
            .flatten()
        {
            used[c % PALETTE.len()] = true;
        }
        Self { used, overflow: 0 }
    }

    fn next(&mut self, explicit: Option<usize>) -> RGBColor {
        let index = explicit.unwrap_or_else(|| match self.used.iter().position(|u| !u) {
            Some(i) => {
                self.used[i] = true;
                i
            }
            None => {
                self.overflow += 1;
                self.overflow - 1
            }
        });
        rgb(index)
    }
}

pub(crate) fn rgb(index: usize) -> RGBColor {
    let (r, g, b) = PALETTE[index % PALETTE.len()];
    RGBColor(r, g, b)
}
