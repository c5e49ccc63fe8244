//! Elevation profiles: a CSV of `position_m` (or `position_km`) and `elevation_m`, optional
//! `curve_radius_m` and `speed_limit_kmh`, one header line, `#` comments.
//!
//! The elevation is linear between points. Grades are the rise over run of that line across
//! steps of the smoothing length L from the first point (the last step takes a remainder shorter
//! than L/2; a longer one is its own step): the mean grade over each step, in ‰. A row's radius
//! and speed limit hold from its position to the next row's, as in our track CSV.

use super::{RawLine, Steps};
use crate::error::{InputError, InputErrors, Location, Result};
use crate::track::load::{locate_columns, MAX_GRADIENT_PERMILLE, MIN_CURVE_RADIUS_M};
use crate::track::DEFAULT_SPEED_LIMIT_KMH;
use std::path::Path;

/// Default smoothing length, m. Assumption: long enough that elevation noise of a few cm per
/// point (survey or GNSS data) stays below 0.5 ‰, short against the constant-grade sections of
/// a main line (hundreds of metres) and the 1.5 km spacing of the trains.
pub const DEFAULT_SMOOTHING_M: f64 = 200.0;
/// Allowed smoothing lengths, m.
pub const SMOOTHING_RANGE_M: (f64, f64) = (1.0, 10_000.0);
/// Plausible elevations, m (Dead Sea shore to above the highest railway, 5072 m at Tanggula).
pub const ELEVATION_RANGE_M: (f64, f64) = (-500.0, 6000.0);

const COLUMNS: [&str; 5] = [
    "position_m",
    "position_km",
    "elevation_m",
    "curve_radius_m",
    "speed_limit_kmh",
];

/// One data row, in m and km/h.
#[derive(Debug, Clone, Copy)]
struct Point {
    line: usize,
    position_m: f64,
    elevation_m: f64,
    radius_m: Option<f64>,
    limit_kmh: Option<f64>,
}

/// Reads an elevation CSV and computes its grade steps over `smooth_m` (default
/// [`DEFAULT_SMOOTHING_M`]).
pub fn read(bytes: &[u8], origin: &Path, smooth_m: Option<f64>) -> Result<RawLine> {
    let length_m = smooth_m.unwrap_or(DEFAULT_SMOOTHING_M);
    let (lo, hi) = SMOOTHING_RANGE_M;
    if !(lo..=hi).contains(&length_m) {
        let message = format!("the smoothing length must lie in [{lo}, {hi}] m");
        return Err(super::option_error("--smooth-m", length_m, message));
    }
    let mut reader = csv::ReaderBuilder::new()
        .flexible(true)
        .trim(csv::Trim::All)
        .comment(Some(b'#'))
        .from_reader(bytes);
    let columns = Columns::read(&mut reader, origin)?;
    let points = read_points(&mut reader, &columns, origin)?;
    if points.len() < 2 {
        let message = format!(
            "an elevation profile needs at least 2 points, found {}",
            points.len()
        );
        return Err(InputError::new(origin, Location::File, "", message).into());
    }
    let gradient_permille = grade_steps(&points, length_m, origin)?;
    let rows = &points[..points.len() - 1];
    let mut notes = vec![format!(
        "grades are the mean rise/run of the elevation over steps of {length_m} m{}",
        if smooth_m.is_none() {
            " (the default; change with --smooth-m)"
        } else {
            ""
        }
    )];
    if columns.index[3].is_none() {
        notes.push("no curve_radius_m column: straight track assumed".into());
    }
    if columns.index[4].is_none() {
        notes.push(format!(
            "no speed_limit_kmh column: {DEFAULT_SPEED_LIMIT_KMH} km/h assumed (docs/method.md §3.4)"
        ));
    }
    Ok(RawLine {
        start_m: points[0].position_m,
        end_m: points[points.len() - 1].position_m,
        gradient_permille,
        curve_radius_m: rows.iter().map(|p| (p.position_m, p.radius_m)).collect(),
        speed_limit_kmh: rows
            .iter()
            .map(|p| (p.position_m, p.limit_kmh.unwrap_or(DEFAULT_SPEED_LIMIT_KMH)))
            .collect(),
        notes,
        smoothing_m: Some(length_m),
    })
}

