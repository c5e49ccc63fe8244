//! Every range and cross-field rule of a scenario, section by section, in one pass over a
//! [`ScenarioConfig`] (from a file or built in code). A value out of range is reported and
//! replaced by its section default in the returned copy, so that the cross-field rules judge
//! what the rest of the file says, and every problem is reported at once.

use super::checker::{Checker, Sec};
use super::config::*;
use super::section;
use super::{MetricsSettings, PlantSettings};
use crate::adhesion::RailCondition;

/// Checks everything but the track; returns the configuration with bad values at their defaults.
/// `track_given`: the track comes as a profile, so `track_file` may be empty.
pub(super) fn check_config(
    c: &mut Checker,
    config: &ScenarioConfig,
    track_given: bool,
) -> ScenarioConfig {
    let mut s = config.clone();
    let root = c.root();
    let sc = c.section(&root, "scenario");
    let has_track = scenario(c, &sc, &mut s.scenario, track_given);
    let cs = c.section(&root, "consist");
    section::consist::check(c, &cs, &mut s.consist);
    let rs = c.section(&root, "resistance");
    section::resistance::check(c, &rs, &mut s.resistance);
    let tr = c.section(&root, "traction");
    section::characteristic::check_traction(c, &tr, &mut s.traction);
    let br = c.section(&root, "braking");
    section::characteristic::check_braking(c, &br, &mut s.braking);
    let ab = c.section(&root, "air_brake");
    section::air_brake::check(c, &ab, &mut s.air_brake);
    let ad = c.section(&root, "adhesion");
    section::adhesion::check(c, &ad, &mut s.adhesion);
    let aa = c.section(&root, "adaptation");
    section::adaptation::check(c, &aa, &mut s.adaptation);
    let pl = c.section(&root, "platoon");
    section::platoon::check(c, &pl, &mut s.platoon);
    let ld = c.section(&root, "leader");
    section::leader::check(c, &ld, &mut s.leader);
    let ct = c.section(&root, "control");
    section::control::check(c, &ct, &mut s.control);
    let pd = c.section(&root, "pid");
    section::pid::check(c, &pd, &mut s.pid);
    let rt = c.section(&root, "rpi_tube");
    section::rpi_tube::check(c, &rt, &mut s.rpi_tube);
    let ds = c.section(&root, "disturbance");
    disturbance(c, &ds, &mut s.disturbance);
    let fl = c.section(&root, "faults");
    faults(c, &fl, &mut s.faults);
    let pt = c.section(&root, "plant");
    plant(c, &pt, &mut s.plant);
    let mt = c.section(&root, "metrics");
    metrics(c, &mt, &mut s.metrics, s.scenario.duration_s);
    c.finish(&root);
    if !has_track {
        s.scenario.track_file.clear();
    }
    s
}

/// `[scenario]`; whether it names a track file.
fn scenario<'a>(
    c: &mut Checker<'a>,
    sec: &Sec<'a>,
    s: &mut ScenarioSection,
    track_given: bool,
) -> bool {
    c.text(sec, "name");
    c.text(sec, "description");
    let seed_default = ScenarioSection::default().seed;
    c.whole(sec, "seed", &mut s.seed, seed_default, 0, u64::MAX >> 1);
    c.number_required(sec, "duration_s", &mut s.duration_s, (1.0, 1.0e6), "s");
    c.choice::<RailCondition>(sec, "condition");
    let what = "the path of a track CSV, relative to this file";
    let ok = (track_given && s.track_file.is_empty())
        || c.text_required(sec, "track_file", &s.track_file, what);
    c.finish(sec);
    ok
}

