//! Axes: the tick label format, and plotters' mesh (grid, axis lines, outward ticks, tick
//! labels, axis descriptions) configured to the figures' look.

use plotters::coord::ranged1d::Ranged;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

use crate::error::{draw_err, Result};
use crate::layout::{Prepared, DESC_FONT, TICK_FONT};
use crate::model::Panel;
use crate::text::font;

/// Length of the outward tick marks in pixels.
pub(crate) const TICK_SIZE: i32 = 5;
/// Light grid lines between two labelled ones.
const LIGHT_LINES: usize = 4;

pub(crate) type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Grid, left and bottom axis with outward ticks and labels, and the axis descriptions.
pub(crate) fn draw_mesh<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    panel: &Panel,
    p: &Prepared,
) -> Result<()> {
    let x_format = |v: &f64| p.x.format.format(*v);
    let y_format = |v: &f64| p.y.format.format(*v);
    let mut mesh = chart.configure_mesh();
    mesh.x_labels(p.x.ticks)
        .y_labels(p.y.ticks)
        .max_light_lines(LIGHT_LINES)
        .bold_line_style(BLACK.mix(0.12))
        .light_line_style(BLACK.mix(0.04))
        .axis_style(BLACK.mix(0.7))
        .set_all_tick_mark_size(TICK_SIZE)
        .x_label_style(font(TICK_FONT))
        .y_label_style(font(TICK_FONT))
        .x_label_formatter(&x_format)
        .y_label_formatter(&y_format)
        .axis_desc_style(font(DESC_FONT));
    if !panel.x_label.is_empty() {
        mesh.x_desc(&panel.x_label);
    }
    if !panel.y_label.is_empty() {
        mesh.y_desc(&panel.y_label);
    }
    mesh.draw().map_err(draw_err)
}

/// Tick label format chosen once per axis: the fewest decimals that represent every tick,
/// switching to scientific notation for very large or very small magnitudes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct TickFormat {
    scientific: bool,
    precision: usize,
    /// Tick spacing; values much smaller than it are printed as 0 (key points can carry
    /// rounding noise such as -2e-21).
    step: f64,
}

impl TickFormat {
    pub(crate) fn for_range((lo, hi): (f64, f64), n: usize) -> Self {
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

    pub(crate) fn format(&self, v: f64) -> String {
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

#[cfg(test)]
mod tests {
    use super::*;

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