/// Where each of [`COLUMNS`] is, and the header's width.
struct Columns {
    index: [Option<usize>; 5],
    width: usize,
}

impl Columns {
    fn read(reader: &mut csv::Reader<&[u8]>, origin: &Path) -> Result<Columns> {
        let err = |value: &str, message: String| {
            InputError::new(origin, Location::Line(1), value, message)
        };
        let headers = reader
            .headers()
            .map_err(|e| err("", format!("cannot read the header: {e}")))?
            .clone();
        let mut errors = Vec::new();
        let hint = " (positions and elevations in metres, or positions in km)";
        let index = locate_columns(&headers, &COLUMNS, origin, hint, &mut errors);
        match (index[0], index[1]) {
            (Some(_), Some(_)) => errors.push(err(
                "",
                "give `position_m` or `position_km`, not both".into(),
            )),
            (None, None) => errors.push(err(
                "",
                "missing required column `position_m` (or `position_km`)".into(),
            )),
            _ => {}
        }
        if index[2].is_none() {
            errors.push(err("", "missing required column `elevation_m`".into()));
        }
        match errors.is_empty() {
            true => Ok(Columns {
                index,
                width: headers.len(),
            }),
            false => Err(InputErrors(errors).into()),
        }
    }
}

/// The data rows, positions strictly increasing; every problem reported.
fn read_points(
    reader: &mut csv::Reader<&[u8]>,
    columns: &Columns,
    origin: &Path,
) -> Result<Vec<Point>> {
    let mut points: Vec<Point> = Vec::new();
    let mut errors = Vec::new();
    for record in reader.records() {
        let record = match record {
            Ok(r) => r,
            Err(e) => {
                let line = e.position().map_or(0, |p| p.line() as usize);
                errors.push(InputError::new(
                    origin,
                    Location::Line(line),
                    "",
                    format!("malformed CSV: {e}"),
                ));
                continue;
            }
        };
        if record.iter().all(str::is_empty) {
            continue;
        }
        let line = record.position().map_or(0, |p| p.line() as usize);
        let mut row = Row {
            origin,
            line,
            errors: &mut errors,
        };
        let Some(point) = row.point(&record, columns) else {
            continue;
        };
        if let Some(prev) = points.last() {
            if point.position_m <= prev.position_m {
                let message = format!(
                    "positions must increase strictly: line {} has {} m",
                    prev.line, prev.position_m
                );
                row.error(&point.position_m.to_string(), message);
                continue;
            }
        }
        points.push(point);
    }
    match errors.is_empty() {
        true => Ok(points),
        false => Err(InputErrors(errors).into()),
    }
}

/// One data line being read; its problems go to `errors`.
struct Row<'a> {
    origin: &'a Path,
    line: usize,
    errors: &'a mut Vec<InputError>,
}

