//! The certificate a polished point must pass.
//!
//! The active-set method ([`super::active_set`]) only proposes inputs. From them this module
//! builds a full primal–dual point of the conic form ([`super::data`]) — the epigraphs at the
//! norms, the slacks at the violations, every cone dual from the subgradient it stands for, the
//! costates by the adjoint recursion — and hands it to the interior-point method's own
//! convergence test: the residuals of the same KKT operator, the same duality gap, the same
//! tolerances. A gap in the active-set method's own checks therefore cannot let a wrong point
//! through: a dual that does not exist shows up as a residual (the duals are projected onto
//! their cones, never left outside them).
//!
//! Dual construction, with `g_k = B·ν_k` the derivative of the smooth part in u_k:
//! `(z_t, z_v) = (1, −v/‖v‖)` on each norm cone; on the |R u| pair `z = ((1−δ)/2, (1+δ)/2)` with
//! δ = −sign(u), or, at u = 0, the δ ∈ [−1, 1] that balances g; the box duals take the rest
//! `z_lo − z_hi = g − Rδ`, each only at its own bound; soft pairs `(θw, (1−θ)w)` with θ = 1
//! where violated, 0 where satisfied and the active set's multiplier where tight; stage 1's
//! norms folded into the kink of |u_0| (`Data::kink0`) take the δ of that kink at u_0 = 0.

use super::FastSolver;
use crate::algebra::{dot, mat_t_vec, mat_vec, Vec2};

impl FastSolver {
    /// Builds the primal–dual point of the inputs `u` (a tight soft constraint j with dual
    /// `tight[j] = Some(θ·w)`) in place of the iterate and runs the convergence test on it.
    /// True if it passes; otherwise the iterate and its residuals are restored.
    pub(super) fn certify(&mut self, u: &[f64], tight: &[Option<f64>]) -> bool {
        self.swap_certificate();
        let (tau, kappa) = (self.tau, self.kappa);
        self.tau = 1.0;
        self.kappa = 0.0;
        // The certificate's residuals are always evaluated and tested, whatever phase the
        // interior-point method is in (its feasible phase reports them as zero).
        let phase = std::mem::replace(&mut self.feasible_phase, false);
        self.build_point(u, tight);
        let objectives = self.residuals();
        let info = self.info(objectives);
        let st = &self.settings;
        let ok = Self::is_solved(&info, (st.tol_gap_abs, st.tol_gap_rel), st.tol_feas);
        if !ok {
            self.swap_certificate();
            self.tau = tau;
            self.kappa = kappa;
            self.residuals();
        }
        self.feasible_phase = phase;
        ok
    }

    /// Exchanges the iterate (y, ν, s, z) with the certificate's buffers.
    fn swap_certificate(&mut self) {
        std::mem::swap(&mut self.y, &mut self.cert.y);
        std::mem::swap(&mut self.nu, &mut self.cert.nu);
        std::mem::swap(&mut self.s, &mut self.cert.s);
        std::mem::swap(&mut self.z, &mut self.cert.z);
    }

