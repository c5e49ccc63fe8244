//! W_m: the part of the plant–model mismatch the tube must hold besides W_η, a box derived from
//! the design. What the measurement x̄(1|k) (the follower's `successor`) does not hold is
//! (1) the follower's resistance along its *actual* speed instead of the nominal's and (2) the
//! plant's quadrature of the gradient staircase.
//!
//! (1) The speed channel of the error e = x − x̄ gets ε(τ) = ψ(vᵢ(τ)) − ψ(v̄ᵢ(τ)),
//! ψ(v) = r(v)/M + h·v.
//!
//! Bound. ψ'(v) = 2c₂'(v − v_r) (c₂' = c₂·g/1000, the Davis curve per unit mass), so on the
//! admissible speeds [0, v_max] |ψ'| ≤ L = 2c₂'·max(v_r, v_max − v_r) and |ε(τ)| ≤ L·|ṽ(τ)|,
//! ṽ = vᵢ − v̄ᵢ up to sign. Within a step u, K·e(k) and w are held, so ṽ(τ) interpolates its end
//! values: ṽ(τ) = (e^{hτ} − θe^{hδ})·ṽ(0) + θ·ṽ(δ) − ∫ε, θ = (e^{hτ} − 1)/(e^{hδ} − 1) ∈ [0, 1],
//! and with both ends in Z, |ṽ(τ)| ≤ (1 + |h|δ)·z_v + 2δ·ε_max (z_v = h_Z(e₂)). A bound ε_max
//! that implies itself is ε_max = L·(1 + |h|δ)·z_v/(1 − 2Lδ): assumed on the step it gives
//! e(k+1) ∈ Z, which gives it back. The error then gets ∫₀^δ col₂(e^{A^c(δ−τ)})·ε(τ) dτ, whose
//! kernel is non-negative with integral Γ's second column, so W_m = [−Γ₁₂ε_max, Γ₁₂ε_max] ×
//! [−Γ₂₂ε_max, Γ₂₂ε_max]. z_v depends on Z, which depends on W_m: [`super::RpiDesign`] iterates
//! to a Z whose z_v is at most the one W_m was built for. On paper.toml ε_max is about 0.07 % of
//! η (snow): L ≈ 6·10⁻⁴ 1/s.
//!
//! (2) The plant's RK4 sub-steps (h = `[plant] substep_s`) sample the gradient staircase at their
//! stage points (weights 1/6, 4/6, 1/6) where the measurement integrates it exactly. For one
//! step of size J at t_j within a sub-step the speed increment is off by J·|Σ_{stages after t_j}
//! b − (h − t_j)/h|·h ≤ J·h/3, the position increment (h·v + h²/6·(a₁ + a₂ + a₃)) by at most
//! 5h²J/24, and a speed error carries into the spacing by at most δ. Over a step the steps J sum
//! to at most V, the largest total variation of the gradient acceleration within one step's travel
//! at the highest line speed (`GradeForceMap::max_variation_n`): W_m gets V·(5h²/24 + hδ/3) on
//! spacing and V·h/3 on speed. The two boxes add.
//!
//! Left out, as second order: the measurement's own quadrature (Simpson's rule along a linear
//! nominal speed; the head's path taken at a steady pace, which moves a staircase step's time by
//! about āδ²/(8v), under 1 % of h/3), and e^{|h|δ} − 1 ≈ 2·10⁻⁴ of the bounds' growth in a step.

use crate::solver::algebra::{Mat2, Vec2};
use crate::train::Davis;
use crate::units::G;

/// The plant–model mismatch of one design.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct PlantMismatch {
    /// L = max |ψ'| over the admissible speeds, 1/s.
    pub lipschitz_per_s: f64,
    /// V: the largest total variation of a train's gradient acceleration over one step's
    /// travel at the highest line speed, m/s² (0: the staircase part is left out).
    pub grade_variation_mps2: f64,
    /// The plant's RK4 sub-step h, s.
    pub substep_s: f64,
}

impl PlantMismatch {
    /// For the Davis curve linearised at `v_r_mps`, speeds in [0, `v_max_mps`].
    pub fn new(davis: &Davis, v_r_mps: f64, v_max_mps: f64) -> Self {
        let span = v_r_mps.max(v_max_mps - v_r_mps).max(0.0);
        PlantMismatch {
            lipschitz_per_s: 2.0 * davis.c2 * G / 1000.0 * span,
            grade_variation_mps2: 0.0,
            substep_s: 0.0,
        }
    }

    /// With the plant's staircase quadrature: variation V over a step, RK4 sub-step h.
    pub fn with_staircase(self, grade_variation_mps2: f64, substep_s: f64) -> Self {
        PlantMismatch {
            grade_variation_mps2,
            substep_s,
            ..self
        }
    }

    /// ε_max, m/s², for a tube of speed half-width `z_v_mps` (`None` when 2Lδ ≥ 1).
    pub fn rate_bound_mps2(&self, z_v_mps: f64, h: f64, delta_s: f64) -> Option<f64> {
        let l = self.lipschitz_per_s;
        let denom = 1.0 - 2.0 * l * delta_s;
        (denom > 0.0).then(|| l * (1.0 + h.abs() * delta_s) * z_v_mps / denom)
    }

    /// W_m's generators (its box): [Γ₁₂ε_max + V(5h²/24 + hδ/3), 0], [0, Γ₂₂ε_max + V·h/3].
    pub fn generators(&self, gamma: &Mat2, rate_mps2: f64, delta_s: f64) -> [Vec2; 2] {
        let (v, h) = (self.grade_variation_mps2, self.substep_s);
        let stair = [v * (5.0 * h * h / 24.0 + h * delta_s / 3.0), v * h / 3.0];
        [
            [gamma[0][1] * rate_mps2 + stair[0], 0.0],
            [0.0, gamma[1][1] * rate_mps2 + stair[1]],
        ]
    }
}
