//! Safety before formation (docs/method.md §12): the last word on a follower's commanded input, whatever
//! its controller. No formation objective may push a train past the line limit or close its gap
//! below the safety spacing (25): the filter caps the input where either is near, and the run
//! counts and logs every step it does.

use crate::control::context::ControlContext;
use crate::error::Result;

/// The speed the filter keeps below the line limit, m/s.
pub const SPEED_MARGIN_MPS: f64 = 0.3;
/// The time over which an excess is brought back, s.
const RECOVERY_S: f64 = 2.0;
/// The look-ahead of the speed cap: limits this far ahead in time count, s.
const SPEED_PREVIEW_S: f64 = 10.0;
/// How far above its braking curve a train may run before the filter brakes, m/s.
const PROFILE_BAND_MPS: f64 = 0.25;
/// The air brake's build-up the filter allows for (propagation, then the cylinders), s.
const AIR_BUILD_UP_S: f64 = 15.0;
/// The share of the electric brake's net deceleration the limits ahead are planned on.
const ELECTRIC_CURVE_SHARE: f64 = 0.9;
/// The most deceleration the air brake is asked to add for a limit ahead, m/s².
const MAX_AIR_REQUEST_MPS2: f64 = 1.0;
/// The gap above the safety spacing at which the filter starts to brake, m.
pub const SPACING_MARGIN_M: f64 = 100.0;

/// What the filter did to one command.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Filtered {
    pub u_mps2: f64,
    /// The line limit capped the command.
    pub speed_capped: bool,
    /// The spacing forced braking.
    pub spacing_braked: bool,
    /// The command was raised to keep the momentum a climb ahead needs.
    pub momentum_raised: bool,
    /// Braking the electric brake cannot give on top of its full force (≥ 0), m/s²: what the
    /// air brake has to add.
    pub shortfall_mps2: f64,
}

/// What the filter sees of one follower.
#[derive(Debug, Clone, Copy)]
pub struct Situation {
    pub position_m: f64,
    pub speed_mps: f64,
    /// The adhesion coefficient its limits U(μ0, v) are taken at: the design's it plans with.
    pub mu0: f64,
    pub predecessor_speed_mps: f64,
    pub gap_m: f64,
    /// The deceleration the air brake can add (0 without one), m/s², and its build-up time, s.
    pub air_decel_mps2: f64,
    pub air_build_up_s: f64,
    /// What the gradient and the resistance add on a descent (≥ 0), m/s²: the part of the
    /// brakes that only holds the train there and does not slow it.
    pub descent_mps2: f64,
    /// The known acceleration beside the input (grade, resistance, air brake), m/s².
    pub passive_mps2: f64,
    /// The train's own braking curve here, (speed, dv/ds), when the run has one: the line
    /// limit ahead with the braking the train can count on.
    pub profile: Option<(f64, f64)>,
    /// The least speed that clears the climbs ahead here, (speed, dv/ds), when the run has it.
    pub momentum: Option<(f64, f64)>,
}

