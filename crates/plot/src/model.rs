//! The figure description: plain data in, nothing about drawing. A [`Figure`] holds
//! [`Panel`]s, each with [`Series`] (lines) and [`Band`]s (shaded areas).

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

/// How a [`Series`] is stroked.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LineStyle {
    /// A continuous line (the default).
    #[default]
    Solid,
    /// A dashed line.
    Dashed,
    /// A dotted line.
    Dotted,
}

/// A polyline. Points are drawn in the given order; non-finite points break the line.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Series {
    /// Legend text; an empty name keeps the series out of the legend.
    pub name: String,
    /// The (x, y) points in data units, in drawing order.
    pub points: Vec<(f64, f64)>,
    /// Index into [`PALETTE`] (taken modulo its length); `None` picks the next unused one.
    pub color: Option<usize>,
    /// How the line is stroked.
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

    /// The same series drawn dashed.
    pub fn dashed(mut self) -> Self {
        self.style = LineStyle::Dashed;
        self
    }

    /// The same series drawn dotted.
    pub fn dotted(mut self) -> Self {
        self.style = LineStyle::Dotted;
        self
    }

    /// Fixes the colour to `PALETTE[index % PALETTE.len()]`.
    pub fn color(mut self, index: usize) -> Self {
        self.color = Some(index);
        self
    }

    /// The same series with a stroke `width` in pixels (0 is drawn as 1).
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
    /// Lower curve (x, y) in data units.
    pub lower: Vec<(f64, f64)>,
    /// Upper curve (x, y) at the same x values as `lower`.
    pub upper: Vec<(f64, f64)>,
    /// Index into [`PALETTE`]; `None` picks the next unused one.
    pub color: Option<usize>,
}

impl Band {
    /// A band with an automatic colour between the curves `lower` and `upper`.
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
    /// Panel title, printed above the axes (may be empty).
    pub title: String,
    /// x-axis label, units included.
    pub x_label: String,
    /// y-axis label, units included.
    pub y_label: String,
    /// The lines, drawn over the bands in order.
    pub series: Vec<Series>,
    /// The shaded areas, drawn under the lines.
    pub bands: Vec<Band>,
    /// Fixed x range; `None` = all finite data plus 5 % padding.
    pub x_range: Option<(f64, f64)>,
    /// Fixed y range; `None` = finite data inside the x range plus 5 % padding.
    pub y_range: Option<(f64, f64)>,
}

impl Panel {
    /// An empty panel with this title and axis labels and automatic ranges.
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

    /// The panel with `series` added.
    pub fn with_series(mut self, series: Series) -> Self {
        self.series.push(series);
        self
    }

    /// The panel with `band` added.
    pub fn with_band(mut self, band: Band) -> Self {
        self.bands.push(band);
        self
    }

    /// The panel with a fixed x range [lo, hi] (finite, lo < hi, or rendering fails).
    pub fn with_x_range(mut self, lo: f64, hi: f64) -> Self {
        self.x_range = Some((lo, hi));
        self
    }

    /// The panel with a fixed y range [lo, hi] (finite, lo < hi, or rendering fails).
    pub fn with_y_range(mut self, lo: f64, hi: f64) -> Self {
        self.y_range = Some((lo, hi));
        self
    }
}

/// Panels laid out row by row in a grid of `columns` columns, under a title strip.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// Figure title, printed in a strip above the panels (empty: no strip).
    pub title: String,
    /// The panels, laid out row by row; at least one is needed to render.
    pub panels: Vec<Panel>,
    /// Panels per row (at least 1 to render; more columns than panels are not left empty).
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

    /// The figure with `panel` added after the others.
    pub fn with_panel(mut self, panel: Panel) -> Self {
        self.panels.push(panel);
        self
    }

    /// The figure with each panel `width` × `height` pixels (at least [`MIN_PANEL_SIZE`]).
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

    /// (columns, rows) of the panel grid.
    pub(crate) fn grid(&self) -> (usize, usize) {
        let n = self.panels.len();
        let cols = self.columns.clamp(1, n.max(1));
        (cols, n.div_ceil(cols))
    }
}
