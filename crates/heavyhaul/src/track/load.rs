//! Reading a track profile from CSV (docs/method.md §3.4):
//! `position_m, gradient_permille[, curve_radius_m][, speed_limit_kmh]`, one header line, columns
//! in any order. Every problem is reported with the file, the line and the value.

use super::{Segment, TrackProfile, DEFAULT_SPEED_LIMIT_KMH};
use crate::error::{InputError, InputErrors, Location};
use crate::text::did_you_mean;
use std::path::Path;

const COLUMNS: [&str; 4] = [
    "position_m",
    "gradient_permille",
    "curve_radius_m",
    "speed_limit_kmh",
];

/// Largest gradient magnitude accepted, ‰: steeper than any adhesion railway.
pub const MAX_GRADIENT_PERMILLE: f64 = 60.0;
/// Smallest curve radius accepted, m.
pub const MIN_CURVE_RADIUS_M: f64 = 100.0;

/// Loads a profile from a file.
pub fn load_track_csv(path: &Path) -> Result<TrackProfile, InputErrors> {
    let bytes = std::fs::read(path).map_err(|e| {
        InputError::new(
            path,
            Location::File,
            "",
            format!("cannot read the track file: {e}"),
        )
    })?;
    parse_track_csv(&bytes, path)
}

/// Parses CSV bytes; `origin` names the source in error messages.
pub fn parse_track_csv(bytes: &[u8], origin: &Path) -> Result<TrackProfile, InputErrors> {
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(true)
        .flexible(true)
        .trim(csv::Trim::All)
        .comment(Some(b'#'))
        .from_reader(bytes);
    let columns = read_header(&mut reader, origin)?;
    let rows = read_rows(&mut reader, &columns, origin)?;
    close_profile(rows, origin)
}

/// Where each known column is in the file, and how many columns the header has.
struct Columns {
    index: [Option<usize>; 4],
    width: usize,
}

fn error_at(origin: &Path, loc: Location, value: &str, message: impl Into<String>) -> InputError {
    InputError::new(origin, loc, value, message)
}

/// Where each of `known` stands in a CSV header (line 1); an unknown column ("did you mean",
/// the allowed ones and `allowed_hint` after them) or one given twice is an error.
pub(crate) fn locate_columns<const N: usize>(
    headers: &csv::StringRecord,
    known: &[&str; N],
    origin: &Path,
    allowed_hint: &str,
    errors: &mut Vec<InputError>,
) -> [Option<usize>; N] {
    let mut index = [None; N];
    for (i, name) in headers.iter().enumerate() {
        match known.iter().position(|c| *c == name) {
            Some(k) if index[k].is_some() => errors.push(error_at(
                origin,
                Location::Line(1),
                name,
                "column appears twice",
            )),
            Some(k) => index[k] = Some(i),
            None => {
                let message = format!(
                    "unknown column{}; allowed: {}{allowed_hint}",
                    did_you_mean(name, known),
                    known.join(", ")
                );
                errors.push(error_at(origin, Location::Line(1), name, message));
            }
        }
    }
    index
}

/// The header line: every column known, none twice, the required ones present.
fn read_header(reader: &mut csv::Reader<&[u8]>, origin: &Path) -> Result<Columns, InputErrors> {
    let line1 = Location::Line(1);
    let headers = reader
        .headers()
        .map_err(|e| {
            error_at(
                origin,
                line1.clone(),
                "",
                format!("cannot read the header: {e}"),
            )
        })?
        .clone();
    if headers.is_empty() || (headers.len() == 1 && headers[0].is_empty()) {
        let message = format!(
            "the track file is empty: expected a header with columns {}",
            COLUMNS[..2].join(", ")
        );
        return Err(error_at(origin, Location::File, "", message).into());
    }
    let mut errors = Vec::new();
    let index = locate_columns(&headers, &COLUMNS, origin, "", &mut errors);
    for (k, column) in COLUMNS.iter().enumerate().take(2) {
        if index[k].is_none() {
            let message = format!("missing required column `{column}`");
            errors.push(error_at(origin, line1.clone(), "", message));
        }
    }
    match errors.is_empty() {
        true => Ok(Columns {
            index,
            width: headers.len(),
        }),
        false => Err(InputErrors(errors)),
    }
}

