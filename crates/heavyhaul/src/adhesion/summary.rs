//! The per-condition adhesion figures that `heavyhaul adhesion` prints: peak creep speed, μ0,
//! adhesion force limit, U_max/U_min at the cruise speed and the design bound η.

use super::{
    disturbance_bound::EtaProblem, eta, AdhesionCurve, EtaSpeedRange, InputLimits, Locomotive,
    RailCondition,
};
use crate::units::n_to_kn;
use serde::Serialize;

#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct ConditionSummary {
    pub name: &'static str,
    /// Creep speed at the adhesion peak, m/s.
    pub creep_speed_at_peak: f64,
    pub mu0: f64,
    pub adhesion_force_kn: f64,
    pub u_max_mps2: f64,
    pub u_min_mps2: f64,
    pub eta_mps2: f64,
}

/// What the summary is computed from.
pub struct SummaryInputs<'a> {
    pub loco: &'a Locomotive,
    pub mass_kg: f64,
    pub curves: [AdhesionCurve; 3],
    pub actual_min_factor: f64,
    pub eta_speed_range: EtaSpeedRange,
    pub cruise_speed_mps: f64,
    pub global_bound: f64,
}

pub fn summarise(inp: &SummaryInputs) -> Vec<ConditionSummary> {
    RailCondition::ALL
        .into_iter()
        .map(|cond| {
            let curve = inp.curves[cond as usize];
            let (vs, mu0) = curve.peak();
            let lim = InputLimits::new(
                inp.loco,
                mu0,
                inp.cruise_speed_mps,
                inp.mass_kg,
                inp.global_bound,
            );
            ConditionSummary {
                name: cond.name(),
                creep_speed_at_peak: vs,
                mu0,
                adhesion_force_kn: n_to_kn(inp.loco.adhesion_force_n(mu0)),
                u_max_mps2: lim.u_max,
                u_min_mps2: lim.u_min,
                eta_mps2: eta(&EtaProblem {
                    loco: inp.loco,
                    mass_kg: inp.mass_kg,
                    mu0,
                    mu_min_factor: inp.actual_min_factor,
                    global_bound: inp.global_bound,
                    speeds: inp.eta_speed_range,
                }),
            }
        })
        .collect()
}
