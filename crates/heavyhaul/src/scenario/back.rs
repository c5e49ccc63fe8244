//! SI form → file form, for writing a [`Scenario`] back. Each value keeps the spelling of the
//! configuration the scenario was built from when that spelling still gives the SI value; a value
//! changed in SI (e.g. `scenario.platoon.trains = 6`) is converted back to file units (rounded
//! to the nearest double, so a km/h value set in m/s may read back one ulp away).

use super::config::*;
use super::geometry::placement;
use super::load::resolve;
use super::section::characteristic;
use super::*;
use std::path::Path;

/// The configuration that builds `s` (see the module doc for what "builds" means after changes).
pub(super) fn file_form(s: &Scenario) -> ScenarioConfig {
    let hint = &s.config;
    let mut c = ScenarioConfig {
        scenario: ScenarioSection {
            name: s.name.clone(),
            description: s.description.clone(),
            track_file: track_name(s),
            seed: s.seed,
            duration_s: s.duration_s,
            condition: s.condition,
        },
        consist: section::consist::file_form(&hint.consist, &s.train.consist),
        resistance: section::resistance::file_form(&s.train.resistance),
        traction: characteristic::traction_file_form(&hint.traction, &s.locomotive.traction),
        braking: characteristic::braking_file_form(&hint.braking, &s.locomotive.braking),
        air_brake: section::air_brake::file_form(&hint.air_brake, &s.air_brake),
        adhesion: section::adhesion::file_form(&hint.adhesion, &s.adhesion),
        adaptation: section::adaptation::file_form(&s.adaptation),
        platoon: section::platoon::file_form(&hint.platoon, &s.platoon, s.train.length_m()),
        leader: section::leader::file_form(&hint.leader, &s.leader),
        control: section::control::file_form(&hint.control, &s.control),
        pid: s.pid,
        rpi_tube: s.rpi_tube,
        disturbance: disturbance(&hint.disturbance, &s.disturbance, &s.source),
        faults: faults(&hint.faults, &s.faults),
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

fn track_name(s: &Scenario) -> String {
    let hint = &s.config.scenario.track_file;
    if resolve(&s.source, hint) == s.track_file {
        hint.clone()
    } else {
        s.track_file.display().to_string()
    }
}

fn disturbance(
    hint: &DisturbanceConfig,
    si: &DisturbanceSettings,
    source: &Path,
) -> DisturbanceConfig {
    let mut d = DisturbanceConfig {
        kind: DisturbanceModel::None,
        rho: si.rho,
        adhesion_correlation_s: hint.adhesion_correlation_s,
        replay_file: hint.replay_file.clone(),
        disturb_leader: si.disturb_leader,
    };
    match &si.kind {
        DisturbanceKind::None => {}
        DisturbanceKind::Uniform => d.kind = DisturbanceModel::Uniform,
        DisturbanceKind::Adhesion { correlation_s } => {
            d.kind = DisturbanceModel::Adhesion;
            d.adhesion_correlation_s = *correlation_s;
        }
        DisturbanceKind::Replay { file } => {
            d.kind = DisturbanceModel::Replay;
            let same =
                hint.replay_file.as_deref().map(|f| resolve(source, f)) == Some(file.clone());
            if !same {
                d.replay_file = Some(file.display().to_string());
            }
        }
    }
    d
}

fn faults(hint: &FaultsConfig, si: &FaultSettings) -> FaultsConfig {
    let (starts, lengths) = si.blackouts_s.iter().copied().unzip();
    let (drop_start, drop_length, drop_factor) = match si.adhesion_drop {
        Some((s, l, f)) => (Some(s), l, f),
        None => (
            None,
            hint.adhesion_drop_duration_s,
            hint.adhesion_drop_factor,
        ),
    };
    FaultsConfig {
        solver_failure_steps: si.solver_failure_steps.clone(),
        solver_failure_rate: si.solver_failure_rate,
        message_loss_rate: si.message_loss_rate,
        message_delay_steps: si.message_delay_steps,
        blackout_start_s: starts,
        blackout_duration_s: lengths,
        safe_mode_after_s: si.safe_mode_after_s,
        adhesion_drop_start_s: drop_start,
        adhesion_drop_duration_s: drop_length,
        adhesion_drop_factor: drop_factor,
    }
}
