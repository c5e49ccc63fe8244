//! The design disturbance bound η of eq. (18): the worst acceleration mismatch
//! |sat(u; U(μ')) − sat(u; U(μ0))| over the actual adhesion μ' ∈ [k·μ0, μ0], the commanded input
//! u ∈ U(μ0, v) and the admissible speeds, computed from the limits rather than typed in.

use super::{InputLimits, Locomotive};
use serde::{Deserialize, Serialize};

/// Which speeds η is maximised over.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum EtaSpeedRange {
    /// [0, v_lim]: reproduces the paper's values (adhesion binds at low speed).
    Full {
        /// Line speed limit v_lim, the top of the range, m/s.
        v_lim_mps: f64,
    },
    /// Only the operating band [lo, hi]: far smaller η when adhesion never binds there.
    Band {
        /// Lowest speed of the band, m/s.
        lo_mps: f64,
        /// Highest speed of the band, m/s.
        hi_mps: f64,
    },
}

impl EtaSpeedRange {
    /// The speed interval (lo, hi) that η is maximised over, m/s: (0, v_lim) or the band.
    pub fn bounds(&self) -> (f64, f64) {
        match *self {
            EtaSpeedRange::Full { v_lim_mps } => (0.0, v_lim_mps),
            EtaSpeedRange::Band { lo_mps, hi_mps } => (lo_mps, hi_mps),
        }
    }

    /// The range in words and km/h, as `heavyhaul adhesion` and `heavyhaul check` print it.
    pub fn describe(&self) -> String {
        let (a, b) = self.bounds();
        match self {
            EtaSpeedRange::Full { .. } => format!("full speed range [0, {:.1}] km/h", b * 3.6),
            EtaSpeedRange::Band { .. } => {
                format!("operating band [{:.1}, {:.1}] km/h", a * 3.6, b * 3.6)
            }
        }
    }
}

/// Inputs of the η computation.
#[derive(Debug, Clone, Copy)]
pub struct EtaProblem<'a> {
    pub loco: &'a Locomotive,
    pub mass_kg: f64,
    pub mu0: f64,
    /// μ' ranges over [mu_min_factor·μ0, μ0].
    pub mu_min_factor: f64,
    pub global_bound: f64,
    pub speeds: EtaSpeedRange,
}

/// Speed grid resolution, m/s (0.01 km/h).
const SPEED_STEP_MPS: f64 = 0.01 / 3.6;
/// μ' grid points.
const MU_POINTS: usize = 21;

/// η (eq. 18), m/s². For fixed v and μ' the mismatch as a function of u is zero inside U(μ') and
/// monotone outside it, so its maximum over u ∈ U(μ0) sits at an end of U(μ0): the grid runs over
/// v and μ', and u takes both ends. (A brute-force grid over u cross-checks this in the tests.)
pub fn eta(p: &EtaProblem) -> f64 {
    let (lo, hi) = p.speeds.bounds();
    let n = ((hi - lo) / SPEED_STEP_MPS).ceil().max(1.0) as usize;
    let mut worst: f64 = 0.0;
    for k in 0..=n {
        let v = (lo + (hi - lo) * k as f64 / n as f64).min(hi);
        let nominal = InputLimits::new(p.loco, p.mu0, v, p.mass_kg, p.global_bound);
        for j in 0..MU_POINTS {
            let f = p.mu_min_factor + (1.0 - p.mu_min_factor) * j as f64 / (MU_POINTS - 1) as f64;
            let actual = InputLimits::new(p.loco, f * p.mu0, v, p.mass_kg, p.global_bound);
            for u in [nominal.u_min, nominal.u_max] {
                worst = worst.max((actual.saturate(u) - nominal.saturate(u)).abs());
            }
        }
    }
    worst
}