fn disturbance<'a>(c: &mut Checker<'a>, sec: &Sec<'a>, s: &mut DisturbanceConfig) {
    let d = DisturbanceConfig::default();
    c.choice::<DisturbanceModel>(sec, "kind");
    c.number(
        sec,
        "rho",
        &mut s.rho,
        d.rho,
        (0.0, 100.0),
        "(actual/design bound)",
    );
    let tau = &mut s.adhesion_correlation_s;
    c.number(
        sec,
        "adhesion_correlation_s",
        tau,
        d.adhesion_correlation_s,
        (0.01, 1.0e5),
        "s",
    );
    c.text(sec, "replay_file");
    if c.raw(sec, "replay_file").is_some() && s.replay_file.is_none() {
        s.replay_file = Some(String::new());
    }
    c.flag(sec, "disturb_leader");
    if s.kind == DisturbanceModel::Replay {
        match &s.replay_file {
            Some(f) => {
                let file = super::load::resolve(c.file, f);
                if !file.is_file() {
                    let message = format!("no such file ({})", file.display());
                    c.error(sec, "replay_file", format!("\"{f}\""), message);
                }
            }
            None => {
                let message =
                    "is missing: kind = \"replay\" needs a CSV file of w per step and train";
                c.error(sec, "replay_file", "", message);
                s.kind = DisturbanceModel::None;
            }
        }
    }
    c.finish(sec);
}

fn faults<'a>(c: &mut Checker<'a>, sec: &Sec<'a>, s: &mut FaultsConfig) {
    let typed: Vec<f64> = s.solver_failure_steps.iter().map(|&k| k as f64).collect();
    let steps = c.numbers(
        sec,
        "solver_failure_steps",
        &typed,
        ((0, 100_000), (0.0, 1e9)),
        "(step numbers)",
    );
    if steps.is_none() {
        s.solver_failure_steps.clear();
    }
    let steps = steps.unwrap_or_default();
    blackouts(c, sec, s);
    adhesion_drop(c, sec, s);
    let d = FaultsConfig::default();
    let p = &mut s.solver_failure_rate;
    c.number(
        sec,
        "solver_failure_rate",
        p,
        d.solver_failure_rate,
        (0.0, 1.0),
        "(probability)",
    );
    let p = &mut s.message_loss_rate;
    c.number(
        sec,
        "message_loss_rate",
        p,
        d.message_loss_rate,
        (0.0, 1.0),
        "(probability)",
    );
    let n = &mut s.message_delay_steps;
    c.whole(
        sec,
        "message_delay_steps",
        n,
        d.message_delay_steps,
        0,
        1000,
    );
    let t = &mut s.safe_mode_after_s;
    c.number(
        sec,
        "safe_mode_after_s",
        t,
        d.safe_mode_after_s,
        (0.0, 1e6),
        "s",
    );
    c.finish(sec);
    if steps.iter().any(|k| k.fract() != 0.0) {
        let message = "must hold whole step numbers";
        c.error(sec, "solver_failure_steps", format!("{steps:?}"), message);
    }
}

/// Blackout starts and durations, one each.
fn blackouts<'a>(c: &mut Checker<'a>, sec: &Sec<'a>, s: &mut FaultsConfig) {
    let starts = c.numbers(
        sec,
        "blackout_start_s",
        &s.blackout_start_s,
        ((0, 1000), (0.0, 1e7)),
        "s",
    );
    s.blackout_start_s = starts.unwrap_or_default();
    let lengths = c.numbers(
        sec,
        "blackout_duration_s",
        &s.blackout_duration_s,
        ((0, 1000), (0.0, 1e7)),
        "s",
    );
    s.blackout_duration_s = lengths.unwrap_or_default();
    if s.blackout_start_s.len() != s.blackout_duration_s.len() {
        let message = format!(
            "must have one entry per blackout_start_s ({} given)",
            s.blackout_start_s.len()
        );
        c.error(
            sec,
            "blackout_duration_s",
            format!("{:?}", s.blackout_duration_s),
            message,
        );
    }
}

fn adhesion_drop<'a>(c: &mut Checker<'a>, sec: &Sec<'a>, s: &mut FaultsConfig) {
    let d = FaultsConfig::default();
    c.number_opt(
        sec,
        "adhesion_drop_start_s",
        &mut s.adhesion_drop_start_s,
        (0.0, 1e7),
        "s",
    );
    let len = &mut s.adhesion_drop_duration_s;
    c.number(
        sec,
        "adhesion_drop_duration_s",
        len,
        d.adhesion_drop_duration_s,
        (0.0, 1e7),
        "s",
    );
    let k = &mut s.adhesion_drop_factor;
    c.number(
        sec,
        "adhesion_drop_factor",
        k,
        d.adhesion_drop_factor,
        (0.0, 1.0),
        "(μ'/μ0)",
    );
}

