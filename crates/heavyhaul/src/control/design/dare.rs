//! The discrete algebraic Riccati equation P = AᵀPA − AᵀPB(R + BᵀPB)⁻¹BᵀPA + Q for the 2-state,
//! 1-input model: solved by the structure-preserving doubling algorithm (quadratic convergence)
//! and checked by its residual; the plain Riccati recursion is kept as an independent check.

use crate::error::Error;
use crate::solver::algebra::{from_matrix2, to_matrix2, to_vector2, Mat2, Vec2};
use nalgebra::Matrix2;

/// Residual ‖AᵀPA − AᵀPB(R + BᵀPB)⁻¹BᵀPA + Q − P‖_max.
pub fn dare_residual(a: &Mat2, b: Vec2, q: &Mat2, r: f64, p: &Mat2) -> f64 {
    let (a, b, q, p) = (to_matrix2(a), to_vector2(b), to_matrix2(q), to_matrix2(p));
    let pb = p * b;
    let s = r + b.dot(&pb);
    let atpb = a.transpose() * pb;
    let res = a.transpose() * p * a - atpb * atpb.transpose() / s + q - p;
    res.abs().max()
}

/// Stabilising solution by doubling: A₀ = A, G₀ = B R⁻¹ Bᵀ, H₀ = Q,
/// A⁺ = A W⁻¹ A, G⁺ = G + A W⁻¹ G Aᵀ, H⁺ = H + Aᵀ H W⁻¹ A with W = I + G H; H → P.
pub fn solve_dare(a: &Mat2, b: Vec2, q: &Mat2, r: f64) -> Result<Mat2, Error> {
    if r <= 0.0 {
        return Err(Error::Inconsistent(format!(
            "the Riccati terminal weight needs R > 0 (control.r = {r})"
        )));
    }
    let bv = to_vector2(b);
    let (mut ak, mut g, mut h) = (to_matrix2(a), bv * bv.transpose() / r, to_matrix2(q));
    for _ in 0..100 {
        let w = Matrix2::identity() + g * h;
        let winv = w
            .try_inverse()
            .ok_or_else(|| Error::Inconsistent("Riccati doubling: singular I + G·H".into()))?;
        let a_next = ak * winv * ak;
        let g_next = g + ak * winv * g * ak.transpose();
        let h_next = h + ak.transpose() * h * winv * ak;
        let change = (h_next - h).abs().max() / h_next.abs().max().max(1e-300);
        ak = a_next;
        g = (g_next + g_next.transpose()) / 2.0;
        h = (h_next + h_next.transpose()) / 2.0;
        if change < 1e-15 {
            break;
        }
    }
    let p = from_matrix2(&h);
    let res = dare_residual(a, b, q, r, &p);
    if !res.is_finite() || res > 1e-8 * h.abs().max().max(1.0) {
        return Err(Error::Inconsistent(format!(
            "the Riccati equation has no stabilising solution for these weights (residual {res:.2e}); \
             use control.terminal_weight = \"paper\" or change control.q / control.r"
        )));
    }
    Ok(p)
}

/// The Riccati recursion P ← AᵀPA − AᵀPB(R + BᵀPB)⁻¹BᵀPA + Q from P = Q (slow, simple): the
/// reference the doubling solver is tested against.
#[cfg(test)]
pub fn riccati_recursion(a: &Mat2, b: Vec2, q: &Mat2, r: f64, iterations: usize) -> Mat2 {
    let (am, bv, qm) = (to_matrix2(a), to_vector2(b), to_matrix2(q));
    let mut p = qm;
    for _ in 0..iterations {
        let pb = p * bv;
        let atpb = am.transpose() * pb;
        p = am.transpose() * p * am - atpb * atpb.transpose() / (r + bv.dot(&pb)) + qm;
    }
    from_matrix2(&p)
}