/// The adhesion-induced disturbance w_μ = u_act − u_0 of a commanded input (eqs. 15–17): the
/// brute-force reference the bound η is tested against.
#[cfg(test)]
pub fn adhesion_disturbance(
    loco: &Locomotive,
    u_commanded: f64,
    v_mps: f64,
    mass_kg: f64,
    mu_actual: f64,
    mu0: f64,
    global_bound: f64,
) -> f64 {
    let act = InputLimits::new(loco, mu_actual, v_mps, mass_kg, global_bound).saturate(u_commanded);
    let nom = InputLimits::new(loco, mu0, v_mps, mass_kg, global_bound).saturate(u_commanded);
    act - nom
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::adhesion::RailCondition;
    use crate::units::kmh_to_mps;

    fn problem(loco: &Locomotive, cond: RailCondition, speeds: EtaSpeedRange) -> EtaProblem<'_> {
        EtaProblem {
            loco,
            mass_kg: 5584.0e3,
            mu0: cond.default_curve().peak().1,
            mu_min_factor: 0.8,
            global_bound: 0.1,
            speeds,
        }
    }

    #[test]
    fn eta_matches_the_paper_within_1_percent() {
        let loco = Locomotive::ss4b(184.0e3);
        let full = EtaSpeedRange::Full {
            v_lim_mps: kmh_to_mps(80.0),
        };
        for (cond, paper) in RailCondition::ALL.into_iter().zip([0.0188, 0.0105, 0.0062]) {
            let e = eta(&problem(&loco, cond, full));
            assert!((e / paper - 1.0).abs() < 0.01, "{cond}: η = {e} vs {paper}");
        }
    }

    #[test]
    fn eta_against_brute_force_over_inputs() {
        let loco = Locomotive::ss4b(184.0e3);
        let full = EtaSpeedRange::Full {
            v_lim_mps: kmh_to_mps(80.0),
        };
        for cond in RailCondition::ALL {
            let p = problem(&loco, cond, full);
            let mut brute: f64 = 0.0;
            for kv in 0..=160 {
                let v = kmh_to_mps(kv as f64 * 0.5);
                let nom = InputLimits::new(&loco, p.mu0, v, p.mass_kg, 0.1);
                for ku in 0..=400 {
                    let u = nom.u_min + (nom.u_max - nom.u_min) * ku as f64 / 400.0;
                    for km in 0..=10 {
                        let mu = p.mu0 * (0.8 + 0.02 * km as f64);
                        let w = adhesion_disturbance(&loco, u, v, p.mass_kg, mu, p.mu0, 0.1);
                        brute = brute.max(w.abs());
                    }
                }
            }
            let e = eta(&p);
            assert!(
                e >= brute - 1e-12,
                "{cond}: grid {e} below brute force {brute}"
            );
            assert!((e - brute).abs() < 1e-3 * e, "{cond}: {e} vs {brute}");
        }
    }

    #[test]
    fn operating_band_gives_a_smaller_eta_and_dry_rail_never_binds_there() {
        let loco = Locomotive::ss4b(184.0e3);
        let band = EtaSpeedRange::Band {
            lo_mps: kmh_to_mps(60.0),
            hi_mps: kmh_to_mps(80.0),
        };
        let full = EtaSpeedRange::Full {
            v_lim_mps: kmh_to_mps(80.0),
        };
        for cond in RailCondition::ALL {
            assert!(eta(&problem(&loco, cond, band)) <= eta(&problem(&loco, cond, full)));
        }
        assert_eq!(eta(&problem(&loco, RailCondition::Dry, band)), 0.0);
    }

    #[test]
    fn disturbance_is_zero_inside_both_limits_and_negative_when_traction_is_cut() {
        let loco = Locomotive::ss4b(184.0e3);
        let mu0 = RailCondition::Snow.default_curve().peak().1;
        let v = kmh_to_mps(68.0);
        assert_eq!(
            adhesion_disturbance(&loco, 0.01, v, 5584e3, 0.8 * mu0, mu0, 0.1),
            0.0
        );
        let w = adhesion_disturbance(&loco, 0.1, v, 5584e3, 0.8 * mu0, mu0, 0.1);
        assert!(w < 0.0 && (w + 0.2 * mu0 * 184e3 * 9.81 / 5584e3).abs() < 1e-12);
    }
}