/// A numeric key of a section: name, value, default, allowed range, unit.
type NumberKey<'k> = (&'static str, &'k mut f64, f64, (f64, f64), &'static str);

fn plant<'a>(c: &mut Checker<'a>, sec: &Sec<'a>, s: &mut PlantSettings) {
    let d = PlantSettings::default();
    c.number(
        sec,
        "substep_s",
        &mut s.substep_s,
        d.substep_s,
        (1e-4, 0.1),
        "s",
    );
    c.choice::<super::PlantModel>(sec, "model");
    let (per_mass, max) = (&mut s.vehicles_per_mass, 1000);
    c.whole(
        sec,
        "vehicles_per_mass",
        per_mass,
        d.vehicles_per_mass,
        1,
        max,
    );
    let numbers: [NumberKey; 10] = [
        (
            "multi_mass_substep_s",
            &mut s.multi_mass_substep_s,
            d.multi_mass_substep_s,
            (1e-4, 0.5),
            "s",
        ),
        (
            "coupler_slack_m",
            &mut s.coupler_slack_m,
            d.coupler_slack_m,
            (0.0, 0.5),
            "m",
        ),
        (
            "draft_gear_preload_kn",
            &mut s.draft_gear_preload_kn,
            d.draft_gear_preload_kn,
            (0.0, 5000.0),
            "kN",
        ),
        (
            "draft_gear_stiffness_mn_per_m",
            &mut s.draft_gear_stiffness_mn_per_m,
            d.draft_gear_stiffness_mn_per_m,
            (1e-3, 1e4),
            "MN/m",
        ),
        (
            "draft_gear_stroke_m",
            &mut s.draft_gear_stroke_m,
            d.draft_gear_stroke_m,
            (1e-3, 1.0),
            "m",
        ),
        (
            "draft_gear_unloading_ratio",
            &mut s.draft_gear_unloading_ratio,
            d.draft_gear_unloading_ratio,
            (0.0, 1.0),
            "(share)",
        ),
        (
            "locked_stiffness_mn_per_m",
            &mut s.locked_stiffness_mn_per_m,
            d.locked_stiffness_mn_per_m,
            (1e-3, 1e5),
            "MN/m",
        ),
        (
            "draft_gear_damping_kn_s_per_m",
            &mut s.draft_gear_damping_kn_s_per_m,
            d.draft_gear_damping_kn_s_per_m,
            (0.0, 1e5),
            "kN·s/m",
        ),
        (
            "draft_gear_transition_speed_mps",
            &mut s.draft_gear_transition_speed_mps,
            d.draft_gear_transition_speed_mps,
            (1e-5, 1.0),
            "m/s",
        ),
        (
            "coupler_force_limit_kn",
            &mut s.coupler_force_limit_kn,
            d.coupler_force_limit_kn,
            (1.0, 1e5),
            "kN",
        ),
    ];
    for (key, value, default, range, unit) in numbers {
        c.number(sec, key, value, default, range, unit);
    }
    c.finish(sec);
    if s.locked_stiffness_mn_per_m < s.draft_gear_stiffness_mn_per_m {
        let message = format!(
            "must be at least draft_gear_stiffness_mn_per_m ({} MN/m): the locked stage is the stiff one",
            s.draft_gear_stiffness_mn_per_m
        );
        c.error(
            sec,
            "locked_stiffness_mn_per_m",
            s.locked_stiffness_mn_per_m,
            message,
        );
    }
}

fn metrics<'a>(c: &mut Checker<'a>, sec: &Sec<'a>, s: &mut MetricsSettings, duration_s: f64) {
    let d = MetricsSettings::default();
    let t0 = &mut s.steady_state_start_s;
    c.number(
        sec,
        "steady_state_start_s",
        t0,
        d.steady_state_start_s,
        (0.0, 1e7),
        "s",
    );
    c.finish(sec);
    if s.steady_state_start_s >= duration_s {
        let message = format!("must be below scenario.duration_s ({duration_s} s): the statistics window would be empty");
        c.error(sec, "steady_state_start_s", s.steady_state_start_s, message);
    }
}
