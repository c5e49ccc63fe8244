//! The leader's look-ahead speed profile (docs/method.md §12), in the manner of OSRD's envelope
//! simulation: the line limit, lowered by braking curves integrated backwards from every limit
//! drop and from every descent on which the braking the plan may count on cannot hold the
//! speed. Backwards from the end of the line, v(s)² = min(V(s)², v(s + ds)² + 2·b(s, v)·ds), where
//! V is the limit and b the planned net deceleration (grade, resistance and brakes; negative
//! where the train speeds up even when braking, so the curve then falls going backwards: the
//! train must enter the descent slower).

use crate::error::{Error, Result};

/// A speed profile along the line, sampled on a uniform grid and interpolated linearly.
#[derive(Debug, Clone, PartialEq)]
pub struct SpeedEnvelope {
    start_m: f64,
    step_m: f64,
    speed_mps: Vec<f64>,
}

/// Grid step of the backward integration, m.
pub const ENVELOPE_STEP_M: f64 = 10.0;

impl SpeedEnvelope {
    /// Integrates backwards over `[start_m, end_m]` from `limit_mps(s)` (the highest speed
    /// allowed at s, before braking curves) with the planned deceleration `decel_mps2(s, v)`.
    /// Stretches where even a standstill entry cannot keep the train under the limit end at 0.
    pub fn backward(
        start_m: f64,
        end_m: f64,
        step_m: f64,
        mut limit_mps: impl FnMut(f64) -> Result<f64>,
        mut decel_mps2: impl FnMut(f64, f64) -> Result<f64>,
    ) -> Result<Self> {
        if !(end_m > start_m && step_m > 0.0) {
            return Err(Error::Other(format!(
                "speed envelope over [{start_m}, {end_m}] m with step {step_m} m"
            )));
        }
        let n = ((end_m - start_m) / step_m).ceil() as usize;
        let mut speed = vec![0.0; n + 1];
        let s_at = |k: usize| (start_m + k as f64 * step_m).min(end_m);
        speed[n] = limit_mps(s_at(n))?.max(0.0);
        for k in (0..n).rev() {
            let (s, ahead) = (s_at(k), speed[k + 1]);
            let ds = s_at(k + 1) - s;
            // The deceleration over [s, s + ds], taken at its far end (the speed known there).
            let b = decel_mps2(s_at(k + 1), ahead)?;
            let reachable = (ahead * ahead + 2.0 * b * ds).max(0.0).sqrt();
            speed[k] = reachable.min(limit_mps(s)?.max(0.0));
        }
        Ok(SpeedEnvelope {
            start_m,
            step_m,
            speed_mps: speed,
        })
    }

    /// A profile from its samples at `start_m + k·step_m`.
    pub(crate) fn from_samples(start_m: f64, step_m: f64, speed_mps: Vec<f64>) -> Self {
        assert!(!speed_mps.is_empty() && step_m > 0.0);
        SpeedEnvelope {
            start_m,
            step_m,
            speed_mps,
        }
    }

    /// The profile at a position (its end values beyond the grid).
    pub fn speed_at(&self, position_m: f64) -> f64 {
        let (k, frac) = self.locate(position_m);
        if k + 1 >= self.speed_mps.len() {
            return self.speed_mps[self.speed_mps.len() - 1];
        }
        self.speed_mps[k] + frac * (self.speed_mps[k + 1] - self.speed_mps[k])
    }

    /// dv/ds at a position, 1/s·(s/m)… i.e. (m/s)/m; zero beyond the grid.
    pub fn slope_at(&self, position_m: f64) -> f64 {
        let (k, _) = self.locate(position_m);
        if k + 1 >= self.speed_mps.len() {
            return 0.0;
        }
        (self.speed_mps[k + 1] - self.speed_mps[k]) / self.step_m
    }

    /// The lowest speed of the profile over `[from_m, to_m]`.
    pub fn min_over(&self, from_m: f64, to_m: f64) -> f64 {
        let (a, _) = self.locate(from_m.min(to_m));
        let (b, _) = self.locate(from_m.max(to_m));
        let b = (b + 1).min(self.speed_mps.len() - 1);
        self.speed_mps[a..=b]
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min)
    }

    fn locate(&self, position_m: f64) -> (usize, f64) {
        let x = ((position_m - self.start_m) / self.step_m).max(0.0);
        let k = (x.floor() as usize).min(self.speed_mps.len() - 1);
        (k, x - k as f64)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A limit drop from 80 to 60 km/h at 5 km under a constant planned deceleration b: the
    /// curve is v² = v_drop² + 2·b·(5000 − s), met by the 80 km/h limit at the hand-computed point.
    #[test]
    fn braking_curve_before_a_limit_drop_matches_the_hand_calculation() {
        let (hi, lo, b) = (80.0 / 3.6, 60.0 / 3.6, 0.05);
        let env = SpeedEnvelope::backward(
            0.0,
            10_000.0,
            10.0,
            |s| Ok(if s < 5000.0 { hi } else { lo }),
            |_, _| Ok(b),
        )
        .unwrap();
        let start_of_curve = 5000.0 - (hi * hi - lo * lo) / (2.0 * b);
        assert!((env.speed_at(start_of_curve - 20.0) - hi).abs() < 1e-9);
        for s in [3000.0, 4000.0, 4500.0, 4990.0] {
            let expect = (lo * lo + 2.0 * b * (5000.0 - s)).sqrt().min(hi);
            assert!((env.speed_at(s) - expect).abs() < 1e-9, "{s}");
        }
        assert!((env.speed_at(5000.0) - lo).abs() < 1e-12);
        assert!((env.speed_at(7000.0) - lo).abs() < 1e-12);
        // A train following the profile at deceleration b reaches the drop at the lower limit.
        let (mut s, mut v) = (0.0, hi);
        while s < 5000.0 {
            let a = if v > env.speed_at(s + 1.0) { -b } else { 0.0 };
            let dt = 0.01;
            s += v * dt;
            v += a * dt;
        }
        assert!(v <= lo + 0.01, "{} km/h at the drop", v * 3.6);
    }

    /// A descent that the planned braking cannot hold (net acceleration g0 > 0 over [4, 6] km):
    /// the train must enter it at v² = V² − 2·g0·2000 to leave it at the limit V.
    #[test]
    fn an_unholdable_descent_lowers_the_entry_speed() {
        let (v_lim, g0) = (20.0, 0.02);
        let env = SpeedEnvelope::backward(
            0.0,
            10_000.0,
            10.0,
            |_| Ok(v_lim),
            |s, _| {
                Ok(if (4000.0..=6000.0).contains(&s) {
                    -g0
                } else {
                    0.1
                })
            },
        )
        .unwrap();
        let entry = (v_lim * v_lim - 2.0 * g0 * 2000.0).sqrt();
        assert!(
            (env.speed_at(4000.0) - entry).abs() < 0.05,
            "{}",
            env.speed_at(4000.0)
        );
        assert!((env.speed_at(6000.0) - v_lim).abs() < 1e-9);
        assert!(env.min_over(0.0, 10_000.0) <= entry + 0.05);
        assert!(env.slope_at(5000.0) > 0.0);
    }
}
