//! The full-state tube of docs/method.md §13 (Mayne, Seron and Raković 2005): the ancillary gain
//! ([`gain`]), the tube Z as an outer ε-approximation of the mRPI set ([`rpi_set`], exact in 2-D
//! as a [`zonotope`]), the tightening of the follower's constraints by Z and KZ ([`tightening`])
//! and the terminal set ([`terminal`]), and its centre when the formation is out of reach
//! (the follower's `artificial`). [`RpiDesign`] bundles them for one rail condition.

pub mod gain;
pub mod mismatch;
pub mod report;
pub mod rpi_set;
pub mod terminal;
pub mod tightening;
pub mod zonotope;

use crate::control::design::dare::{eigen_moduli, lqr_gain, solve_dare};
use crate::control::design::model::PredictionModel;
use crate::control::design::tube::Tube;
use crate::error::Error;
use crate::scenario::RpiTubeSettings;
use crate::solver::algebra::{add_outer, mat_vec, Mat2, Vec2};
use mismatch::PlantMismatch;
use rpi_set::RpiSet;
use zonotope::Zonotope;

/// Most constraints the terminal set may use.
const MAX_TERMINAL_STEPS: usize = 100;

/// The offline design of the RPI Tube-MPC follower for one η.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct RpiDesign {
    /// Ancillary gain K and |eig(A + BK)|.
    pub gain: Vec2,
    /// Moduli of the eigenvalues of A + BK.
    pub gain_moduli: Vec2,
    /// W_η = [−w, w], w = Γ·[0, η].
    pub w_generator: Vec2,
    /// W_m: the mismatch box's generators and the rate bound ε_max (m/s²) they come from.
    pub w_mismatch: [Vec2; 2],
    /// Bound ε_max on the resistance-curvature mismatch rate that W_m is built from, m/s².
    pub mismatch_rate_mps2: f64,
    /// The plant–model mismatch (Lipschitz constant, gradient variation, sub-step) of the design.
    pub mismatch: PlantMismatch,
    /// The tube Z and the numbers of its construction (terms, ε, box excess).
    pub set: RpiSet,
    /// h_{KZ}, m/s².
    pub input_margin_mps2: f64,
    /// Terminal law K_f and weight P from the Riccati equation of (A, B, Q, R).
    pub k_f: Vec2,
    /// Terminal weight P, the Riccati solution of (A, B, Q, R).
    pub p: Mat2,
    /// Moduli of the eigenvalues of A + B·K_f.
    pub terminal_moduli: Vec2,
    /// c_j = K_f A_f^j, the candidate constraints of the terminal set (Gilbert–Tan).
    pub terminal_directions: Vec<Vec2>,
    /// t* + 1 for symmetric bounds (the count reported; each program finds its own).
    pub terminal_count_symmetric: usize,
    /// The box hull of Z in the [`Tube`] form the closed loop and the successor read.
    pub tube: Tube,
    /// [AB, B]⁻¹: the two leading "re-anchoring" inputs that move x̄(0) away from x(k).
    pub lift_inverse: Mat2,
    /// Bounds on those inputs that reach every point of x(k) ⊕ (−Z).
    pub lift_bounds: Vec2,
}

