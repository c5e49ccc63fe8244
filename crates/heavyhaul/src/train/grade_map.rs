//! The train's gradient-and-curve force as an exact piecewise-constant function of its head
//! position, precomputed once per run. The force only changes when a vehicle's centre crosses a
//! segment boundary, i.e. at head positions boundary + offset_j; between two such events it is
//! constant. Sorting the events and accumulating their steps gives an O(log n) lookup that equals
//! the per-vehicle summation of docs/method.md §3.3 (checked against it in the tests) — the reference stays
//! [`super::Train::grade_force_n`].

use super::Train;
use crate::error::{Error, Result};
use crate::track::TrackProfile;

/// The train's gradient-and-curve force F_g (eq. 3 summed over the vehicles) against its head
/// position, exact and precomputed for a run (docs/method.md §3.3).
#[derive(Debug, Clone)]
pub struct GradeForceMap {
    /// Valid head positions: the whole train on the profile.
    start_m: f64,
    end_m: f64,
    /// Event positions (sorted) and the force from each event on, N; `force_n[0]` holds before
    /// the first event.
    breaks_m: Vec<f64>,
    force_n: Vec<f64>,
}

impl GradeForceMap {
    /// The map of `train` on `track`; an error when the track is shorter than the train.
    #[allow(clippy::needless_range_loop)]
    pub fn new(train: &Train, track: &TrackProfile) -> Result<Self> {
        let offsets = train.consist.vehicle_centre_offsets_m();
        let last = offsets.last().copied().unwrap_or(0.0);
        let start_m = track.start_m() + last;
        let end_m = track.end_m();
        if start_m > end_m {
            return Err(Error::Other(format!(
                "the track ({:.0} m) is shorter than the train ({last:.0} m)",
                track.length_m()
            )));
        }
        let segs = track.segments();
        let grade = |k: usize| {
            segs[k].gradient_permille + segs[k].curve_radius_m.map_or(0.0, |r| 600.0 / r)
        };
        let weights: Vec<f64> = train
            .consist
            .vehicles
            .iter()
            .map(|v| v.mass_kg * crate::units::G / 1000.0)
            .collect();
        let mut events: Vec<(f64, f64)> = Vec::with_capacity(segs.len() * offsets.len());
        for k in 1..segs.len() {
            let step = grade(k) - grade(k - 1);
            if step == 0.0 {
                continue;
            }
            for (o, w) in offsets.iter().zip(&weights) {
                let h = segs[k].start_m + o;
                if h > start_m && h <= end_m {
                    events.push((h, w * step));
                }
            }
        }
        events.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut force = train.grade_force_n(track, start_m)?;
        let mut breaks_m = Vec::with_capacity(events.len());
        let mut force_n = Vec::with_capacity(events.len() + 1);
        force_n.push(force);
        for (h, df) in events {
            force += df;
            breaks_m.push(h);
            force_n.push(force);
        }
        Ok(GradeForceMap {
            start_m,
            end_m,
            breaks_m,
            force_n,
        })
    }

    /// F_g with the head at `head_m`, N.
    pub fn force_n(&self, head_m: f64) -> Result<f64> {
        if !(head_m >= self.start_m && head_m <= self.end_m) {
            return Err(Error::OffTrack {
                position_m: head_m,
                start_m: self.start_m,
                end_m: self.end_m,
            });
        }
        Ok(self.force_n[self.breaks_m.partition_point(|&b| b <= head_m)])
    }

    /// The largest sum of |force steps|, N, over the events within any stretch of `window_m`
    /// of head travel: the gradient force's total variation over such a stretch.
    pub fn max_variation_n(&self, window_m: f64) -> f64 {
        let jump = |i: usize| (self.force_n[i + 1] - self.force_n[i]).abs();
        let (mut best, mut sum, mut lo) = (0.0f64, 0.0, 0);
        for hi in 0..self.breaks_m.len() {
            sum += jump(hi);
            while self.breaks_m[hi] - self.breaks_m[lo] > window_m {
                sum -= jump(lo);
                lo += 1;
            }
            best = best.max(sum);
        }
        best
    }

    /// The staircase between head positions `from_m` ≤ `to_m`: the start of every piece with
    /// its force, N (the first piece starts at `from_m`, the last ends at `to_m`).
    pub fn pieces(&self, from_m: f64, to_m: f64) -> Result<Vec<(f64, f64)>> {
        let first = self.force_n(from_m)?;
        self.force_n(to_m)?;
        let lo = self.breaks_m.partition_point(|&b| b <= from_m);
        let hi = self.breaks_m.partition_point(|&b| b < to_m);
        let mut out = vec![(from_m, first)];
        out.extend((lo..hi.max(lo)).map(|i| (self.breaks_m[i], self.force_n[i + 1])));
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::track::synthetic::{Preset, SyntheticSpec};
    use crate::train::{Consist, Davis};

    #[test]
    fn equals_the_per_vehicle_sum() {
        let train = Train::new(Consist::default(), Davis::default());
        for preset in [Preset::Gentle, Preset::Harsh] {
            let track = SyntheticSpec::preset(preset).build().unwrap();
            let map = GradeForceMap::new(&train, &track).unwrap();
            let mut x = 0.123_456f64;
            for _ in 0..20_000 {
                // A deterministic scan over the valid range, hitting boundaries too.
                x = (x * 7919.0 + 0.618_034).fract();
                let h = map.start_m + x * (map.end_m - map.start_m);
                let exact = train.grade_force_n(&track, h).unwrap();
                let fast = map.force_n(h).unwrap();
                assert!(
                    (exact - fast).abs() <= 1e-6 * exact.abs().max(1e3),
                    "{h}: {exact} vs {fast}"
                );
            }
            for k in [50.0, 1000.0, 12_345.0] {
                let h = k + 16.4; // the locomotive's centre exactly on a boundary
                if h >= map.start_m {
                    let exact = train.grade_force_n(&track, h).unwrap();
                    assert!((exact - map.force_n(h).unwrap()).abs() <= 1e-6 * exact.abs().max(1e3));
                }
            }
            // The pieces are the staircase: each piece's force holds from its start on.
            let (a, b) = (map.start_m + 1000.0, map.start_m + 1900.0);
            let pieces = map.pieces(a, b).unwrap();
            assert!(pieces.len() > 2 && pieces[0].0 == a);
            for w in pieces.windows(2) {
                assert!(w[0].0 < w[1].0 && w[1].0 < b);
                let mid = 0.5 * (w[0].0 + w[1].0);
                assert_eq!(map.force_n(mid).unwrap(), w[0].1);
            }
            // The variation over a stretch is at most the sum of every step's and at least
            // the largest single step's.
            let all: f64 = map.force_n.windows(2).map(|w| (w[1] - w[0]).abs()).sum();
            let one = map
                .force_n
                .windows(2)
                .map(|w| (w[1] - w[0]).abs())
                .fold(0.0, f64::max);
            let v = map.max_variation_n(11.0);
            assert!(
                v >= one && v <= all && map.max_variation_n(1e9) == all,
                "{v} {one} {all}"
            );
            assert!(map.force_n(map.start_m - 1.0).is_err());
            assert!(map.force_n(map.end_m + 1.0).is_err());
        }
    }
}
