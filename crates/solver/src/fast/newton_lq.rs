//! The active-set method's Newton system as an LQ problem, solved by a Riccati recursion in O(n).
//!
//! With the fixed inputs held, the model objective's second-order expansion in the free inputs
//! is `gᵀΔ + ½ΔᵀHΔ` with `H = Σ_m S_mᵀ Q_m S_m`, where `S_m = ∂x_m/∂u_free` and `Q_m` is the
//! curvature of stage m's two norm terms. Formed densely, H costs O(n f²) and its Cholesky
//! factor O(f³) for f free inputs. But `ΔᵀHΔ = Σ_m δx_mᵀ Q_m δx_m` along the rollout
//! `δx_{m+1} = A δx_m + B δu_m` (δu_m = 0 on a fixed input), so the same step is the minimiser
//! of a linear–quadratic control problem, and one backward Riccati sweep factorises it: its
//! pivots `BᵀP_{m+1}B` are those of H eliminated from the last free input backwards. Each right
//! side (an input gradient `q` and a state gradient at one stage) is then one backward and one
//! forward sweep. The dense form stays in the tests as the reference this is checked against.

use super::data::Data;
use crate::algebra::{dot, mat_t_vec, mat_vec, sym_congruence, sym_vec, Sym2, Vec2};

/// Factorisation of the reduced Newton system and the workspace of its solves.
#[derive(Debug, Default)]
pub struct NewtonLq {
    /// Per input k: `P_{k+1} B` and `1/(BᵀP_{k+1}B)` (free inputs only).
    pb: Vec<Vec2>,
    dinv: Vec<f64>,
    /// Per input k: the feed-forward of the last solve (free inputs only).
    kff: Vec<f64>,
    free: Vec<bool>,
    /// The input step of the last solve (0 on fixed inputs), length n.
    pub du: Vec<f64>,
    /// The state step of the last solve, `dx[m − 1] = δx_m` (m = 1..=n).
    pub dx: Vec<Vec2>,
}

impl NewtonLq {
    /// Factorises the system for the free inputs `free` (indices, ascending) and the per-stage
    /// curvatures `q[m − 1] = Q_m` (m = 1..=n). Fails (`false`) on a pivot at or below
    /// `pivot_tol` times the largest diagonal entry of H, or a non-finite one.
    pub fn factor(&mut self, d: &Data, free: &[usize], q: &[Sym2], pivot_tol: f64) -> bool {
        let n = d.n;
        let (a, b) = (&d.a, d.b);
        self.pb.resize(n, [0.0; 2]);
        self.dinv.resize(n, 0.0);
        self.kff.resize(n, 0.0);
        self.du.resize(n, 0.0);
        self.dx.resize(n, [0.0; 2]);
        self.free.clear();
        self.free.resize(n, false);
        for &k in free {
            self.free[k] = true;
        }
        // P_{k+1} (cost-to-go) and G_{k+1} = Σ_{m>k} (A^{m−k−1})ᵀ Q_m A^{m−k−1}, whose BᵀGB is
        // H's diagonal entry of input k.
        // Every per-stage array on its exact length first (the bounds checks fold away).
        let (is_free, q) = (&self.free[..n], &q[..n]);
        let (pbs, dinv) = (&mut self.pb[..n], &mut self.dinv[..n]);
        let mut p = q[n - 1];
        let mut g = q[n - 1];
        let mut diag_max: f64 = 0.0;
        let mut pivot_min = f64::INFINITY;
        for k in (0..n).rev() {
            if is_free[k] {
                let pb = sym_vec(&p, b);
                let piv = dot(b, pb);
                diag_max = diag_max.max(dot(b, sym_vec(&g, b)));
                pivot_min = pivot_min.min(piv);
                pbs[k] = pb;
                dinv[k] = 1.0 / piv;
            }
            if k == 0 {
                break;
            }
            let qk = &q[k - 1];
            let mut next = sym_congruence(a, &p);
            if is_free[k] {
                let apb = mat_t_vec(a, pbs[k]);
                let di = dinv[k];
                next[0] -= apb[0] * apb[0] * di;
                next[1] -= apb[0] * apb[1] * di;
                next[2] -= apb[1] * apb[1] * di;
            }
            let ag = sym_congruence(a, &g);
            for i in 0..3 {
                p[i] = qk[i] + next[i];
                g[i] = qk[i] + ag[i];
            }
        }
        free.is_empty()
            || (pivot_min.is_finite() && diag_max.is_finite() && pivot_min > pivot_tol * diag_max)
    }

    /// Solves for the minimiser of `Σ_k q_k δu_k + c·δx_stage + ½Σ_m δx_mᵀQ_mδx_m` (q read on
    /// the free inputs only; `state_gradient = Some((stage, c))`) into [`Self::du`] and
    /// [`Self::dx`], i.e. `Δ = −H⁻¹(q + S_stageᵀc)`.
    pub fn solve(&mut self, d: &Data, q: &[f64], state_gradient: Option<(usize, Vec2)>) {
        let n = d.n;
        let (a, b) = (&d.a, d.b);
        let lin = |m: usize| -> Vec2 {
            match state_gradient {
                Some((stage, c)) if stage == m => c,
                _ => [0.0; 2],
            }
        };
        // Every per-stage array on its exact length first (the bounds checks fold away).
        let (free, pb, dinv, q) = (&self.free[..n], &self.pb[..n], &self.dinv[..n], &q[..n]);
        let (kff, du, dx) = (&mut self.kff[..n], &mut self.du[..n], &mut self.dx[..n]);
        // Backward: the affine part p_{k+1} of the cost-to-go.
        let mut p = lin(n);
        for k in (0..n).rev() {
            let mut carry = p;
            if free[k] {
                let kf = (dot(b, p) + q[k]) * dinv[k];
                kff[k] = kf;
                let pbk = pb[k];
                carry = [p[0] - pbk[0] * kf, p[1] - pbk[1] * kf];
            }
            if k == 0 {
                break;
            }
            let at = mat_t_vec(a, carry);
            let l = lin(k);
            p = [l[0] + at[0], l[1] + at[1]];
        }
        // Forward: δu_k = −(P_{k+1}B)·(A δx_k)/(BᵀP_{k+1}B) − k_k, then the rollout.
        let mut x = [0.0; 2];
        for k in 0..n {
            let ax = mat_vec(a, x);
            let u = if free[k] {
                -dot(pb[k], ax) * dinv[k] - kff[k]
            } else {
                0.0
            };
            du[k] = u;
            x = [ax[0] + b[0] * u, ax[1] + b[1] * u];
            dx[k] = x;
        }
    }

    /// The rollout `δx` of an input step `du` (0 on fixed inputs) into [`Self::dx`].
    pub fn rollout(&mut self, d: &Data, du: &[f64]) {
        let mut x = [0.0; 2];
        for (out, &u) in self.dx.iter_mut().zip(&du[..d.n]) {
            let ax = mat_vec(&d.a, x);
            x = [ax[0] + d.b[0] * u, ax[1] + d.b[1] * u];
            *out = x;
        }
    }
}
