//! A structured, well-centred starting point.
//!
//! The generic least-squares start (Clarabel/ECOS) is badly centred here: the slack weight
//! (~1e4) makes the soft-constraint duals huge while every other cone pair is O(1), and the
//! solver then spends many iterations recentring. Instead, from an input guess u (0 or a warm
//! start, kept strictly inside its bounds) the states are rolled out and, for a target μ₀,
//!
//! * each SOC epigraph `(t, v)` gets `t` with `t² − ‖v‖² = μ₀ t` and `z = (1, −v/t)`, so that
//!   `s ∘ z = μ₀ e` *and* `z₀ = 1` (dual feasibility of the epigraph variable with cost 1);
//! * each |R u| pair gets `t = μ₀ + √(μ₀² + R²u²)`, duals `μ₀/s` summing to 1;
//! * each soft pair gets the σ > 0 for which the centred duals `μ₀/s` sum to the slack weight;
//! * the costates ν solve the state-stationarity equations exactly (backward recursion), and
//!   the input-bound duals absorb the input stationarity (off-centre only there).
//!
//! The point is then primal feasible (up to violated hard constraints) and dual feasible, and
//! the homogeneous IPM mostly has to drive μ down.

use super::cones::set3;
use super::data::{mat_t_vec, mat_vec, x_at};
use super::FastSolver;