    fn build_point(&mut self, u: &[f64], tight: &[Option<f64>]) {
        let d = &self.data;
        let n = d.n;
        self.y.resize(d);
        self.nu.resize(n, [0.0; 2]);
        self.s.resize(d);
        self.z.resize(d);
        let (y, nu, s, z) = (&mut self.y, &mut self.nu, &mut self.s, &mut self.z);
        // Primal: inputs, states, epigraphs at the norms, slacks at the violations.
        let mut x = [0.0; 2];
        for (k, &uk) in u.iter().enumerate().take(n) {
            let m = k + 1;
            x = d.next_state(k, x, uk);
            y.u[k] = uk;
            y.x[k] = x;
            if d.has_abs {
                y.ta[k] = d.r * uk.abs();
            }
            let (va, vb) = d.norm_args(m, x);
            let (ra, rb) = (va[0].hypot(va[1]), vb[0].hypot(vb[1]));
            y.ts[k] = [ra, rb];
            // z = (1, −v/‖v‖): on the boundary opposite s, so sᵀz = 0.
            let unit = |v: Vec2, r: f64| {
                if r > 0.0 {
                    [-v[0] / r, -v[1] / r]
                } else {
                    [0.0; 2]
                }
            };
            let (ua, ub) = (unit(va, ra), unit(vb, rb));
            z.sc[2 * k] = [1.0, ua[0], ua[1]];
            z.sc[2 * k + 1] = [1.0, ub[0], ub[1]];
            s.sc[2 * k] = [ra, va[0], va[1]];
            s.sc[2 * k + 1] = [rb, vb[0], vb[1]];
        }
        for (j, c) in d.soft.iter().enumerate() {
            let gx = dot(c.g, y.x[c.stage - 1]);
            let viol = c.h - gx;
            let sigma = viol.max(0.0);
            y.sg[j] = sigma;
            s.sf[j] = [gx + sigma - c.h, sigma];
            let z0 = match tight[j] {
                Some(v) => v.clamp(0.0, d.w),
                None if viol > 0.0 => d.w,
                None => 0.0,
            };
            z.sf[j] = [z0, d.w - z0];
        }
        // Costates: state stationarity `ν_m = Aᵀν_{m+1} − W_aᵀz_a − W_bᵀz_b − Σ g z0`, then
        // the input duals from `g_k = B·ν_k`.
        let mut next = [0.0; 2];
        for k in (0..n).rev() {
            let m = k + 1;
            let (wa, wb) = d.soc_mats(m);
            let (za, zb) = (&z.sc[2 * k], &z.sc[2 * k + 1]);
            let ga = mat_t_vec(wa, [za[1], za[2]]);
            let gb = mat_t_vec(wb, [zb[1], zb[2]]);
            let at = if k + 1 < n {
                mat_t_vec(&d.a, next)
            } else {
                [0.0; 2]
            };
            let mut v = [at[0] - ga[0] - gb[0], at[1] - ga[1] - gb[1]];
            for j in d.soft_at[m]..d.soft_at[m + 1] {
                let g = d.soft[j].g;
                v[0] -= g[0] * z.sf[j][0];
                v[1] -= g[1] * z.sf[j][0];
            }
            nu[k] = v;
            next = v;
            let (lo, hi) = (d.lo[k], d.hi[k]);
            let uk = u[k];
            s.bx[k] = [uk - lo, hi - uk];
            let g = dot(d.b, v);
            // z_lo − z_hi = g − Rδ, δ = z_b − z_a ∈ [δ_min, δ_max]. Stage 1's folded norms at
            // their apex (`Data::kink0`, u_0 = 0) share that δ: their duals (1, δ·ŵ) with
            // ŵ = W B/‖W B‖ add −δ·kink0 to g (below).
            let apex = k == 0 && d.kink0 > 0.0 && uk == 0.0;
            let r = if d.has_abs { d.r } else { 0.0 } + if apex { d.kink0 } else { 0.0 };
            let (dmin, dmax) = if uk > 0.0 {
                (-1.0, -1.0)
            } else if uk < 0.0 {
                (1.0, 1.0)
            } else {
                (-1.0, 1.0)
            };
            let (tmin, tmax) = (g - r * dmax, g - r * dmin);
            // Box differences z_lo − z_hi the bounds admit: ≥ 0 at lo, ≤ 0 at hi, 0 between.
            let (blo, bhi) = match (uk <= lo, uk >= hi) {
                (true, true) => (f64::NEG_INFINITY, f64::INFINITY),
                (true, false) => (0.0, f64::INFINITY),
                (false, true) => (f64::NEG_INFINITY, 0.0),
                (false, false) => (0.0, 0.0),
            };
            // t in [tmin, tmax] and admitted if possible (then the smallest such |t|), else the
            // end nearest the admitted set; what is left, b − t, is the input's dual residual.
            let (both_lo, both_hi) = (tmin.max(blo), tmax.min(bhi));
            let t = if both_lo <= both_hi {
                0.0f64.clamp(both_lo, both_hi)
            } else if tmax < blo {
                tmax
            } else {
                tmin
            };
            let b = t.clamp(blo, bhi);
            z.bx[k] = [b.max(0.0), (-b).max(0.0)];
            let delta = if r > 0.0 {
                ((g - t) / r).clamp(dmin, dmax)
            } else {
                0.0
            };
            if apex {
                folded_apex_duals(d, delta, &mut z.sc[..2], &mut nu[0]);
            }
            if d.has_abs {
                z.ab[k] = [0.5 * (1.0 - delta), 0.5 * (1.0 + delta)];
                let ta = y.ta[k];
                s.ab[k] = [ta - d.r * uk, ta + d.r * uk];
            }
        }
    }
}