/// K = −(R + BᵀPB)⁻¹BᵀPA (a row).
pub fn lqr_gain(a: &Mat2, b: Vec2, r: f64, p: &Mat2) -> Vec2 {
    let (am, bv, pm) = (to_matrix2(a), to_vector2(b), to_matrix2(p));
    let pb = pm * bv;
    let k = -(am.transpose() * pb) / (r + bv.dot(&pb));
    [k[0], k[1]]
}

/// Eigenvalue moduli of a real 2×2 matrix.
pub fn eigen_moduli(m: &Mat2) -> Vec2 {
    let tr = m[0][0] + m[1][1];
    let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
    let disc = tr * tr / 4.0 - det;
    if disc >= 0.0 {
        let s = disc.sqrt();
        [(tr / 2.0 + s).abs(), (tr / 2.0 - s).abs()]
    } else {
        let modulus = det.sqrt();
        [modulus, modulus]
    }
}

/// Eigenvalues of a symmetric 2×2 matrix, ascending.
pub fn sym_eigenvalues(m: &Mat2) -> Vec2 {
    let (a, b, d) = (m[0][0], 0.5 * (m[0][1] + m[1][0]), m[1][1]);
    let mean = 0.5 * (a + d);
    let rad = (0.25 * (a - d) * (a - d) + b * b).sqrt();
    [mean - rad, mean + rad]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scalar_case_is_the_golden_ratio() {
        // a = b = q = r = 1 embedded as a decoupled 2×2: p = (1 + √5)/2.
        let a = [[1.0, 0.0], [0.0, 0.5]];
        let q = [[1.0, 0.0], [0.0, 0.0]];
        let p = solve_dare(&a, [1.0, 0.0], &q, 1.0).unwrap();
        assert!((p[0][0] - (1.0 + 5f64.sqrt()) / 2.0).abs() < 1e-12, "{p:?}");
        assert!(p[1][1].abs() < 1e-12);
    }

    #[test]
    fn double_integrator_solution_is_stabilising_and_matches_recursion() {
        let a = [[1.0, 0.5], [0.0, 1.0 - 0.5 * 7.7e-4]];
        let b = [0.0, -0.5];
        let q = [[0.5, 0.0], [0.0, 0.5]];
        let p = solve_dare(&a, b, &q, 50.0).unwrap();
        assert!(dare_residual(&a, b, &q, 50.0, &p) < 1e-10);
        let slow = riccati_recursion(&a, b, &q, 50.0, 200_000);
        for i in 0..2 {
            for j in 0..2 {
                assert!(
                    (p[i][j] - slow[i][j]).abs() < 1e-6 * p[i][j].abs().max(1.0),
                    "{p:?} {slow:?}"
                );
            }
        }
        let k = lqr_gain(&a, b, 50.0, &p);
        let af = crate::solver::algebra::add_outer(&a, b, k);
        let rho = eigen_moduli(&af);
        assert!(rho[0] < 1.0 && rho[1] < 1.0, "{rho:?}");
        // The spacing is fed back (unlike the paper's P = diag(4, 4)).
        assert!(k[0].abs() > 1e-4);
        assert!(sym_eigenvalues(&p)[0] > 0.0);
    }

    #[test]
    fn papers_p_leaves_a_unit_eigenvalue() {
        let a = [[1.0, 0.5], [0.0, 1.0 - 0.5 * 7.7e-4]];
        let b = [0.0, -0.5];
        let k = lqr_gain(&a, b, 50.0, &[[4.0, 0.0], [0.0, 4.0]]);
        assert_eq!(k[0], 0.0);
        let af = [[1.0, 0.5], [0.0, a[1][1] + b[1] * k[1]]];
        assert!((eigen_moduli(&af)[0] - 1.0).abs() < 1e-12);
    }

    #[test]
    fn bad_weights_are_refused() {
        let a = [[1.0, 0.5], [0.0, 1.0]];
        assert!(solve_dare(&a, [0.0, -0.5], &[[0.5, 0.0], [0.0, 0.5]], 0.0).is_err());
    }
}
