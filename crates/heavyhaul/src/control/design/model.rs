//! The controllers' prediction model (eqs. 5–10). The continuous error dynamics of follower i are
//! ẋ = A^c x + B^c u + d^c with x = [Δs, Δv], A^c = [[0, 1], [0, h]], B^c = [0, −1] and the known
//! term d^c = [−(i−1)·t_d·a_1, a_1 + r(v_1)/M − p_i] (a_1 the leader's acceleration, p_i the
//! follower's gradient acceleration, r(v_1)/M the running resistance at the leader's speed, h the
//! slope of the resistance linearised at v_r as in eq. 6). Expanding the follower's resistance
//! around the leader's speed, which it knows through communication, rather than around the fixed
//! v_r leaves only an O(Δv·(v_1 − v_r)) residual: with the tangent at v_r the residual grows as
//! (v − v_r)² and at low speed it alone would exceed the snow disturbance bound. Discretised over δ as
//! x⁺ = Φ x + Γ (B^c u + d^c): forward Euler (Φ = I + δA^c, Γ = δI — the paper's model 9, where
//! D_2 = δ(u_1 + p_1 − p_i)), or the exact zero-order hold, which also carries the δ²/2 term of the
//! spacing channel that the continuous plant has.

use crate::scenario::Discretisation;
use crate::solver::algebra::{mat_vec, Mat2, Vec2};
use crate::train::Davis;

#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct PredictionModel {
    pub delta_s: f64,
    /// h of eq. (6), 1/s (negative).
    pub h: f64,
    /// l of eq. (6), m/s².
    pub l: f64,
    pub a: Mat2,
    pub b: Vec2,
    /// Γ: maps a constant continuous-time term over one step into the discrete one.
    pub gamma: Mat2,
    pub discretisation: Discretisation,
    pub davis: Davis,
}

impl PredictionModel {
    pub fn new(davis: &Davis, v_r_mps: f64, delta_s: f64, discretisation: Discretisation) -> Self {
        let (h, l) = davis.linearised(v_r_mps);
        let d = delta_s;
        let (phi, gamma) = match discretisation {
            Discretisation::Euler => ([[1.0, d], [0.0, 1.0 + d * h]], [[d, 0.0], [0.0, d]]),
            Discretisation::Zoh => {
                let e = (h * d).exp();
                // (e^{hδ} − 1)/h and (e^{hδ} − 1 − hδ)/h², by series when h·δ is tiny.
                let (g22, g12) = if (h * d).abs() < 1e-6 {
                    (d + h * d * d / 2.0, d * d / 2.0 + h * d * d * d / 6.0)
                } else {
                    ((e - 1.0) / h, (e - 1.0 - h * d) / (h * h))
                };
                ([[1.0, g22], [0.0, e]], [[d, g12], [0.0, g22]])
            }
        };
        PredictionModel {
            delta_s,
            h,
            l,
            a: phi,
            b: [-gamma[0][1], -gamma[1][1]],
            gamma,
            discretisation,
            davis: *davis,
        }
    }

    /// The continuous known term d^c for follower `i` (1-based; i ≥ 2).
    pub fn continuous_affine(
        &self,
        i: usize,
        time_headway_s: f64,
        a_leader: f64,
        v_leader: f64,
        p_follower: f64,
    ) -> Vec2 {
        [
            -((i - 1) as f64) * time_headway_s * a_leader,
            a_leader + self.davis.deceleration(v_leader.max(0.0)) - p_follower,
        ]
    }

    /// The speed channel's extra known term when the error is taken against a planned offset
    /// E (x_2 = Δv − Ė): h·Ė − Ë, m/s².
    pub fn offset_affine(&self, offset: &crate::control::leader::gap_plan::OffsetTerms) -> f64 {
        self.h * offset.rate_mps - offset.accel_mps2
    }

    /// D = Γ d^c.
    pub fn discrete_affine(&self, dc: Vec2) -> Vec2 {
        mat_vec(&self.gamma, dc)
    }

    /// x⁺ = A x + B u + D.
    pub fn step(&self, x: Vec2, u: f64, d: Vec2) -> Vec2 {
        let ax = mat_vec(&self.a, x);
        [ax[0] + self.b[0] * u + d[0], ax[1] + self.b[1] * u + d[1]]
    }

    /// The disturbance W of an acceleration w on the follower: Γ·[0, −w].
    pub fn disturbance(&self, w: f64) -> Vec2 {
        mat_vec(&self.gamma, [0.0, -w])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::algebra::add_scaled;

    #[test]
    fn euler_is_the_papers_model() {
        let m = PredictionModel::new(&Davis::default(), 68.0 / 3.6, 0.5, Discretisation::Euler);
        assert_eq!(m.a, [[1.0, 0.5], [0.0, 1.0 + 0.5 * m.h]]);
        assert_eq!(m.b, [0.0, -0.5]);
        // D_2 = δ(u_1 + p_1 − p_i) when the leader's acceleration is u_1 − r(v_1)/M + p_1.
        let (u1, p1, pi, v1) = (0.01, -0.02, 0.015, 18.9);
        let a1 = u1 - Davis::default().deceleration(v1) + p1;
        let d = m.discrete_affine(m.continuous_affine(3, 1.0, a1, v1, pi));
        assert!((d[1] - 0.5 * (u1 + p1 - pi)).abs() < 1e-15);
        assert!((d[0] + 0.5 * 2.0 * a1).abs() < 1e-15);
    }

    /// The exact discretisation matches integrating the continuous error dynamics finely.
    #[test]
    fn zoh_matches_fine_integration() {
        let m = PredictionModel::new(&Davis::default(), 68.0 / 3.6, 0.5, Discretisation::Zoh);
        let (x0, u, dc) = ([3.0, -0.4], 0.03, [-0.02, 0.011]);
        let mut x = x0;
        let n = 100_000;
        let dt = 0.5 / n as f64;
        for _ in 0..n {
            // midpoint rule on ẋ = A^c x + B^c u + d^c
            let f = |x: Vec2| [x[1] + dc[0], m.h * x[1] - u + dc[1]];
            let k1 = f(x);
            let k2 = f(add_scaled(x, 0.5 * dt, k1));
            x = add_scaled(x, dt, k2);
        }
        let y = m.step(x0, u, m.discrete_affine(dc));
        assert!(
            (x[0] - y[0]).abs() < 1e-9 && (x[1] - y[1]).abs() < 1e-12,
            "{x:?} {y:?}"
        );
    }
}
