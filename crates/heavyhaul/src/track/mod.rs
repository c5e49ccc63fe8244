//! The line: gradient, curvature and speed limit as piecewise-constant functions of position
//! (docs/method.md §3.4), loaded from CSV ([`load_track_csv`]), generated ([`synthetic`]) or
//! converted from other formats ([`import`]).

pub mod import;
pub(crate) mod load;
pub(crate) mod random_line;
pub mod synthetic;

pub use load::{
    load_track_csv, parse_track_csv, write_track_csv, MAX_GRADIENT_PERMILLE, MIN_CURVE_RADIUS_M,
};
pub use random_line::{random_line, RANDOM_LINE_LENGTH_M, RANDOM_LINE_MAX_PERMILLE};

use crate::error::{Error, Result};
use crate::units::kmh_to_mps;
use serde::Serialize;

/// Line speed limit where the profile gives none, km/h (docs/method.md §3.4).
pub const DEFAULT_SPEED_LIMIT_KMH: f64 = 80.0;

/// The farthest a line position may lie from 0, m: 10,000 km, beyond the longest railway line
/// (the Trans-Siberian, 9,289 km). A position beyond it is a typo or another unit, and the
/// line's grids (a sample every 10 m for the checks, the envelope and the gap table) would not
/// fit in memory.
pub const MAX_POSITION_M: f64 = 1.0e7;

/// Why `position_m` cannot be a line position, or `None` when it can.
pub(crate) fn position_out_of_range(position_m: f64) -> Option<String> {
    (position_m.abs() > MAX_POSITION_M).then(|| {
        format!(
            "positions must lie within ±{:.0} km of 0 (longer than any railway line): is it a typo, or in another unit than metres?",
            MAX_POSITION_M / 1e3
        )
    })
}

/// A track profile. Row k of the source starts segment k, which runs to row k + 1; the last row
/// closes the profile (it marks the end position, its other values are not used). Evaluating a
/// position outside `[start_m, end_m]` is an error, never an extrapolation.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TrackProfile {
    /// Segment boundaries, strictly increasing, length = segments + 1.
    boundaries_m: Vec<f64>,
    /// Gradient of each segment in ‰, positive uphill in the running direction.
    gradient_permille: Vec<f64>,
    /// Curve radius of each segment in m; `None` on straight track.
    curve_radius_m: Vec<Option<f64>>,
    /// Speed limit of each segment in m/s.
    speed_limit_mps: Vec<f64>,
}

/// One segment's data, as given to [`TrackProfile::new`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    /// Where the segment starts, m; it runs to the next segment's start (or the profile's end).
    pub start_m: f64,
    /// Gradient i, ‰, positive uphill in the running direction.
    pub gradient_permille: f64,
    /// Curve radius R, m; `None` on straight track.
    pub curve_radius_m: Option<f64>,
    /// Line speed limit over the segment, km/h.
    pub speed_limit_kmh: f64,
}

impl TrackProfile {
    /// Builds a profile from segments (in order) and the end position. The loaders validate their
    /// input first; this checks the invariants again so that a profile can never be ill-formed.
    pub fn new(segments: &[Segment], end_m: f64) -> Result<Self> {
        if segments.is_empty() {
            return Err(Error::Other(
                "a track profile needs at least one segment".into(),
            ));
        }
        let mut boundaries_m: Vec<f64> = segments.iter().map(|s| s.start_m).collect();
        boundaries_m.push(end_m);
        if boundaries_m.iter().any(|x| !x.is_finite())
            || boundaries_m.windows(2).any(|w| w[1] <= w[0])
        {
            return Err(Error::Other(
                "track positions must be finite and strictly increasing".into(),
            ));
        }
        for &x in [boundaries_m[0], end_m].iter() {
            if let Some(why) = position_out_of_range(x) {
                return Err(Error::Other(format!("track position {x} m: {why}")));
            }
        }
        Ok(TrackProfile {
            boundaries_m,
            gradient_permille: segments.iter().map(|s| s.gradient_permille).collect(),
            curve_radius_m: segments.iter().map(|s| s.curve_radius_m).collect(),
            speed_limit_mps: segments
                .iter()
                .map(|s| kmh_to_mps(s.speed_limit_kmh))
                .collect(),
        })
    }

