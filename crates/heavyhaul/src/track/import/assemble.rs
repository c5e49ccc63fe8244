//! From a [`RawLine`] to a [`TrackProfile`]: the km window, re-basing to 0 m, rounding to the
//! track CSV's precision and merging of equal neighbours.
//!
//! The track CSV writes positions to 0.1 m, gradients to 0.0001 ‰, radii to 1 m and speed limits
//! to 0.1 km/h; rounding here first (n / 10 is the double nearest to the decimal the writer
//! prints) makes the written file load back as exactly this profile.

use super::{option_error, ImportOptions, RawLine, Steps};
use crate::error::Result;
use crate::track::{Segment, TrackProfile};

/// The part of the source that is converted, in the source's positions (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Window {
    /// Start of the window in the source's positions, m (included).
    pub from_m: f64,
    /// End of the window in the source's positions, m.
    pub to_m: f64,
    /// Whether the user asked for a cut (otherwise the whole line).
    pub cut: bool,
}

impl Window {
    /// The window of the options on this line; an error names the flag and the line's extent.
    pub fn of(raw: &RawLine, o: &ImportOptions) -> Result<Window> {
        let from_m = o.from_km.map_or(raw.start_m, |k| k * 1000.0);
        let to_m = o.to_km.map_or(raw.end_m, |k| k * 1000.0);
        let extent = format!(
            "the line runs from {:.3} to {:.3} km",
            raw.start_m / 1000.0,
            raw.end_m / 1000.0
        );
        if let Some(k) = o
            .from_km
            .filter(|_| from_m < raw.start_m || from_m >= raw.end_m)
        {
            return Err(option_error(
                "--from-km",
                k,
                format!("must lie on the line: {extent}"),
            ));
        }
        if let Some(k) = o.to_km.filter(|_| to_m <= raw.start_m || to_m > raw.end_m) {
            return Err(option_error(
                "--to-km",
                k,
                format!("must lie on the line: {extent}"),
            ));
        }
        if round_to(to_m - from_m, 10.0) <= 0.0 {
            let message = format!(
                "must be at least 0.1 m after --from-km ({:.4} km)",
                from_m / 1000.0
            );
            return Err(option_error("--to-km", to_m / 1000.0, message));
        }
        let cut = o.from_km.is_some() || o.to_km.is_some();
        Ok(Window { from_m, to_m, cut })
    }
}

/// `x` rounded to a multiple of `1 / per`: the double nearest to that decimal.
pub fn round_to(x: f64, per: f64) -> f64 {
    let r = (x * per).round() / per;
    if r == 0.0 {
        0.0 // no negative zero in the file
    } else {
        r
    }
}

/// The value of a step function at `x` (the last step starting at or before it).
pub fn value_at<T: Copy>(steps: &Steps<T>, x: f64) -> T {
    let k = steps.partition_point(|&(s, _)| s <= x);
    steps[k.saturating_sub(1)].1
}

/// The window's profile, re-based to 0 m.
pub fn profile(raw: &RawLine, w: &Window) -> Result<TrackProfile> {
    let local = |x: f64| round_to(x - w.from_m, 10.0);
    let end = local(w.to_m);
    // Every change inside the window starts a segment; changes that round onto the same 0.1 m
    // take the last one's values.
    let mut starts: Vec<(f64, f64)> = vec![(0.0, w.from_m)];
    let changes = raw
        .gradient_permille
        .iter()
        .map(|s| s.0)
        .chain(raw.curve_radius_m.iter().map(|s| s.0))
        .chain(raw.speed_limit_kmh.iter().map(|s| s.0));
    let mut inside: Vec<f64> = changes.filter(|&x| x > w.from_m && x < w.to_m).collect();
    inside.sort_by(f64::total_cmp);
    for x in inside {
        let q = local(x);
        if q >= end {
            continue;
        }
        match starts.last_mut() {
            Some(last) if last.0 == q => last.1 = x,
            _ => starts.push((q, x)),
        }
    }
    let mut segments: Vec<Segment> = Vec::with_capacity(starts.len());
    for (q, x) in starts {
        let s = Segment {
            start_m: q,
            gradient_permille: round_to(value_at(&raw.gradient_permille, x), 1e4),
            curve_radius_m: value_at(&raw.curve_radius_m, x).map(|r| round_to(r, 1.0)),
            speed_limit_kmh: round_to(value_at(&raw.speed_limit_kmh, x), 10.0),
        };
        let same = |p: &Segment| {
            p.gradient_permille == s.gradient_permille
                && p.curve_radius_m == s.curve_radius_m
                && p.speed_limit_kmh == s.speed_limit_kmh
        };
        if !segments.last().is_some_and(same) {
            segments.push(s);
        }
    }
    TrackProfile::new(&segments, end)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn raw() -> RawLine {
        RawLine {
            start_m: 1000.0,
            end_m: 5000.0,
            gradient_permille: vec![
                (1000.0, 2.0),
                (2000.0, -3.0),
                (2000.04, -1.0),
                (4000.0, -1.0),
            ],
            curve_radius_m: vec![(1000.0, None), (2500.0, Some(800.4)), (3000.0, None)],
            speed_limit_kmh: vec![(1000.0, 80.0), (3500.0, 70.0)],
            notes: vec![],
            smoothing_m: None,
        }
    }

    #[test]
    fn window_rebases_and_merges() {
        let opts = ImportOptions {
            from_km: Some(1.5),
            to_km: Some(4.5),
            ..Default::default()
        };
        let w = Window::of(&raw(), &opts).unwrap();
        let p = profile(&raw(), &w).unwrap();
        assert_eq!(p.start_m(), 0.0);
        assert_eq!(p.end_m(), 3000.0);
        // 2000 and 2000.04 round onto 500.0 m: the later change (−1 ‰) wins; 4000 changes nothing.
        let starts: Vec<f64> = p.segments().iter().map(|s| s.start_m).collect();
        assert_eq!(starts, vec![0.0, 500.0, 1000.0, 1500.0, 2000.0]);
        assert_eq!(p.gradient_permille_at(499.9).unwrap(), 2.0);
        assert_eq!(p.gradient_permille_at(500.0).unwrap(), -1.0);
        assert_eq!(p.curve_radius_m_at(1200.0).unwrap(), Some(800.0));
        assert!((p.speed_limit_mps_at(2900.0).unwrap() - 70.0 / 3.6).abs() < 1e-12);
    }

    #[test]
    fn window_outside_the_line_names_the_flag() {
        let bad = |from: Option<f64>, to: Option<f64>| {
            let o = ImportOptions {
                from_km: from,
                to_km: to,
                smooth_m: None,
            };
            Window::of(&raw(), &o).unwrap_err().to_string()
        };
        assert!(bad(Some(0.5), None).contains("--from-km"));
        assert!(bad(None, Some(6.0)).contains("1.000 to 5.000 km"));
        assert!(bad(Some(3.0), Some(3.0)).contains("--to-km"));
        assert!(bad(Some(3.0), Some(2.0)).contains("--to-km"));
    }

    #[test]
    fn rounding_gives_the_decimal_the_writer_prints() {
        for n in [1i64, 3, 496, 12345, -7] {
            let x = round_to(n as f64 / 10.0 + 1e-9, 10.0);
            assert_eq!(x, format!("{x:.1}").parse::<f64>().unwrap());
        }
        assert!(round_to(-0.00001, 1e4).is_sign_positive());
    }
}