/// The command `u` of a follower in `at`, made safe.
pub fn filter(ctx: &ControlContext, at: &Situation, u: f64) -> Result<Filtered> {
    let lim = ctx.limits(at.mu0, at.speed_mps);
    let track = &ctx.scenario.track;
    let ahead = (at.position_m + at.speed_mps * SPEED_PREVIEW_S).min(track.end_m());
    let v_lim = track.min_speed_limit_mps(at.position_m.min(ahead), ahead)?;
    let ceiling = v_lim - SPEED_MARGIN_MPS;
    let mut cap = (ceiling - at.speed_mps) / RECOVERY_S - at.passive_mps2;
    if let Some((speed, slope)) = at.profile {
        let curve = (speed + PROFILE_BAND_MPS - at.speed_mps) / RECOVERY_S
            + at.speed_mps * slope.min(0.0)
            - at.passive_mps2;
        cap = cap.min(curve);
    }
    let (electric_cap, air_for_limits) = electric_curve(ctx, at, lim.u_min)?;
    cap = cap.min(electric_cap);
    let mut out = Filtered {
        u_mps2: u,
        speed_capped: false,
        spacing_braked: false,
        momentum_raised: false,
        shortfall_mps2: 0.0,
    };
    // The room the gap leaves beyond the safety spacing's margin, and the fastest speed at which
    // the spacing would not yet call for the air brake: the air brake takes its build-up time to
    // act, so it is asked for as if the gap had already closed by what the closing speed eats in
    // that time.
    let room = at.gap_m - ctx.scenario.platoon.safety_margin_m - SPACING_MARGIN_M;
    let closing = (at.speed_mps - at.predecessor_speed_mps).max(0.0);
    let v_spacing_air = spacing_speed_cap(at, lim.u_min, room - closing * AIR_BUILD_UP_S);
    // Momentum first: the caps of the line limit and the safety spacing below outrank it, and
    // it never aims above `v_spacing_air` (a train ahead that slowed or stalled on the climb
    // comes first).
    if let Some((speed, slope)) = at.momentum {
        let target = (speed + PROFILE_BAND_MPS).min(v_spacing_air);
        let floor =
            (target - at.speed_mps) / RECOVERY_S + at.speed_mps * slope.max(0.0) - at.passive_mps2;
        if speed > 0.0 && at.speed_mps < v_spacing_air && u < floor {
            out.u_mps2 = lim.saturate(floor);
            out.momentum_raised = out.u_mps2 > u;
        }
    }
    let u = out.u_mps2;
    if u > cap {
        out.u_mps2 = lim.saturate(cap);
        out.speed_capped = out.u_mps2 < u;
    }
    // Owed whatever was asked: a command already below the electric brake's reach is saturated
    // to it afterwards, so it brakes no harder than U_min unless the air brake adds the rest.
    out.shortfall_mps2 = (lim.u_min - cap).max(0.0);
    // The fastest speed at which the gap still holds the safety spacing plus the margin.
    let v_max = spacing_speed_cap(at, lim.u_min, room);
    let cap = if room > 0.0 {
        (v_max - at.speed_mps) / RECOVERY_S - at.passive_mps2
    } else {
        lim.u_min
    };
    if out.u_mps2 > cap {
        let u = lim.saturate(cap);
        out.spacing_braked = u < out.u_mps2;
        out.u_mps2 = u;
    }
    let cap_air = (v_spacing_air - at.speed_mps) / RECOVERY_S - at.passive_mps2;
    out.shortfall_mps2 = out
        .shortfall_mps2
        .max(lim.u_min - cap_air)
        .max(air_for_limits);
    Ok(out)
}

/// The fastest speed at which the safety spacing fits in `room` (the gap less S_m and the
/// margin): S_m + (v² − v_p²)/(2|U_min|) ≤ gap − margin with the electric brake, or, with the air
/// brake's deceleration d beside it after its build-up time t_b,
/// (v² − v_p²)/(2d) + (v − v_p)·t_b ≤ room, i.e. v = −d·t_b + √((v_p + d·t_b)² + 2·d·room);
/// the faster of the two (see `ControlContext::safety_spacing_braked`).
fn spacing_speed_cap(at: &Situation, u_min: f64, room: f64) -> f64 {
    let (v_p, room) = (at.predecessor_speed_mps, room.max(0.0));
    // On a descent the brakes slow the train by what is left after the gradient takes its part.
    let d_electric = (u_min.abs() - at.descent_mps2).max(0.0);
    let electric = (v_p * v_p + 2.0 * d_electric * room).sqrt();
    if at.air_decel_mps2 <= 0.0 {
        return electric;
    }
    let d = d_electric + at.air_decel_mps2;
    let dt = d * at.air_build_up_s;
    electric.max(-dt + ((v_p + dt).powi(2) + 2.0 * d * room).sqrt())
}

