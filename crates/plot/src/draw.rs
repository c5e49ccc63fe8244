//! Drawing a prepared figure on any plotters backend (PNG and SVG show the same thing):
//! the title strip, then one chart per panel.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::axes::draw_mesh;
use crate::error::{draw_err, Result};
use crate::layout::{Prepared, CAPTION_FONT, DESC_MARGIN, MARGIN, MARGIN_RIGHT};
use crate::legend::draw_legend;
use crate::model::{Figure, Panel, TITLE_HEIGHT};
use crate::series::{draw_bands, draw_lines};
use crate::text::font;

const TITLE_FONT: f64 = 24.0;

pub(crate) fn draw_figure<DB: DrawingBackend>(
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
        let style = TextStyle::from(font(TITLE_FONT)).pos(Pos::new(HPos::Center, VPos::Center));
        top.draw_text(&figure.title, &style, (w as i32 / 2, h as i32 / 2 + 2))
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

/// Grid and axes first, then bands under lines, then the legend on top.
fn draw_panel<DB: DrawingBackend>(
    cell: &DrawingArea<DB, Shift>,
    panel: &Panel,
    p: &Prepared,
) -> Result<()> {
    let mut builder = ChartBuilder::on(cell);
    builder
        .margin(MARGIN)
        .margin_left(MARGIN + DESC_MARGIN.0)
        .margin_right(MARGIN_RIGHT)
        .margin_bottom(MARGIN + DESC_MARGIN.1)
        .x_label_area_size(p.x_area)
        .y_label_area_size(p.y_area);
    if !panel.title.is_empty() {
        builder.caption(&panel.title, font(CAPTION_FONT));
    }
    let (x, y) = (p.x.range, p.y.range);
    let mut chart = builder
        .build_cartesian_2d(x.0..x.1, y.0..y.1)
        .map_err(draw_err)?;
    draw_mesh(&mut chart, panel, p)?;
    draw_bands(&mut chart, &p.bands)?;
    draw_lines(&mut chart, &p.series)?;
    draw_legend(&mut chart, p)
}
