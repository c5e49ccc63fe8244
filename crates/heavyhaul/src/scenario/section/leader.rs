//! `[leader]`: the leader's speed loop (docs/method.md §5), its braking curves and gap planning
//! (docs/method.md §12). The file gives speeds in km/h, [`LeaderSettings`] in m/s.

use crate::control::leader::gap_plan::GapReference;
use crate::scenario::checker::{Checker, Choice, Sec};
use crate::scenario::spelling::kmh;
use crate::units::kmh_to_mps;
use serde::{Deserialize, Serialize};

/// `[leader]`: the leader's speed loop (docs/method.md §5).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LeaderConfig {
    /// The leader's desired cruise speed, km/h (default 68), capped below the line limit; the
    /// design checks its tightened input set at this speed.
    pub cruise_speed_kmh: f64,
    /// Proportional gain of the leader's speed loop, 1/s (default 0.05): it asks for
    /// gain·(v_ref − v).
    pub speed_gain_per_s: f64,
    /// The desired speed stays this far below the line limit, km/h (default 2).
    pub speed_limit_margin_kmh: f64,
    /// Cap the leader's acceleration to what every train can follow at its own place within
    /// its tightened input set (default true; docs/method.md §5).
    pub string_feasibility: bool,
    /// Authority left to the followers beyond the tube margin, m/s² (default 0.004): the input
    /// sets the leader plans in are tightened by the tube margin plus this.
    pub follower_reserve_mps2: f64,
    /// Plan the speed along the line with braking curves (docs/method.md §12) instead of
    /// looking at the limit over the next kilometre only (default false).
    pub look_ahead: bool,
    /// Share of the weakest train's electric brake (at the worst-case adhesion) the braking
    /// curves count on; the rest is left for control (default 0.5).
    pub electric_brake_share: f64,
    /// Share of the air brake's full-service force the braking curves count on (default 0.6;
    /// nothing without an air brake).
    pub air_brake_share: f64,
    /// The curves start this long before they are needed: the brakes' build-up, s (default
    /// 10). The leader and each train's safety filter read the look-ahead profile v·t_r ahead.
    pub reaction_time_s: f64,
    /// Open the gaps before stretches where the formation cannot be held (docs/method.md §12;
    /// default false).
    pub gap_planning: bool,
    /// The planned gaps stay this far above the safety spacing in the nominal rollout, m
    /// (default 150).
    pub gap_margin_m: f64,
    /// The largest acceleration an opening or closing asks of a follower, m/s² (default 0.006).
    pub gap_opening_accel_mps2: f64,
    /// What the followers' planned places repeat: `nominal`, the leader's nominal run planned
    /// before the run (default), or `measured`, the leader's motion as it happened.
    pub gap_reference: GapReference,
}

impl Choice for GapReference {
    const NAMES: &'static [&'static str] = &["measured", "nominal"];
}

impl Default for LeaderConfig {
    fn default() -> Self {
        LeaderConfig {
            cruise_speed_kmh: 68.0,
            speed_gain_per_s: 0.05,
            speed_limit_margin_kmh: 2.0,
            string_feasibility: true,
            follower_reserve_mps2: 0.004,
            look_ahead: false,
            electric_brake_share: 0.5,
            air_brake_share: 0.6,
            reaction_time_s: 10.0,
            gap_planning: false,
            gap_margin_m: 150.0,
            gap_opening_accel_mps2: 0.006,
            gap_reference: GapReference::Nominal,
        }
    }
}

/// `[leader]` in SI: speeds in m/s.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LeaderSettings {
    /// The leader's desired cruise speed, m/s.
    pub cruise_speed_mps: f64,
    /// Proportional gain of the leader's speed loop, 1/s.
    pub speed_gain_per_s: f64,
    /// The leader's desired speed stays this far below the line limit, m/s.
    pub speed_limit_margin_mps: f64,
    /// Limit the leader's acceleration to what every train can follow (docs/method.md §5).
    pub string_feasibility: bool,
    /// Input authority kept free for the followers' own corrections when the leader limits its
    /// acceleration (on top of the tube margin), m/s².
    pub follower_reserve_mps2: f64,
    /// Look-ahead braking curves (docs/method.md §12), and what they count on.
    pub look_ahead: bool,
    /// Share of the weakest train's electric brake the braking curves count on.
    pub electric_brake_share: f64,
    /// Share of the air brake's full-service force the braking curves count on.
    pub air_brake_share: f64,
    /// Reaction time t_r, s: the braking curves are read v·t_r ahead.
    pub reaction_time_s: f64,
    /// Gap planning (docs/method.md §12) and what it aims for.
    pub gap_planning: bool,
    /// Margin of the planned gaps above the safety spacing in the nominal rollout, m.
    pub gap_margin_m: f64,
    /// The largest acceleration an opening or closing asks of a follower, m/s².
    pub gap_opening_accel_mps2: f64,
    /// What the followers' planned places repeat.
    pub gap_reference: GapReference,
}

