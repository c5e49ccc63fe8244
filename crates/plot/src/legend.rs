//! The legend: plotters' series labels, in a semi-opaque box placed where it hides the least
//! data (plotters only offers fixed corners, so the spot is chosen here and handed to it as
//! a coordinate). Series are listed before bands.

use plotters::element::{DashedPathElement, MultiLineText};
use plotters::prelude::*;

use crate::axes::Chart;
use crate::error::{draw_err, Error, Result};
use crate::geometry::{clip_t, Pt};
use crate::layout::Prepared;
use crate::model::LineStyle;
use crate::series::{dash_pattern, BAND_ALPHA};
use crate::text::font;

const LEGEND_FONT: f64 = 13.0;
/// Padding inside the box.
const LEGEND_PAD: i32 = 6;
/// Length of the line or patch sample.
const LEGEND_SAMPLE: i32 = 30;
/// Gap between the sample and its text.
const LEGEND_SAMPLE_GAP: i32 = 6;
/// Distance of the box from the plot's edges.
const LEGEND_INSET: i32 = 6;
/// Half the height of a band's patch sample.
const PATCH_HALF_HEIGHT: i32 = 6;

/// What a legend row shows beside its text.
#[derive(Clone, Copy)]
pub(crate) enum LegendSample {
    Line {
        color: RGBColor,
        style: LineStyle,
        width: u32,
    },
    Patch {
        color: RGBColor,
    },
}

pub(crate) struct LegendEntry {
    pub name: String,
    pub sample: LegendSample,
}

impl LegendEntry {
    pub(crate) fn line(name: &str, color: RGBColor, style: LineStyle, width: u32) -> Self {
        let sample = LegendSample::Line {
            color,
            style,
            width,
        };
        Self {
            name: name.to_string(),
            sample,
        }
    }

    pub(crate) fn patch(name: &str, color: RGBColor) -> Self {
        Self {
            name: name.to_string(),
            sample: LegendSample::Patch { color },
        }
    }
}

/// Registers every entry as a label-only series and lets plotters draw the legend box.
pub(crate) fn draw_legend<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    p: &Prepared,
) -> Result<()> {
    if p.legend.is_empty() {
        return Ok(());
    }
    let (w, h) = chart.plotting_area().dim_in_pixel();
    let size = legend_size(p)?;
    let (lx, ly) = placement(p, (w as i32, h as i32), size);
    for entry in &p.legend {
        let anno = chart
            .draw_series(std::iter::empty::<Circle<(f64, f64), u32>>())
            .map_err(draw_err)?
            .label(entry.name.as_str());
        match entry.sample {
            LegendSample::Line {
                color,
                style,
                width,
            } => {
                let stroke = color.stroke_width(width);
                let line = move |(x, y): (i32, i32)| vec![(x, y), (x + LEGEND_SAMPLE, y)];
                match dash_pattern(style, width) {
                    None => anno.legend(move |c| PathElement::new(line(c), stroke)),
                    Some((on, off)) => {
                        anno.legend(move |c| DashedPathElement::new(line(c), on, off, stroke))
                    }
                };
            }
            LegendSample::Patch { color } => {
                anno.legend(move |(x, y)| {
                    let corners = [(0, -PATCH_HALF_HEIGHT), (LEGEND_SAMPLE, PATCH_HALF_HEIGHT)];
                    EmptyElement::at((x, y))
                        + Rectangle::new(corners, color.mix(BAND_ALPHA * 1.5).filled())
                        + Rectangle::new(corners, color.mix(0.6).stroke_width(1))
                });
            }
        }
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::Coordinate(lx, ly))
        .margin(LEGEND_PAD as u32)
        .legend_area_size((LEGEND_SAMPLE + LEGEND_SAMPLE_GAP) as u32)
        .label_font(font(LEGEND_FONT))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.3))
        .draw()
        .map_err(draw_err)
}

/// The legend box's size as plotters lays it out: the text lines plus sample and padding.
fn legend_size(p: &Prepared) -> Result<(i32, i32)> {
    let style = TextStyle::from(font(LEGEND_FONT));
    let mut text = MultiLineText::<_, &str>::new((0, 0), &style);
    for entry in &p.legend {
        text.push_line(entry.name.as_str());
    }
    let (w, h) = text
        .estimate_dimension()
        .map_err(|e| Error::Draw(format!("legend layout: {e}")))?;
    let pad = 2 * LEGEND_PAD;
    Ok((w + LEGEND_SAMPLE + LEGEND_SAMPLE_GAP + pad, h + pad))
}

/// The corner (or edge middle) of the plot area where a box of `(bw, bh)` covers the least
/// data; ties prefer the upper right.
fn placement(p: &Prepared, (aw, ah): (i32, i32), (bw, bh): (i32, i32)) -> (i32, i32) {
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
    candidates
        .into_iter()
        .min_by_key(|&(x, y)| occlusion(p, (aw, ah), (x, y, x + bw, y + bh)))
        .unwrap_or((right, top))
}

/// How much data a legend box at `rect` (plot-area pixels) would hide: each line segment
/// crossing it counts 4, each crossing band edge or band column counts 1.
pub(crate) fn occlusion(p: &Prepared, (aw, ah): (i32, i32), rect: (i32, i32, i32, i32)) -> u64 {
    let (x, y) = (p.x.range, p.y.range);
    let sx = f64::from(aw) / (x.1 - x.0);
    let sy = f64::from(ah) / (y.1 - y.0);
    let px = |u: f64, v: f64| ((u - x.0) * sx, (y.1 - v) * sy);
    let rx = (f64::from(rect.0) - 2.0, f64::from(rect.2) + 2.0);
    let ry = (f64::from(rect.1) - 2.0, f64::from(rect.3) + 2.0);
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
    use crate::model::{Panel, Series};

    #[test]
    fn legend_avoids_data() {
        crate::text::ensure_font().unwrap();
        let pts = (0..200)
            .map(|i| (i as f64, (i as f64 / 20.0).exp()))
            .collect();
        let panel = Panel::new("", "x", "y").with_series(Series::line("grows", pts));
        let p = crate::layout::prepare_panel(&panel, (600, 400)).unwrap();
        let (w, h) = (500, 300);
        let upper_right = occlusion(&p, (w, h), (w - 120, 6, w - 6, 40));
        let upper_left = occlusion(&p, (w, h), (6, 6, 120, 40));
        assert!(
            upper_right > 0 && upper_left == 0,
            "{upper_right} {upper_left}"
        );
    }
}