impl RpiDesign {
    /// The design for the prediction model, the disturbance bound `eta_mps2` (m/s²), the plant
    /// mismatch and the `[rpi_tube]` settings, with the cost weights Q, R and the horizon n_p.
    /// An [`Error::Inconsistent`] when it cannot be built: a gain that does not stabilise
    /// A + BK, η = 0, a tube that does not settle, a terminal set that needs too many
    /// constraints, or (A, B) not controllable.
    pub fn new(
        model: &PredictionModel,
        eta_mps2: f64,
        mismatch: &PlantMismatch,
        s: &RpiTubeSettings,
        q: &Mat2,
        r: f64,
        horizon_steps: usize,
    ) -> Result<Self, Error> {
        let (a, b) = (model.a, model.b);
        let (k, gain_moduli) = gain::ancillary_gain(&a, b, s)?;
        let m = add_outer(&a, b, k);
        let w = [model.gamma[0][1] * eta_mps2, model.gamma[1][1] * eta_mps2];
        let (set, w_mismatch, mismatch_rate) = tube_with_mismatch(model, &m, w, mismatch, s)?;
        let input_margin = tightening::input_margin(k, &set.z);
        let p = solve_dare(&a, b, q, r)?;
        let k_f = lqr_gain(&a, b, r, &p);
        let a_f = add_outer(&a, b, k_f);
        let terminal_directions = terminal::output_directions(&a_f, k_f, MAX_TERMINAL_STEPS);
        let terminal_count_symmetric = terminal::admissible_count(&terminal_directions, -1.0, 1.0)?;
        let ab = mat_vec(&a, b);
        let lift = [[ab[0], b[0]], [ab[1], b[1]]];
        let lift_inverse = rpi_set::inverse(&lift)
            .ok_or_else(|| Error::Inconsistent("(A, B) is not controllable".into()))?;
        let lift_bounds = lift_reach(&lift_inverse, &set.z);
        let boxed = set.z.box_half_widths();
        let tube = Tube {
            eta_mps2,
            k_tube: k[1],
            alpha: gain_moduli[0].max(gain_moduli[1]),
            speed_bound_mps: boxed[1],
            spacing_bound_m: boxed[0],
            input_margin_mps2: input_margin,
            horizon_steps,
        };
        Ok(RpiDesign {
            gain: k,
            gain_moduli,
            w_generator: w,
            w_mismatch,
            mismatch_rate_mps2: mismatch_rate,
            mismatch: *mismatch,
            set,
            input_margin_mps2: input_margin,
            k_f,
            p,
            terminal_moduli: eigen_moduli(&a_f),
            terminal_directions,
            terminal_count_symmetric,
            tube,
            lift_inverse,
            lift_bounds,
        })
    }

    /// The tube Z.
    pub fn z(&self) -> &Zonotope {
        &self.set.z
    }

    /// A + BK.
    pub fn error_matrix(&self, model: &PredictionModel) -> Mat2 {
        add_outer(&model.a, model.b, self.gain)
    }
}

/// Z for W_η ⊕ W_m, W_m built for Z's own speed half-width (see [`mismatch`]): from the tube
/// of W_η alone, W_m is rebuilt for the last Z (its z_v with 0.1 % to spare) until Z's z_v is
/// at most the one assumed.
fn tube_with_mismatch(
    model: &PredictionModel,
    m: &Mat2,
    w: Vec2,
    mismatch: &PlantMismatch,
    s: &RpiTubeSettings,
) -> Result<(RpiSet, [Vec2; 2], f64), Error> {
    let build = |g: &[Vec2]| rpi_set::outer_mrpi(m, w, g, s.epsilon_fraction, s.max_terms);
    let mut assumed = build(&[])?.z.box_half_widths()[1];
    for _ in 0..MISMATCH_ITERATIONS {
        let rate = mismatch
            .rate_bound_mps2(assumed, model.h, model.delta_s)
            .ok_or_else(|| {
                Error::Inconsistent(
                    "the resistance curvature is too large for the step: 2Lδ ≥ 1".into(),
                )
            })?;
        let g = mismatch.generators(&model.gamma, rate, model.delta_s);
        let set = build(&g)?;
        let z_v = set.z.box_half_widths()[1];
        if z_v <= assumed {
            return Ok((set, g, rate));
        }
        // A little above the last z_v, so that a contracting iteration ends.
        assumed = z_v * (1.0 + 1e-3);
    }
    Err(Error::Inconsistent(format!(
        "the tube and its mismatch box W_m did not settle in {MISMATCH_ITERATIONS} rounds"
    )))
}

/// Rounds of [`tube_with_mismatch`] (two suffice on paper.toml: W_m is 0.1 % of W_η).
const MISMATCH_ITERATIONS: usize = 20;

/// max over e ∈ Z of |(L⁻¹e)_j| per input j (attained at a vertex), with 1 % to spare.
fn lift_reach(l_inv: &Mat2, z: &Zonotope) -> Vec2 {
    let rows = [[l_inv[0][0], l_inv[0][1]], [l_inv[1][0], l_inv[1][1]]];
    [1.01 * z.support(rows[0]), 1.01 * z.support(rows[1])]
}

#[cfg(test)]
mod tests;
