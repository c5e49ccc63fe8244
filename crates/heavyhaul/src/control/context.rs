//! What every controller knows of the world and that does not change during a run: the train,
//! the track map, the locomotive's limits under the nominal adhesion μ0, and the offline design.

use crate::adhesion::InputLimits;
use crate::control::design::ControlDesign;
use crate::control::leader::gap_plan::{
    self, GapPlan, GapReference, LeaderAt, OffsetTerms, ReplicaTiming,
};
use crate::control::leader::leader_track::LeaderTrack;
use crate::error::Result;
use crate::scenario::Scenario;
use crate::train::grade_map::GradeForceMap;

/// Points of [`ControlContext::grade_zoh`] without a track map: a step of travel (≈ 10 m) spans under
/// one vehicle length, so 32 points resolve the staircase to 1/32 of it.
pub const GRADE_SAMPLE_POINTS: usize = 32;

/// What every controller (leader and followers) may read during a run and what stays fixed in
/// it: the scenario, the run's design, the precomputed gradient force and the gap plan. Cheap
/// to copy (references only).
#[derive(Clone, Copy)]
pub struct ControlContext<'a> {
    /// The run's scenario (SI).
    pub scenario: &'a Scenario,
    /// The offline design the controllers plan with (its μ0, η, tube, weights, K_f).
    pub design: &'a ControlDesign,
    /// The precomputed gradient force (exact, faster); the per-vehicle sum when absent.
    pub grade_map: Option<&'a GradeForceMap>,
    /// The planned gap openings, broadcast by the leader (none: a rigid formation).
    pub gap_plan: Option<&'a GapPlan>,
    /// The leader's measured motion so far, broadcast with its plan: the measured replica's
    /// reference (none before a run, where the nominal table stands in).
    pub leader_track: Option<&'a LeaderTrack>,
}

impl<'a> ControlContext<'a> {
    /// A context without a gradient-force map (the per-vehicle sum is used) and without a gap plan.
    pub fn new(scenario: &'a Scenario, design: &'a ControlDesign) -> Self {
        ControlContext {
            scenario,
            design,
            grade_map: None,
            gap_plan: None,
            leader_track: None,
        }
    }

    /// The same context with the leader's measured motion.
    pub fn with_leader_track(mut self, track: &'a LeaderTrack) -> Self {
        self.leader_track = Some(track);
        self
    }

    /// The same context with the leader's gap plan (`None`: a rigid formation).
    pub fn with_gap_plan(mut self, plan: Option<&'a GapPlan>) -> Self {
        self.gap_plan = plan;
        self
    }

    /// Follower `train`'s planned offset E_i and its rates with the leader `at` a time and
    /// state; zero for the leader and without a plan. With the measured reference and the
    /// leader's track, the replica part repeats the leader's measured motion; otherwise the
    /// nominal table (docs/method.md §12).
    pub fn offset_terms(&self, train: usize, at: LeaderAt) -> OffsetTerms {
        let Some(plan) = self.gap_plan else {
            return OffsetTerms::default();
        };
        let (s1, v1, a1) = (at.position_m, at.speed_mps, at.accel_mps2);
        match (plan.reference, self.leader_track) {
            (GapReference::Measured, Some(track)) if train >= 2 => {
                let pl = &self.scenario.platoon;
                let timing = ReplicaTiming {
                    headway_s: plan.headway_s,
                    reference_speed_mps: pl.initial_speed_mps,
                    time_headway_s: pl.time_headway_s,
                    desired_gap_m: self.desired_gap(v1),
                    // At speed the safety spacing's floor S_m (25) plus a train; stopped, the
                    // rigid formation's S_d plus a train.
                    least_spacing_m: pl.safety_margin_m + pl.train_length_m,
                    standstill_spacing_m: pl.standstill_spacing_m + pl.train_length_m,
                };
                let mut place = [s1, v1, a1];
                for j in 2..=train {
                    let opening = plan.opening_terms(j, s1, v1, a1);
                    place = gap_plan::measured_place(track, j, at, opening, place, timing);
                }
                gap_plan::replica_terms(train, at, place, timing)
            }
            _ => plan.terms(train, s1, v1, a1),
        }
    }

