#![warn(missing_docs)]
//! Small, self-contained plotting layer for the report generator, on plotters.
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
//! # Ok::<(), heavyhaul_plot::Error>(())
//! ```
//!
//! Design choices, briefly:
//! * plotters draws everything: the mesh (grid, axes, ticks, labels), the captions, the
//!   series and the legend box. The PNG goes through a thin backend wrapper that fixes two
//!   raster faults of plotters 0.3.7 (glyph side bearings, holes in thick polylines); the
//!   SVG keeps whole `<text>` and `<polyline>` elements.
//! * Text uses the DejaVu Sans font embedded in the binary (there is no system font
//!   library), measured and rasterised with ab_glyph; the SVG names it `sans-serif`.
//! * Everything is computed from the input only (no clocks, no hash-map iteration), so the
//!   same figure always produces the same PNG and SVG bytes.
//! * Non-finite points are skipped: a line is broken into separate pieces at NaN/inf instead
//!   of being joined across the gap, so no data is invented.
//! * Data is clipped to the axis ranges and long series are reduced to a min/max envelope
//!   per pixel column (M4 downsampling), so 10⁵ points draw quickly and narrow peaks stay
//!   visible.
//! * The legend goes to the corner or edge position where it hides the least data.

mod axes;
mod backend;
mod draw;
mod error;
mod geometry;
mod layout;
mod legend;
mod model;
mod series;
mod text;

pub use backend::{render, render_rgb, render_svg};
pub use error::{Error, Result};
pub use model::{
    Band, Figure, LineStyle, Panel, Series, DEFAULT_PANEL_SIZE, MIN_PANEL_SIZE, PALETTE,
    TITLE_HEIGHT,
};
