//! The platoon's look-ahead speed profile (docs/method.md §12). The formation moves as one, so with the
//! leader's head at s, train i stands at s − (i−1)·D: the profile at s must respect every
//! train's line limit at its own position, and it may count only on the braking of the train
//! placed worst, at the worst-case adhesion μ' = factor·μ0 of the rail condition.

use crate::control::context::ControlContext;
use crate::error::Result;
use crate::line::envelope::{SpeedEnvelope, ENVELOPE_STEP_M};

/// What the braking curves count on, per unit mass: the planned electric and air braking of
/// one train at a speed, m/s² (≥ 0).
pub struct PlannedBraking<'a> {
    pub mu: f64,
    pub electric_share: f64,
    /// The air brake's planned steady deceleration at a speed (zero without an air brake).
    pub air_decel_mps2: &'a dyn Fn(f64) -> f64,
}

impl PlannedBraking<'_> {
    /// Brakes only (no grade, no resistance), m/s².
    pub fn brake_decel_mps2(&self, ctx: &ControlContext, v_mps: f64) -> f64 {
        -self.electric_share * ctx.limits(self.mu, v_mps).u_min + (self.air_decel_mps2)(v_mps)
    }
}

/// Offsets of the trains' heads behind the leader's, m (0 for the leader).
pub fn formation_offsets(ctx: &ControlContext) -> Vec<f64> {
    let pl = &ctx.scenario.platoon;
    let gap = ctx.desired_gap(ctx.scenario.leader.cruise_speed_mps);
    (0..pl.trains).map(|j| j as f64 * gap).collect()
}

/// The profile the leader plans with, over the whole line: the line limit less the leader's
/// margin at every train's position, lowered by the braking curves of the worst-placed train.
pub fn formation_envelope(
    ctx: &ControlContext,
    braking: &PlannedBraking,
    offsets_m: &[f64],
) -> Result<SpeedEnvelope> {
    let track = &ctx.scenario.track;
    let (start, end) = (track.start_m(), track.end_m());
    let margin = ctx.scenario.leader.speed_limit_margin_mps;
    // The gradient force needs the whole train on the track.
    let first_head = (start + ctx.scenario.train.length_m()).min(end);
    let clamp = |s: f64| s.clamp(first_head, end);
    let limit = |s: f64| -> Result<f64> {
        let mut v = f64::INFINITY;
        for off in offsets_m {
            v = v.min(track.speed_limit_mps_at(clamp(s - off))?);
        }
        Ok(v - margin)
    };
    let resistance = &ctx.scenario.train.resistance;
    let decel = |s: f64, v: f64| -> Result<f64> {
        let brakes = braking.brake_decel_mps2(ctx, v) + resistance.deceleration(v.max(0.0));
        let mut worst = f64::INFINITY;
        for off in offsets_m {
            worst = worst.min(brakes - ctx.grade_accel(clamp(s - off))?);
        }
        Ok(worst)
    };
    SpeedEnvelope::backward(start, end, ENVELOPE_STEP_M, limit, decel)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::design::ControlDesign;
    use crate::scenario::Scenario;
    use crate::track::{Segment, TrackProfile};
    use crate::units::{kmh_to_mps, G};

    fn scenario_on(segments: &[Segment], end_m: f64) -> Scenario {
        let mut s = crate::scenario::load("../../scenarios/paper.toml".as_ref()).unwrap();
        s.track = TrackProfile::new(segments, end_m).unwrap();
        s.platoon.trains = 1;
        s
    }

    fn seg(start_m: f64, gradient_permille: f64, speed_limit_kmh: f64) -> Segment {
        Segment {
            start_m,
            gradient_permille,
            curve_radius_m: None,
            speed_limit_kmh,
        }
    }

    /// On a constant −6 ‰ grade with a drop from 80 to 50 km/h at 20 km, a train that follows
    /// the profile with the planned braking reaches the drop at (or below) the lower limit, and
    /// a hand integration of v dv/ds = −b(v) gives the same start of the curve.
    #[test]
    fn a_train_on_the_profile_meets_the_limit_drop() {
        let sc = scenario_on(&[seg(0.0, -6.0, 80.0), seg(20_000.0, -6.0, 50.0)], 40_000.0);
        let design = ControlDesign::new(&sc, crate::adhesion::RailCondition::Dry).unwrap();
        let ctx = ControlContext::new(&sc, &design);
        let air = |_: f64| 0.1;
        let braking = PlannedBraking {
            mu: design.mu0 * 0.8,
            electric_share: 0.5,
            air_decel_mps2: &air,
        };
        let env = formation_envelope(&ctx, &braking, &[0.0]).unwrap();
        let margin = sc.leader.speed_limit_margin_mps;
        let lo = kmh_to_mps(50.0) - margin;
        assert!((env.speed_at(20_000.0) - lo).abs() < 1e-9);
        // Net deceleration on the profile: brakes + resistance − grade (6 ‰ of g, per vehicle
        // equal on a constant grade).
        let b = |v: f64| {
            braking.brake_decel_mps2(&ctx, v) + sc.train.resistance.deceleration(v) - 6e-3 * G
        };
        let (mut s, mut v) = (20_000.0, lo);
        let hi = kmh_to_mps(80.0) - margin;
        while v < hi {
            let ds = 1.0;
            v = (v * v + 2.0 * b(v) * ds).sqrt();
            s -= ds;
        }
        let at = env.speed_at(s + 30.0);
        assert!(
            at < hi && env.speed_at(s - 30.0) >= hi - 1e-9,
            "curve starts near {s}"
        );
        // Forward: at the planned deceleration the train is at the lower limit at the drop.
        let (mut x, mut u) = (0.0, hi);
        let dt = 0.05;
        while x < 20_000.0 {
            let a = if u > env.speed_at(x) {
                -b(u)
            } else {
                -b(u) + b(u).max(0.0)
            };
            x += u * dt;
            u += a * dt;
        }
        assert!(u <= lo + 0.02, "{} km/h at the drop", u * 3.6);
    }
}