/// The lower limits ahead, met with the electric brake alone: the one part of the braking a
/// train can count on whatever its air brake's reservoirs hold (a brake still recharging gives
/// little). Returns the cap on the input and the deceleration the air brake must add (≥ 0)
/// where the electric brake would not do after the air brake's build-up time.
fn electric_curve(ctx: &ControlContext, at: &Situation, u_min: f64) -> Result<(f64, f64)> {
    let track = &ctx.scenario.track;
    let v = at.speed_mps;
    let decel = (ELECTRIC_CURVE_SHARE * (-u_min - at.passive_mps2)).max(0.0);
    let reach = v * AIR_BUILD_UP_S + v * v / (2.0 * decel.max(0.05));
    let to = (at.position_m + reach).min(track.end_m());
    let (mut cap, mut air) = (f64::INFINITY, 0.0f64);
    for (x, v_lim) in track.limit_drops(at.position_m.min(to), to)? {
        let target = v_lim - SPEED_MARGIN_MPS;
        if target >= v {
            continue;
        }
        let room = x - at.position_m;
        let v_allow = (target * target + 2.0 * decel * room).sqrt();
        cap = cap.min((v_allow + PROFILE_BAND_MPS - v) / RECOVERY_S - decel - at.passive_mps2);
        let room_air = room - v * AIR_BUILD_UP_S;
        let need = if room_air > 0.0 {
            (v * v - target * target) / (2.0 * room_air)
        } else {
            f64::INFINITY
        };
        air = air.max((need - decel).min(MAX_AIR_REQUEST_MPS2));
    }
    Ok((cap, air))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::adhesion::RailCondition;
    use crate::control::ControlDesign;
    use crate::scenario::Scenario;

    fn situation(speed_mps: f64, gap_m: f64) -> Situation {
        Situation {
            mu0: ControlDesign::new(&paper_physics().0, RailCondition::Dry)
                .unwrap()
                .mu0,
            position_m: 10_000.0,
            speed_mps,
            predecessor_speed_mps: 18.0,
            gap_m,
            air_decel_mps2: 0.0,
            air_build_up_s: 0.0,
            descent_mps2: 0.0,
            passive_mps2: 0.0,
            profile: None,
            momentum: None,
        }
    }

    #[test]
    fn commands_near_the_limit_or_the_safety_spacing_are_capped_and_others_pass() {
        let sc = crate::scenario::load("../../scenarios/paper.toml".as_ref()).unwrap();
        let design = ControlDesign::new(&sc, RailCondition::Dry).unwrap();
        let ctx = ControlContext::new(&sc, &design);
        let v_lim = ctx
            .speed_limit(10_000.0)
            .min(sc.track.min_speed_limit_mps(10_000.0, 10_300.0).unwrap());
        // Far from both: untouched.
        let f = filter(&ctx, &situation(19.0, 900.0), 0.05).unwrap();
        assert_eq!(
            (f.u_mps2, f.speed_capped, f.spacing_braked),
            (0.05, false, false)
        );
        // At the limit: no more than what holds the ceiling.
        let f = filter(&ctx, &situation(v_lim, 900.0), 0.05).unwrap();
        assert!(f.speed_capped && f.u_mps2 < 0.0, "{f:?}");
        // Faster than the gap allows (19 m/s behind 18 m/s with 160 m of gap): full brake.
        let f = filter(&ctx, &situation(19.0, 160.0), 0.05).unwrap();
        assert!(f.spacing_braked);
        assert_eq!(f.u_mps2, ctx.nominal_limits(19.0).u_min);
        // Below the speed the gap allows: left alone.
        let f = filter(&ctx, &situation(17.0, 520.0), 0.05).unwrap();
        assert!(!f.spacing_braked);
        // The cap is the speed at which the safety spacing plus the margin equals the gap.
        // (U_min depends on the speed: iterate to the fixed point.)
        let room = 520.0 - sc.platoon.safety_margin_m - SPACING_MARGIN_M;
        let mut v_max = 19.0;
        for _ in 0..50 {
            let u_min = ctx.nominal_limits(v_max).u_min.abs();
            v_max = (18.0f64 * 18.0 + 2.0 * u_min * room).sqrt();
        }
        let f = filter(&ctx, &situation(v_max, 520.0), 0.05).unwrap();
        assert!(f.spacing_braked && f.u_mps2.abs() < 1e-9, "{f:?}");
    }

    /// Found on a random line: a follower over the ceiling on a descent whose controller asked
    /// for more braking than the electric brake has. The command is saturated to U_min after
    /// the filter, so the air brake must still be owed the rest (it once was owed nothing,
    /// because the command was already below the cap, and the train ran over the limit).
    #[test]
    fn a_command_beyond_the_electric_brake_still_owes_the_air_brake_the_rest() {
        let sc = crate::scenario::load("../../scenarios/paper.toml".as_ref()).unwrap();
        let design = ControlDesign::new(&sc, RailCondition::Dry).unwrap();
        let ctx = ControlContext::new(&sc, &design);
        let v_lim = sc.track.min_speed_limit_mps(10_000.0, 10_300.0).unwrap();
        let mut at = situation(v_lim, 5_000.0); // the spacing owes nothing
        at.predecessor_speed_mps = v_lim;
        at.passive_mps2 = 0.07; // a descent the electric brake cannot hold
        at.descent_mps2 = 0.07;
        let u_min = ctx.limits(at.mu0, at.speed_mps).u_min;
        let cap = -SPEED_MARGIN_MPS / RECOVERY_S - at.passive_mps2;
        assert!(
            cap < u_min,
            "the case needs a cap beyond the electric brake"
        );
        let owed = filter(&ctx, &at, 0.05).unwrap().shortfall_mps2;
        assert!(
            owed >= u_min - cap - 1e-12 && owed > 0.0,
            "{owed} < {}",
            u_min - cap
        );
        for asked in [u_min, u_min - 0.5] {
            let f = filter(&ctx, &at, asked).unwrap();
            assert_eq!(f.shortfall_mps2, owed, "asked {asked}: {f:?}");
            assert!(f.u_mps2 <= u_min.max(asked), "asked {asked}: {f:?}");
        }
    }

    fn paper_physics() -> (Scenario, ControlDesign) {
        let sc = crate::scenario::load("../../scenarios/paper.toml".as_ref()).unwrap();
        let design = ControlDesign::new(&sc, RailCondition::Dry).unwrap();
        (sc, design)
    }

    /// The spacing cap inverts the safety spacing: at the cap speed, the air-brake spacing of
    /// `ControlContext::safety_spacing_braked` fills the room exactly; with no air brake, eq. (25); on a
    /// descent the cap is lower.
    #[test]
    fn the_spacing_cap_is_the_speed_at_which_the_braked_spacing_fills_the_room() {
        let (sc, design) = paper_physics();
        let ctx = ControlContext::new(&sc, &design);
        let room = 600.0;
        let mut at = situation(20.0, 0.0);
        at.air_decel_mps2 = 0.3;
        at.air_build_up_s = 8.7;
        let mut v = 20.0;
        for _ in 0..60 {
            // U_min depends on the speed: iterate to the fixed point.
            v = spacing_speed_cap(&at, ctx.nominal_limits(v).u_min, room);
        }
        let u_min = ctx.nominal_limits(v).u_min;
        let spacing =
            ctx.safety_spacing_braked(18.0, v, u_min, 0.3, 8.7) - sc.platoon.safety_margin_m;
        assert!((spacing - room).abs() < 1e-6, "{spacing} at {v} m/s");
        // The air brake lets the train run faster than the electric brake alone would.
        at.air_decel_mps2 = 0.0;
        let u_min = ctx.nominal_limits(v).u_min;
        let electric = spacing_speed_cap(&at, u_min, room);
        assert!((electric - (18.0f64.powi(2) + 2.0 * u_min.abs() * room).sqrt()).abs() < 1e-12);
        assert!(electric < v);
        // On a descent that takes all of the electric brake, no faster than the predecessor.
        at.descent_mps2 = u_min.abs();
        assert!((spacing_speed_cap(&at, u_min, room) - 18.0).abs() < 1e-12);
    }

    /// A limit drop from 80 to 60 km/h 1500 m ahead on level track: the electric curve caps a
    /// train at 78 km/h to full braking once past the point where its electric brake must start
    /// (by hand calculation, beyond the filter's band), not before it, and asks for the air brake only when the drop is too near for it.
    #[test]
    fn a_limit_drop_ahead_is_met_with_the_electric_brake_alone() {
        use crate::track::{Segment, TrackProfile};
        let (mut sc, design) = paper_physics();
        let seg = |start_m, speed_limit_kmh| Segment {
            start_m,
            gradient_permille: 0.0,
            curve_radius_m: None,
            speed_limit_kmh,
        };
        sc.track = TrackProfile::new(&[seg(0.0, 80.0), seg(11_500.0, 60.0)], 30_000.0).unwrap();
        let ctx = ControlContext::new(&sc, &design);
        let v = 78.0 / 3.6;
        let u_min = ctx.nominal_limits(v).u_min;
        let decel = ELECTRIC_CURVE_SHARE * -u_min;
        let target = 60.0 / 3.6 - SPEED_MARGIN_MPS;
        // Where the electric curve through the drop meets 78 km/h.
        let start = 11_500.0 - (v * v - target * target) / (2.0 * decel);
        let at = |position_m| Situation {
            position_m,
            gap_m: f64::INFINITY,
            ..situation(v, 0.0)
        };
        let (cap, air) = electric_curve(&ctx, &at(start - 400.0), u_min).unwrap();
        assert!(cap > 0.0 && air == 0.0, "{cap} {air}");
        let (cap, _) = electric_curve(&ctx, &at(start + 400.0), u_min).unwrap();
        assert!(cap <= u_min, "{cap}");
        // Too near for the electric brake after the air brake's build-up: air is asked for.
        let (_, air) = electric_curve(&ctx, &at(11_500.0 - 300.0), u_min).unwrap();
        assert!(air > 0.0);
    }
}