/// The data rows as (line, segment), positions strictly increasing; every problem reported.
fn read_rows(
    reader: &mut csv::Reader<&[u8]>,
    columns: &Columns,
    origin: &Path,
) -> Result<Vec<(usize, Segment)>, InputErrors> {
    let mut rows: Vec<(usize, Segment)> = Vec::new();
    let mut errors = Vec::new();
    for record in reader.records() {
        let record = match record {
            Ok(r) => r,
            Err(e) => {
                let line = e.position().map_or(0, |p| p.line() as usize);
                let message = format!("malformed CSV: {e}");
                errors.push(error_at(origin, Location::Line(line), "", message));
                continue;
            }
        };
        let line = record.position().map_or(0, |p| p.line() as usize);
        let mut row = Row {
            origin,
            line,
            errors: &mut errors,
        };
        let Some(segment) = row.segment(&record, columns) else {
            continue;
        };
        if let Some(&(prev_line, prev)) = rows.last() {
            if segment.start_m <= prev.start_m {
                let message = format!(
                    "`position_m` must increase strictly: line {prev_line} has {}",
                    prev.start_m
                );
                row.error(&segment.start_m.to_string(), message);
                continue;
            }
        }
        rows.push((line, segment));
    }
    match errors.is_empty() {
        true => Ok(rows),
        false => Err(InputErrors(errors)),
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
        let e = error_at(self.origin, Location::Line(self.line), value, message);
        self.errors.push(e);
    }

    /// The segment a line starts; `None` when it is blank or cannot give one.
    fn segment(&mut self, record: &csv::StringRecord, columns: &Columns) -> Option<Segment> {
        if record.iter().all(|f| f.is_empty()) {
            return None;
        }
        if record.len() != columns.width {
            let message = format!(
                "expected {} fields as in the header, found {}",
                columns.width,
                record.len()
            );
            self.error(&record.iter().collect::<Vec<_>>().join(","), message);
            return None;
        }
        let mut field =
            |k: usize, required: bool| self.field(record, columns.index[k], k, required);
        let (Some(pos), Some(grad), Some(radius), Some(limit)) = (
            field(0, true),
            field(1, true),
            field(2, false),
            field(3, false),
        ) else {
            return None;
        };
        let (pos, grad) = (pos.expect("required"), grad.expect("required"));
        if let Some(why) = super::position_out_of_range(pos) {
            self.error(&pos.to_string(), format!("`position_m`: {why}"));
            return None;
        }
        Some(Segment {
            start_m: pos,
            gradient_permille: self.gradient(grad),
            curve_radius_m: self.radius(radius),
            speed_limit_kmh: self.speed_limit(limit),
        })
    }

    /// Column `k` (at `index` in the record): `Some(None)` when absent or empty and optional,
    /// `None` when wrong.
    fn field(
        &mut self,
        record: &csv::StringRecord,
        index: Option<usize>,
        k: usize,
        required: bool,
    ) -> Option<Option<f64>> {
        let Some(i) = index else { return Some(None) };
        let text = &record[i];
        if text.is_empty() {
            if !required {
                return Some(None);
            }
            self.error(
                "",
                format!("`{}` is empty: a number is required", COLUMNS[k]),
            );
            return None;
        }
        match text.parse::<f64>() {
            Ok(v) if v.is_finite() => Some(Some(v)),
            _ => {
                self.error(text, format!("`{}` must be a finite number", COLUMNS[k]));
                None
            }
        }
    }

    fn gradient(&mut self, grad: f64) -> f64 {
        if grad.abs() > MAX_GRADIENT_PERMILLE {
            let message = format!(
                "`gradient_permille` must lie in [-{MAX_GRADIENT_PERMILLE}, {MAX_GRADIENT_PERMILLE}] ‰ (per mille, not percent)"
            );
            self.error(&grad.to_string(), message);
        }
        grad
    }

    /// 0 or empty means straight track.
    fn radius(&mut self, radius: Option<f64>) -> Option<f64> {
        match radius {
            Some(0.0) => None,
            Some(r) if r < MIN_CURVE_RADIUS_M => {
                let message = format!(
                    "`curve_radius_m` must be 0 (straight) or at least {MIN_CURVE_RADIUS_M} m"
                );
                self.error(&r.to_string(), message);
                None
            }
            r => r,
        }
    }

    fn speed_limit(&mut self, limit: Option<f64>) -> f64 {
        match limit {
            Some(v) if !(v > 0.0 && v <= 400.0) => {
                self.error(
                    &v.to_string(),
                    "`speed_limit_kmh` must lie in (0, 400] km/h",
                );
                DEFAULT_SPEED_LIMIT_KMH
            }
            Some(v) => v,
            None => DEFAULT_SPEED_LIMIT_KMH,
        }
    }
}