    /// Position where the profile starts, m.
    pub fn start_m(&self) -> f64 {
        self.boundaries_m[0]
    }
    /// Position where the profile ends, m (the last row of the source).
    pub fn end_m(&self) -> f64 {
        *self.boundaries_m.last().expect("non-empty")
    }
    /// Length of the profile, end minus start, m.
    pub fn length_m(&self) -> f64 {
        self.end_m() - self.start_m()
    }
    /// Number of piecewise-constant segments.
    pub fn segment_count(&self) -> usize {
        self.gradient_permille.len()
    }

    /// Index of the segment holding `position_m` (the end position belongs to the last segment).
    pub fn segment_index(&self, position_m: f64) -> Result<usize> {
        if !(position_m >= self.start_m() && position_m <= self.end_m()) {
            return Err(Error::OffTrack {
                position_m,
                start_m: self.start_m(),
                end_m: self.end_m(),
            });
        }
        // partition_point: first boundary > position; segment = that − 1.
        let k = self.boundaries_m.partition_point(|&b| b <= position_m);
        Ok(k.saturating_sub(1).min(self.segment_count() - 1))
    }

    /// Gradient i at `position_m`, ‰ (positive uphill); an [`Error::OffTrack`] off the profile.
    pub fn gradient_permille_at(&self, position_m: f64) -> Result<f64> {
        Ok(self.gradient_permille[self.segment_index(position_m)?])
    }

    /// Curve radius at `position_m`, m (`None` on straight track); an error off the profile.
    pub fn curve_radius_m_at(&self, position_m: f64) -> Result<Option<f64>> {
        Ok(self.curve_radius_m[self.segment_index(position_m)?])
    }

    /// Line speed limit at `position_m`, m/s; an error off the profile.
    pub fn speed_limit_mps_at(&self, position_m: f64) -> Result<f64> {
        Ok(self.speed_limit_mps[self.segment_index(position_m)?])
    }

    /// Specific additional resistance (gradient + curve, eq. 3) in N/kN at a position:
    /// i + 600/R, with no curve term on straight track.
    pub fn specific_grade_at(&self, position_m: f64) -> Result<f64> {
        Ok(self.specific_grade_of_segment(self.segment_index(position_m)?))
    }

    fn specific_grade_of_segment(&self, k: usize) -> f64 {
        self.gradient_permille[k] + self.curve_radius_m[k].map_or(0.0, |r| 600.0 / r)
    }

