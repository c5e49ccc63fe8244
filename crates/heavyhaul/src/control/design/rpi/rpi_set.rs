//! The tube Z: an outer ε-approximation of the minimal robust positively invariant set
//! F_∞ = ⊕_{i≥0} M^i W of e⁺ = M e + w, w ∈ W = W_η ⊕ W_m, M = A + BK (Raković et al. 2005).
//! W_η = [−w, w] is the segment of the disturbance bound η; W_m = ⊕_i [−g_i, g_i] the plant–model
//! mismatch box ([`super::mismatch`]).
//!
//! W_η is a segment through 0, so their condition M^s W ⊆ αW cannot hold. We use instead a
//! parallelogram P = T·diag(β)·[−1, 1]² that M maps into itself with room for M^s W_η ⊕ W_m:
//! with T the real (Jordan) eigenbasis of M, J = T⁻¹MT, y = T⁻¹M^s w and q_j = Σ_i |(T⁻¹g_i)_j|,
//! - real eigenvalues (J diagonal): β_j = (|y_j| + q_j)/(1 − |λ_j|), so |λ_j|β_j + |y_j| + q_j
//!   = β_j;
//! - complex ones: β_1 = β_2 = (‖y‖_∞ + Σ_i ‖T⁻¹g_i‖_∞)/(1 − ‖J‖_∞), so ‖J‖_∞β + ‖y‖_∞ +
//!   Σ_i ‖T⁻¹g_i‖_∞ = β.
//!
//! Either way M P ⊕ M^s W_η ⊕ W_m ⊆ P (in T's coordinates P is the box β and each term adds at
//! most its own box), hence Z = F_s ⊕ P (F_s = ⊕_{i<s} M^i W_η) is RPI for W:
//! M Z ⊕ W_η ⊕ W_m = F_s ⊕ M^s W_η ⊕ M P ⊕ W_m ⊆ F_s ⊕ P = Z. Z keeps the vertex count of
//! F_s ⊕ P, 2(s + 2), however many generators W_m has. Being RPI and containing 0 it contains
//! F_∞; since F_s ⊆ F_∞, Z ⊆ F_∞ ⊕ P, so h_Z(c) − h_{F_∞}(c) ≤ h_P(c) ≤ ε·|c| with the per-axis
//! ε = (h_P(e_1), h_P(e_2)) (a loose bound when T is ill-conditioned). What the tightening
//! feels is Z's box against F_∞'s: h_Z(e_j) − h_{F_∞}(e_j) ≤ h_Z(e_j) − h_{F_N}(e_j) (F_N ⊆ F_∞,
//! N = [`MRPI_TERMS`], of all of W), the `box_excess`. s is the least with a box excess of at
//! most `epsilon_fraction`·h_{F_N}(e_j) on both axes, at most `max_terms` (which bounds Z's
//! vertex count: Z's facets are constraints of every program); both are reported.

use super::zonotope::Zonotope;
use crate::error::Error;
use crate::solver::algebra::{mat_vec, Mat2, Vec2};

/// The tube and the numbers of its construction.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct RpiSet {
    /// The tube Z = F_s ⊕ P, a centred zonotope in (spacing m, speed m/s).
    pub z: Zonotope,
    /// Terms s of the partial sum F_s.
    pub terms: usize,
    /// The contraction of M on the parallelogram's axes (|λ_j|, or ‖J‖_∞ for both).
    pub contraction: Vec2,
    /// The parallelogram P's generators (scaled columns of T).
    pub p_generators: [Vec2; 2],
    /// ε per axis: Z ⊆ F_∞ ⊕ P ⊆ F_∞ ⊕ [−ε_1, ε_1] × [−ε_2, ε_2].
    pub epsilon: Vec2,
    /// Upper bound of h_Z(e_j) − h_{F_∞}(e_j), j = spacing, speed.
    pub box_excess: Vec2,
}

/// Terms of the partial sum F_N that stands in for F_∞ from inside.
pub const MRPI_TERMS: usize = 4000;