impl FastSolver {
    /// Builds the starting point from the input guess `u0` (length n) and barrier target `mu0`.
    pub(super) fn structured_start(&mut self, u_guess: Option<&[f64]>, mu0: f64) {
        let d = &self.data;
        let l = d.lay;
        let n = l.n;
        let (y, s, z, nu) = (&mut self.y, &mut self.s, &mut self.z, &mut self.nu);

        // Inputs strictly inside their bounds.
        for k in 0..n {
            let (lo, hi) = (d.lo[k], d.hi[k]);
            let w = hi - lo;
            let g = u_guess.map_or(0.0, |u| u[k]);
            let margin = 0.1 * w;
            y[k] = if w > 0.0 {
                g.clamp(lo + margin, hi - margin)
            } else {
                lo
            };
        }
        // Rollout.
        let mut xp = [0.0; 2];
        for k in 0..n {
            let ax = if k == 0 { [0.0; 2] } else { mat_vec(&d.a, xp) };
            let xn = [
                ax[0] + d.b[0] * y[k] + d.e[2 * k],
                ax[1] + d.b[1] * y[k] + d.e[2 * k + 1],
            ];
            let i = l.y_x + 2 * k;
            y[i] = xn[0];
            y[i + 1] = xn[1];
            xp = xn;
        }
        // |R u| epigraphs.
        for k in 0..l.nabs {
            let ru = d.r * y[k];
            let t = mu0 + (mu0 * mu0 + ru * ru).sqrt();
            y[l.y_tabs + k] = t;
            let (sa, sb) = (t - ru, t + ru);
            let i = l.c_abs + 2 * k;
            s[i] = sa;
            s[i + 1] = sb;
            z[i] = mu0 / sa;
            z[i + 1] = mu0 / sb;
        }
        // SOC epigraphs.
        for m in 1..=n {
            let x = x_at(y, &l, m);
            let (wa, wb) = d.soc_mats(m);
            let i = l.c_soc + 6 * (m - 1);
            let va = mat_vec(wa, x);
            let vb = {
                let w = mat_vec(wb, x);
                [w[0] - d.fv[i + 4], w[1] - d.fv[i + 5]]
            };
            for (c, v) in [(0usize, va), (1, vb)] {
                let nv2 = v[0] * v[0] + v[1] * v[1];
                let t = 0.5 * (mu0 + (mu0 * mu0 + 4.0 * nv2).sqrt());
                y[l.y_tsoc + 2 * (m - 1) + c] = t;
                set3(s, i + 3 * c, [t, v[0], v[1]]);
                set3(z, i + 3 * c, [1.0, -v[0] / t, -v[1] / t]);
            }
        }
        // Hard constraints: keep the row slack positive (a violated row starts primal infeasible).
        for (j, c) in d.hard.iter().enumerate() {
            let x = x_at(y, &l, c.stage);
            let a = c.g[0] * x[0] + c.g[1] * x[1] - c.h;
            let floor = mu0.sqrt().max(1e-8);
            let sv = a.max(floor);
            s[l.c_hard + j] = sv;
            z[l.c_hard + j] = mu0 / sv;
        }
        // Soft pairs: σ solving μ₀/(a + σ) + μ₀/σ = w, i.e. wσ² + (wa − 2μ₀)σ − μ₀a = 0.
        let w = d.slack_weight;
        for (j, c) in d.soft.iter().enumerate() {
            let x = x_at(y, &l, c.stage);
            let a = c.g[0] * x[0] + c.g[1] * x[1] - c.h;
            let bq = w * a - 2.0 * mu0;
            let disc = (bq * bq + 4.0 * w * mu0 * a).max(0.0).sqrt();
            // Stable root: avoid cancelling −bq + disc when bq > 0.
            let sig = if bq > 0.0 {
                2.0 * mu0 * a / (bq + disc)
            } else {
                (disc - bq) / (2.0 * w)
            };
            let sig = if sig > 0.0 && sig.is_finite() {
                sig
            } else {
                mu0 / w
            };
            let i = l.c_soft + 2 * j;
            let v1: f64 = std::env::var("HH_V1")
                .ok()
                .and_then(|v| v.parse().ok())
                .unwrap_or(-1.0);
            if v1 > 0.0 {
                let sig = (-a).max(0.0) + v1;
                y[l.y_sig + j] = sig;
                s[i] = a + sig;
                s[i + 1] = sig;
                z[i] = mu0 / s[i];
                z[i + 1] = mu0 / sig;
                continue;
            }
            y[l.y_sig + j] = sig;
            s[i] = a + sig;
            s[i + 1] = sig;
            z[i] = mu0 / s[i];
            z[i + 1] = w - z[i];
            if !(s[i] > 0.0 && z[i + 1] > 0.0) {
                s[i] = s[i].max(mu0 / w);
                z[i] = mu0 / s[i];
                z[i + 1] = (w - z[i]).max(mu0 / sig);
            }
        }

        // Costates from state stationarity: ν_{m−1} − Aᵀν_m = −(Mᵀz)_{x_m}.
        d.mul_mt(z, &mut self.tmp[..l.ny]);
        let mt = &self.tmp;
        let mut next = [0.0; 2];
        for m in (1..=n).rev() {
            let xi = l.y_x + 2 * (m - 1);
            let at = if m < n {
                mat_t_vec(&d.a, next)
            } else {
                [0.0; 2]
            };
            let v = [at[0] - mt[xi], at[1] - mt[xi + 1]];
            nu[2 * (m - 1)] = v[0];
            nu[2 * (m - 1) + 1] = v[1];
            next = v;
        }
        // Input bounds: centred base duals, shifted so input stationarity holds exactly:
        // z_lo − z_hi = Bᵀν_k − |R|(z_b − z_a).
        for k in 0..n {
            let slo = (y[k] - d.lo[k]).max(1e-12);
            let shi = (d.hi[k] - y[k]).max(1e-12);
            s[2 * k] = slo;
            s[2 * k + 1] = shi;
            let bnu = d.b[0] * nu[2 * k] + d.b[1] * nu[2 * k + 1];
            let abs_part = if l.nabs > 0 {
                d.r * (z[l.c_abs + 2 * k + 1] - z[l.c_abs + 2 * k])
            } else {
                0.0
            };
            let q = if std::env::var("HH_BOXC").is_ok() {
                (mu0 / slo) - (mu0 / shi)
            } else {
                bnu - abs_part
            };
            let (zl, zh) = (mu0 / slo, mu0 / shi);
            let diff = zl - zh;
            if q > diff {
                z[2 * k] = zl + (q - diff);
                z[2 * k + 1] = zh;
            } else {
                z[2 * k] = zl;
                z[2 * k + 1] = zh + (diff - q);
            }
        }
        self.tau = 1.0;
        self.kappa = mu0;
    }
}
