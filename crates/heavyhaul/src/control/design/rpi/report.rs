//! What `heavyhaul check` reports of the RPI design: the gain, the tube and its ε, the
//! tightened input set, the terminal set, and the conditions of recursive feasibility and
//! stability (Mayne et al. 2005, Thm 1), evaluated rather than assumed.

use crate::control::design::ControlDesign;
use serde::Serialize;

/// The RPI Tube-MPC design of one rail condition.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct RpiSummary {
    /// K = [k_s, k_v] and |eig(A + BK)|.
    pub gain: [f64; 2],
    /// Moduli of the eigenvalues of A + BK.
    pub gain_moduli: [f64; 2],
    /// W_m: the bound ε_max of the resistance-curvature mismatch (derived, see
    /// `control::rpi::mismatch`), m/s², and its box half-widths, m and m/s.
    pub mismatch_rate_mps2: f64,
    /// Half-widths of the mismatch box W_m: spacing, m, and speed, m/s.
    pub mismatch_box: [f64; 2],
    /// V: the gradient staircase's largest variation over a step, m/s² (the RK4 part of W_m).
    pub grade_variation_mps2: f64,
    /// Terms s of F_s and ε per axis (spacing m, speed m/s) of Z ⊆ F_∞ ⊕ ε-box.
    pub terms: usize,
    /// ε per axis: spacing, m, and speed, m/s.
    pub epsilon: [f64; 2],
    /// How far Z's box hull exceeds the mRPI set's at most, per axis, as a fraction.
    pub box_excess_fraction: [f64; 2],
    /// Z's box hull half-widths, m and m/s, and its vertex count.
    pub tube_spacing_m: f64,
    /// Half-width of Z's box hull in speed, m/s.
    pub tube_speed_mps: f64,
    /// Number of vertices of the polygon Z.
    pub vertices: usize,
    /// h_{KZ} and the input set at cruise tightened by it, m/s².
    pub input_margin_mps2: f64,
    /// Lower end of the input set at cruise tightened by h_{KZ}, m/s².
    pub tightened_u_min_mps2: f64,
    /// Upper end of the input set at cruise tightened by h_{KZ}, m/s².
    pub tightened_u_max_mps2: f64,
    /// Constraints of the Gilbert–Tan terminal set (symmetric bounds) and |eig(A + BK_f)|.
    pub terminal_constraints: usize,
    /// Moduli of the eigenvalues of A + B·K_f.
    pub terminal_eigen_moduli: [f64; 2],
    /// Recursive feasibility: Z is RPI (by construction) and the tightened input set at cruise
    /// is non-empty and holds 0, so the shifted solution stays admissible for an admissible
    /// reference (one the leader does not ask beyond U ⊖ KZ; otherwise the terminal set moves to
    /// an artificial reference, `rpi::artificial`).
    pub recursively_feasible: bool,
    /// Stability: A + BK and A + BK_f Schur stable and (35) with the Riccati P negative
    /// semi-definite.
    pub stability_conditions_hold: bool,
}

impl RpiSummary {
    /// The summary of a design's RPI part; `None` when that part could not be built.
    pub fn of(d: &ControlDesign) -> Option<Self> {
        let r = d.rpi.as_ref().ok()?;
        let tight = d.limits_at_cruise.tightened(r.input_margin_mps2);
        let boxed = r.z().box_half_widths();
        let schur = |m: [f64; 2]| m[0] < 1.0 && m[1] < 1.0;
        let cond35 = d
            .rpi_stability_35
            .is_some_and(|c| c.iter().all(|x| x.negative_semidefinite));
        Some(RpiSummary {
            gain: r.gain,
            gain_moduli: r.gain_moduli,
            mismatch_rate_mps2: r.mismatch_rate_mps2,
            mismatch_box: [r.w_mismatch[0][0], r.w_mismatch[1][1]],
            grade_variation_mps2: r.mismatch.grade_variation_mps2,
            terms: r.set.terms,
            epsilon: r.set.epsilon,
            box_excess_fraction: [
                r.set.box_excess[0] / (boxed[0] - r.set.box_excess[0]),
                r.set.box_excess[1] / (boxed[1] - r.set.box_excess[1]),
            ],
            tube_spacing_m: boxed[0],
            tube_speed_mps: boxed[1],
            vertices: r.z().vertices().len(),
            input_margin_mps2: r.input_margin_mps2,
            tightened_u_min_mps2: tight.u_min,
            tightened_u_max_mps2: tight.u_max,
            terminal_constraints: r.terminal_count_symmetric,
            terminal_eigen_moduli: r.terminal_moduli,
            recursively_feasible: tight.u_min < 0.0 && tight.u_max > 0.0,
            stability_conditions_hold: schur(r.gain_moduli) && schur(r.terminal_moduli) && cond35,
        })
    }

    /// The `heavyhaul check` line of one rail condition.
    pub fn line(&self, rail: &str) -> String {
        format!(
            "  {rail:<5} K = [{:.4}, {:.4}] |eig| {:.3}; W_m (derived: resistance curvature <= {:.2e} m/s^2, RK4 on the gradient staircase, variation {:.2e} m/s^2 a step): +-{:.2e} m, +-{:.2e} m/s; Z: s = {}, {} vertices, |s~| <= {:.4} m, |v~| <= {:.5} m/s, eps {:.1e} m, {:.1e} m/s, box {:.2} %, {:.2} % above the mRPI set's; h_KZ {:.4}, U at cruise [{:.4}, {:.4}]; X_f {} constraints; recursively feasible: {}, stability conditions: {}",
            self.gain[0],
            self.gain[1],
            self.gain_moduli[0].max(self.gain_moduli[1]),
            self.mismatch_rate_mps2,
            self.grade_variation_mps2,
            self.mismatch_box[0],
            self.mismatch_box[1],
            self.terms,
            self.vertices,
            self.tube_spacing_m,
            self.tube_speed_mps,
            self.epsilon[0],
            self.epsilon[1],
            100.0 * self.box_excess_fraction[0],
            100.0 * self.box_excess_fraction[1],
            self.input_margin_mps2,
            self.tightened_u_min_mps2,
            self.tightened_u_max_mps2,
            self.terminal_constraints,
            if self.recursively_feasible { "yes (for a reference within U - KZ; beyond it the terminal set moves to an artificial reference)" } else { "NO (the tightened input set excludes 0)" },
            if self.stability_conditions_hold { "hold" } else { "FAIL" }
        )
    }
}
