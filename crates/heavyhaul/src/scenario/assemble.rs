//! File form ⇄ SI form of the whole scenario. Each section converts itself (its file under
//! `section/`); here they are put together with what spans sections: the train (`[consist]`
//! and `[resistance]`), the locomotive (`[traction]`, `[braking]` and the adhesive mass) and
//! where the leader starts (`[platoon]` on the track). Writing back keeps each value's spelling
//! (module `spelling`).

use super::config::ScenarioConfig;
use super::geometry::{placement, top_speed_mps};
use super::load::resolve;
use super::section::{
    adaptation, adhesion, air_brake, characteristic, consist, control, disturbance, faults, leader,
    platoon, resistance, scenario,
};
use super::spelling::Spelling;
use super::Scenario;
use crate::adhesion::Locomotive;
use crate::track::TrackProfile;
use crate::train::Train;
use crate::units::tonnes_to_kg;
use std::path::Path;

/// The SI scenario of a checked configuration.
pub(super) fn build(c: ScenarioConfig, track: TrackProfile, source: &Path) -> Scenario {
    let train = Train::new(c.consist.consist(), c.resistance.davis());
    let (_, leader_start_m) = placement(&c, &train, &track);
    let platoon = platoon::to_si(&c.platoon, train.length_m(), leader_start_m);
    let adhesion = adhesion::to_si(&c.adhesion, top_speed_mps(&track));
    let locomotive = Locomotive {
        traction: c.traction.characteristic(),
        braking: c.braking.characteristic(),
        adhesive_mass_kg: tonnes_to_kg(c.consist.adhesive_mass_t()),
    };
    Scenario {
        name: c.scenario.name.clone(),
        description: c.scenario.description.clone(),
        source: source.to_path_buf(),
        track_file: resolve(source, &c.scenario.track_file),
        track,
        seed: c.scenario.seed,
        duration_s: c.scenario.duration_s,
        condition: c.scenario.condition,
        train,
        locomotive,
        air_brake: c.air_brake.settings(),
        adhesion,
        adaptation: adaptation::to_si(&c.adaptation),
        platoon,
        leader: leader::to_si(&c.leader),
        control: control::to_si(&c.control),
        pid: c.pid,
        rpi_tube: c.rpi_tube,
        disturbance: disturbance::to_si(&c.disturbance, source),
        faults: faults::to_si(&c.faults),
        plant: c.plant.clone(),
        metrics: c.metrics.clone(),
        config: Spelling(c),
    }
}

/// The configuration that builds `s` (see `spelling` for what "builds" means after changes).
pub(super) fn file_form(s: &Scenario) -> ScenarioConfig {
    let hint = &s.config;
    let (traction, braking) = (&s.locomotive.traction, &s.locomotive.braking);
    let mut c = ScenarioConfig {
        scenario: scenario::file_form(s),
        consist: consist::file_form(&hint.consist, &s.train.consist),
        resistance: resistance::file_form(&s.train.resistance),
        traction: characteristic::traction_file_form(&hint.traction, traction),
        braking: characteristic::braking_file_form(&hint.braking, braking),
        air_brake: air_brake::file_form(&hint.air_brake, &s.air_brake),
        adhesion: adhesion::file_form(&hint.adhesion, &s.adhesion),
        adaptation: adaptation::file_form(&s.adaptation),
        platoon: platoon::file_form(&hint.platoon, &s.platoon, s.train.length_m()),
        leader: leader::file_form(&hint.leader, &s.leader),
        control: control::file_form(&hint.control, &s.control),
        pid: s.pid,
        rpi_tube: s.rpi_tube,
        disturbance: disturbance::file_form(&hint.disturbance, &s.disturbance, &s.source),
        faults: faults::file_form(&hint.faults, &s.faults),
        plant: s.plant.clone(),
        metrics: s.metrics.clone(),
    };
    // `None` (derived) when the derived start is the scenario's.
    let start = s.platoon.leader_start_m;
    if hint.platoon.leader_start_m != Some(start) {
        c.platoon.leader_start_m = None;
        if placement(&c, &s.train, &s.track).1 != start {
            c.platoon.leader_start_m = Some(start);
        }
    }
    c
}
