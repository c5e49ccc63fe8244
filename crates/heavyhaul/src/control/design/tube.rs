//! The finite-horizon error tube (Theorem 1, eq. 32) and the input tightening (eq. 33).
//!
//! With the ancillary law ũ = K_tube·x̃, K_tube = [0, k_tube], the speed error obeys
//! ṽ⁺ = α·ṽ − Γ22·w with α = Φ22 − k_tube·Γ22 (= 1 + (h − k_tube)δ for Euler), so
//! |ṽ| ≤ Γ22·η/(1 − α) (= η/(k_tube − h)) at every step when it starts inside, and the spacing error,
//! which accumulates s̃⁺ = s̃ + (Φ12 − k_tube·Γ12)·ṽ − Γ12·w, stays within n_p times the per-step
//! bound over a window of n_p steps started from s̃ = 0 (= η·δ·n_p/(k_tube − h) for Euler).

use crate::control::design::model::PredictionModel;
use crate::error::Error;
use serde::Serialize;

/// The error tube of the Tube-MPC follower for one η (Theorem 1, eq. 32) and the input margin
/// it costs (eq. 33); zero, but for the horizon, for controllers without one ([`Tube::none`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Tube {
    /// Disturbance bound η the tube holds, m/s².
    pub eta_mps2: f64,
    /// Ancillary gain k_tube on the speed error, K_tube = [0, k_tube], 1/s.
    pub k_tube: f64,
    /// Speed-error pole α.
    pub alpha: f64,
    /// Bound on |ṽ|, m/s.
    pub speed_bound_mps: f64,
    /// Bound on |s̃| over n_p steps from s̃ = 0, m.
    pub spacing_bound_m: f64,
    /// Input margin k_tube·speed bound of eq. (33), m/s².
    pub input_margin_mps2: f64,
    /// Prediction horizon n_p, steps: the window the spacing bound holds over.
    pub horizon_steps: usize,
}

impl Tube {
    /// Builds the tube, refusing a gain that breaks Theorem 1 (0 ≤ α < 1).
    pub fn new(
        model: &PredictionModel,
        k_tube: f64,
        eta: f64,
        horizon_steps: usize,
    ) -> Result<Self, Error> {
        let (phi22, g22, phi12, g12) = (
            model.a[1][1],
            model.gamma[1][1],
            model.a[0][1],
            model.gamma[0][1],
        );
        let alpha = phi22 - k_tube * g22;
        if !(0.0..1.0).contains(&alpha) {
            let lo = model.h;
            let hi = 1.0 / model.delta_s + model.h;
            return Err(Error::Inconsistent(format!(
                "control.k_tube = {k_tube} breaks Theorem 1: the speed-error pole 1 + (h − k_tube)·δ = {alpha:.4} must lie in [0, 1); \
                 with δ = {} s and h = {:.3e} 1/s choose k_tube in ({lo:.4e}, {hi:.4}]",
                model.delta_s, model.h
            )));
        }
        let speed_bound = g22 * eta / (1.0 - alpha);
        let per_step = (phi12 - k_tube * g12).abs() * speed_bound + g12.abs() * eta;
        Ok(Tube {
            eta_mps2: eta,
            k_tube,
            alpha,
            speed_bound_mps: speed_bound,
            spacing_bound_m: per_step * horizon_steps as f64,
            input_margin_mps2: k_tube.abs() * speed_bound,
            horizon_steps,
        })
    }

    /// The zero tube (standard MPC: no tightening).
    pub fn none(horizon_steps: usize) -> Self {
        Tube {
            eta_mps2: 0.0,
            k_tube: 0.0,
            alpha: 0.0,
            speed_bound_mps: 0.0,
            spacing_bound_m: 0.0,
            input_margin_mps2: 0.0,
            horizon_steps,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Discretisation;
    use crate::train::Davis;

    fn model(d: Discretisation) -> PredictionModel {
        PredictionModel::new(&Davis::default(), 68.0 / 3.6, 0.5, d)
    }

    #[test]
    fn euler_tube_is_eq_32() {
        let m = model(Discretisation::Euler);
        let t = Tube::new(&m, 1.0, 0.0188, 40).unwrap();
        let k_minus_h = 1.0 - m.h;
        assert!((t.speed_bound_mps - 0.0188 / k_minus_h).abs() < 1e-15);
        assert!((t.spacing_bound_m - 0.0188 * 0.5 * 40.0 / k_minus_h).abs() < 1e-12);
        assert!((t.input_margin_mps2 - 0.0188 / k_minus_h).abs() < 1e-15);
    }

    #[test]
    fn zoh_tube_is_close_to_eq_32() {
        let t = Tube::new(&model(Discretisation::Zoh), 1.0, 0.0188, 40).unwrap();
        assert!((t.speed_bound_mps / 0.0188 - 1.0).abs() < 1e-3);
        assert!((t.spacing_bound_m / (0.0188 * 20.0) - 1.0).abs() < 1e-3);
    }

    #[test]
    fn theorem_1_gains_are_checked() {
        let m = model(Discretisation::Euler);
        assert!(Tube::new(&m, 1.99, 0.01, 40).is_ok()); // α ≈ 0.004
                                                        // k_tube = 0 is allowed (h < 0 keeps α below 1), only with a huge tube.
        assert!(Tube::new(&m, 0.0, 0.01, 40).unwrap().speed_bound_mps > 10.0);
        for bad in [-0.002, -1.0, 2.5, 10.0] {
            let e = Tube::new(&m, bad, 0.01, 40).unwrap_err().to_string();
            assert!(e.contains("Theorem 1") && e.contains("k_tube"), "{e}");
        }
    }

    /// Worst case: a constant disturbance at the bound drives |ṽ| to the bound, never past it.
    #[test]
    fn bound_is_tight_and_holds_for_worst_case() {
        let m = model(Discretisation::Euler);
        let t = Tube::new(&m, 1.0, 0.01, 40).unwrap();
        let (mut v, mut s) = (0.0f64, 0.0f64);
        for _ in 0..40 {
            let dv = m.a[1][1] * v - m.gamma[1][1] * t.k_tube * v - m.gamma[1][1] * 0.01;
            s += m.a[0][1] * v;
            v = dv;
            assert!(v.abs() <= t.speed_bound_mps + 1e-15);
        }
        assert!(s.abs() <= t.spacing_bound_m);
        assert!(v.abs() > 0.99 * t.speed_bound_mps);
    }
}
