//! Davis running resistance (eq. 2) in N/kN of train weight (docs/method.md §3.2: the paper's Table 2
//! coefficients are N/kN with v in m/s; read literally as N they would be ~1e6 too small).

use crate::units::{specific_to_force, G};
use serde::Serialize;

/// Davis running-resistance coefficients, r(v) = (c0 + c1·v + c2·v²)·M·g/1000 with v in m/s
/// (eq. 2), in N/kN of train weight.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Davis {
    /// N/kN.
    pub c0: f64,
    /// N/kN per m/s.
    pub c1: f64,
    /// N/kN per (m/s)².
    pub c2: f64,
}

impl Default for Davis {
    /// The `[resistance]` defaults (Table 2).
    fn default() -> Self {
        crate::scenario::ResistanceConfig::default().davis()
    }
}

impl Davis {
    /// Specific resistance, N/kN.
    pub fn specific(&self, v_mps: f64) -> f64 {
        self.c0 + self.c1 * v_mps + self.c2 * v_mps * v_mps
    }

    /// Resistance force in N on a train of `mass_kg`.
    pub fn force_n(&self, v_mps: f64, mass_kg: f64) -> f64 {
        specific_to_force(self.specific(v_mps), mass_kg)
    }

    /// Resistance deceleration r/M, m/s² (mass-independent).
    pub fn deceleration(&self, v_mps: f64) -> f64 {
        self.specific(v_mps) * G / 1000.0
    }

    /// Linearisation (eq. 5–6) around v_r: r/M ≈ −(l + h·v), returns (h, l) in 1/s and m/s²:
    /// h = −(c1 + 2 c2 v_r)·g/1000, l = −(c0 − c2 v_r²)·g/1000.
    pub fn linearised(&self, v_r_mps: f64) -> (f64, f64) {
        let h = -(self.c1 + 2.0 * self.c2 * v_r_mps) * G / 1000.0;
        let l = -(self.c0 - self.c2 * v_r_mps * v_r_mps) * G / 1000.0;
        (h, l)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn h_at_68_kmh_matches_spec() {
        let (h, l) = Davis::default().linearised(68.0 / 3.6);
        assert!((h - (-7.67e-4)).abs() < 1e-5, "{h}");
        // The linearisation is exact at v_r and tangent there.
        let d = Davis::default();
        let v = 68.0 / 3.6;
        assert!((-(l + h * v) - d.deceleration(v)).abs() < 1e-12);
        let e = 1e-4;
        let slope = (d.deceleration(v + e) - d.deceleration(v - e)) / (2.0 * e);
        assert!((slope + h).abs() < 1e-9);
    }
}