/// The duals `(1, δ·ŵ)`, ŵ = W B/‖W B‖, of stage 1's two norm cones at their apex when they
/// are folded into the kink of |u_0| (`Data::kink0`), and their force `−δ·Wᵀŵ` on the costate
/// ν_0: together `−δ·kink0` on `B·ν_0`, the share of the kink that |R u_0|'s own δ does not
/// carry.
fn folded_apex_duals(d: &super::data::Data, delta: f64, cones: &mut [[f64; 3]], nu0: &mut Vec2) {
    let (wa, wb) = d.soc_mats(1);
    for (cone, w) in cones.iter_mut().zip([wa, wb]) {
        let wbv = mat_vec(w, d.b);
        let len = wbv[0].hypot(wbv[1]);
        let unit = if len > 0.0 {
            [wbv[0] / len, wbv[1] / len]
        } else {
            [0.0; 2]
        };
        *cone = [1.0, delta * unit[0], delta * unit[1]];
        let back = mat_t_vec(w, unit);
        nu0[0] -= delta * back[0];
        nu0[1] -= delta * back[1];
    }
}

#[cfg(test)]
mod tests {
    use super::super::{FastSolver, Method};
    use crate::instances::typical;
    use crate::{Backend, HorizonSolver, SolverSettings};

    /// A solver left loaded with a polished solution, and that solution's inputs.
    fn polished() -> (FastSolver, Vec<f64>) {
        let mut fast = FastSolver::new(SolverSettings::for_backend(Backend::Fast));
        for seed in 0..50 {
            let sol = fast.solve(&typical(seed, 40), None);
            if fast.last_method == Method::Polish {
                return (fast, sol.u);
            }
        }
        panic!("no typical instance was polished");
    }

    #[test]
    fn the_polished_optimum_is_certified() {
        let (mut fast, u) = polished();
        let none = vec![None; fast.data.soft.len()];
        assert!(fast.certify(&u, &none));
    }

    #[test]
    fn a_perturbed_point_is_refused_and_the_iterate_restored() {
        let (mut fast, u) = polished();
        let none = vec![None; fast.data.soft.len()];
        let free = (0..u.len())
            .find(|&k| u[k] != 0.0 && u[k] > fast.data.lo[k] && u[k] < fast.data.hi[k])
            .expect("a free input");
        let kink = (0..u.len()).find(|&k| u[k] == 0.0).expect("an input at 0");
        for (k, by) in [(free, 1e-4), (free, -1e-4), (kink, 1e-6), (kink, -1e-6)] {
            let mut w = u.clone();
            w[k] += by;
            let y_before = fast.y.u.clone();
            assert!(
                !fast.certify(&w, &none),
                "input {k} moved by {by} was certified"
            );
            assert_eq!(fast.y.u, y_before, "the iterate was not restored");
        }
    }

    /// A free input set to 0 changes the gap by nothing the gap test sees (sᵀz stays 0 and the
    /// primal rows hold): only the dual residual refuses it. The certificate must test that
    /// residual even while the interior-point method is in its feasible phase, and leave the
    /// phase as it found it.
    #[test]
    fn the_dual_residual_is_tested_in_the_feasible_phase_too() {
        let (mut fast, u) = polished();
        let none = vec![None; fast.data.soft.len()];
        let free = (0..u.len())
            .find(|&k| u[k] != 0.0 && u[k] > fast.data.lo[k] && u[k] < fast.data.hi[k])
            .expect("a free input");
        let mut w = u.clone();
        w[free] = 0.0;
        for phase in [false, true] {
            fast.feasible_phase = phase;
            assert!(
                !fast.certify(&w, &none),
                "phase {phase}: a free input at 0 was certified"
            );
            assert_eq!(fast.feasible_phase, phase);
        }
        fast.feasible_phase = false;
    }
}
