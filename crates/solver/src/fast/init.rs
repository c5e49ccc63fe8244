//! A structured, well-centred starting point.
//!
//! The generic least-squares start (Clarabel/ECOS style) is badly centred here: the slack
//! weight (~1e4) makes the soft-constraint duals huge while every other cone pair is O(1), and
//! the solver then spends many iterations recentring. Instead, from an input guess u (the LQ
//! surrogate of [`super::kkt::Kkt::lq_guess`] or a warm start, kept strictly inside its bounds)
//! the states are rolled out and, for a target μ₀,
//!
//! * each SOC epigraph `(t, v)` gets `t² − ‖v‖² = μ₀ t` and `z = (1, −v/t)`: `s ∘ z = μ₀ e` and
//!   `z₀ = 1` (dual feasibility of an epigraph variable with cost 1);
//! * each |R u| pair gets `t = μ₀ + √(μ₀² + R²u²)`, centred duals `μ₀/s` that sum to 1;
//! * each soft pair gets the σ > 0 for which the centred duals `μ₀/s` sum to the slack weight;
//! * the costates solve the state-stationarity equations exactly (one backward recursion), and
//!   the input-bound duals absorb input stationarity (they are off-centre only there).
//!
//! The start is thus primal feasible (except for violated hard constraints) and dual feasible.

use super::FastSolver;
use crate::algebra::{dot, mat_t_vec, norm, sub};

impl FastSolver {
    /// The objective of the plan the start would build from `u` (clamped as in
    /// [`Self::structured_start`]), with hard-constraint violations priced like soft ones
    /// (ten times the slack weight). Used to reject a warm start that is worse than the LQ guess,
    /// and to scale μ₀ to the objective.
    pub(super) fn guess_cost(&self, u: &[f64], margin: f64) -> f64 {
        let d = &self.data;
        let n = d.n;
        let mut x = [0.0; 2];
        let mut cost = 0.0;
        let (mut jh, mut js) = (0, 0);
        let penalty = 10.0 * d.w.max(1.0);
        for m in 1..=n {
            let k = m - 1;
            let (lo, hi) = (d.lo[k], d.hi[k]);
            let w = hi - lo;
            let uk = if w > 0.0 {
                u[k].clamp(lo + margin * w, hi - margin * w)
            } else {
                lo
            };
            cost += d.r * uk.abs();
            x = d.next_state(k, x, uk);
            let (va, vb) = d.norm_args(m, x);
            cost += norm(va) + norm(vb);
            while js < d.soft.len() && d.soft[js].stage == m {
                let c = &d.soft[js];
                cost += d.w * (c.h - dot(c.g, x)).max(0.0);
                js += 1;
            }
            while jh < d.hard.len() && d.hard[jh].stage == m {
                let c = &d.hard[jh];
                cost += penalty * (c.h - dot(c.g, x)).max(0.0);
                jh += 1;
            }
        }
        cost
    }

