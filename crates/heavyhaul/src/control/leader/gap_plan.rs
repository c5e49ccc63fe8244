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

/// What the followers' places replicate (`[leader] gap_reference`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum GapReference {
    /// The leader's measured motion: follower i is where the leader was τ_i before.
    Measured,
    /// The leader's nominal run, planned once before the run (the tabulated offset).
    #[default]
    Nominal,
}

/// The platoon's planned gaps.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct GapPlan {
    pub table: Option<OffsetTable>,
    pub openings: Vec<Opening>,
    /// τ: the time one rigid spacing takes at the initial speed, s (follower i trails the
    /// leader's motion by (i − 1)·τ).
    pub headway_s: f64,
    pub reference: GapReference,
}

/// The leader's state where an offset is evaluated: the time and its head's motion.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct LeaderAt {
    pub time_s: f64,
    pub position_m: f64,
    pub speed_mps: f64,
    pub accel_mps2: f64,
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

impl std::ops::Add for OffsetTerms {
    type Output = OffsetTerms;
    fn add(self, o: OffsetTerms) -> OffsetTerms {
        OffsetTerms {
            offset_m: self.offset_m + o.offset_m,
            rate_mps: self.rate_mps + o.rate_mps,
            accel_mps2: self.accel_mps2 + o.accel_mps2,
        }
    }
}

impl GapPlan {
    /// Follower `train`'s offset terms (1-based; zero for the leader) with the leader at
    /// (s_1, v_1, a_1): the tabulated replica and the openings.
    pub fn terms(&self, train: usize, s1: f64, v1: f64, a1: f64) -> OffsetTerms {
        along_leader(self.offset(train, s1, true), v1, a1)
    }

    /// The openings' terms alone (the part of E_i planned by position).
    pub fn opening_terms(&self, train: usize, s1: f64, v1: f64, a1: f64) -> OffsetTerms {
        along_leader(self.offset(train, s1, false), v1, a1)
    }

    /// (E, dE/ds, d²E/ds²) of follower `train` at leader position s1, with or without the table.
    fn offset(&self, train: usize, s1: f64, with_table: bool) -> [f64; 3] {
        if train < 2 {
            return [0.0; 3];
        }
        let table = self.table.as_ref().filter(|_| with_table);
        let mut e = table.map_or([0.0; 3], |t| t.at(train, s1));
        for o in self.openings.iter().filter(|o| o.train <= train) {
            let x = o.at(s1);
            e = [e[0] + x[0], e[1] + x[1], e[2] + x[2]];
        }
        e
    }

    /// The extra spacing planned between `train` and its predecessor, m: E_i − E_{i−1}.
    pub fn pair_opening_m(&self, train: usize, s1: f64) -> f64 {
        self.offset(train, s1, true)[0] - self.offset(train - 1, s1, true)[0]
    }
}

/// Terms of an offset given by leader position: Ė = E'·v_1, Ë = E''·v_1² + E'·a_1.
fn along_leader(e: [f64; 3], v1: f64, a1: f64) -> OffsetTerms {
    OffsetTerms {
        offset_m: e[0],
        rate_mps: e[1] * v1,
        accel_mps2: e[2] * v1 * v1 + e[1] * a1,
    }
}

/// Where the measured replica places a train: position, speed and acceleration, m, m/s, m/s².
pub type Place = [f64; 3];

