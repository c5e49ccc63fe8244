//! `[platoon]`: the formation and its initial state. The file gives the initial speed in km/h,
//! [`PlatoonSettings`] in m/s, with the derived train length and start filled in.

use crate::scenario::checker::{Checker, Sec};
use crate::scenario::spelling::kmh;
use crate::units::kmh_to_mps;
use serde::{Deserialize, Serialize};

/// `[platoon]`: formation and initial state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PlatoonConfig {
    /// N, leader included, 1 to 1024 (default 4).
    pub trains: usize,
    /// The leader's speed at t = 0, km/h (default 68); follower i starts at v_1 − Δv_i(0).
    pub initial_speed_kmh: f64,
    /// Δv_i(0) = v_1 − v_i of every follower, m/s (default −0.5: followers start faster).
    pub initial_speed_error_mps: f64,
    /// Δs_i(0) of every follower, m (default 5: each starts 5 m behind its place s_1 − d_i).
    pub initial_spacing_error_m: f64,
    /// Standstill spacing S_d, m (default 800): the desired gap is t_d·v_1 + S_d (eq. 7).
    pub standstill_spacing_m: f64,
    /// Safety margin S_m, m (default 110): the least gap of the safety spacing (25); at most
    /// `standstill_spacing_m`.
    pub safety_margin_m: f64,
    /// Time headway t_d, s (default 1; Table 2 gives none, docs/method.md §5).
    pub time_headway_s: f64,
    /// S_l of the geometry (eq. 7), m; `None`: the consist's length (686.2 m by default). The
    /// measured gap always subtracts the consist's length.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub train_length_m: Option<f64>,
    /// The leader's head at t = 0, m; `None`: far enough into the track for the whole platoon.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub leader_start_m: Option<f64>,
}

impl Default for PlatoonConfig {
    fn default() -> Self {
        PlatoonConfig {
            trains: 4,
            initial_speed_kmh: 68.0,
            initial_speed_error_mps: -0.5,
            initial_spacing_error_m: 5.0,
            standstill_spacing_m: 800.0,
            safety_margin_m: 110.0,
            time_headway_s: 1.0,
            train_length_m: None,
            leader_start_m: None,
        }
    }
}

impl PlatoonConfig {
    /// The defaults with every optional key given: the schema's `[platoon]`.
    pub(in crate::scenario) fn every_key() -> Self {
        PlatoonConfig {
            train_length_m: Some(1.0),
            leader_start_m: Some(0.0),
            ..PlatoonConfig::default()
        }
    }
}

/// `[platoon]` in SI, with the train length and the leader's start resolved.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PlatoonSettings {
    /// N, leader included.
    pub trains: usize,
    /// The leader's speed at t = 0, m/s.
    pub initial_speed_mps: f64,
    /// Δv_i(0) of every follower, m/s (−0.5 in the paper: followers faster).
    pub initial_speed_error_mps: f64,
    /// Δs_i(0) of every follower, m.
    pub initial_spacing_error_m: f64,
    /// S_d, m.
    pub standstill_spacing_m: f64,
    /// S_m, m.
    pub safety_margin_m: f64,
    /// t_d, s.
    pub time_headway_s: f64,
    /// S_l used in the geometry (eq. 7), m: the consist length unless overridden.
    pub train_length_m: f64,
    /// Head position of the leader at t = 0, m.
    pub leader_start_m: f64,
}

pub(in crate::scenario) fn check<'a>(c: &mut Checker<'a>, sec: &Sec<'a>, s: &mut PlatoonConfig) {
    let d = PlatoonConfig::default();
    c.whole(sec, "trains", &mut s.trains, d.trains, 1, 1024);
    let (x, dx) = (&mut s.initial_speed_kmh, d.initial_speed_kmh);
    c.number(sec, "initial_speed_kmh", x, dx, (1.0, 300.0), "km/h");
    let (x, dx) = (&mut s.initial_speed_error_mps, d.initial_speed_error_mps);
    c.number(sec, "initial_speed_error_mps", x, dx, (-10.0, 10.0), "m/s");
    let (x, dx) = (&mut s.initial_spacing_error_m, d.initial_spacing_error_m);
    c.number(sec, "initial_spacing_error_m", x, dx, (-500.0, 500.0), "m");
    let (x, dx) = (&mut s.standstill_spacing_m, d.standstill_spacing_m);
    c.number(sec, "standstill_spacing_m", x, dx, (0.0, 1.0e5), "m");
    let (x, dx) = (&mut s.safety_margin_m, d.safety_margin_m);
    c.number(sec, "safety_margin_m", x, dx, (0.0, 1.0e4), "m");
    let (x, dx) = (&mut s.time_headway_s, d.time_headway_s);
    c.number(sec, "time_headway_s", x, dx, (0.0, 600.0), "s");
    if s.train_length_m.is_some() || c.raw(sec, "train_length_m").is_some() {
        // Wrong: the consist's own length, as when absent.
        let mut sl = s.train_length_m.unwrap_or(f64::NAN);
        c.number(sec, "train_length_m", &mut sl, f64::NAN, (1.0, 1.0e4), "m");
        s.train_length_m = Some(sl).filter(|x| !x.is_nan());
    }
    let start = &mut s.leader_start_m;
    c.number_opt(sec, "leader_start_m", start, (-1.0e9, 1.0e9), "m");
    c.finish(sec);
    if s.safety_margin_m > s.standstill_spacing_m {
        let message = format!("must not exceed standstill_spacing_m ({} m): the desired gap would violate the safety spacing", s.standstill_spacing_m);
        c.error(sec, "safety_margin_m", s.safety_margin_m, message);
    }
}

/// The SI form, the consist's length standing in for an absent `train_length_m`.
pub(in crate::scenario) fn to_si(
    p: &PlatoonConfig,
    consist_length_m: f64,
    leader_start_m: f64,
) -> PlatoonSettings {
    PlatoonSettings {
        trains: p.trains,
        initial_speed_mps: kmh_to_mps(p.initial_speed_kmh),
        initial_speed_error_mps: p.initial_speed_error_mps,
        initial_spacing_error_m: p.initial_spacing_error_m,
        standstill_spacing_m: p.standstill_spacing_m,
        safety_margin_m: p.safety_margin_m,
        time_headway_s: p.time_headway_s,
        train_length_m: p.train_length_m.unwrap_or(consist_length_m),
        leader_start_m,
    }
}

/// The file form; `leader_start_m` stays as configured (the caller knows whether it is derived).
pub(in crate::scenario) fn file_form(
    hint: &PlatoonConfig,
    si: &PlatoonSettings,
    consist_length_m: f64,
) -> PlatoonConfig {
    let own_length = match hint.train_length_m {
        Some(x) => x == si.train_length_m,
        None => si.train_length_m == consist_length_m,
    };
    PlatoonConfig {
        trains: si.trains,
        initial_speed_kmh: kmh(hint.initial_speed_kmh, si.initial_speed_mps),
        initial_speed_error_mps: si.initial_speed_error_mps,
        initial_spacing_error_m: si.initial_spacing_error_m,
        standstill_spacing_m: si.standstill_spacing_m,
        safety_margin_m: si.safety_margin_m,
        time_headway_s: si.time_headway_s,
        train_length_m: if own_length {
            hint.train_length_m
        } else {
            Some(si.train_length_m)
        },
        leader_start_m: hint.leader_start_m,
    }
}