pub(in crate::scenario) fn check<'a>(c: &mut Checker<'a>, sec: &Sec<'a>, s: &mut LeaderConfig) {
    let d = LeaderConfig::default();
    let (x, dx) = (&mut s.cruise_speed_kmh, d.cruise_speed_kmh);
    c.number(sec, "cruise_speed_kmh", x, dx, (1.0, 300.0), "km/h");
    let (x, dx) = (&mut s.speed_gain_per_s, d.speed_gain_per_s);
    c.number(sec, "speed_gain_per_s", x, dx, (0.0, 2.0), "1/s");
    let (x, dx) = (&mut s.speed_limit_margin_kmh, d.speed_limit_margin_kmh);
    c.number(sec, "speed_limit_margin_kmh", x, dx, (0.0, 50.0), "km/h");
    c.flag(sec, "string_feasibility");
    let (x, dx) = (&mut s.follower_reserve_mps2, d.follower_reserve_mps2);
    c.number(sec, "follower_reserve_mps2", x, dx, (0.0, 1.0), "m/s²");
    c.flag(sec, "look_ahead");
    let (x, dx) = (&mut s.electric_brake_share, d.electric_brake_share);
    c.number(sec, "electric_brake_share", x, dx, (0.05, 1.0), "");
    let (x, dx) = (&mut s.air_brake_share, d.air_brake_share);
    c.number(sec, "air_brake_share", x, dx, (0.05, 1.0), "");
    let (x, dx) = (&mut s.reaction_time_s, d.reaction_time_s);
    c.number(sec, "reaction_time_s", x, dx, (0.0, 120.0), "s");
    c.flag(sec, "gap_planning");
    let (x, dx) = (&mut s.gap_margin_m, d.gap_margin_m);
    c.number(sec, "gap_margin_m", x, dx, (0.0, 5000.0), "m");
    let (x, dx) = (&mut s.gap_opening_accel_mps2, d.gap_opening_accel_mps2);
    c.number(sec, "gap_opening_accel_mps2", x, dx, (1e-4, 0.1), "m/s²");
    c.choice::<GapReference>(sec, "gap_reference");
    c.finish(sec);
}

pub(in crate::scenario) fn to_si(l: &LeaderConfig) -> LeaderSettings {
    LeaderSettings {
        cruise_speed_mps: kmh_to_mps(l.cruise_speed_kmh),
        speed_gain_per_s: l.speed_gain_per_s,
        speed_limit_margin_mps: kmh_to_mps(l.speed_limit_margin_kmh),
        string_feasibility: l.string_feasibility,
        follower_reserve_mps2: l.follower_reserve_mps2,
        look_ahead: l.look_ahead,
        electric_brake_share: l.electric_brake_share,
        air_brake_share: l.air_brake_share,
        reaction_time_s: l.reaction_time_s,
        gap_planning: l.gap_planning,
        gap_margin_m: l.gap_margin_m,
        gap_opening_accel_mps2: l.gap_opening_accel_mps2,
        gap_reference: l.gap_reference,
    }
}

pub(in crate::scenario) fn file_form(hint: &LeaderConfig, si: &LeaderSettings) -> LeaderConfig {
    LeaderConfig {
        cruise_speed_kmh: kmh(hint.cruise_speed_kmh, si.cruise_speed_mps),
        speed_gain_per_s: si.speed_gain_per_s,
        speed_limit_margin_kmh: kmh(hint.speed_limit_margin_kmh, si.speed_limit_margin_mps),
        string_feasibility: si.string_feasibility,
        follower_reserve_mps2: si.follower_reserve_mps2,
        look_ahead: si.look_ahead,
        electric_brake_share: si.electric_brake_share,
        air_brake_share: si.air_brake_share,
        reaction_time_s: si.reaction_time_s,
        gap_planning: si.gap_planning,
        gap_margin_m: si.gap_margin_m,
        gap_opening_accel_mps2: si.gap_opening_accel_mps2,
        gap_reference: si.gap_reference,
    }
}