    /// Lowest speed limit over `[from_m, to_m]`, m/s.
    pub fn min_speed_limit_mps(&self, from_m: f64, to_m: f64) -> Result<f64> {
        let (a, b) = (self.segment_index(from_m)?, self.segment_index(to_m)?);
        let (a, b) = (a.min(b), a.max(b));
        Ok(self.speed_limit_mps[a..=b]
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min))
    }

    /// The same line run the other way: positions from the far end, gradients negated.
    pub fn reversed(&self) -> Result<Self> {
        let (start, end) = (self.start_m(), self.end_m());
        let segments: Vec<Segment> = (0..self.segment_count())
            .rev()
            .map(|k| Segment {
                start_m: start + end - self.boundaries_m[k + 1],
                gradient_permille: -self.gradient_permille[k],
                curve_radius_m: self.curve_radius_m[k],
                speed_limit_kmh: self.speed_limit_mps[k] * 3.6,
            })
            .collect();
        TrackProfile::new(&segments, end)
    }

    /// Where a lower speed limit begins within `(from_m, to_m]`: (its start, m; the limit, m/s),
    /// in order along the line.
    pub fn limit_drops(
        &self,
        from_m: f64,
        to_m: f64,
    ) -> Result<impl Iterator<Item = (f64, f64)> + '_> {
        let (a, b) = (self.segment_index(from_m)?, self.segment_index(to_m)?);
        Ok((a + 1..=b.max(a))
            .filter(|&k| self.speed_limit_mps[k] < self.speed_limit_mps[k - 1])
            .map(|k| (self.boundaries_m[k], self.speed_limit_mps[k])))
    }

    /// Sums `weight_j · (i + 600/R)(head − offset_j)` over points given by their offsets behind
    /// `head_m`, offsets non-decreasing. One binary search, then a walk backwards: O(points +
    /// segments spanned). This is the per-vehicle summation of docs/method.md §3.3.
    pub fn weighted_grade_sum(&self, head_m: f64, offsets_weights: &[(f64, f64)]) -> Result<f64> {
        let Some(&(last_offset, _)) = offsets_weights.last() else {
            return Ok(0.0);
        };
        // Both ends must be on the profile.
        self.segment_index(head_m - last_offset)?;
        let mut k = self.segment_index(head_m)?;
        let mut sum = 0.0;
        for &(offset, weight) in offsets_weights {
            let x = head_m - offset;
            while k > 0 && x < self.boundaries_m[k] {
                k -= 1;
            }
            sum += weight * self.specific_grade_of_segment(k);
        }
        Ok(sum)
    }

    /// Samples of (position, gradient ‰) at every segment start, for plots.
    pub fn gradient_steps(&self) -> Vec<(f64, f64)> {
        self.boundaries_m[..self.segment_count()]
            .iter()
            .copied()
            .zip(self.gradient_permille.iter().copied())
            .collect()
    }

    /// The segments as given.
    pub fn segments(&self) -> Vec<Segment> {
        (0..self.segment_count())
            .map(|k| Segment {
                start_m: self.boundaries_m[k],
                gradient_permille: self.gradient_permille[k],
                curve_radius_m: self.curve_radius_m[k],
                speed_limit_kmh: crate::units::mps_to_kmh(self.speed_limit_mps[k]),
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn profile() -> TrackProfile {
        let seg = |s, g, r, v| Segment {
            start_m: s,
            gradient_permille: g,
            curve_radius_m: r,
            speed_limit_kmh: v,
        };
        TrackProfile::new(
            &[
                seg(0.0, 1.0, None, 80.0),
                seg(100.0, -2.0, Some(600.0), 70.0),
                seg(250.0, 3.0, None, 80.0),
            ],
            400.0,
        )
        .unwrap()
    }

    #[test]
    fn lookup_is_piecewise_constant_and_closed() {
        let p = profile();
        assert_eq!(p.gradient_permille_at(0.0).unwrap(), 1.0);
        assert_eq!(p.gradient_permille_at(99.999).unwrap(), 1.0);
        assert_eq!(p.gradient_permille_at(100.0).unwrap(), -2.0);
        assert_eq!(p.gradient_permille_at(400.0).unwrap(), 3.0);
        // Curve adds 600/R = 1 N/kN.
        assert!((p.specific_grade_at(120.0).unwrap() - (-1.0)).abs() < 1e-12);
        assert!((p.speed_limit_mps_at(120.0).unwrap() - 70.0 / 3.6).abs() < 1e-12);
        assert!((p.min_speed_limit_mps(50.0, 300.0).unwrap() - 70.0 / 3.6).abs() < 1e-12);
    }

    #[test]
    fn off_profile_is_an_error() {
        let p = profile();
        assert!(matches!(
            p.gradient_permille_at(-0.1),
            Err(Error::OffTrack { .. })
        ));
        assert!(p.gradient_permille_at(400.1).is_err());
        assert!(p.gradient_permille_at(f64::NAN).is_err());
        assert!(p
            .weighted_grade_sum(50.0, &[(0.0, 1.0), (60.0, 1.0)])
            .is_err());
    }

    #[test]
    fn weighted_sum_matches_pointwise_sum() {
        let p = profile();
        let pts: Vec<(f64, f64)> = (0..30).map(|j| (j as f64 * 11.0, 1.0 + j as f64)).collect();
        let head = 390.0;
        let direct: f64 = pts
            .iter()
            .map(|&(o, w)| w * p.specific_grade_at(head - o).unwrap())
            .sum();
        let fast = p.weighted_grade_sum(head, &pts).unwrap();
        assert!((direct - fast).abs() < 1e-9, "{direct} vs {fast}");
    }
}
