//! Writing a [`Scenario`](super::Scenario) back as its file form. Each value keeps the spelling
//! of the configuration the scenario was built from when that spelling still gives the SI value
//! (so an unchanged scenario writes back exactly); a value changed in SI (e.g.
//! `scenario.platoon.trains = 6`) is converted back to file units (rounded to the nearest double,
//! so a km/h value set in m/s may read back one ulp away).

use super::config::ScenarioConfig;
use crate::units::{kmh_to_mps, kpa_to_pa, mps_to_kmh, pa_to_kpa, tonnes_to_kg};

/// The configuration a Scenario was built from. Not part of its value: two scenarios with the
/// same SI values are equal however their files spelled them.
#[derive(Debug, Clone)]
pub(super) struct Spelling(pub ScenarioConfig);

impl PartialEq for Spelling {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

impl std::ops::Deref for Spelling {
    type Target = ScenarioConfig;
    fn deref(&self) -> &ScenarioConfig {
        &self.0
    }
}

/// `hint` when it converts to `si`, else `si` converted back.
pub(super) fn keep(hint: f64, si: f64, to_si: fn(f64) -> f64, from_si: fn(f64) -> f64) -> f64 {
    if to_si(hint) == si {
        hint
    } else {
        from_si(si)
    }
}

pub(super) fn kmh(hint: f64, si_mps: f64) -> f64 {
    keep(hint, si_mps, kmh_to_mps, mps_to_kmh)
}

pub(super) fn tonnes(hint: f64, si_kg: f64) -> f64 {
    keep(hint, si_kg, tonnes_to_kg, |kg| kg / 1000.0)
}

pub(super) fn kpa(hint: f64, si_pa: f64) -> f64 {
    keep(hint, si_pa, kpa_to_pa, pa_to_kpa)
}
