//! Planned gaps (docs/method.md §12, gap planning): follower i's desired position is s_1 − d_i − E_i(s_1),
//! where E_i, a function of the leader's position, has two parts: a tabulated offset (the
//! spatial replica of the leader's planned motion, see `gap_planner`) and the extra spacing opened
//! ahead of it. Each opening rises and falls along smooth cosine ramps, so that E, dE/ds and
//! d²E/ds² exist everywhere: the controllers then carry Ė and Ë as known terms.

use serde::Serialize;

/// One opening of one pair's spacing: `height_m` over `[start_m, end_m]` of leader position,
/// reached along a ramp of `ramp_m` before the start and released along one after the end.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Opening {
    /// The follower whose gap to its predecessor opens (1-based train index, ≥ 2).
    pub train: usize,
    pub start_m: f64,
    pub end_m: f64,
    pub height_m: f64,
    pub ramp_m: f64,
}

impl Opening {
    /// The opening at leader position s, m.
    pub fn value_at(&self, s: f64) -> f64 {
        self.at(s)[0]
    }

    /// (value, d/ds, d²/ds²) at leader position s.
    fn at(&self, s: f64) -> [f64; 3] {
        let (h, l) = (self.height_m, self.ramp_m);
        let ramp = |x: f64, sign: f64| {
            // h·(1 − cos(πx/l))/2 for x in [0, l].
            let w = std::f64::consts::PI / l;
            [
                0.5 * h * (1.0 - (w * x).cos()),
                sign * 0.5 * h * w * (w * x).sin(),
                0.5 * h * w * w * (w * x).cos(),
            ]
        };
        if s <= self.start_m - l || s >= self.end_m + l {
            [0.0; 3]
        } else if s < self.start_m {
            ramp(s - (self.start_m - l), 1.0)
        } else if s <= self.end_m {
            [h, 0.0, 0.0]
        } else {
            ramp(self.end_m + l - s, -1.0)
        }
    }
}

/// A tabulated offset per train: (E, dE/ds, d²E/ds²) on a uniform grid of leader positions,
/// interpolated linearly; zero outside the grid's ends is not assumed: the end values hold.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct OffsetTable {
    pub start_m: f64,
    pub step_m: f64,
    /// Indexed by train (0 = leader, all zero), then by grid point.
    pub values: Vec<Vec<[f64; 3]>>,
}

impl OffsetTable {
    fn at(&self, train: usize, s: f64) -> [f64; 3] {
        let Some(row) = self.values.get(train - 1).filter(|r| !r.is_empty()) else {
            return [0.0; 3];
        };
        let x = ((s - self.start_m) / self.step_m).max(0.0);
        let k = (x.floor() as usize).min(row.len() - 1);
        if k + 1 >= row.len() {
            return [row[k][0], 0.0, 0.0];
        }
        let f = x - k as f64;
        let mix = |n: usize| row[k][n] + f * (row[k + 1][n] - row[k][n]);
        [mix(0), mix(1), mix(2)]
    }
}

/// The platoon's planned gaps.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct GapPlan {
    pub table: Option<OffsetTable>,
    pub openings: Vec<Opening>,
}

/// E_i and its time derivatives along the leader's motion.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct OffsetTerms {
    /// E_i, m.
    pub offset_m: f64,
    /// Ė_i = E'·v_1, m/s.
    pub rate_mps: f64,
    /// Ë_i = E''·v_1² + E'·a_1, m/s².
    pub accel_mps2: f64,
}

impl GapPlan {
    /// Follower `train`'s offset terms (1-based; zero for the leader) with the leader at
    /// (s_1, v_1, a_1).
    pub fn terms(&self, train: usize, s1: f64, v1: f64, a1: f64) -> OffsetTerms {
        let e = self.offset(train, s1);
        OffsetTerms {
            offset_m: e[0],
            rate_mps: e[1] * v1,
            accel_mps2: e[2] * v1 * v1 + e[1] * a1,
        }
    }

    /// (E, dE/ds, d²E/ds²) of follower `train` at leader position s1.
    fn offset(&self, train: usize, s1: f64) -> [f64; 3] {
        if train < 2 {
            return [0.0; 3];
        }
        let mut e = self.table.as_ref().map_or([0.0; 3], |t| t.at(train, s1));
        for o in self.openings.iter().filter(|o| o.train <= train) {
            let x = o.at(s1);
            e = [e[0] + x[0], e[1] + x[1], e[2] + x[2]];
        }
        e
    }

    /// The extra spacing planned between `train` and its predecessor, m: E_i − E_{i−1}.
    pub fn pair_opening_m(&self, train: usize, s1: f64) -> f64 {
        self.offset(train, s1)[0] - self.offset(train - 1, s1)[0]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plan() -> GapPlan {
        GapPlan {
            table: None,
            openings: vec![
                Opening {
                    train: 2,
                    start_m: 5000.0,
                    end_m: 8000.0,
                    height_m: 200.0,
                    ramp_m: 2000.0,
                },
                Opening {
                    train: 3,
                    start_m: 6000.0,
                    end_m: 7000.0,
                    height_m: 100.0,
                    ramp_m: 1000.0,
                },
            ],
        }
    }

    /// The ramps are continuous with their derivatives, and the derivatives are those of the
    /// value (central differences).
    #[test]
    fn offsets_are_smooth_and_their_derivatives_consistent() {
        let p = plan();
        let (v, a) = (19.0, 0.01);
        for s in (2500..10500).step_by(37).map(f64::from) {
            let t = p.terms(3, s, v, a);
            let h = 0.01;
            let e = |s: f64| p.terms(3, s, v, a).offset_m;
            let d1 = (e(s + h) - e(s - h)) / (2.0 * h);
            let d2 = (e(s + h) - 2.0 * e(s) + e(s - h)) / (h * h);
            assert!((t.rate_mps - d1 * v).abs() < 1e-6, "{s}");
            assert!((t.accel_mps2 - (d2 * v * v + d1 * a)).abs() < 1e-4, "{s}");
        }
        assert_eq!(p.terms(3, 6500.0, v, a).offset_m, 300.0);
        assert_eq!(p.terms(2, 6500.0, v, a).offset_m, 200.0);
        assert_eq!(p.terms(1, 6500.0, v, a).offset_m, 0.0);
        assert_eq!(p.pair_opening_m(3, 6500.0), 100.0);
        assert!((p.terms(2, 4000.0, v, a).offset_m - 100.0).abs() < 1e-9);
        assert_eq!(p.terms(2, 2999.0, v, a).offset_m, 0.0);
        assert_eq!(p.terms(2, 10_001.0, v, a).offset_m, 0.0);
    }
}
