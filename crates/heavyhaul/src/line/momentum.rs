//! The momentum a train needs for the climbs ahead (docs/method.md §12): where full traction on the
//! adhesion the train can count on is less than the gradient and the resistance, the train
//! loses speed, and a train that slows or stops before such a climb stalls on it (under snow
//! a 5584 t train cannot restart on +6 ‰). The least speed that still clears every climb ahead
//! is integrated backwards from the end of the line,
//! v(s)² = max(V_c², v(s + ds)² − 2·a(s + ds, v)·ds) where a climb is ahead and 0 elsewhere,
//! with a the net acceleration at full traction and V_c the speed kept over the crest.

use crate::control::context::ControlContext;
use crate::error::Result;
use crate::line::envelope::{SpeedEnvelope, ENVELOPE_STEP_M};

/// The speed a train keeps over the crest of a climb it cannot hold, m/s (an assumption: a
/// margin against a further dip in adhesion, 10 km/h).
pub const CREST_SPEED_MPS: f64 = 10.0 / 3.6;

/// The least speed along the line at which a train, at full traction on adhesion `mu`, still
/// clears every climb ahead (zero where no climb needs momentum).
pub fn momentum_envelope(ctx: &ControlContext, mu: f64) -> Result<SpeedEnvelope> {
    let track = &ctx.scenario.track;
    let (start, end, step) = (track.start_m(), track.end_m(), ENVELOPE_STEP_M);
    let n = ((end - start) / step).ceil() as usize;
    let s_at = |k: usize| (start + k as f64 * step).min(end);
    // The gradient force needs the whole train on the track.
    let first_head = (start + ctx.scenario.train.length_m()).min(end);
    let net = |s: f64, v: f64| -> Result<f64> {
        Ok(ctx.limits(mu, v).u_max + ctx.passive_accel(s.max(first_head), v)?)
    };
    let mut speed = vec![0.0; n + 1];
    for k in (0..n).rev() {
        let (ahead, ds) = (speed[k + 1], s_at(k + 1) - s_at(k));
        let a = net(s_at(k + 1), ahead)?;
        speed[k] = if a < 0.0 {
            // On the climb: enter faster by what it takes, and clear its crest at V_c.
            (ahead.max(CREST_SPEED_MPS).powi(2) - 2.0 * a * ds).sqrt()
        } else {
            // Before it: the train may run slower here and gain the speed at full traction.
            (ahead * ahead - 2.0 * a * ds).max(0.0).sqrt()
        };
    }
    Ok(SpeedEnvelope::from_samples(start, step, speed))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::adhesion::RailCondition;
    use crate::control::ControlDesign;
    use crate::track::{Segment, TrackProfile};

    fn segment(start_m: f64, gradient_permille: f64) -> Segment {
        Segment {
            start_m,
            gradient_permille,
            curve_radius_m: None,
            speed_limit_kmh: 80.0,
        }
    }

    /// A climb the train cannot hold under snow (+8 ‰ over [20, 21] km, level elsewhere): the
    /// least speed at its foot is what carries the train over it at its net deceleration, and a
    /// train that enters at that speed at full traction clears the crest; a slower one stalls.
    #[test]
    fn the_least_speed_carries_a_train_over_a_climb_it_cannot_hold() {
        let mut sc = crate::scenario::load("../../scenarios/paper.toml".as_ref()).unwrap();
        sc.track = TrackProfile::new(
            &[
                segment(0.0, 0.0),
                segment(20_000.0, 8.0),
                segment(21_000.0, 0.0),
            ],
            40_000.0,
        )
        .unwrap();
        let design = ControlDesign::new(&sc, RailCondition::Snow).unwrap();
        let ctx = ControlContext::new(&sc, &design);
        let mu = design.mu0;
        let env = momentum_envelope(&ctx, mu).unwrap();
        let net = |s: f64, v: f64| ctx.limits(mu, v).u_max + ctx.passive_accel(s, v).unwrap();
        assert!(
            net(20_500.0, 10.0) < 0.0,
            "the climb must be one the train cannot hold"
        );
        // Nothing needed far before or beyond the climb.
        assert_eq!(env.speed_at(5_000.0), 0.0);
        assert_eq!(env.speed_at(30_000.0), 0.0);
        // Ridden at full traction from the least speed at the foot, the train clears the crest
        // at about V_c; without the crest margin's energy, and 10 % slower, it stalls on the
        // climb (the gradient force spreads the climb over the train's length, so the ride
        // starts before the foot).
        let ride = |from_m: f64, v0: f64| {
            let (mut s, mut v, dt) = (from_m, v0, 0.05);
            while s < 22_000.0 && v > 0.0 {
                v += net(s, v) * dt;
                s += v * dt;
            }
            (s, v)
        };
        let foot = 19_000.0;
        let v_foot = env.speed_at(foot);
        assert!(v_foot > CREST_SPEED_MPS + 1.0, "{v_foot}");
        let (s, v) = ride(foot, v_foot);
        assert!(s >= 22_000.0 && v > 0.5 * CREST_SPEED_MPS, "{s} m, {v} m/s");
        let bare = (v_foot * v_foot - CREST_SPEED_MPS * CREST_SPEED_MPS).sqrt();
        let (s, _) = ride(foot, 0.9 * bare);
        assert!(s < 22_000.0, "a slower train should stall, reached {s} m");
    }
}
