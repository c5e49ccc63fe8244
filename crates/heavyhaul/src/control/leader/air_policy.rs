//! How the leader uses the air brake (docs/method.md §12): in cycles, with the electric brake doing the
//! fine control. A hysteresis on the electric demand, the input the leader needs besides the air
//! brake's current force: apply when the electric brake would have to give more than a share of
//! its capacity (now or at the point the air brake would reach its effect), sized so the electric
//! brake is left a small share; deepen while that persists; release when the air brake
//! over-brakes and the stretch ahead can be held electrically through a recharge, or when the
//! speed has fallen a band below the profile (the cycle: release, recharge, apply again).

use crate::brake::{AirBrake, REDUCTION_STEP_PA};
use crate::control::context::ControlContext;
use crate::error::Result;

/// Share of the electric brake's capacity beyond which the air brake is applied.
const APPLY_SHARE: f64 = 0.6;
/// Share of the electric brake the application is sized to leave in use.
const KEEP_SHARE: f64 = 0.3;
/// Share of the traction capacity beyond which an application over-brakes.
const RELEASE_SHARE: f64 = 0.5;
/// An application is held at least this long, s.
const MIN_HOLD_S: f64 = 30.0;
/// It is deepened at most this often, s (the brake needs that long to take effect).
const DEEPEN_EVERY_S: f64 = 15.0;
/// Speed below the profile at which an application is released, m/s.
const RELEASE_BAND_MPS: f64 = 1.5;

/// The leader's air-brake decisions, step by step.
#[derive(Debug, Clone, Default)]
pub struct AirPolicy {
    /// When the current application (or its last deepening) was commanded.
    since_s: f64,
}

/// What the policy sees at a step.
pub struct AirSituation {
    pub time_s: f64,
    pub position_m: f64,
    pub speed_mps: f64,
    /// The profile's speed here.
    pub reference_mps: f64,
    /// The acceleration the leader wants now and at the point the air brake would act.
    pub desired_now_mps2: f64,
    pub desired_ahead_mps2: f64,
    /// Where that point is.
    pub ahead_m: f64,
}

impl AirPolicy {
    /// The reduction to command, Pa (0: release), given the brake's state.
    pub fn decide(
        &mut self,
        ctx: &ControlContext,
        brake: &AirBrake,
        at: &AirSituation,
    ) -> Result<f64> {
        let s = brake.settings();
        let mass = ctx.scenario.train.mass_kg();
        let v = at.speed_mps;
        let air_now = brake.retarding_force_n(v) / mass;
        let lim = ctx.nominal_limits(v);
        let demand_now = at.desired_now_mps2 - ctx.passive_accel(at.position_m, v)? + air_now;
        let demand_ahead = at.desired_ahead_mps2 - ctx.passive_accel(at.ahead_m, v)? + air_now;
        let worst = demand_now.min(demand_ahead);
        let held = brake.reduction_pa();
        if held == 0.0 {
            let needed = worst < APPLY_SHARE * lim.u_min || v > at.reference_mps + 0.3;
            if !needed || !brake.is_recharged(at.time_s) && v <= at.reference_mps {
                return Ok(0.0);
            }
            self.since_s = at.time_s;
            let missing = KEEP_SHARE * lim.u_min - worst + air_now;
            return Ok(self.sized(ctx, brake, missing.max(0.0), v));
        }
        let held_for = at.time_s - self.since_s;
        let over_braking = demand_now > RELEASE_SHARE * lim.u_max;
        let too_slow = v < at.reference_mps - RELEASE_BAND_MPS;
        if held_for >= MIN_HOLD_S && (too_slow || over_braking && self.holds_ahead(ctx, at)?) {
            return Ok(0.0);
        }
        if held_for >= DEEPEN_EVERY_S && worst < APPLY_SHARE * lim.u_min {
            self.since_s = at.time_s;
            return Ok((held + REDUCTION_STEP_PA).min(s.full_service_reduction_pa));
        }
        Ok(held)
    }

    /// The lightest admissible reduction whose steady deceleration covers `missing_mps2`.
    fn sized(&self, ctx: &ControlContext, brake: &AirBrake, missing_mps2: f64, v: f64) -> f64 {
        let s = brake.settings();
        let (wagons, mass) = (brake.wagon_count(), ctx.scenario.train.mass_kg());
        s.reduction_covering(missing_mps2, s.min_reduction_pa, v, wagons, mass)
    }

    /// The electric brake alone (at the apply share) holds the speed over the stretch the
    /// train covers during a release and a recharge.
    fn holds_ahead(&self, ctx: &ControlContext, at: &AirSituation) -> Result<bool> {
        let brake_time = ctx.scenario.air_brake.recharge_time_s
            + 2.0 * ctx.scenario.air_brake.release_time_constant_s;
        let v = at.speed_mps;
        let reach = (at.position_m + v * brake_time).min(ctx.scenario.track.end_m());
        let lim = ctx.nominal_limits(v);
        let mut s = at.position_m;
        while s <= reach {
            if ctx.passive_accel(s, v)? > -APPLY_SHARE * lim.u_min {
                return Ok(false);
            }
            s += 100.0;
        }
        Ok(true)
    }
}
