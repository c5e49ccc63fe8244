//! The leader's measured motion, step by step (docs/method.md §12, measured replica): the
//! followers' planned places are where the leader really was, not where its nominal run said
//! it would be, so that a follower is never asked to do what the leader did not.

use serde::Serialize;

/// The leader's state at the start of every control step so far, from t = 0.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LeaderTrack {
    /// Control period δ, s.
    pub dt: f64,
    /// Head positions, m, at t = k·δ.
    pub position_m: Vec<f64>,
    /// Speeds, m/s, at t = k·δ.
    pub speed_mps: Vec<f64>,
}

impl LeaderTrack {
    /// A track holding the initial state at t = 0.
    pub fn new(dt: f64, position_m: f64, speed_mps: f64) -> Self {
        LeaderTrack {
            dt,
            position_m: vec![position_m],
            speed_mps: vec![speed_mps],
        }
    }

    /// Records the state at the start of step `k` (replacing it when already recorded; a gap in
    /// the steps is filled at constant speed, which a closed loop never leaves).
    pub fn record(&mut self, k: usize, position_m: f64, speed_mps: f64) {
        self.position_m.truncate(k);
        self.speed_mps.truncate(k);
        while self.position_m.len() < k {
            let (s, v) = self.last();
            self.position_m.push(s + v * self.dt);
            self.speed_mps.push(v);
        }
        self.position_m.push(position_m);
        self.speed_mps.push(speed_mps);
    }

    fn last(&self) -> (f64, f64) {
        let n = self.position_m.len() - 1;
        (self.position_m[n], self.speed_mps[n])
    }

    /// (position, speed, acceleration) at time t: before t = 0 at the initial speed, between
    /// samples interpolated (the acceleration is the step's mean), after the last sample at its
    /// speed.
    pub fn at(&self, t: f64) -> (f64, f64, f64) {
        let n = self.position_m.len();
        if t <= 0.0 {
            let (s0, v0) = (self.position_m[0], self.speed_mps[0]);
            return (s0 + v0 * t, v0, 0.0);
        }
        let x = t / self.dt;
        if x >= (n - 1) as f64 {
            let (s, v) = self.last();
            return (s + v * (t - (n - 1) as f64 * self.dt), v, 0.0);
        }
        let k = x.floor() as usize;
        let f = x - k as f64;
        let (s, v) = (&self.position_m, &self.speed_mps);
        let a = (v[k + 1] - v[k]) / self.dt;
        // Constant acceleration over the step: the position is the exact integral.
        let tau = f * self.dt;
        let s_mid = s[k] + v[k] * tau + 0.5 * a * tau * tau;
        // Keep the sampled end position (the plant's own integration) at f = 1.
        let end_error = s[k + 1] - (s[k] + v[k] * self.dt + 0.5 * a * self.dt * self.dt);
        (s_mid + f * end_error, v[k] + a * tau, a)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Constant acceleration is reproduced exactly between and at the samples; before the
    /// start the initial speed holds, after the end the last one.
    #[test]
    fn a_constant_acceleration_is_interpolated_exactly() {
        let (dt, a, v0, s0) = (0.5, 0.2, 10.0, 1000.0);
        let mut track = LeaderTrack::new(dt, s0, v0);
        for k in 1..=20 {
            let t = k as f64 * dt;
            track.record(k, s0 + v0 * t + 0.5 * a * t * t, v0 + a * t);
        }
        for t in [0.1, 1.3, 4.75, 9.99] {
            let (s, v, acc) = track.at(t);
            assert!((s - (s0 + v0 * t + 0.5 * a * t * t)).abs() < 1e-9, "{t}");
            assert!((v - (v0 + a * t)).abs() < 1e-12);
            assert!((acc - a).abs() < 1e-12);
        }
        assert_eq!(track.at(-2.0), (s0 - 2.0 * v0, v0, 0.0));
        let (s, v, acc) = track.at(12.0);
        assert!((v - (v0 + a * 10.0)).abs() < 1e-12 && acc == 0.0);
        assert!((s - (s0 + v0 * 10.0 + 0.5 * a * 100.0 + v * 2.0)).abs() < 1e-9);
    }

    /// Recording step k again replaces it and drops what came after.
    #[test]
    fn recording_a_step_again_replaces_it() {
        let mut track = LeaderTrack::new(1.0, 0.0, 10.0);
        track.record(1, 10.0, 10.0);
        track.record(2, 20.0, 10.0);
        track.record(1, 11.0, 12.0);
        assert_eq!(track.position_m, vec![0.0, 11.0]);
        track.record(0, 5.0, 10.0);
        assert_eq!(track.position_m, vec![5.0]);
    }
}