/// The measured replica's place for follower `train` (docs/method.md §12): where the leader was
/// at σ = t − (i − 1)·τ − θ_i(t), p_i = s_1(σ) from the leader's measured `track`, so that it
/// meets every place with the speed the leader really had there. The planned opening
/// (`opening`, a distance by leader position) enters as the extra delay θ_i = E_open/v_ref.
/// ṗ = v_1(σ)·σ', p̈ = a_1(σ)·σ'² + v_1(σ)·σ'' with σ' = 1 − θ', σ'' = −θ''. Never closer than
/// the least spacing behind the place of the train ahead (`ahead`), S_m + L at speed rising to
/// the standstill spacing S_d + L as that place stops: a leader that stops does not draw the
/// trains behind it onto one spot.
pub fn measured_place(
    track: &crate::control::leader::leader_track::LeaderTrack,
    train: usize,
    at: LeaderAt,
    opening: OffsetTerms,
    ahead: Place,
    reference: ReplicaTiming,
) -> Place {
    let k = (train - 1) as f64;
    let v_ref = reference.reference_speed_mps.max(1.0);
    let theta = opening.offset_m / v_ref;
    let d_sigma = 1.0 - opening.rate_mps / v_ref;
    let dd_sigma = -opening.accel_mps2 / v_ref;
    let sigma = at.time_s - k * reference.headway_s - theta;
    let (p, v_back, a_back) = track.at(sigma);
    let place = [
        p,
        v_back * d_sigma,
        a_back * d_sigma * d_sigma + v_back * dd_sigma,
    ];
    // The least spacing rises from the safety floor at speed to the standstill spacing as the
    // place ahead comes to a stop: a stopped platoon stands as the rigid formation would.
    let w = (1.0 - ahead[1] / STOPPING_SPEED_MPS).clamp(0.0, 1.0);
    let least = reference.least_spacing_m
        + w * (reference.standstill_spacing_m - reference.least_spacing_m).max(0.0);
    let floor = ahead[0] - least;
    if place[0] > floor {
        [floor, ahead[1], ahead[2]]
    } else {
        place
    }
}

/// The offset terms of a replica place p_i: E_i = s_1 − p_i − (i − 1)·d(v_1), so that
/// Δs_i − E_i = p_i − s_i; Ė_i = v_1 − ṗ_i − (i − 1)·t_d·a_1 and Ë_i = a_1 − p̈_i, the leader's
/// jerk in d taken as zero (its plan holds the acceleration over each step).
pub fn replica_terms(
    train: usize,
    at: LeaderAt,
    place: Place,
    reference: ReplicaTiming,
) -> OffsetTerms {
    let k = (train - 1) as f64;
    OffsetTerms {
        offset_m: at.position_m - place[0] - k * reference.desired_gap_m,
        rate_mps: at.speed_mps - place[1] - k * reference.time_headway_s * at.accel_mps2,
        accel_mps2: at.accel_mps2 - place[2],
    }
}

/// The timing of the measured replica: τ, the speed that turns an opening into a delay, and
/// the rigid spacing's terms at the leader's speed.
#[derive(Debug, Clone, Copy)]
pub struct ReplicaTiming {
    /// τ, s.
    pub headway_s: f64,
    /// v_ref: an opening E_open delays the replica by E_open/v_ref, m/s.
    pub reference_speed_mps: f64,
    /// t_d, s.
    pub time_headway_s: f64,
    /// d(v_1) = t_d·v_1 + S_d + L, m.
    pub desired_gap_m: f64,
    /// The least head-to-head distance between two replica places at speed, m: S_m + L.
    pub least_spacing_m: f64,
    /// The head-to-head distance of two stopped places, m: S_d + L.
    pub standstill_spacing_m: f64,
}

/// Below this speed of the place ahead the least spacing of the measured replica rises towards
/// the standstill spacing, m/s (an assumption: about 18 km/h).
pub const STOPPING_SPEED_MPS: f64 = 5.0;

#[cfg(test)]
mod tests {
    use super::*;

    use crate::control::leader::leader_track::LeaderTrack;

    fn timing(v0: f64) -> ReplicaTiming {
        // Paper-like spacing: t_d = 1 s, S_d = 800 m, L = 686 m, S_m = 110 m.
        ReplicaTiming {
            headway_s: (v0 + 800.0 + 686.0) / v0,
            reference_speed_mps: v0,
            time_headway_s: 1.0,
            desired_gap_m: v0 + 800.0 + 686.0,
            least_spacing_m: 110.0 + 686.0,
            standstill_spacing_m: 800.0 + 686.0,
        }
    }