    /// The extra spacing planned between `train` and its predecessor, m: E_i − E_{i−1}.
    pub fn pair_opening_m(&self, train: usize, at: LeaderAt) -> f64 {
        self.offset_terms(train, at).offset_m - self.offset_terms(train - 1, at).offset_m
    }

    /// The same context with the precomputed gradient force of the whole train (exact, faster).
    pub fn with_grade_map(mut self, map: &'a GradeForceMap) -> Self {
        self.grade_map = Some(map);
        self
    }

    /// Control period δ, s (`[control] sampling_time_s`).
    pub fn delta_s(&self) -> f64 {
        self.scenario.control.sampling_time_s
    }

    /// Prediction horizon n_p, steps (T_p/δ rounded: 40 by default).
    pub fn horizon(&self) -> usize {
        self.scenario.control.horizon_steps
    }

    /// U(μ0, v): the limits the controllers plan with.
    pub fn nominal_limits(&self, v_mps: f64) -> InputLimits {
        self.limits(self.design.mu0, v_mps)
    }

    /// U(μ, v) for any adhesion coefficient.
    pub fn limits(&self, mu: f64, v_mps: f64) -> InputLimits {
        InputLimits::new(
            &self.scenario.locomotive,
            mu,
            v_mps.max(0.0),
            self.scenario.train.mass_kg(),
            self.scenario.control.input_bound_mps2,
        )
    }

    /// Acceleration of the train without control input: −r(v)/M + p(s), m/s².
    pub fn passive_accel(&self, position_m: f64, v_mps: f64) -> Result<f64> {
        let t = &self.scenario.train;
        Ok(-t.resistance.deceleration(v_mps.max(0.0)) + self.grade_accel(position_m)?)
    }

    /// Gradient acceleration p = −F_g/M at a head position.
    pub fn grade_accel(&self, position_m: f64) -> Result<f64> {
        match self.grade_map {
            Some(m) => Ok(-m.force_n(position_m)? / self.scenario.train.mass_kg()),
            None => self
                .scenario
                .train
                .grade_acceleration(&self.scenario.track, position_m),
        }
    }

    /// The gradient's exact zero-order-hold term over one step of δ = `delta_s` on the path
    /// `path` (head positions, travelled at a steady pace): ∫₀^δ col₂(e^{A^c(δ−τ)})·p(s(τ)) dτ,
    /// col₂(e^{A^c t}) = [(e^{ht} − 1)/h, e^{ht}]. With the track map the staircase is
    /// integrated piece by piece; without it p is sampled at `GRADE_SAMPLE_POINTS` (32) points.
    /// The spacing channel weighs where in the step the gradient changes, which a mean does not.
    pub fn grade_zoh(&self, path: (f64, f64), h: f64, delta_s: f64) -> Result<[f64; 2]> {
        let (a, b) = (path.0.min(path.1), path.0.max(path.1));
        let mass = self.scenario.train.mass_kg();
        let pieces: Vec<(f64, f64)> = match self.grade_map {
            Some(m) if b > a => m
                .pieces(a, b)?
                .into_iter()
                .map(|(s, f)| (s, -f / mass))
                .collect(),
            _ if b > a => (0..GRADE_SAMPLE_POINTS)
                .map(|i| {
                    let s = a + i as f64 / GRADE_SAMPLE_POINTS as f64 * (b - a);
                    let mid = s + 0.5 / GRADE_SAMPLE_POINTS as f64 * (b - a);
                    Ok((s, self.grade_accel(mid)?))
                })
                .collect::<Result<_>>()?,
            _ => vec![(a, self.grade_accel(a)?)],
        };
        let time = |s: f64| {
            if b > a {
                delta_s * (s - a) / (b - a)
            } else {
                0.0
            }
        };
        let mut out = [0.0, 0.0];
        for (n, &(s, p)) in pieces.iter().enumerate() {
            let end = pieces.get(n + 1).map_or(delta_s, |q| time(q.0));
            let w = zoh_weights(h, delta_s, time(s), end);
            out = [out[0] + w[0] * p, out[1] + w[1] * p];
        }
        Ok(out)
    }

    /// Desired head-to-head distance between adjacent trains: t_d·v_1 + S_d + S_l (eq. 7).
    pub fn desired_gap(&self, v_leader: f64) -> f64 {
        let p = &self.scenario.platoon;
        p.time_headway_s * v_leader + p.standstill_spacing_m + p.train_length_m
    }