/// Builds Z for M, the disturbance segment W_η = [−w, w] and the mismatch box W_m given by its
/// generators `mismatch`.
pub fn outer_mrpi(
    m: &Mat2,
    w: Vec2,
    mismatch: &[Vec2],
    epsilon_fraction: f64,
    max_terms: usize,
) -> Result<RpiSet, Error> {
    if w[0] == 0.0 && w[1] == 0.0 {
        // A zero bound η (a train whose adhesion margins leave no disturbance) gives W = {0}:
        // Z = {0} has no facets to constrain x̄(0) with and no gauge to measure.
        return Err(Error::Inconsistent(
            "the disturbance bound η is 0, so W = {0} and there is no tube to build".into(),
        ));
    }
    let (t, real) = contracted_basis(m)?;
    let t_inv = inverse(&t).ok_or_else(|| singular("the eigenbasis of A + BK"))?;
    let j = mul(&mul(&t_inv, m), &t);
    let contraction = if real {
        [j[0][0].abs() + j[0][1].abs(), j[1][0].abs() + j[1][1].abs()]
    } else {
        let n = inf_norm(&j);
        [n, n]
    };
    if contraction[0] >= 1.0 || contraction[1] >= 1.0 {
        return Err(Error::Inconsistent(format!(
            "the tube needs A + BK to contract a parallelogram (contraction {:.4}, {:.4} ≥ 1: its poles are too oscillatory); \
             raise rpi_tube.r_input or lower rpi_tube.q_spacing",
            contraction[0], contraction[1]
        )));
    }
    let mut inner = mrpi_box(m, w);
    for &g in mismatch {
        let b = mrpi_box(m, g);
        inner = [inner[0] + b[0], inner[1] + b[1]];
    }
    let q: Vec<Vec2> = mismatch
        .iter()
        .map(|&g| {
            let t = mat_vec(&t_inv, g);
            [t[0].abs(), t[1].abs()]
        })
        .collect();
    let q_sum = q
        .iter()
        .fold([0.0, 0.0], |a: Vec2, x| [a[0] + x[0], a[1] + x[1]]);
    let q_inf: f64 = q.iter().map(|x| x[0].max(x[1])).sum();
    let mut gens = vec![w];
    let mut mw = mat_vec(m, w);
    loop {
        let s = gens.len();
        let y = mat_vec(&t_inv, mw);
        let beta = if real {
            [
                (y[0].abs() + q_sum[0]) / (1.0 - contraction[0]),
                (y[1].abs() + q_sum[1]) / (1.0 - contraction[1]),
            ]
        } else {
            let b = (y[0].abs().max(y[1].abs()) + q_inf) / (1.0 - contraction[0]);
            [b, b]
        };
        // Kept as built: `Zonotope::new` drops a zero generator (β_j = 0 where M^s w has no
        // component on axis j).
        let p_generators = [
            [beta[0] * t[0][0], beta[0] * t[1][0]],
            [beta[1] * t[0][1], beta[1] * t[1][1]],
        ];
        let p = Zonotope::new(p_generators.to_vec());
        let z = Zonotope::new(gens.clone()).sum(&p);
        let zb = z.box_half_widths();
        let excess = [zb[0] - inner[0], zb[1] - inner[1]];
        let tight =
            excess[0] <= epsilon_fraction * inner[0] && excess[1] <= epsilon_fraction * inner[1];
        if s >= 2 && (tight || s >= max_terms) {
            return Ok(RpiSet {
                z,
                terms: s,
                contraction,
                p_generators,
                epsilon: p.box_half_widths(),
                box_excess: excess,
            });
        }
        gens.push(mw);
        mw = mat_vec(m, mw);
    }
}

/// The box half-widths of F_N, N = [`MRPI_TERMS`] (inside F_∞'s).
fn mrpi_box(m: &Mat2, w: Vec2) -> Vec2 {
    let mut g = w;
    let mut b = [0.0, 0.0];
    for _ in 0..MRPI_TERMS {
        b = [b[0] + g[0].abs(), b[1] + g[1].abs()];
        g = mat_vec(m, g);
    }
    b
}

/// T with T⁻¹MT diagonal (real eigenvalues: `true`) or the real rotation form (complex ones).
fn contracted_basis(m: &Mat2) -> Result<(Mat2, bool), Error> {
    let tr = m[0][0] + m[1][1];
    let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
    let disc = tr * tr / 4.0 - det;
    let scale = m.iter().flatten().fold(0.0f64, |a, x| a.max(x.abs()));
    if disc.abs() <= 1e-12 * scale * scale {
        return Err(Error::Inconsistent(
            "A + BK has a repeated eigenvalue; perturb rpi_tube.gain or the weights".into(),
        ));
    }
    let eigvec = |l: f64| -> Vec2 {
        if m[0][1].abs() >= m[1][0].abs() {
            [m[0][1], l - m[0][0]]
        } else {
            [l - m[1][1], m[1][0]]
        }
    };
    if disc > 0.0 {
        let r = disc.sqrt();
        let (v1, v2) = (eigvec(tr / 2.0 + r), eigvec(tr / 2.0 - r));
        Ok(([[v1[0], v2[0]], [v1[1], v2[1]]], true))
    } else {
        // v = p + i q for a + ib: M p = a p − b q, M q = b p + a q.
        let (a, b) = (tr / 2.0, (-disc).sqrt());
        let (p, q) = if m[0][1].abs() >= m[1][0].abs() {
            ([m[0][1], a - m[0][0]], [0.0, b])
        } else {
            ([a - m[1][1], m[1][0]], [b, 0.0])
        };
        Ok(([[p[0], q[0]], [p[1], q[1]]], false))
    }
}

fn singular(what: &str) -> Error {
    Error::Inconsistent(format!("{what} is singular"))
}

pub(crate) fn inverse(m: &Mat2) -> Option<Mat2> {
    let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
    let scale = m.iter().flatten().fold(0.0f64, |a, x| a.max(x.abs()));
    (det.abs() > 1e-14 * scale * scale).then(|| {
        [
            [m[1][1] / det, -m[0][1] / det],
            [-m[1][0] / det, m[0][0] / det],
        ]
    })
}

pub(crate) fn mul(a: &Mat2, b: &Mat2) -> Mat2 {
    let mut c = [[0.0; 2]; 2];
    for i in 0..2 {
        for j in 0..2 {
            c[i][j] = a[i][0] * b[0][j] + a[i][1] * b[1][j];
        }
    }
    c
}

fn inf_norm(m: &Mat2) -> f64 {
    (m[0][0].abs() + m[0][1].abs()).max(m[1][0].abs() + m[1][1].abs())
}
