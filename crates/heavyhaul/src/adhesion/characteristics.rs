//! Locomotive traction and braking characteristics (docs/method.md §4.1): a piecewise-linear table of
//! force against speed, held constant beyond its ends, capped by a constant-power hyperbola.

use crate::units::{kmh_to_mps, kn_to_n, kw_to_w};
use serde::Serialize;

/// A traction or electric-braking characteristic of the locomotive: the largest force it can
/// exert at a speed, before adhesion is taken into account (docs/method.md §4.1, Fig. 4).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Characteristic {
    /// Table speeds, m/s, strictly increasing.
    pub speed_mps: Vec<f64>,
    /// Table forces, N, non-negative.
    pub force_n: Vec<f64>,
    /// Constant-power limit P/v, W; `None` for no power limit.
    pub power_w: Option<f64>,
}

impl Characteristic {
    /// Builds from a table in km/h and kN and a power in kW.
    pub fn from_table(speed_kmh: &[f64], force_kn: &[f64], power_kw: Option<f64>) -> Self {
        Characteristic {
            speed_mps: speed_kmh.iter().map(|&v| kmh_to_mps(v)).collect(),
            force_n: force_kn.iter().map(|&f| kn_to_n(f)).collect(),
            power_w: power_kw.map(kw_to_w),
        }
    }

    /// SS4-family traction, the `[traction]` defaults: linear 627.8 kN at 0 to 447 kN at
    /// 51.5 km/h, and 6400 kW.
    pub fn ss4b_traction() -> Self {
        crate::scenario::TractionConfig::default().characteristic()
    }

    /// SS4-family electric braking, the `[braking]` defaults: 400 kN and 5570 kW above 10 km/h,
    /// faded linearly to zero at standstill below 10 km/h (electric braking vanishes as the
    /// motor speed goes to zero).
    pub fn ss4b_braking() -> Self {
        crate::scenario::BrakingConfig::default().characteristic()
    }

    /// Table validity: equal lengths, at least one point, increasing speeds, finite non-negative
    /// forces, positive power.
    pub fn check(&self) -> Result<(), String> {
        if self.speed_mps.is_empty() || self.speed_mps.len() != self.force_n.len() {
            return Err(format!(
                "speed_kmh and force_kn must be non-empty and of equal length ({} vs {})",
                self.speed_mps.len(),
                self.force_n.len()
            ));
        }
        if self.speed_mps.iter().any(|v| !v.is_finite() || *v < 0.0)
            || self.speed_mps.windows(2).any(|w| w[1] <= w[0])
        {
            return Err("speed_kmh must be non-negative and strictly increasing".into());
        }
        if self.force_n.iter().any(|f| !f.is_finite() || *f < 0.0) {
            return Err("force_kn must be finite and non-negative".into());
        }
        if let Some(p) = self.power_w {
            if !(p.is_finite() && p > 0.0) {
                return Err("power_kw must be positive".into());
            }
        }
        Ok(())
    }

    /// Maximum force at speed v, N.
    pub fn force_at(&self, v_mps: f64) -> f64 {
        let table = interpolate(&self.speed_mps, &self.force_n, v_mps);
        match self.power_w {
            Some(p) if v_mps > 0.0 => table.min(p / v_mps),
            _ => table,
        }
    }
}

/// Piecewise-linear interpolation, held constant outside the table.
fn interpolate(xs: &[f64], ys: &[f64], x: f64) -> f64 {
    if x <= xs[0] {
        return ys[0];
    }
    let k = xs.partition_point(|&xi| xi <= x);
    if k >= xs.len() {
        return ys[xs.len() - 1];
    }
    let (x0, x1, y0, y1) = (xs[k - 1], xs[k], ys[k - 1], ys[k]);
    y0 + (y1 - y0) * (x - x0) / (x1 - x0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ss4b_values() {
        let t = Characteristic::ss4b_traction();
        assert!((t.force_at(0.0) - 627.8e3).abs() < 1e-6);
        assert!((t.force_at(kmh_to_mps(51.5)) - 447.0e3).abs() < 1e-6);
        // Power-limited at 68 km/h: 6400 kW / 18.89 m/s = 338.8 kN.
        assert!((t.force_at(kmh_to_mps(68.0)) - 6.4e6 / kmh_to_mps(68.0)).abs() < 1e-6);
        // Table 7's dry maximum traction 330.44 kN sits at about 69.7 km/h.
        assert!((t.force_at(kmh_to_mps(69.73)) / 1e3 - 330.44).abs() < 0.1);
        let b = Characteristic::ss4b_braking();
        assert!((b.force_at(kmh_to_mps(30.0)) - 400.0e3).abs() < 1e-6);
        assert!((b.force_at(kmh_to_mps(5.0)) - 200.0e3).abs() < 1e-6);
        assert!((b.force_at(kmh_to_mps(69.04)) / 1e3 - 290.44).abs() < 0.1);
    }
}