    /// Follower `train`'s terms from the leader's track at step k, without openings.
    fn replica_at(track: &LeaderTrack, train: usize, k: usize, t: ReplicaTiming) -> OffsetTerms {
        let (s, v, a) = track.at(k as f64 * track.dt);
        let at = LeaderAt {
            time_s: k as f64 * track.dt,
            position_m: s,
            speed_mps: v,
            accel_mps2: a,
        };
        let t = ReplicaTiming {
            desired_gap_m: v + 800.0 + 686.0,
            ..t
        };
        let mut place = [s, v, a];
        for j in 2..=train {
            place = measured_place(track, j, at, OffsetTerms::default(), place, t);
        }
        replica_terms(train, at, place, t)
    }

    /// The leader's start speed, m/s, and the control period, s, of the replica tests.
    const V0: f64 = 19.0;
    const DT: f64 = 0.5;

    /// The track of a leader from km 10 at [`V0`] over `steps` steps, accelerating at
    /// `accel(step, speed)` (its speed never below 0).
    fn recorded(steps: usize, accel: impl Fn(usize, f64) -> f64) -> LeaderTrack {
        let mut track = LeaderTrack::new(DT, 10_000.0, V0);
        let (mut s, mut v) = (10_000.0, V0);
        for k in 1..=steps {
            let a = accel(k, v);
            s += v * DT + 0.5 * a * DT * DT;
            v = (v + a * DT).max(0.0);
            track.record(k, s, v);
        }
        track
    }

    /// At constant speed the measured replica is the rigid formation (E = 0); after the leader
    /// slows, follower 2's planned place is where the leader was τ earlier, with its speed.
    #[test]
    fn the_measured_replica_is_where_the_leader_was() {
        let (v0, dt) = (V0, DT);
        let t = timing(v0);
        // Cruise for 200 s, then slow at 0.02 m/s² to 11 m/s.
        let track = recorded(1200, |k, v| if k > 400 && v > 11.0 { -0.02 } else { 0.0 });
        for train in 2..=4 {
            let e = replica_at(&track, train, 200, t);
            assert!(e.offset_m.abs() < 1e-6 && e.rate_mps.abs() < 1e-9, "{e:?}");
        }
        let k = 1000;
        let e = replica_at(&track, 2, k, t);
        let (s1, v1, a1) = track.at(k as f64 * dt);
        let (sp, vp, _) = track.at(k as f64 * dt - t.headway_s);
        let d = v1 + 800.0 + 686.0;
        assert!((s1 - d - e.offset_m - sp).abs() < 1e-9, "place");
        assert!((v1 - e.rate_mps - 1.0 * a1 - vp).abs() < 1e-9, "speed");
        // The rates are the time derivatives of the offset (central differences).
        for k in [450, 700, 900] {
            let (lo, hi) = (
                replica_at(&track, 3, k - 1, t),
                replica_at(&track, 3, k + 1, t),
            );
            let mid = replica_at(&track, 3, k, t);
            let rate = (hi.offset_m - lo.offset_m) / (2.0 * dt);
            assert!(
                (rate - mid.rate_mps).abs() < 0.02,
                "{k}: {rate} vs {}",
                mid.rate_mps
            );
        }
    }

    /// A leader that stops does not draw its followers onto its spot: every replica place
    /// stands S_d + L behind the one ahead, as the rigid formation at rest.
    #[test]
    fn a_stopped_leader_keeps_its_followers_apart() {
        let t = timing(V0);
        let track = recorded(
            2000,
            |_, v| if v > 0.0 { -0.1_f64.max(-v / DT) } else { 0.0 },
        );
        let (s1, v1, _) = track.at(1000.0);
        let d = v1 + 800.0 + 686.0;
        let mut ahead = s1;
        for train in 2..=4 {
            let e = replica_at(&track, train, 2000, t);
            let place = s1 - (train - 1) as f64 * d - e.offset_m;
            assert!(ahead - place >= 800.0 + 686.0 - 1e-9, "train {train}");
            assert!(e.rate_mps.abs() < 1e-12);
            ahead = place;
        }
    }

    fn plan() -> GapPlan {
        GapPlan {
            table: None,
            headway_s: 0.0,
            reference: GapReference::Nominal,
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