    /// Safety spacing of eq. (25) between a predecessor at `v_prev` and a follower at `v`.
    pub fn safety_spacing(&self, v_prev: f64, v: f64) -> f64 {
        self.safety_spacing_for(v_prev, v, self.nominal_limits(v).u_min)
    }

    /// Eq. (25) with a given electric-brake limit `u_min` (< 0), e.g. that of the rail a train
    /// is on.
    pub fn safety_spacing_for(&self, v_prev: f64, v: f64, u_min: f64) -> f64 {
        self.scenario.platoon.safety_margin_m + ((v_prev * v_prev - v * v) / (2.0 * u_min)).max(0.0)
    }

    /// The safety spacing of a follower that has, beside its electric brake, an air brake of
    /// deceleration `air_mps2` which acts after `build_up_s` (meanwhile the gap closes at the
    /// speed difference): S_m + (v² − v_p²)/(2·(|U_min| + a_air)) + (v − v_p)⁺·t_b, or eq. (25)
    /// with the electric brake alone where that is shorter. Eq. (25) itself without an air brake.
    /// `u_min` is the electric brake's limit (< 0).
    pub fn safety_spacing_braked(
        &self,
        v_prev: f64,
        v: f64,
        u_min: f64,
        air_mps2: f64,
        build_up_s: f64,
    ) -> f64 {
        let electric = self.safety_spacing_for(v_prev, v, u_min);
        if air_mps2 <= 0.0 {
            return electric;
        }
        let decel = -u_min + air_mps2;
        let closing = (v - v_prev).max(0.0);
        let braked = self.scenario.platoon.safety_margin_m
            + ((v * v - v_prev * v_prev) / (2.0 * decel)).max(0.0)
            + closing * build_up_s;
        electric.min(braked)
    }

    /// Line speed limit at a position (the end of the track's limit beyond it).
    pub fn speed_limit(&self, position_m: f64) -> f64 {
        let t = &self.scenario.track;
        t.speed_limit_mps_at(position_m.clamp(t.start_m(), t.end_m()))
            .unwrap_or(0.0)
    }
}

/// ∫_{t0}^{t1} col₂(e^{A^c(δ−τ)}) dτ for A^c = [[0, 1], [0, h]]: the weight of a constant
/// speed-channel term acting from t0 to t1 within a step of δ (series when h·δ is tiny).
pub fn zoh_weights(h: f64, delta_s: f64, t0: f64, t1: f64) -> [f64; 2] {
    let (r0, r1) = (delta_s - t0, delta_s - t1);
    if (h * delta_s).abs() < 1e-6 {
        let speed = (r0 - r1) + h * (r0 * r0 - r1 * r1) / 2.0;
        let spacing = (r0 * r0 - r1 * r1) / 2.0 + h * (r0.powi(3) - r1.powi(3)) / 6.0;
        return [spacing, speed];
    }
    let speed = ((h * r0).exp() - (h * r1).exp()) / h;
    [(speed - (t1 - t0)) / h, speed]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::design::model::PredictionModel;
    use crate::scenario::Discretisation;
    use crate::train::Davis;

    /// Over the whole step the weights are Γ's second column, and they add over a split.
    #[test]
    fn zoh_weights_are_gammas_column_and_additive() {
        for h in [-3.5e-4, -0.2, 0.0] {
            let davis = Davis {
                c1: if h == 0.0 { 0.0 } else { Davis::default().c1 },
                c2: if h == -0.2 { 2.0 } else { Davis::default().c2 },
                ..Davis::default()
            };
            let m = PredictionModel::new(&davis, 0.0, 0.5, Discretisation::Zoh);
            let w = zoh_weights(m.h, 0.5, 0.0, 0.5);
            assert!((w[0] - m.gamma[0][1]).abs() < 1e-12 && (w[1] - m.gamma[1][1]).abs() < 1e-12);
            let (a, b) = (
                zoh_weights(m.h, 0.5, 0.0, 0.17),
                zoh_weights(m.h, 0.5, 0.17, 0.5),
            );
            assert!((a[0] + b[0] - w[0]).abs() < 1e-12 && (a[1] + b[1] - w[1]).abs() < 1e-12);
            // A change early in the step moves the spacing more than one late in it.
            assert!(a[0] / 0.17 > b[0] / 0.33);
        }
    }
}