/// The profile of the rows: the last one only closes it.
fn close_profile(
    mut rows: Vec<(usize, Segment)>,
    origin: &Path,
) -> Result<TrackProfile, InputErrors> {
    if rows.len() < 2 {
        let message = format!(
            "a track profile needs at least 2 data rows (the last one closes the profile), found {}",
            rows.len()
        );
        return Err(error_at(origin, Location::File, "", message).into());
    }
    let end = rows.pop().expect("two rows").1.start_m;
    let segments: Vec<Segment> = rows.into_iter().map(|(_, s)| s).collect();
    TrackProfile::new(&segments, end)
        .map_err(|e| error_at(origin, Location::File, "", e.to_string()).into())
}

/// Writes a profile as CSV (the same format the loader reads), closing row included.
pub fn write_track_csv(
    profile: &TrackProfile,
    out: &mut impl std::io::Write,
) -> std::io::Result<()> {
    writeln!(
        out,
        "position_m,gradient_permille,curve_radius_m,speed_limit_kmh"
    )?;
    let segs = profile.segments();
    for s in &segs {
        writeln!(
            out,
            "{:.1},{:.4},{},{:.1}",
            s.start_m,
            s.gradient_permille,
            s.curve_radius_m
                .map_or("0".to_string(), |r| format!("{r:.0}")),
            s.speed_limit_kmh
        )?;
    }
    let last = segs.last().expect("non-empty");
    writeln!(
        out,
        "{:.1},{:.4},0,{:.1}",
        profile.end_m(),
        last.gradient_permille,
        last.speed_limit_kmh
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(s: &str) -> Result<TrackProfile, InputErrors> {
        parse_track_csv(s.as_bytes(), Path::new("t.csv"))
    }

    fn first_message(s: &str) -> String {
        parse(s).unwrap_err().0[0].to_string()
    }

    #[test]
    fn reads_a_minimal_profile() {
        let p = parse("position_m,gradient_permille\n0,1.5\n100,-2\n200,0\n").unwrap();
        assert_eq!(p.segment_count(), 2);
        assert_eq!(p.end_m(), 200.0);
        assert_eq!(p.gradient_permille_at(150.0).unwrap(), -2.0);
        assert!((p.speed_limit_mps_at(0.0).unwrap() - 80.0 / 3.6).abs() < 1e-12);
    }

    #[test]
    fn columns_in_any_order_with_optional_ones() {
        let p = parse(
            "speed_limit_kmh,curve_radius_m,gradient_permille,position_m\n70,800,1,0\n80,0,2,50\n80,,2,90\n",
        )
        .unwrap();
        assert_eq!(p.curve_radius_m_at(10.0).unwrap(), Some(800.0));
        assert_eq!(p.curve_radius_m_at(60.0).unwrap(), None);
    }

    #[test]
    fn round_trip_through_writer() {
        let p =
            parse("position_m,gradient_permille,curve_radius_m\n0,1.5,0\n100,-2,1000\n200,0,0\n")
                .unwrap();
        let mut buf = Vec::new();
        write_track_csv(&p, &mut buf).unwrap();
        let q = parse(std::str::from_utf8(&buf).unwrap()).unwrap();
        assert_eq!(p, q);
    }

    #[test]
    fn bad_inputs_name_the_place() {
        let cases: &[(&str, &str)] = &[
            ("", "empty"),
            ("position_m,gradient_permille\n", "at least 2 data rows"),
            (
                "position_m\n0\n1\n",
                "missing required column `gradient_permille`",
            ),
            (
                "position_m,gradient\n0,1\n",
                "did you mean `gradient_permille`",
            ),
            ("position_m,gradient_permille\n0,1\n0,2\n", "line 3"),
            (
                "position_m,gradient_permille\n0,1\n10,NaN\n",
                "line 3: value `NaN`",
            ),
            (
                "position_m,gradient_permille\n0,abc\n10,1\n",
                "line 2: value `abc`",
            ),
            (
                "position_m,gradient_permille\n0,1\n10\n",
                "expected 2 fields",
            ),
            ("position_m,gradient_permille\n0,40000\n10,1\n", "per mille"),
            (
                "position_m,gradient_permille,curve_radius_m\n0,1,-5\n10,1,0\n",
                "curve_radius_m",
            ),
            (
                "position_m,gradient_permille,speed_limit_kmh\n0,1,0\n10,1,80\n",
                "speed_limit_kmh",
            ),
            (
                "position_m,gradient_permille\n5,1\n,1\n",
                "`position_m` is empty",
            ),
        ];
        for (input, needle) in cases {
            let msg = first_message(input);
            assert!(msg.contains("t.csv"), "{msg}");
            assert!(
                msg.contains(needle),
                "input {input:?}: message {msg:?} lacks {needle:?}"
            );
        }
    }
}