    /// Builds the starting point from an input guess (length n), the barrier target `mu0` and
    /// the fraction `margin` of each input interval kept free at either end.
    pub(super) fn structured_start(&mut self, u_guess: Option<&[f64]>, mu0: f64, margin: f64) {
        let d = &self.data;
        let n = d.n;
        let (y, s, z) = (&mut self.y, &mut self.s, &mut self.z);

        // Inputs strictly inside their bounds, then the rollout.
        let mut xp = [0.0; 2];
        for k in 0..n {
            let (lo, hi) = (d.lo[k], d.hi[k]);
            let w = hi - lo;
            let g = u_guess.map_or(0.0, |u| u[k]);
            let u = if w > 0.0 {
                g.clamp(lo + margin * w, hi - margin * w)
            } else {
                lo
            };
            y.u[k] = u;
            let xn = d.next_state(k, xp, u);
            y.x[k] = xn;
            xp = xn;
        }
        // |R u| epigraphs.
        for k in 0..d.ab_len() {
            let ru = d.r * y.u[k];
            let t = mu0 + (mu0 * mu0 + ru * ru).sqrt();
            y.ta[k] = t;
            let sv = [t - ru, t + ru];
            s.ab[k] = sv;
            z.ab[k] = [mu0 / sv[0], mu0 / sv[1]];
        }
        // SOC epigraphs.
        for m in 1..=n {
            let x = y.x[m - 1];
            let (va, vb) = d.norm_args(m, x);
            let mut ts = [0.0; 2];
            for (c, v) in [(0usize, va), (1usize, vb)] {
                let nv2 = v[0] * v[0] + v[1] * v[1];
                let t = 0.5 * (mu0 + (mu0 * mu0 + 4.0 * nv2).sqrt());
                ts[c] = t;
                let i = 2 * (m - 1) + c;
                s.sc[i] = [t, v[0], v[1]];
                z.sc[i] = [1.0, -v[0] / t, -v[1] / t];
            }
            y.ts[m - 1] = ts;
        }
        // Hard rows: keep the slack positive (a violated row starts primal infeasible).
        let floor = mu0.sqrt().max(1e-8);
        for (j, c) in d.hard.iter().enumerate() {
            let a = dot(c.g, y.x[c.stage - 1]) - c.h;
            let sv = a.max(floor);
            s.hd[j] = sv;
            z.hd[j] = mu0 / sv;
        }
        // Soft pairs: centred duals μ₀/s summing to w, i.e. μ₀/s_a + μ₀/σ = w with s_a = a + σ.
        // Both unknowns solve w t² − (±wa + 2μ₀) t ± μ₀a = 0 (discriminant w²a² + 4μ₀²); the
        // smaller one is computed by the cancellation-free root and the other as the sum, so a
        // huge violation (a ≪ 0) cannot round s_a to zero.
        let w = d.w;
        for (j, c) in d.soft.iter().enumerate() {
            let a = dot(c.g, y.x[c.stage - 1]) - c.h;
            let disc = (w * w * a * a + 4.0 * mu0 * mu0).sqrt();
            let small = |aa: f64| {
                // Positive root of w t² + (w·aa − 2μ₀) t − μ₀·aa = 0 for aa ≥ 0.
                let bq = w * aa - 2.0 * mu0;
                if bq > 0.0 {
                    2.0 * mu0 * aa / (bq + disc)
                } else {
                    (disc - bq) / (2.0 * w)
                }
            };
            let (sa, sig) = if a >= 0.0 {
                let sig = small(a);
                (a + sig, sig)
            } else {
                let sa = small(-a);
                (sa, sa - a)
            };
            y.sg[j] = sig;
            s.sf[j] = [sa, sig];
            z.sf[j] = [mu0 / sa, mu0 / sig];
        }

        // Costates from state stationarity: ν_{m−1} − Aᵀν_m = −(Mᵀz)_{x_m}.
        d.mul_mt(z, &mut self.ty);
        let mt = &self.ty;
        let mut next = [0.0; 2];
        for m in (1..=n).rev() {
            let at = if m < n {
                mat_t_vec(&d.a, next)
            } else {
                [0.0; 2]
            };
            let g = mt.x[m - 1];
            let v = sub(at, g);
            self.nu[m - 1] = v;
            next = v;
        }
        // Input bounds: centred duals shifted so that z_lo − z_hi = Bᵀν_k − |R|(z_b − z_a).
        for k in 0..n {
            let slo = (y.u[k] - d.lo[k]).max(1e-12);
            let shi = (d.hi[k] - y.u[k]).max(1e-12);
            s.bx[k] = [slo, shi];
            let abs_part = if d.has_abs {
                d.r * (z.ab[k][1] - z.ab[k][0])
            } else {
                0.0
            };
            let q = dot(d.b, self.nu[k]) - abs_part;
            let (zl, zh) = (mu0 / slo, mu0 / shi);
            let diff = zl - zh;
            z.bx[k] = if q > diff {
                [zl + (q - diff), zh]
            } else {
                [zl, zh + (diff - q)]
            };
        }
        self.tau = 1.0;
        self.kappa = mu0;
    }
}
