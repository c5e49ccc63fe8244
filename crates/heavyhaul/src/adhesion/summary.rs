//! The per-condition adhesion figures that `heavyhaul adhesion` prints: peak creep speed, μ0,
//! adhesion force limit, U_max/U_min at the cruise speed and the design bound η.

use super::{
    disturbance_bound::EtaProblem, eta, AdhesionCurve, EtaSpeedRange, InputLimits, Locomotive,
    RailCondition,
};
use crate::units::n_to_kn;
use serde::Serialize;

/// One rail condition's adhesion figures (Table 3, Fig. 4 and eq. 18), as `heavyhaul adhesion`
/// and `heavyhaul check` print them.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct ConditionSummary {
    /// The condition's name (`dry`, `wet`, `snow`).
    pub name: &'static str,
    /// Creep speed at the adhesion peak, m/s.
    pub creep_speed_at_peak: f64,
    /// Peak adhesion coefficient μ0 of the curve, dimensionless.
    pub mu0: f64,
    /// Adhesion force limit F_μ,max = μ0·M_μ·g (eq. 12), kN.
    pub adhesion_force_kn: f64,
    /// Traction limit U_max(μ0, v) at the cruise speed, global input bound included, m/s².
    pub u_max_mps2: f64,
    /// Braking limit U_min(μ0, v) < 0 at the cruise speed, global input bound included, m/s².
    pub u_min_mps2: f64,
    /// Design disturbance bound η (eq. 18) over the configured speed range, m/s².
    pub eta_mps2: f64,
}

/// What the summary is computed from.
pub struct SummaryInputs<'a> {
    /// The locomotive: characteristics and adhesive mass.
    pub loco: &'a Locomotive,
    /// Train mass M, kg.
    pub mass_kg: f64,
    /// Adhesion curves in the order of [`RailCondition::ALL`] (dry, wet, snow).
    pub curves: [AdhesionCurve; 3],
    /// Lower end of the actual adhesion as a fraction of μ0: μ' ∈ [factor·μ0, μ0] (0.8 by default).
    pub actual_min_factor: f64,
    /// Speeds over which η is maximised.
    pub eta_speed_range: EtaSpeedRange,
    /// Speed at which the input limits are evaluated (the leader's cruise speed), m/s.
    pub cruise_speed_mps: f64,
    /// Global input bound |u| ≤ bound (Table 2: 0.1 m/s²), m/s².
    pub global_bound: f64,
}

/// The summary of every rail condition, in the order of [`RailCondition::ALL`].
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

/// The summary for a loaded scenario (its locomotive, mass, curves, η range and cruise speed).
pub fn for_scenario(s: &crate::scenario::Scenario) -> Vec<ConditionSummary> {
    summarise(&SummaryInputs {
        loco: &s.locomotive,
        mass_kg: s.train.mass_kg(),
        curves: s.adhesion.curves,
        actual_min_factor: s.adhesion.actual_min_factor,
        eta_speed_range: s.adhesion.eta_speed_range,
        cruise_speed_mps: s.leader.cruise_speed_mps,
        global_bound: s.control.input_bound_mps2,
    })
}

/// The summary of the default configuration (the paper's train) on a line whose limit is the
/// default line limit, for when no scenario is given.
pub fn for_default_configuration() -> Vec<ConditionSummary> {
    use crate::units::{kmh_to_mps, tonnes_to_kg};
    let c = crate::scenario::ScenarioConfig::default();
    let loco = Locomotive {
        traction: c.traction.characteristic(),
        braking: c.braking.characteristic(),
        adhesive_mass_kg: tonnes_to_kg(c.consist.adhesive_mass_t()),
    };
    let v_lim_mps = kmh_to_mps(crate::track::DEFAULT_SPEED_LIMIT_KMH);
    let eta_speed_range = match c.adhesion.eta_speed_range {
        crate::scenario::EtaRange::Full => EtaSpeedRange::Full { v_lim_mps },
        crate::scenario::EtaRange::Band => EtaSpeedRange::Band {
            lo_mps: kmh_to_mps(c.adhesion.operating_band_kmh[0]),
            hi_mps: kmh_to_mps(c.adhesion.operating_band_kmh[1]),
        },
    };
    summarise(&SummaryInputs {
        loco: &loco,
        mass_kg: c.consist.consist().total_mass_kg(),
        curves: c.adhesion.curves(),
        actual_min_factor: c.adhesion.actual_min_factor,
        eta_speed_range,
        cruise_speed_mps: kmh_to_mps(c.leader.cruise_speed_kmh),
        global_bound: c.control.input_bound_mps2,
    })
}