impl Row<'_> {
    fn error(&mut self, value: &str, message: impl Into<String>) {
        self.errors.push(InputError::new(
            self.origin,
            Location::Line(self.line),
            value,
            message,
        ));
    }

    fn point(&mut self, record: &csv::StringRecord, c: &Columns) -> Option<Point> {
        if record.len() != c.width {
            let message = format!(
                "expected {} fields as in the header, found {}",
                c.width,
                record.len()
            );
            self.error(&record.iter().collect::<Vec<_>>().join(","), message);
            return None;
        }
        let km = c.index[1].is_some();
        let position = self.number(
            record,
            c.index[0].or(c.index[1]),
            if km { 1 } else { 0 },
            true,
        );
        let elevation = self.number(record, c.index[2], 2, true);
        let radius = self.number(record, c.index[3], 3, false);
        let limit = self.number(record, c.index[4], 4, false);
        let (Some(Some(x)), Some(Some(z)), Some(r), Some(v)) = (position, elevation, radius, limit)
        else {
            return None;
        };
        let (lo, hi) = ELEVATION_RANGE_M;
        if !(lo..=hi).contains(&z) {
            let message = format!(
                "`elevation_m` must lie in [{lo}, {hi}] m: is it in another unit than metres?"
            );
            self.error(&z.to_string(), message);
            return None;
        }
        let position_m = if km { x * 1000.0 } else { x };
        if let Some(why) = crate::track::position_out_of_range(position_m) {
            let column = if km { "position_km" } else { "position_m" };
            self.error(&x.to_string(), format!("`{column}`: {why}"));
            return None;
        }
        Some(Point {
            line: self.line,
            position_m,
            elevation_m: z,
            radius_m: self.radius(r)?,
            limit_kmh: self.limit(v)?,
        })
    }

    /// Column `k`: `Some(None)` when absent or empty and optional, `None` when wrong.
    fn number(
        &mut self,
        record: &csv::StringRecord,
        at: Option<usize>,
        k: usize,
        required: bool,
    ) -> Option<Option<f64>> {
        let Some(i) = at else { return Some(None) };
        let text = &record[i];
        if text.is_empty() && !required {
            return Some(None);
        }
        match text.parse::<f64>() {
            Ok(v) if v.is_finite() => Some(Some(v)),
            _ => {
                self.error(text, format!("`{}` must be a finite number", COLUMNS[k]));
                None
            }
        }
    }

    /// 0 or empty is straight track.
    fn radius(&mut self, r: Option<f64>) -> Option<Option<f64>> {
        match r {
            Some(0.0) => Some(None),
            Some(r) if r < MIN_CURVE_RADIUS_M => {
                let message = format!(
                    "`curve_radius_m` must be 0 (straight) or at least {MIN_CURVE_RADIUS_M} m"
                );
                self.error(&r.to_string(), message);
                None
            }
            r => Some(r),
        }
    }

    fn limit(&mut self, v: Option<f64>) -> Option<Option<f64>> {
        match v {
            Some(v) if !(v > 0.0 && v <= 400.0) => {
                self.error(
                    &v.to_string(),
                    "`speed_limit_kmh` must lie in (0, 400] km/h",
                );
                None
            }
            v => Some(v),
        }
    }
}

/// Elevation at `x` on the polyline through the points.
fn elevation_at(points: &[Point], x: f64) -> f64 {
    let k = points
        .partition_point(|p| p.position_m <= x)
        .clamp(1, points.len() - 1);
    let (a, b) = (points[k - 1], points[k]);
    let t = (x - a.position_m) / (b.position_m - a.position_m);
    a.elevation_m + t * (b.elevation_m - a.elevation_m)
}

/// Step boundaries from the first point every `length_m`; a remainder shorter than half a step
/// joins the last step.
pub fn step_boundaries(start_m: f64, end_m: f64, length_m: f64) -> Vec<f64> {
    let n = ((end_m - start_m) / length_m).floor() as usize;
    let mut b: Vec<f64> = (0..=n).map(|k| start_m + k as f64 * length_m).collect();
    let remainder = end_m - b[n];
    if n > 0 && remainder < 0.5 * length_m {
        b[n] = end_m;
    } else if remainder > 0.0 {
        b.push(end_m);
    }
    b
}

/// The grade of each step, ‰; a step beyond ±[`MAX_GRADIENT_PERMILLE`] is an error naming the
/// lines around it.
fn grade_steps(points: &[Point], length_m: f64, origin: &Path) -> Result<Steps<f64>> {
    let (start, end) = (points[0].position_m, points[points.len() - 1].position_m);
    let b = step_boundaries(start, end, length_m);
    let mut steps = Vec::with_capacity(b.len() - 1);
    for w in b.windows(2) {
        let g = (elevation_at(points, w[1]) - elevation_at(points, w[0])) / (w[1] - w[0]) * 1000.0;
        if g.abs() > MAX_GRADIENT_PERMILLE {
            let first = points[points.partition_point(|p| p.position_m <= w[0]).max(1) - 1].line;
            let last = points[points
                .partition_point(|p| p.position_m < w[1])
                .min(points.len() - 1)]
            .line;
            let message = format!(
                "the grade over {:.1}–{:.1} m is beyond ±{MAX_GRADIENT_PERMILLE} ‰, steeper than any \
                 adhesion railway: are the positions in km (then name the column `position_km`) or \
                 the elevations in another unit than metres?",
                w[0], w[1]
            );
            let loc = Location::Line(first);
            let value = format!("{g:.1} ‰ (lines {first}–{last})");
            return Err(InputError::new(origin, loc, value, message).into());
        }
        steps.push((w[0], g));
    }
    Ok(steps)
}
