//! Drawing the prepared series and bands with plotters' series types, in data coordinates.

use plotters::prelude::*;

use crate::axes::Chart;
use crate::error::{draw_err, Result};
use crate::geometry::Pt;
use crate::layout::{PreparedBand, PreparedSeries};
use crate::model::LineStyle;

/// Fill opacity of bands: light enough that lines drawn over them stay readable.
pub(crate) const BAND_ALPHA: f64 = 0.22;
/// Opacity of a band's edge lines.
const BAND_EDGE_ALPHA: f64 = 0.45;

/// Bands: the area between the curves, and both curves as thin edges. A band is a polygon
/// (plotters' area series only fills down to a baseline).
pub(crate) fn draw_bands<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    bands: &[PreparedBand],
) -> Result<()> {
    for b in bands {
        let edge = b.color.mix(BAND_EDGE_ALPHA).stroke_width(1);
        for run in &b.runs {
            let lower = run.iter().map(|q| (q.0, q.1));
            let upper = run.iter().map(|q| (q.0, q.2));
            let outline: Vec<Pt> = lower.clone().chain(upper.clone().rev()).collect();
            let fill = b.color.mix(BAND_ALPHA).filled();
            chart
                .draw_series(std::iter::once(Polygon::new(outline, fill)))
                .map_err(draw_err)?;
            chart
                .draw_series(LineSeries::new(lower, edge))
                .map_err(draw_err)?;
            chart
                .draw_series(LineSeries::new(upper, edge))
                .map_err(draw_err)?;
        }
    }
    Ok(())
}

/// Lines, solid or dashed; a run of a single point is marked with a dot, since it would
/// be invisible as a line.
pub(crate) fn draw_lines<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    series: &[PreparedSeries],
) -> Result<()> {
    for s in series {
        let style = s.color.stroke_width(s.width);
        for run in &s.runs {
            let points = run.iter().copied();
            if run.len() == 1 {
                let dot = Circle::new(run[0], s.width + 1, s.color.filled());
                chart.draw_series(std::iter::once(dot))
            } else if let Some((on, off)) = dash_pattern(s.style, s.width) {
                chart.draw_series(DashedLineSeries::new(points, on, off, style))
            } else {
                chart.draw_series(LineSeries::new(points, style))
            }
            .map_err(draw_err)?;
        }
    }
    Ok(())
}

/// Dash and gap length in pixels, scaled with the stroke width; `None` for solid lines.
pub(crate) fn dash_pattern(style: LineStyle, width: u32) -> Option<(u32, u32)> {
    let w = width;
    match style {
        LineStyle::Solid => None,
        LineStyle::Dashed => Some((4 * w + 4, 2 * w + 4)),
        LineStyle::Dotted => Some((w.max(2), 2 * w + 2)),
    }
}
