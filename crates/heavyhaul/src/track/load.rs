//! Reading a track profile from CSV (SPEC §3.4):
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
    let err = |loc: Location, value: &str, msg: String| InputError::new(origin, loc, value, msg);
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(true)
        .flexible(true)
        .trim(csv::Trim::All)
        .comment(Some(b'#'))
        .from_reader(bytes);
    let headers = reader
        .headers()
        .map_err(|e| {
            err(
                Location::Line(1),
                "",
                format!("cannot read the header: {e}"),
            )
        })?
        .clone();
    if headers.is_empty() || (headers.len() == 1 && headers[0].is_empty()) {
        return Err(err(
            Location::File,
            "",
            format!(
                "the track file is empty: expected a header with columns {}",
                COLUMNS[..2].join(", ")
            ),
        )
        .into());
    }
    let mut col = [None; 4];
    let mut errors = Vec::new();
    for (i, name) in headers.iter().enumerate() {
        match COLUMNS.iter().position(|c| *c == name) {
            Some(k) if col[k].is_some() => {
                errors.push(err(Location::Line(1), name, "column appears twice".into()))
            }
            Some(k) => col[k] = Some(i),
            None => errors.push(err(
                Location::Line(1),
                name,
                format!(
                    "unknown column{}; allowed: {}",
                    did_you_mean(name, &COLUMNS),
                    COLUMNS.join(", ")
                ),
            )),
        }
    }
    for k in 0..2 {
        if col[k].is_none() {
            errors.push(err(
                Location::Line(1),
                "",
                format!("missing required column `{}`", COLUMNS[k]),
            ));
        }
    }
    if !errors.is_empty() {
        return Err(InputErrors(errors));
    }

    let mut rows: Vec<(usize, Segment)> = Vec::new();
    for record in reader.records() {
        let record = match record {
            Ok(r) => r,
            Err(e) => {
                let line = e.position().map_or(0, |p| p.line() as usize);
                errors.push(err(Location::Line(line), "", format!("malformed CSV: {e}")));
                continue;
            }
        };
        let line = record.position().map_or(0, |p| p.line() as usize);
        if record.iter().all(|f| f.is_empty()) {
            continue;
        }
        if record.len() != headers.len() {
            errors.push(err(
                Location::Line(line),
                &record.iter().collect::<Vec<_>>().join(","),
                format!(
                    "expected {} fields as in the header, found {}",
                    headers.len(),
                    record.len()
                ),
            ));
            continue;
        }
        let mut field = |k: usize, required: bool| -> Option<Option<f64>> {
            let Some(i) = col[k] else { return Some(None) };
            let text = &record[i];
            if text.is_empty() {
                if required {
                    errors.push(err(
                        Location::Line(line),
                        "",
                        format!("`{}` is empty: a number is required", COLUMNS[k]),
                    ));
                    return None;
                }
                return Some(None);
            }
            match text.parse::<f64>() {
                Ok(v) if v.is_finite() => Some(Some(v)),
                _ => {
                    errors.push(err(
                        Location::Line(line),
                        text,
                        format!("`{}` must be a finite number", COLUMNS[k]),
                    ));
                    None
                }
            }
        };
        let (Some(pos), Some(grad), Some(radius), Some(limit)) = (
            field(0, true),
            field(1, true),
            field(2, false),
            field(3, false),
        ) else {
            continue;
        };
        let (pos, grad) = (pos.expect("required"), grad.expect("required"));
        if grad.abs() > MAX_GRADIENT_PERMILLE {
            errors.push(err(
                Location::Line(line),
                &grad.to_string(),
                format!(
                    "`gradient_permille` must lie in [-{MAX_GRADIENT_PERMILLE}, {MAX_GRADIENT_PERMILLE}] ‰ (per mille, not percent)"
                ),
            ));
        }
        // 0 or empty radius means straight track.
        let radius = match radius {
            Some(0.0) => None,
            Some(r) if r < MIN_CURVE_RADIUS_M => {
                errors.push(err(
                    Location::Line(line),
                    &r.to_string(),
                    format!(
                        "`curve_radius_m` must be 0 (straight) or at least {MIN_CURVE_RADIUS_M} m"
                    ),
                ));
                None
            }
            r => r,
        };
        let limit = match limit {
            Some(v) if !(v > 0.0 && v <= 400.0) => {
                errors.push(err(
                    Location::Line(line),
                    &v.to_string(),
                    "`speed_limit_kmh` must lie in (0, 400] km/h".into(),
                ));
                DEFAULT_SPEED_LIMIT_KMH
            }
            Some(v) => v,
            None => DEFAULT_SPEED_LIMIT_KMH,
        };
        if let Some(&(prev_line, prev)) = rows.last() {
            if pos <= prev.start_m {
                errors.push(err(
                    Location::Line(line),
                    &pos.to_string(),
                    format!(
                        "`position_m` must increase strictly: line {prev_line} has {}",
                        prev.start_m
                    ),
                ));
                continue;
            }
        }
        rows.push((
            line,
            Segment {
                start_m: pos,
                gradient_permille: grad,
                curve_radius_m: radius,
                speed_limit_kmh: limit,
            },
        ));
    }
    if !errors.is_empty() {
        return Err(InputErrors(errors));
    }
    if rows.len() < 2 {
        return Err(err(
            Location::File,
            "",
            format!(
                "a track profile needs at least 2 data rows (the last one closes the profile), found {}",
                rows.len()
            ),
        )
        .into());
    }
    let end = rows.pop().expect("two rows").1.start_m;
    let segments: Vec<Segment> = rows.into_iter().map(|(_, s)| s).collect();
    TrackProfile::new(&segments, end).map_err(|e| err(Location::File, "", e.to_string()).into())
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
