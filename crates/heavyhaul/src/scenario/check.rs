//! The validation pass: every section's checks (in its file under `section/`) in one pass over
//! a [`ScenarioConfig`] (from a file or built in code), in the order below, which is the order
//! problems are reported in. A value out of range is reported and replaced by its section
//! default in the returned copy, so that the cross-field rules judge what the rest of the file
//! says, and every problem is reported at once.

use super::checker::Checker;
use super::config::ScenarioConfig;
use super::section::{
    adaptation, adhesion, air_brake, characteristic, consist, control, disturbance, faults, leader,
    metrics, pid, plant, platoon, resistance, rpi_tube, scenario,
};

/// Checks everything but the track; returns the configuration with bad values at their defaults.
/// `track_given`: the track comes as a profile, so `track_file` may be empty.
pub(super) fn check_config(
    c: &mut Checker,
    config: &ScenarioConfig,
    track_given: bool,
) -> ScenarioConfig {
    let mut s = config.clone();
    let root = c.root();
    let sec = c.section(&root, "scenario");
    let has_track = scenario::check(c, &sec, &mut s.scenario, track_given);
    let sec = c.section(&root, "consist");
    consist::check(c, &sec, &mut s.consist);
    let sec = c.section(&root, "resistance");
    resistance::check(c, &sec, &mut s.resistance);
    let sec = c.section(&root, "traction");
    characteristic::check_traction(c, &sec, &mut s.traction);
    let sec = c.section(&root, "braking");
    characteristic::check_braking(c, &sec, &mut s.braking);
    let sec = c.section(&root, "air_brake");
    air_brake::check(c, &sec, &mut s.air_brake);
    let sec = c.section(&root, "adhesion");
    adhesion::check(c, &sec, &mut s.adhesion);
    let sec = c.section(&root, "adaptation");
    adaptation::check(c, &sec, &mut s.adaptation);
    let sec = c.section(&root, "platoon");
    platoon::check(c, &sec, &mut s.platoon);
    let sec = c.section(&root, "leader");
    leader::check(c, &sec, &mut s.leader);
    let sec = c.section(&root, "control");
    control::check(c, &sec, &mut s.control);
    let sec = c.section(&root, "pid");
    pid::check(c, &sec, &mut s.pid);
    let sec = c.section(&root, "rpi_tube");
    rpi_tube::check(c, &sec, &mut s.rpi_tube);
    let sec = c.section(&root, "disturbance");
    disturbance::check(c, &sec, &mut s.disturbance);
    let sec = c.section(&root, "faults");
    faults::check(c, &sec, &mut s.faults);
    let sec = c.section(&root, "plant");
    plant::check(c, &sec, &mut s.plant);
    let sec = c.section(&root, "metrics");
    metrics::check(c, &sec, &mut s.metrics, s.scenario.duration_s);
    c.finish(&root);
    if !has_track {
        s.scenario.track_file.clear();
    }
    s
}
