//! File form ⇄ SI form. [`build`] turns a checked configuration and its track into a
//! [`Scenario`]; [`file_form`] turns a Scenario back into a configuration, keeping each value as
//! the configuration it was built from spelled it when that still gives the SI value (so an
//! unchanged scenario writes back exactly), else converting the SI value back to file units.

use super::config::*;
use super::geometry::{placement, top_speed_mps};
use super::load::resolve;
use super::*;
use crate::units::tonnes_to_kg;
use std::path::Path;

/// The SI scenario of a checked configuration.
pub(super) fn build(c: ScenarioConfig, track: TrackProfile, source: &Path) -> Scenario {
    let train = Train::new(c.consist.consist(), c.resistance.davis());
    let (_, leader_start_m) = placement(&c, &train, &track);
    let platoon = section::platoon::to_si(&c.platoon, train.length_m(), leader_start_m);
    let adhesion = section::adhesion::to_si(&c.adhesion, top_speed_mps(&track));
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
        adaptation: section::adaptation::to_si(&c.adaptation),
        platoon,
        leader: section::leader::to_si(&c.leader),
        control: section::control::to_si(&c.control),
        pid: c.pid,
        rpi_tube: c.rpi_tube,
        disturbance: disturbance(&c.disturbance, source),
        faults: faults(&c.faults),
        plant: c.plant.clone(),
        metrics: c.metrics.clone(),
        config: Spelling(c),
    }
}

fn disturbance(d: &DisturbanceConfig, source: &Path) -> DisturbanceSettings {
    let kind = match d.kind {
        DisturbanceModel::None => DisturbanceKind::None,
        DisturbanceModel::Uniform => DisturbanceKind::Uniform,
        DisturbanceModel::Adhesion => DisturbanceKind::Adhesion {
            correlation_s: d.adhesion_correlation_s,
        },
        DisturbanceModel::Replay => DisturbanceKind::Replay {
            file: resolve(source, d.replay_file.as_deref().unwrap_or_default()),
        },
    };
    DisturbanceSettings {
        kind,
        rho: d.rho,
        disturb_leader: d.disturb_leader,
    }
}

impl From<&FaultsConfig> for FaultSettings {
    fn from(f: &FaultsConfig) -> Self {
        faults(f)
    }
}

fn faults(f: &FaultsConfig) -> FaultSettings {
    FaultSettings {
        solver_failure_steps: f.solver_failure_steps.clone(),
        solver_failure_rate: f.solver_failure_rate,
        message_loss_rate: f.message_loss_rate,
        message_delay_steps: f.message_delay_steps,
        blackouts_s: f
            .blackout_start_s
            .iter()
            .copied()
            .zip(f.blackout_duration_s.iter().copied())
            .collect(),
        safe_mode_after_s: f.safe_mode_after_s,
        adhesion_drop: f
            .adhesion_drop_start_s
            .map(|s| (s, f.adhesion_drop_duration_s, f.adhesion_drop_factor)),
    }
}
