//! The rules across sections that need the track: where the platoon starts (from `[platoon]`,
//! the consist and the track's start) and whether the run, with the controllers' preview, stays
//! on the line (`[scenario]`, `[control]` and the track's speed limits).

use super::checker::Checker;
use super::config::ScenarioConfig;
use super::section::control::horizon_steps;
use crate::track::TrackProfile;
use crate::train::Train;
use crate::units::kmh_to_mps;

/// The highest speed limit of a track, m/s.
pub(super) fn top_speed_mps(track: &TrackProfile) -> f64 {
    track
        .segments()
        .iter()
        .map(|s| kmh_to_mps(s.speed_limit_kmh))
        .fold(0.0, f64::max)
}

/// Where the platoon starts: (track the platoon needs behind the leader's head, the leader's
/// head position), m.
pub(super) fn placement(c: &ScenarioConfig, train: &Train, track: &TrackProfile) -> (f64, f64) {
    let p = &c.platoon;
    let train_length_m = p.train_length_m.unwrap_or(train.length_m());
    let gap = p.time_headway_s * kmh_to_mps(p.initial_speed_kmh)
        + p.standstill_spacing_m
        + train_length_m;
    let needed_behind =
        train.length_m() + (p.trains as f64 - 1.0) * gap + p.initial_spacing_error_m.abs() + 10.0;
    let leader_start_m = p
        .leader_start_m
        .unwrap_or(track.start_m() + needed_behind + 100.0);
    (needed_behind, leader_start_m)
}

/// The rules that need the track: the platoon must start on it and the run must end on it.
pub(super) fn check_geometry(ch: &mut Checker, c: &ScenarioConfig, track: &TrackProfile) {
    let train = Train::new(c.consist.consist(), c.resistance.davis());
    let (needed_behind, leader_start_m) = placement(c, &train, track);
    let root = ch.root();
    let sec = |name: &str| root.detached(name);
    if leader_start_m - needed_behind < track.start_m() {
        let message = format!(
            "the platoon's last train would start off the track: the leader must start at least {:.1} m into it (track starts at {:.1} m)",
            needed_behind,
            track.start_m()
        );
        ch.error(&sec("platoon"), "leader_start_m", leader_start_m, message);
    }
    let v_lim_max = top_speed_mps(track);
    let duration_s = c.scenario.duration_s;
    let preview =
        v_lim_max * horizon_steps(&c.control) as f64 * c.control.sampling_time_s * 1.5 + 200.0;
    let reach = leader_start_m + v_lim_max * duration_s + preview;
    if reach > track.end_m() {
        let message = format!(
            "too long for the track: at up to {:.0} km/h the leader and its preview would reach {:.0} m, past the end of the track at {:.0} m (at most {:.0} s fit)",
            v_lim_max * 3.6,
            reach,
            track.end_m(),
            ((track.end_m() - preview - leader_start_m) / v_lim_max).max(0.0)
        );
        ch.error(&sec("scenario"), "duration_s", duration_s, message);
    }
}
