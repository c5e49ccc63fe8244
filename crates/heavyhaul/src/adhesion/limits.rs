//! Adhesion- and speed-dependent input limits (eqs. 20–22) and the saturation of a commanded input
//! by the actual adhesion (eqs. 14–15).

use super::Characteristic;
use crate::units::G;
use serde::Serialize;

/// The locomotive's capability: characteristics and adhesive mass.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Locomotive {
    /// Traction characteristic F_t,char(v).
    pub traction: Characteristic,
    /// Electric-braking characteristic F_b,char(v), as a non-negative force magnitude.
    pub braking: Characteristic,
    /// M_μ, kg.
    pub adhesive_mass_kg: f64,
}

impl Locomotive {
    /// The SS4B with the SS4-family default characteristics (docs/method.md §4.1) and the given
    /// adhesive mass M_μ, kg (184 t for the paper's locomotive).
    pub fn ss4b(adhesive_mass_kg: f64) -> Self {
        Locomotive {
            traction: Characteristic::ss4b_traction(),
            braking: Characteristic::ss4b_braking(),
            adhesive_mass_kg,
        }
    }

    /// Maximum adhesion force F_μ,max = μ·M_μ·g (eq. 12), N.
    pub fn adhesion_force_n(&self, mu: f64) -> f64 {
        mu * self.adhesive_mass_kg * G
    }

    /// Maximum traction force F_t,max(μ, v) = min(F_t,char(v), μ M_μ g) (eq. 20), N.
    pub fn max_traction_n(&self, mu: f64, v_mps: f64) -> f64 {
        self.traction.force_at(v_mps).min(self.adhesion_force_n(mu))
    }

    /// Maximum braking-force magnitude F_b,max(μ, v) (eq. 21), N.
    pub fn max_braking_n(&self, mu: f64, v_mps: f64) -> f64 {
        self.braking.force_at(v_mps).min(self.adhesion_force_n(mu))
    }
}

/// Input limits per unit train mass, eq. (22), intersected with the global bound.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct InputLimits {
    /// U_min < 0, m/s².
    pub u_min: f64,
    /// U_max > 0, m/s².
    pub u_max: f64,
}

impl InputLimits {
    /// U(μ, v) for a train of `mass_kg`, with |u| ≤ `global_bound` (Table 2: 0.1 m/s²).
    pub fn new(loco: &Locomotive, mu: f64, v_mps: f64, mass_kg: f64, global_bound: f64) -> Self {
        InputLimits {
            u_min: (-loco.max_braking_n(mu, v_mps) / mass_kg).max(-global_bound),
            u_max: (loco.max_traction_n(mu, v_mps) / mass_kg).min(global_bound),
        }
    }

    /// sat(u; U_min, U_max) (eq. 14).
    pub fn saturate(&self, u: f64) -> f64 {
        u.max(self.u_min).min(self.u_max)
    }

    /// Shrinks both sides by `margin` (the Pontryagin difference of eq. 33). May be empty.
    pub fn tightened(&self, margin: f64) -> Self {
        InputLimits {
            u_min: self.u_min + margin,
            u_max: self.u_max - margin,
        }
    }

    /// Whether no input is admissible (U_min > U_max), as after a tightening by too large a margin.
    pub fn is_empty(&self) -> bool {
        self.u_min > self.u_max
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::adhesion::RailCondition;
    use crate::units::kmh_to_mps;

    #[test]
    fn adhesion_forces_match_the_paper_within_1_percent() {
        let loco = Locomotive::ss4b(184.0e3);
        let paper = [524.73, 293.92, 173.11];
        for (cond, expect) in RailCondition::ALL.into_iter().zip(paper) {
            let (_, mu0) = cond.default_curve().peak();
            let f = loco.adhesion_force_n(mu0) / 1e3;
            assert!((f / expect - 1.0).abs() < 0.01, "{cond}: {f} vs {expect}");
        }
    }

    #[test]
    fn limits_follow_the_smaller_of_adhesion_and_characteristic() {
        let loco = Locomotive::ss4b(184.0e3);
        let m = 5584.0e3;
        let v = kmh_to_mps(68.0);
        // Dry: characteristic binds (338.8 kN < 525 kN).
        let (_, mu) = RailCondition::Dry.default_curve().peak();
        let l = InputLimits::new(&loco, mu, v, m, 0.1);
        assert!((l.u_max - 6.4e6 / v / m).abs() < 1e-12);
        assert!((l.u_min + 5.57e6 / v / m).abs() < 1e-12);
        // Snow: adhesion binds both ways.
        let (_, mu) = RailCondition::Snow.default_curve().peak();
        let l = InputLimits::new(&loco, mu, v, m, 0.1);
        let fa = mu * 184.0e3 * G;
        assert!((l.u_max - fa / m).abs() < 1e-12 && (l.u_min + fa / m).abs() < 1e-12);
        // Global bound binds for a light train.
        let l = InputLimits::new(&loco, 0.3, 1.0, 1.0e6, 0.1);
        assert_eq!((l.u_min, l.u_max), (-0.1, 0.1));
        assert_eq!(l.saturate(0.5), 0.1);
        assert_eq!(l.saturate(-0.5), -0.1);
        assert_eq!(l.saturate(0.03), 0.03);
    }
}
